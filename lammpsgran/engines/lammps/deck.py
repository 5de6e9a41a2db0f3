"""Scene -> LAMMPS deck text (Jinja2 over ``templates/disks.lammps.j2``).

The template only formats values: every number is computed here, in Python, and written with
``repr`` so LAMMPS parses back exactly the doubles the NumPy engine uses.  Jinja2 runs with
``StrictUndefined``, so a missing value is an error, never a blank in a deck.

The deck contains only what the scene uses (the user's "model no more than a scene needs"):
no gravity fix without gravity; ``atom_style atomic`` and ``fix nve`` for a potential
(Lennard-Jones: no torque can arise); the pair lines of the law's LAMMPS rendering
(:mod:`.styles`: no history unless the law keeps one); a freeze group only when there are
frozen walls; ``fix move`` only for a turning wheel; the neighbour skin sized from the real
interaction range.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from lammpsgran.engines.lammps import styles
from lammpsgran.laws import ContactLaw
from lammpsgran.plan import Plan
from lammpsgran.setup.system import FREE, WALL, WHEEL, System, atom_types

if TYPE_CHECKING:
    from lammpsgran.engines.lammps.plugins import PluginStatus

RUN_MARKER = "# --- run ---"
DECK = "in.lammps"         # the deck in a run directory
DATA_FILE = "atoms.data"   # beside the deck; read_data reads it from the working directory


def _native_integrators():
    from lammpsgran.integrators.verlet import VelocityVerlet
    return {VelocityVerlet: "nve/sphere disc (nve without rotation)"}


#: the integrators LAMMPS runs natively (the deck's fix): velocity Verlet
NATIVE_INTEGRATORS = _native_integrators()


def _f(x: float) -> str:
    """Shortest text that parses back to the same double."""
    return repr(float(x))


def types_of(plan: Plan) -> styles.Types:
    """The free and ghost atom types of the plan's System (for per-type-pair lines)."""
    return styles.Types.of(atom_types(plan.system)[1])


def resolve_plugin(plan: Plan) -> "PluginStatus | None":
    """The lammpsgran pair-style library the plan's LAMMPS lines need (:mod:`.styles`), built
    at first need: its status, also kept in ``plan.notes["lammps_plugin"]`` (the manifest),
    with ``warning`` when LAMMPS must run a stock fallback; None when stock LAMMPS has the
    law.  What LAMMPS can run instead is recorded too (``plan.notes``, e.g. ciamarra's
    mapping), whether or not it is needed."""
    from lammpsgran.engines.lammps.plugins import PluginStatus
    style = styles.style_of(plan.law)
    plan.notes.update(style.notes(plan.law, plan.reference))
    name = styles.plugin_style(plan.law, plan.wall_law, types_of(plan))
    if not name:
        return None
    status = PluginStatus.of(plan.notes.get("lammps_plugin"))
    if status is None:
        from lammpsgran.engines.lammps import plugins
        status = plugins.ensure(name)
        warning = styles.render(plan.law, plan.wall_law, types_of(plan), status,
                                plan.reference)[2]
        status = dataclasses.replace(status, warning=warning)
        plan.notes["lammps_plugin"] = status.to_dict()
    return status


def laws_run(plan: Plan) -> tuple[ContactLaw, ContactLaw | None]:
    """The laws LAMMPS integrates for ``plan`` (the grains', the walls'): the plan's, unless
    the plugin style they need could not be built (ciamarra: its gran/hooke mapping)."""
    return styles.render(plan.law, plan.wall_law, types_of(plan), resolve_plugin(plan),
                         plan.reference)[1]


def choices(plan: Plan) -> list[dict]:
    """The cheaper forms the deck uses where the physics is the same, and why."""
    return styles.style_of(plan.law).choices(plan.law, plan.wall_law)


