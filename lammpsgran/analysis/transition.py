"""Fits across a Couette study's runs: the jamming transition and the fluidity length.

**The transition** (Howell, Behringer & Veje, PRL 82, 5241 (1999): a continuous transition
at packing fraction ``gamma_c ~ 0.776`` with the mean stress as order parameter).
:func:`locate_transition` fits a hinge, ``P(phi) = a max(0, phi - phi_c)``, to the mean
pressure of each run by weighted least squares (weights ``1 / err^2``, an error floor of
``ERR_FLOOR`` of the largest pressure so that a run whose blocks agree by chance does not
dominate), scanning ``phi_c`` on a fine grid (``a`` is linear given ``phi_c``).  Its
uncertainty is the range of ``phi_c`` with ``chi^2 <= chi^2_min + s`` (``s = max(1,
chi^2_min / (n - 2))``: the Delta chi^2 = 1 interval, widened by the reduced chi^2 when the
hinge does not describe the points to their errors).  A hinge is the simplest continuous
onset (Howell et al. fitted a power law; with 7-9 points the exponent is not constrained);
``phi_c`` is where the stress leaves zero.  Model-free beside it, ``bracket``: the two grid
points between which the pressure (averaged over the runs at one packing fraction) rises
above ``BRACKET = 5%`` of its largest value for good.
A second, independent marker:
:func:`crossing`, where the coordination of the non-rattlers first reaches a level (3, the
isostatic coordination of frictional disks in the limit of infinite friction; 4 without
friction) by linear interpolation.

**The fluidity length** (Kamrin & Koval, PRL 108, 178301 (2012), nonlocal granular fluidity):
the fluidity ``g = gamma_dot / mu`` obeys ``xi^2 nabla^2 g = g - g_loc(mu)`` with ``xi = A d /
sqrt|mu - mu_s|``; where the stress ratio is below the yield value ``mu_s`` (away from the
wheel, ``mu = mu_w (R_i / r)^2`` falls) ``g_loc = 0`` and ``g`` decays as ``~exp(-r / xi)``.
:func:`fluidity_length` fits ``ln g = c - x / xi_d`` (``x = (r - R_i) / d``) by weighted least
squares over the shear band's fit window, as :class:`~.couette.CouetteProfiles` fits the
velocity.
"""

from __future__ import annotations

import math

import numpy as np

ERR_FLOOR = 0.02
GRID = 2001
BRACKET = 0.05       # the stress "rises" above this fraction of the grid's largest


def hinge_fit(phi, p, err, phi_c: float) -> tuple[float, float]:
    """(a, chi^2) of ``p = a max(0, phi - phi_c)`` for a given ``phi_c``."""
    h = np.maximum(0.0, np.asarray(phi) - phi_c)
    w = 1.0 / np.asarray(err) ** 2
    shh = float(np.sum(w * h * h))
    a = float(np.sum(w * h * p) / shh) if shh > 0 else 0.0
    chi2 = float(np.sum(w * (p - a * h) ** 2))
    return a, chi2


