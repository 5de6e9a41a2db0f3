"""One elastic disk: closed forms, convergence, displacements, balance, input errors."""

import numpy as np
import pytest

from lammpsgran.elastic import ElasticInputError, Load, solve_disk
from lammpsgran.elastic.closed_forms import frocht_diametral, hondros_axes, hondros_pressure
from lammpsgran.elastic.disk import DiskSolution, solve_disk_displacement, solve_disk_traction

R, P = 0.01, 100.0          # 1 cm disk, 100 N/m per unit thickness
E, NU = 4.0e6, 0.45
S_CENTRE = 2 * P / (np.pi * 2 * R)      # Brazilian-test centre stress 2P / (pi D)


def _points(n=3000, seed=0, rmax=1.0):
    rng = np.random.default_rng(seed)
    r = rmax * R * np.sqrt(rng.random(n))
    t = 2 * np.pi * rng.random(n)
    return r * np.cos(t), r * np.sin(t)


def _far_from(x, y, angles, dist=0.1 * R):
    keep = np.ones(x.shape, bool)
    for a in angles:
        keep &= np.hypot(x - R * np.cos(a), y - R * np.sin(a)) >= dist
    return x[keep], y[keep]


def _max_rel(a, b, scale=S_CENTRE):
    return max(np.max(np.abs(u - v)) for u, v in zip(a, b)) / scale


def _balanced_point_loads(seed, n=4):
    """n point loads (normal and tangential) with zero net force and torque."""
    from scipy.linalg import null_space
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    # unknowns (f_k, t_k); rows: Fx, Fy, torque / R
    A = np.zeros((3, 2 * n))
    for k, a in enumerate(ang):
        A[:, k] = [-np.cos(a), -np.sin(a), 0.0]
        A[:, n + k] = [-np.sin(a), np.cos(a), 1.0]
    c = null_space(A) @ rng.normal(size=2 * n - 3)
    c *= P / np.max(np.abs(c))
    return [Load(a, c[k], tangential=c[n + k]) for k, a in enumerate(ang)]


# ------------------------------------------------------------------ closed forms
def test_diametral_point_loads_match_frocht_at_default_modes():
    sol = solve_disk(R, [Load(np.pi / 2, P), Load(-np.pi / 2, P)])
    x, y = _far_from(*_points(), (np.pi / 2, -np.pi / 2))
    err = _max_rel(sol.stress(x, y), frocht_diametral(x, y, P, R))
    assert err < 1e-8, err
    sxx, syy, sxy = sol.stress(0.0, 0.0)
    assert sxx == pytest.approx(S_CENTRE, rel=1e-10)
    assert syy == pytest.approx(-3 * S_CENTRE, rel=1e-10)


def test_narrow_gaussian_loads_converge_to_frocht():
    """The series alone (no closed-form point load): narrow Gaussians approach Frocht's field;
    what remains at 0.1 R is the width of the load (Saint-Venant), ~ (width / 0.1)^2 / 0.1."""
    x, y = _far_from(*_points(1500), (np.pi / 2, -np.pi / 2))
    ref = frocht_diametral(x, y, P, R)
    errs = []
    for w, m in ((0.01, 1024), (0.002, 4096)):
        sol = solve_disk(R, [Load(np.pi / 2, P, w), Load(-np.pi / 2, P, w)], modes=m)
        errs.append(_max_rel(sol.stress(x, y), ref))
    assert errs[1] < 0.02 and errs[1] < errs[0] / 5, errs


def test_hondros_arc_loads_and_mode_convergence():
    a = 0.1                                  # half-angle of the loaded arcs [rad]
    p = P / (2 * R * np.sin(a))
    rho = np.linspace(0.0, 0.9, 46)
    (sx_y, sy_y), (sx_x, sy_x) = hondros_axes(rho, p, a)
    errs = {}
    for m in (64, 1024):
        sol = solve_disk_traction(R, lambda th: hondros_pressure(th, p, a), modes=m)
        ay, ax = sol.stress(0 * rho, rho * R), sol.stress(rho * R, 0 * rho)
        errs[m] = _max_rel((ay[0], ay[1], ax[0], ax[1]), (sx_y, sy_y, sx_x, sy_x))
        assert np.max(np.abs(ay[2])) / S_CENTRE < 1e-6    # no shear on the loaded axis
    assert errs[1024] < 0.01 and errs[64] > 10 * errs[1024], errs


