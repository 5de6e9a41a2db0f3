"""The checks of lammpsgran.testing on real runs: each passes on the physics it states, and
fails with a short table -- or, given bad input, with a message saying what and why -- as an
AssertionError raised at the user's line.  Most runs here are the NumPy engine's (cheap);
those of LAMMPS are marked."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from lammpsgran.laws import collision as C
from lammpsgran.testing import (CheckFailed, assert_airy, assert_contact_time,
                                assert_energy_conserved, assert_engines_agree,
                                assert_matches_baseline, assert_observable,
                                assert_restitution, assert_steady, run_scene)
from lammpsgran.testing.runs import SETTINGS


def two_disk(run_sets=()):
    return run_scene("two-disk", "numpy", overrides=["run.dump_every=100", *run_sets])


def short(msg: str, lines: int = 12) -> str:
    """Failures are short: a headline, a small table, a few notes."""
    assert len(msg.splitlines()) <= lines, msg
    return msg


# -------------------------------------------------------------------------- a collision
def test_restitution_and_contact_time_match_the_law_even_from_sparse_frames():
    """two-disk (hooke, equal 1 cm disks head on, m_eff = m/2) dumped every 100 steps: touch
    and separation are found from the free flight on either side of the contact, so t_c
    comes out to the integrator's accuracy, not to the 100-step frame interval (~t_c / 2)."""
    run = two_disk()
    col = assert_restitution(run)
    assert_contact_time(run)
    m = run.manifest.types[0].mass
    e, tc = C.hooke_collision(3200.0, 2000.0, m / 2)
    assert col.m_eff == pytest.approx(m / 2)
    assert col.restitution == pytest.approx(e, rel=0.01)
    assert col.contact_time == pytest.approx(tc, rel=0.01)
    interval = run.dt * run.manifest.dump_every
    assert interval > 0.45 * tc                 # the frames are coarse indeed


def test_a_wrong_expectation_fails_with_a_short_table():
    with pytest.raises(CheckFailed) as info:
        assert_restitution(two_disk(), expected=0.9, rel=0.01)
    msg = short(str(info.value))
    assert msg.startswith("restitution of atoms 1-2 (disk-disk) is 0.")
    assert "expected 0.9 (given)" in msg and "allowed 1.00%" in msg
    assert "restitution e" in msg and "contact time t_c [s]" in msg and "hooke" in msg
    with pytest.raises(CheckFailed, match=r"contact time .* off by \+"):
        assert_contact_time(two_disk(), expected=1e-4)


def test_a_potential_has_no_restitution_and_a_run_without_contact_says_why():
    with pytest.raises(CheckFailed, match="needs a contact law with a collision.*lennard"):
        assert_restitution(run_scene("lj-pair", "numpy", overrides=["run.steps=200"]))
    apart = two_disk(["particles.list=[{x=0.02,y=0.05,vx=-0.1},{x=0.08,y=0.05,vx=0.1}]",
                      "run.duration=0.01"])
    with pytest.raises(CheckFailed, match="no binary collision to measure in run .*: no "
                                          "contact in the run"):
        assert_restitution(apart)
    # a pair the law makes stick: the failure says why, from the law's closed form
    stuck = two_disk(["contact.gamma_n=20000", "run.duration=0.07"])
    with pytest.raises(CheckFailed, match=r"had not ended.*the law makes such a pair stick: "
                                          r"damping gamma_n / 2 = 1e\+04 1/s exceeds w0"):
        assert_contact_time(stuck)


# ------------------------------------------------------------------------------ energy
def test_energy_is_conserved_without_damping_and_the_failure_names_the_dissipation():
    elastic = two_disk(["contact.gamma_n=0", "run.accuracy=0.001"])
    assert assert_energy_conserved(elastic, rel=2e-3) < 2e-3
    with pytest.raises(CheckFailed) as info:
        assert_energy_conserved(two_disk(), rel=1e-3)
    msg = short(str(info.value))
    assert "energy not conserved" in msg and "gamma_n = 2000" in msg
    assert "frames with contacts left out" in msg


def test_energy_of_a_lennard_jones_pair_counts_its_potential():
    run = run_scene("lj-pair", "numpy", overrides=["run.steps=2000"])
    assert assert_energy_conserved(run, rel=1e-3) > 0


# ---------------------------------------------------------------------------- steady state
def test_steady_after_the_collision_but_not_by_a_time_before_it():
    """two-disk: the kinetic energy is constant before the collision (~0.05 s), lower and
    constant after it: steady from the collision on, by the criterion of analysis.steady."""
    run = two_disk()
    st = assert_steady(run)
    assert 0.04 < st.t_steady < 0.06
    with pytest.raises(CheckFailed) as info:
        assert_steady(run, by=0.01)
    msg = short(str(info.value), 14)       # a table of at most 8 blocks
    assert "reaches steady state at t = 0.05" in msg and "after by = 0.01 s" in msg
    assert "deviates" in msg


