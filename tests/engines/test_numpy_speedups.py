"""The NumPy engine's shortcuts change its cost, never its trajectory.

* The neighbour-rebuild test is skipped while a summed-displacement bound proves that no
  disk can have moved half the skin (:func:`integrate._maybe_rebuild`): the list must be
  rebuilt on exactly the steps the exact test (LAMMPS's ``check yes``) picks, with free disks
  flying through a box and a wheel turning, and the trajectory must be the same bit for bit.
* The engine hands its own arrays to :func:`lammpsgran.laws.contact.kinematics_owned`, which
  overwrites them; the public :func:`kinematics` must give the same bits and leave its
  arguments alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lammpsgran.engines.numpy import integrate
from lammpsgran.laws import make_law
from lammpsgran.laws.contact import kinematics, kinematics_owned
from lammpsgran.setup.system import FREE, WALL, WHEEL, System

HOOKE = make_law("hooke", kn=3200.0, gamma_n=1000.0, gamma_t=500.0, mu=0.28)
AREAL = 3.6          # kg/m^2: 1200 kg/m^3 x 3 mm, the scenes' disks


def _flying_system(seed: int = 1) -> System:
    """~150 free disks (d = 10 mm) moving at ~1 m/s in a 0.3 m box of wall disks, around a
    12-disk wheel turning at 20 rad/s: collisions, wall contacts and several rebuilds."""
    rng = np.random.default_rng(seed)
    c = np.array([0.15, 0.15])
    g = np.arange(0.02, 0.29, 0.02)
    free = np.array([(a, b) for a in g for b in g if math.hypot(a - c[0], b - c[1]) > 0.05])
    edge = np.arange(0.0, 0.3001, 0.01)
    walls = np.vstack([np.column_stack([edge, np.zeros_like(edge)]),
                       np.column_stack([edge, np.full_like(edge, 0.3)]),
                       np.column_stack([np.zeros_like(edge[1:-1]), edge[1:-1]]),
                       np.column_stack([np.full_like(edge[1:-1], 0.3), edge[1:-1]])])
    ang = np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)
    wheel = c + 0.03 * np.column_stack([np.cos(ang), np.sin(ang)])
    x = np.vstack([free, walls, wheel])
    role = np.array([FREE] * len(free) + [WALL] * len(walls) + [WHEEL] * len(wheel))
    radius = np.where(role == FREE, rng.choice([0.0048, 0.005, 0.0052], len(x)), 0.005)
    radius[role == WHEEL] = 0.004
    w = 20.0
    v = np.zeros_like(x)
    v[role == FREE] = rng.normal(0.0, 1.0, (len(free), 2))
    rel = wheel - c
    v[role == WHEEL] = w * np.column_stack([-rel[:, 1], rel[:, 0]])
    omega = np.where(role == FREE, rng.normal(0.0, 50.0, len(x)), 0.0)
    omega[role == WHEEL] = w
    return System(x=x, v=v, omega=omega, radius=radius, mass=AREAL * math.pi * radius**2,
                  role=role, box=(-0.05, 0.35, -0.05, 0.35), wheel_center=c, wheel_omega=w)


def _exact_every_step(state, model, moved):
    """What step() did before the bound: LAMMPS's test on every step."""
    if integrate.needs_rebuild(state, model):
        integrate.build_neighbors(state, model)


def _run(system: System, steps: int):
    m_eff = AREAL * math.pi * 0.0048**2 / 2
    model, state = integrate.make_model(system, HOOKE, HOOKE.contact_time(m_eff) / 50)
    integrate.setup(state, model)
    rebuilt_at = []
    for _ in range(steps):
        before = state.rebuilds
        integrate.step(state, model)
        if state.rebuilds != before:
            rebuilt_at.append(state.step)
    return state, rebuilt_at


