"""The rules across keys, the checks a single field cannot express (an annulus's radii in
order, the walls' and the particles' disk counts, every listed disk inside the domain, the LJ
cutoff, a run's length in steps, the dump's columns): :data:`RULES` and ``rules_of``, with the
counts they rest on (``wall_disk_count``, ``disk_count``, ``check_run_length``)."""

from __future__ import annotations

import math

from lammpsgran.laws import law_class
from lammpsgran.rundir.format import DUMP_PAIRED, DUMP_REQUIRED

from lammpsgran.converters import fmt
from .dsl import Rule
from lammpsgran.errors import SceneError
from lammpsgran.laws.params import MAX_CUTOFF_SIGMA

from .limits import HEX_PACKING, MAX_DISKS, MAX_SPEED, MAX_STEPS, MAX_WALL_DISKS


def _rule_annulus(s, raw):
    d = s.domain
    if d.shape == "annulus" and d.outer_radius <= d.inner_radius:
        raise SceneError("domain.outer_radius", d.outer_radius,
                         f"must be > domain.inner_radius = {fmt(d.inner_radius)}")


def _rule_wall_kind(s, raw):
    shape, kind = s.domain.shape, s.walls.kind
    if shape == "open" and kind != "none":
        raise SceneError("walls.kind", kind, "domain.shape = 'open' has no walls; use 'none'")
    if shape == "annulus" and kind != "ghost":
        raise SceneError("walls.kind", kind, "an annulus needs its ghost-disk rings: 'ghost'")


def _rule_wheel(s, raw):
    w, d = s.walls.inner_omega, s.domain
    if w and d.shape != "annulus":
        raise SceneError("walls.inner_omega", w,
                         "only an annulus has a rotating inner wheel; must be 0 here")
    if w and abs(w) * d.inner_radius > MAX_SPEED:
        raise SceneError("walls.inner_omega", w, f"the wheel's rim would move at "
                         f"{fmt(abs(w) * d.inner_radius)} m/s; at most {fmt(MAX_SPEED)} m/s "
                         f"(|inner_omega| <= {fmt(MAX_SPEED / d.inner_radius)} rad/s here)")


def wall_disk_count(s) -> int:
    """How many ghost disks the walls take (as :mod:`lammpsgran.setup.packing` places them)."""
    d, w = s.domain, s.walls
    if w.kind != "ghost" or d.shape == "open":
        return 0
    dw = s.wall_diameter
    step = w.spacing_ratio * dw
    if d.shape == "annulus":
        n = sum(max(3.0, 2 * math.pi * r / step)
                for r in (d.inner_radius - 0.5 * dw, d.outer_radius + 0.5 * dw))
    else:
        n = 2 * ((d.width + dw) / step + (d.height + dw) / step)
    # counted in floats first: a denormal diameter makes the quotients overflow to inf
    if not n < 4 * MAX_WALL_DISKS:
        return 4 * MAX_WALL_DISKS
    if d.shape == "annulus":
        return sum(max(3, math.ceil(2 * math.pi * r / step))
                   for r in (d.inner_radius - 0.5 * dw, d.outer_radius + 0.5 * dw))
    return 2 * (math.ceil((d.width + dw) / step) + math.ceil((d.height + dw) / step))


def _rule_wall_count(s, raw):
    n = wall_disk_count(s)
    if n > MAX_WALL_DISKS:
        many = f"over {4 * MAX_WALL_DISKS}" if n >= 4 * MAX_WALL_DISKS else str(n)
        raise SceneError("walls.diameter", s.wall_diameter,
                         f"the walls would take {many} ghost disks of this diameter and spacing "
                         f"(at most {MAX_WALL_DISKS}); use larger wall disks or a smaller domain")


def _rule_fractions(s, raw):
    p = s.particles
    if len(p.fractions) != len(p.diameters):
        raise SceneError("particles.fractions", p.fractions,
                         f"needs one fraction per diameter ({len(p.diameters)} diameters)")
    if abs(sum(p.fractions) - 1.0) > 1e-9:
        raise SceneError("particles.fractions", p.fractions,
                         f"must sum to 1 (they sum to {sum(p.fractions):.6g})")


def disk_count(s) -> int:
    """Free disks the scene asks for: the list, the count, or what the packing fraction gives
    in the domain (as :func:`lammpsgran.setup.packing.generate_packing` rounds it)."""
    p = s.particles
    if p.list:
        return len(p.list)
    if p.packing_fraction:
        mean_area = sum(f * math.pi * (0.5 * d) ** 2 for f, d in zip(p.fractions, p.diameters))
        return round(p.packing_fraction * s.domain.area / mean_area)
    return p.count


def _rule_disk_count(s, raw):
    p = s.particles
    if p.packing_fraction:
        n = disk_count(s)
        if n > MAX_DISKS:
            raise SceneError("particles.packing_fraction", p.packing_fraction,
                             f"gives {n} disks in this domain; at most {MAX_DISKS} are allowed "
                             "(use larger disks or a smaller domain)")
    elif p.count and not p.list:
        area = sum(f * math.pi * (0.5 * d) ** 2 for f, d in zip(p.fractions, p.diameters))
        phi = area * p.count / s.domain.area
        if phi >= HEX_PACKING:
            raise SceneError("particles.count", p.count,
                             f"{p.count} disks cover {phi:.3f} of the domain; no packing "
                             f"exceeds {HEX_PACKING:.4f}")


