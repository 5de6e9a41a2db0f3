"""Analytic head-on collisions of the Hooke family: the one home of the restitution and
contact-time solvers (the laws, the timestep rule, the studies and the elastic force law all
call these).

Conventions: ``delta`` is the overlap [m], ``delta' = d(delta)/dt`` the approach rate [m/s],
``m_eff`` [kg], ``kn`` [N/m], ``gamma_n`` [1/s] with damping force ``m_eff gamma_n delta'``.
"""

from __future__ import annotations

import math


def natural_frequency(kn: float, m_eff: float) -> float:
    """Undamped contact frequency ``w0 = sqrt(kn / m_eff)`` [rad/s]."""
    return math.sqrt(kn / m_eff)


def hooke_collision(kn: float, gamma_n: float, m_eff: float) -> tuple[float, float]:
    """Restitution and contact time of a head-on ``gran/hooke`` collision.

    ``m_eff delta'' + m_eff gamma_n delta' + kn delta = 0`` from ``delta = 0, delta' = v0``.
    Underdamped (``gamma_n / 2 < w0``): ``delta = v0/w_d exp(-gamma_n t/2) sin(w_d t)`` with
    ``w_d = sqrt(w0^2 - gamma_n^2/4)``; the disks part when ``delta`` returns to zero at
    ``t_c = pi / w_d`` (LAMMPS drops the contact when ``r >= r_i + r_j``, the force being
    slightly attractive just before), so ``e = -delta'(t_c)/v0 = exp(-gamma_n t_c / 2)``.
    Overdamped: ``delta`` never returns to zero -- the disks stick (``e = 0``, ``t_c = inf``).

    Returns ``(e, t_c)`` [-, s].
    """
    w0sq = kn / m_eff
    disc = w0sq - 0.25 * gamma_n**2
    if disc <= 0:
        return 0.0, math.inf
    wd = math.sqrt(disc)
    tc = math.pi / wd
    return math.exp(-0.5 * gamma_n * tc), tc


def ciamarra_collision(kn: float, gamma_n: float, m_eff: float) -> tuple[float, float]:
    """Restitution and contact time of a head-on collision under the exact Ciamarra law.

    Damping acts only while ``delta' > 0``.  *Loading* is a damped oscillator from
    ``delta = 0, delta' = v0`` up to the turning point ``t1`` where ``delta' = 0`` and
    ``delta = delta_max``; *unloading* is undamped, so energy ``kn delta_max^2 / 2`` comes back
    in full: ``e = w0 delta_max / v0`` and the unloading lasts a quarter period ``pi/(2 w0)``.

    * underdamped, ``gamma_n/2 < w0``: ``t1 = atan2(2 w_d, gamma_n) / w_d`` and
      ``delta_max = (v0/w0) exp(-gamma_n t1 / 2)``, so ``e = exp(-gamma_n t1 / 2)``;
    * critical, ``gamma_n/2 = w0``: ``delta = v0 t exp(-w0 t)``, ``t1 = 1/w0``, ``e = exp(-1)``;
    * overdamped, ``gamma_n/2 > w0``: with ``s = sqrt(gamma_n^2/4 - w0^2)``,
      ``r± = -gamma_n/2 ± s``, ``delta = v0/(2 s) (exp(r+ t) - exp(r- t))``, the turning point
      ``t1 = ln(r-/r+) / (2 s)`` is finite, so the disks always rebound:
      ``e = w0 delta(t1) / v0``.  (Damping in both phases would make them stick here.)

    Returns ``(e, t_c = t1 + pi/(2 w0))``.
    """
    w0 = natural_frequency(kn, m_eff)
    half = 0.5 * gamma_n
    if abs(half - w0) <= 1e-12 * w0:
        t1 = 1.0 / w0
        e = math.exp(-1.0)
    elif half < w0:
        wd = math.sqrt(w0 * w0 - half * half)
        t1 = math.atan2(2.0 * wd, gamma_n) / wd
        e = math.exp(-half * t1)
    else:
        s = math.sqrt(half * half - w0 * w0)
        # r+ = -half + s cancels for heavy damping: the same number as -w0^2 / (half + s)
        rp = -w0 * w0 / (half + s)
        t1 = 2.0 * math.log((half + s) / w0) / (2.0 * s)      # ln(r-/r+) = 2 ln((half+s)/w0)
        # delta(t1) / v0 computed as exp(rp t1) (1 - exp(-2 s t1)) / (2 s) to avoid cancellation.
        dmax_over_v0 = math.exp(rp * t1) * (-math.expm1(-2.0 * s * t1)) / (2.0 * s)
        e = w0 * dmax_over_v0
    return e, t1 + 0.5 * math.pi / w0


def hooke_gamma_for_restitution(kn: float, m_eff: float, e: float) -> float:
    """The ``gran/hooke`` damping rate [1/s] whose restitution is ``e`` for this ``m_eff``.

    Inverting ``e = exp(-pi gamma / (2 w_d))``, ``w_d = sqrt(w0^2 - gamma^2/4)``, with
    ``L = -ln e``: ``gamma = 2 w0 L / sqrt(pi^2 + L^2)`` (always underdamped for ``e > 0``).
    """
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e!r}")
    lg = -math.log(e)
    return 2.0 * natural_frequency(kn, m_eff) * lg / math.sqrt(math.pi**2 + lg**2)


def ciamarra_gamma_for_restitution(kn: float, m_eff: float, e: float) -> float:
    """The loading-only damping rate [1/s] whose restitution is ``e``: ``e(gamma_n)`` of
    :func:`ciamarra_collision` falls monotonically from 1 to 0, inverted numerically."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e!r}")
    if e == 1.0:
        return 0.0
    from scipy.optimize import brentq
    w0 = natural_frequency(kn, m_eff)
    f = lambda x: ciamarra_collision(kn, x * w0, m_eff)[0] - e  # noqa: E731
    return w0 * brentq(f, 0.0, 1e9, xtol=1e-14, rtol=1e-13, maxiter=500)