def test_rebuild_bound_rebuilds_on_the_exact_tests_steps_and_changes_no_bit(monkeypatch):
    system = _flying_system()
    with monkeypatch.context() as m:
        m.setattr(integrate, "_maybe_rebuild", _exact_every_step)
        reference, ref_steps = _run(system, 600)
    calls = []
    exact = integrate.needs_rebuild

    def counted(state, model):
        calls.append(state.step)
        return exact(state, model)

    monkeypatch.setattr(integrate, "needs_rebuild", counted)
    state, steps = _run(system, 600)
    assert len(ref_steps) >= 3, "the test system must rebuild its list several times"
    assert steps == ref_steps
    for k in ("x", "v", "omega", "f", "torque"):
        assert np.array_equal(getattr(state, k), getattr(reference, k)), k
    # the bound did its job: most steps skipped the exact test, yet every rebuild step ran it
    assert len(calls) < 0.8 * 600
    assert set(steps) <= set(calls)


def test_rebuild_bound_starts_afresh_when_positions_change_outside_step():
    """A state whose step counter did not come through step() (e.g. a checkpoint loaded into
    it) has its bound measured from the displacements on its next step, and is rebuilt
    at once when a disk has moved past half the skin."""
    system = _flying_system(seed=2)
    m_eff = AREAL * math.pi * 0.0048**2 / 2
    model, state = integrate.make_model(system, HOOKE, HOOKE.contact_time(m_eff) / 50)
    integrate.setup(state, model)
    integrate.step(state, model)
    assert math.isfinite(state.drift) and state.drift > 0.0
    rebuilds = state.rebuilds
    state.step += 5                      # as if the state had been replaced
    state.x[0, 0] += 0.1 * model.skin    # a disk moved a little meanwhile: no rebuild yet,
    integrate.step(state, model)         # but the bound holds that displacement
    assert state.rebuilds == rebuilds
    assert state.drift == float(np.abs(state.x - state.x_build).max())   # measured afresh
    assert state.drift > 0.05 * model.skin
    state.step += 5
    state.x[0, 0] += 0.5 * model.skin    # now past half the skin: rebuilt at once
    integrate.step(state, model)
    assert state.rebuilds == rebuilds + 1
    assert state.drift == 0.0 and state.drift_step == state.step


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kinematics_owned_matches_kinematics_and_kinematics_keeps_its_arguments(seed):
    rng = np.random.default_rng(seed)
    m = 257
    dx, dy = rng.normal(0.0, 0.01, (2, m))
    rsq = dx * dx + dy * dy
    radsum = np.sqrt(rsq) * rng.uniform(1.0, 1.1, m)
    vrx, vry, wsum = rng.normal(0.0, 1.0, (3, m))
    meff = rng.uniform(1e-4, 3e-4, m)
    args = [dx, dy, rsq, radsum, vrx, vry, wsum, meff]
    copies = [a.copy() for a in args]
    k = kinematics(*args)
    for a, b in zip(args, copies):
        assert np.array_equal(a, b), "kinematics() must not touch its arguments"
    o = kinematics_owned(np.vstack([dx, dy]), rsq.copy(), radsum.copy(),
                         np.vstack([vrx, vry]), wsum.copy(), meff)
    for name in ("dx", "dy", "r", "rinv", "rsqinv", "overlap", "vnnr", "vtr1", "vtr2"):
        assert np.array_equal(getattr(k, name), getattr(o, name)), name
    # and the LAMMPS expressions (pair_gran_hooke.cpp) they stand for
    r = np.sqrt(rsq)
    vnnr = vrx * dx + vry * dy
    vn_scale = vnnr * (1.0 / rsq)
    wr = wsum * (1.0 / r)
    assert np.array_equal(k.vtr1, (vrx - dx * vn_scale) + dy * wr)
    assert np.array_equal(k.vtr2, (vry - dy * vn_scale) - dx * wr)
    assert np.array_equal(k.overlap, radsum - r)
    # the force of a law is the same through either path
    a = HOOKE.pair_force(k)
    b = HOOKE.pair_force(o)
    for p, q in zip(a[:3], b[:3]):
        assert np.array_equal(p, q)
