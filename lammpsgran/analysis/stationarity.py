"""Steadiness judged on what is averaged: the kinetic energy, the pressure and the
coordination of a sheared run.

:func:`lammpsgran.analysis.steady.steady_state` judges a run on the kinetic energy of its
grains alone.  A dense Couette run can have a steady kinetic energy after a fraction of a
turn while its pressure and coordination still drift (the packing compacts, dilates or
orders near the wheel), and those are the numbers a study averages.  So here:

* :class:`ObservableSeries` records, frame by frame, the cell's pressure ``P`` [N/m] -- the
  contact virial ``tr(sum_c f (x) b) / (2 A)`` exactly as
  :class:`~lammpsgran.analysis.fields.CoarseGrainedFields` sums it into ``mean_pressure``,
  plus the kinetic part ``sum_i m_i |v_i - V(r_i)|^2 / (2 A)`` about the frame's mean
  velocity in rings one mean diameter wide (boxes: about the frame's mean velocity) -- and
  the coordination ``Z`` of the non-rattlers as
  :class:`~lammpsgran.analysis.network.ContactNetwork` counts it (``A``: the domain's area;
  a frame with no non-rattler has ``Z = 0``).
* :func:`steadiness` applies the criterion of :mod:`.steady` (a block of the series
  deviating from the last half's mean by more than 3 times the spread of that half's 8 block
  means; the last half without a significant trend) to each of the three series.  The
  averaging window starts at the latest of the three starts (``t_start``), and over that
  window each series must not drift: the slope of a straight line through the means of
  ``WINDOW_BLOCKS = 8`` consecutive blocks of the window must stay within ``Z = 3`` of its
  standard error (the same test :mod:`.steady` makes on the last half).  ``reached``: all
  three steady before half-way and none drifting over the window.  A run that fails is
  averaged over its second half (as :func:`~lammpsgran.analysis.summary.default_start` does)
  and says which series failed and why.

The drift test's standard error comes from the scatter of the block means about the line,
so it assumes blocks longer than the series' correlation time; a series with slow bursts
(force chains that build and fail over a good part of a turn) is called drifting more often
than 1 in 100 times when it is not, and the study then continues the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .base import Analysis
from .geometry import domain_info, polar_basis
from .network import rattlers
from .steady import Z, SteadyState, steady_from_series, steady_state

WINDOW_BLOCKS = 8
SERIES = ("kinetic_energy", "pressure", "coordination")
UNITS = {"kinetic_energy": "J", "pressure": "N/m", "coordination": "1"}


class ObservableSeries(Analysis):
    """Per-frame pressure and coordination of a run (module docstring).

    Results: ``pressure``, ``pressure_contact``, ``pressure_kinetic`` [N/m] and
    ``coordination`` averaged over the analysed frames (with block errors), and
    ``results.series.<name>`` frame by frame (``times`` [s])."""

    needs_contacts = True
    units = {"pressure": "N/m", "pressure_contact": "N/m", "pressure_kinetic": "N/m",
             "coordination": "1"}

    def _prepare(self) -> None:
        first = next(self._run.frames(), None)
        from .contacts import Snapshot
        self.domain = domain_info(self._run, first, Snapshot(first, None, 0, 0.0,
                                                             self._run.roles()).free)

    def _single_frame(self, snap) -> dict:
        fr, geo = snap.frame, snap.geometry
        free = snap.free
        A = self.domain.area
        pc = 0.5 * float(np.einsum("ij,ij->", geo.f, geo.b)) / A if geo.i.size else 0.0
        x, v, m = fr.x[free], fr.v[free], fr.mass[free]
        if self.domain.is_annulus and x.size:
            r, er, et = polar_basis(x)
            vr, vt = np.einsum("ij,ij->i", v, er), np.einsum("ij,ij->i", v, et)
            ring = np.floor((r - r.min()) / self.domain.d_mean).astype(np.intp)
            mass = np.bincount(ring, m)
            vt_ring = np.bincount(ring, m * vt) / np.where(mass > 0, mass, 1.0)
            pk = 0.5 * float(np.sum(m * (vr ** 2 + (vt - vt_ring[ring]) ** 2))) / A
        elif x.size:
            vm = np.sum(m[:, None] * v, axis=0) / np.sum(m)
            pk = 0.5 * float(np.sum(m[:, None] * (v - vm) ** 2)) / A
        else:
            pk = 0.0
        # coordination of the non-rattlers, as ContactNetwork counts it
        free_rows = np.flatnonzero(free)
        nf = free_rows.size
        pos = np.full(fr.id.size, -1)
        pos[free_rows] = np.arange(nf)
        i = pos[geo.i]
        jf = geo.free_pair
        j = np.where(jf, pos[geo.j], 0)
        rat = rattlers(i, j, jf, nf)
        live = ~rat[i] & np.where(jf, ~rat[j], True)
        count = np.bincount(i[live], minlength=nf) + np.bincount(j[live & jf], minlength=nf)
        nnr = int((~rat).sum())
        z = float(count[~rat].sum() / nnr) if nnr else 0.0
        for name, value in (("pressure", pc + pk), ("pressure_contact", pc),
                            ("pressure_kinetic", pk), ("coordination", z)):
            self._record(name, value)
        return {"x": np.array([pc + pk, pc, pk, z])}

    def _derive(self, mean: dict) -> dict:
        p, pc, pk, z = mean["x"]
        return {"pressure": float(p), "pressure_contact": float(pc),
                "pressure_kinetic": float(pk), "coordination": float(z)}


@dataclass
class Drift:
    """The straight line through the block means of a series over the averaging window:
    ``slope`` per block and its standard error ``slope_err`` (from the means' scatter about
    the line, ``blocks - 2`` degrees of freedom); ``change``: the line's change from the
    first to the last block, relative to the window's mean; ``drifts``: ``|slope| > Z
    slope_err``; ``tested``: the window had ``2 WINDOW_BLOCKS`` frames or more."""

    slope: float = math.nan
    slope_err: float = math.nan
    change: float = math.nan
    mean: float = math.nan
    blocks: int = 0
    drifts: bool = False
    tested: bool = False

    def describe(self) -> str:
        if not self.tested:
            return "too few frames in the window to test for a drift"
        return (f"changes by {self.change:+.1%} over the window"
                f" ({self.slope / self.slope_err if self.slope_err else math.inf:+.1f} "
                f"standard errors of the slope{'' if self.drifts else ', within ' + f'{Z:g}'})")


def window_drift(t, y, t_start: float, blocks: int = WINDOW_BLOCKS) -> Drift:
    """:class:`Drift` of the series ``y`` (n,) at times ``t`` (n,) [s] over ``t >= t_start``:
    ``blocks`` consecutive blocks of equal length aligned on the last frame."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    w = y[t >= t_start - 1e-12 * max(1.0, abs(t_start))]
    w = w[np.isfinite(w)]
    if w.size < 2 * blocks:
        return Drift(mean=float(np.mean(w)) if w.size else math.nan)
    L = w.size // blocks
    means = w[w.size - L * blocks:].reshape(blocks, L).mean(axis=1)
    k = np.arange(blocks, dtype=float) - 0.5 * (blocks - 1)
    slope = float(np.sum(k * (means - means.mean())) / np.sum(k * k))
    resid = means - means.mean() - slope * k
    err = math.sqrt(float(np.sum(resid ** 2)) / (blocks - 2) / float(np.sum(k * k)))
    mean = float(w.mean())
    change = slope * (blocks - 1) / abs(mean) if mean else math.nan
    return Drift(slope, err, change, mean, blocks, bool(abs(slope) > Z * err), True)