# ------------------------------------------------------------------------- observables
def test_an_observable_within_its_error_and_a_constant_exactly():
    run = run_scene("box", "numpy", overrides=["run.steps=600", "run.dump_every=20"])
    fr = next(run.frames())
    free = np.array([run.roles()[int(t)] == "free" for t in fr.type])
    phi = float(np.sum(np.pi * fr.radius[free] ** 2)) / (0.2 * 0.2)
    got, err = assert_observable(run, "packing_fraction", phi)
    assert err == 0.0 and got == pytest.approx(phi, rel=1e-9)
    with pytest.raises(CheckFailed) as info:
        assert_observable(run, "packing_fraction", 1.01 * phi)
    assert "packing_fraction" in short(str(info.value)) and "expected" in str(info.value)
    with pytest.raises(CheckFailed, match="key = 'presure': not an observable.*pressure,"):
        assert_observable(run, "presure", 1.0)


# ------------------------------------------------------------------------------- bad input
def test_bad_input_says_what_and_why():
    with pytest.raises(CheckFailed, match=r"scene 'two-disk' is not valid: contact.kn = -1"):
        run_scene("two-disk", "numpy", overrides=["contact.kn=-1"])
    with pytest.raises(CheckFailed, match=r"engine = 'lamps': no such engine; must be one of "
                                          r"'lammps', 'numpy'"):
        run_scene("two-disk", "lamps")
    with pytest.raises(CheckFailed, match="the NumPy engine runs on one process"):
        run_scene("two-disk", "numpy", np=2)
    with pytest.raises(CheckFailed, match=r"tol_d = -1.0: must be a number >= 0"):
        assert_engines_agree("two-disk", steps=100, tol_d=-1.0)
    with pytest.raises(CheckFailed, match=r"rel = nan: must be a number >= 0"):
        assert_restitution(two_disk(), rel=math.nan)
    with pytest.raises(CheckFailed, match="cannot be run by both engines.*run.integrator = "
                                          "'leapfrog': LAMMPS runs only"):
        assert_engines_agree("two-disk", steps=100, overrides=["run.integrator=leapfrog"])


def test_an_incomplete_or_killed_run_directory_is_refused(tmp_path):
    run = two_disk()
    cut = tmp_path / "cut"
    shutil.copytree(run.path, cut)
    (cut / "contacts.dump").unlink()
    with pytest.raises(CheckFailed, match="is incomplete: no contacts.dump"):
        assert_restitution(cut)
    killed = tmp_path / "killed"
    shutil.copytree(run.path, killed)
    m = json.loads((killed / "manifest.json").read_text())
    m.update(status="running", steps_done=100)
    (killed / "manifest.json").write_text(json.dumps(m))
    (killed / "run.lock").write_text(json.dumps({"pid": 2 ** 22 + 7, "host": "nowhere",
                                                 "step": 100}))
    with pytest.raises(CheckFailed, match="did not finish: incomplete"):
        assert_energy_conserved(killed)
    with pytest.raises(CheckFailed, match="is not a run directory: no manifest.json"):
        assert_observable(tmp_path, "pressure", 1.0)


# -------------------------------------------------------------------------------- baselines
def test_a_baseline_round_trip_from_the_command_line_and_in_a_test(tmp_path, cli, monkeypatch):
    run = run_scene("box", "numpy", overrides=["run.steps=600", "run.dump_every=20"])
    code, out, err = cli("baseline", "save", run.path, "box600", "--dir", tmp_path)
    assert code == 0, err
    data = json.loads((tmp_path / "box600.json").read_text())
    assert data["provenance"]["engine"] == "numpy" and data["scene"]["name"] == "box"
    assert set(data["observables"]["pressure"]) == {"value", "error", "unit"}
    assert cli("baseline", "check", run.path, "box600", "--dir", tmp_path)[0] == 0
    rows = assert_matches_baseline(run, "box600", directory=tmp_path)
    assert all(r[6] for r in rows)

    p = data["observables"]["pressure"]
    p["value"] += 10 * max(p["error"], 1e-9 * abs(p["value"]))
    (tmp_path / "box600.json").write_text(json.dumps(data))
    code, out, _ = cli("baseline", "check", run.path, "box600", "--dir", tmp_path)
    assert code == 1 and "DIFFERS" in out and "pressure" in out
    with pytest.raises(CheckFailed, match="1 of 6 observables .* differ from baseline"):
        assert_matches_baseline(run, "box600", directory=tmp_path)
    monkeypatch.setattr(SETTINGS, "update_baselines", True)
    assert_matches_baseline(run, "box600", directory=tmp_path)        # rewritten
    monkeypatch.setattr(SETTINGS, "update_baselines", False)
    assert_matches_baseline(run, "box600", directory=tmp_path)

    other = run_scene("box", "numpy", overrides=["run.steps=600", "run.dump_every=20",
                                                 "contact.mu=0.1"])
    with pytest.raises(CheckFailed, match=r"another scene \(differs in contact.mu\)"):
        assert_matches_baseline(other, "box600", directory=tmp_path)
    with pytest.raises(CheckFailed, match="no baseline .*nope.json: record it with"):
        assert_matches_baseline(run, "nope", directory=tmp_path)
    assert cli("baseline", "save", run.path, "../x", "--dir", tmp_path)[0] == 2
    assert cli("baseline", "check", tmp_path, "box600", "--dir", tmp_path)[0] == 2