def skin(plan: Plan) -> tuple[float, float]:
    """(interaction range, skin) [m]: the law's reach
    (:meth:`~lammpsgran.laws.ContactLaw.reach`) and a quarter of the smallest free diameter for a touching law, a tenth of the
    range for a potential."""
    s = plan.system
    rng = plan.law.reach(float(s.radius.max()))
    if plan.law.touching:
        return rng, 0.25 * 2 * float(s.radius[s.role == FREE].min(initial=s.radius.min()))
    return rng, 0.1 * rng


def _atom_rows(s: System, types: np.ndarray, table: list[dict], sphere: bool) -> list[str]:
    """``Atoms`` lines of the data file: ``id type diameter density x y z`` (sphere) or
    ``id type x y z`` (atomic), every number as the shortest text that parses back to the
    same double (so LAMMPS starts from exactly the System's arrays)."""
    xs = [_f(v) for v in s.x[:, 0]]
    ys = [_f(v) for v in s.x[:, 1]]
    if not sphere:
        return [f"{k + 1} {t} {x} {y} 0.0" for k, (t, x, y) in enumerate(zip(types.tolist(), xs, ys))]
    # the density column only feeds read_data's mass = 4/3 pi r^3 rho, which the deck's
    # per-type "set ... mass" then replaces with the areal mass (DESIGN.md, LAMMPS notes)
    size = {t["type"]: f"{_f(2 * t['radius'])} {_f(t['mass'] / (4 / 3 * math.pi * t['radius'] ** 3))}"
            for t in table}
    return [f"{k + 1} {t} {size[t]} {x} {y} 0.0"
            for k, (t, x, y) in enumerate(zip(types.tolist(), xs, ys))]


def _velocity_rows(s: System, sphere: bool) -> list[str]:
    """``Velocities`` lines (``id vx vy vz [wx wy wz]``), or [] when every atom rests."""
    om = s.omega if sphere else np.zeros(s.n)
    if not (np.any(s.v) or np.any(om)):
        return []
    vx = [_f(v) for v in s.v[:, 0]]
    vy = [_f(v) for v in s.v[:, 1]]
    if not sphere:
        return [f"{k + 1} {a} {b} 0.0" for k, (a, b) in enumerate(zip(vx, vy))]
    ws = [_f(w) for w in om]
    return [f"{k + 1} {a} {b} 0.0 0.0 0.0 {w}" for k, (a, b, w) in enumerate(zip(vx, vy, ws))]


def atoms_data(plan: Plan) -> str:
    """The LAMMPS data file ``atoms.data`` the deck reads (``read_data``): box, atom types,
    one ``Atoms`` line per disk in the order of the System (atom id = index + 1), and the
    initial velocities (wheel disks too: step 0's forces already see the turning wheel, as
    the NumPy engine does).  Diameters and masses are set per type by the deck itself."""
    s, sphere = plan.system, plan.law.touching
    types, table = atom_types(s)
    xlo, xhi, ylo, yhi = (_f(b) for b in s.box)
    head = [f"lammpsgran atoms: {plan.scene.name} ({s.n} atoms; read by in.lammps beside it)",
            "", f"{s.n} atoms", f"{len(table)} atom types", "",
            f"{xlo} {xhi} xlo xhi", f"{ylo} {yhi} ylo yhi", "-0.5 0.5 zlo zhi", "",
            f"Atoms # {'sphere' if sphere else 'atomic'}", ""]
    parts = ["\n".join(head), "\n".join(_atom_rows(s, types, table, sphere))]
    vel = _velocity_rows(s, sphere)
    if vel:
        parts += ["", "Velocities", "", "\n".join(vel)]
    return "\n".join(parts) + "\n"


def write_atoms_data(plan: Plan, path) -> "Path":
    """Write :func:`atoms_data` to ``path`` (normally ``atoms.data`` beside the deck)."""
    from pathlib import Path
    path = Path(path)
    path.write_text(atoms_data(plan))
    return path


