"""The NumPy engine's integrators (``run.integrator``): their stability bounds against the
one-step maps, the engine against the one-dimensional collision model of
:mod:`lammpsgran.timestep`, their error orders, the midpoint rule's parasitic root, and
LAMMPS refusing anything but velocity Verlet before it runs."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from lammpsgran import integrators
from lammpsgran import timestep as T
from lammpsgran.laws import Pair
from lammpsgran.engines.numpy import simulate
from lammpsgran.laws import make_law
from lammpsgran.rundir.format import iter_frames
from lammpsgran.setup.system import FREE, System

D = 7.4e-3                                  # the couette scene's small disk
MASS = 1200.0 * math.pi * (D / 2) ** 2 * 0.003
M_EFF = MASS / 2
V_REL = 0.2                                 # approach speed [m/s]


def law(model: str, gamma: float):
    lw = make_law(model, kn=3200.0, gamma_n=gamma, gamma_t=0.0, mu=0.0)
    lw.prepare(M_EFF)
    return lw


# ----------------------------------------------------------------------------- bounds
@pytest.mark.parametrize("integrator", ["velocity-verlet", "leapfrog", "predictor-corrector"])
@pytest.mark.parametrize("gamma", [0.0, 300.0, 3000.0, 1e4])
def test_bound_is_where_the_map_turns_unstable(integrator, gamma):
    w = 6430.0
    h = T.integrator_bound(integrator, w, gamma)
    assert T.amplification(integrator, w, gamma, 0.995 * h) <= 1.0 + 1e-9
    assert T.amplification(integrator, w, gamma, 1.01 * h) > 1.0
    assert h <= 2.0 / w * (1 + 1e-12)


def test_midpoint_bound_is_the_seeds_without_damping_and_none_with_it():
    """Eq. 26: roots of z^2 - 2 h lambda z - 1 multiply to -1.  Undamped: stable iff
    w h < 1 (the seed's 1/w); any damping: the parasitic root exceeds 1 at every h, by
    about exp(gamma h / 2)."""
    w = 6430.0
    assert T.midpoint_bound(w) == pytest.approx(1.0 / w)
    assert T.amplification("midpoint", w, 0.0, 0.99 / w) <= 1.0 + 1e-9
    assert T.amplification("midpoint", w, 0.0, 1.01 / w) > 1.0
    assert T.midpoint_bound(w, 10.0) == 0.0
    for gamma in (10.0, 1e3, 1e4):
        for h in (1e-3 / w, 0.1 / w, 0.9 / w):
            rho = T.amplification("midpoint", w, gamma, h)
            assert rho > 1.0
            if h < 0.5 / w:     # the leading order of |z_2| = |h lambda - sqrt(1 + h^2 lambda^2)|
                assert rho == pytest.approx(math.exp(gamma * h / 2), rel=0.01)


def test_leapfrog_is_velocity_verlets_map():
    for gamma in (0.0, 1e3):
        assert T.integrator_bound("leapfrog", 6430.0, gamma) == T.verlet_bound(6430.0, gamma)
        assert T.amplification("leapfrog", 6430.0, gamma, 1e-4) == \
            T.amplification("velocity-verlet", 6430.0, gamma, 1e-4)


# --------------------------------------------------------- engine = collision model
def two_disks(gap: float) -> System:
    return System(x=np.array([[0.04, 0.05], [0.04 + D + gap, 0.05]]),
                  v=np.array([[V_REL / 2, 0.0], [-V_REL / 2, 0.0]]), omega=np.zeros(2),
                  radius=np.full(2, D / 2), mass=np.full(2, MASS), role=np.array([FREE, FREE]),
                  box=(0.0, 0.1, 0.0, 0.1))


def engine_velocities(lw, integrator: str, dt: float, gap: float) -> list[float]:
    """``(v2 - v1) / V_REL`` (the restitution) at the last two frames of a NumPy-engine
    collision."""
    steps = int((gap / V_REL + 3 * lw.contact_time(M_EFF)) / dt)
    with tempfile.TemporaryDirectory() as tmp:
        res = simulate(two_disks(gap), lw, dt=dt, steps=steps, dump_every=1, rundir=Path(tmp),
                       integrator=integrator)
        assert res["status"] == "ok" and res["integrator"] == integrator
        frames = list(iter_frames(Path(tmp)))
    return [float((f.v[1, 0] - f.v[0, 0]) / V_REL) for f in frames[-2:]]


@pytest.mark.parametrize("integrator", integrators.names())
@pytest.mark.parametrize("model,gamma", [("ciamarra", 1e4), ("hooke", 2000.0)])
def test_engine_runs_the_collision_model_step_for_step(integrator, model, gamma):
    """The 1D model the auto timestep is chosen with is the engine's own scheme: the same
    restitution to 1e-9 for two onset phases (the gap in units of v dt).  The
    predictor-corrector's onset fraction comes from the overlap in the model and from
    ``(r_i + r_j)^2 - r^2`` in the engine, equal to O(overlap / diameter) ~ 1e-5."""
    lw, dt = law(model, gamma), 5e-6
    for gap in (1.3e-6, 2.9e-6):
        phi = gap / (V_REL * dt) % 1.0 or 1.0
        red = T._collide_touching(lw, Pair(M_EFF), V_REL, dt, np.array([phi]), integrator)
        engine = engine_velocities(lw, integrator, dt, gap)
        want = [red["e"][0], red.get("e_alt", red["e"])[0]]
        tol = 1e-5 if integrator == "predictor-corrector" else 1e-9
        assert sorted(engine) == pytest.approx(sorted(want), rel=tol)


def test_predictor_corrector_is_velocity_verlet_for_an_undamped_contact(tmp_path):
    lw = law("hooke", 0.0)
    for name in ("velocity-verlet", "predictor-corrector"):
        simulate(two_disks(1.3e-6), lw, dt=5e-6, steps=400, dump_every=400,
                 rundir=tmp_path / name, integrator=name)
    a, b = (list(iter_frames(tmp_path / n))[-1] for n in ("velocity-verlet",
                                                           "predictor-corrector"))
    assert np.allclose(a.x, b.x, rtol=0, atol=1e-15) and np.allclose(a.v, b.v, rtol=1e-12)


def _verlet_by_hand(system: System, kn: float, gamma_n: float, dt: float, steps: int,
                    every: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Velocity Verlet as LAMMPS's ``fix nve`` + ``gran/hooke`` run it, written out for two
    free disks on a line: half kick, drift, forces (the dashpot sees the *half-step*
    velocities), half kick.  Returns (x, v) of disk 0 and 1 every ``every`` steps, (2,) each
    [m], [m/s]."""
    x, v = system.x[:, 0].copy(), system.v[:, 0].copy()
    m, radsum = system.mass, system.radius.sum()
    meff = m[0] * m[1] / (m[0] + m[1])

    def force(x, v):
        dx = x[0] - x[1]
        r = abs(dx)
        if r >= radsum:
            return np.zeros(2)
        ccel = kn * (radsum - r) / r - meff * gamma_n * (v[0] - v[1]) * dx / r ** 2
        return np.array([dx * ccel, -dx * ccel])

    f, out = force(x, v), [(x.copy(), v.copy())]
    for n in range(1, steps + 1):
        v = v + 0.5 * dt * f / m
        x = x + dt * v
        f = force(x, v)
        v = v + 0.5 * dt * f / m
        if n % every == 0:
            out.append((x.copy(), v.copy()))
    return out


def test_velocity_verlet_is_the_default_and_unchanged(tmp_path):
    """The default integrator is velocity Verlet, and it is LAMMPS's scheme: the engine's
    frames of a damped head-on collision follow the scheme written out by hand (to rounding),
    and the scene's default names it."""
    from lammpsgran.scene.model import load_scene
    assert load_scene("box").run.integrator == "velocity-verlet"
    lw, dt = law("hooke", 2000.0), 5e-6
    res = simulate(two_disks(1e-6), lw, dt=dt, steps=400, dump_every=20, rundir=tmp_path)
    assert res["status"] == "ok" and res["integrator"] == "velocity-verlet"
    frames = list(iter_frames(tmp_path))
    hand = _verlet_by_hand(two_disks(1e-6), 3200.0, 2000.0, dt, 400, 20)
    assert len(frames) == len(hand) == 21
    touched = False
    for fr, (x, v) in zip(frames, hand):
        np.testing.assert_allclose(fr.x[:, 0], x, rtol=0, atol=1e-15)
        np.testing.assert_allclose(fr.v[:, 0], v, rtol=0, atol=1e-12 * V_REL)
        touched |= bool(np.any(np.abs(fr.f[:, 0]) > 0))
    assert touched                           # the collision happened inside the run
    assert frames[-1].v[1, 0] - frames[-1].v[0, 0] > 0      # and the disks rebound


def test_midpoint_parasitic_root_shows_as_an_alternating_outgoing_velocity():
    """In free flight the parasitic root is -1: after a collision the even and odd steps
    carry different velocities (undamped contact too); the other schemes give one value."""
    for model, gamma in (("hooke", 0.0), ("ciamarra", 1e4)):
        lw = law(model, gamma)
        a, b = engine_velocities(lw, "midpoint", 5e-6, 1.3e-6)
        assert abs(a - b) > 1e-4
        a, b = engine_velocities(lw, "velocity-verlet", 5e-6, 1.3e-6)
        assert a == b


# ------------------------------------------------------------------------ error orders
def order(lw, integrator: str, key: str) -> float:
    tc = lw.contact_time(M_EFF)
    dts = tc / np.geomspace(20, 640, 6)
    errs = [T.collision_errors(lw, M_EFF, 1.0, dt, engine="numpy", integrator=integrator)[key]
            for dt in dts]
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


@pytest.mark.parametrize("integrator,damped,low,high", [
    ("velocity-verlet", False, 2.8, 3.2), ("velocity-verlet", True, 0.8, 1.3),
    ("leapfrog", True, 0.8, 1.3), ("midpoint", True, 0.8, 1.3),
    ("predictor-corrector", False, 2.8, 3.2), ("predictor-corrector", True, 1.8, 2.4)])
def test_error_order_of_restitution(integrator, damped, low, high):
    """Worst-phase restitution error against dt: velocity Verlet (and the seed's schemes)
    are first order once the contact is damped (the dashpot sees a lagging velocity and its
    force jumps at onset); the predictor-corrector stays second order.  Undamped, velocity
    Verlet's restitution is third order (its error is the symmetric scheme's O(h^3) at the
    contact's ends), and the predictor-corrector is velocity Verlet there."""
    lw = law("ciamarra", 1e4) if damped else law("hooke", 0.0)
    assert low <= order(lw, integrator, "restitution") <= high


# ------------------------------------------------------------------ refusing LAMMPS
@pytest.mark.parametrize("command", ["run", "stability"])
def test_lammps_refuses_other_integrators_before_running(cli, tmp_path, command):
    args = [command, "two-disk", "--set", "run.integrator=midpoint"]
    args += ["--out", tmp_path / "out"]
    code, _, err = cli(*args)
    assert code == 2
    assert "run.integrator" in err and "midpoint" in err and "velocity-verlet" in err
    assert not (tmp_path / "out" / "traj.dump").exists()


def test_unknown_integrator_names_the_allowed(cli, tmp_path):
    code, _, err = cli("run", "two-disk", "--engine", "numpy", "--set", "run.integrator=rk4",
                       "--out", tmp_path)
    assert code == 2 and "run.integrator" in err and "predictor-corrector" in err


def test_auto_dt_refuses_the_midpoint_rule_with_damping(cli, tmp_path):
    code, _, err = cli("run", "two-disk", "--engine", "numpy", "--set",
                       "run.integrator=midpoint", "--out", tmp_path)
    assert code == 2 and "run.integrator" in err and "every dt" in err


# -------------------------------------------------------------------- stability sweeps
def test_stability_sweep_measures_each_integrators_bound():
    """lammpsgran stability on the NumPy engine: the midpoint rule holds the undamped
    Lennard-Jones oscillation up to about the seed's 1/w (finite amplitude: 0.81), and a
    damped lasting contact (``rest``) is unstable at every dt; the predictor-corrector's
    damped bound holds to within 10%."""
    from lammpsgran.timestep.evidence.stability import StabilitySweep
    lj = StabilitySweep().compute("lj-pair", engine="numpy", n=4, dt_min=0.5 / 702.45,
                                  dt_max=1.3 / 702.45,
                                  overrides=["run.integrator=midpoint"])
    assert lj.bound.dt == pytest.approx(1.0 / lj.bound.w)
    assert 0.7 < lj.measured_dt_max / lj.bound.dt < 1.02
    rest = StabilitySweep().compute("rest", engine="numpy", n=3, bisect=False,
                                    overrides=["run.integrator=midpoint"])
    assert rest.bound.dt == 0.0
    assert all(c.cls == "unstable" for c in rest.cases)
    pc = StabilitySweep().compute("rest", engine="numpy", n=3, dt_min=0.8e-4, dt_max=6e-4,
                                  bisect=False, overrides=["run.integrator=predictor-corrector"])
    b = pc.bound.dt
    assert b < T.verlet_bound(pc.bound.w, pc.bound.gamma)
    assert all(c.cls != "unstable" for c in pc.cases if c.dt < 0.85 * b)
    assert all(c.cls == "unstable" for c in pc.cases if c.dt > 1.05 * b)
