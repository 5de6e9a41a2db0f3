"""``lammpsgran compare SCENE``: both engines from one System, side by side."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.cli.common import EXIT_OK, EXIT_UNEXERCISED, EXIT_UNSTABLE, error, scene_args


def unexercised_exit(res, allow: bool) -> int:
    """EXIT_UNEXERCISED (with a message) when the comparison's window held no contact force
    and the user did not ``--allow-unexercised`` it, else EXIT_OK."""
    if res.exercised or allow:
        return EXIT_OK
    error(f"compare {res.scene}: the {res.steps} compared steps held no contact force, so "
          "the engines' agreement says nothing about their contact laws; leave out --steps "
          "to compare over the window the scene calls for, or pass --allow-unexercised")
    return EXIT_UNEXERCISED


def cmd(args) -> int:
    from lammpsgran.verify.crosscheck import compare
    res = compare(args.scene, args.steps, args.out or f"runs/{Path(args.scene).stem}-compare",
                  overrides=args.set, dump_every=args.dump_every, progress=not args.quiet)
    print(res.summary())
    # 3, as for `lammpsgran run`, when an engine's run went unstable; the comparison of the
    # frames both engines wrote is still reported.
    ok = res.lammps_status.startswith("ok") and res.numpy_status.startswith("ok")
    if not ok:
        return EXIT_UNSTABLE
    return unexercised_exit(res, args.allow_unexercised)


def allow_arg(q) -> None:
    q.add_argument("--allow-unexercised", action="store_true",
                   help="exit 0 even when the compared window held no contact (by default "
                        "such a comparison exits 4: it compared free flight only)")


def register(subparsers) -> None:
    q = subparsers.add_parser("compare", help="run a scene in LAMMPS and in the NumPy engine "
                              "and report how far they agree")
    scene_args(q)
    q.add_argument("--steps", type=int, help="compare exactly this many steps (default: the "
                   "window the scene calls for: a collision to its end, a flow until chaos "
                   "separates it from itself)")
    q.add_argument("--dump-every", type=int, help="compare every N steps (default: the "
                   "window's, e.g. 10 frames over the first contact)")
    q.add_argument("--out", metavar="DIR", help="output directory (default: runs/SCENE-compare)")
    allow_arg(q)
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)
