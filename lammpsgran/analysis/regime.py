"""Which flow regime a sheared granular run is in: the inertial number of its sheared layer,
the local rate exponent of its stress, and the classes they make.

**Inertial number** (GDR MiDi, EPJE 14, 341 (2004); 2D units).  ``I = gamma_dot d /
sqrt(P / rho_2D)``: ``gamma_dot`` [1/s] and ``P`` [N/m] are the coarse-grained strain rate and
pressure of the sheared layer itself, averaged over the profile bins ``band`` (default 0.5-2
mean diameters from the wheel; :func:`layer_inertial_number`), ``d`` [m] the mean diameter.
``P`` is a 2D stress (force per length), so the density that goes with it is the areal mass
density of a disk, ``rho_2D = density * thickness`` [kg/m^2]: ``P / rho_2D`` is a squared
velocity, as ``P_3D / rho`` is in 3D, and ``I`` is the number the 3D definition gives with
``P_3D = P / thickness``.  The rate is the layer's own: where the wheel slips, the grains
shear far more slowly than ``Omega R_i / d``, and that is the rate the grains feel.

**Rate exponent.**  Between two wheel speeds ``Omega_a < Omega_b`` at one packing fraction,
``n = (<ln P>_b - <ln P>_a) / ln(Omega_b / Omega_a)``: the local slope of ``ln P`` against
``ln Omega``, the means taken over the replicas in log space (replicas spread over orders of
magnitude near the transition, and ratios compare logarithms, not differences).  Its
standard error is ``sqrt(s_a^2 / n_a + s_b^2 / n_b) / ln(Omega_b / Omega_a)`` (``s`` the
replicas' standard deviation of ``ln P``), and its 95% interval uses Student's t with the
Welch-Satterthwaite degrees of freedom: with 3 replicas a side that is 2-4 of them, and t is
2.8-4.3, not the normal 1.96 (:func:`rate_exponent`).  ``n = 2`` is Bagnold's inertial
scaling of a volume-controlled flow (``P ~ rho_2D d^2 gamma_dot^2``), ``n = 0`` a
rate-independent, quasi-static stress.

**Regimes** (the usual boundaries of GDR MiDi (2004) and Forterre & Pouliquen, Annu. Rev.
Fluid Mech. 40, 1 (2008)): *collisional* ``I >= 0.1``; *dense inertial* ``1e-3 <= I < 0.1``;
``I < 1e-3`` is *quasi-static* only where the stress is also rate-independent -- the 95%
interval of ``n`` inside ``[-N_QS, N_QS]`` with ``N_QS = 0.3`` (the pressure changes by
less than a factor 2 per decade of wheel speed); a slow point whose ``n`` is not near 0, or
not measured, is called *slow, rate-dependent* or *slow, rate dependence not measured*
(:func:`classify`).
"""

from __future__ import annotations

import math

import numpy as np

BAND_D = (0.5, 2.0)      # [d] from the wheel: the sheared layer whose inertial number is taken
I_QUASI_STATIC = 1e-3
I_COLLISIONAL = 0.1
N_QS = 0.3               # |n| bound of a rate-independent stress (a factor 2 per decade)
CONFIDENCE = 0.95
REGIMES = ("quasi-static", "slow, rate-dependent", "slow, rate dependence not measured",
           "dense inertial", "collisional", "no stress")


def t_quantile(dof: float, confidence: float = CONFIDENCE) -> float:
    """The two-sided Student-t quantile for ``dof`` degrees of freedom (``confidence`` 0.95:
    4.30 for 2, 2.78 for 4, 1.96 in the limit); NaN unless ``dof`` is finite and > 0."""
    if not (isinstance(dof, (int, float)) and math.isfinite(dof) and dof > 0):
        return math.nan
    from scipy.stats import t
    return float(t.ppf(0.5 + 0.5 * confidence, dof))