def test_uniform_pressure_is_hydrostatic_with_plane_stress_displacement():
    """T_rr = -p on the rim gives sxx = syy = -p and u_r = -(1 - nu) p r / E.  The report's
    eq. 44 (c_0 term, plane strain) would give -(1 + nu)(1 - 2 nu) p r / E instead."""
    p = 3.0e4
    sol = solve_disk_traction(R, lambda th: -p + 0 * th, modes=16, youngs_modulus=E,
                              poisson_ratio=NU)
    x, y = _points(200)
    sxx, syy, sxy = sol.stress(x, y)
    np.testing.assert_allclose(sxx, -p, rtol=1e-12)
    np.testing.assert_allclose(syy, -p, rtol=1e-12)
    np.testing.assert_allclose(sxy, 0, atol=1e-9 * p)
    ur, ut = sol.boundary_displacement(np.linspace(0, 6, 7))
    np.testing.assert_allclose(ur, -(1 - NU) * p * R / E, rtol=1e-10)
    assert abs(-(1 + NU) * (1 - 2 * NU) * p * R / E - ur[0]) > 0.1 * abs(ur[0])
    np.testing.assert_allclose(ut, 0, atol=1e-12 * R)


def test_balanced_point_loads_leave_the_rest_of_the_rim_free():
    loads = _balanced_point_loads(1)
    sol = solve_disk(R, loads)
    th = np.linspace(0, 2 * np.pi, 721)
    d = np.min(np.abs(np.angle(np.exp(1j * (th[:, None] - [ld.angle for ld in loads])))), 1)
    tr, tt = sol.boundary_traction(th[d > 0.05])
    assert np.max(np.abs(tr)) < 1e-9 * S_CENTRE and np.max(np.abs(tt)) < 1e-9 * S_CENTRE


# ------------------------------------------------------------------ displacements
def _fd_strain(sol, x, y, h=1e-7 * R):
    uxp, uyp = sol.displacement(x + h, y)
    uxm, uym = sol.displacement(x - h, y)
    vxp, vyp = sol.displacement(x, y + h)
    vxm, vym = sol.displacement(x, y - h)
    exx = (uxp - uxm) / (2 * h)
    eyy = (vyp - vym) / (2 * h)
    gxy = (vxp - vxm) / (2 * h) + (uyp - uym) / (2 * h)
    return exx, eyy, gxy


@pytest.mark.parametrize("balance", ["strict", "inertial"])
def test_displacement_gradient_obeys_plane_stress_hooke(balance):
    """Strains from finite differences of the displacements equal the plane-stress Hooke strains
    of the stresses: point (Flamant), Gaussian and tangential loads, with and without the
    inertial body force.  This is what fails with the report's eq. 40-45 (plane strain)."""
    loads = _balanced_point_loads(2) + [Load(0.3, 0.5 * P, 0.2), Load(0.3 + np.pi, 0.5 * P, 0.2)]
    if balance == "inertial":
        loads += [Load(2.0, 0.7 * P, tangential=0.2 * P)]
    sol = solve_disk(R, loads, youngs_modulus=E, poisson_ratio=NU, balance=balance, modes=64)
    x, y = _points(300, seed=3, rmax=0.8)
    sxx, syy, sxy = sol.stress(x, y)
    exx, eyy, gxy = _fd_strain(sol, x, y)
    scale = np.max(np.abs([sxx, syy, sxy])) / E
    np.testing.assert_allclose(exx, (sxx - NU * syy) / E, atol=1e-5 * scale)
    np.testing.assert_allclose(eyy, (syy - NU * sxx) / E, atol=1e-5 * scale)
    np.testing.assert_allclose(gxy, 2 * (1 + NU) * sxy / E, atol=1e-5 * scale)


