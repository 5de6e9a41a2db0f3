"""Physics of real LAMMPS runs, each checked against a formula derived in its docstring."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import lammpsgran
from lammpsgran.laws import collision as C
from lammpsgran.rundir.format import iter_frames
from lammpsgran.testing import assert_contact_time, assert_restitution

from tests.conftest import free_mask

pytestmark = pytest.mark.lammps   # runs real LAMMPS


def test_bounce_rebounds_to_restitution_height(tmp_path):
    """One disk dropped from rest at height h0 (bottom above the top of a floor wall disk)
    hits it head-on.  The floor disk is frozen, i.e. infinitely massive, so m_eff = m and the
    gran/hooke restitution is e = exp(-gamma_n t_c / 2), t_c = pi / sqrt(kn/m - gamma_n^2/4)
    (:func:`lammpsgran.contact.hooke_collision`).  Energy: it leaves at e v0 and rises to
    h1 = (e v0)^2 / (2 g) = e^2 h0.  Gravity acting during the 0.7 ms contact shifts the
    spring's rest point by m g / kn = 0.9 um against an amplitude of 0.26 mm: below 1%."""
    scene = lammpsgran.load_scene("bounce")
    mass = scene.particles.mass_of(0.01)
    e, tc = C.hooke_collision(scene.contact.kn, scene.contact.gamma_n, mass)
    m = lammpsgran.run("bounce", tmp_path, overrides=[f"run.dt={tc / 200}", "run.dump_every=20"],
                       progress=False)
    assert m.status == "ok"
    frames = list(iter_frames(tmp_path))
    y = np.array([f.x[0, 1] for f in frames])
    vy = np.array([f.v[0, 1] for f in frames])
    r = 0.005
    touch = r                       # floor disk centres at y = -r: contact at y = r
    h0 = y[0] - touch
    first_up = np.flatnonzero(vy > 0)[0]
    apex = first_up + np.argmax(vy[first_up:] <= 0)
    h1 = y[apex - 1: apex + 1].max() - touch
    assert h1 / h0 == pytest.approx(e**2, rel=0.02)
    # the same restitution read at the impact itself: the floor disk is frozen, so the
    # check's m_eff is the disk's mass, and the free flight on either side is a projectile's;
    # gravity during the 0.9 ms contact is part of this collision, which the law's closed
    # form leaves out (well within 1%, as the docstring estimates)
    col = assert_restitution(tmp_path, rel=0.01)
    assert col.with_wall and col.m_eff == pytest.approx(mass)


def _pair_scene(model: str, gamma_n: float, dt: float, extra: dict | None = None) -> dict:
    d = 0.01
    return {
        "name": "head-on", "domain": {"shape": "open", "width": 0.1, "height": 0.1},
        "particles": {"diameters": [d], "list": [
            {"x": 0.05 - d / 2 - 1e-4, "y": 0.05, "vx": 0.1},
            {"x": 0.05 + d / 2 + 1e-4, "y": 0.05, "vx": -0.1}]},
        "contact": {"model": model, "kn": 3200.0, "gamma_n": gamma_n, "gamma_t": 0.0,
                    "mu": 0.0, **(extra or {})},
        "run": {"dt": dt, "duration": 3e-3, "dump_every": 1},
    }


@pytest.mark.parametrize("gamma_n", [0.0, 2000.0, 6000.0])
def test_head_on_hooke_restitution_and_contact_time(tmp_path, gamma_n):
    """Head-on gran/hooke collision of equal disks (m_eff = m/2): the overlap obeys
    m_eff delta'' + m_eff gamma_n delta' + kn delta = 0, so the contact lasts
    t_c = pi / w_d, w_d = sqrt(kn/m_eff - gamma_n^2/4), and e = exp(-gamma_n t_c / 2).
    dt = t_c/400 resolves t_c to 0.25%; both must hold to 1% (the analytic values are those
    of the run's law for the pair's m_eff, measured by lammpsgran.analysis.collision)."""
    scene = lammpsgran.load_scene(_pair_scene("hooke", gamma_n, 1.0))
    m_eff = scene.particles.mass_of(0.01) / 2
    e_th, tc_th = C.hooke_collision(3200.0, gamma_n, m_eff)
    dt = tc_th / 400
    m = lammpsgran.run(_pair_scene("hooke", gamma_n, dt), tmp_path, progress=False)
    assert m.status == "ok"
    col = assert_restitution(tmp_path, rel=0.01)
    assert_contact_time(tmp_path, rel=0.01)
    assert col.m_eff == pytest.approx(m_eff) and col.restitution == pytest.approx(e_th, rel=0.01)


