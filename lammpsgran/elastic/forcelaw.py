"""A force law from elasticity: the approach of two pressed disks, and Hooke constants from
material constants (the step the seed report left unfinished, section 3, last paragraph).

Derivation
----------
1. Contact width.  Two equal disks of radius ``R`` pressed by a force ``P`` per unit thickness
   touch over a strip of half-width ``b`` given by 2D Hertz line contact (Hertz 1882; Johnson,
   *Contact Mechanics* (1985), sec. 4.2): ``b^2 = 4 P R* / (pi E*)`` with ``R* = R / 2``
   and, in plane stress (thin disks, our case), ``1 / E* = 1/E + 1/E``, i.e. ``b^2 = 4 P R / (pi
   E)``; the pressure is ``p(s) = (2 P / (pi b^2)) sqrt(b^2 - s^2)``.  (Plane strain: ``E ->
   E / (1 - nu^2)``.)

2. Approach.  In 2D the approach is not local: the half-plane displacement grows like ``log``
   and only a finite body fixes it.  We load the disk solution of :mod:`.disk` with the Hertz
   pressure and read off how much the centre moves toward the contact, ``delta_1 = u(0).e -
   u(R e).e``.  Two counter-loads are offered: ``"diametral"`` (an equal Hertz contact at the
   opposite pole, a disk in a force chain) and ``"inertial"`` (the contact force balanced by
   the disk's deceleration, a binary collision; ``balance="inertial"``).  The approach of the
   two centres is ``delta = 2 delta_1``.

3. Comparison.  The classical 2D result for a cylinder between two line contacts (Johnson
   1985, sec. 5.6, plane strain ``E -> E/(1-nu^2)``) is, per disk, ``delta_1 = (P / (pi E)) (2
   ln(4R/b) - 1)``; :func:`hertz_line_approach` returns ``2 delta_1``.  The disk solution with
   the diametral counter-load reproduces it to 0.02 % at ``b/R < 0.01`` and within 1 % up to
   ``b/R = 0.2`` (tests/elastic/test_forcelaw.py); the inertial counter-load gives an approach
   smaller by ``~0.76 P / (pi E)`` per disk (nu = 0.5), 7-15 % at photoelastic loads.

4. Linearisation.  ``delta(P)`` is not linear (``b`` grows as ``sqrt(P)``), so a Hooke spring
   ``F = k delta`` is a linearisation at a stated typical load ``P0``.  We use the secant
   ``k = P0 t / delta(P0)`` (the spring that gives the right overlap at ``P0``; ``t`` the disk
   thickness, so ``k`` is in N/m); the tangent ``dP/d delta = pi E t / (4 (ln(4R/b) - 1))`` is
   returned as ``kn_tangent``.  The default ``P0`` is the weight of one disk, ``m g``.

5. Damping and time step.  For LAMMPS gran/hooke (and gran/hooke/history, the Cundall-Strack
   law: same normal force) ``F_n = kn delta - m_eff gamma_n v_n`` on both approach and
   rebound is a damped oscillator: ``t_c = pi / sqrt(w0^2 - gamma_n^2 / 4)``, ``w0^2 = kn /
   m_eff``, ``e = exp(-gamma_n t_c / 2)``, inverted as ``gamma_n = 2 w0 |ln e| / sqrt(pi^2 +
   ln^2 e)``.  For the Ciamarra law (seed eq. 11: damping only while the disks approach) the
   approach is damped and the rebound elastic: the overlap peaks at ``t1 = atan2(2 w_d,
   gamma_n) / w_d`` with ``delta_max = (v0 / w0) exp(-gamma_n t1 / 2)``, and the undamped rebound
   returns ``v_out = w0 delta_max``, so ``e = exp(-gamma_n t1 / 2)``; overdamped (``gamma_n / 2 >
   w0``, ``s = sqrt(gamma_n^2/4 - w0^2)``) it still rebounds: ``t1 = ln((g + s)/(g - s)) / (2 s)``,
   ``e = w0 delta_max / v0`` with ``delta_max = v0 (e^{(s-g) t1} - e^{-(s+g) t1}) / (2 s)``, ``g =
   gamma_n / 2``.  ``e(gamma_n)`` falls monotonically from 1 to 0 and is inverted numerically;
   ``t_c = t1 + pi / (2 w0)``.  ``m_eff = m / 2`` for two equal disks of mass ``m = rho pi R^2
   t`` (a wall contact has ``m_eff = m``: a longer contact, so the time step stays safe).
   Tangential: ``kt = 2 (1 - nu) / (2 - nu) kn`` (Mindlin's 1949 ratio of tangential to normal
   stiffness of an elastic contact, taken over as an approximation), ``gamma_t = gamma_n / 2``
   (the LAMMPS default when ``gamma_t`` is NULL).  Recommended ``dt = t_c / 50`` (a common
   choice for soft-disk DEM, e.g. Silbert et al., PRE 64, 051302 (2001)).
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.elastic.errors import ElasticInputError, in_range, one_of, positive
from lammpsgran.laws import REGISTRY, make_law


def linear_models() -> tuple[str, ...]:
    """The registered laws that a material's line contact is linearised into (their
    ``linearises_material``): the spring-dashpot laws."""
    return tuple(n for n, c in REGISTRY.items() if getattr(c, "linearises_material", False))

COUNTERS = ("diametral", "inertial")
PLANES = ("stress", "strain")
G_ACC = 9.81           # m/s^2, for the default typical load (one disk's weight)
DT_PER_CONTACT = 50    # dt = t_c / 50


def _material(E, nu):
    return positive("youngs_modulus", E, "Pa"), in_range("poisson_ratio", nu, -1.0, 0.5,
                                                         lo_open=True)


def _modulus(E, nu, plane):
    one_of("plane", plane, PLANES)
    return E if plane == "stress" else E / (1 - nu * nu)


def hertz_half_width(load_per_thickness, radius, youngs_modulus, poisson_ratio=0.5, *,
                     plane="stress") -> float:
    """Half-width ``b`` [m] of the contact strip of two equal disks, 2D Hertz line contact:
    ``b^2 = 4 P R / (pi E)`` (plane stress; plane strain uses ``E / (1 - nu^2)``).
    load_per_thickness: P [N/m]; radius [m]; youngs_modulus [Pa]."""
    P = positive("load_per_thickness", load_per_thickness, "N/m")
    R = positive("radius", radius, "m")
    E, nu = _material(youngs_modulus, poisson_ratio)
    return math.sqrt(4 * P * R / (math.pi * _modulus(E, nu, plane)))


def hertz_line_approach(load_per_thickness, radius, youngs_modulus, poisson_ratio, *,
                        plane="stress") -> float:
    """Approach of the centres [m] of two equal disks pressed by ``P`` [N/m], 2D Hertz:

    ``delta = 2 (P / (pi E)) (2 ln(4 R / b) - 1)``, ``b`` from :func:`hertz_half_width`
    (Johnson 1985, sec. 5.6; plane stress, plane strain with ``E -> E / (1 - nu^2)``).
    Vectorised over ``load_per_thickness``.
    """
    P = np.asarray(load_per_thickness, dtype=float)
    if np.any(~np.isfinite(P)) or np.any(P <= 0):
        raise ElasticInputError("load_per_thickness", load_per_thickness, "> 0 [N/m]")
    R = positive("radius", radius, "m")
    E, nu = _material(youngs_modulus, poisson_ratio)
    Em = _modulus(E, nu, plane)
    b = np.sqrt(4 * P * R / (np.pi * Em))
    out = 2 * P / (np.pi * Em) * (2 * np.log(4 * R / b) - 1)
    return float(out) if out.ndim == 0 else out


def hertz_pressure(theta, angle, load_per_thickness, radius, half_width) -> np.ndarray:
    """Hertz pressure ``(2P/(pi b^2)) sqrt(b^2 - s^2)`` [Pa] at polar angles ``theta`` of a
    rim, ``s = R (theta - angle)`` the arc length from the contact centre."""
    s = radius * np.angle(np.exp(1j * (np.asarray(theta, dtype=float) - angle)))
    b = half_width
    return np.where(np.abs(s) < b, 2 * load_per_thickness / (np.pi * b * b)
                    * np.sqrt(np.clip(b * b - s * s, 0.0, None)), 0.0)


def disk_approach(load_per_thickness, radius, youngs_modulus, poisson_ratio, *,
                  counter="diametral", modes=None) -> float:
    """Approach of the centres [m] of two equal disks pressed by ``P`` [N/m], from the disk
    solution (:mod:`.disk`, plane stress) with the Hertz pressure of half-width ``b`` on the
    rim and the counter-load ``"diametral"`` or ``"inertial"`` (see module docstring).
    ``modes`` defaults to ``40 R / b`` rounded up to a power of two (>= 1024)."""
    from lammpsgran.elastic.disk import solve_disk_traction
    P = positive("load_per_thickness", load_per_thickness, "N/m")
    R = positive("radius", radius, "m")
    E, nu = _material(youngs_modulus, poisson_ratio)
    counter = one_of("counter", counter, COUNTERS)
    b = hertz_half_width(P, R, E, nu)
    if b > 0.5 * R:
        raise ElasticInputError("load_per_thickness", P, f"< {math.pi * E * R / 16:.4g} N/m "
                                "(contact half-width below R/2: small-strain line contact)")
    if modes is None:
        modes = min(65536, max(1024, 1 << math.ceil(math.log2(40 * R / b))))
    top = math.pi / 2

    def normal(th):
        p = hertz_pressure(th, top, P, R, b)
        if counter == "diametral":
            p = p + hertz_pressure(th, -top, P, R, b)
        return -p

    sol = solve_disk_traction(R, normal, modes=modes, youngs_modulus=E, poisson_ratio=nu,
                              balance="inertial" if counter == "inertial" else "strict")
    ur, _ = sol.boundary_displacement(np.array([top]))
    return float(-2 * ur[0])          # centre displacement is zero in the solver's gauge


def hooke_from_material(youngs_modulus, poisson_ratio, restitution, radius, thickness, density,
                        *, model="hooke", load=None, counter="diametral") -> dict:
    """Hooke-family contact constants from material constants instead of empirical ones.

    youngs_modulus [Pa], poisson_ratio, restitution (0, 1], radius [m], thickness [m], density
    [kg/m^3]; model: "hooke" (LAMMPS gran/hooke), "cundall-strack" (gran/hooke/history, same
    normal law), "ciamarra" (damping only on approach, seed eq. 11); load: the typical contact
    force [N] at which the line-contact law is linearised (default: one disk's weight m g);
    counter: how the disk solution is balanced, "diametral" (force chain) or "inertial".

    Returns ``{"kn" [N/m], "kt" [N/m], "gamma_n" [1/s], "gamma_t" [1/s], "dt" [s],
    "contact_time" [s], "m_eff" [kg], "load" [N], "overlap" [m], "kn_tangent" [N/m],
    "kn_hertz" [N/m], "model", "derivation"}``; see the module docstring for the derivation.
    """
    E, nu = _material(youngs_modulus, poisson_ratio)
    e = in_range("restitution", restitution, 0.0, 1.0, lo_open=True)
    R = positive("radius", radius, "m")
    t = positive("thickness", thickness, "m")
    rho = positive("density", density, "kg/m^3")
    model = one_of("model", model, linear_models())
    m = rho * math.pi * R * R * t
    m_eff = 0.5 * m
    F0 = m * G_ACC if load is None else positive("load", load, "N")
    P0 = F0 / t
    delta = disk_approach(P0, R, E, nu, counter=counter)
    kn = F0 / delta
    b = hertz_half_width(P0, R, E, nu)
    kn_tan = math.pi * E * t / (4 * (math.log(4 * R / b) - 1))
    kn_hertz = F0 / hertz_line_approach(P0, R, E, nu)
    # the law's own solvers (lammpsgran.laws.collision): the restitution fixes gamma_n
    law = make_law(model, kn=kn)
    gamma_n = 0.0 if e >= 1.0 else law.damping_for_restitution(e, m_eff)
    law = law.replace(gamma_n=gamma_n)
    tc = law.contact_time(m_eff)
    kt = 2 * (1 - nu) / (2 - nu) * kn
    derivation = (
        f"kn = F0 / delta(F0) = {kn:.4g} N/m: secant of the disk-solution approach "
        f"({counter} counter-load, plane stress) at the typical load F0 = {F0:.4g} N "
        f"({'one disk weight m g' if load is None else 'given'}), P0 = F0/t = {P0:.4g} N/m, "
        f"Hertz half-width b = {b:.4g} m (b/R = {b / R:.3g}), overlap {delta:.4g} m; "
        f"2D Hertz (Johnson 5.6) gives {kn_hertz:.4g} N/m, tangent stiffness {kn_tan:.4g} N/m. "
        f"m_eff = m/2 = {m_eff:.4g} kg (m = rho pi R^2 t). "
        + f"gamma_n from {law.damping_rule}"
        + f"; kt = 2(1-nu)/(2-nu) kn (Mindlin ratio), gamma_t = gamma_n/2, dt = t_c/"
        f"{DT_PER_CONTACT}.  See lammpsgran/elastic/forcelaw.py.")
    return {"kn": kn, "kt": kt, "gamma_n": gamma_n, "gamma_t": 0.5 * gamma_n,
            "dt": tc / DT_PER_CONTACT, "contact_time": tc, "m_eff": m_eff, "load": F0,
            "overlap": delta, "kn_tangent": kn_tan, "kn_hertz": kn_hertz, "model": model,
            "restitution": e, "derivation": derivation}
