"""``lammpsgran compare SCENE``: both engines from one System, side by side."""

from __future__ import annotations

from pathlib import Path


def cmd(args) -> int:
    from lammpsgran.studies.crosscheck import compare
    res = compare(args.scene, args.steps, args.out or f"runs/{Path(args.scene).stem}-compare",
                  overrides=args.set, dump_every=args.dump_every, progress=not args.quiet)
    print(res.summary())
    # 3, as for `lammpsgran run`, when an engine's run went unstable; the comparison of the
    # frames both engines wrote is still reported.
    ok = res.lammps_status.startswith("ok") and res.numpy_status.startswith("ok")
    return 0 if ok else 3


def register(subparsers) -> None:
    q = subparsers.add_parser("compare", help="run a scene in LAMMPS and in the NumPy engine "
                              "and report how far they agree")
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    q.add_argument("--steps", type=int, help="number of steps (replaces run.duration)")
    q.add_argument("--dump-every", type=int, help="compare every N steps (default steps/200)")
    q.add_argument("--out", help="output directory (default: runs/SCENE-compare)")
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key, e.g. --set contact.mu=0.5 (repeatable)")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)