def dump_context(plan: Plan) -> dict:
    """The dump lines' values from ``run.dump`` (columns, digits, compression)."""
    from lammpsgran.rundir.format import CONTACTS, TRAJ
    d, sphere = plan.dump, plan.law.touching
    lammps_name = {"omegaz": "omegaz" if sphere else "v_omegaz",
                   "radius": "radius" if sphere else "v_radius"}
    cols = [lammps_name.get(c, c) for c in d.columns]
    colnames = "".join(f" colname {c} {c[2:]}" for c in cols if c.startswith("v_"))
    return {"dump_columns": " ".join(cols), "dump_colnames": colnames,
            "dump_float": d.float_format, "dump_gz": "/gz" if d.compress == "gzip" else "",
            "traj_file": TRAJ + d.suffix, "contacts_file": CONTACTS + d.suffix,
            "dump_full_precision": d.float_format == "%.16e",
            "dump_needs_omega": not sphere and "omegaz" in d.columns,
            "dump_needs_radius": not sphere and "radius" in d.columns}


def context(plan: Plan, flat_walls: bool = False, inline_atoms: bool = False) -> dict:
    """Template values.  ``inline_atoms``: one ``create_atoms`` command per disk in the deck
    itself (a self-contained deck; slow to set up beyond ~10^4 disks) instead of
    ``read_data atoms.data``."""
    from lammpsgran._version import __version__
    s, law, scene = plan.system, plan.law, plan.scene
    flat = None
    if flat_walls:
        inline_atoms = True   # its System drops the wall disks: no atoms.data describes it
        if not (law.touching and scene.domain.shape == "box"):
            raise ValueError("flat walls replace the ghost disks of a box with a contact law")
        keep = s.role == FREE
        s = System(s.x[keep], s.v[keep], s.omega[keep], s.radius[keep], s.mass[keep],
                   s.role[keep], s.box)
        # the walls' own law where [walls.contact] gives one; LAMMPS's fallback law where
        # the plugin style cannot be built (fix wall/gran knows the stock styles only)
        ran, wran = laws_run(plan)
        wall = wran or ran
        style = styles.style_of(wall).wall_fix(wall)
        flat = {"style": style, "width": _f(scene.domain.width), "height": _f(scene.domain.height)}
    types, table = atom_types(s)
    sphere = law.touching
    atoms, velocities = [], []
    for t, (x, y) in zip(types if inline_atoms else [], s.x):
        atoms.append({"type": int(t), "x": _f(x), "y": _f(y)})
    for k in range(s.n if inline_atoms else 0):
        if s.role[k] == WALL:
            continue   # frozen walls rest
        # wheel disks too: fix move sets them from step 1 on, but step 0's forces (the run's
        # setup) already see the turning wheel, as the NumPy engine does
        vx, vy, om = s.v[k, 0], s.v[k, 1], s.omega[k]
        if vx or vy or (sphere and om):
            velocities.append({"id": k + 1, "vx": _f(vx), "vy": _f(vy),
                               "omega_text": f" omega 0.0 0.0 {_f(om)}" if sphere and om else ""})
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
    settle = None
    if plan.settle_steps:
        settle = {"steps": plan.settle_steps, "every": plan.settle_every,
                  "chunks": plan.settle_steps // plan.settle_every,
                  "duration": f"{plan.settle_steps * plan.dt:.4g}",
                  "chunk_time": f"{plan.settle_every * plan.dt:.4g}",
                  # between chunks (and after the last): the quench
                  "commands": '"velocity free set 0.0 0.0 0.0"' + (
                      ' "set group free omega 0.0 0.0 0.0"' if sphere else "")}
        if by_role[WHEEL]:
            # restored after the stage exactly as the System has them: v = w (-(y-cy), x-cx)
            # (LAMMPS parses "-w*(...)" as (-w)*(...), the same double as w*(-(...)))
            w, (cx, cy) = s.wheel_omega, s.wheel_center
            settle["wheel_vx"] = f"-{_f(w)}*(y-({_f(cy)}))" if w >= 0 else \
                f"{_f(-w)}*(y-({_f(cy)}))"
            settle["wheel_vy"] = f"{_f(w)}*(x-({_f(cx)}))"
            settle["wheel_spin"] = f" omega 0.0 0.0 {_f(w)}" if sphere else ""
    plugin = resolve_plugin(plan)
    pair, _ran, _warning = styles.render(law, plan.wall_law, types_of(plan), plugin,
                                         plan.reference)
    pair_plugin = None
    if plugin is not None and plugin.available:
        from lammpsgran.engines.lammps.plugins import build_instructions
        lib = plugin.library
        # LAMMPS splits commands at whitespace: a path with a space must be quoted
        pair_plugin = {"library": f'"{lib}"' if any(c.isspace() for c in lib) else lib,
                       "style": plugin.style, "version": plugin.lammps_version,
                       "hash": plugin.source_hash, "how": build_instructions(plugin.style)}
    radius_expr = "+".join(f"(type=={t['type']})*{_f(t['radius'])}" for t in table)
    return {
        "name": scene.name, "description": scene.description, "version": __version__,
        "law_summary": law.summary(), "sphere": sphere,
        "n_free": int(np.sum(s.role == FREE)), "n_wall": int(np.sum(s.role == WALL)),
        "n_wheel": int(np.sum(s.role == WHEEL)),
        "box": dict(zip(("xlo", "xhi", "ylo", "yhi"), (_f(b) for b in s.box))),
        "types": [{"type": t["type"], "diameter": _f(2 * t["radius"]), "mass": _f(t["mass"])}
                  for t in table],
        "thickness": _f(scene.particles.thickness),
        "atoms": atoms, "velocities": velocities, "inline_atoms": inline_atoms,
        "data_file": DATA_FILE, "n_atoms": s.n,
        **dump_context(plan),
        "free_types": by_role[FREE], "wall_types": by_role[WALL], "wheel_types": by_role[WHEEL],
        "ghost_types": by_role[WALL] + by_role[WHEEL],
        "pair_style": pair.style, "pair_coeffs": pair.coeffs, "pair_comment": pair.comment,
        "pair_plugin": pair_plugin if pair.plugin else None,
        "resume_setup": pair.resume_setup,
        "interaction_range": f"{rng:.4g}", "skin": _f(sk),
        "dt": _f(plan.dt), "steps": plan.steps, "dump_every": plan.dump_every,
        "halt_every": max(1, min(plan.dump_every, 1000)),
        "gravity": ({"magnitude": _f(g), "x": _f(gx / g), "y": _f(gy / g), "gx": _f(gx),
                     "gy": _f(gy)} if g else None),
        "energy_limit": f"{plan.energy_limit:.6e}",
        "radius_expr": radius_expr,
        "rotation": any(lw.rotates for lw in plan.laws),
        "no_torque_reason": law.no_torque_reason(),
        "flat_walls": flat,
        "settle": settle,
        **wheel,
    }


def render(plan: Plan, flat_walls: bool = False, inline_atoms: bool = False) -> str:
    """The complete deck for ``plan``; it reads ``atoms.data`` (:func:`atoms_data`) unless
    ``inline_atoms``.  ``flat_walls``: a measurement variant of a box scene with ``fix
    wall/gran`` planes instead of ghost disks (LAMMPS only; different physics)."""
    from lammpsgran.jinja import render as render_template
    return render_template("disks.lammps.j2", **context(plan, flat_walls, inline_atoms))


def split_run(deck: str) -> tuple[str, str]:
    """(setup, run) parts of a deck: the engine adds its progress hook between them."""
    head, sep, tail = deck.partition(RUN_MARKER)
    if not sep:
        raise ValueError("deck has no run marker line " + RUN_MARKER)
    return head, tail