def locate_transition(phi, pressure, pressure_err) -> dict:
    """The hinge fit of the module docstring over runs (arrays of the same length; NaN
    entries are dropped).  Returns ``{"phi_c", "phi_c_lo", "phi_c_hi", "slope" [N/m per
    unit phi], "chi2", "dof", "n"}`` (NaN when fewer than 3 runs or no pressure rises)."""
    phi, p, e = (np.asarray(a, dtype=float) for a in (phi, pressure, pressure_err))
    ok = np.isfinite(phi) & np.isfinite(p)
    phi, p, e = phi[ok], p[ok], e[ok]
    out = {"phi_c": math.nan, "phi_c_lo": math.nan, "phi_c_hi": math.nan, "slope": math.nan,
           "chi2": math.nan, "dof": max(0, phi.size - 2), "n": int(phi.size),
           "model": "P = a max(0, phi - phi_c)", "bracket": (math.nan, math.nan)}
    if phi.size < 3 or not np.any(p > 0):
        return out
    floor = ERR_FLOOR * float(np.max(np.abs(p)))
    e = np.maximum(np.nan_to_num(e, nan=floor), floor)
    lo, hi = float(phi.min()) - 0.5 * float(np.ptp(phi)), float(phi.max())
    grid = np.linspace(lo, hi, GRID)
    fits = [hinge_fit(phi, p, e, c) for c in grid]
    chi2 = np.array([f[1] for f in fits])
    k = int(np.argmin(chi2))
    dof = max(1, phi.size - 2)
    s = max(1.0, chi2[k] / dof)
    inside = grid[chi2 <= chi2[k] + s]
    out.update(phi_c=float(grid[k]), phi_c_lo=float(inside.min()), phi_c_hi=float(inside.max()),
               slope=fits[k][0], chi2=float(chi2[k]), dof=dof)
    # model-free: the grid step across which the stress rises above BRACKET of its largest
    # value for good (the hinge's phi_c depends on its linear shape, this does not)
    # (runs at the same packing fraction -- several wheel speeds -- are averaged first)
    u, inv = np.unique(np.round(phi, 9), return_inverse=True)
    pu = np.bincount(inv, p) / np.bincount(inv)
    up = pu > BRACKET * float(np.max(pu))
    k_up = int(np.flatnonzero(~up)[-1]) + 1 if (~up).any() else 0
    if 0 < k_up < u.size:
        out["bracket"] = (float(u[k_up - 1]), float(u[k_up]))
    return out


def crossing(phi, values, level: float) -> float:
    """The first ``phi`` at which ``values`` (ordered by ``phi``) reaches ``level``, linearly
    interpolated between neighbouring runs; NaN if it never does (or starts above)."""
    phi, v = np.asarray(phi, dtype=float), np.asarray(values, dtype=float)
    order = np.argsort(phi)
    phi, v = phi[order], v[order]
    ok = np.isfinite(v)
    phi, v = phi[ok], v[ok]
    for k in range(1, phi.size):
        if v[k - 1] < level <= v[k]:
            return float(phi[k - 1] + (level - v[k - 1]) * (phi[k] - phi[k - 1])
                         / (v[k] - v[k - 1]))
    return math.nan


def fluidity_length(distance_d, strain_rate, mu, strain_rate_err=None,
                    window=(math.nan, math.nan)) -> dict:
    """Decay length of the fluidity ``g = |gamma_dot| / |mu|`` in mean diameters, fitted as
    ``ln g = c - x / xi_d`` over ``window`` (x_lo, x_hi) [d] (the shear band's fit window),
    weights ``(g / err_g)^2`` with ``err_g = err_gamma_dot / |mu|`` (at least 2% of g).
    Returns ``{"xi_d", "xi_d_err", "amplitude", "points", "window"}``."""
    from .couette import fit_exponential
    x = np.asarray(distance_d, dtype=float)
    gd, m = np.abs(np.asarray(strain_rate, dtype=float)), np.abs(np.asarray(mu, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        g = gd / m
        err = (np.abs(np.asarray(strain_rate_err, dtype=float)) / m
               if strain_rate_err is not None else 0.1 * g)
    err = np.maximum(np.nan_to_num(err, nan=np.inf), 0.02 * np.nan_to_num(g))
    lo, hi = window
    out = {"xi_d": math.nan, "xi_d_err": math.nan, "amplitude": math.nan, "points": 0,
           "window": (lo, hi)}
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return out
    sel = (x >= lo) & (x <= hi) & np.isfinite(g) & (g > 0)
    lam, amp, lam_err, n = fit_exponential(x[sel], g[sel], err[sel])
    out.update(xi_d=lam, xi_d_err=lam_err, amplitude=amp, points=n)
    return out
