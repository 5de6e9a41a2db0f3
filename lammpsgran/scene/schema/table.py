"""The field table, declared once: :data:`SECTIONS` (the tables of a scene file), :data:`FIELDS`
(one :class:`~lammpsgran.scene.schema.dsl.Field` per key), :data:`EXCLUSIVE` (keys of which at
most one may be given), the converters of sub-tables (``Table``, ``TableList``: their allowed
keys are fields of this table) and the lookups over it (``fields_of``, ``field_of``,
``section_of``, ``exclusive_of``, ``top_sections``, ``BUILD_ORDER``, ``allowed_keys``,
``unknown_key``, ``known_key``).

Adding a key is one entry in :data:`FIELDS`; the dataclass attribute, its default, its check,
its error message, its ``scene.toml`` line and its README row follow from the entry.

The keys of ``[contact]``, ``[contact.material]`` and ``[walls.contact]`` are not written here:
they are the parameters the registered laws declare (:mod:`lammpsgran.laws.params`), turned
into fields by :func:`law_fields` (rebuilt when a law registers, so a law of the user's own
is a ``contact.model`` with its keys like the others).  :data:`FIELDS` is the table at import
time; :func:`all_fields` the current one."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any

from lammpsgran import integrators
from lammpsgran.converters import (MAX_TEXT, Boolean, Columns, Converter, Either, Integer,
                                   Invalid, Keyword, OneOf, Registered, Table, Text, in_range,
                                   list_of, nonnegative_int, nonnegative_real, one_of,
                                   positive_int, positive_real, real, vector2)
from lammpsgran.errors import SceneError
from lammpsgran.laws import LISTENERS, REGISTRY
from lammpsgran.laws import params as law_params
from lammpsgran.rundir.format import ATOM_COLUMNS, FULL_PRECISION

from .dsl import REQUIRED, Derived, Exclusive, Field, Section, When
from .limits import (DT_RULES, HEX_PACKING, MAX_DENSITY, MAX_DIAMETER, MAX_DISKS, MAX_DT,
                     MAX_DURATION, MAX_GRAVITY, MAX_LENGTH, MAX_SEED, MAX_SPECIES, MAX_SPEED,
                     MAX_SPIN, MAX_STEPS, MAX_WHEEL_OMEGA, MIN_ACCURACY, MIN_DENSITY, MIN_DT,
                     MIN_LENGTH, SHAPES, SPACINGS, WALL_KINDS)


# ---------------------------------------------------------------------- sub-table converters
@dataclass(frozen=True)
class TableList(Converter):
    """An array of tables ``[[section]]``, each entry built from the fields of ``section``."""

    section: str = ""
    max_len: int = MAX_DISKS
    unit: str = ""

    pytype = list
    type_name = "array of tables"

    @property
    def phrase(self) -> str:
        req = [f.name for f in fields_of(self.section) if f.required]
        opt = [f.name for f in fields_of(self.section) if not f.required]
        return (f"a non-empty array of tables [[{self.section}]] with {', '.join(req)} (and "
                f"{', '.join(opt)}), at most {self.max_len} entries")

    def describe(self) -> str:
        return f"1 to {self.max_len} entries, keys of `[[{self.section}]]`"

    def convert(self, value: Any) -> list:
        if not isinstance(value, (list, tuple)) or not value or len(value) > self.max_len:
            raise Invalid(self.phrase)
        return list(value)


# ---------------------------------------------------------------------------- the table
SECTIONS: tuple[Section, ...] = (
    Section("", "Scene", "A scene: the domain, its walls, the disks, the contact law and the "
            "run.", kind="top"),
    Section("domain", "Domain",
            "``box``: interior ``[0, width] x [0, height]``; ``annulus``: centred at the origin "
            "between ``inner_radius`` and ``outer_radius``; ``open``: no walls, the simulation "
            "box is ``[0, width] x [0, height]`` and a disk that leaves it is lost."),
    Section("walls", "Walls",
            "Ghost-disk walls (seed 2.3.2): frozen disks just outside the domain, tangent to "
            "its edge."),
    Section("particles", "Particles",
            "The free disks: ``count`` or ``packing_fraction`` (of the domain area) of disks "
            "drawn with number ``fractions`` of ``diameters``, or an explicit ``list``.  "
            "Mass = density * pi r^2 * thickness."),
    Section("particles.list", "Particle", "One explicitly placed disk.", kind="entries"),
    Section("walls.contact", "", "Contact parameters of the pairs of a free disk and a wall "
            "(or wheel) disk, overriding `[contact]` for those pairs only: any parameter of "
            "the scene's law that a wall may have (e.g. `mu`, a rough wheel's grip).  Keys not "
            "given are the grains'.", kind="sparse"),
    Section("contact", "Contact",
            "The contact law (see :mod:`lammpsgran.laws`): its keys are the parameters the "
            "law declares."),
    Section("contact.material", "", "Material constants: for the spring-dashpot laws they "
            "set kn, kt and gamma_n from the 2D Hertz line contact "
            "(lammpsgran/elastic/forcelaw.py); for hertz-mindlin they are its parameters.",
            kind="dict"),
    Section("run", "Run", "The time integration: timestep, length, output, gravity."),
    Section("run.dump", "", "What traj.dump and contacts.dump hold: the columns, the digits, "
            "compression (lammpsgran/rundir/format.py, DumpSpec).", kind="dict"),
)

_RECT = When("domain.shape", ("box", "open"))
_ANNULUS = When("domain.shape", ("annulus",))
_WALLED = When("domain.shape", ("box", "annulus"), strict=False)


_length = positive_real(MAX_LENGTH, floor=MIN_LENGTH)
_diameter = positive_real(MAX_DIAMETER, floor=MIN_LENGTH)


def _mean_diameter(s):
    return s.mean_diameter


_STATIC: tuple[Field, ...] = (
    # ---- top level
    Field("", "name", Text(), "scene", "", "the scene's name (deck header, reports)"),
    Field("", "description", Text(nonempty=False, max_len=10 * MAX_TEXT), "", "",
          "one line on what the scene shows"),
    # ---- [domain]
    Field("domain", "shape", one_of(*SHAPES), "box", "",
          "`box`: walls around [0, width] x [0, height]; `annulus`: a ring centred at the "
          "origin; `open`: no walls, a disk that leaves [0, width] x [0, height] is lost"),
    Field("domain", "width", _length, 0.1, "m", "interior width (x)", when=(_RECT,)),
    Field("domain", "height", _length, 0.1, "m", "interior height (y)", when=(_RECT,)),
    Field("domain", "inner_radius", _length, 0.05, "m", "radius of the inner wall",
          when=(_ANNULUS,)),
    Field("domain", "outer_radius", _length, 0.12, "m", "radius of the outer wall",
          when=(_ANNULUS,)),
    # ---- [walls]
    Field("walls", "kind", one_of(*WALL_KINDS),
          Derived(lambda s: "none" if s.domain.shape == "open" else "ghost",
                  '`"ghost"` (`"none"` for shape = open)'), "",
          "`ghost`: rows of frozen disks outside the domain; `none`: no walls",
          placeholder="ghost"),
    Field("walls", "spacing", Either(one_of(*SPACINGS), in_range(0.05, 10.0)), "tangent", "",
          "centre distance of neighbouring wall disks over their diameter: `gap` = 1.75, "
          "`tangent` = 1, `overlap` = 0.5, or a number", when=(_WALLED,)),
    Field("walls", "diameter", nonnegative_real(MAX_DIAMETER), 0.0, "m",
          "wall-disk diameter", when=(_WALLED,),
          zero=Derived(_mean_diameter, "the mean particle diameter")),
    Field("walls", "inner_omega", real(MAX_WHEEL_OMEGA), 0.0, "rad/s",
          "angular velocity of the inner ring of an annulus (counter-clockwise positive; 0 "
          "for a box)", when=(_WALLED,)),
    Field("walls", "contact", Table("walls.contact", optional=True), {}, "",
          "`[walls.contact]`: the contact parameters of free-disk/wall-disk pairs, overriding "
          "`[contact]` for them (e.g. `{mu = 1.0}`: a rough wheel)"),
    # ---- [particles]
    Field("particles", "count", nonnegative_int(MAX_DISKS), 0, "",
          "number of disks placed at random (0: none, with a warning)"),
    Field("particles", "packing_fraction", in_range(0, HEX_PACKING, lo_open=True, hi_open=True),
          0.0, "", "fraction of the domain area covered by disks (random packing, relaxed)"),
    Field("particles", "diameters", list_of(_diameter, MAX_SPECIES), [0.008], "m",
          "disk diameters, one species each (an explicit list's default diameter is the "
          "first)"),
    Field("particles", "fractions", list_of(in_range(0, 1, lo_open=True), MAX_SPECIES),
          Derived(lambda s: [1.0 / len(s.particles.diameters)] * len(s.particles.diameters),
                  "equal"), "", "number fraction of each diameter, summing to 1",
          placeholder=[1.0]),
    Field("particles", "density", positive_real(MAX_DENSITY, floor=MIN_DENSITY), 1200.0,
          "kg/m^3", "material density"),
    Field("particles", "thickness", positive_real(MAX_DIAMETER, floor=MIN_LENGTH), 0.003, "m",
          "disk thickness (mass = density * pi r^2 * thickness; loads per thickness)"),
    Field("particles", "seed", nonnegative_int(MAX_SEED), 1, "",
          "random seed of placement and velocities"),
    Field("particles", "speed", nonnegative_real(MAX_SPEED), 0.0, "m/s",
          "initial rms speed of randomly placed disks (zero mean velocity)"),
    Field("particles", "list", TableList("particles.list"), [], "",
          "explicitly placed disks, `[[particles.list]]`"),
    # ---- [[particles.list]]
    Field("particles.list", "x", real(MAX_LENGTH), REQUIRED, "m", "centre x"),
    Field("particles.list", "y", real(MAX_LENGTH), REQUIRED, "m", "centre y"),
    Field("particles.list", "vx", real(MAX_SPEED), 0.0, "m/s", "velocity x"),
    Field("particles.list", "vy", real(MAX_SPEED), 0.0, "m/s", "velocity y"),
    Field("particles.list", "omega", real(MAX_SPIN), 0.0, "rad/s", "spin"),
    Field("particles.list", "diameter", _diameter,
          Derived(lambda s: s.particles.diameters[0], "`particles.diameters[0]`"), "m",
          "diameter", placeholder=0.0),
    Field("particles.list", "fixed", Boolean(), False, "",
          "pinned in place: a frozen disk (a wall disk), e.g. the partner of `lj-pair`"),
    # ---- [run]
    Field("run", "dt", Either(Keyword(word="auto"), positive_real(MAX_DT, floor=MIN_DT)), "auto",
          "s", "timestep, or `\"auto\"`: the largest meeting `accuracy` on the engine that runs "
          "(see *Choosing dt*)"),
    Field("run", "steps", positive_int(MAX_STEPS), 0, "", "number of steps"),
    Field("run", "duration", positive_real(MAX_DURATION, floor=MIN_DT), 0.0, "s",
          "simulated time (steps = duration / dt)"),
    Field("run", "dump_every", nonnegative_int(MAX_STEPS), 0, "",
          "steps between frames of traj.dump, contacts.dump, thermo.csv (0: about 100 frames)"),
    Field("run", "gravity", vector2(real(MAX_GRAVITY), MAX_GRAVITY), (0.0, 0.0), "m/s^2",
          "gravitational acceleration [gx, gy]"),
    Field("run", "accuracy", in_range(MIN_ACCURACY, 1), 0.01, "",
          "the relative error in restitution and contact time, at the worst onset phase, "
          "that `dt = \"auto\"` must meet (below 1e-4 its search would take minutes: give "
          "`dt` instead)"),
    Field("run", "dt_rule", one_of(*DT_RULES), "auto", "",
          "which rule `dt = \"auto\"` applies: `\"collision\"` (the per-collision "
          "`accuracy` search), `\"flow\"` (a fraction of the stiffest pair's stability bound, "
          "measured with `lammpsgran converge`), or `\"auto\"`: the flow rule for a sustained "
          "flow (many free disks, a turning wheel or gravity, a run of many contact times), "
          "else the collision rule (see *Choosing dt*)"),
    Field("run", "integrator", Registered(names=integrators.names), integrators.DEFAULT, "",
          "the time integrator (lammpsgran/integrators/, one file each); LAMMPS runs only "
          "`velocity-verlet`"),
    Field("run", "settle", Either(Keyword(word="auto"), nonnegative_real(MAX_DURATION)), "auto",
          "s", "a settling stage before the measured run, with the wheel still: free disks "
          "integrated with their velocities and spins zeroed every half contact time (a "
          "quench that drains the generated packing's overlaps); then t = 0, the wheel starts "
          "and the dumps begin.  `\"auto\"`: 100 half contact times for an annulus whose wheel "
          "turns and whose disks are a generated packing at rest (`particles.speed` = 0), "
          "else 0 (none); a settled start also relaxes the packing to overlaps below 1e-5 "
          "of a diameter"),
    Field("run", "checkpoint_every", Either(Keyword(word="auto"), nonnegative_int(MAX_STEPS)),
          "auto", "", "steps between restart checkpoints (`checkpoint/`), from which "
          "`lammpsgran resume` continues an interrupted or killed run; `\"auto\"`: about 20 "
          "in a run of at least 20000 steps, else only at the end; 0: none (the run cannot be "
          "resumed or extended)"),
    Field("run", "dump", Table("run.dump"), {}, "",
          "what the dumps hold: `[run.dump]` columns, precision, compress"),
    # ---- [run.dump]
    Field("run.dump", "columns", Columns(ATOM_COLUMNS), "all", "",
          "columns of traj.dump, always with id type x y z, vx vy and fx fy in pairs; radius and "
          "mass are per type, so readers restore them from the manifest"),
    Field("run.dump", "precision", Integer(lo=4, hi=FULL_PRECISION), FULL_PRECISION, "",
          "significant digits of every float in both dumps (17 = %.16e, a double exactly, as "
          "the engine-equivalence tests need)"),
    Field("run.dump", "compress", one_of("none", "gzip"), "none", "",
          "`gzip`: traj.dump.gz and contacts.dump.gz (LAMMPS's COMPRESS package); MDAnalysis "
          "reads them"),
)

EXCLUSIVE: tuple[Exclusive, ...] = (
    Exclusive("particles", ("count", "packing_fraction", "list"), ("count", 1)),
    Exclusive("run", ("steps", "duration"), ("steps", 10000)),
)


# ------------------------------------------------------------------ the laws' parameters
class _Laws:
    """The names of the registered laws that take parameter ``name`` (all of them when
    ``name`` is None), read from the registry each time it is asked: a law registered
    later takes part too."""

    def __init__(self, name: str | None = None, table: str = ""):
        self.name, self.table = name, table

    def _takes(self, cls) -> bool:
        if self.name is None:
            return True
        if self.name == MATERIAL_TABLE and not self.table:   # the table, as input or params
            return any(p.table == MATERIAL_TABLE or p.name == MATERIAL_TABLE
                       for p in cls.parameters)
        return any(p.name == self.name and p.table == self.table for p in cls.parameters)

    def __iter__(self):
        return iter([n for n, cls in REGISTRY.items() if self._takes(cls)])

    def __contains__(self, model) -> bool:
        return model in list(self)

    def __repr__(self):
        return ", ".join(self)


def _model_doc() -> str:
    return "; ".join(f"`{n}`: {cls.about}" if cls.about else f"`{n}`"
                     for n, cls in REGISTRY.items())


MATERIAL_TABLE = "material"


def _declared() -> dict[tuple[str, str], law_params.Param]:
    """Every (table, name) any registered law declares, with its one declaration (the keys of
    a sub-table parameter included); two laws declaring the same key differently is a
    mistake the registry refuses here."""
    out: dict[tuple[str, str], law_params.Param] = {}
    owner: dict[tuple[str, str], str] = {}
    for name, cls in REGISTRY.items():
        for p in [q for p in cls.parameters for q in (p, *p.fields)]:
            k = (p.table, p.name)
            if k in out and out[k] != p:
                raise TypeError(f"{p.key} is declared by {owner[k]!r} and {name!r} "
                                "differently: share one Param (lammpsgran.laws.params)")
            out.setdefault(k, p)
            owner.setdefault(k, name)
    return out


def _from_param(p: law_params.Param, section: str, *, wall: bool = False) -> Field:
    when = [When("contact.model", _Laws(p.name, p.table))]
    if p.superseded and not wall:
        when.append(When(f"contact.{p.superseded}", empty=True, strict=False))
    default = REQUIRED if p.default is law_params.REQUIRED else p.default
    if wall:            # not given: the grains' value, so no default of its own
        default = law_params.REQUIRED
    return Field(section, p.name, p.check, REQUIRED if default is law_params.REQUIRED
                 else default, p.unit, p.help, when=tuple(when),
                 zero=None if wall else p.zero, unused=0.0 if p.record else {},
                 placeholder=p.placeholder)


def law_fields() -> tuple[Field, ...]:
    """The fields of ``[contact]``, ``[contact.material]`` and ``[walls.contact]``, from the
    parameters the registered laws declare: ``contact.model``, then each parameter once (in
    the order laws registered and list them), applying to the laws that take it."""
    out = [Field("contact", "model", Registered(names=lambda: tuple(REGISTRY)), "hooke", "",
                 "the contact law, one of the registered laws: " + _model_doc())]
    declared = _declared()
    if any(table == MATERIAL_TABLE for table, _ in declared) and \
            ("", MATERIAL_TABLE) not in declared:     # material parameters, but no input
        declared[("", MATERIAL_TABLE)] = law_params.MATERIAL
    for (table, _name), p in declared.items():
        if table:       # a key of a sub-table: the table's field says which laws take it
            out.append(Field(f"contact.{table}", p.name, p.check, REQUIRED if p.default is
                             law_params.REQUIRED else p.default, p.unit, p.help))
        elif p.name == MATERIAL_TABLE:
            out.append(Field("contact", p.name, p.check, {}, "", p.help,
                             when=(When("contact.model", _Laws(MATERIAL_TABLE)),)))
        else:
            out.append(_from_param(p, "contact"))
    for (table, _name), p in declared.items():
        if p.wall and p.record and not table:
            out.append(_from_param(p, "walls.contact", wall=True))
    return tuple(out)


class _Index:
    """The field table with the laws' fields, by section and by key; rebuilt when a law
    registers (:data:`lammpsgran.laws.LISTENERS`)."""

    def __init__(self):
        self.build()

    def build(self, _cls=None) -> None:
        self.fields = _STATIC[:_CONTACT_AT] + law_fields() + _STATIC[_CONTACT_AT:]
        self.by_section: dict[str, tuple[Field, ...]] = {}
        for f in self.fields:
            self.by_section[f.section] = self.by_section.get(f.section, ()) + (f,)
        self.by_key = {f.key: f for f in self.fields}


# the laws' fields go where [contact] stood: after [[particles.list]], before [run]
_CONTACT_AT = next(i for i, f in enumerate(_STATIC) if f.section == "run")
_INDEX = _Index()
LISTENERS.append(_INDEX.build)
#: the field table at import time (every registered law's parameters included); a law
#: registered later adds its keys to :func:`all_fields`
FIELDS: tuple[Field, ...] = _INDEX.fields


def all_fields() -> tuple[Field, ...]:
    """Every field of the schema, the laws registered so far included, in table order."""
    return _INDEX.fields


def fields_of(section: str) -> tuple[Field, ...]:
    """The fields of ``section`` in table order."""
    return _INDEX.by_section.get(section, ())


def field_of(key: str) -> Field | None:
    """The field of a dotted key (``"contact.kn"``), or None."""
    return _INDEX.by_key.get(key)


def section_of(name: str) -> Section | None:
    """The :class:`~lammpsgran.scene.schema.dsl.Section` named ``name`` (``"run.dump"``;
    ``""``: the top level), or None."""
    return next((s for s in SECTIONS if s.name == name), None)


def exclusive_of(section: str) -> Exclusive | None:
    """The group of mutually exclusive keys of ``section``
    (:class:`~lammpsgran.scene.schema.dsl.Exclusive`, :data:`EXCLUSIVE`), or None."""
    return next((g for g in EXCLUSIVE if g.section == section), None)


def top_sections() -> tuple[Section, ...]:
    """Sections that are Scene attributes, in file order (``domain``, ``walls``, ...)."""
    return tuple(s for s in SECTIONS if s.name and "." not in s.name)


# Sections are checked in this order: walls.diameter and contact.sigma default to the mean
# particle diameter, so particles come before walls and contact; [walls.contact] takes the
# parameters of the scene's law, so contact comes before walls.
BUILD_ORDER = ("domain", "particles", "contact", "walls", "run")


def allowed_keys(section: str) -> list[str]:
    """The key names ``section`` takes, in table order: its fields (the registered laws'
    parameters included) and, for the top level (``""``), the top-level sections."""
    keys = [f.name for f in fields_of(section)]
    if section == "":
        keys += [s.name for s in top_sections()]
    return keys


def unknown_key(section: str, key: Any, value: Any, prefix: str | None = None) -> SceneError:
    """``prefix``: the dotted location of the table (``particles.list[3].``)."""
    allowed = allowed_keys(section)
    near = difflib.get_close_matches(key, allowed, n=1) if isinstance(key, str) else []
    hint = f"did you mean {near[0]!r}? " if near else ""
    if prefix is None:
        prefix = f"{section}." if section else ""
    return SceneError(f"{prefix}{key}", value, f"unknown key; {hint}allowed keys: "
                      + ", ".join(allowed))


def known_key(key: str) -> bool:
    """Whether a dotted key names a field or a section of the schema."""
    return key in _INDEX.by_key or section_of(key) is not None
