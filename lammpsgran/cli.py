"""The ``lammpsgran`` command.

Exit status: 0 done; 2 invalid input (the message names the key, the value and what is
allowed); 3 the run went unstable (the message says when and suggests a timestep); 1 anything
else.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from .scene import SceneError

EXIT_OK, EXIT_ERROR, EXIT_INPUT, EXIT_UNSTABLE = 0, 1, 2, 3
DEMO_SCENE = "couette"

# Subcommands contributed by other modules: (module, attribute) with register(subparsers).
PLUGINS = [("lammpsgran.elastic.commands", "register"), ("lammpsgran.compare", "register"),
           ("lammpsgran.analysis.stability", "register"), ("lammpsgran.analysis.tradeoff",
                                                          "register"),
           ("lammpsgran.studies.sweep_commands", "register")]


def _err(msg: str) -> None:
    print(f"lammpsgran: {msg}", file=sys.stderr)


def _status_exit(manifest: dict, out: Path) -> int:
    status = manifest["status"]
    if status == "ok":
        ns = manifest.get("ns_per_atom_step")
        print(f"done: {manifest['steps_done']} steps of {manifest['dt']:.4g} s in "
              f"{manifest['wall_time']:.1f} s ({ns:.0f} ns per atom-step) -> {out}")
        return EXIT_OK
    _err(f"{status}: {manifest['message']} (files so far kept in {out})")
    return EXIT_UNSTABLE if status == "unstable" else EXIT_ERROR


def cmd_scenes(args) -> int:
    from .scene import builtin_names, builtin_text, load_scene
    if args.name:
        print(builtin_text(args.name), end="")
        return EXIT_OK
    for name in builtin_names():
        print(f"{name:10s} {load_scene(name).description}")
    return EXIT_OK


def cmd_deck(args) -> int:
    from .deck import render
    from .plan import make_plan
    from .scene import load_scene
    text = render(make_plan(load_scene(args.scene, args.set)))
    if args.output:
        Path(args.output).write_text(text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def cmd_run(args) -> int:
    from .engines import run_scene
    out = Path(args.out or f"runs/{Path(args.scene).stem}-{args.engine}")
    manifest = run_scene(args.scene, out, engine=args.engine, overrides=args.set,
                         nprocs=args.np, progress=not args.quiet)
    return _status_exit(manifest, out)


def cmd_report(args) -> int:
    if len(args.rundirs) == 1 and not args.compare:
        from .studies.sweep_report import is_sweep_dir, sweep_report
        if is_sweep_dir(args.rundirs[0]):
            print(f"report: {sweep_report(args.rundirs[0], args.out)}")
            return EXIT_OK
    if args.compare:
        if args.rundirs:
            _err("report: give RUNDIR... or --compare SCENE, not both")
            return EXIT_INPUT
        from .comparison import comparison_report
        path = comparison_report(args.compare, Path(args.out or "comparison/report.html"),
                                 steps=args.steps, overrides=args.set,
                                 stability_cases=args.cases, tradeoff_points=args.points)
        print(f"report: {path}")
        return EXIT_OK
    if not args.rundirs:
        _err("report: give one or more RUNDIRs, or --compare SCENE")
        return EXIT_INPUT
    from .report import write_report
    path = write_report([Path(d) for d in args.rundirs], Path(args.out) if args.out else None)
    print(f"report: {path}")
    return EXIT_OK


def cmd_demo(args) -> int:
    from .engines import run_scene
    from .report import write_report
    out = Path(args.out)
    print(f"lammpsgran demo: the built-in '{DEMO_SCENE}' scene in LAMMPS -> {out}")
    manifest = run_scene(DEMO_SCENE, out, overrides=args.set, progress=not args.quiet)
    code = _status_exit(manifest, out)
    path = write_report([out], None)
    print(f"report: {path}")
    return code


def _ranks(text: str):
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--np = {text!r}: must be a whole number >= 1 or "
                                         "'auto'") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--np = {n}: must be a whole number >= 1 or 'auto'")
    return n


def cmd_lmp(args) -> int:
    """The wheel's plain ``lmp`` with MPICH's library found (what ``LD_LIBRARY_PATH`` would do)."""
    import subprocess
    from ._mpi import child_env
    from .lammps_engine import lmp_command, mpiexec_command
    rest = [a for a in args.args if a != "--"]
    cmd = lmp_command() + rest
    if args.np > 1:
        cmd = [mpiexec_command(), "-n", str(args.np)] + cmd
    return subprocess.call(cmd, env=child_env())


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lammpsgran", description=(
        "2D granular simulations of elastic disks: scene -> LAMMPS deck -> run -> report."))
    from . import __version__
    p.add_argument("--version", action="version", version=f"lammpsgran {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def scene_args(q):
        q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
        q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override a scene key, e.g. --set contact.mu=0.5 (repeatable)")

    q = sub.add_parser("demo", help="run the embedded default scene end to end, with a report")
    q.add_argument("--out", default="demo-out", help="run directory (default: demo-out)")
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd_demo)

    q = sub.add_parser("scenes", help="list built-in scenes, or print one's TOML")
    q.add_argument("name", nargs="?")
    q.set_defaults(func=cmd_scenes)

    q = sub.add_parser("deck", help="render the LAMMPS deck only")
    scene_args(q)
    q.add_argument("-o", "--output", help="file (default: standard output)")
    q.set_defaults(func=cmd_deck)

    q = sub.add_parser("run", help="run a scene into a run directory")
    scene_args(q)
    q.add_argument("--engine", choices=("lammps", "numpy"), default="lammps")
    q.add_argument("--out", help="run directory (default: runs/SCENE-ENGINE)")
    q.add_argument("--np", type=_ranks, default=1, metavar="N|auto",
                   help="MPI ranks (mpiexec from the mpich wheel); auto: 2 above the measured "
                        "crossover size, else 1")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd_run)

    q = sub.add_parser("lmp", help="the lammps wheel's plain lmp binary, MPICH found for it: "
                                   "lammpsgran lmp [--np N] -- -in in.lammps")
    q.add_argument("--np", type=int, default=1, help="MPI ranks (mpiexec from the mpich wheel)")
    q.add_argument("args", nargs=argparse.REMAINDER, help="arguments for lmp")
    q.set_defaults(func=cmd_lmp)

    q = sub.add_parser("report", help="HTML report of run directories, or the comparison view "
                                      "of a scene (--compare)")
    q.add_argument("rundirs", nargs="*", metavar="RUNDIR")
    q.add_argument("--out", help="report file (default: RUNDIR/report.html, or "
                                 "comparison/report.html with --compare)")
    q.add_argument("--compare", metavar="SCENE", help="LAMMPS vs NumPy vs analytic for SCENE, "
                   "with the stability sweep and the trade-off chart, on one page")
    q.add_argument("--steps", type=int, help="--compare: steps of the engine comparison")
    q.add_argument("--cases", type=int, default=8, help="--compare: stability cases per engine")
    q.add_argument("--points", type=int, default=4, help="--compare: trade-off dts per engine")
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    q.set_defaults(func=cmd_report)

    for module, attr in PLUGINS:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name and module.startswith(exc.name):
                continue   # that capability is not installed in this tree
            raise
        getattr(mod, attr)(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:   # argparse's own usage errors are invalid input too
        return EXIT_INPUT if exc.code not in (0, None) else EXIT_OK
    try:
        return int(args.func(args) or 0)
    except SceneError as exc:
        _err(f"invalid scene: {exc}")
        return EXIT_INPUT
    except KeyboardInterrupt:
        _err("interrupted")
        return EXIT_ERROR
    except FileNotFoundError as exc:
        _err(str(exc))
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - the command line reports, never tracebacks
        _err(f"{type(exc).__name__}: {exc}")
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
