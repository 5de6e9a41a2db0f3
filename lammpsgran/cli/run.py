"""``lammpsgran run SCENE``: a scene through the one run path into a run directory."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.cli.common import ranks, scene_args, status_exit


def cmd(args) -> int:
    from lammpsgran.engines.orchestrator import run_scene
    out = Path(args.out or f"runs/{Path(args.scene).stem}-{args.engine}")
    manifest = run_scene(args.scene, out, engine=args.engine, overrides=args.set,
                         nprocs=args.np, progress=not args.quiet)
    return status_exit(manifest, out)


def register(sub) -> None:
    q = sub.add_parser("run", help="run a scene into a run directory")
    scene_args(q)
    q.add_argument("--engine", choices=("lammps", "numpy"), default="lammps")
    q.add_argument("--out", help="run directory (default: runs/SCENE-ENGINE)")
    q.add_argument("--np", type=ranks, default="auto", metavar="N|auto",
                   help="MPI ranks (mpiexec from the mpich wheel); auto (default): 2 where the "
                        "measured speedup at this size saves more than starting mpiexec "
                        "costs, else 1 in-process")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)
