"""When a run reached steady state: a stated criterion on the kinetic energy of the grains.

The series is the total kinetic energy of the free disks, ``E(t) = ke_trans + ke_rot``
[J], one value per frame, from ``thermo.csv`` (both engines write it at the dump steps, so
this costs no pass over the dumps).  In a sheared cell it rises from rest as the wheel drags
the grains into motion and settles around the flow's mean; in an unsettled start it first
spikes with the release of the packing's overlaps.

**Criterion.**  The reference is the last half of the run: its mean ``E_ref`` and the
spread ``s`` (standard deviation, ddof = 1) of the means of ``REF_BLOCKS = 8`` consecutive
blocks of it (block length ``L`` frames, ``block_time`` [s]).  The whole series is cut into
consecutive blocks of the same ``L`` frames, aligned on the last frame.  A block *deviates*
when its mean differs from ``E_ref`` by more than ``Z = 3`` times ``s`` (a block of the
steady flow deviates with probability ~0.3%: the scatter of a block mean is ``s``).  The
steady state starts with the first block after the last deviating one, and no earlier than
the first frame at which ``E`` itself reaches ``E_ref`` (a block straddling the start-up can
pass on its mean when the flow fluctuates strongly): ``t_steady`` [s].  The reference must itself be stationary: a
straight line fitted to its 8 block means must not have a slope beyond ``Z`` times the
slope's standard error (a drift, which would also widen ``s``).  When the reference drifts,
or ``t_steady`` falls in the last half, the run never settled by this criterion:
``reached`` is False.

:func:`lammpsgran.analysis.summary.default_start` averages from ``t_steady`` when the steady
state was reached before half-way (a longer window than the second half alone), else from
half-way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REF_BLOCKS = 8       # blocks of the reference (last) half
Z = 3.0              # a block deviates beyond Z times the spread of the reference blocks
MIN_FRAMES = 2 * REF_BLOCKS * 2   # fewer frames: no criterion, the run's midpoint


@dataclass
class SteadyState:
    """The outcome of :func:`steady_state`.

    ``t_steady`` [s]: when the steady state starts; ``reached``: before half-way;
    ``reference_mean`` [J], ``reference_spread`` [J] (``s``), ``block_time`` [s],
    ``block_frames``; ``time`` (n,) [s] and ``energy`` (n,) [J]: the series; ``block_t0``,
    ``block_mean`` (B,): the blocks' start times [s] and means [J]; ``deviating`` (B,) bool;
    ``first``, ``last`` [s]: the run's first and last frames; ``drifts``: the reference half
    has a significant trend; ``criterion``: one line for reports."""

    t_steady: float
    reached: bool
    reference_mean: float
    reference_spread: float
    block_time: float
    block_frames: int
    time: np.ndarray
    energy: np.ndarray
    block_t0: np.ndarray
    block_mean: np.ndarray
    deviating: np.ndarray
    first: float
    last: float
    drifts: bool = False

    @property
    def criterion(self) -> str:
        return (f"the kinetic energy of the grains: the first block of {self.block_frames} "
                f"frames ({self.block_time:.3g} s) after which no block mean deviates from the "
                f"last half's mean ({self.reference_mean:.3g} J) by more than {Z:g} times the "
                f"spread of that half's {REF_BLOCKS} block means ({self.reference_spread:.2g} "
                "J)")

    def describe(self) -> str:
        if self.reached:
            return (f"steady from t = {self.t_steady:.3g} s (criterion: {self.criterion})")
        why = ("the last half drifts (its block means trend beyond 3 standard errors)"
               if self.drifts else f"t = {self.t_steady:.3g} s of {self.first:.3g}-"
               f"{self.last:.3g} s")
        return f"not steady before half-way by the criterion ({why}): {self.criterion}"


def steady_state(run) -> SteadyState:
    """The steady-state start of a run (module docstring): a Run or a run-directory path."""
    from .frames import as_run
    run = as_run(run)
    th = run.thermo
    t = np.asarray(th.get("time", []), dtype=float)
    e = np.asarray(th.get("ke_trans", []), dtype=float) + np.asarray(th.get("ke_rot", []),
                                                                      dtype=float)
    if t.size == 0:
        from .frames import frame_times
        first, last, _ = frame_times(run)
        t, e = np.array([first, last]), np.zeros(2)
    return steady_from_series(t, e)


def steady_from_series(t: np.ndarray, e: np.ndarray) -> SteadyState:
    """:func:`steady_state` on a given series ``e`` (n,) at times ``t`` (n,) [s]."""
    t, e = np.asarray(t, dtype=float), np.asarray(e, dtype=float)
    first, last = float(t[0]), float(t[-1])
    half = first + 0.5 * (last - first)
    n = t.size
    if n < MIN_FRAMES or not np.all(np.isfinite(e)):
        return SteadyState(half, False, math.nan, math.nan, math.nan, 0, t, e, np.zeros(0),
                           np.zeros(0), np.zeros(0, bool), first, last, False)
    n_ref = n - int(np.searchsorted(t, half))
    L = max(1, n_ref // REF_BLOCKS)
    ref = e[n - L * REF_BLOCKS:]
    ref_means = ref.reshape(REF_BLOCKS, L).mean(axis=1)
    m_ref, s = float(ref.mean()), float(np.std(ref_means, ddof=1))
    k = np.arange(REF_BLOCKS, dtype=float) - 0.5 * (REF_BLOCKS - 1)
    slope = float(np.sum(k * (ref_means - ref_means.mean())) / np.sum(k * k))
    resid = ref_means - ref_means.mean() - slope * k
    slope_err = math.sqrt(float(np.sum(resid ** 2)) / (REF_BLOCKS - 2) / float(np.sum(k * k)))
    drifts = abs(slope) > Z * slope_err
    nb = n // L
    start = n - nb * L
    means = e[start:].reshape(nb, L).mean(axis=1)
    t0 = t[start::L][:nb]
    dev = np.abs(means - m_ref) > Z * s
    if dev.any():
        k = int(np.flatnonzero(dev)[-1]) + 1
        t_steady = float(t0[k]) if k < nb else last
    else:
        t_steady = first
    # a block that straddles the start-up can pass on its mean when the flow fluctuates
    # strongly: the series itself must also have reached the reference mean by then
    # (from below for a flow building up from rest, from above for a decaying burst)
    crossed = np.flatnonzero((e >= m_ref) if e[0] <= m_ref else (e <= m_ref))
    if crossed.size:
        t_steady = max(t_steady, float(t[crossed[0]]))
    interval = (last - first) / max(n - 1, 1)
    return SteadyState(t_steady, t_steady <= half and not drifts, m_ref, s, L * interval, L,
                       t, e, t0, means, dev, first, last, drifts)