def test_airy_terms_have_the_corrected_displacements_and_report_eq45_fails():
    """A single g_n r^{n+2} cos(n theta) Airy term.  (a) The solver's displacement equals the
    plane-stress formula of the disk module docstring.  (b) The report's eq. 44-45 (plane
    strain) fail the shear strain-displacement relation because of the sign of the g_n term in
    eq. 45; with the sign corrected they pass."""
    n, gn = 3, 1.0e5
    g = np.zeros(n + 1)
    g[n] = gn
    sol = DiskSolution.from_airy(R, g=g, youngs_modulus=E, poisson_ratio=NU)
    r, th = 0.7 * R, np.linspace(0.1, 6.0, 9)
    x, y = r * np.cos(th), r * np.sin(th)
    ux, uy = sol.displacement(x, y)
    ur, ut = ux * np.cos(th) + uy * np.sin(th), -ux * np.sin(th) + uy * np.cos(th)
    # plane-stress displacement up to rigid motion, which is zero at the centre here
    np.testing.assert_allclose(E * ur, (2 - n - (n + 2) * NU) * r ** (n + 1) * gn
                               * np.cos(n * th), rtol=1e-9)
    np.testing.assert_allclose(E * ut, (n + 4 + n * NU) * r ** (n + 1) * gn * np.sin(n * th),
                               rtol=1e-9)

    def report_u(r, th, sign):        # eq. 44-45, g_n term only; sign=+1 is the report
        Eur = -(1 + NU) * (4 * NU + n - 2) * r ** (n + 1) * gn * np.cos(n * th)
        Eut = -(1 + NU) * (-sign * (4 * NU - n - 4) * r ** (n + 1) * gn) * np.sin(n * th)
        return Eur / E, Eut / E

    trt = n * (n + 1) * r ** n * gn * np.sin(n * th)          # T_rtheta of the term
    h = 1e-6

    def shear_strain(sign):
        ur_p, _ = report_u(r, th + h, sign)
        ur_m, _ = report_u(r, th - h, sign)
        _, ut_p = report_u(r + h * R, th, sign)
        _, ut_m = report_u(r - h * R, th, sign)
        _, ut0 = report_u(r, th, sign)
        return (ur_p - ur_m) / (2 * h * r) + (ut_p - ut_m) / (2 * h * R) - ut0 / r

    want = 2 * (1 + NU) * trt / E       # same in plane strain and plane stress
    assert np.max(np.abs(shear_strain(+1) - want)) > 0.5 * np.max(np.abs(want))
    np.testing.assert_allclose(shear_strain(-1), want, rtol=1e-5, atol=1e-6 * np.max(abs(want)))


def test_traction_to_displacement_round_trip_recovers_tractions():
    t = 0.2 * P                   # opposite pairs: no net force; torques cancel pairwise
    loads = [Load(0.4, P, 0.15, tangential=t), Load(0.4 + np.pi, P, 0.15, tangential=t),
             Load(2.0, 0.5 * P, 0.3, tangential=-t),
             Load(2.0 + np.pi, 0.5 * P, 0.3, tangential=-t)]
    m = 64
    sol = solve_disk(R, loads, modes=m, youngs_modulus=E, poisson_ratio=NU)
    n = 1024
    th = 2 * np.pi * np.arange(n) / n
    ur, ut = sol.boundary_displacement(th)
    back = solve_disk_displacement(R, ur, ut, youngs_modulus=E, poisson_ratio=NU, modes=m + 2)
    tr0 = sum(-ld.force * ld.profile(th, R) for ld in loads)
    tt0 = sum(ld.tangential * ld.profile(th, R) for ld in loads)
    tr1, tt1 = back.boundary_traction(th)
    scale = np.max(np.abs(tr0))
    assert np.max(np.abs(tr1 - tr0)) < 1e-6 * scale
    assert np.max(np.abs(tt1 - tt0)) < 1e-6 * scale
    x, y = _points(300, seed=5)
    assert _max_rel(back.stress(x, y), sol.stress(x, y), scale) < 1e-9
    bx, by = back.displacement(x, y)
    ax, ay = sol.displacement(x, y)
    assert np.max(np.hypot(bx - ax, by - ay)) < 1e-9 * np.max(np.abs(ur))


