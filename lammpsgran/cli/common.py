"""What every subcommand shares: exit codes, the error line, common options.

Exit status: 0 done; 2 invalid input (the message names the key, the value and what is
allowed); 3 the run went unstable (the message says when and suggests a timestep); 130 / 143
the run was stopped by SIGINT (Ctrl-C) / SIGTERM (files flushed, ``manifest.json`` says
``interrupted`` and where; ``lammpsgran resume RUNDIR`` continues it); 4 an engine
comparison held no contact (``compare``, ``report --compare``: nothing of the contact law was
compared; ``--allow-unexercised`` accepts it); 1 anything else.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_ERROR, EXIT_INPUT, EXIT_UNSTABLE = 0, 1, 2, 3
EXIT_SIGINT, EXIT_SIGTERM = 130, 143      # 128 + the signal number, as a shell reports it
EXIT_UNEXERCISED = 4      # a comparison whose window held no contact force


def error(msg: str) -> None:
    """One line on stderr, prefixed with the program name."""
    print(f"lammpsgran: {msg}", file=sys.stderr)


def scene_args(q) -> None:
    """SCENE and the repeatable --set KEY=VALUE."""
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    set_arg(q)


def set_arg(q, what: str = "override a scene key") -> None:
    """The repeatable ``--set KEY=VALUE`` (parsed by
    :func:`lammpsgran.scene.model.parse_override`, TOML values, when the scene loads)."""
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help=f"{what}, e.g. --set contact.mu=0.5 (repeatable; TOML values)")


def engine_arg(q, what: str = "the engine that runs the scene") -> None:
    """``--engine NAME``: one of the registered engines (:data:`lammpsgran.engines.ENGINE_NAMES`)."""
    from lammpsgran.engines import DEFAULT_ENGINE, ENGINE_NAMES
    q.add_argument("--engine", choices=ENGINE_NAMES, default=DEFAULT_ENGINE,
                   help=f"{what} (default {DEFAULT_ENGINE}; the NumPy engine is the "
                        "reference, one process, every integrator)")


def warning(msg: str) -> None:
    print(f"lammpsgran: warning: {msg}", file=sys.stderr)


def status_exit(manifest: dict, out: Path) -> int:
    """Print how a run ended and return its exit code."""
    status = manifest.status
    if status == "ok":
        ns = manifest.ns_per_atom_step
        cost = f" ({ns:.0f} ns per atom-step)" if ns else ""
        print(f"done: {manifest.steps_done} steps of {manifest.dt:.4g} s in "
              f"{manifest.wall_time:.1f} s{cost} -> {out}")
        return EXIT_OK
    if status == "interrupted":
        error(manifest.message)
        return EXIT_SIGTERM if manifest.signal == "SIGTERM" else EXIT_SIGINT
    error(f"{status}: {manifest.message} (files so far kept in {out})")
    return EXIT_UNSTABLE if status == "unstable" else EXIT_ERROR


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity, not the machine's count)."""
    import os
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def check_ranks(np, oversubscribe: bool, flag: str = "--np") -> None:
    """Refuse more MPI ranks than cores (each rank busy-polls: 99 ranks on 2 cores crawl and
    look hung) unless the user says --oversubscribe."""
    from lammpsgran.scene import SceneError
    if np == "auto" or oversubscribe:
        return
    cores = available_cores()
    if np > cores:
        raise SceneError(flag, np, f"is more MPI ranks than the {cores} cores available here; "
                         "each rank busy-waits on the others, so the run would crawl. Give "
                         f"--np {cores} or fewer, or --oversubscribe to run them anyway")


#: what ``--np`` means when not given, in every command that takes it
NP_DEFAULT = "auto"


def np_arg(q, auto: str, default=NP_DEFAULT) -> None:
    """``--np N|auto`` and ``--oversubscribe``: one parser (:func:`ranks`), one validation
    (:func:`check_ranks`, called by the command), one default ("auto") for ``run``,
    ``sweep`` and ``resume``; ``auto`` says what "auto" means for the command."""
    q.add_argument("--np", type=ranks, default=default, metavar="N|auto",
                   help=f"MPI ranks (mpiexec from the mpich wheel), a whole number >= 1 or "
                        f"auto; auto (default): {auto}")
    oversubscribe_arg(q)


def oversubscribe_arg(q) -> None:
    q.add_argument("--oversubscribe", action="store_true",
                   help="allow --np larger than the number of cores available")


def ranks(text: str):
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


def whole_ranks(text: str) -> int:
    """--np for commands without 'auto' (``lmp``): a whole number >= 1."""
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or n < 1:
        raise argparse.ArgumentTypeError(f"--np = {text!r}: must be a whole number >= 1")
    return n