SHAKE = ["particles.speed=10", "run.gravity=[0,0]", "run.duration=0.1", "contact.model='hooke'",
         "particles.packing_fraction=0.3", "run.dump_every=50"]


@pytest.mark.parametrize("spacing", ["tangent", "overlap"])
def test_closed_walls_hold_a_vigorously_shaken_box(tmp_path, spacing):
    """288 disks at an rms speed of 10 m/s (a collision compresses a contact by about
    v / w0 = 3 mm, 40% of a diameter) in a box walled by tangent or overlapping ghost disks:
    no disk centre ever leaves the box."""
    m = lammpsgran.run("box", tmp_path, overrides=SHAKE + [f"walls.spacing='{spacing}'"],
                       progress=False)
    assert m.status == "ok"
    run = lammpsgran.open_run(tmp_path)
    worst = 0
    for fr in run.frames():
        x = fr.x[free_mask(fr, run)]
        outside = (x[:, 0] < 0) | (x[:, 0] > 0.2) | (x[:, 1] < 0) | (x[:, 1] > 0.2)
        worst = max(worst, int(outside.sum()))
    assert worst == 0


def test_gap_walls_let_disks_escape(cli, tmp_path):
    """The same shaking with `gap` walls (holes of 0.75 wall diameters): fast disks squeeze
    through the holes and fly off; LAMMPS loses them, the run stops with exit status 3, says
    why, and keeps what it wrote."""
    args = ["run", "box", "--out", tmp_path, "--quiet", "--set", "walls.spacing=gap"]
    for s in SHAKE:
        args += ["--set", s]
    code, _, err = cli(*args)
    assert code == 3
    assert "left the simulation box" in err and "wall with gaps" in err
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["status"] == "unstable" and "Lost atoms" in manifest["message"]
    assert len(list(iter_frames(tmp_path))) >= 2


def test_annulus_inner_ring_moves_at_omega_r(tmp_path):
    """Wheel disks are moved rigidly by fix move: speed = inner_omega * r and the polar angle
    advances by inner_omega * t."""
    m = lammpsgran.run("couette", tmp_path, overrides=["run.duration=0.02", "run.dump_every=500"],
                       progress=False)
    assert m.status == "ok"
    roles = lammpsgran.open_run(tmp_path).roles()
    frames = list(iter_frames(tmp_path))
    omega = 2.0
    f0, f1 = frames[0], frames[-1]
    wheel = np.array([roles[int(t)] == "wheel" for t in f1.type])
    r = np.hypot(*f1.x[wheel].T)
    speed = np.hypot(*f1.v[wheel].T)
    np.testing.assert_allclose(speed, omega * r, rtol=1e-9)
    a0 = np.arctan2(f0.x[wheel, 1], f0.x[wheel, 0])
    a1 = np.arctan2(f1.x[wheel, 1], f1.x[wheel, 0])
    t = (f1.step - f0.step) * m.dt
    np.testing.assert_allclose(np.angle(np.exp(1j * (a1 - a0))), omega * t, atol=1e-9)
    outer = np.array([roles[int(t)] == "wall" for t in f1.type])
    np.testing.assert_array_equal(f1.x[outer], f0.x[outer])


def test_plain_lmp_runs_the_deck_unchanged_and_matches(cli, tmp_path):
    """`lammpsgran deck couette -o DIR/in.lammps` (the deck and its atoms.data) runs as it
    stands with the wheel's plain `lmp`, and gives the same trajectory, bit for bit, as the
    in-process run (the progress hook adds zero force)."""
    from lammpsgran.engines.lammps.runner import run_subprocess
    plain = tmp_path / "plain"
    code, _, err = cli("deck", "couette", "--set", "run.duration=0.01", "--out", plain / "in.lammps")
    assert code == 0 and (plain / "atoms.data").exists() and "atoms.data" in err
    run_subprocess(plain / "in.lammps", plain, steps=0, nprocs=0)
    ours = tmp_path / "ours"
    m = lammpsgran.run("couette", ours, overrides=["run.duration=0.01"], progress=False)
    assert m.status == "ok"
    assert (plain / "traj.dump").read_text() == (ours / "traj.dump").read_text()
    assert (plain / "contacts.dump").read_text() == (ours / "contacts.dump").read_text()


