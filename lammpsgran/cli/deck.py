"""``lammpsgran deck SCENE [-o FILE]``: render the LAMMPS deck only."""

from __future__ import annotations

import sys
from pathlib import Path

from lammpsgran.cli.common import EXIT_OK, scene_args


def cmd(args) -> int:
    from lammpsgran.engines.lammps.deck import render
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    text = render(make_plan(load_scene(args.scene, args.set)))
    if args.output:
        Path(args.output).write_text(text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def register(sub) -> None:
    q = sub.add_parser("deck", help="render the LAMMPS deck only")
    scene_args(q)
    q.add_argument("-o", "--output", help="file (default: standard output)")
    q.set_defaults(func=cmd)