# ------------------------------------------------------------------ balance
def test_single_load_needs_inertial_balance_and_then_is_in_dynamic_equilibrium():
    one = [Load(np.pi / 2, P)]                    # the seed's figure-5 load alone
    with pytest.raises(ElasticInputError, match=r"net force \(.*-100.*\) N/m"):
        solve_disk(R, one)
    sol = solve_disk(R, one, balance="inertial")
    assert sol.net_force == pytest.approx(-1j * P)
    assert sol.body_force == pytest.approx(1j * P / (np.pi * R ** 2))
    # div T + b = 0 inside, by central differences
    x, y = _points(200, seed=7, rmax=0.7)
    h = 1e-6 * R
    sxp, _, sxyp = sol.stress(x + h, y)
    sxm, _, sxym = sol.stress(x - h, y)
    _, syp, syxp = sol.stress(x, y + h)
    _, sym, syxm = sol.stress(x, y - h)
    b = sol.body_force
    fx = (sxp - sxm) / (2 * h) + (syxp - syxm) / (2 * h) + b.real
    fy = (sxyp - sxym) / (2 * h) + (syp - sym) / (2 * h) + b.imag
    assert np.max(np.abs(fx)) < 1e-5 * abs(b) and np.max(np.abs(fy)) < 1e-5 * abs(b)
    th = np.linspace(-np.pi / 2, np.pi / 2 - 0.2, 50) - np.pi / 2 + np.pi     # away from load
    tr, tt = sol.boundary_traction(th)
    assert np.max(np.abs(tr)) < 1e-9 * S_CENTRE and np.max(np.abs(tt)) < 1e-9 * S_CENTRE


def test_torque_is_balanced_by_angular_acceleration():
    loads = [Load(0.0, P, tangential=0.3 * P), Load(np.pi, P, tangential=0.3 * P)]
    with pytest.raises(ElasticInputError, match="net torque"):
        solve_disk(R, loads)
    sol = solve_disk(R, loads, balance="inertial")
    assert sol.net_torque == pytest.approx(2 * 0.3 * P * R)
    assert abs(sol.net_force) < 1e-9 * P
    th = np.linspace(0.3, np.pi - 0.3, 40)
    tr, tt = sol.boundary_traction(np.r_[th, th + np.pi])
    assert np.max(np.hypot(tr, tt)) < 1e-9 * S_CENTRE


# ------------------------------------------------------------------ input errors
@pytest.mark.parametrize("call, match", [
    (lambda: solve_disk(-1.0, [Load(0, 1), Load(np.pi, 1)]), r"radius = -1\.0 .*> 0"),
    (lambda: solve_disk(R, [Load(0, 1), Load(np.pi, 1)], balance="loose"),
     r"balance = 'loose'.*'strict', 'inertial'"),
    (lambda: Load(0.0, 1.0, width=2.0), r"Load.width = 2\.0.*\(0, 1\]"),
    (lambda: Load(0.0, float("nan")), r"Load.force"),
    (lambda: solve_disk(R, [Load(0, 1), Load(np.pi, 1)], modes=1), r"modes = 1"),
    (lambda: solve_disk(R, [1.0]), r"loads\[0\]"),
    (lambda: solve_disk(R, [Load(0, 1), Load(np.pi, 1)]).displacement(0, 0), "youngs_modulus"),
    (lambda: solve_disk(R, [Load(0, 1), Load(np.pi, 1)], youngs_modulus=E, poisson_ratio=0.7),
     r"poisson_ratio = 0\.7.*\(-1, 0\.5\]"),
])
def test_bad_input_names_parameter_value_and_range(call, match):
    with pytest.raises(ElasticInputError, match=match):
        call()
