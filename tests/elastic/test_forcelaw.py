"""Force law from the disk solution: Hertz line contact, and Hooke constants from materials."""

import math

import numpy as np
import pytest

from lammpsgran.elastic import ElasticInputError
from lammpsgran.elastic.forcelaw import (disk_approach, hertz_half_width, linear_models,
                                         hertz_line_approach, hooke_from_material)
from lammpsgran.laws import make_law
from lammpsgran.laws.collision import ciamarra_collision


def ciamarra_rebound(gamma_n, omega0):
    """(e, t_c) of the loading-only law for a unit mass with frequency ``omega0``."""
    return ciamarra_collision(omega0**2, gamma_n, 1.0)

E, NU, R, T, RHO = 4.0e6, 0.5, 4.5e-3, 6.35e-3, 1.06e3    # PSM-4-like disk (see forcelaw doc)


@pytest.mark.parametrize("P, tol", [(0.6, 5e-4), (6.0, 1e-3), (600.0, 1.5e-2)])
def test_disk_solution_reproduces_2d_hertz_approach(P, tol):
    """Diametral Hertz loads on the series solution give Johnson's cylinder compression
    2 (P / pi E)(2 ln(4R/b) - 1); the agreement degrades as b/R grows (half-space assumption)."""
    d_disk = disk_approach(P, R, E, NU, counter="diametral")
    d_hertz = hertz_line_approach(P, R, E, NU)
    assert d_disk == pytest.approx(d_hertz, rel=tol)


def test_inertial_counter_load_gives_a_smaller_log_shifted_approach():
    shifts = []
    for P in (0.6, 6.0, 60.0):
        d_in = disk_approach(P, R, E, NU, counter="inertial")
        d_h = hertz_line_approach(P, R, E, NU)
        assert d_in < d_h
        shifts.append((d_h - d_in) / (2 * P / (math.pi * E)))
    # a load-independent constant in the bracket (2 ln(4R/b) - 1 - c), not a different law
    assert np.ptp(shifts) < 0.03 and 0.5 < np.mean(shifts) < 1.0, shifts


def test_tangent_stiffness_formula_is_the_derivative_of_the_hertz_law():
    P, h = 5.0, 1e-4
    k_num = 2 * h * P / (hertz_line_approach(P * (1 + h), R, E, NU)
                         - hertz_line_approach(P * (1 - h), R, E, NU))
    b = hertz_half_width(P, R, E, NU)
    assert k_num == pytest.approx(math.pi * E / (4 * (math.log(4 * R / b) - 1)), rel=1e-6)
    # the law is not linear: the secant stiffness grows with the load
    assert P / hertz_line_approach(P, R, E, NU) > 0.5 / hertz_line_approach(0.5, R, E, NU)


def _collide(model, kn, gamma, m_eff, v0=0.1, steps=20000):
    """Integrate a head-on normal collision; returns (restitution, contact time)."""
    w0 = math.sqrt(kn / m_eff)
    loading_only = make_law(model).loading_only
    dt = (math.pi / w0) * 3 / steps
    d, v, t = 0.0, v0, 0.0                # overlap and its rate (>0 approaching)

    def acc(d, v):
        damp = gamma * v if (not loading_only or v > 0) else 0.0
        return -kn / m_eff * d - damp

    while True:                           # RK4 until the overlap is gone
        k1v, k1d = acc(d, v), v
        k2v, k2d = acc(d + 0.5 * dt * k1d, v + 0.5 * dt * k1v), v + 0.5 * dt * k1v
        k3v, k3d = acc(d + 0.5 * dt * k2d, v + 0.5 * dt * k2v), v + 0.5 * dt * k2v
        k4v, k4d = acc(d + dt * k3d, v + dt * k3v), v + dt * k3v
        dn = d + dt / 6 * (k1d + 2 * k2d + 2 * k3d + k4d)
        vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if dn <= 0 and t > 0:
            f = d / (d - dn)              # linear interpolation of the exit
            return -(v + f * (vn - v)) / v0, t + f * dt
        d, v, t = dn, vn, t + dt


@pytest.mark.parametrize("model", linear_models())
@pytest.mark.parametrize("e", [0.9, 0.5, 0.05])
def test_hooke_constants_give_the_requested_restitution(model, e):
    c = hooke_from_material(E, NU, e, R, T, RHO, model=model, load=0.05)
    m = RHO * math.pi * R * R * T
    assert c["m_eff"] == pytest.approx(m / 2)
    if not make_law(model).loading_only and e == 0.05:
        assert c["gamma_n"] < 2 * math.sqrt(c["kn"] / c["m_eff"])   # still underdamped
    e_sim, tc_sim = _collide(model, c["kn"], c["gamma_n"], c["m_eff"])
    assert e_sim == pytest.approx(e, rel=2e-3)
    assert tc_sim == pytest.approx(c["contact_time"], rel=2e-3)
    assert c["dt"] == pytest.approx(c["contact_time"] / 50)
    assert c["kt"] == pytest.approx(2 * (1 - NU) / (2 - NU) * c["kn"])
    assert c["gamma_t"] == pytest.approx(c["gamma_n"] / 2)


def test_ciamarra_overdamped_branch_still_rebounds_and_is_continuous():
    w0 = 1.0
    below, at, above = (ciamarra_rebound(g, w0)[0] for g in (2 - 1e-6, 2.0, 2 + 1e-6))
    assert below == pytest.approx(math.exp(-1), rel=1e-5) == at
    assert above == pytest.approx(at, rel=1e-5)
    es = [ciamarra_rebound(g, w0)[0] for g in (0.0, 1.0, 2.0, 5.0, 50.0)]
    assert es[0] == 1.0 and all(a > b > 0 for a, b in zip(es, es[1:]))
    e_sim, _ = _collide("ciamarra", 1.0, 50.0, 1.0, steps=200000)
    assert e_sim == pytest.approx(es[-1], rel=5e-3)


def test_typical_photoelastic_disk_stiffness_is_the_hertz_secant_at_its_weight():
    c = hooke_from_material(E, NU, 0.8, R, T, RHO)
    m = RHO * math.pi * R * R * T
    assert c["load"] == pytest.approx(m * 9.81)
    delta_h = hertz_line_approach(c["load"] / T, R, E, NU)
    assert c["kn"] == pytest.approx(c["load"] / delta_h, rel=2e-3)
    assert "secant" in c["derivation"] and "weight" in c["derivation"]


@pytest.mark.parametrize("kw, match", [
    (dict(restitution=0.0), r"restitution = 0\.0.*\(0, 1\]"),
    (dict(restitution=1.5), r"restitution = 1\.5"),
    (dict(model="hertz"), r"model = 'hertz'.*'hooke', 'ciamarra', 'cundall-strack'"),
    (dict(radius=-1e-3), r"radius = -0\.001.*> 0"),
    (dict(poisson_ratio=0.6), r"poisson_ratio = 0\.6"),
])
def test_bad_material_input_is_named(kw, match):
    args = dict(youngs_modulus=E, poisson_ratio=NU, restitution=0.8, radius=R, thickness=T,
                density=RHO)
    args.update(kw)
    with pytest.raises(ElasticInputError, match=match):
        hooke_from_material(**args)
