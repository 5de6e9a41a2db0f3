"""Radial distribution function g(r) of disk centres in 2D, inside walls.

Why not MDAnalysis's ``InterRDF`` on ``open_run(d).universe()``: it normalises by the
*volume* of a 3D box (here 1 m thick in z, so g comes out wrong by that factor and by the
shell volume 4 pi r^2 dr instead of the ring area 2 pi r dr) and uses the minimum image in x
and y, where the box is ``f f p``: two disks at opposite walls count as neighbours.

Here the estimator is the planar one (Stoyan & Stoyan, *Fractals, Random Shapes and Point
Fields*, Wiley 1994, ch. 14; Illian et al., *Statistical Analysis and Modelling of Spatial
Point Patterns*, Wiley 2008, sec. 4.3): for N centres in an observation window W of area A,

    g(r_k) = A^2 / (N (N - 1)) * sum_{i != j, |x_i - x_j| in bin k} e(x_i, x_j) / a_k

with ``a_k = pi (r_{k+1}^2 - r_k^2)`` the ring area of bin k and ``e`` an edge correction
that undoes the pairs a boundary cuts off:

* rectangle (box domains): the translation correction ``e = 1 / |W n W_{x_i - x_j}|`` =
  ``1 / ((L_x - |dx|) (L_y - |dy|))`` -- unbiased for any stationary pattern, r < min(L);
* annulus (Couette cells): Ripley's isotropic correction ``e = 1 / (A w(x_i, r))``, ``w`` the
  fraction of the circle of radius ``r`` about ``x_i`` that lies inside the annulus (closed
  form below).

For points of a Poisson process both give ``E[g] = 1`` at every r up to r_max, with no fall-off
near the walls (``tests/analysis/test_rdf.py`` checks it, and the peaks of a triangular lattice at
``a, sqrt(3) a, 2 a``).  The window defaults to where the free disks' centres can be: the
domain shrunk by the largest free radius (exact for monodisperse disks).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .base import Analysis
from .blocks import BlockAccumulator
from .errors import AnalysisInputError
from .frames import as_run


class Window:
    """Observation window of the centres: ``Window.rectangle(xlo, xhi, ylo, yhi)`` or
    ``Window.annulus(r_in, r_out)`` (centred at the origin) [m]."""

    def __init__(self, kind: str, params: tuple[float, ...]):
        self.kind, self.params = kind, tuple(float(p) for p in params)
        if kind == "rectangle":
            xlo, xhi, ylo, yhi = self.params
            if not (xhi > xlo and yhi > ylo):
                raise ValueError(f"window = {self.params}: needs xhi > xlo and yhi > ylo")
        elif kind == "annulus":
            a, b = self.params
            if not (0 <= a < b):
                raise ValueError(f"window = {self.params}: needs 0 <= r_in < r_out")
        else:
            raise ValueError(f"window kind = {kind!r}: must be 'rectangle' or 'annulus'")

    @classmethod
    def rectangle(cls, xlo, xhi, ylo, yhi) -> "Window":
        return cls("rectangle", (xlo, xhi, ylo, yhi))

    @classmethod
    def annulus(cls, r_in, r_out) -> "Window":
        return cls("annulus", (r_in, r_out))

    @property
    def area(self) -> float:
        if self.kind == "rectangle":
            xlo, xhi, ylo, yhi = self.params
            return (xhi - xlo) * (yhi - ylo)
        a, b = self.params
        return math.pi * (b * b - a * a)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """(N,) bool for centres x (N, 2) [m]."""
        if self.kind == "rectangle":
            xlo, xhi, ylo, yhi = self.params
            return (x[:, 0] >= xlo) & (x[:, 0] <= xhi) & (x[:, 1] >= ylo) & (x[:, 1] <= yhi)
        a, b = self.params
        rho = np.hypot(x[:, 0], x[:, 1])
        return (rho >= a) & (rho <= b)

    def max_range(self) -> float:
        """The largest r the correction is defined for."""
        if self.kind == "rectangle":
            xlo, xhi, ylo, yhi = self.params
            return min(xhi - xlo, yhi - ylo)
        a, b = self.params
        return 2 * b

    def circle_fraction(self, centre: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Fraction of the circle of radius ``r`` (M,) about ``centre`` (M, 2) inside an
        annulus: on the circle ``|p + r e(t)|^2 = rho^2 + r^2 + 2 rho r cos t`` so the arc
        inside is where cos t lies between (a^2 - rho^2 - r^2) / (2 rho r) and the same with
        b; its length over 2 pi is the fraction."""
        a, b = self.params
        rho = np.hypot(centre[:, 0], centre[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            den = 2.0 * rho * r
            lo = np.clip((a * a - rho * rho - r * r) / den, -1.0, 1.0)
            hi = np.clip((b * b - rho * rho - r * r) / den, -1.0, 1.0)
            # arccos decreases, and lo <= hi because a < b
            frac = (np.arccos(lo) - np.arccos(hi)) / math.pi
        # rho = 0: the whole circle is in or out
        centred = den == 0
        frac[centred] = ((r[centred] >= a) & (r[centred] <= b)).astype(float)
        return np.clip(frac, 0.0, 1.0)


def window_of(run) -> Window:
    """Where a run's free disks' centres can be: its domain shrunk by the largest free radius."""
    dom = run.scene.domain
    first = next(run.frames())
    roles = run.roles()
    free = np.array([roles.get(int(t)) == "free" for t in first.type])
    r = float(first.radius[free].max()) if free.any() else 0.0
    if dom.shape == "annulus":
        return Window.annulus(dom.inner_radius + r, dom.outer_radius - r)
    return Window.rectangle(r, dom.width - r, r, dom.height - r)


def pair_distances(x: np.ndarray, r_max: float):
    """(i, j, dx, dy, r) of every pair i < j of centres x (N, 2) closer than ``r_max``."""
    from scipy.spatial import cKDTree
    pairs = cKDTree(x).query_pairs(r_max, output_type="ndarray")
    if len(pairs) == 0:
        z = np.zeros(0)
        return np.zeros(0, int), np.zeros(0, int), z, z, z
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[i] - x[j]
    return i, j, d[:, 0], d[:, 1], np.hypot(d[:, 0], d[:, 1])


class RDF2D(Analysis):
    """g(r) of disk centres in a 2D window, edge-corrected (see the module docstring).

    ``RDF2D(run, r_max, bins=100, window=None).run(start=, stop=, step=, ...)`` averages
    g over the run's frames (free disks only; ``run`` a Run or a path; the frame loop and
    its windows are those of every :class:`~.base.Analysis`).  ``r_max`` [m] (at most
    the window's smaller side), ``bins`` equal bins from 0, ``window`` (default
    :func:`window_of`).  ``RDF2D(r_max=...).compute_positions(x, window)`` takes one (N, 2)
    array [m] instead (calls add up).  Results: ``r`` (bin centres [m]), ``g`` with
    ``g_err`` (block errors over time), the ``density`` N/A [1/m^2] and ``counts`` (raw pair
    counts per bin, each pair once, summed over the frames).
    """

    units = {"r": "m", "g": "1", "density": "1/m^2", "counts": "1"}
    _unbound_ok = True

    def __init__(self, run=None, r_max: float | None = None, bins: int = 100,
                 window: Window | None = None, *, blocks: int = 8, verbose: bool = False):
        if isinstance(run, numbers.Real) and not isinstance(run, bool):
            raise TypeError(f"RDF2D({run!r}, ...): the run comes first, as in MDAnalysis: "
                            "RDF2D(run, r_max=...).run() for a run, RDF2D(r_max=...)"
                            ".compute_positions(x, window) for positions")
        super().__init__(run, blocks=blocks, verbose=verbose)
        if r_max is None or not (r_max > 0 and math.isfinite(r_max)):
            raise AnalysisInputError("r_max", r_max, "a finite length > 0 [m]")
        if isinstance(bins, bool) or int(bins) != bins or bins < 1:
            raise AnalysisInputError("bins", bins, "a whole number >= 1")
        self.r_max, self.bins, self.window = float(r_max), int(bins), window
        self.edges = np.linspace(0.0, self.r_max, self.bins + 1)
        self._positions = None

    def _one(self, x: np.ndarray, window: Window) -> dict:
        """One frame's samples: its edge-corrected g (bins,), its density and pair counts."""
        if self.r_max > window.max_range():
            raise AnalysisInputError("r_max", self.r_max, f"at most {window.max_range():g} m, "
                                     "the window's smaller side (the edge correction ends "
                                     "there)")
        x = np.asarray(x, dtype=float).reshape(-1, 2)
        x = x[window.contains(x)]
        n = len(x)
        if n < 2:
            raise AnalysisInputError("centres in the window", n, "at least 2 (g(r) needs a "
                                     "pair)")
        i, j, dx, dy, r = pair_distances(x, self.r_max)
        area = window.area
        if window.kind == "rectangle":
            xlo, xhi, ylo, yhi = window.params
            overlap = ((xhi - xlo) - np.abs(dx)) * ((yhi - ylo) - np.abs(dy))
            weight = 2.0 * area * area / overlap            # pair (i, j) and (j, i)
        else:
            # Ripley's correction is per ordered pair: w from i's side plus w from j's side
            wi = window.circle_fraction(x[i], r)
            wj = window.circle_fraction(x[j], r)
            with np.errstate(divide="ignore"):
                weight = area * (np.where(wi > 0, 1.0 / wi, 0.0) + np.where(wj > 0, 1.0 / wj, 0.0))
        k = np.minimum((r / self.r_max * self.bins).astype(int), self.bins - 1)
        ring = math.pi * (self.edges[1:] ** 2 - self.edges[:-1] ** 2)
        return {"g": np.bincount(k, weight, self.bins) / (n * (n - 1)) / ring,
                "density": np.array([n / area]),
                "counts": np.bincount(k, None, self.bins).astype(np.int64)}

    # -- the frame loop
    def _prepare(self) -> None:
        self._window = self.window or window_of(self._run)
        self._counts = np.zeros(self.bins, dtype=np.int64)

    def _single_frame(self, snap) -> dict:
        one = self._one(snap.frame.x[snap.free], self._window)
        self._counts += one.pop("counts")
        return one

    def _derive(self, mean: dict) -> dict:
        return {"r": 0.5 * (self.edges[1:] + self.edges[:-1]), "g": mean["g"],
                "density": float(mean["density"][0])}

    def _conclude(self) -> None:
        self._set("counts", self._counts)

    # -- positions instead of a run
    def compute_positions(self, x: np.ndarray, window: Window) -> "RDF2D":
        """g(r) of one set of centres ``x`` (N, 2) [m] in ``window``, added to earlier calls
        (``results.g`` their mean; no time blocks, so no ``g_err``)."""
        from MDAnalysis.analysis.results import Results
        one = self._one(x, window)
        if self._positions is None:
            self._positions = (BlockAccumulator(self._blocks_target),
                               np.zeros(self.bins, dtype=np.int64))
        acc, counts = self._positions
        counts += one.pop("counts")
        acc.add(one)
        self._results = Results(self._derive(acc.mean), counts=counts)
        self.n_frames = acc.n
        self._computed = True
        return self
