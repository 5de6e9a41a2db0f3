"""What every subcommand shares: exit codes, the error line, common options.

Exit status: 0 done; 2 invalid input (the message names the key, the value and what is
allowed); 3 the run went unstable (the message says when and suggests a timestep); 1 anything
else.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_ERROR, EXIT_INPUT, EXIT_UNSTABLE = 0, 1, 2, 3


def error(msg: str) -> None:
    """One line on stderr, prefixed with the program name."""
    print(f"lammpsgran: {msg}", file=sys.stderr)


def scene_args(q) -> None:
    """SCENE and the repeatable --set KEY=VALUE."""
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    set_arg(q)


def set_arg(q) -> None:
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key, e.g. --set contact.mu=0.5 (repeatable)")


def status_exit(manifest: dict, out: Path) -> int:
    """Print how a run ended and return its exit code."""
    status = manifest["status"]
    if status == "ok":
        ns = manifest.get("ns_per_atom_step")
        print(f"done: {manifest['steps_done']} steps of {manifest['dt']:.4g} s in "
              f"{manifest['wall_time']:.1f} s ({ns:.0f} ns per atom-step) -> {out}")
        return EXIT_OK
    error(f"{status}: {manifest['message']} (files so far kept in {out})")
    return EXIT_UNSTABLE if status == "unstable" else EXIT_ERROR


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
