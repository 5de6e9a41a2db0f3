"""Regenerate the golden decks of the built-in scenes.

    .venv/bin/python reference/decks/regenerate.py

Provenance: each ``<scene>.lammps`` is ``lammpsgran deck <scene>`` at the commit that last
changed it.  ``tests/test_deck.py`` compares the rendered decks with these files, so a change
to a deck is always a deliberate, reviewed change: rerun this script and commit the diff.
"""

from pathlib import Path

from lammpsgran.engines.lammps.deck import render
from lammpsgran.plan import make_plan
from lammpsgran.scene.model import builtin_names, load_scene

HERE = Path(__file__).resolve().parent


def main() -> None:
    for name in builtin_names():
        (HERE / f"{name}.lammps").write_text(render(make_plan(load_scene(name))))
        print(f"wrote {name}.lammps")


if __name__ == "__main__":
    main()
