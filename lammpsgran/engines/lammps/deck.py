"""Scene -> LAMMPS deck text (Jinja2 over ``templates/disks.lammps.j2``).

The template only formats values: every number is computed here, in Python, and written with
``repr`` so LAMMPS parses back exactly the doubles the NumPy engine uses.  Jinja2 runs with
``StrictUndefined``, so a missing value is an error, never a blank in a deck.

The deck contains only what the scene uses (the user's "model no more than a scene needs"):
no gravity fix without gravity; ``atom_style atomic`` and ``fix nve`` for Lennard-Jones (no
torque can arise); ``gran/hooke`` (no history) unless the law is Cundall-Strack; a freeze
group only when there are frozen walls; ``fix move`` only for a turning wheel; the neighbour
skin sized from the real interaction range.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.plan import Plan
from lammpsgran.setup.system import FREE, WALL, WHEEL, System, atom_types

RUN_MARKER = "# --- run ---"


def _f(x: float) -> str:
    """Shortest text that parses back to the same double."""
    return repr(float(x))


def choices(plan: Plan) -> list[dict]:
    """The cheaper forms the deck uses where the physics is the same, and why."""
    return plan.law.choices()


def skin(plan: Plan) -> tuple[float, float]:
    """(interaction range, skin) [m]."""
    s = plan.system
    if plan.law.is_granular:
        rng = 2 * float(s.radius.max())
        return rng, 0.25 * 2 * float(s.radius[s.role == FREE].min(initial=s.radius.min()))
    return plan.law.cutoff, 0.1 * plan.law.cutoff


def context(plan: Plan, flat_walls: bool = False) -> dict:
    from lammpsgran._version import __version__
    s, law, scene = plan.system, plan.law, plan.scene
    flat = None
    if flat_walls:
        if not (law.is_granular and scene.domain.shape == "box"):
            raise ValueError("flat walls replace the ghost disks of a box with a granular law")
        keep = s.role == FREE
        s = System(s.x[keep], s.v[keep], s.omega[keep], s.radius[keep], s.mass[keep],
                   s.role[keep], s.box)
        style = law.lammps_wall_style(plan.notes)
        flat = {"style": style, "width": _f(scene.domain.width), "height": _f(scene.domain.height)}
    types, table = atom_types(s)
    granular = law.is_granular
    atoms = [{"type": int(t), "x": _f(x), "y": _f(y)} for t, (x, y) in zip(types, s.x)]
    velocities = []
    for k in range(s.n):
        if s.role[k] == WALL:
            continue   # frozen walls rest
        # wheel disks too: fix move sets them from step 1 on, but step 0's forces (the run's
        # setup) already see the turning wheel, as the NumPy engine does
        vx, vy, om = s.v[k, 0], s.v[k, 1], s.omega[k]
        if vx or vy or (granular and om):
            velocities.append({"id": k + 1, "vx": _f(vx), "vy": _f(vy),
                               "omega_text": f" omega 0.0 0.0 {_f(om)}" if granular and om else ""})
    by_role = {r: [t["type"] for t in table if t["role"] == name]
               for r, name in ((FREE, "free"), (WALL, "wall"), (WHEEL, "wheel"))}
    gx, gy = plan.gravity
    g = math.hypot(gx, gy)
    rng, sk = skin(plan)
    wheel = {}
    if by_role[WHEEL]:
        w = s.wheel_omega
        wheel = {"wheel_omega": _f(w), "wheel_center": [_f(c) for c in s.wheel_center],
                 "wheel_axis": "1.0" if w > 0 else "-1.0", "wheel_period": _f(2 * math.pi / abs(w))}
    ps, comment = law.lammps_pair(plan.notes) if granular else ("", "")
    radius_expr = "+".join(f"(type=={t['type']})*{_f(t['radius'])}" for t in table)
    return {
        "name": scene.name, "description": scene.description, "version": __version__,
        "law_summary": law.summary(), "granular": granular,
        "n_free": int(np.sum(s.role == FREE)), "n_wall": int(np.sum(s.role == WALL)),
        "n_wheel": int(np.sum(s.role == WHEEL)),
        "box": dict(zip(("xlo", "xhi", "ylo", "yhi"), (_f(b) for b in s.box))),
        "types": [{"type": t["type"], "diameter": _f(2 * t["radius"]), "mass": _f(t["mass"])}
                  for t in table],
        "thickness": _f(scene.particles.thickness),
        "atoms": atoms, "velocities": velocities,
        "free_types": by_role[FREE], "wall_types": by_role[WALL], "wheel_types": by_role[WHEEL],
        "ghost_types": by_role[WALL] + by_role[WHEEL],
        "pair_style": ps, "pair_comment": comment,
        "epsilon": _f(law.epsilon), "sigma": _f(law.sigma), "cutoff": _f(law.cutoff),
        "interaction_range": f"{rng:.4g}", "skin": _f(sk),
        "dt": _f(plan.dt), "steps": plan.steps, "dump_every": plan.dump_every,
        "halt_every": max(1, min(plan.dump_every, 1000)),
        "gravity": ({"magnitude": _f(g), "x": _f(gx / g), "y": _f(gy / g), "gx": _f(gx),
                     "gy": _f(gy)} if g else None),
        "energy_limit": f"{plan.energy_limit:.6e}",
        "radius_expr": radius_expr,
        "rotation": law.has_torque, "no_torque_reason": law.no_torque_reason(),
        "flat_walls": flat,
        **wheel,
    }


def render(plan: Plan, flat_walls: bool = False) -> str:
    """The complete deck for ``plan``.  ``flat_walls``: a measurement variant of a box scene
    with ``fix wall/gran`` planes instead of ghost disks (LAMMPS only; different physics)."""
    from lammpsgran.jinja import render as render_template
    return render_template("disks.lammps.j2", **context(plan, flat_walls))


def split_run(deck: str) -> tuple[str, str]:
    """(setup, run) parts of a deck: the engine adds its progress hook between them."""
    head, sep, tail = deck.partition(RUN_MARKER)
    if not sep:
        raise ValueError("deck has no run marker line " + RUN_MARKER)
    return head, tail
