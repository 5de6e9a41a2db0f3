"""``lammpsgran check SCENE [--set ...]``: validate a scene and print what it resolves to,
without running anything."""

from __future__ import annotations

import json

from lammpsgran.cli.common import EXIT_OK, engine_arg, scene_args

# bytes per row of the run directory's text dumps (13 and 8 columns of %.16e)
TRAJ_ROW_BYTES, CONTACT_ROW_BYTES = 11 * 23 + 8, 6 * 23 + 10


def summary(plan) -> dict:
    """What a run of ``plan`` would do: disks, law, dt and its rule, steps, frames,
    checkpoints and the size of the dumps it would write (JSON-ready, SI units)."""
    import numpy as np
    from lammpsgran.rundir.checkpoint import interval
    from lammpsgran.setup.system import atom_types
    sc, s = plan.scene, plan.system
    _, table = atom_types(s)
    frames = plan.steps // plan.dump_every + 1
    contacts_per_frame = s.n         # pairs in range: about one per disk in a dense flow (couette)
    ck = interval(sc.run.checkpoint_every, plan.steps)
    return {
        "scene": sc.name, "description": sc.description,
        "domain": {k: v for k, v in vars(sc.domain).items()},
        "disks": {"free": int(s.free.sum()), "wall": int(np.sum(s.role == 1)),
                  "wheel": int(np.sum(s.role == 2)), "total": s.n},
        "types": table,
        "law": plan.law.summary(),
        "wall_law": plan.wall_law.summary() if plan.wall_law is not None else None,
        "lammps_plugin": plan.notes.get("lammps_plugin"),
        "dt": plan.dt, "dt_rule": plan.notes.get("dt_rule", ""),
        "steps": plan.steps, "duration": plan.duration, "dump_every": plan.dump_every,
        "frames": frames,
        "checkpoint_every": ck,
        "final_checkpoint": sc.run.checkpoint_every != 0,
        "gravity": list(plan.gravity), "energy_limit": plan.energy_limit,
        "estimated_output_bytes": int(frames * (s.n * TRAJ_ROW_BYTES
                                                + contacts_per_frame * CONTACT_ROW_BYTES)),
    }


def _plugin_lines(p: dict | None) -> list[str]:
    if not p:
        return []
    if p["available"]:
        return [f"  in LAMMPS    {p['style']} (lammpsgran's plugin, the exact law): {p['library']}"]
    return [f"  in LAMMPS    FALLBACK: {p['warning']}"]


def _text(d: dict) -> str:
    dk = d["disks"]
    dom = d["domain"]
    shape = (f"annulus, radii {dom['inner_radius']:g} to {dom['outer_radius']:g} m"
             if dom["shape"] == "annulus" else f"{dom['shape']}, {dom['width']:g} x "
             f"{dom['height']:g} m")
    sizes = ", ".join(f"{2 * t['radius'] * 1e3:g} mm ({t['role']})" for t in d["types"])
    ck = (f"every {d['checkpoint_every']} steps and at the end" if d["checkpoint_every"]
          else "at the end only" if d["final_checkpoint"] else "none (cannot be resumed)")
    mb = d["estimated_output_bytes"] / 1e6
    lines = [f"scene {d['scene']}: {d['description']}" if d["description"] else
             f"scene {d['scene']}",
             f"  domain       {shape}",
             f"  disks        {dk['free']} free, {dk['wall']} wall, {dk['wheel']} wheel "
             f"({dk['total']} atoms); sizes {sizes}",
             f"  contact law  {d['law']}",
             *([f"  walls' own   {d['wall_law']} ([walls.contact])"] if d.get("wall_law")
               else []),
             *_plugin_lines(d.get("lammps_plugin")),
             f"  dt           {d['dt']:.4g} s ({d['dt_rule']})",
             f"  run          {d['steps']} steps = {d['duration']:.4g} s, a frame every "
             f"{d['dump_every']} steps ({d['frames']} frames, ~{mb:.3g} MB of dumps)",
             f"  checkpoints  {ck}",
             "ok: the scene is valid (nothing was run)"]
    return "\n".join(lines)


def cmd(args) -> int:
    from lammpsgran.cli.run import warn_plan
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    from lammpsgran.engines import check_integrator, engine_class
    from lammpsgran.engines.lammps.deck import resolve_plugin
    from lammpsgran.engines.orchestrator import check_law
    scene = load_scene(args.scene, args.set)
    check_integrator(args.engine, scene.run.integrator)
    check_law(args.engine, scene)
    plan = make_plan(scene)
    if engine_class(args.engine).loads_plugins:
        resolve_plugin(plan)   # the deck's pair style: a plugin built now, or its fallback
    warn_plan(plan)
    d = summary(plan)
    print(json.dumps(d, indent=2, default=float) if args.json else _text(d))
    return EXIT_OK


def register(sub) -> None:
    q = sub.add_parser("check", help="validate a scene and print what it resolves to "
                                     "(disks, dt, steps, output size) without running it")
    scene_args(q)
    engine_arg(q, "the engine to check the scene for (its integrator, its law; LAMMPS: the "
                  "plugin its pair style needs, built now, or the fallback)")
    q.add_argument("--json", action="store_true", help="print the summary as JSON")
    q.set_defaults(func=cmd)
