"""``lammpsgran run SCENE``: a scene through the one run path into a run directory."""

from __future__ import annotations

import hashlib
from pathlib import Path

from lammpsgran.cli.common import (EXIT_INPUT, check_ranks, engine_arg, error, np_arg,
                                   scene_args, status_exit, warning)


def scene_hash(scene) -> str:
    """8 hex digits of the resolved scene's TOML: two scenes differing in any key (a --set
    included) get different default directories."""
    return hashlib.sha256(scene.to_toml().encode()).hexdigest()[:8]


def default_out(scene_arg: str, engine: str, scene) -> Path:
    """``runs/SCENE-ENGINE-HASH``: never shared by two different resolved scenes."""
    return Path("runs") / f"{Path(scene_arg).stem}-{engine}-{scene_hash(scene)}"


#: what ``--np auto`` means for ``run`` (and ``demo``, which runs as ``run`` would)
NP_AUTO_HELP = ("2 where the measured speedup at this size saves more than starting mpiexec "
                "costs and the machine has 2 cores, else 1 in-process (printed and kept in "
                "the manifest; never depends on the machine's load)")


def warn_plan(plan) -> None:
    """Warnings about a valid scene that probably is not what the user meant."""
    s = plan.system
    if not s.free.any():
        warning(f"the scene has no free disks ({s.n} wall or wheel disks): nothing will move "
                "(particles.count, packing_fraction or list set the disks)")
    from lammpsgran.engines.lammps.plugins import PluginStatus
    plugin = PluginStatus.of(plan.notes.get("lammps_plugin"))
    if plugin is not None and plugin.warning:
        warning(plugin.warning)


def announce_ranks(plan, engine: str, np) -> None:
    """Print what ``--np auto`` chose and why (``manifest.json`` keeps it in ``choices``):
    it depends on the scene and the machine's cores, so the same command gives the same
    run, and a user who sees 2 ranks on a busy machine knows to give ``--np 1``."""
    from lammpsgran.engines.orchestrator import rank_choice
    _, why = rank_choice(plan, engine, np)
    if why:
        print(f"--np auto: {why['choice']} ({why['reason']})", flush=True)


def engine_check(engine: str, np) -> str | None:
    """The message for an engine/--np combination that cannot run, or None."""
    if np == "auto":
        return None
    from lammpsgran.engines import engine_for
    try:
        engine_for(engine, np)
    except ValueError as exc:
        return str(exc)
    return None


def cmd(args) -> int:
    from lammpsgran.engines.orchestrator import run_scene
    from lammpsgran.scene.model import load_scene
    problem = engine_check(args.engine, args.np)
    if problem:
        error(problem)
        return EXIT_INPUT
    check_ranks(args.np, args.oversubscribe)
    if args.force and args.resume:
        error("give --force (replace the run in --out) or --resume (continue it), not both")
        return EXIT_INPUT
    overrides = list(args.set) + ([f"run.steps={args.steps}"] if args.steps is not None else [])
    scene = load_scene(args.scene, overrides)
    out = Path(args.out) if args.out else default_out(args.scene, args.engine, scene)
    mode = "force" if args.force else "resume" if args.resume else "refuse"

    def on_plan(plan):
        warn_plan(plan)
        announce_ranks(plan, args.engine, args.np)
    manifest = run_scene(scene, out, engine=args.engine, nprocs=args.np,
                         progress=not args.quiet, exist=mode, on_plan=on_plan)
    return status_exit(manifest, out)


def register(sub) -> None:
    q = sub.add_parser("run", help="run a scene into a run directory")
    scene_args(q)
    engine_arg(q)
    q.add_argument("--out", metavar="DIR", help="run directory (default: runs/SCENE-ENGINE-HASH, HASH from "
                                 "the resolved scene); must be new or empty unless --force or "
                                 "--resume")
    q.add_argument("--steps", type=int, metavar="N", help="number of steps (= --set "
                   "run.steps=N); with --resume beyond a finished run, extends it")
    np_arg(q, NP_AUTO_HELP)
    q.add_argument("--force", action="store_true", help="replace the run already in --out "
                   "(its files are deleted first)")
    q.add_argument("--resume", action="store_true", help="continue the run in --out from its "
                   "last checkpoint (interrupted or killed), or extend a finished one to "
                   "--steps / run.duration")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)
