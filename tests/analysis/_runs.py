"""Run directories shared by the analysis tests (made once per test process, by the pytest
plugin's run cache: :func:`lammpsgran.testing.run_scene`).

Real runs, short: a LAMMPS Couette cell small enough to run in seconds but dense and long
enough (0.5 s, ~400 frames) for the wheel's contacts to give a torque with a 10% error bar,
a NumPy-engine box, and hand-made one-frame directories with known answers.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np


# run.settle=0: these checks were set on the unsettled start, whose released overlaps set the
# flow going within 0.2 s; a settled start (the default) builds the flow up from rest, more
# slowly than this 0.5 s run allows (tests/verify/test_settle.py covers it)
COUETTE = ["domain.outer_radius=0.1", "particles.packing_fraction=0.8", "run.duration=0.5",
           "run.dump_every=40", "run.settle=0"]
COUETTE_START = 0.2       # s: the flow has developed (the torque profile is flat after it)


def couette_run() -> Path:
    # run once per session (the plugin's cache, keyed by the resolved scene), or fail saying why
    from lammpsgran.testing import run_scene
    return run_scene("couette", overrides=COUETTE).path


@lru_cache(maxsize=None)
def couette_analyses():
    """(CouetteProfiles, ContactNetwork) of :func:`couette_run`, from one pass."""
    from lammpsgran.analysis import ContactNetwork, CouetteProfiles, run_analyses
    run = couette_run()
    c, n = CouetteProfiles(run, max_width=None), ContactNetwork(run)
    run_analyses([c, n], t_start=COUETTE_START)
    return c, n


def box_run() -> Path:
    from lammpsgran.testing import run_scene
    return run_scene("box", "numpy", overrides=["run.duration=0.06"]).path


def annulus_scene(path: Path, r_in: float, r_out: float, thickness: float,
                  omega: float = 0.0) -> None:
    """Give a hand-made run directory an annulus scene.toml."""
    (path / "scene.toml").write_text(
        f"[domain]\nshape = \"annulus\"\ninner_radius = {r_in!r}\nouter_radius = {r_out!r}\n"
        f"[walls]\ninner_omega = {omega!r}\n[particles]\nthickness = {thickness!r}\n")


def radial_chains(path: Path, n: int = 12, m: int = 6, force: float = 0.3):
    """A hand-made annulus: ``n`` radial chains wheel disk - ``m`` free disks - wall disk,
    each compressed by ``force`` [N] (static: every free disk balanced).  Returns (path,
    geometry dict)."""
    from lammpsgran.rundir.synthetic import write_rundir
    R, r_in = 4e-3, 0.05
    th = 2 * np.pi * (np.arange(n) + 0.5) / n
    e = np.c_[np.cos(th), np.sin(th)]
    radii = r_in - R + 2 * R * np.arange(m + 2)          # wheel, m free disks, wall
    x = np.concatenate([rr * e for rr in radii])         # rows grouped by ring
    ring = np.repeat(np.arange(m + 2), n)
    types = np.where(ring == 0, 2, np.where(ring == m + 1, 3, 1))
    idx = lambda k, q: q * n + k + 1                      # noqa: E731 - atom id
    rows = []
    for k in range(n):
        for q in range(1, m + 2):
            # pair (ring q-1, ring q); force on id1 (the inner one) points inward
            rows.append([idx(k, q - 1), idx(k, q), 2 * R, force, *(-force * e[k]), 0.0, 0.0])
    write_rundir(path, x, np.full(x.shape[0], R), rows, thickness=3e-3,
                 mass=np.full(x.shape[0], 2e-4), types=types,
                 roles={1: "free", 2: "wheel", 3: "wall"})
    annulus_scene(path, r_in, r_in + 2 * m * R, 3e-3)
    return path, {"n": n, "m": m, "force": force, "R": R, "c_in": r_in,
                  "c_out": r_in + 2 * m * R}
