"""A run's life on the command line: signals, killed runs, output directories, process
options, partial data, the progress bar and MDAnalysis times (issue 9's defects 1-7, 9)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lammpsgran
from lammpsgran.rundir.format import frame_steps
from lammpsgran.rundir.lifecycle import read_manifest

ROOT = Path(lammpsgran.__file__).parents[1]
# the package first, then whatever the session put there (make test-fast's LAMMPS guard)
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT),
                                                              os.environ.get("PYTHONPATH")])))
LONG = ["--set", "run.steps=60000", "--set", "run.dump_every=1000", "--quiet"]



def _cli_proc(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "lammpsgran.cli", *map(str, args)], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _wait_for_frames(out: Path, n: int, proc, timeout=120):
    t0 = time.time()
    while len(frame_steps(out)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout
        time.sleep(0.02)


@pytest.mark.parametrize("sig, code, engine", [
    pytest.param(signal.SIGINT, 130, "lammps", marks=pytest.mark.lammps),
    pytest.param(signal.SIGTERM, 143, "lammps", marks=pytest.mark.lammps),
    (signal.SIGINT, 130, "numpy"),
])
def test_signal_stops_the_run_cleanly(tmp_path, sig, code, engine):
    out = tmp_path / "run"
    p = _cli_proc("run", "box", "--engine", engine, "--out", out, *LONG)
    _wait_for_frames(out, 8, p)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    m = read_manifest(out)
    assert m.status == "interrupted" and m.signal == signal.Signals(sig).name
    assert 7000 <= m.steps_done < 60000
    assert f"at step {m.steps_done} of 60000" in err and "lammpsgran resume" in err
    # files flushed: every frame up to the stop is complete, thermo.csv as far
    steps = frame_steps(out)
    assert steps == list(range(0, steps[-1] + 1, 1000)) and steps[-1] <= m.steps_done
    assert not (out / "run.lock").exists()


@pytest.mark.slow
def test_sigint_under_mpiexec(tmp_path):
    out = tmp_path / "mpi"
    p = _cli_proc("run", "box", "--np", "2", "--out", out, *LONG, start_new_session=True)
    _wait_for_frames(out, 8, p)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    m = read_manifest(out)
    assert m.status == "interrupted" and m.nprocs == 2
    # mpiexec and its ranks (all running in the run directory) are gone with it
    t0 = time.time()
    while _processes_in(out) and time.time() - t0 < 10:
        time.sleep(0.1)
    assert not _processes_in(out)


def _processes_in(d: Path) -> list[int]:
    """Pids of the processes whose working directory is ``d``."""
    pids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if Path(os.readlink(p / "cwd")) == d.resolve():
                    pids.append(int(p.name))
            except OSError:
                pass
    return pids


@pytest.mark.lammps
def test_sigkill_leaves_a_run_every_reader_calls_incomplete(tmp_path, cli):
    out = tmp_path / "killed"
    total = 2_000_000
    # a relative --out: the in-process engine runs with the run directory as its cwd
    p = _cli_proc("run", "box", "--out", "killed", "--set", f"run.steps={total}", "--set",
                  "run.dump_every=4000", "--quiet", cwd=tmp_path)
    _wait_for_frames(out, 3, p)
    t0 = time.time()
    while json.loads((out / "run.lock").read_text())["step"] == 0:    # a heartbeat (2 s)
        assert time.time() - t0 < 60 and p.poll() is None
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    raw = json.loads((out / "manifest.json").read_text())
    assert raw["status"] == "running"                 # what the killed process left
    m = read_manifest(out)
    done = m.steps_done
    assert m.status == "incomplete" and done == frame_steps(out)[-1]
    assert f"incomplete (stopped at step {done} of {total})" in m.message
    assert m.wall_time > 1.0
    run = lammpsgran.open_run(out)
    assert run.status == "incomplete" and "incomplete" in repr(run)
    assert run.simulated_time == pytest.approx(done * run.dt)
    code, _, _ = cli("report", out)
    assert code == 0
    html = (out / "report.html").read_text()
    assert f"incomplete (stopped at step {done} of {total})" in html
    assert f"{done * run.dt:.4g} s of" in html and "wall time" in html
    assert "None of" not in html and "0.00 s" not in html


@pytest.mark.lammps
def test_out_refuses_another_run_unless_force_or_resume(tmp_path, cli):
    out = tmp_path / "r"
    args = ["run", "two-disk", "--out", out, "--quiet", "--set", "run.steps=300"]
    assert cli(*args)[0] == 0
    (out / "report.html").write_text("stale")
    (out / "figures").mkdir()
    (out / "photoelastic_300.png").write_bytes(b"stale")
    code, _, err = cli(*args)
    assert code == 2 and "not empty" in err and "--force" in err and "--resume" in err
    assert (out / "report.html").read_text() == "stale"            # nothing touched
    assert cli(*args, "--force")[0] == 0
    assert not (out / "report.html").exists() and not (out / "figures").exists()
    assert not (out / "photoelastic_300.png").exists()
    # a directory that is no run is never cleared, not even with --force
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    code, _, err = cli("run", "two-disk", "--out", other, "--force", "--quiet")
    assert code == 2 and "holds no run" in err and (other / "notes.txt").exists()


@pytest.mark.lammps
def test_default_output_names_never_collide(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for mu in ("0.1", "0.2"):
        assert cli("run", "two-disk", "--quiet", "--set", "run.steps=200", "--set",
                   f"contact.mu={mu}")[0] == 0
    dirs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(dirs) == 2 and all(d.startswith("two-disk-lammps-") for d in dirs)
    # the same scene again lands in the same directory, and is refused there
    code, _, err = cli("run", "two-disk", "--quiet", "--set", "run.steps=200", "--set",
                       "contact.mu=0.1")
    assert code == 2 and "not empty" in err


def test_process_options_are_checked_before_anything_runs(tmp_path, cli):
    t0 = time.perf_counter()
    code, _, err = cli("run", "box", "--np", "99", "--out", tmp_path / "a")
    assert code == 2 and "--oversubscribe" in err and "cores" in err
    code, _, err = cli("run", "box", "--engine", "numpy", "--np", "2", "--out", tmp_path / "b")
    assert code == 2 and "NumPy engine" in err
    code, _, err = cli("lmp", "--np", "0", "--", "-h")
    assert code == 2
    code, _, err = cli("lmp", "--np", "99", "--", "-h")
    assert code == 2 and "--oversubscribe" in err
    assert time.perf_counter() - t0 < 5
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    code, out, err = cli("check", "box", "--set", "particles.count=0")
    assert code == 0 and "no free disks" in err


@pytest.mark.lammps
def test_progress_bar_reaches_100_percent(tmp_path):
    res = subprocess.run([sys.executable, "-m", "lammpsgran.cli", "run", "box", "--set",
                          "run.duration=0.1", "--out", str(tmp_path / "p")], env=ENV,
                         capture_output=True, text=True)
    assert res.returncode == 0
    last = res.stderr.replace("\r", "\n").strip().splitlines()[-1]
    assert "100%" in last, last


@pytest.mark.lammps
def test_mdanalysis_times_are_step_times_dt(tmp_path):
    m = lammpsgran.run("box", tmp_path / "u", progress=False,
                       overrides=["run.steps=1894", "run.dump_every=947"])
    u = lammpsgran.open_run(tmp_path / "u").universe()
    dt = m.dt
    assert [ts.data["step"] for ts in u.trajectory] == [0, 947, 1894]
    assert u.trajectory[1].time == pytest.approx(947 * dt, rel=1e-15)
    assert u.trajectory.dt == pytest.approx(947 * dt)           # time between frames
    assert u.trajectory.totaltime == pytest.approx(1894 * dt)


@pytest.mark.lammps
def test_reports_of_several_runs_never_write_into_them(tmp_path, cli):
    a, b = tmp_path / "a" / "run", tmp_path / "b" / "run"      # same basename on purpose
    lammpsgran.run("box", a, progress=False, overrides=["run.steps=400"])
    lammpsgran.run("two-disk", b, progress=False, overrides=["run.steps=400"])
    code, _, err = cli("report", a, b)
    assert code == 2 and "--out" in err
    assert not (a / "report.html").exists() and not (a / "figures").exists()
    cmp = tmp_path / "cmp" / "report.html"
    assert cli("report", a, b, "--out", cmp)[0] == 0
    import re
    sections = cmp.read_text().split("<h2>")[1:]
    tags = [set(re.findall(r'src="figures/(run-[0-9a-f]{8})-', sec)) for sec in sections]
    assert len(tags) == 2 and all(len(t) == 1 for t in tags) and tags[0] != tags[1]
    tag_of = {p.name: p.name[:len("run-") + 8] for p in (cmp.parent / "figures").iterdir()}
    assert set(tag_of.values()) == tags[0] | tags[1], tag_of   # every file is one run's
    assert not (a / "figures").exists() and not (b / "figures").exists()


@pytest.mark.lammps
def test_cut_short_dump_photoelastic_and_report(tmp_path, cli):
    out = tmp_path / "box"
    m = lammpsgran.run("box", out, progress=False, overrides=["run.steps=2000",
                                                               "run.dump_every=500"])
    text = (out / "traj.dump").read_text()
    cut = text.rfind("ITEM: TIMESTEP")
    (out / "traj.dump").write_text(text[:cut + len(text[cut:]) // 2])   # last frame torn
    code, stdout, err = cli("photoelastic", out, "--out", tmp_path / "pe.png", "--pixels", "200")
    assert code == 0, err
    assert "step 1500" in stdout
    assert cli("report", out)[0] == 0
    html = (out / "report.html").read_text()
    assert "cut short" in html and "step 1500" in html and m.steps_done == 2000


@pytest.mark.lammps
def test_photoelastic_without_free_disks_says_so(tmp_path, cli):
    out = tmp_path / "empty"
    lammpsgran.run("box", out, progress=False, overrides=["particles.count=0",
                                                          "run.steps=100"])
    code, _, err = cli("photoelastic", out, "--out", tmp_path / "pe.png")
    assert code == 2 and "no disk carries a stress" in err
    assert not (tmp_path / "pe.png").exists()


@pytest.mark.lammps
def test_default_photoelastic_exposure_shows_fringes(tmp_path):
    """The box scene at its default exposure: the disks are neither black nor washed out."""
    from lammpsgran.elastic.photoelastic import render_rundir
    out = tmp_path / "box"
    lammpsgran.run("box", out, progress=False)
    img, _, info = render_rundir(out, pixels=300)
    lit = img[img > 0]
    assert info["exposure"].startswith("auto")
    assert 0.2 < float(np.mean(img[img > 0])) < 0.8 and lit.size > 0.2 * img.size