def test_two_mpi_ranks_agree_with_one(tmp_path):
    """--np 2 runs the same deck under mpiexec: positions agree with one rank to 1e-9 of a
    diameter over 1000 steps (only the order of force sums differs)."""
    over = ["run.steps=1000", "run.dump_every=250", "particles.speed=0.5"]
    m1 = lammpsgran.run("box", tmp_path / "one", overrides=over, progress=False)
    m2 = lammpsgran.run("box", tmp_path / "two", overrides=over, np=2, progress=False)
    assert m1.status == m2.status == "ok"
    for a, b in zip(iter_frames(tmp_path / "one"), iter_frames(tmp_path / "two")):
        assert np.max(np.abs(a.x - b.x)) < 1e-9 * 0.0074


def test_unstable_timestep_stops_with_status_3(cli, tmp_path):
    """A timestep of 5 contact times: the disk sinks through the floor, falls out of the box,
    LAMMPS loses it; exit status 3, a suggested dt, files kept."""
    code, _, err = cli("run", "bounce", "--out", tmp_path, "--quiet", "--set", "run.dt=4e-3",
                       "--set", "run.dump_every=1")
    assert code == 3
    assert "try run.dt =" in err
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["status"] == "unstable" and manifest["suggested_dt"] < 4e-3
    assert len(list(iter_frames(tmp_path))) > 3


def test_open_run_gives_an_mdanalysis_universe_in_the_scene_frame(tmp_path):
    """MDAnalysis shifts LAMMPS dump positions by the box's lower corner and guesses masses:
    open_run undoes the shift and sets the real masses and radii."""
    lammpsgran.run("box", tmp_path, overrides=["run.steps=200", "run.dump_every=100"],
                   progress=False)
    run = lammpsgran.open_run(tmp_path)
    u = run.universe()
    frames = list(run.frames())
    assert u.trajectory.n_frames == len(frames) == 3
    u.trajectory[2]
    order = np.argsort(u.atoms.ids)
    np.testing.assert_allclose(u.atoms.positions[order, :2], frames[2].x, atol=1e-7)
    np.testing.assert_allclose(u.atoms.masses[order], frames[0].mass, rtol=1e-12)
    np.testing.assert_allclose(u.atoms.radii[order], frames[0].radius, rtol=1e-12)
    assert frames[0].box[0] < 0   # the shift is real: the box starts below zero


def test_np_auto_records_its_choice(cli, tmp_path):
    code, _, err = cli("run", "box", "--np", "auto", "--quiet", "--out", tmp_path,
                       "--set", "run.steps=200")
    assert code == 0, err
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    ranks = [c for c in manifest["choices"] if c["key"] == "ranks"]
    assert len(ranks) == 1 and "crossover" in ranks[0]["reason"]
    assert manifest["nprocs"] == int(ranks[0]["choice"].split()[0])
    # the rule itself, with the machine's cores given: 2 ranks only above the crossover, when
    # they save more than mpiexec's start and the machine has a second core
    from lammpsgran.engines.orchestrator import auto_ranks, measured_costs
    from lammpsgran.plan import make_plan
    from lammpsgran.scene import load_scene
    crossover = measured_costs().get("np_auto_crossover_atoms", 2000)
    long_box = make_plan(load_scene("box", ["run.steps=2000000"]))
    assert long_box.system.n >= crossover
    assert auto_ranks(long_box, cores=2)[0] == 2
    assert auto_ranks(long_box, cores=1)[0] == 1             # one core: in-process
    short_box = make_plan(load_scene("box", ["run.steps=10"]))
    assert auto_ranks(short_box, cores=2)[0] == 1            # mpiexec's start would not pay
    two = make_plan(load_scene("two-disk"))
    n, choice = auto_ranks(two, cores=2)
    assert two.system.n < crossover and n == 1 and "< the measured crossover" in choice["reason"]
    code, _, err = cli("run", "box", "--np", "0", "--out", tmp_path / "x")
    assert code == 2 and "--np = 0" in err


def test_lmp_subcommand_runs_a_rendered_deck(cli, tmp_path, monkeypatch):
    """`lammpsgran lmp -- -in in.lammps` is the plain wheel binary with MPICH found for it."""
    code, _, err = cli("deck", "two-disk", "--set", "run.steps=50", "--out", tmp_path / "in.lammps")
    assert code == 0 and (tmp_path / "atoms.data").exists(), err
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("LD_LIBRARY_PATH", raising=False)
    code, _, _ = cli("lmp", "--", "-in", "in.lammps", "-log", "log.lammps", "-screen", "none")
    assert code == 0
    assert "Loop time" in (tmp_path / "log.lammps").read_text()
    assert (tmp_path / "traj.dump").read_text().count("ITEM: TIMESTEP") >= 2
