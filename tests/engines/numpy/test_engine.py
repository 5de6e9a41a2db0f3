"""The NumPy engine's pieces: neighbour search, force laws, integrator, run directory."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lammpsgran.rundir import format as rd
from lammpsgran.laws import make_law
from lammpsgran.laws.contact import kinematics
from lammpsgran.engines.numpy import simulate
from lammpsgran.engines.numpy import cells
from lammpsgran.engines.numpy import integrate
from lammpsgran.setup.system import FREE, WALL, WHEEL, System, atom_types


# The laws' NumPy forces with their parameters given positionally, as the checks below read.
def _hooke(k, kn, gamma_n, gamma_t, mu):
    return make_law("hooke", kn=kn, gamma_n=gamma_n, gamma_t=gamma_t, mu=mu).pair_force(k)[:3]


def _ciamarra(k, kn, gamma_n, gamma_t, mu):
    return make_law("ciamarra", kn=kn, gamma_n=gamma_n, gamma_t=gamma_t, mu=mu).pair_force(k)[:3]


def _cundall_strack(k, shear1, shear2, kn, kt, gamma_n, gamma_t, mu, dt, update):
    law = make_law("cundall-strack", kn=kn, kt=kt, gamma_n=gamma_n, gamma_t=gamma_t, mu=mu)
    ccel, fs1, fs2, (s1, s2) = law.pair_force(k, (shear1, shear2), dt, update)
    return ccel, fs1, fs2, s1, s2

HOOKE = make_law("hooke", kn=3200.0, gamma_n=1000.0, gamma_t=500.0, mu=0.28)
HISTORY = make_law("cundall-strack", kn=3200.0, kt=900.0, gamma_n=1000.0, gamma_t=500.0,
                     mu=0.28)


# ------------------------------------------------------------------------- neighbours
@settings(max_examples=60, deadline=None)
@given(n=st.integers(0, 300), spread=st.floats(0.01, 2.0), seed=st.integers(0, 10_000),
       cutoff=st.floats(0.0, 0.2), with_radius=st.booleans(), with_exclude=st.booleans())
def test_cell_list_finds_exactly_the_brute_force_pairs(n, spread, seed, cutoff, with_radius,
                                                       with_exclude):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-spread, spread, (n, 2))
    radius = rng.uniform(0.0, 0.05, n) if with_radius else None
    exclude = rng.random(n) < 0.3 if with_exclude else None
    nl = cells.neighbor_pairs(x, cutoff, radius=radius, exclude=exclude)
    ref = cells.brute_force_pairs(x, cutoff, radius=radius, exclude=exclude)
    assert np.array_equal(nl.key, ref)
    assert np.all(nl.i < nl.j)


def test_cell_list_cost_is_linear():
    """Candidates per disk stay bounded as the system grows (O(n), not O(n^2))."""
    per_disk = []
    for n in (1000, 16000):
        side = math.sqrt(n) * 0.01
        x = np.random.default_rng(1).uniform(0, side, (n, 2))
        a, _ = cells.cell_candidates(x.T.copy(), 0.012)
        per_disk.append(len(a) / n)
    assert per_disk[1] < 1.2 * per_disk[0]


def test_rebuild_only_after_half_skin_and_history_survives():
    """Cundall-Strack history is carried across a rebuild by pair key; rebuilds happen only
    when a disk has moved more than half the skin."""
    r = 0.005
    s = System(x=[[0.0, 0.0], [0.0099, 0.0], [0.05, 0.0]], v=[[0.0, 0.02], [0.0, -0.02],
                                                            [0.5, 0.0]],
               omega=[0.0, 0.0, 0.0], radius=[r, r, r], mass=[1e-3] * 3, role=[FREE] * 3,
               box=(-1, 1, -1, 1))
    model, state = integrate.make_model(s, HISTORY, 1e-5, skin=0.002)
    integrate.setup(state, model)
    assert state.rebuilds == 1
    for _ in range(10):
        integrate.step(state, model)
    assert state.rebuilds == 1                      # the fast disk moved 0.05 mm < 1 mm
    key = state.nlist.key.copy()
    before = state.shear[:, state.nlist.key == key[0]].copy()
    assert np.abs(before).max() > 0                 # the sheared pair has history
    integrate.build_neighbors(state, model)         # forced rebuild: history carried
    after = state.shear[:, state.nlist.key == key[0]]
    assert np.array_equal(before, after)
    for _ in range(400):
        integrate.step(state, model)                # 0.5 m/s x 4 ms = 2 mm > skin/2
    assert state.rebuilds >= 3


# ------------------------------------------------------------------------------ laws
def _kin(dx, dy, vr, wsum, radsum=0.0101, meff=5e-4):
    dx, dy = np.atleast_1d(dx).astype(float), np.atleast_1d(dy).astype(float)
    return kinematics(dx, dy, dx * dx + dy * dy, np.full(dx.shape, radsum),
                             np.full(dx.shape, vr[0]), np.full(dx.shape, vr[1]),
                             np.full(dx.shape, wsum), np.full(dx.shape, meff))


def test_hooke_normal_force_and_sign_conventions():
    k = _kin(0.01, 0.0, (-0.1, 0.0), 0.0)          # i right of j, approaching
    ccel, fs1, fs2 = _hooke(k, 3200.0, 100.0, 0.0, 0.0)
    fn = float((ccel * k.r)[0])
    assert fn == pytest.approx(3200 * 1e-4 + 5e-4 * 100.0 * 0.1)   # spring + dashpot, push
    assert fs1[0] == 0.0 and fs2[0] == 0.0


def test_tangential_force_opposes_slip_and_is_capped():
    # i above j (n = +y), relative surface slip along +x: friction on i along -x.
    k = _kin(0.0, 0.01, (0.3, 0.0), 0.0)
    ccel, fs1, fs2 = _hooke(k, 3200.0, 0.0, 1e6, 0.28)
    assert fs1[0] < 0 and fs2[0] == pytest.approx(0.0, abs=1e-15)
    assert abs(fs1[0]) == pytest.approx(0.28 * 3200 * 1e-4)       # Coulomb cap
    # spin of i (counter-clockwise, contact point at its bottom moves +x) adds to the slip:
    # vtr = v_t - (r_i w_i + r_j w_j) z x n, with z x n = -x for n = +y
    k2 = _kin(0.0, 0.01, (0.0, 0.0), 0.002)
    assert k2.vtr1[0] == pytest.approx(0.002 / 0.01 * 0.01)


def test_ciamarra_damps_only_on_approach_and_never_attracts():
    approach = _kin(0.0099, 0.0, (-0.5, 0.0), 0.0, radsum=0.01)
    recede = _kin(0.0099, 0.0, (0.5, 0.0), 0.0, radsum=0.01)
    for k, damped in ((approach, True), (recede, False)):
        cc, _, _ = _ciamarra(k, 3200.0, 1e4, 0.0, 0.0)
        ch, _, _ = _hooke(k, 3200.0, 1e4, 0.0, 0.0)
        spring = 3200.0 * 1e-4
        assert (cc * k.r)[0] >= 0.0
        if damped:
            assert (cc * k.r)[0] == pytest.approx((ch * k.r)[0])
            assert (cc * k.r)[0] > spring
        else:
            assert (cc * k.r)[0] == pytest.approx(spring)
            assert (ch * k.r)[0] < 0.0                    # gran/hooke turns attractive here


def test_cundall_strack_history_projection_and_rescale():
    k = _kin(0.0, 0.01, (0.05, 0.0), 0.0)
    # a history with a normal component is projected onto the tangent plane
    _, _, _, s1, s2 = _cundall_strack(k, np.array([1e-5]), np.array([3e-6]), 3200.0,
                                            900.0, 0.0, 0.0, 10.0, 1e-5, True)
    assert s2[0] == pytest.approx(0.0, abs=1e-20)
    assert s1[0] == pytest.approx(1e-5 + 0.05 * 1e-5)
    # a long spring beyond Coulomb: force rescaled to mu |F_n|, history shortened to match
    _, f1, f2, s1, _ = _cundall_strack(k, np.array([1e-3]), np.array([0.0]), 3200.0,
                                             900.0, 0.0, 0.0, 0.28, 1e-5, True)
    cap = 0.28 * 3200 * 1e-4
    assert math.hypot(f1[0], f2[0]) == pytest.approx(cap)
    assert 900.0 * s1[0] == pytest.approx(cap)
    # no history yet (shrmag == 0) and damping beyond Coulomb: LAMMPS gives no force at all
    _, f1, _, _, _ = _cundall_strack(k, np.array([0.0]), np.array([0.0]), 3200.0, 900.0,
                                           0.0, 1e6, 0.28, 1e-5, False)
    assert f1[0] == 0.0


def test_pair_forces_obey_newton_and_conserve_momentum():
    rng = np.random.default_rng(3)
    n = 60
    x = rng.uniform(0, 0.05, (n, 2))
    s = System(x=x, v=rng.normal(0, 0.1, (n, 2)), omega=rng.normal(0, 10, n),
               radius=rng.uniform(0.003, 0.005, n), mass=rng.uniform(1e-4, 1e-3, n),
               role=[FREE] * n, box=(-1, 1, -1, 1))
    for law in (HOOKE, HISTORY, make_law("lennard-jones", epsilon=1e-5, sigma=0.006,
                                           cutoff=0.015)):
        model, state = integrate.make_model(s, law, 1e-6)
        integrate.setup(state, model)
        assert np.abs(state.f.sum(axis=1)).max() < 1e-12 * np.abs(state.f).max()
        if law.touching:
            # Angular momentum about the origin: a contact adds (x_i - x_j) x F to the orbital
            # part and -(r_i + r_j) (n x F_t) to the spins (full radii as lever arms), so the
            # total torque is sum over contacts of -overlap (n x F_t): not zero, but exactly
            # this -- which pins down the lever-arm convention.
            t = integrate.pair_terms(state, model, update_history=False)
            r = np.sqrt(t.rsq)
            overlap = model.radius[t.i] + model.radius[t.j] - r
            expect = float(np.sum(-overlap * t.tor))
            total = float(np.sum(state.x[0] * state.f[1] - state.x[1] * state.f[0])
                          + state.torque.sum())
            assert abs(expect) > 0
            assert total == pytest.approx(expect, rel=1e-9, abs=1e-18)


# ----------------------------------------------------------------------- integration
def test_free_flight_gravity_and_spin():
    """No contact: exact parabola (velocity Verlet is exact for constant force); spin kept."""
    s = System(x=[[0.0, 0.0]], v=[[0.3, 1.0]], omega=[7.0], radius=[0.005], mass=[1e-3],
               role=[FREE], box=(-10, 10, -10, 10))
    model, state = integrate.make_model(s, HOOKE, 1e-3, gravity=(0.0, -9.81))
    integrate.setup(state, model)
    for _ in range(100):
        integrate.step(state, model)
    t = 0.1
    assert state.x[0, 0] == pytest.approx(0.3 * t, rel=1e-12)
    assert state.x[1, 0] == pytest.approx(1.0 * t - 0.5 * 9.81 * t * t, rel=1e-12)
    assert state.omega[0] == 7.0


def test_wheel_rotates_rigidly():
    c = np.array([0.1, -0.2])
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    xw = c + 0.05 * np.column_stack([np.cos(ang), np.sin(ang)])
    w = -4.0
    v = w * np.column_stack([-(xw[:, 1] - c[1]), xw[:, 0] - c[0]])
    s = System(x=xw, v=v, omega=np.full(8, w), radius=np.full(8, 0.005), mass=np.full(8, 1e-3),
               role=[WHEEL] * 8, box=(-1, 1, -1, 1), wheel_center=c, wheel_omega=w)
    model, state = integrate.make_model(s, HOOKE, 1e-4)
    integrate.setup(state, model)
    for _ in range(250):
        integrate.step(state, model)
    t = 250 * 1e-4
    rot = np.array([[math.cos(w * t), -math.sin(w * t)], [math.sin(w * t), math.cos(w * t)]])
    expect = (xw - c) @ rot.T + c
    inv = np.argsort(model.perm)
    assert np.allclose(state.x[:, inv].T, expect, atol=1e-15)
    assert np.allclose(state.omega, w)


# ------------------------------------------------------------------------ simulate()
def test_simulate_writes_the_run_directory(tmp_path):
    r = 0.005
    s = System(x=[[0.0, 0.02], [0.0, 0.0], [0.011, 0.0]], v=[[0.0, -0.3], [0, 0], [0, 0]],
               omega=[0, 0, 0], radius=[r, r, r], mass=[1e-3, 1e-3, 1e-3],
               role=[FREE, WALL, WALL], box=(-0.05, 0.05, -0.02, 0.05))
    calls = []
    res = simulate(s, HOOKE, gravity=(0, -9.81), dt=1e-5, steps=3000, dump_every=500,
                   rundir=tmp_path, progress=calls.append)
    assert res["status"] == "ok" and res["steps_done"] == 3000
    assert res["ns_per_atom_step"] > 0 and res["neighbor_rebuilds"] >= 1
    frames = list(rd.iter_frames(tmp_path))
    assert [f.step for f in frames] == list(range(0, 3001, 500))
    types, _ = atom_types(s)
    assert np.array_equal(frames[0].type, types) and np.array_equal(frames[0].id, [1, 2, 3])
    assert np.all(frames[-1].f[1:] == 0.0)               # frozen walls show no force
    contacts = list(rd.iter_contacts(tmp_path))
    assert len(contacts) == 7 and sum(len(c.id1) for c in contacts) >= 1
    th = rd.read_thermo(tmp_path)
    assert len(th["step"]) == 7
    assert th["ke_trans"][0] == pytest.approx(0.5 * 1e-3 * 0.09)
    assert th["pe"][0] == pytest.approx(1e-3 * 9.81 * 0.02)
    assert calls[-1] == 3000   # the last completed step


def test_simulate_stops_unstable_runs(tmp_path):
    """A timestep far too long for the contact: the disk tunnels through the floor and
    leaves the box; the run stops as 'unstable' and keeps what it wrote."""
    r = 0.005
    s = System(x=[[0.0, 0.012], [0.0, 0.0]], v=[[0.0, -3.0], [0, 0]], omega=[0, 0],
               radius=[r, r], mass=[1e-3, 1e-3], role=[FREE, WALL], box=(-0.05, 0.05, -0.02, 0.05))
    res = simulate(s, HOOKE, dt=2e-3, steps=1000, dump_every=1, rundir=tmp_path)
    assert res["status"] == "unstable" and "lost atoms" in res["message"]
    assert res["steps_done"] < 1000
    assert len(list(rd.iter_frames(tmp_path))) >= 1
    res = simulate(s, HOOKE, dt=1e-5, steps=100, dump_every=10, rundir=tmp_path / "e",
                   energy_limit=1e-9)
    assert res["status"] == "unstable" and "kinetic energy" in res["message"]


@pytest.mark.parametrize("law", [HOOKE, HISTORY])
def test_blocked_evaluation_equals_whole(law, monkeypatch):
    """Large systems evaluate the neighbour list in blocks; the result is the same."""
    rng = np.random.default_rng(8)
    n = 80
    g = np.array([[i, j] for i in range(10) for j in range(8)], float) * 0.0098
    s = System(x=g + rng.normal(0, 2e-4, (n, 2)), v=rng.normal(0, 0.05, (n, 2)),
               omega=rng.normal(0, 5, n), radius=np.full(n, 0.005), mass=np.full(n, 1e-3),
               role=[FREE] * n, box=(-1, 1, -1, 1))
    runs = []
    for chunk in (integrate.CHUNK, 7):
        monkeypatch.setattr(integrate, "CHUNK", chunk)
        model, state = integrate.make_model(s, law, 1e-5)
        integrate.setup(state, model)
        for _ in range(50):
            integrate.step(state, model)
        runs.append((state.x.copy(), state.f.copy(), state.torque.copy()))
    assert len(integrate._blocks(len(state.nlist))) > 10
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
