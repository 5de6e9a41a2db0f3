"""Regenerate the example figures in this directory (the seed report's figures 5-7 and their
polariscope views) through the CLI handlers:

    .venv/bin/python reference/elastic/make_figures.py

single_*.png      one load at (R, pi/2), the seed's figure 5 (balanced by inertia: a single load
                  has no static solution)
diametral_*.png   two opposite point loads (Frocht / Hondros)
three_disk_*.png  the seed's three-disk example, figures 6-7 (Gaussian loads, width 0.05 rad)

Each ``*_stress.png`` shows T_rr - T_thetatheta and T_rtheta; ``*_photoelastic.png`` the dark-
field polariscope image with the stress-optic coefficient chosen so a contact's load gives one
fringe at R/2 (``--fringe-constant auto``), R = 1 cm, P = 100 N/m, t = 6.35 mm.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from lammpsgran.cli.main import main as lammpsgran

HERE = Path(__file__).resolve().parent


def main():
    for case, px in (("single", 300), ("diametral", 300), ("three-disk", 400)):
        stem = case.replace("-", "_")
        if lammpsgran(["stress", "--case", case, "--pixels", str(px), "--out",
                                  str(HERE / f"{stem}_stress.png"), "--photoelastic",
                       str(HERE / f"{stem}_photoelastic.png")]) != 0:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
