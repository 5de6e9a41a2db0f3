"""The frame-by-frame difference of two run directories (or two runs in memory): the
largest relative differences in positions (per diameter), velocities, spins and forces, and
how long positions agree to :data:`TOLERANCE`.  Used by :mod:`lammpsgran.verify.crosscheck`
(LAMMPS against NumPy) and :mod:`lammpsgran.verify.window` (the chaos baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lammpsgran.rundir import format as rd

TOLERANCE = 1e-9   # of a diameter


@dataclass
class Divergence:
    """Frame-by-frame largest relative differences between two run directories."""

    steps: np.ndarray       # (F,)
    position: np.ndarray    # (F,) max |dx| / diameter
    velocity: np.ndarray    # (F,) max |dv| / max |v|
    omega: np.ndarray       # (F,) max |d omega| / max |omega|
    force: np.ndarray       # (F,) max |df| / max |f|

    def agree_until(self, tol: float = TOLERANCE) -> int | None:
        """Last dumped step up to which positions agree within ``tol`` (None: not even 0)."""
        bad = np.flatnonzero(~(self.position <= tol))
        if len(bad) == 0:
            return int(self.steps[-1]) if len(self.steps) else None
        return int(self.steps[bad[0] - 1]) if bad[0] > 0 else None

    def to_dict(self) -> dict:
        return {k: getattr(self, k).tolist() for k in ("steps", "position", "velocity",
                                                       "omega", "force")}


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |a| (the absolute difference where a is all zero)."""
    scale = float(np.max(np.abs(a), initial=0.0))
    d = float(np.max(np.abs(a - b), initial=0.0))
    return d / scale if scale > 0 else d


def divergence(dir_a, dir_b, diameter: float) -> Divergence:
    """Compare ``traj.dump`` of two run directories frame by frame (rows matched by id)."""
    rows = []
    for fa, fb in zip(rd.iter_frames(dir_a), rd.iter_frames(dir_b)):
        if fa.step != fb.step or len(fa.id) != len(fb.id) or np.any(fa.id != fb.id):
            break
        rows.append((fa.step, float(np.max(np.abs(fa.x - fb.x), initial=0.0)) / diameter,
                     relative_difference(fa.v, fb.v), relative_difference(fa.omega, fb.omega), relative_difference(fa.f, fb.f)))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    return Divergence(arr[:, 0].astype(int), arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4])
