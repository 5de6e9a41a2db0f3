"""What the Couette study runs: its options, declared once, and the groups they make.

Every option is an :class:`Option`: its :class:`~lammpsgran.converters.Converter` (the
converters the scene schema uses: ranges, lists, names), its default, its ``--quick`` value,
its command-line flag and help.  :func:`define` validates every option from that declaration
alone -- a bad value raises :class:`StudyOptionError` naming the flag, the value and what is
allowed, before anything runs -- and returns a :class:`StudySpec`; ``lammpsgran study
couette`` builds its flags from the same table (:data:`OPTIONS`).

The study is a set of *groups*, each one sweep (:mod:`lammpsgran.sweep`: one Dask task per
run) over packing fractions with ``seeds`` replicas per fraction (independent packings,
``particles.seed`` = the scene's seed + 0, 1, ...):

``rate``        the built-in ``couette`` cell (wheel 0.05 m, ring 0.15 m, ~1000 disks) at the
                seed's friction ``mu = 0.28``, one group per wheel speed: ``omegas`` over
                ``rate_fractions`` (default: every fraction of ``fractions``, so the rate
                exponent is measured at each) and the slow wheels ``slow_omegas`` over the
                densest fractions ``slow_fractions``;
``friction``    the same cell at ``scan_omega`` for each friction of ``mus``, each over its
                own packing fractions around its transition (the ``rate`` group at
                ``scan_omega`` is ``mu = 0.28``'s);
``experiment``  the experiment's own cell (the built-in ``couette-howell`` scene, whose
                description says which of its numbers come from the papers) at the rim
                speed of the scaled cell at ``scan_omega``.

**The walls' grip is held fixed**: every group's wall and wheel disks meet the grains with
the friction ``wall_mu`` (``[walls.contact] mu``; default 1.0), whatever the grains' ``mu``,
so the friction scan varies the grains' friction only.  The experiments roughen their wheel
so that it drags the first layer; a wall friction of 1.0 -- the scan's largest grain
friction, on a wall already bumpy with ghost disks of a grain's size -- grips at least as
well as any grain pair of the scan.  (With the grains' own ``mu`` on the walls, the scan also
scanned the wheel's grip: at ``mu = 0.1`` the first layer hardly moved.)

Every run shears for ``turns`` wheel turns (``duration = turns * 2 pi / Omega``; 3 turns:
``Omega t_end = 6 pi``) from a settled start, so a slower wheel runs longer; a run not steady
is continued from its last checkpoint by its own length, ``extend`` times at most
(:mod:`.runs`).  ``duration`` [s], when given, replaces ``turns`` for every run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields as dc_fields, replace
from typing import Any, Callable

import numpy as np

from lammpsgran.converters import (Converter, Either, Integer, Invalid, Keyword, ListOf,
                                   Real, Registered, Text, in_range, positive_real)
from lammpsgran.errors import InputError

SCENE = "couette"
EXPERIMENT_SCENE = "couette-howell"
MU_SEED = 0.28                 # the seed report's friction: the rate groups run at it
FRACTION_RANGE = (0.05, 0.88)
DUMP_SET = ("run.dump.precision=9",)   # 9 digits are plenty for the analyses; halves the dumps
G2_FRAMES = 3                  # frames rendered per run for G^2 (each a full elastic solve)
ROLES = ("rate", "friction", "experiment")

# --quick: a smaller cell and short runs, for tests and a first look (~270 disks each): two
# replicas, a decade of wheel speed, one slow wheel, one more friction, the experiment's cell
QUICK_SET = ("domain.outer_radius=0.09", "run.dump_every=200", "run.dt_rule=flow")
QUICK_EXPERIMENT_SET = ("run.dump_every=40",)


class StudyOptionError(InputError):
    """An invalid study option: ``key`` is the flag (``--fractions``), ``value`` what was
    given, ``allowed`` what would be accepted.  The command line exits 2 on it."""

    @property
    def name(self) -> str:
        """The flag the error is about (``key``): what the command line names."""
        return self.key


# ------------------------------------------------------------------- text -> value parsers
def fractions_text(text: str) -> list[float]:
    """``"0.74:0.82:7"`` (START:STOP:COUNT, inclusive) or ``"0.76,0.8"``."""
    text = str(text).strip()
    try:
        if text.count(":") == 2:
            lo, hi, n = text.split(":")
            n = int(n)
            if n < 1:
                raise ValueError
            return [float(lo)] if n == 1 else [round(float(v), 6) for v in
                                               np.linspace(float(lo), float(hi), n)]
        vals = [float(v) for v in text.split(",") if v.strip()]
        if not vals:
            raise ValueError
        return vals
    except ValueError:
        raise Invalid("START:STOP:COUNT (e.g. 0.74:0.82:7) or a comma list "
                      "(e.g. 0.76,0.8)") from None


def numbers_text(text: str) -> list[float]:
    """``"1,3,10"``: a comma list of numbers."""
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        vals = []
    if not vals:
        raise Invalid("a comma list of numbers, e.g. 1,3,10")
    return vals


def _number(text: str, check: Converter):
    """Command-line text as the number ``check`` (a Real or an Integer) takes."""
    try:
        return int(text) if isinstance(check, Integer) else float(text)
    except ValueError:
        raise Invalid(check.phrase if isinstance(check, Integer)
                      else check._typed()) from None


def words_or(parse: Callable, *words: str) -> Callable:
    """A parser that passes ``words`` ("none", "all") through and hands the rest to
    ``parse``."""
    def inner(text: str):
        t = str(text).strip().lower()
        return t if t in words else parse(text)
    return inner


def keyed_items(text: str, key: Callable, value: Callable, phrase: str) -> dict:
    """``"K=V;K=V"`` as ``{key(K): value(V)}``; a key or value its converter refuses with
    ValueError raises :class:`~lammpsgran.converters.Invalid` with ``phrase`` (the converters'
    own Invalid, e.g. :func:`fractions_text`'s, passes through)."""
    out = {}
    for item in str(text).strip().split(";"):
        k_text, _, v_text = item.partition("=")
        try:
            out[key(k_text)] = value(v_text)
        except ValueError:
            raise Invalid(phrase) from None
    return out


def scan_text(text: str) -> dict:
    """``"0.1,0.5"`` (each friction over ``fractions``) or ``"0.1=0.8:0.85:6;0.5=0.78,0.8"``
    (``MU=FRACTIONS`` items separated by ``;``), or ``"none"``."""
    text = str(text).strip()
    if text.lower() == "none":
        return {}
    phrase = ("frictions as a comma list (0.1,0.5,0.8,1) or MU=FRACTIONS items separated "
              "by ';' (0.1=0.8:0.85:6;0.5=0.78,0.8), or none")
    if "=" not in text:
        return keyed_items(text.replace(",", ";"), float, lambda v: None, phrase)
    return keyed_items(text, float, lambda v: fractions_text(v) if v.strip() else None,
                       phrase)


# ---------------------------------------------------------------------------- converters
FRACTION = in_range(*FRACTION_RANGE)
FRACTIONS = ListOf(item=FRACTION, max_len=100)
SPEED = positive_real(1000.0).with_unit("rad/s")
SPEEDS = ListOf(item=positive_real(1000.0), max_len=20, unit="rad/s")
REPLICAS = Integer(lo=1, hi=100)


def slow_text(text: str):
    """``"0.825,0.8275"`` (every slow wheel over these fractions) or
    ``"0.3=0.825,0.8275;0.1=0.8275"`` (``OMEGA=FRACTIONS`` items separated by ``;``: each
    slow wheel its own, so the slowest and dearest can run at the densest fraction only)."""
    text = str(text).strip()
    if "=" not in text:
        return fractions_text(text)
    return keyed_items(text, float, fractions_text,
                       "packing fractions as a comma list (0.825,0.8275) or OMEGA=FRACTIONS "
                       "items separated by ';' (0.3=0.825,0.8275;0.1=0.8275)")


def seeds_text(text: str) -> dict:
    """``"friction_mu0.1_omega3=5;rate_mu0.28_omega0.03=2"``: ``GROUP=N`` items separated by
    ``;`` (the groups' names as ``--plan`` prints them), or ``"none"``."""
    text = str(text).strip()
    if text.lower() == "none":
        return {}
    return keyed_items(text, str.strip, int,
                       "GROUP=N items separated by ';' (friction_mu0.1_omega3=5), or none")


@dataclass(frozen=True)
class GroupSeeds(Converter):
    """``{group name: replicas}``: groups that take more (or fewer) replicas than their
    default (``seeds``; ``experiment_seeds`` for the experiment's cell).  :func:`define`
    checks that each name is a group of the design."""

    unit: str = ""
    pytype = dict
    type_name = "table of group -> replicas"

    @property
    def phrase(self) -> str:
        """What is allowed, as an error message says it."""
        return ("a table of the design's groups (as --plan names them), each with a "
                "replica count in [1, 100] (on the command line: friction_mu0.1_omega3=5, "
                "or none)")

    def convert(self, value: Any) -> dict:
        """A checked ``{name: replicas}``; raises :class:`~lammpsgran.converters.Invalid`
        naming the bad entry."""
        if not isinstance(value, dict) or len(value) > 50:
            raise Invalid(self.phrase)
        out = {}
        for name, n in value.items():
            if not isinstance(name, str) or not name:
                raise Invalid(self.phrase, name)
            try:
                out[name] = REPLICAS.convert(n)
            except Invalid:
                raise Invalid(self.phrase, n, f"[{name!r}]") from None
        return out


@dataclass(frozen=True)
class SlowFractions(Converter):
    """The slow wheels' packing fractions: one list for every slow wheel, or
    ``{omega: fractions}`` (each slow wheel its own; :func:`define` checks that the wheels
    are those of ``slow_omegas``)."""

    unit: str = ""
    pytype = (list, dict)
    type_name = "packing fractions, or a table of wheel speed -> packing fractions"

    @property
    def phrase(self) -> str:
        """What is allowed, as an error message says it."""
        return (f"{FRACTIONS.phrase}, or a table of slow wheel speeds [rad/s] each with its "
                "own (on the command line: 0.825,0.8275 or 0.3=0.825,0.8275;0.1=0.8275)")

    def convert(self, value: Any):
        """A checked list of fractions, or ``{omega: fractions}``; raises
        :class:`~lammpsgran.converters.Invalid` naming the bad wheel or fraction."""
        if isinstance(value, dict):
            if not value or len(value) > 20:
                raise Invalid(self.phrase)
            out = {}
            for w, fr in value.items():
                try:
                    speed = SPEED.convert(w)
                except Invalid:
                    raise Invalid(self.phrase, w, f"[{w!r}]") from None
                try:
                    out[speed] = FRACTIONS.convert(list(fr))
                except (Invalid, TypeError):
                    raise Invalid(FRACTIONS.phrase, fr, f"[{w!r}]") from None
            return out
        try:
            return FRACTIONS.convert(value)
        except Invalid:
            raise Invalid(self.phrase) from None


@dataclass(frozen=True)
class FrictionScan(Converter):
    """``{mu: fractions or None}``: frictions in [0, 10], each with its own packing fractions
    (None: the study's ``fractions``)."""

    unit: str = ""
    pytype = dict
    type_name = "table of friction -> packing fractions"

    @property
    def phrase(self) -> str:
        return (f"a table of frictions in [0, 10], each with None or {FRACTIONS.phrase} "
                "(on the command line: 0.1=0.8:0.85:6;0.5=0.78,0.8, or none)")

    def convert(self, value: Any) -> dict:
        if not isinstance(value, dict) or len(value) > 20:
            raise Invalid(self.phrase)
        out = {}
        for mu, fr in value.items():
            try:
                m = in_range(0.0, 10.0, coerce=True).convert(mu)
            except Invalid:
                raise Invalid(self.phrase, mu, f"[{mu!r}]") from None
            try:
                out[m] = None if fr is None else FRACTIONS.convert(list(fr))
            except (Invalid, TypeError):
                raise Invalid(FRACTIONS.phrase, fr, f"[{mu!r}]") from None
        return out


@dataclass(frozen=True)
class Overrides(Converter):
    """``KEY=VALUE`` strings for every run (the scene checks each when the study loads its
    groups)."""

    unit: str = ""
    pytype = list
    type_name = "list of KEY=VALUE strings"
    phrase = "a list of KEY=VALUE strings (scene overrides)"

    def convert(self, value: Any) -> list:
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            raise Invalid(self.phrase)
        for i, v in enumerate(value):
            if not isinstance(v, str) or "=" not in v:
                raise Invalid(self.phrase, v, f"[{i}]")
            key = v.split("=", 1)[0].strip()
            if key in STUDY_KEYS:
                raise Invalid(f"a key the study does not set itself ({key} is set by "
                              f"{STUDY_KEYS[key]})", v, f"[{i}]")
        return list(value)


# the scene keys the study's design sets, and the option that sets each
STUDY_KEYS = {"contact.mu": "--mus (mu = 0.28 in the rate groups)",
              "walls.contact.mu": "--wall-mu", "walls.inner_omega": "--omegas, "
              "--slow-omegas, --scan-omega", "run.duration": "--turns or --duration",
              "run.steps": "--turns or --duration",
              "particles.packing_fraction": "--fractions and the other fraction options",
              "particles.count": "--fractions", "particles.seed": "--seeds"}
_UNSET = object()


@dataclass(frozen=True)
class Option:
    """One study option, declared once: ``name`` (the :class:`StudySpec` field), ``check``
    (its converter), ``default`` (None: not given), ``help``, ``quick`` (its ``--quick``
    value, when that differs), ``flag`` (default ``--name`` with dashes), ``parse`` (the
    command line's text to the value the converter checks), ``metavar``, ``none`` (the value
    may be None: "not given")."""

    name: str
    check: Converter
    default: Any
    help: str
    quick: Any = _UNSET
    flag: str = ""
    parse: Callable | None = None
    metavar: str = ""
    none: bool = False
    cli: bool = True

    @property
    def option(self) -> str:
        """The command-line flag: ``flag``, or ``--name`` with dashes for underscores."""
        return self.flag or "--" + self.name.replace("_", "-")

    @property
    def has_quick(self) -> bool:
        """Whether ``--quick`` gives this option a value of its own."""
        return self.quick is not _UNSET

    def default_for(self, quick: bool) -> Any:
        """The default, or with ``quick`` the ``--quick`` value where there is one."""
        return self.quick if (quick and self.quick is not _UNSET) else self.default

    def value(self, given: Any) -> Any:
        """The checked value of ``given`` (CLI text or a Python value), or raises
        :class:`StudyOptionError` naming the flag."""
        v = given
        try:
            if isinstance(v, str) and self.parse is not None:
                v = self.parse(v)
            elif isinstance(v, str) and isinstance(self.check, (Real, Integer)):
                v = _number(v, self.check)
            if v is None and self.none:
                return None
            return self.check.convert(v)
        except Invalid as exc:
            msg = f"must be {exc.phrase}" + (f" ({exc.detail})" if exc.detail else "")
            raise StudyOptionError(self.option + exc.suffix,
                                   exc.value if exc.suffix else given, msg) from None


def _engines():
    from lammpsgran.engines import ENGINE_NAMES
    return ENGINE_NAMES


def _default_engine():
    from lammpsgran.engines import DEFAULT_ENGINE
    return DEFAULT_ENGINE


# The default design (README, "The Couette study").  Packing fractions: steps of 0.01, then
# 0.005 across each friction's transition, up to 0.8275: the densest the cell packs within
# the packing limit (largest overlap 1% of a diameter; lammpsgran.setup.packing), above
# its frictionless jamming point (0.820-0.826, measured by compressing in place).
DEFAULT_FRACTIONS = "0.79,0.8,0.81,0.815,0.82,0.825,0.8275"
DEFAULT_SLOW_FRACTIONS = "0.825,0.8275"
DEFAULT_MUS = ("0.1=0.8,0.81,0.815,0.82,0.825,0.8275;"
               "0.5=0.78,0.79,0.8,0.805,0.81,0.815,0.82,0.8275;"
               "0.8=0.77,0.78,0.79,0.795,0.8,0.805,0.81,0.8275;"
               "1=0.77,0.78,0.79,0.795,0.8,0.805,0.81,0.8275")
DEFAULT_EXPERIMENT = "0.81,0.82,0.825,0.83,0.835"

OPTIONS: tuple[Option, ...] = (
    Option("fractions", FRACTIONS, fractions_text(DEFAULT_FRACTIONS),
           "packing fractions at the seed's friction (mu = 0.28) and every wheel speed of "
           "--omegas, START:STOP:COUNT or a comma list", quick=[0.76, 0.80],
           parse=fractions_text, metavar="PHIS"),
    Option("omegas", SPEEDS, [1.0, 3.0, 10.0],
           "wheel speeds [rad/s] at mu = 0.28 over --rate-fractions (a decade)",
           quick=[2.0, 20.0], parse=numbers_text, metavar="A,B,C"),
    Option("rate_fractions", Either(choice=Keyword(word="all"), number=FRACTIONS), "all",
           "packing fractions of the wheel speeds of --omegas other than --scan-omega "
           "('all': every one of --fractions, so the rate exponent is measured at each)",
           quick=[0.80], parse=words_or(fractions_text, "all"), metavar="PHIS"),
    Option("slow_omegas", Either(choice=Keyword(word="none"), number=SPEEDS),
           [0.3, 0.1, 0.03],
           "the slow wheels [rad/s] at mu = 0.28 over --slow-fractions (the regime's "
           "rate series: submitted last, the slowest last), or none", quick=[0.5],
           parse=words_or(numbers_text, "none"), metavar="A,B,C"),
    Option("slow_fractions", SlowFractions(), fractions_text(DEFAULT_SLOW_FRACTIONS),
           "packing fractions of the slow wheels (the densest): one comma list for every "
           "slow wheel, or OMEGA=FRACTIONS items separated by ';', each slow wheel its own "
           "(0.3=0.825,0.8275;0.1=0.8275)", quick=[0.80], parse=slow_text, metavar="PHIS"),
    Option("seeds", REPLICAS, 3, "replicas (independent packings) per point",
           quick=2, metavar="N"),
    Option("turns", positive_real(1000.0), 3.0,
           "wheel turns per run (3: Omega t_end = 6 pi); --duration replaces it",
           metavar="T"),
    Option("duration", positive_real(1e6), None,
           "seconds of shear per run instead of --turns", quick=0.2, none=True,
           metavar="S"),
    Option("extend", Integer(lo=0, hi=10), 3,
           "a run not steady is continued from its last checkpoint by its own length, up "
           "to N times (3: 3 turns, then 6, 9, 12)", quick=0, metavar="N"),
    Option("mus", FrictionScan(), scan_text(DEFAULT_MUS),
           "the friction scan of the grains at --scan-omega: MU=FRACTIONS items separated "
           "by ';', a comma list of frictions (each over --fractions), or none",
           quick={1.0: [0.80]}, parse=scan_text, metavar="SCAN"),
    Option("group_seeds", GroupSeeds(), {},
           "replicas of some groups instead of --seeds, GROUP=N items separated by ';', "
           "the names as --plan prints them (friction_mu0.1_omega3=5: more packings where "
           "a transition sits at the densest fraction the cell packs to; "
           "rate_mu0.28_omega0.03=2: fewer of the dearest wheel), or none",
           parse=seeds_text, metavar="GROUP=N"),
    Option("scan_omega", SPEED, 3.0, "the friction scan's wheel speed [rad/s]",
           quick=2.0, metavar="W"),
    Option("wall_mu", in_range(0.0, 10.0), 1.0,
           "the walls' and wheel's friction with the grains ([walls.contact] mu), the same "
           "in every group: the wheel's grip held fixed while the grains' friction varies",
           metavar="MU"),
    Option("experiment", Either(choice=Keyword(word="none"), number=FRACTIONS),
           fractions_text(DEFAULT_EXPERIMENT),
           "packing fractions of the experiment's cell (couette-howell), or none",
           quick=[0.80], flag="--experiment-fractions",
           parse=words_or(fractions_text, "none"), metavar="PHIS"),
    Option("experiment_seeds", REPLICAS, 2,
           "replicas per experiment-cell point", quick=1, metavar="N"),
    Option("experiment_duration", positive_real(1e6), None,
           "seconds of shear per experiment-cell run (default as --turns / --duration)",
           quick=0.04, none=True, metavar="S"),
    Option("g2_frames", Integer(lo=0, hi=100), G2_FRAMES,
           "frames per run rendered as photoelastic images for G^2", quick=1, metavar="N"),
    Option("note", Text(nonempty=False, max_len=1000), "",
           "one line for the page's design row: why this design (what the compute allowed, "
           "what was left out)", metavar="TEXT"),
    Option("engine", Registered(names=_engines), None, "the engine of every run",
           none=True, cli=False),
    Option("set", Overrides(), [], "an override for every run", cli=False),
)
OPTION = {o.name: o for o in OPTIONS}


# --------------------------------------------------------------------------- the design
@dataclass(frozen=True)
class Group:
    """One sweep of the study: a cell, a friction and a wheel speed over packing fractions,
    ``seeds`` replicas each, ``duration`` [s] of shear per run, the walls' friction
    ``wall_mu``."""

    name: str
    role: str
    scene: str
    mu: float
    omega: float
    fractions: tuple
    seeds: int
    duration: float
    wall_mu: float
    set: tuple = ()
    slow: bool = False           # a slow wheel of the rate series: submitted last

    @property
    def grid(self) -> dict:
        """The sweep's grid: ``{"particles.packing_fraction": [...]}``."""
        return {"particles.packing_fraction": list(self.fractions)}

    @property
    def overrides(self) -> list[str]:
        """Every run's scene overrides: the grains' and the walls' friction, the wheel speed,
        the run length, then the study's own (``set``: dump precision, ``--set``)."""
        return [f"contact.mu={self.mu!r}", f"walls.contact.mu={self.wall_mu!r}",
                f"walls.inner_omega={self.omega!r}", f"run.duration={self.duration!r}",
                *self.set]

    @property
    def runs(self) -> int:
        """How many runs the group asks for: fractions x replicas."""
        return len(self.fractions) * self.seeds

    @property
    def turns(self) -> float:
        """Wheel turns per run: ``|Omega| duration / 2 pi``."""
        return abs(self.omega) * self.duration / (2 * math.pi)


@dataclass
class StudySpec:
    """What the study runs (module docstring), as :func:`define` checked it."""

    fractions: list
    omegas: list
    rate_fractions: list | None = None   # None: every one of fractions
    slow_omegas: list = field(default_factory=list)
    slow_fractions: list | dict = field(default_factory=list)   # dict: {omega: fractions}
    seeds: int = 3
    turns: float | None = 3.0
    duration: float | None = None
    extend: int = 3
    mus: dict = field(default_factory=dict)
    group_seeds: dict = field(default_factory=dict)   # {group name: replicas}
    scan_omega: float = 3.0
    wall_mu: float = 1.0
    experiment: list = field(default_factory=list)
    experiment_seeds: int = 2
    experiment_duration: float | None = None
    g2_frames: int = G2_FRAMES
    note: str = ""
    engine: str = ""
    set: list = field(default_factory=list)
    quick: bool = False

    def run_length(self, omega: float) -> float:
        """Seconds of shear at wheel speed ``omega`` [rad/s]."""
        if self.duration is not None:
            return float(self.duration)
        return float(self.turns) * 2 * math.pi / abs(omega)

    def groups(self) -> list[Group]:
        """The study's sweeps in the order they are submitted (:func:`replica_plan` goes
        replica by replica on top): what the page needs most first -- the seed friction at
        ``scan_omega``, the experiment's cell, the other wheel speeds of ``omegas`` (the
        longest first), the friction scan -- and the slow wheels last, the slowest last, so
        that a study stopped at a deadline has everything but the slowest wheels."""
        base = (*DUMP_SET, *(QUICK_SET if self.quick else ()), *self.set)
        w0 = self.scan_omega

        def rate(w, fr, slow=False):
            return Group(f"rate_mu{MU_SEED:g}_omega{w:g}", "rate", SCENE, MU_SEED, w,
                         tuple(fr), self.seeds, self.run_length(w), self.wall_mu, base, slow)

        speeds = list(dict.fromkeys([w0, *self.omegas]))
        ranked = [(0, 0.0, rate(w0, self.fractions))]
        ranked += [(2, -self.run_length(w), rate(w, self.rate_fractions or self.fractions))
                   for w in speeds[1:]]
        ranked += [(3, 0.0, Group(f"friction_mu{mu:g}_omega{w0:g}", "friction", SCENE, mu, w0,
                                  tuple(fr or self.fractions), self.seeds,
                                  self.run_length(w0), self.wall_mu, base))
                   for mu, fr in self.mus.items() if mu != MU_SEED]
        ranked += [(4, 1.0 / w, rate(w, self.slow_fractions_at(w), slow=True))
                   for w in self.slow_omegas if w not in speeds]
        if self.experiment:
            w_exp = experiment_omega(w0, self.set)
            dur = (self.experiment_duration if self.experiment_duration is not None
                   else self.run_length(w_exp))
            # its own cell (no --set domain.*) and, in --quick, its own frame interval
            own = tuple(s for s in base if not s.startswith("domain.")
                        and not (self.quick and s.startswith("run.dump_every")))
            own += QUICK_EXPERIMENT_SET if self.quick else ()
            ranked.append((1, 0.0, Group(f"experiment_mu{MU_SEED:g}_omega{w_exp:.4g}",
                                         "experiment", EXPERIMENT_SCENE, MU_SEED, w_exp,
                                         tuple(self.experiment), self.experiment_seeds,
                                         float(dur), self.wall_mu, own)))
        return [replace(g, seeds=self.group_seeds.get(g.name, g.seeds))
                for *_, g in sorted(ranked, key=lambda item: item[:2])]

    def slow_fractions_at(self, omega: float) -> list:
        """The packing fractions of the slow wheel ``omega`` [rad/s]."""
        if isinstance(self.slow_fractions, dict):
            return list(self.slow_fractions[omega])
        return list(self.slow_fractions)

    @property
    def n_runs(self) -> int:
        """How many runs the whole study asks for (every group's :attr:`Group.runs`)."""
        return sum(g.runs for g in self.groups())

    def as_dict(self) -> dict:
        """The spec as a plain dict of its fields (``study.json``'s ``spec``)."""
        return {f.name: getattr(self, f.name) for f in dc_fields(self)}


def _radius(scene: str, key: str, overrides=()) -> float:
    from lammpsgran.scene import load_scene
    return float(getattr(load_scene(scene, list(overrides)).domain, key))


def experiment_omega(scan_omega: float, overrides=()) -> float:
    """The experiment cell's wheel speed [rad/s]: the rim speed ``Omega R_i`` of the scaled
    cell at ``scan_omega``, so that both cells shear their first layer alike."""
    scaled = [s for s in overrides if s.startswith("domain.inner_radius")]
    r_scaled = _radius(SCENE, "inner_radius", scaled)
    return scan_omega * r_scaled / _radius(EXPERIMENT_SCENE, "inner_radius")


def define(*, quick: bool = False, **given) -> StudySpec:
    """A validated :class:`StudySpec`.  ``given``: options by name (:data:`OPTIONS`), each a
    Python value or its command-line text (``fractions="0.79:0.83:5"``, ``mus="none"``);
    a missing or None option takes its default (``quick``: the ``--quick`` design's).
    Raises :class:`StudyOptionError` (flag, value, what is allowed) for the first bad option
    and for a scene override or a design the scenes refuse -- before anything runs."""
    unknown = sorted(set(given) - set(OPTION))
    if unknown:
        raise StudyOptionError(unknown[0], given[unknown[0]],
                               "an option of the study: " + ", ".join(OPTION))
    vals = {}
    for opt in OPTIONS:
        v = given.get(opt.name)
        vals[opt.name] = opt.default_for(quick) if v is None else opt.value(v)
        if v is None and vals[opt.name] is not None and opt.name not in ("set",):
            vals[opt.name] = opt.value(vals[opt.name])       # defaults pass the same check
    if vals["engine"] is None:
        vals["engine"] = _default_engine()
    if vals["rate_fractions"] == "all":
        vals["rate_fractions"] = None
    for k in ("slow_omegas", "experiment"):
        if vals[k] == "none":
            vals[k] = []
    if vals["duration"] is not None:
        vals["turns"] = None
    _check_slow_table(vals["slow_omegas"], vals["slow_fractions"], given.get("slow_fractions"))
    spec = StudySpec(quick=quick, **vals)
    names = [g.name for g in spec.groups()]
    odd = [n for n in spec.group_seeds if n not in names]
    if odd:
        raise StudyOptionError("--group-seeds", given.get("group_seeds", spec.group_seeds),
                               f"groups of the design ({', '.join(names)}): {odd[0]!r} is "
                               "not one")
    check_scenes(spec)
    return spec


def _check_slow_table(omegas: list, table, given) -> None:
    """A ``--slow-fractions`` table names exactly the wheels of ``--slow-omegas``."""
    if not isinstance(table, dict):
        return
    named, slow = set(table), set(omegas)
    if named != slow:
        odd = sorted(named - slow) or sorted(slow - named)
        what = ("a wheel not among --slow-omegas" if named - slow
                else "no fractions for a wheel of --slow-omegas")
        raise StudyOptionError("--slow-fractions", given if given is not None else table,
                               f"a list for every slow wheel, or one OMEGA=FRACTIONS item for "
                               f"each of --slow-omegas ({', '.join(f'{w:g}' for w in omegas) or 'none'}):"
                               f" {what}, {odd[0]:g}")


def check_scenes(spec: StudySpec) -> None:
    """Every group's first and last packing fraction loads as a scene with the group's
    overrides (a bad ``--set`` key or value, or a design the schema refuses, is an error
    now, not on a worker).  Raises :class:`StudyOptionError` naming ``--set``."""
    from lammpsgran.errors import SceneError
    from lammpsgran.scene import load_scene
    for g in spec.groups():
        for phi in {g.fractions[0], g.fractions[-1]}:
            try:
                load_scene(g.scene, [*g.overrides, f"particles.packing_fraction={phi!r}"])
            except SceneError as exc:
                raise StudyOptionError(f"--set {exc.key}" if any(exc.key.split(".")[-1] in s
                                                                  for s in spec.set)
                                       else f"{g.name}: {exc.key}", exc.value,
                                       exc.allowed) from None


def base_seed(scene: str) -> int:
    """The scene's ``particles.seed``: replica k of a group runs at base + k."""
    from lammpsgran.scene import load_scene
    return int(load_scene(scene).particles.seed)


def replica_plan(groups) -> list[tuple]:
    """``(group, seed)`` sweeps in the order they are submitted: replica by replica (every
    group's first packing, then every group's second, ...), each pass in the groups'
    order -- except the slow wheels (``Group.slow``), which come after every other sweep,
    one wheel speed after the other (the slowest last), replica by replica.  A study stopped before
    the end then has every point with as many replicas as possible, and every wheel speed
    but the slowest."""
    bases = {g.scene: base_seed(g.scene) for g in groups}
    plan = []
    for part in ([g for g in groups if not g.slow], *([g] for g in groups if g.slow)):
        for k in range(max((g.seeds for g in part), default=0)):
            plan += [(g, bases[g.scene] + k) for g in part if k < g.seeds]
    return plan


def describe_plan(spec: StudySpec) -> str:
    """The study's groups (what each runs) and the order its sweeps are submitted in."""
    groups = spec.groups()
    lines = [f"study couette: {sum(g.runs for g in groups)} runs in {len(groups)} groups; "
             f"the walls' friction {spec.wall_mu:g} in every group"]
    for g in groups:
        lines.append(f"  {g.name:<34} {g.scene:<15} mu = {g.mu:<4g} Omega = {g.omega:<6.4g} "
                     f"{len(g.fractions)} fraction{'s' if len(g.fractions) != 1 else ''} "
                     f"({', '.join(f'{v:g}' for v in g.fractions)})"
                     f" x {g.seeds} replicas, {g.duration:.4g} s ({g.turns:.3g} turns) each")
    if spec.extend:
        lines.append(f"a run not steady is continued by its own length, {spec.extend} "
                     f"time{'s' if spec.extend != 1 else ''} at most")
    order = replica_plan(groups)
    lines.append("submitted replica by replica: " + ", ".join(
        f"{g.name}/seed{s}" for g, s in order))
    return "\n".join(lines)


def expected_points(groups) -> list[dict]:
    """Every run the study asks for: group, role, scene, mu, omega, packing fraction, seed."""
    return [{"group": g.name, "role": g.role, "scene": g.scene, "mu": g.mu, "omega": g.omega,
             "phi": float(phi), "seed": seed}
            for g, seed in replica_plan(groups) for phi in g.fractions]
