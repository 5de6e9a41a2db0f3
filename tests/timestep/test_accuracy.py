"""The contract of ``dt = "auto"``: at the chosen dt, the worst onset phase keeps the
relative errors of the stiffest contact's restitution and contact time within
``run.accuracy``, on the engine (and integrator) that runs.

First on the one-dimensional collision model (many phases, several laws and accuracies; the
model is the engines' own scheme, ``tests/test_integrators.py``), then on the engines
themselves: real LAMMPS and the NumPy engine, a head-on pair with the couette scene's
contact constants, the initial gap shifted through fractions of ``v dt``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import lammpsgran
from lammpsgran import timestep as T
from lammpsgran.laws import Pair, make_law
from lammpsgran.timestep.evidence.tradeoff import collision_observables

D = 7.4e-3
MASS = 1200.0 * math.pi * (D / 2) ** 2 * 0.003
M_EFF = MASS / 2
PHASES = 1000

LAWS = {   # the built-in scenes' constants
    "couette ciamarra": dict(model="ciamarra", kn=3200.0, gamma_n=1e4, gamma_t=8000.0, mu=0.28),
    "two-disk hooke": dict(model="hooke", kn=3200.0, gamma_n=2000.0, gamma_t=8000.0, mu=0.28),
    "box cundall-strack": dict(model="cundall-strack", kn=3200.0, gamma_n=1000.0,
                               gamma_t=500.0, mu=0.28),
    "undamped hooke": dict(model="hooke", kn=3200.0, gamma_n=0.0),
}
RUNS = [("lammps", "velocity-verlet"), ("numpy", "velocity-verlet"),
        ("numpy", "predictor-corrector")]


def make(name):
    return make_law(**LAWS[name])


@pytest.mark.parametrize("engine,integrator", RUNS)
@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("accuracy", [0.01, 0.003])
def test_auto_dt_meets_the_accuracy_at_the_worst_of_many_phases(name, engine, integrator,
                                                                accuracy):
    # every law runs exactly on both engines: the pick depends on the integrator only
    law = make(name)
    pick = T.accurate_dt(law, M_EFF, accuracy, integrator=integrator)
    e_th, tc_th = law.collision(M_EFF)
    rng = np.random.default_rng(1)
    phi = rng.uniform(0.0, 1.0, PHASES)
    phi[phi == 0.0] = 0.5
    res = T._collide_touching(law, Pair(M_EFF), 1.0, pick["dt"], phi,
                              integrator if engine == "numpy" else "velocity-verlet")
    de = np.abs(res["e"] / e_th - 1.0)
    dtc = np.abs(res["tc"] / tc_th - 1.0)
    assert de.max() <= accuracy and dtc.max() <= accuracy
    # what the manifest shows is what it is
    pred = pick["predicted_errors"]
    assert max(pred["restitution"], pred["contact_time"]) <= accuracy
    assert pred["restitution"] == pytest.approx(de.max(), rel=0.3)
    # and the pick is not needlessly small: at 1.6 x dt some phase breaks the bound
    # (unless dt is capped by t_c/10 or the stability bound)
    if pick["dt"] < 0.7 * pick["time_unit"] / T.MIN_STEPS_PER_CONTACT:
        worse = T.collision_errors(law, M_EFF, 1.0, 1.6 * pick["dt"], integrator=integrator)
        assert worse["error"] > accuracy


def test_the_predictor_corrector_allows_a_much_longer_step():
    law = make("couette ciamarra")
    vv = T.accurate_dt(law, M_EFF, 0.01)["dt"]
    pc = T.accurate_dt(law, M_EFF, 0.01, integrator="predictor-corrector")["dt"]
    assert pc > 8 * vv


def test_lennard_jones_energy_error_is_bounded():
    law = make_law("lennard-jones", epsilon=1e-4, sigma=0.008, cutoff=0.02)
    m = 1.8e-4
    for v in (0.0, 0.3):
        # the pair's impact speed: twice the rms speed of the disks (plan.impact_speed)
        pick = T.accurate_dt(law, Pair(m / 2, 0.0, 2 * v), 0.01)
        kw = {"r0": 0.99 * law.r_min} if v == 0 else {}
        err = T.collide(law, m / 2, 2 * v or 1.0, pick["dt"], phases=200, **kw)["energy_error"]
        assert err.max() <= 0.01


def pair_scene(gap: float, dt, engine: str, integrator: str = "velocity-verlet") -> dict:
    """Two 7.4 mm disks head-on at 0.1 m/s each, ``gap`` apart, the couette constants."""
    return {"name": "pair", "domain": {"shape": "open", "width": 0.06, "height": 0.03},
            "particles": {"diameters": [D], "density": 1200.0, "thickness": 0.003, "list": [
                {"x": 0.02, "y": 0.015, "vx": 0.1},
                {"x": 0.02 + D + gap, "y": 0.015, "vx": -0.1}]},
            "contact": dict(LAWS["couette ciamarra"]),
            "run": {"dt": dt, "duration": 1e-4 / 0.2 + 4e-3, "dump_every": 0,
                    "integrator": integrator}}


@pytest.mark.parametrize("engine,integrator,phases", [
    pytest.param("lammps", "velocity-verlet", 8, marks=pytest.mark.lammps),
    ("numpy", "velocity-verlet", 3),
    ("numpy", "predictor-corrector", 8)])
def test_the_engines_meet_the_default_accuracy(tmp_path, engine, integrator, phases):
    """The issue's table, re-measured: the head-on pair at the default dt and accuracy, the
    gap shifted through ``phases`` fractions of v dt: every phase within 1% in e and t_c of
    the law the engine runs (both: the exact law; LAMMPS as the gran/ciamarra plugin)."""
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    plan = make_plan(load_scene(pair_scene(1e-4, "auto", engine, integrator)))
    dt, acc = plan.dt, plan.scene.run.accuracy
    law = plan.law
    e_th, tc_th = law.collision(M_EFF)
    assert plan.notes["dt_auto"]["predicted_errors"]["restitution"] <= acc
    errs = []
    for k in range(phases):
        gap = 1e-4 + 0.2 * dt * k / phases
        out = tmp_path / f"{k}"
        m = lammpsgran.run(pair_scene(gap, dt, engine, integrator), out, engine=engine,
                           progress=False)
        assert m.status == "ok"
        e, tc = collision_observables(out)
        errs.append((e / e_th - 1, tc / tc_th - 1))
    errs = np.array(errs)
    assert np.abs(errs).max() <= acc, errs