# -------------------------------------------------------------------------------- elasticity
def test_airy_on_a_chain_in_diametral_compression_and_on_a_disk_that_is_not(tmp_path):
    from lammpsgran.rundir.synthetic import write_rundir
    R, F = 5e-3, 0.8
    x = np.array([[0, 0], [2 * R, 0], [4 * R, 0]])
    chain = write_rundir(tmp_path / "chain", x, np.full(3, R),
                         [[1, 2, 2 * R, F, -F, 0, 0, 0], [2, 3, 2 * R, F, -F, 0, 0, 0]],
                         thickness=4e-3)
    assert assert_airy(chain, atom=2, rtol=1e-8) == 1
    bent = write_rundir(tmp_path / "bent", np.array([[0, 0], [2 * R, 0], [2 * R, 2 * R]]),
                        np.full(3, R), [[1, 2, 2 * R, F, -F, 0, 0, 0],
                                        [2, 3, 2 * R, F, 0, -F, 0, 0]], thickness=4e-3)
    with pytest.raises(CheckFailed, match="atom 2 is in diametral compression|atom 2 is"):
        assert_airy(bent, atom=2)


# ------------------------------------------------------------------------------ the engines
@pytest.mark.lammps
def test_engines_agree_and_a_disagreement_names_frame_atom_and_law():
    both = assert_engines_agree("two-disk", steps=2000, tol_d=1e-9)
    assert both.lammps_manifest.status == both.numpy_manifest.status == "ok"
    # the Lennard-Jones gas is the most chaotic scene: rounding differences between the
    # engines (the order of force sums) pass 1e-9 d after ~1800 steps here (tests/verify/
    # test_crosscheck.py), a real disagreement of the kind a user meets
    with pytest.raises(CheckFailed) as info:
        assert_engines_agree("lj-gas", steps=2500, tol_d=1e-9, dump_every=100)
    msg = short(str(info.value), 14)
    assert msg.startswith("LAMMPS and NumPy disagree on scene 'lj-gas': positions differ by")
    assert "atom  role  |dx| [d]" in msg and "law: lennard-jones" in msg
    assert "agree within 1e-09 d up to step" in msg
    assert "integrator: velocity-verlet" in msg


# ----------------------------------------------------------------------------------- plugin
def test_the_plugin_is_registered_light_and_defines_the_lammps_marker_once(request):
    from importlib.metadata import entry_points
    assert any(ep.value == "lammpsgran.testing.plugin"
               for ep in entry_points(group="pytest11"))
    code = ("import sys, lammpsgran.testing.plugin, lammpsgran.testing; "
            "print(sorted(m for m in ('lammps', 'MDAnalysis', 'matplotlib', 'dask', 'scipy') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
    markers = [m for m in request.config.getini("markers") if m.split(":")[0] == "lammps"]
    assert len(markers) == 1, markers          # pyproject.toml leaves it to the plugin
    for opt in ("lammpsgran_np", "lammpsgran_keep", "lammpsgran_update_baselines"):
        request.config.getoption(opt)          # registered (raises ValueError if not)


def test_the_fixture_caches_by_the_resolved_scene():
    a = two_disk()
    # the same resolved scene: a key set to the value it has, or the Scene itself
    b = run_scene("two-disk", "numpy", overrides=["run.dump_every=100", "contact.mu=0.28"])
    from lammpsgran.scene.model import load_scene
    assert run_scene(load_scene("two-disk", ["run.dump_every=100"]), "numpy").path == a.path
    c = two_disk(["run.duration=0.01"])
    assert a.path == b.path != c.path
    assert math.isclose(a.dt, c.dt)
