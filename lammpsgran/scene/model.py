"""Scenes: dataclasses, TOML loading, ``--set`` overrides and validation.

This is the one place input is checked.  Every problem raises :class:`SceneError`, whose
message names the key, the value and what is allowed; the command line turns it into exit
status 2 before any simulation starts.

Units are SI (m, kg, s).  Disks are 2D with a thickness: ``mass = density * pi r^2 * thickness``.
See ``DESIGN.md`` (scene schema) and the README for every key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from lammpsgran.laws import GRANULAR_MODELS as HOOKE_FAMILY
from lammpsgran.laws import MODELS, SEED_GAMMA_N, SEED_GAMMA_S, SEED_KN, SEED_MU


class SceneError(ValueError):
    """Invalid scene input: ``key`` is the dotted key, ``value`` the offending value."""

    def __init__(self, key: str, value: Any, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: {allowed}")


SPACINGS = {"gap": 1.75, "tangent": 1.0, "overlap": 0.5}   # centre distance / wall diameter
SHAPES = ("box", "annulus", "open")
WALL_KINDS = ("ghost", "none")
HEX_PACKING = math.pi / (2 * math.sqrt(3))                 # 0.9069, densest disk packing


# ---------------------------------------------------------------------------- converters
# Small reusable checks in the HOOMD-blue manner: each names the key, the value, the range.
def _real(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(key, value, "must be a number")
    if not math.isfinite(value):
        raise SceneError(key, value, "must be a finite number")
    return float(value)


def positive(key, value) -> float:
    v = _real(key, value)
    if v <= 0:
        raise SceneError(key, value, "must be > 0")
    return v


def nonnegative(key, value) -> float:
    v = _real(key, value)
    if v < 0:
        raise SceneError(key, value, "must be >= 0")
    return v


def real(key, value) -> float:
    return _real(key, value)


def positive_int(key, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SceneError(key, value, "must be a whole number >= 1")
    return int(value)


def nonnegative_int(key, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise SceneError(key, value, "must be a whole number >= 0")
    return int(value)


def one_of(*options: str) -> Callable[[str, Any], str]:
    def check(key, value) -> str:
        if value not in options:
            raise SceneError(key, value, "must be one of " + ", ".join(repr(o) for o in options))
        return value
    return check


def in_range(lo: float, hi: float, *, lo_open=False, hi_open=False):
    def check(key, value) -> float:
        v = _real(key, value)
        bad = (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi)
        if bad:
            lb, hb = "(" if lo_open else "[", ")" if hi_open else "]"
            raise SceneError(key, value, f"must be in {lb}{lo}, {hi}{hb}")
        return v
    return check


def _bool(key, value) -> bool:
    if not isinstance(value, bool):
        raise SceneError(key, value, "must be true or false")
    return value


def vector2(key, value) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(key, value, "must be a list of two numbers [x, y]")
    return (_real(f"{key}[0]", value[0]), _real(f"{key}[1]", value[1]))


def positive_list(key, value) -> list[float]:
    if not isinstance(value, (list, tuple)) or not value:
        raise SceneError(key, value, "must be a non-empty list of numbers > 0")
    return [positive(f"{key}[{i}]", v) for i, v in enumerate(value)]


def _table(key: str, value: Any, allowed: tuple[str, ...]) -> dict:
    if not isinstance(value, dict):
        raise SceneError(key, value, "must be a table")
    for k in value:
        if k not in allowed:
            raise SceneError(f"{key}.{k}" if key else k, value[k],
                             "unknown key; allowed keys: " + ", ".join(allowed))
    return value


# ---------------------------------------------------------------------------- dataclasses
@dataclass
class Domain:
    """``box``: interior ``[0, width] x [0, height]``; ``annulus``: centred at the origin
    between ``inner_radius`` and ``outer_radius``; ``open``: no walls, the simulation box is
    ``[0, width] x [0, height]`` and a disk that leaves it is lost."""

    shape: str = "box"
    width: float = 0.1
    height: float = 0.1
    inner_radius: float = 0.05
    outer_radius: float = 0.12

    @property
    def area(self) -> float:
        if self.shape == "annulus":
            return math.pi * (self.outer_radius**2 - self.inner_radius**2)
        return self.width * self.height


@dataclass
class Walls:
    """Ghost-disk walls (seed 2.3.2).  ``spacing`` is the centre distance of neighbouring wall
    disks over their diameter: ``gap`` = 1.75, ``tangent`` = 1, ``overlap`` = 0.5, or a number.
    ``diameter`` 0 means the mean particle diameter.  ``inner_omega`` [rad/s] turns the inner
    ring of an annulus (counter-clockwise positive)."""

    kind: str = "ghost"
    spacing: Any = "tangent"
    diameter: float = 0.0
    inner_omega: float = 0.0

    @property
    def spacing_ratio(self) -> float:
        return SPACINGS[self.spacing] if isinstance(self.spacing, str) else float(self.spacing)


@dataclass
class Particle:
    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    omega: float = 0.0
    diameter: float = 0.0
    fixed: bool = False      # pinned in place: a frozen disk (role WALL), e.g. lj-pair


@dataclass
class Particles:
    """Either ``count`` or ``packing_fraction`` (of the domain area) of disks drawn with number
    ``fractions`` of ``diameters``, or an explicit ``list``.  ``speed`` is the initial rms
    speed [m/s]; ``seed`` makes placement and velocities reproducible."""

    count: int = 0
    packing_fraction: float = 0.0
    diameters: list = field(default_factory=lambda: [0.008])
    fractions: list = field(default_factory=lambda: [1.0])
    density: float = 1200.0
    thickness: float = 0.003
    seed: int = 1
    speed: float = 0.0
    list: list = field(default_factory=list)

    def mass_of(self, diameter: float) -> float:
        return self.density * math.pi * (0.5 * diameter) ** 2 * self.thickness


@dataclass
class Contact:
    """Contact law; see :mod:`lammpsgran.contact`.  ``kn``, ``kt`` [N/m]; ``gamma_n``,
    ``gamma_t`` [1/s]; ``mu`` [-]; LJ ``epsilon`` [J], ``sigma`` and ``cutoff`` [m] (0 means
    the mean diameter and 2.5 sigma).  ``kt`` 0 means 2/7 kn (LAMMPS's NULL)."""

    model: str = "hooke"
    kn: float = SEED_KN
    kt: float = 0.0
    gamma_n: float = SEED_GAMMA_N
    gamma_t: float = SEED_GAMMA_S
    mu: float = SEED_MU
    epsilon: float = 1e-4
    sigma: float = 0.0
    cutoff: float = 0.0
    material: dict = field(default_factory=dict)


@dataclass
class Run:
    """``dt`` [s] or ``"auto"``; ``steps`` or ``duration`` [s]; ``dump_every`` steps (0: about
    100 frames); ``gravity`` [m/s^2]; ``accuracy``: the error ``dt = "auto"`` must meet;
    ``checkpoint_every``: steps between restart checkpoints, ``"auto"`` or 0 (none), see
    :func:`lammpsgran.rundir.checkpoint.interval`."""

    dt: Any = "auto"
    steps: int = 0
    duration: float = 0.0
    dump_every: int = 0
    gravity: tuple = (0.0, 0.0)
    accuracy: float = 0.01
    checkpoint_every: Any = "auto"


@dataclass
class Scene:
    name: str = "scene"
    description: str = ""
    domain: Domain = field(default_factory=Domain)
    walls: Walls = field(default_factory=Walls)
    particles: Particles = field(default_factory=Particles)
    contact: Contact = field(default_factory=Contact)
    run: Run = field(default_factory=Run)

    # --------------------------------------------------------------- derived quantities
    @property
    def mean_diameter(self) -> float:
        p = self.particles
        if p.list:
            ds = [q.diameter for q in p.list]
            return sum(ds) / len(ds)
        return sum(d * f for d, f in zip(p.diameters, p.fractions))

    @property
    def wall_diameter(self) -> float:
        return self.walls.diameter or self.mean_diameter

    @property
    def gravity(self) -> tuple[float, float]:
        return tuple(self.run.gravity)

    def to_dict(self) -> dict:
        """The resolved scene: every default filled in, keys that do not apply left out, so
        that it loads back to the same scene."""
        d = asdict(self)
        d["run"]["gravity"] = list(self.run.gravity)
        drop = {"domain": ("width", "height") if self.domain.shape == "annulus"
                else ("inner_radius", "outer_radius"),
                "run": ("steps",) if self.run.duration else ("duration",)}
        p = self.particles
        drop["particles"] = tuple(k for k, used in (("list", bool(p.list)),
                                                    ("count", not p.list and not p.packing_fraction),
                                                    ("packing_fraction", bool(p.packing_fraction)))
                                  if not used)
        if self.contact.model == "lennard-jones":
            drop["contact"] = ("kn", "kt", "gamma_n", "gamma_t", "mu", "material")
        else:
            drop["contact"] = ("epsilon", "sigma", "cutoff") + (
                ("kn", "kt", "gamma_n") if self.contact.material else ("material",))
        if self.domain.shape == "open":
            drop["walls"] = ("spacing", "diameter", "inner_omega")
        for section, keys in drop.items():
            for k in keys:
                d[section].pop(k, None)
        return d

    def to_toml(self) -> str:
        import tomli_w
        return tomli_w.dumps(self.to_dict())


# ---------------------------------------------------------------------------- building
_TOP = ("name", "description", "domain", "walls", "particles", "contact", "run")
_DOMAIN = ("shape", "width", "height", "inner_radius", "outer_radius")
_WALLS = ("kind", "spacing", "diameter", "inner_omega")
_PARTICLES = ("count", "packing_fraction", "diameters", "fractions", "density", "thickness",
              "seed", "speed", "list")
_PARTICLE = ("x", "y", "vx", "vy", "omega", "diameter", "fixed")
_CONTACT = ("model", "kn", "kt", "gamma_n", "gamma_t", "mu", "epsilon", "sigma", "cutoff",
            "material")
_MATERIAL = ("youngs_modulus", "poisson_ratio", "restitution")
_RUN = ("dt", "steps", "duration", "dump_every", "gravity", "accuracy", "checkpoint_every")


def scene_from_dict(data: dict) -> Scene:
    """Validate a scene given as nested dicts (parsed TOML) and fill in defaults."""
    _table("", data, _TOP)
    s = Scene()
    if "name" in data:
        if not isinstance(data["name"], str) or not data["name"]:
            raise SceneError("name", data["name"], "must be a non-empty string")
        s.name = data["name"]
    if "description" in data:
        if not isinstance(data["description"], str):
            raise SceneError("description", data["description"], "must be a string")
        s.description = data["description"]
    _build_domain(s, _table("domain", data.get("domain", {}), _DOMAIN))
    _build_particles(s, _table("particles", data.get("particles", {}), _PARTICLES))
    _build_walls(s, _table("walls", data.get("walls", {}), _WALLS))
    _build_contact(s, _table("contact", data.get("contact", {}), _CONTACT))
    _build_run(s, _table("run", data.get("run", {}), _RUN))
    _check_fit(s)
    return s


def _build_domain(s: Scene, d: dict) -> None:
    dom = s.domain
    dom.shape = one_of(*SHAPES)("domain.shape", d.get("shape", dom.shape))
    if dom.shape == "annulus":
        for k in ("width", "height"):
            if k in d:
                raise SceneError(f"domain.{k}", d[k], "not used by shape = 'annulus'; give "
                                 "inner_radius and outer_radius")
        dom.inner_radius = positive("domain.inner_radius", d.get("inner_radius", dom.inner_radius))
        dom.outer_radius = positive("domain.outer_radius", d.get("outer_radius", dom.outer_radius))
        if dom.outer_radius <= dom.inner_radius:
            raise SceneError("domain.outer_radius", dom.outer_radius,
                             f"must be > domain.inner_radius = {dom.inner_radius}")
    else:
        for k in ("inner_radius", "outer_radius"):
            if k in d:
                raise SceneError(f"domain.{k}", d[k], f"not used by shape = {dom.shape!r}; "
                                 "give width and height")
        dom.width = positive("domain.width", d.get("width", dom.width))
        dom.height = positive("domain.height", d.get("height", dom.height))


def _build_particles(s: Scene, d: dict) -> None:
    p = s.particles
    p.density = positive("particles.density", d.get("density", p.density))
    p.thickness = positive("particles.thickness", d.get("thickness", p.thickness))
    p.seed = nonnegative_int("particles.seed", d.get("seed", p.seed))
    p.speed = nonnegative("particles.speed", d.get("speed", p.speed))
    p.diameters = positive_list("particles.diameters", d.get("diameters", p.diameters))
    if "fractions" in d:
        p.fractions = [in_range(0, 1)(f"particles.fractions[{i}]", f)
                       for i, f in enumerate(positive_list("particles.fractions", d["fractions"]))]
    elif len(p.diameters) != 1:
        p.fractions = [1.0 / len(p.diameters)] * len(p.diameters)
    else:
        p.fractions = [1.0]
    if len(p.fractions) != len(p.diameters):
        raise SceneError("particles.fractions", p.fractions,
                         f"needs one fraction per diameter ({len(p.diameters)} diameters)")
    if abs(sum(p.fractions) - 1.0) > 1e-9:
        raise SceneError("particles.fractions", p.fractions,
                         f"must sum to 1 (they sum to {sum(p.fractions):.6g})")
    given = [k for k in ("count", "packing_fraction", "list") if k in d]
    if len(given) > 1:
        raise SceneError(f"particles.{given[1]}", d[given[1]],
                         f"give only one of count, packing_fraction, list (also got {given[0]})")
    if "count" in d:
        p.count = nonnegative_int("particles.count", d["count"])
    elif "packing_fraction" in d:
        p.packing_fraction = in_range(0, HEX_PACKING, lo_open=True)(
            "particles.packing_fraction", d["packing_fraction"])
    elif "list" in d:
        if not isinstance(d["list"], list) or not d["list"]:
            raise SceneError("particles.list", d["list"], "must be a non-empty array of tables "
                             "[[particles.list]] with x, y (and vx, vy, omega, diameter)")
        for i, q in enumerate(d["list"]):
            key = f"particles.list[{i}]"
            _table(key, q, _PARTICLE)
            for req in ("x", "y"):
                if req not in q:
                    raise SceneError(f"{key}.{req}", None, "is required")
            p.list.append(Particle(
                x=real(f"{key}.x", q["x"]), y=real(f"{key}.y", q["y"]),
                vx=real(f"{key}.vx", q.get("vx", 0.0)), vy=real(f"{key}.vy", q.get("vy", 0.0)),
                omega=real(f"{key}.omega", q.get("omega", 0.0)),
                diameter=positive(f"{key}.diameter", q.get("diameter", p.diameters[0])),
                fixed=_bool(f"{key}.fixed", q.get("fixed", False))))
    else:
        p.count = 1


def _build_walls(s: Scene, d: dict) -> None:
    w = s.walls
    default_kind = "none" if s.domain.shape == "open" else "ghost"
    w.kind = one_of(*WALL_KINDS)("walls.kind", d.get("kind", default_kind))
    if s.domain.shape == "open" and w.kind != "none":
        raise SceneError("walls.kind", w.kind, "domain.shape = 'open' has no walls; use 'none'")
    if s.domain.shape == "annulus" and w.kind != "ghost":
        raise SceneError("walls.kind", w.kind, "an annulus needs its ghost-disk rings: 'ghost'")
    sp = d.get("spacing", w.spacing)
    if isinstance(sp, str):
        w.spacing = one_of(*SPACINGS)("walls.spacing", sp)
    else:
        w.spacing = in_range(0.05, 10.0)("walls.spacing", sp)
    w.diameter = nonnegative("walls.diameter", d.get("diameter", 0.0)) or s.mean_diameter
    w.inner_omega = real("walls.inner_omega", d.get("inner_omega", 0.0))
    if w.inner_omega and s.domain.shape != "annulus":
        raise SceneError("walls.inner_omega", w.inner_omega,
                         "only an annulus has a rotating inner wheel; must be 0 here")


def _build_contact(s: Scene, d: dict) -> None:
    c = s.contact
    c.model = one_of(*MODELS)("contact.model", d.get("model", c.model))
    lj_keys, hooke_keys = ("epsilon", "sigma", "cutoff"), ("kn", "kt", "gamma_n", "gamma_t",
                                                           "mu", "material")
    for k in d:
        if c.model == "lennard-jones" and k in hooke_keys:
            raise SceneError(f"contact.{k}", d[k], "not used by model = 'lennard-jones' "
                             "(it takes epsilon, sigma, cutoff)")
        if c.model != "lennard-jones" and k in lj_keys:
            raise SceneError(f"contact.{k}", d[k], f"not used by model = {c.model!r} "
                             "(it takes kn, kt, gamma_n, gamma_t, mu, material)")
    if c.model == "lennard-jones":
        c.epsilon = positive("contact.epsilon", d.get("epsilon", c.epsilon))
        c.sigma = positive("contact.sigma", d.get("sigma", s.mean_diameter))
        c.cutoff = positive("contact.cutoff", d.get("cutoff", 2.5 * c.sigma))
        if c.cutoff <= 2 ** (1 / 6) * c.sigma * 0.5:
            raise SceneError("contact.cutoff", c.cutoff,
                             f"must exceed 0.56 sigma = {0.56 * c.sigma:.4g} m or no force acts")
        c.kn = c.kt = c.gamma_n = c.gamma_t = c.mu = 0.0
        return
    c.epsilon = c.sigma = c.cutoff = 0.0
    if "material" in d:
        mat = _table("contact.material", d["material"], _MATERIAL)
        for k in _MATERIAL:
            if k not in mat:
                raise SceneError(f"contact.material.{k}", None,
                                 "is required (give youngs_modulus, poisson_ratio, restitution)")
        # material constants set kn, kt and gamma_n (lammpsgran.plan.make_law); values of
        # those keys beside a material table are superseded, so a built-in scene's defaults
        # can be replaced with --set contact.material={...}
        c.material = {
            "youngs_modulus": positive("contact.material.youngs_modulus", mat["youngs_modulus"]),
            "poisson_ratio": in_range(-1, 0.5, lo_open=True)(   # plane stress allows 1/2
                "contact.material.poisson_ratio", mat["poisson_ratio"]),
            "restitution": in_range(0, 1, lo_open=True)(
                "contact.material.restitution", mat["restitution"]),
        }
    c.kn = positive("contact.kn", d.get("kn", c.kn))
    c.kt = nonnegative("contact.kt", d.get("kt", 0.0)) or 2.0 / 7.0 * c.kn
    c.gamma_n = nonnegative("contact.gamma_n", d.get("gamma_n", c.gamma_n))
    c.gamma_t = nonnegative("contact.gamma_t", d.get("gamma_t", c.gamma_t))
    c.mu = nonnegative("contact.mu", d.get("mu", c.mu))
    if c.model not in HOOKE_FAMILY:  # pragma: no cover - guarded by one_of above
        raise SceneError("contact.model", c.model, "unknown")


def _build_run(s: Scene, d: dict) -> None:
    r = s.run
    dt = d.get("dt", "auto")
    if isinstance(dt, str):
        if dt != "auto":
            raise SceneError("run.dt", dt, "must be a number of seconds > 0 or \"auto\"")
        r.dt = "auto"
    else:
        r.dt = positive("run.dt", dt)
    if "steps" in d:
        r.steps = positive_int("run.steps", d["steps"])
    if "duration" in d:
        r.duration = positive("run.duration", d["duration"])
    if "steps" in d and "duration" in d:
        raise SceneError("run.duration", d["duration"], "give run.steps or run.duration, not both")
    if not r.steps and not r.duration:
        r.steps = 10000
    r.dump_every = nonnegative_int("run.dump_every", d.get("dump_every", 0))
    r.gravity = vector2("run.gravity", d.get("gravity", [0.0, 0.0]))
    r.accuracy = in_range(0, 1, lo_open=True)("run.accuracy", d.get("accuracy", r.accuracy))
    # run.checkpoint_every (issue 9): "auto" (about 20 checkpoints in runs of >= 20000
    # steps), 0 (none: the run cannot be resumed or extended) or a number of steps
    ck = d.get("checkpoint_every", "auto")
    if isinstance(ck, str):
        if ck != "auto":
            raise SceneError("run.checkpoint_every", ck,
                             "must be \"auto\", 0 (no checkpoints) or a whole number of steps")
        r.checkpoint_every = "auto"
    else:
        r.checkpoint_every = nonnegative_int("run.checkpoint_every", ck)


def _check_fit(s: Scene) -> None:
    """Particles given explicitly must lie inside the domain, clear of the walls."""
    dom = s.domain
    for i, q in enumerate(s.particles.list):
        r = 0.5 * q.diameter
        if dom.shape == "annulus":
            rho = math.hypot(q.x, q.y)
            ok = dom.inner_radius + r <= rho <= dom.outer_radius - r
            where = (f"a disk of radius {r:g} must have {dom.inner_radius + r:g} <= |(x, y)| <= "
                     f"{dom.outer_radius - r:g} (annulus centred at the origin)")
        else:
            ok = r <= q.x <= dom.width - r and r <= q.y <= dom.height - r
            where = (f"a disk of radius {r:g} must lie in [{r:g}, {dom.width - r:g}] x "
                     f"[{r:g}, {dom.height - r:g}]")
        if not ok:
            raise SceneError(f"particles.list[{i}]", {"x": q.x, "y": q.y}, "outside the domain: "
                             + where)
    if not s.particles.list and s.particles.count == 0 and s.particles.packing_fraction == 0:
        return
    if s.particles.list or s.particles.count == 0:
        return
    area = sum(s.particles.fractions[k] * math.pi * (0.5 * d) ** 2
               for k, d in enumerate(s.particles.diameters)) * s.particles.count
    phi = area / dom.area
    if phi >= HEX_PACKING:
        raise SceneError("particles.count", s.particles.count,
                         f"{s.particles.count} disks cover {phi:.3f} of the domain; no packing "
                         f"exceeds {HEX_PACKING:.4f}")


# ---------------------------------------------------------------------------- loading
def builtin_names() -> list[str]:
    files = resources.files("lammpsgran.scene") / "builtin"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    path = resources.files("lammpsgran.scene") / "builtin" / f"{name}.toml"
    if not path.is_file():
        raise SceneError("SCENE", name, "no such built-in scene or file; built-in scenes: "
                         + ", ".join(builtin_names()))
    return path.read_text()


def parse_override(item: str) -> tuple[list[str], Any]:
    """``contact.mu=0.5`` -> (["contact", "mu"], 0.5).  Values are TOML (``[0,-9.81]``,
    ``"gap"``); a bare word that is not TOML is taken as a string (``walls.spacing=gap``)."""
    if "=" not in item:
        raise SceneError("--set", item, "must be KEY=VALUE, e.g. contact.mu=0.5")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise SceneError("--set", item, "must be KEY=VALUE with a dotted key like run.steps")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


# Keys that exclude each other: overriding one replaces the scene's choice among them.
_ALTERNATIVES = [("run", ("steps", "duration")),
                 ("particles", ("count", "packing_fraction", "list"))]


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply dotted ``KEY=VALUE`` overrides to a parsed scene.  ``run.steps`` replaces the
    scene's ``run.duration`` (and back); ``particles.count``, ``packing_fraction`` and
    ``list`` replace each other likewise."""
    for item in overrides or []:
        path, value = parse_override(item)
        for section, keys in _ALTERNATIVES:
            if len(path) == 2 and path[0] == section and path[1] in keys:
                for k in keys:
                    if k != path[1] and isinstance(data.get(section), dict):
                        data[section].pop(k, None)
        node = data
        for part in path[:-1]:
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise SceneError(".".join(path), value, f"{part} is not a table")
            node = nxt
        node[path[-1]] = value
    return data


def scene_data(scene: str | Path | dict | Scene) -> dict:
    """The scene as nested dicts, not yet validated: parsed TOML of a built-in name or a path,
    a copy of a dict, or a Scene's resolved dict (safe to modify)."""
    import copy
    if isinstance(scene, Scene):
        return scene.to_dict()
    if isinstance(scene, dict):
        return copy.deepcopy(scene)
    path = Path(scene)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise SceneError("SCENE", str(scene), "file not found; give a built-in scene "
                             "name (" + ", ".join(builtin_names()) + ") or a .toml path")
        text = path.read_text()
    else:
        text = builtin_text(str(scene))
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError("SCENE", str(scene), f"is not valid TOML: {exc}") from None


def load_scene(scene: str | Path | dict | Scene, overrides: list[str] | None = None) -> Scene:
    """A validated :class:`Scene` from a built-in name, a TOML path, a dict or a Scene."""
    return scene_from_dict(apply_overrides(scene_data(scene), list(overrides or [])))