@dataclass
class Steadiness:
    """The outcome of :func:`steadiness`.  ``t_start`` [s]: where the averaging window
    starts; ``reached``: every series steady before half-way and none drifting over the
    window; ``parts``: each series' :class:`~.steady.SteadyState`; ``drift``: each series'
    :class:`Drift` over the window; ``first``, ``last`` [s]: the run's first and last
    frames; ``limiting``: the series whose steady start is the latest."""

    t_start: float
    reached: bool
    parts: dict = field(default_factory=dict)
    drift: dict = field(default_factory=dict)
    first: float = math.nan
    last: float = math.nan

    @property
    def limiting(self) -> str:
        ok = {k: s.t_steady for k, s in self.parts.items() if s.reached}
        return max(ok, key=ok.get) if ok else ""

    @property
    def failures(self) -> list[str]:
        """One phrase per series that is not steady or drifts."""
        out = []
        for k, s in self.parts.items():
            if not s.reached:
                out.append(f"{k.replace('_', ' ')} not steady before half-way ("
                           + ("its last half drifts" if s.drifts else
                              f"steady only from t = {s.t_steady:.3g} s") + ")")
        for k, d in self.drift.items():
            if d.drifts:
                out.append(f"{k.replace('_', ' ')} drifts over the window ({d.describe()})")
        return out

    def describe(self) -> str:
        if self.reached:
            return (f"steady from t = {self.t_start:.3g} s (set by the "
                    f"{self.limiting.replace('_', ' ')}; kinetic energy, pressure and "
                    "coordination each steady by the criterion of lammpsgran.analysis.steady "
                    f"and without a drift beyond {Z:g} standard errors over the window)")
        return ("not steady: " + "; ".join(self.failures) + f"; averaged over the second "
                f"half, from t = {self.t_start:.3g} s")


def steadiness(run, series: ObservableSeries | None = None) -> Steadiness:
    """Steadiness of a run on its kinetic energy, pressure and coordination (module
    docstring).  ``series``: an :class:`ObservableSeries` already run over every frame
    (else it is run here)."""
    from .frames import as_run
    run = as_run(run)
    ke = steady_state(run)
    if series is None:
        series = ObservableSeries(run).run()
    t = np.asarray(series.times, dtype=float)
    res = series.results.series
    data = {"kinetic_energy": (ke.time, ke.energy), "pressure": (t, res.pressure),
            "coordination": (t, res.coordination)}
    parts = {"kinetic_energy": ke,
             "pressure": steady_from_series(t, res.pressure),
             "coordination": steady_from_series(t, res.coordination)}
    first, last = float(t[0]), float(t[-1])
    half = first + 0.5 * (last - first)
    steady = all(s.reached for s in parts.values())
    t_start = max(min(s.t_steady, half) for s in parts.values()) if steady else half
    drift = {k: window_drift(*data[k], t_start) for k in SERIES}
    reached = steady and not any(d.drifts for d in drift.values())
    return Steadiness(float(t_start), bool(reached), parts, drift, first, last)


def as_record(st: Steadiness) -> dict:
    """Plain numbers of a :class:`Steadiness` (JSON: a study's per-run record)."""
    out = {"t_start": st.t_start, "reached": st.reached, "describe": st.describe(),
           "limiting": st.limiting, "failures": st.failures}
    for k in SERIES:
        s, d = st.parts[k], st.drift[k]
        out[k] = {"t_steady": s.t_steady, "reached": bool(s.reached), "drifts_last_half":
                  bool(s.drifts), "window_change": d.change, "window_slope": d.slope,
                  "window_slope_err": d.slope_err, "window_drifts": bool(d.drifts),
                  "window_tested": bool(d.tested)}
    return out


__all__ = ["ObservableSeries", "Steadiness", "Drift", "steadiness", "window_drift",
           "as_record", "SERIES", "SteadyState"]