def _rule_room(s, raw):
    """Disks placed at random need room: the largest fits across the domain."""
    p, d = s.particles, s.domain
    if p.list or not (p.count or p.packing_fraction):
        return
    dmax = max(p.diameters)
    if d.shape == "annulus":
        key, room = "domain.outer_radius", d.outer_radius - d.inner_radius
    else:
        key, room = min((("domain.width", d.width), ("domain.height", d.height)),
                        key=lambda kv: kv[1])
    if room <= dmax:
        raise SceneError(key, getattr(d, key.split(".")[1]),
                         f"leaves {fmt(room)} m across the domain, no room for a disk of "
                         f"particles.diameters {fmt(dmax)} m (it needs more than that)")


def _rule_fit(s, raw):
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
            raise SceneError(f"particles.list[{i}]", {"x": q.x, "y": q.y},
                             "outside the domain: " + where)


def _rule_cutoff(s, raw):
    c = s.contact
    if "cutoff" not in law_class(c.model).recorded():
        return
    if c.cutoff <= 2 ** (1 / 6) * c.sigma * 0.5:
        raise SceneError("contact.cutoff", c.cutoff,
                         f"must exceed 0.56 sigma = {0.56 * c.sigma:.4g} m or no force acts")
    if c.cutoff > MAX_CUTOFF_SIGMA * c.sigma:
        raise SceneError("contact.cutoff", c.cutoff,
                         f"must be at most {fmt(MAX_CUTOFF_SIGMA)} sigma = "
                         f"{MAX_CUTOFF_SIGMA * c.sigma:.4g} m (beyond it every pair is a "
                         "neighbour)")


def _rule_material(s, raw):
    cls = law_class(s.contact.model)
    need = [p.name for p in cls.parameters if p.table == "material" and p.record]
    if need and not s.contact.material:
        example = " ".join(f"--set contact.material.{k}={v!r}"
                           for k, v in cls.example.get("material", {}).items())
        raise SceneError("contact.material", {}, f"is required by {cls.name!r}, whose "
                         f"parameters it holds ({', '.join(need)}): a [contact.material] table"
                         + (f", or e.g. {example}" if example else ""))


def check_run_length(s, dt: float, key: str = "run.duration") -> int:
    """Steps of a run at timestep ``dt`` [s], refused beyond :data:`MAX_STEPS`; for
    ``dt = "auto"`` the plan calls this once dt is known."""
    r = s.run
    if r.steps:
        return r.steps
    steps = max(1, round(r.duration / dt))
    if steps > MAX_STEPS:
        raise SceneError(key, r.duration,
                         f"is {steps:.3g} steps of dt = {fmt(dt)} s; one LAMMPS run takes at "
                         f"most {MAX_STEPS} steps (shorten it or raise dt)")
    return steps


def _rule_steps(s, raw):
    if s.run.duration and s.run.dt != "auto":
        check_run_length(s, s.run.dt)


def _rule_dump_columns(s, raw):
    cols = raw.get("columns", "all")   # checked by its field already; the table is being built
    if cols == "all":
        return
    missing = [c for c in DUMP_REQUIRED if c not in cols]
    if missing:
        raise SceneError("run.dump.columns", cols, "must include " + " ".join(DUMP_REQUIRED)
                         + " (missing " + " ".join(missing) + "; MDAnalysis needs x y z)")
    for a, b in DUMP_PAIRED:
        if (a in cols) != (b in cols):
            raise SceneError("run.dump.columns", cols,
                             f"give {a} and {b} together (half a vector is no use)")


RULES: tuple[Rule, ...] = (
    Rule("domain", "annulus: `outer_radius` > `inner_radius`.", _rule_annulus),
    Rule("walls", "`kind` is `\"none\"` for shape = open and `\"ghost\"` for an annulus.",
         _rule_wall_kind),
    Rule("walls", f"`inner_omega` is 0 unless shape = annulus; the wheel's rim speed "
         f"\\|inner_omega\\| inner_radius is at most {fmt(MAX_SPEED)} m/s.", _rule_wheel),
    Rule("walls", f"the walls take at most {MAX_WALL_DISKS} ghost disks.", _rule_wall_count),
    Rule("particles", "`fractions`: one per diameter, summing to 1.", _rule_fractions),
    Rule("particles", f"`count` disks cover less than {HEX_PACKING:.4f} of the domain (the "
         f"densest packing); `packing_fraction` gives at most {MAX_DISKS} disks.",
         _rule_disk_count),
    Rule("particles", "every disk of `list` lies inside the domain, clear of the walls.",
         _rule_fit),
    Rule("particles", "disks placed at random (`count`, `packing_fraction`) fit across the "
         "domain: its width, height, or ring width exceeds the largest diameter.",
         _rule_room),
    Rule("contact", f"lennard-jones: 0.56 sigma < `cutoff` <= {fmt(MAX_CUTOFF_SIGMA)} sigma.",
         _rule_cutoff),
    Rule("contact", "a law whose parameters are material constants (hertz-mindlin) needs "
         "`[contact.material]`.", _rule_material),
    Rule("run", f"`duration` / `dt` is at most {MAX_STEPS} steps (one LAMMPS `run`; checked "
         "when dt is known).", _rule_steps),
    Rule("run.dump", "`columns` include " + " ".join(DUMP_REQUIRED) + "; vx vy and fx fy go "
         "in pairs.", _rule_dump_columns),
)


def rules_of(section: str) -> tuple[Rule, ...]:
    return tuple(r for r in RULES if r.section == section)
