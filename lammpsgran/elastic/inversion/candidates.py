"""Candidate contacts: pairs of disks close enough to touch, found from the neighbour
distance alone (an experiment knows centres and radii, not which disks touch).

A pair ``(i, j)`` is a candidate when its centre distance is below ``(1 + gap) (r_i + r_j)``.
A candidate that carries no force costs the fit nothing: its normal force is bounded below by
zero and the fit sets it there (scored as "spurious candidates rejected").  ``gap`` trades the
risk of missing a true contact whose measured centres are a pixel apart (centre jitter) against
extra unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_GAP = 0.05


@dataclass
class Candidates:
    """Candidate contacts between disks of a table (rows of ``x``, ``y``, ``r``).

    i, j (M,) disk rows, ``i < j``; angle_i (M,) [rad] the polar angle, about disk i, of the
    direction to disk j (disk j sees the contact at ``angle_i + pi``); gap (M,) the measured
    surface gap [px] (negative: overlap).
    """

    i: np.ndarray
    j: np.ndarray
    angle_i: np.ndarray
    gap: np.ndarray

    def __len__(self) -> int:
        return int(self.i.size)

    def angle_on(self, c: np.ndarray, disk: np.ndarray) -> np.ndarray:
        """The rim angle [rad] of contacts ``c`` on ``disk`` (one of their two disks)."""
        a = self.angle_i[c]
        return np.where(self.i[c] == disk, a, a + np.pi)


def find_candidates(x, y, r, *, gap: float = DEFAULT_GAP, keep=None) -> Candidates:
    """Pairs of disks (centres ``x``, ``y`` (N,) [px], radii ``r`` (N,) [px]) closer than
    ``(1 + gap) (r_i + r_j)``; ``keep`` (N,) bool: only pairs with at least one such disk
    (the disks fitted; a pair of two walls is never a candidate)."""
    from scipy.spatial import cKDTree
    x, y, r = (np.asarray(v, float) for v in (x, y, r))
    pts = np.c_[x, y]
    if len(r) < 2:
        e = np.zeros(0, np.intp)
        return Candidates(e, e, np.zeros(0), np.zeros(0))
    pairs = cKDTree(pts).query_pairs(2 * (1 + gap) * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.hypot(x[j] - x[i], y[j] - y[i])
    ok = d < (1 + gap) * (r[i] + r[j])
    if keep is not None:
        keep = np.asarray(keep, bool)
        ok &= keep[i] | keep[j]
    i, j, d = i[ok], j[ok], d[ok]
    swap = i > j
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    order = np.lexsort((j, i))
    i, j, d = i[order], j[order], d[order]
    ang = np.arctan2(y[j] - y[i], x[j] - x[i])
    return Candidates(i.astype(np.intp), j.astype(np.intp), ang, d - r[i] - r[j])
