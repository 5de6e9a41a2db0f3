"""Hertz-Mindlin: the law's own collision against Hertz's closed form and an independent
integration, and real LAMMPS runs against the law (contact time, its v^(-1/5), the
restitution at the automatic dt).  The two engines' agreement is in
``tests/verify/test_crosscheck.py`` (two-disk, three-disk, bounce, a 30-disk box, a
100-disk couette with its wheel; with and without [walls.contact])."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lammpsgran.laws import Pair, make_law
from lammpsgran.laws.hertz_mindlin import (damping_coefficient, effective_modulus,
                                           scaled_collision)

MATERIAL = {"youngs_modulus": 4.0e6, "poisson_ratio": 0.5}
M_EFF, R_EFF = 1.4137e-4, 0.0025       # two disks of the two-disk scene


def law(e=0.9, mu=0.28, **kw):
    return make_law("hertz-mindlin", restitution=e, mu=mu, **MATERIAL, **kw)


def hertz_contact_time(m_eff, r_eff, e_star, v):
    """Hertz's undamped head-on contact time, from energy conservation: the approach stops at
    ``delta_max = (15 m v^2 / (16 E* sqrt(R)))^(2/5)`` and ``t_c = 2 (delta_max / v)
    int_0^1 du / sqrt(1 - u^(5/2)) = 2 (delta_max / v) (2/5) B(2/5, 1/2)``."""
    dmax = (15 * m_eff * v * v / (16 * e_star * math.sqrt(r_eff))) ** 0.4
    beta = math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
    return 2 * dmax / v * 0.4 * beta


def rk4_collision(lw, pair, steps=400_000):
    """(e, t_c) of the dimensional head-on ODE under the law's own 1-D model, RK4, exit by
    linear interpolation: an integration independent of the law's scaled solver."""
    accel = lw.collision_accel(pair)
    t_guess = lw.collision(pair)[1]
    h = 3 * t_guess / steps
    x, u, t = 0.0, pair.speed, 0.0

    def f(x, u):
        return float(accel(np.array([max(x, 1e-300)]), np.array([u]))[0])
    while True:
        k1x, k1u = u, f(x, u)
        k2x, k2u = u + 0.5 * h * k1u, f(x + 0.5 * h * k1x, u + 0.5 * h * k1u)
        k3x, k3u = u + 0.5 * h * k2u, f(x + 0.5 * h * k2x, u + 0.5 * h * k2u)
        k4x, k4u = u + h * k3u, f(x + h * k3x, u + h * k3u)
        xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        un = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        t += h
        if xn <= 0 and t > 0.1 * t_guess:
            s = x / (x - xn)
            return -(u + s * (un - u)) / pair.speed, t - h + s * h
        x, u = xn, un


def test_undamped_contact_time_is_hertz_closed_form():
    lw = law(e=1.0)
    assert damping_coefficient(1.0) == 0.0
    for v in (0.05, 0.2, 0.8):
        e, tc = lw.collision(Pair(M_EFF, R_EFF, v))
        assert e == pytest.approx(1.0, abs=1e-9)
        want = hertz_contact_time(M_EFF, R_EFF, effective_modulus(4.0e6, 0.5), v)
        assert tc == pytest.approx(want, rel=1e-8)
    # the textbook constant: t_c = 2.8683 (m^2 / (R E*^2 v))^(1/5)
    v = 0.3
    es = effective_modulus(4.0e6, 0.5)
    assert lw.collision(Pair(M_EFF, R_EFF, v))[1] == pytest.approx(
        2.8683 * (M_EFF ** 2 / (R_EFF * es ** 2 * v)) ** 0.2, rel=1e-4)


@pytest.mark.parametrize("e", [0.3, 0.5, 0.7, 0.9])
def test_the_restitution_is_the_materials_at_every_impact_speed(e):
    """coeff_restitution's beta gives the restitution it is built from (the scaled
    equation's exit speed, to the solver's 1e-9), and -- the equation being invariant under
    delta -> D delta, t -> D^(-1/4) t -- the same e at any impact speed, with a contact time
    ~ v^(-1/5).  An RK4 integration of the dimensional equation confirms both."""
    assert scaled_collision(damping_coefficient(e))[0] == pytest.approx(e, abs=1e-8)
    lw = law(e)
    speeds = np.array([0.01, 0.1, 1.0, 10.0])
    got = [lw.collision(Pair(M_EFF, R_EFF, float(v))) for v in speeds]
    assert all(g[0] == pytest.approx(e, abs=1e-8) for g in got)
    slope = np.polyfit(np.log(speeds), np.log([g[1] for g in got]), 1)[0]
    assert slope == pytest.approx(-0.2, abs=1e-9)
    e_rk, tc_rk = rk4_collision(lw, Pair(M_EFF, R_EFF, 0.4), steps=60_000)
    e_law, tc_law = lw.collision(Pair(M_EFF, R_EFF, 0.4))
    assert e_rk == pytest.approx(e_law, rel=2e-4)
    assert tc_rk == pytest.approx(tc_law, rel=2e-4)


def test_the_stability_mode_stiffens_with_the_impact_speed():
    """The bound is taken at the peak overlap of an undamped impact at the scene's impact
    speed: the tangent stiffness (3/2) k sqrt(R delta_max) grows as v^(1/5)."""
    lw = law(0.7)
    w = [lw.stability_mode(Pair(M_EFF, R_EFF, v))[0] for v in (0.1, 1.0)]
    assert w[1] / w[0] == pytest.approx(10 ** 0.2, rel=1e-12)
    w_mid, gamma = lw.stability_mode(Pair(M_EFF, R_EFF, 0.3))
    assert 0 < gamma < 2 * w_mid                 # underdamped at e = 0.7
    with pytest.raises(ValueError, match="impact speed"):
        lw.stability_mode(Pair(M_EFF))           # a pair without its speed and radius


