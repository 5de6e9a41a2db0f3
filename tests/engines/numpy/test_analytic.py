"""Analytic checks on the NumPy engine alone: head-on collisions and energy conservation.

A head-on collision of two disks is a one-dimensional oscillator in the overlap delta,
``m_eff delta'' = -kn delta - damping``, whose restitution and contact time are closed forms
(:mod:`lammpsgran.contact`).  The engine integrates the full 2D equations with its own
neighbour list and force laws; it must reproduce them within 0.5% (the issue's tolerance).
The timestep is t_c/1000, so the velocity-Verlet error (O(dt^2) ~ 1e-6) and the 1-step
resolution of the contact start and end (removed by linear interpolation of the overlap) stay
far below 0.5%.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lammpsgran.laws import collision as C
from lammpsgran.engines.lammps.styles import ciamarra_to_hooke
from lammpsgran.laws.lennard_jones import lj_stiffness
from lammpsgran.rundir import format as rd
from lammpsgran.laws import ContactLaw, make_law
from lammpsgran.engines.numpy import simulate
from lammpsgran.engines.numpy import integrate
from lammpsgran.setup.system import FREE, WALL, System

R = 0.005          # disk radius [m]
KN = 3.2e3         # seed stiffness [N/m]


def head_on(law: ContactLaw, m1: float, m2: float, *, wall=False, v0=0.1, dt_frac=1e-3):
    """Collide disk 1 (moving at v0) head-on with disk 2 (moving at -v0, or a frozen wall
    disk).  Returns (restitution, contact time, smallest normal force during contact,
    m_eff)."""
    m_eff = m1 if wall else m1 * m2 / (m1 + m2)
    tc_guess = law.contact_time(m_eff)
    if not math.isfinite(tc_guess):
        tc_guess = math.pi / math.sqrt(law.kn / m_eff)
    dt = tc_guess * dt_frac
    gap = 0.2 * v0 * tc_guess                     # touch after ~100 steps
    x = [[0.0, 0.0], [2 * R + gap, 0.0]]
    v2 = 0.0 if wall else -v0
    s = System(x=x, v=[[v0, 0.0], [v2, 0.0]], omega=[0.0, 0.0], radius=[R, R],
               mass=[m1, m2], role=[FREE, WALL if wall else FREE], box=(-1, 1, -1, 1))
    model, st = integrate.make_model(s, law, dt)
    integrate.setup(st, model)
    inv = np.argsort(model.perm)
    a, b = inv[0], inv[1]

    def overlap():
        return 2 * R - math.hypot(*(st.x[:, a] - st.x[:, b]))

    def vrel():
        return float(st.v[0, a] - st.v[0, b])

    v_before = vrel()
    t_in = t_out = None
    prev = overlap()
    min_fn = math.inf
    for k in range(1, int(50 / dt_frac)):
        integrate.step(st, model)
        now = overlap()
        if now > 0:
            t = integrate.pair_terms(st, model, update_history=False)
            if len(t.c):
                min_fn = min(min_fn, float((t.ccel * np.sqrt(t.rsq)).min()))
        if prev <= 0 < now and t_in is None:
            t_in = (k - 1 + prev / (prev - now)) * dt
        if prev > 0 >= now and t_in is not None:
            t_out = (k - 1 + prev / (prev - now)) * dt
            break
        prev = now
    if t_out is None:
        return 0.0, math.inf, min_fn, m_eff
    for _ in range(5):   # the disks have parted: velocities are final
        integrate.step(st, model)
    return -vrel() / v_before, t_out - t_in, min_fn, m_eff


MASS = 7.5e-4   # kg, a 1 cm disk of ~1 g/cm^3 x 1 cm thick


@pytest.mark.parametrize("gamma_n, m2, wall", [(0.0, MASS, False), (300.0, MASS, False),
                                               (1500.0, 2.5 * MASS, False),
                                               (800.0, MASS, True)])
def test_hooke_restitution_and_contact_time(gamma_n, m2, wall):
    law = make_law("hooke", kn=KN, gamma_n=gamma_n)
    e, tc, _, m_eff = head_on(law, MASS, m2, wall=wall)
    e_th, tc_th = C.hooke_collision(KN, gamma_n, m_eff)
    assert e == pytest.approx(e_th, rel=5e-3)
    assert tc == pytest.approx(tc_th, rel=5e-3)


@pytest.mark.parametrize("gamma_n, m1", [
    (1e4, 1.5e-4),    # seed constants, a couette-size disk: gamma/2 < w0 (underdamped)
    (3000.0, MASS),   # gamma/2 < w0
    (1e4, MASS),      # seed gamma on a heavier disk: gamma/2 = 5000 > w0 = 2921 (overdamped)
    pytest.param(4e4, MASS, marks=pytest.mark.slow),  # strongly overdamped: rebounds slowly
])
def test_ciamarra_exact_restitution_and_contact_time(gamma_n, m1):
    """Loading-only damping: the disks always rebound, e = w0 delta_max / v0 (see
    contact.ciamarra_collision), even where damping on both phases would make them stick;
    the normal force is never attractive."""
    law = make_law("ciamarra", kn=KN, gamma_n=gamma_n, gamma_t=8e3, mu=0.28)
    # The damping force is evaluated with the half-step velocity (as LAMMPS does), an O(gamma
    # dt) error: the step must resolve the damping time 1/gamma as well as t_c.
    tc0 = C.ciamarra_collision(KN, gamma_n, m1 / 2)[1]
    e, tc, min_fn, m_eff = head_on(law, m1, m1, dt_frac=min(1e-3, 1e-3 / (gamma_n * tc0)))
    e_th, tc_th = C.ciamarra_collision(KN, gamma_n, m_eff)
    w0 = math.sqrt(KN / m_eff)
    print(f"ciamarra gamma_n={gamma_n:g} m_eff={m_eff:.3g}: gamma/2w0={gamma_n / 2 / w0:.3f} "
          f"e={e:.5f} (theory {e_th:.5f}) t_c={tc:.5e} (theory {tc_th:.5e})")
    assert e == pytest.approx(e_th, rel=5e-3)
    assert tc == pytest.approx(tc_th, rel=5e-3)
    assert min_fn >= 0.0
    assert 0.0 < e < 1.0
    if gamma_n / 2 > w0:   # here gran/hooke would stick; the exact law bounces
        assert C.hooke_collision(KN, gamma_n, m_eff)[0] == 0.0


@pytest.mark.slow
def test_hooke_overdamped_sticks():
    """Damping on both phases, gamma/2 > w0: the overlap decays like exp(r+ t) without
    returning to zero, held by an attractive force (-m_eff r+^2 delta).  After ~30 decay
    times it reaches rounding level and may cross zero: any separation speed left is rounding
    (e < 1e-9), where the exact law rebounds with e = 0.248."""
    law = make_law("hooke", kn=KN, gamma_n=1e4)
    e, tc, min_fn, m_eff = head_on(law, MASS, MASS, dt_frac=2e-3)
    assert 1e4 / 2 > math.sqrt(KN / m_eff)
    assert e < 1e-9
    assert min_fn < 0.0          # gran/hooke turns attractive; ciamarra never does


def test_ciamarra_mapping_same_restitution_and_contact_time_difference():
    """The deck runs ciamarra as gran/hooke with gamma = hooke_gamma_for_restitution (the
    foundation's mapping).  In a head-on collision at the reference m_eff both give the same
    restitution; the contact times differ, by the amount the closed forms predict."""
    m = 1.5e-4                       # couette-size disk; reference m_eff = m/2
    m_eff = m / 2
    mapping = ciamarra_to_hooke(KN, 1e4, m_eff)
    exact = make_law("ciamarra", kn=KN, gamma_n=1e4)
    mapped = make_law("hooke", kn=KN, gamma_n=mapping.hooke_gamma_n)
    e_x, tc_x, _, _ = head_on(exact, m, m)
    e_h, tc_h, _, _ = head_on(mapped, m, m)
    assert e_h == pytest.approx(e_x, rel=5e-3)
    assert e_x == pytest.approx(mapping.restitution, rel=5e-3)
    rel_dt = (tc_h - tc_x) / tc_x
    rel_th = (mapping.hooke_contact_time - mapping.ciamarra_contact_time) / \
        mapping.ciamarra_contact_time
    print(f"mapping: e = {e_x:.5f} (exact) vs {e_h:.5f} (hooke, gamma {mapping.hooke_gamma_n:.1f})"
          f"; t_c = {tc_x:.4e} s (exact) vs {tc_h:.4e} s (hooke): {100 * rel_dt:+.2f}% "
          f"(closed forms {100 * rel_th:+.2f}%)")
    assert rel_dt == pytest.approx(rel_th, abs=5e-3)
    assert abs(rel_dt) > 0.01   # the mapping keeps e, not t_c: a real, reported difference


def test_lennard_jones_conserves_energy(tmp_path):
    """No dissipation: velocity Verlet keeps E = KE + U within its O((w dt)^2) band and does
    not drift.  16 LJ disks, open domain, dt = T/200 of the pair oscillation."""
    eps, sigma = 1e-4, 0.008
    law = make_law("lennard-jones", epsilon=eps, sigma=sigma, cutoff=2.5 * sigma)
    rmin = 2 ** (1 / 6) * sigma
    a = 1.02 * rmin   # a triangular patch, slightly stretched: it breathes and rattles
    g = np.array([[(j + 0.5 * (i % 2)) * a, i * a * math.sqrt(3) / 2]
                  for i in range(4) for j in range(4)])
    rng = np.random.default_rng(4)
    m = 5e-4
    v = rng.normal(0, 0.02, (16, 2))
    v -= v.mean(axis=0)
    s = System(x=g, v=v, omega=np.zeros(16), radius=np.full(16, 0.004), mass=np.full(16, m),
               role=[FREE] * 16, box=(-1, 1, -1, 1))
    w = math.sqrt(lj_stiffness(rmin, eps, sigma) / (m / 2))
    dt = 2 * math.pi / w / 200
    res = simulate(s, law, dt=dt, steps=10000, dump_every=50, rundir=tmp_path)
    assert res["status"] == "ok", res["message"]
    th = rd.read_thermo(tmp_path)
    E = th["ke_trans"] + th["pe"]
    scale = float(np.abs(th["pe"]).max())
    band = np.abs(E - E[0]).max() / scale
    drift = abs(E[-len(E) // 4:].mean() - E[: len(E) // 4].mean()) / scale
    print(f"LJ energy: band {band:.2e}, drift {drift:.2e} of |U|max")
    assert band < 1e-4      # measured 3e-6: velocity Verlet's bounded energy error
    assert drift < 1e-5     # measured 2e-7: no secular drift (symplectic)
    assert th["ke_trans"].std() > 1e-2 * th["ke_trans"].mean()   # energy is exchanged


def test_lj_force_is_minus_gradient():
    r = np.linspace(0.007, 0.02, 50)
    eps, sigma = 1e-4, 0.008
    fpair, u = make_law("lennard-jones", epsilon=eps, sigma=sigma).central_force(r * r, energy=True)
    h = 1e-9
    _, up = make_law("lennard-jones", epsilon=eps, sigma=sigma).central_force((r + h) ** 2, energy=True)
    _, um = make_law("lennard-jones", epsilon=eps, sigma=sigma).central_force((r - h) ** 2, energy=True)
    assert np.allclose(fpair * r, -(up - um) / (2 * h), rtol=1e-5, atol=1e-12)
