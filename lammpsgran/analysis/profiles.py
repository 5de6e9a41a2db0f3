"""Azimuthal velocity against distance from the wheel in a Couette annulus."""

from __future__ import annotations

import numpy as np

from lammpsgran.analysis.base import Analysis


class AzimuthalProfile(Analysis):
    """Time-averaged azimuthal velocity of the free disks in radial bins.

    ``distance`` [m] from the wheel's surface (``r - R_in``), in units of the mean diameter by
    ``distance_d``; ``v_theta`` [m/s] (counter-clockwise positive) and ``v_theta /
    (omega R_in)`` as ``normalised``.  Frames from ``start`` (a fraction of the run, default
    the second half: the flow has to develop) are averaged.
    """

    def __init__(self, bins: int = 12, start: float = 0.5):
        super().__init__()
        self.bins, self.start = bins, start

    def compute(self, run) -> "AzimuthalProfile":
        sc = run.scene
        r_in, r_out = sc["domain"]["inner_radius"], sc["domain"]["outer_radius"]
        omega = sc["walls"]["inner_omega"]
        roles = run.roles()
        frames = list(run.frames())
        k0 = int(self.start * (len(frames) - 1))
        edges = np.linspace(r_in, r_out, self.bins + 1)
        sums, counts = np.zeros(self.bins), np.zeros(self.bins)
        for fr in frames[k0:]:
            free = np.array([roles.get(int(t)) == "free" for t in fr.type])
            x, v = fr.x[free], fr.v[free]
            r = np.hypot(x[:, 0], x[:, 1])
            vt = (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]) / np.maximum(r, 1e-30)
            k = np.clip(np.searchsorted(edges, r) - 1, 0, self.bins - 1)
            sums += np.bincount(k, vt, self.bins)
            counts += np.bincount(k, None, self.bins)
        centers = 0.5 * (edges[1:] + edges[:-1])
        d_mean = float(np.mean(frames[0].radius)) * 2 if frames else 1.0
        self._distance = centers - r_in
        self._d = d_mean
        self._v = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
        self._wheel_speed = omega * r_in
        self._computed = True
        return self

    @property
    def distance(self):
        self._require()
        return self._distance

    @property
    def distance_d(self):
        self._require()
        return self._distance / self._d

    @property
    def v_theta(self):
        self._require()
        return self._v

    @property
    def normalised(self):
        self._require()
        return self._v / self._wheel_speed if self._wheel_speed else self._v