def layer_inertial_number(distance_d, strain_rate, pressure, d_mean: float, rho_2d: float,
                          band=BAND_D) -> dict:
    """The sheared layer's inertial number (module docstring): ``gamma_dot`` [1/s] and ``P``
    [N/m] averaged over the profile bins with ``band[0] <= x <= band[1]`` (``x``: distance
    from the wheel in mean diameters), ``I = |gamma_dot| d / sqrt(P / rho_2D)`` with
    ``d_mean`` [m] and ``rho_2d`` [kg/m^2].  Returns ``{"I", "gamma_dot", "pressure"}`` (I
    NaN where the band carries no pressure)."""
    x = np.asarray(distance_d, dtype=float)
    sel = (x >= band[0]) & (x <= band[1])
    g = float(np.nanmean(np.abs(np.asarray(strain_rate, dtype=float)[sel]))) if sel.any() \
        else math.nan
    p = float(np.nanmean(np.asarray(pressure, dtype=float)[sel])) if sel.any() else math.nan
    i = g * d_mean / math.sqrt(p / rho_2d) if p > 0 and math.isfinite(g) else math.nan
    return {"I": i, "gamma_dot": g, "pressure": p}


def log_mean(values) -> dict:
    """Mean, standard deviation (ddof = 1) and count of ``ln v`` over the finite positive
    values."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    ln = np.log(v)
    return {"mean": float(ln.mean()) if ln.size else math.nan,
            "sd": float(ln.std(ddof=1)) if ln.size > 1 else math.nan, "n": int(ln.size)}


def rate_exponent(p_slow, p_fast, omega_slow: float, omega_fast: float) -> dict:
    """The local rate exponent between two wheel speeds (module docstring) from the
    replicas' pressures ``p_slow``, ``p_fast`` (sequences, N/m).  Returns ``{"n", "n_err",
    "n_lo", "n_hi", "dof", "t", "n_slow", "n_fast"}``: the interval is NaN with fewer than 2
    replicas at either speed (no replica error to build it from)."""
    a, b = log_mean(p_slow), log_mean(p_fast)
    span = math.log(omega_fast / omega_slow)
    n = (b["mean"] - a["mean"]) / span
    out = {"n": n, "n_err": math.nan, "n_lo": math.nan, "n_hi": math.nan, "dof": math.nan,
           "t": math.nan, "n_slow": a["n"], "n_fast": b["n"],
           "omega_slow": omega_slow, "omega_fast": omega_fast}
    if a["n"] >= 2 and b["n"] >= 2:
        va, vb = a["sd"] ** 2 / a["n"], b["sd"] ** 2 / b["n"]
        se = math.sqrt(va + vb) / span
        dof = ((va + vb) ** 2 / (va ** 2 / (a["n"] - 1) + vb ** 2 / (b["n"] - 1))
               if va + vb > 0 else float(a["n"] + b["n"] - 2))
        t = t_quantile(dof)
        out.update(n_err=se, n_lo=n - t * se, n_hi=n + t * se, dof=dof, t=t)
    return out


def rate_independent(n_lo: float, n_hi: float, bound: float = N_QS) -> bool:
    """Whether an exponent's interval lies inside ``[-bound, bound]``."""
    return bool(math.isfinite(n_lo) and math.isfinite(n_hi) and -bound <= n_lo
                and n_hi <= bound)


def classify(I: float, n_lo: float = math.nan, n_hi: float = math.nan) -> str:
    """The regime of a point (module docstring) from its inertial number ``I`` and, where
    measured, the 95% interval ``[n_lo, n_hi]`` of its local rate exponent."""
    if not (isinstance(I, (int, float)) and math.isfinite(I)):
        return "no stress"
    if I >= I_COLLISIONAL:
        return "collisional"
    if I >= I_QUASI_STATIC:
        return "dense inertial"
    if not (math.isfinite(n_lo) and math.isfinite(n_hi)):
        return "slow, rate dependence not measured"
    return "quasi-static" if rate_independent(n_lo, n_hi) else "slow, rate-dependent"