def test_a_scene_takes_the_law_from_its_material_and_asks_for_it():
    from lammpsgran.plan import make_plan
    from lammpsgran.scene import SceneError, load_scene
    with pytest.raises(SceneError, match="contact.material = .*required by 'hertz-mindlin'"):
        load_scene("two-disk", ["contact.model=hertz-mindlin"])
    sc = load_scene("two-disk", ["contact.model=hertz-mindlin",
                                 "contact.material.youngs_modulus=4e6",
                                 "contact.material.poisson_ratio=0.5",
                                 "contact.material.restitution=0.8"])
    assert sc.contact.mu == 0.28           # the scene's friction: hertz-mindlin takes mu
    plan = make_plan(sc)
    assert plan.law.to_dict() == {"model": "hertz-mindlin", "youngs_modulus": 4e6,
                                  "poisson_ratio": 0.5, "restitution": 0.8, "mu": 0.28,
                                  "tangential_damping": 1.0}
    # dt = "auto": the collision rule, at the scene's impact speed (the disks meet at 0.2 m/s)
    sp = plan.notes["stiffest_pair"]
    assert sp["impact_speed"] == pytest.approx(0.2)
    auto = plan.notes["dt_auto"]
    assert auto["impact_speed"] == pytest.approx(0.2) and auto["error_at_dt"] <= 0.01
    assert plan.notes["dt_choice"]["rule"] == "collision"
    # the box is a flow under gravity: the flow rule, 1/8 of the bound at a fall's speed
    box = make_plan(load_scene("box", ["contact.model=hertz-mindlin",
                                       "contact.material.youngs_modulus=4e6",
                                       "contact.material.poisson_ratio=0.5",
                                       "contact.material.restitution=0.8"]))
    choice = box.notes["dt_choice"]
    assert choice["rule"] == "flow"
    assert box.notes["stiffest_pair"]["impact_speed"] == pytest.approx(
        math.sqrt(2 * 9.81 * (box.system.box[3] - box.system.box[2])), rel=1e-9)
    assert box.dt == pytest.approx(max(0.125 * choice["flow"]["stability_bound"],
                                       choice["collision_dt"]))


def _two_disk(tmp_path, name, v, e, accuracy=0.01, engine="lammps"):
    """Two equal disks meeting head-on at relative speed ``v`` [m/s], frictionless."""
    from lammpsgran.engines.orchestrator import run_scene
    data = {"name": "hm-pair", "domain": {"shape": "open", "width": 0.1, "height": 0.1},
            "particles": {"diameters": [0.01], "list": [
                {"x": 0.044, "y": 0.05, "vx": v / 2}, {"x": 0.056, "y": 0.05, "vx": -v / 2}]},
            "contact": {"model": "hertz-mindlin", "mu": 0.0,
                        "material": {**MATERIAL, "restitution": e}},
            "run": {"dt": "auto", "duration": 0.004 / v + 0.01, "dump_every": 20,
                    "accuracy": accuracy}}
    m = run_scene(data, tmp_path / name, engine=engine, progress=False)
    assert m.status == "ok", m.message
    return tmp_path / name, m


@pytest.mark.lammps
def test_lammps_head_on_contact_time_is_hertz_and_scales_as_v_to_the_minus_fifth(tmp_path):
    """Real LAMMPS (pair granular), e = 1, three impact speeds a factor 4 apart: the measured
    contact time is Hertz's closed form to the asked accuracy, and falls as v^(-1/5)."""
    from lammpsgran.analysis.collision import NoCollision, first_collision
    speeds, times = [0.05, 0.2, 0.8], []
    acc = 1e-3
    for v in speeds:
        rundir, m = _two_disk(tmp_path, f"v{v}", v, 1.0, accuracy=acc)
        c = first_collision(rundir)
        assert not isinstance(c, NoCollision), c
        assert abs(c.v_in) == pytest.approx(v, rel=1e-9)
        want = hertz_contact_time(c.m_eff, c.r_eff, effective_modulus(4.0e6, 0.5), v)
        assert c.contact_time == pytest.approx(want, rel=acc)
        assert c.restitution == pytest.approx(1.0, abs=acc)
        times.append(c.contact_time)
    slope = np.polyfit(np.log(speeds), np.log(times), 1)[0]
    assert slope == pytest.approx(-0.2, abs=2e-3)


@pytest.mark.lammps
@pytest.mark.parametrize("engine", ["lammps", "numpy"])
def test_measured_restitution_is_the_laws_own_at_the_automatic_dt(tmp_path, engine):
    """At dt = "auto" (run.accuracy = 1%) the restitution and contact time measured in a run
    are the law's own, within that accuracy, on each engine; and the law's own restitution
    is the material's."""
    from lammpsgran.analysis.collision import NoCollision, first_collision
    rundir, m = _two_disk(tmp_path, engine, 0.4, 0.7, engine=engine)
    c = first_collision(rundir)
    assert not isinstance(c, NoCollision), c
    e_law, tc_law = law(0.7, mu=0.0).collision(c.pair)
    assert e_law == pytest.approx(0.7, abs=1e-8)
    assert c.restitution == pytest.approx(e_law, rel=0.01)
    assert c.contact_time == pytest.approx(tc_law, rel=0.01)
    assert m.notes["dt_auto"]["error_at_dt"] <= 0.01
