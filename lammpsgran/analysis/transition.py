"""The jamming transition across a Couette study's runs, and the fluidity length.

**The transition** (Howell, Behringer & Veje, PRL 82, 5241 (1999): a continuous transition
at packing fraction ``gamma_c ~ 0.776`` with the mean stress as order parameter).  One
absolute criterion locates it in every group of runs: the packing fraction at which the
dimensionless pressure ``P / k_n`` reaches ``LEVEL = 1e-4`` (:func:`level_crossing`).  ``P``
[N/m] is the 2D mean pressure and ``k_n`` [N/m] the normal stiffness of the contact law, so
for linear springs ``P / k_n`` is of the order of the grains' mean overlap in diameters:
at 1e-4 the grains are still rigid, and the stress is carried by a contact network rather
than by collisions alone only where the packing is at or above its shear-jamming point.
Below it the stress of a volume-controlled flow is inertial, ``P ~ rho_2D d^2 gamma_dot^2``,
and falls below any fixed level as the wheel slows; above it a rate-independent stress
remains, which rises from zero at ``phi_c`` by roughly ``k_n (phi - phi_c)``.  So the
crossing moves towards ``phi_c`` (from below) as the wheel slows, and its slow-wheel limit
sits above ``phi_c`` by about ``LEVEL`` in ``phi`` -- far less than the grid's steps.  A
fixed ``P / k_n`` is used rather than a fixed inertial number: ``I`` below the transition
depends on ``phi`` alone in a Bagnold flow (the rate cancels), and a fixed ``I`` marks a
point of that curve, ``phi_c - O(I)``, not where the rigid network appears.

The crossing is read on the replicas: at each packing fraction the mean ``y`` of
``log10(P / k_n)`` over the steady replicas and its standard error (``sd / sqrt(n)``,
``n - 1`` degrees of freedom); ``phi_c`` is where the straight lines between neighbouring
fractions cross the level for good (after the last fraction below it).  Its *bracket* is the
pair of grid fractions between which the level is crossed with each end significant: the
densest fraction below the crossing whose mean lies below the level by more than ``t`` of
its standard errors, and the loosest above it whose mean lies above by as much (``t``:
Student's 95% quantile for its replicas).  Its *interval* is the set of ``phi`` where the
level lies within the interpolated line's 95% band (``t`` with the Welch-Satterthwaite
degrees of freedom of the two ends), the connected part around ``phi_c``.  No error floor:
where the replicas agree closely, the interval is narrow; where a fraction has one replica,
nothing is claimed about it.

**A fitted form**, beside it: the hinge ``P(phi) = a max(0, phi - phi_c)`` (the simplest
continuous onset) fitted to the replica means by weighted least squares, weights ``1 /
se^2`` from the replicas (no floor; fractions with one replica left out), scanning ``phi_c``
on a fine grid (``a`` is linear given ``phi_c``) (:func:`locate_transition`).  Its ``chi^2``
at the replicas' errors and the probability ``p`` of a ``chi^2`` that large are reported;
where ``p < REJECT_P = 0.01`` the hinge is rejected and its ``phi_c`` is not a result.
Its interval, where it stands, is the Delta chi^2 = 1 range.

A second marker: :func:`crossing`, where the coordination of the non-rattlers first reaches
a level (3, the isostatic coordination of frictional disks in the limit of infinite
friction; 4 without friction) by linear interpolation.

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

LEVEL = 1e-4         # P / k_n of the criterion
GRID = 2001
REJECT_P = 0.01      # a fitted form with a chi^2 this improbable is rejected
CONFIDENCE = 0.95


def hinge_fit(phi, p, err, phi_c: float) -> tuple[float, float]:
    """(a, chi^2) of ``p = a max(0, phi - phi_c)`` for a given ``phi_c``."""
    h = np.maximum(0.0, np.asarray(phi) - phi_c)
    w = 1.0 / np.asarray(err) ** 2
    shh = float(np.sum(w * h * h))
    a = float(np.sum(w * h * p) / shh) if shh > 0 else 0.0
    chi2 = float(np.sum(w * (p - a * h) ** 2))
    return a, chi2


def locate_transition(phi, pressure, pressure_err) -> dict:
    """The hinge fit of the module docstring over points (arrays of the same length; points
    with a NaN value or without a positive error are left out).  Returns ``{"phi_c",
    "phi_c_lo", "phi_c_hi", "slope" [N/m per unit phi], "chi2", "dof", "p", "rejected",
    "n"}`` (NaN when fewer than 3 points or no pressure rises)."""
    phi, p, e = (np.asarray(a, dtype=float) for a in (phi, pressure, pressure_err))
    ok = np.isfinite(phi) & np.isfinite(p) & np.isfinite(e) & (e > 0)
    phi, p, e = phi[ok], p[ok], e[ok]
    out = {"phi_c": math.nan, "phi_c_lo": math.nan, "phi_c_hi": math.nan, "slope": math.nan,
           "chi2": math.nan, "dof": max(0, phi.size - 2), "n": int(phi.size), "p": math.nan,
           "rejected": False, "model": "P = a max(0, phi - phi_c)"}
    if phi.size < 3 or not np.any(p > 0):
        return out
    lo, hi = float(phi.min()) - 0.5 * float(np.ptp(phi)), float(phi.max())
    grid = np.linspace(lo, hi, GRID)
    fits = [hinge_fit(phi, p, e, c) for c in grid]
    chi2 = np.array([f[1] for f in fits])
    k = int(np.argmin(chi2))
    dof = phi.size - 2
    inside = grid[chi2 <= chi2[k] + 1.0]
    from scipy.stats import chi2 as chi2_dist
    prob = float(chi2_dist.sf(chi2[k], dof)) if dof > 0 else math.nan
    out.update(phi_c=float(grid[k]), phi_c_lo=float(inside.min()), phi_c_hi=float(inside.max()),
               slope=fits[k][0], chi2=float(chi2[k]), dof=dof, p=prob,
               rejected=bool(math.isfinite(prob) and prob < REJECT_P))
    return out


def _t(dof: float) -> float:
    from .regime import t_quantile
    return t_quantile(dof, CONFIDENCE)


def level_crossing(phi, samples, level: float = LEVEL) -> dict:
    """Where a quantity sampled by replicas crosses ``level`` (module docstring).

    ``phi`` (K,): the grid's packing fractions; ``samples``: K sequences, each the replicas'
    values of the quantity at that fraction *already in the space it is interpolated in*
    (the study passes ``log10(P / k_n)``, and ``level`` as ``log10(LEVEL)``).  Returns
    ``{"phi_c", "interval": (lo, hi), "open_below", "open_above", "bracket": (lo, hi),
    "side"}`` with ``side`` "crossed" (phi_c found), "above" (every fraction at or above
    the level: the transition lies below the grid) or "below" (none reaches it: above the
    grid); the interval NaN where a fraction it needs has fewer than 2 replicas; and
    ``points``, the per-fraction ``phi, mean, se, dof, n``."""
    phi = np.asarray(phi, dtype=float)
    order = np.argsort(phi)
    phi = phi[order]
    samples = [np.asarray([v for v in samples[k] if v is not None], dtype=float)
               for k in order]
    samples = [s[np.isfinite(s)] for s in samples]
    keep = [k for k, s in enumerate(samples) if s.size]
    phi, samples = phi[keep], [samples[k] for k in keep]
    y = np.array([s.mean() for s in samples])
    n = np.array([s.size for s in samples])
    se = np.array([s.std(ddof=1) / math.sqrt(s.size) if s.size > 1 else math.nan
                   for s in samples])
    dof = n - 1.0
    pts = [{"phi": float(a), "mean": float(b), "se": float(c), "dof": float(d), "n": int(m)}
           for a, b, c, d, m in zip(phi, y, se, dof, n)]
    out = {"phi_c": math.nan, "interval": (math.nan, math.nan), "open_below": False,
           "open_above": False, "bracket": (math.nan, math.nan), "side": "none",
           "points": pts, "level": level}
    if phi.size == 0:
        return out
    below = np.flatnonzero(y < level)
    if below.size == 0:
        out["side"] = "above"
        return out
    k = int(below[-1])
    if k == phi.size - 1:
        out["side"] = "below"
        return out
    out["side"] = "crossed"
    f = (level - y[k]) / (y[k + 1] - y[k])
    out["phi_c"] = float(phi[k] + f * (phi[k + 1] - phi[k]))
    # the bracket: significant ends on either side
    sig = [bool(np.isfinite(se[j]) and abs(y[j] - level) > _t(dof[j]) * se[j])
           for j in range(phi.size)]
    lo = next((phi[j] for j in range(k, -1, -1) if sig[j] and y[j] < level), math.nan)
    hi = next((phi[j] for j in range(k + 1, phi.size) if sig[j] and y[j] > level), math.nan)
    out["bracket"] = (float(lo), float(hi))
    # the interval: where the level lies inside the interpolated line's 95% band
    xs, inside = [], []
    for j in range(phi.size - 1):
        ff = np.linspace(0.0, 1.0, 201)
        yy = (1 - ff) * y[j] + ff * y[j + 1]
        va, vb = ((1 - ff) * se[j]) ** 2, (ff * se[j + 1]) ** 2
        with np.errstate(invalid="ignore", divide="ignore"):
            nu = (va + vb) ** 2 / (np.where(va > 0, va ** 2 / dof[j], 0.0)
                                   + np.where(vb > 0, vb ** 2 / dof[j + 1], 0.0))
        tt = np.array([_t(v) for v in nu])
        band = tt * np.sqrt(va + vb)
        xs.append(phi[j] + ff * (phi[j + 1] - phi[j]))
        inside.append(np.where(np.isfinite(band), np.abs(yy - level) <= band, np.nan))
    xs, inside = np.concatenate(xs), np.concatenate(inside)
    c = int(np.argmin(np.abs(xs - out["phi_c"])))
    if not np.all(np.isfinite(inside[max(0, c - 1):c + 2])):
        return out
    a = b = c
    while a > 0 and inside[a - 1] == 1:
        a -= 1
    while b < xs.size - 1 and inside[b + 1] == 1:
        b += 1
    if not np.all(np.isfinite(inside[a:b + 1])):
        return out
    out["interval"] = (float(xs[a]), float(xs[b]))
    out["open_below"] = bool(a == 0 and inside[0] == 1)
    out["open_above"] = bool(b == xs.size - 1 and inside[-1] == 1)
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
