"""CLI subcommand ``analyze`` (registered by the main CLI through its PLUGINS list).

``lammpsgran analyze RUNDIR [--json] [--start T]`` prints the summary observables of a run
(:func:`lammpsgran.analysis.summary.summarize`), averaged from ``T`` [s] (default: the second
half of the run) to the last frame, each with its block-averaging error.  Exit status 0; 2
for a directory that is not a run or a ``--start`` outside the run's frames (the message
names the flag, the value and the allowed range).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path


def register(subparsers) -> None:
    """Add ``analyze`` to an argparse ``add_subparsers()`` object."""
    p = subparsers.add_parser(
        "analyze", help="summary observables of a run (packing fraction, coordination, "
                        "pressure, force tail; annuli: decay length, wheel torque and slip)",
        description="Averages over the steady part of a run directory of either engine, with "
                    "block-averaging errors. Pressure in N/m (2D; divide by "
                    "particles.thickness for Pa).")
    p.add_argument("rundir", metavar="RUNDIR", help="run directory (manifest.json, "
                   "scene.toml, traj.dump, contacts.dump)")
    p.add_argument("--json", action="store_true", help="print one JSON object (NaN as null)")
    p.add_argument("--start", type=float, default=None, metavar="T",
                   help="start of the averaging window [s] (default: half-way through)")
    p.set_defaults(func=analyze_main)


def _err(msg: str) -> None:
    print(f"lammpsgran: {msg}", file=sys.stderr)


def analyze_main(args) -> int:
    from .base import AnalysisInputError
    from .summary import UNITS, summarize
    path = Path(args.rundir)
    if not (path / "manifest.json").is_file():
        _err(f"analyze: RUNDIR = {str(path)!r}: not a run directory (no manifest.json); give "
             "a directory written by `lammpsgran run`")
        return 2
    if not (path / "traj.dump").is_file() or not (path / "contacts.dump").is_file():
        _err(f"analyze: RUNDIR = {str(path)!r}: a run directory needs traj.dump and "
             "contacts.dump")
        return 2
    if args.start is not None and not (math.isfinite(args.start) and args.start >= 0):
        _err(f"analyze: --start = {args.start!r}: must be a time >= 0 [s]")
        return 2
    try:
        s = summarize(path, start=args.start)
    except AnalysisInputError as exc:
        name = "--start" if exc.name == "start" else exc.name
        _err(f"analyze: {name} = {exc.value!r}: {exc.allowed}")
        return 2
    if args.json:
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in s.items()}
        print(json.dumps(clean, indent=2))
        return 0
    print(f"{path}: t = {s['t_start']:.4g} to {s['t_end']:.4g} s, {s['n_frames']} frames "
          "(errors: block averages over time)")
    for k, v in s.items():
        if k.endswith("_err") or k in ("t_start", "t_end", "n_frames"):
            continue
        e = s.get(f"{k}_err", math.nan)
        print(f"  {k:18s} {v:12.5g} +- {e:<10.3g} {UNITS.get(k, '')}")
    return 0
