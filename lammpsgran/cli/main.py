"""The ``lammpsgran`` command: the parser and the one place exceptions become exit codes.

Each subcommand is a module of this package with ``register(subparsers)``; its handler returns
an exit code (:mod:`lammpsgran.cli.common`).  Nothing below the command line imports it.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback

from lammpsgran.cli.common import (EXIT_ERROR, EXIT_INPUT, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM,
                                   error)
from lammpsgran.errors import InputError
from lammpsgran.scene import SceneError

# One module per subcommand, in the order ``--help`` lists them.
COMMANDS = ("demo", "scenes", "check", "deck", "run", "resume", "report", "analyze", "baseline",
            "sweep", "converge", "study", "lmp", "compare", "stability", "tradeoff",
            "photoelastic", "stress", "invert", "plugin")


class Terminated(Exception):
    """SIGTERM outside a run (a run handles it itself and ends ``interrupted``)."""


def _on_sigterm(_signum, _frame):
    raise Terminated


def build_parser() -> argparse.ArgumentParser:
    from lammpsgran._version import __version__
    p = argparse.ArgumentParser(prog="lammpsgran", description=(
        "2D granular simulations of elastic disks: scene -> LAMMPS deck -> run -> report."))
    p.add_argument("--version", action="version", version=f"lammpsgran {__version__}")
    p.add_argument("--debug", action="store_true", default=False, help=DEBUG_HELP)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"lammpsgran.cli.{name}").register(sub)
    _debug_everywhere(sub)
    return p


DEBUG_HELP = ("on an error, also print the Python traceback (the exit status is the same); "
              "before or after the command")


def _debug_everywhere(sub) -> None:
    """``--debug`` after the command too (``lammpsgran run box --debug``), in every
    subcommand and theirs; SUPPRESS keeps the top-level value when it is not given there."""
    for q in sub.choices.values():
        if not any("--debug" in a.option_strings for a in q._actions):
            q.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                           help=DEBUG_HELP)
        for a in q._actions:
            if isinstance(a, argparse._SubParsersAction):
                _debug_everywhere(a)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:   # argparse's own usage errors are invalid input too
        return EXIT_INPUT if exc.code not in (0, None) else EXIT_OK
    import signal
    import threading
    old_term = None
    if threading.current_thread() is threading.main_thread():
        old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return int(args.func(args) or 0)
    except BaseException as exc:  # noqa: BLE001 - the command line reports, never tracebacks
        if isinstance(exc, SystemExit):
            raise
        debug = bool(getattr(args, "debug", False))
        if debug:
            traceback.print_exc()
        return _exit_status(exc, debug)
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


def _exit_status(exc: BaseException, debug: bool = False) -> int:
    """The one line an error prints, and its exit status."""
    if isinstance(exc, SceneError):
        error(f"invalid scene: {exc}" if not str(exc.key).startswith("-") and exc.key != "RUNDIR"
              else str(exc))
        return EXIT_INPUT
    if isinstance(exc, (InputError, FileNotFoundError)):   # a sweep, an analysis, --out...
        error(str(exc))
        return EXIT_INPUT
    if isinstance(exc, KeyboardInterrupt):
        error("interrupted (SIGINT)")
        return EXIT_SIGINT
    if isinstance(exc, Terminated):
        error("terminated (SIGTERM)")
        return EXIT_SIGTERM
    if not isinstance(exc, Exception):
        raise exc
    error(f"{type(exc).__name__}: {exc}" + ("" if debug else " (--debug shows the traceback)"))
    return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
