"""Azimuthal velocity against distance from the wheel in a Couette annulus (plain bins).

The coarse-grained profiles with the shear-band fit are :class:`.couette.CouetteProfiles`;
this is the simple binned average the run report has always shown, now with block errors.
"""

from __future__ import annotations

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .base import Analysis
from .errors import AnalysisInputError


class AzimuthalProfile(Analysis):
    """Time-averaged azimuthal velocity of the free disks in radial bins.

    ``AzimuthalProfile(run, bins=12).run(t_start=...)``.  Results: ``distance`` [m] from the
    wheel's surface (``r - R_in``, bin centres), in units of the mean diameter by
    ``distance_d``; ``v_theta`` [m/s] (counter-clockwise positive) with ``v_theta_err``
    (block errors), ``v_theta / (omega R_in)`` as ``normalised``, ``counts`` the disks per
    bin per frame.  :func:`second_half` is the window the run report uses (the flow has to
    develop).
    """

    units = {"distance": "m", "distance_d": "1", "v_theta": "m/s", "normalised": "1",
             "counts": "1"}

    def __init__(self, run, bins: int = 12, *, blocks: int = 8, verbose: bool = False):
        super().__init__(run, blocks=blocks, verbose=verbose)
        if isinstance(bins, bool) or int(bins) != bins or bins < 1:
            raise AnalysisInputError("bins", bins, "a whole number >= 1")
        self.bins = int(bins)

    def _prepare(self) -> None:
        dom = self.scene.domain
        if dom.shape != "annulus":
            raise AnalysisInputError("domain.shape", dom.shape,
                                     "'annulus' (the profile is measured from the wheel)")
        self.r_in, self.r_out = dom.inner_radius, dom.outer_radius
        self.omega = self.scene.walls.inner_omega
        self.edges = np.linspace(self.r_in, self.r_out, self.bins + 1)
        self._d = None

    def _single_frame(self, snap) -> dict:
        fr = snap.frame
        x, v = fr.x[snap.free], fr.v[snap.free]
        if self._d is None:
            self._d = float(2 * np.mean(fr.radius[snap.free]))
        r = np.hypot(x[:, 0], x[:, 1])
        vt = (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]) / np.maximum(r, 1e-30)
        k = np.clip(np.searchsorted(self.edges, r) - 1, 0, self.bins - 1)
        return {"sum": np.bincount(k, vt, self.bins), "n": np.bincount(k, None, self.bins)}

    def _derive(self, m: dict) -> dict:
        centers = 0.5 * (self.edges[1:] + self.edges[:-1])
        with np.errstate(invalid="ignore", divide="ignore"):
            v = np.where(m["n"] > 0, m["sum"] / m["n"], np.nan)
        ws = self.omega * self.r_in
        return {"distance": centers - self.r_in, "distance_d": (centers - self.r_in) / self._d,
                "v_theta": v, "normalised": v / ws if ws else v, "counts": m["n"]}

    def plot(self, path_or_ax=None):
        """``v_theta / (Omega R_in)`` against the distance from the wheel, with error bars."""
        self._require()
        fig, ax, path = axes_for(path_or_ax, figsize=(6, 3.6))
        res = self.results
        ax.errorbar(res.distance_d, res.normalised, yerr=res.get("normalised_err"), fmt="o-",
                    ms=4, capsize=2)
        ax.set_xlabel("distance from the wheel [mean diameters]")
        ax.set_ylabel(r"$v_\theta / (\Omega R_{in})$")
        ax.axhline(0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
        return finish_figure(fig, path)


def second_half(run) -> dict:
    """The window ``{"t_start": ...}`` [s] of the second half of ``run``'s frames (a Run or a
    path), for ``AzimuthalProfile(run).run(**second_half(run))``."""
    from .frames import as_run, frame_times
    first, last, _ = frame_times(as_run(run))
    return {"t_start": first + 0.5 * (last - first)}
