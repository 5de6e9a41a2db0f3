"""Checkpoints and resume: a run stopped and resumed equals the uninterrupted run.

The tolerance reached: **bit for bit** (the dumps compared byte by byte) for the NumPy engine
and for in-process LAMMPS, for all four contact laws, because the resume restores everything
the next step reads -- the restart file's state, the step's forces and torques, the
Cundall-Strack history untouched by the setup (``kt = gamma_t = 0`` there), the neighbour list
and atom order of a checkpoint step (LAMMPS re-neighbours and sorts on it) -- see
``lammpsgran/engines/lammps/checkpoint.py``.  LAMMPS's own restart tests (unittest/force-styles)
only promise agreement to ~1e-13 after ``read_restart; run 0``, because a plain restart
recomputes the first forces from full-step velocities; an MPI resume (plain ``lmp``, no
Python to write the forces back) is that, and is checked for continuity only.

A run killed by SIGKILL leaves exactly the files the uninterrupted run had at that moment,
plus a torn last frame; ``_as_if_killed`` reproduces that state from a finished run (cheaper
than killing, and deterministic); one test kills for real.
"""

from __future__ import annotations

import filecmp
import gzip
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import zlib

import numpy as np
import pytest

import lammpsgran
from lammpsgran.engines.orchestrator import resume_run
from lammpsgran.rundir import checkpoint as ck
from lammpsgran.rundir.format import frame_steps, iter_frames


OUTPUTS = ("traj.dump", "contacts.dump", "thermo.csv")


def _run(scene, out, steps, every, engine="lammps", ckpt=1000, extra=(), np_=1):
    m = lammpsgran.run(scene, out, engine=engine, np=np_, progress=False,
                       overrides=[f"run.steps={steps}", f"run.dump_every={every}",
                                  f"run.checkpoint_every={ckpt}", *extra])
    assert m.status == "ok", m.message
    return m


def _as_if_killed(src: Path, dst: Path, at_step: int) -> int:
    """dst = src as SIGKILL at ``at_step`` would have left it: outputs to that step plus a torn
    frame, checkpoints up to it, a 'running' manifest and the lock of a dead process."""
    shutil.copytree(src, dst)
    ck.truncate_outputs(dst, at_step)
    torn = b"ITEM: TIMESTEP\n999999\nITEM: NUMBER OF ATOMS\n5\nITEM: BOX BO"
    if (dst / "traj.dump.gz").exists():
        # what a killed gzip writer leaves: a member that was flushed (Z_SYNC_FLUSH, as
        # LAMMPS's dump custom/gz and Python's gzip do after each frame) but never finished
        z = zlib.compressobj(6, zlib.DEFLATED, 31)
        with open(dst / "traj.dump.gz", "ab") as fh:
            fh.write(z.compress(torn) + z.flush(zlib.Z_SYNC_FLUSH))
    else:
        with open(dst / "traj.dump", "ab") as fh:          # a frame cut off mid-write
            fh.write(torn)
    for c in ck.list_checkpoints(dst):
        if c.step > at_step:
            for f in c.files:
                f.unlink()
    m = json.loads((dst / "manifest.json").read_text())
    m.update(status="running", steps_done=0)
    (dst / "manifest.json").write_text(json.dumps(m))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (dst / "run.lock").write_text(json.dumps({"pid": dead.pid, "host": os.uname().nodename,
                                              "started": time.time() - 5,
                                              "heartbeat": time.time() - 1, "step": at_step}))
    return max(c.step for c in ck.list_checkpoints(dst))


def _same_outputs(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        if (a / f"{name}.gz").exists():
            assert gzip.decompress((a / f"{name}.gz").read_bytes()) == gzip.decompress(
                (b / f"{name}.gz").read_bytes()), f"{name}.gz differs"
            assert not (b / name).exists()
        else:
            assert filecmp.cmp(a / name, b / name, shallow=False), f"{name} differs"


def _gzip_dumps_read_back(full: Path, cut: Path) -> None:
    """``cut``'s gzipped dumps are whole to every reader: the ``gzip`` module and ``zcat``
    (which stop at a corrupt member), the project's reader and MDAnalysis's, with the frames
    of the uninterrupted run ``full``, each once."""
    for name in ("traj.dump.gz", "contacts.dump.gz"):
        whole = gzip.decompress((full / name).read_bytes())
        assert gzip.decompress((cut / name).read_bytes()) == whole, name
        z = subprocess.run(["zcat", str(cut / name)], capture_output=True)
        assert z.returncode == 0, z.stderr.decode()
        assert z.stdout == whole, name
    steps = frame_steps(full)
    assert len(steps) > 2 and steps == sorted(set(steps))
    run = lammpsgran.open_run(cut)
    assert [f.step for f in run.frames()] == steps
    assert [c.step for c in run.contacts()] == steps
    u = run.universe()
    assert u.trajectory.n_frames == len(steps)
    assert [int(ts.data["step"]) for ts in u.trajectory] == steps
    last = list(iter_frames(full))[-1]
    u.trajectory[-1]
    order = np.argsort(u.atoms.ids)
    assert np.allclose(u.atoms.positions[order, :2], last.x, rtol=0, atol=1e-6)  # float32


@pytest.mark.lammps
@pytest.mark.parametrize("scene, extra", [
    ("box", ["particles.speed=0.5"]),      # cundall-strack: gran/hooke/history + freeze
    ("couette", []),                        # ciamarra: the gran/ciamarra plugin, fix move
    ("two-disk", []),                       # hooke, open box
    ("lj-gas", []),                         # lennard-jones, atom_style atomic
    ("box", ["particles.speed=0.5", "contact.model=hertz-mindlin",    # pair granular's
             "contact.material.youngs_modulus=4e6",                  # mindlin history
             "contact.material.poisson_ratio=0.5", "contact.material.restitution=0.8"]),
])
def test_lammps_resume_is_bit_for_bit(tmp_path, scene, extra):
    full = tmp_path / "full"
    _run(scene, full, 4000, 250, extra=extra)
    cut = tmp_path / "cut"
    start = _as_if_killed(full, cut, 3600)
    assert start == 3000
    r = lammpsgran.open_run(cut)
    assert r.status == "incomplete" and r.steps_done == 3500
    m = resume_run(cut, progress=False)
    assert m.status == "ok" and m.steps_done == 4000
    _same_outputs(full, cut)
    assert [s.from_step for s in m.segments] == [0, 3000]


@pytest.mark.parametrize("engine", [pytest.param("lammps", marks=pytest.mark.lammps), "numpy"])
def test_a_gzip_run_resumed_from_an_older_checkpoint_keeps_every_frame_once(tmp_path, engine):
    """Killed with frames written past its newest checkpoint (and a torn gzip member at the
    end), a gzip run resumes from that checkpoint: the dumps are cut back to it, the torn
    member dropped, and the rest appended as a new member, so every reader gets the
    uninterrupted run's frames, each once (issue 18: they got ``... 225, 250, 225, 250``, or
    a zlib error at the torn member)."""
    gz = ["run.dump.compress=gzip", "particles.speed=0.5"]
    full = tmp_path / "full"
    if engine == "lammps":
        _run("box", full, 4000, 250, extra=gz)
        at, ckpt_step = 3600, 3000
    else:
        _run("box", full, 1200, 100, engine="numpy", ckpt=300, extra=gz)
        at, ckpt_step = 1000, 900
    cut = tmp_path / "cut"
    assert _as_if_killed(full, cut, at) == ckpt_step
    assert frame_steps(cut)[-1] > ckpt_step          # frames past the checkpoint to cut back
    m = resume_run(cut, progress=False)
    assert m.status == "ok", m.message
    assert m.segments[-1].from_step == ckpt_step
    _same_outputs(full, cut)
    _gzip_dumps_read_back(full, cut)


@pytest.mark.lammps
def test_a_gzip_run_resumed_without_a_checkpoint_starts_over_cleanly(tmp_path):
    """Every checkpoint removed: the resume starts from step 0 and the gzipped dumps of the
    killed run are removed first (not only plain ``traj.dump``), so nothing is appended to
    them."""
    gz = ["run.dump.compress=gzip"]
    full = tmp_path / "full"
    _run("box", full, 4000, 250, extra=gz)
    cut = tmp_path / "cut"
    _as_if_killed(full, cut, 3600)
    shutil.rmtree(cut / "checkpoint")
    m = resume_run(cut, progress=False)
    assert m.status == "ok" and m.segments[-1].from_step == 0
    _same_outputs(full, cut)
    _gzip_dumps_read_back(full, cut)


@pytest.mark.parametrize("scene", ["box", "couette"])
def test_numpy_resume_is_bit_for_bit(tmp_path, scene):
    full = tmp_path / "full"
    _run(scene, full, 1200, 100, engine="numpy", ckpt=300)
    cut = tmp_path / "cut"
    assert _as_if_killed(full, cut, 1000) == 900
    m = resume_run(cut, progress=False)
    assert m.status == "ok"
    _same_outputs(full, cut)


@pytest.mark.parametrize("integrator", ["leapfrog", "midpoint", "predictor-corrector"])
def test_numpy_resume_keeps_the_integrators_own_state(tmp_path, integrator):
    """The integrators beyond velocity Verlet carry state of their own (the leapfrog's
    started stagger, the midpoint rule's level n-1, the predictor-corrector's gaps and
    dashpot forces of the last step); the checkpoint holds it, so the resume is exact."""
    full = tmp_path / "full"
    extra = ["particles.speed=0.5", f"run.integrator={integrator}", "run.dt=2e-6"]
    _run("box", full, 600, 50, engine="numpy", ckpt=200, extra=extra)
    cut = tmp_path / "cut"
    assert _as_if_killed(full, cut, 500) == 400
    m = resume_run(cut, progress=False)
    assert m.status == "ok", m.message
    _same_outputs(full, cut)


@pytest.mark.lammps
def test_extending_a_finished_run_equals_the_longer_run(tmp_path):
    """A run of 2000 steps extended to 4000 is the 4000-step run (2000 being a checkpoint
    step, LAMMPS re-neighboured there in both)."""
    _run("box", tmp_path / "long", 4000, 250, extra=["particles.speed=0.5"])
    short = tmp_path / "short"
    _run("box", short, 2000, 250, extra=["particles.speed=0.5"])
    m = resume_run(short, overrides=["run.steps=4000"], progress=False)
    assert m.status == "ok" and m.steps == 4000
    _same_outputs(tmp_path / "long", short)
    # scene.toml and in.lammps now describe the whole run
    assert lammpsgran.open_run(short).scene.run.steps == 4000
    assert "run             4000" in (short / "in.lammps").read_text()


@pytest.mark.lammps
def test_resume_without_a_checkpoint_starts_over(tmp_path):
    """checkpoint_every = 0: nothing to resume from, so the run is redone from step 0 (equal
    to the uninterrupted run, the lost work the price of no checkpoints)."""
    full = tmp_path / "full"
    _run("two-disk", full, 1000, 100, ckpt=0)
    assert not ck.list_checkpoints(full)
    cut = tmp_path / "cut"
    shutil.copytree(full, cut)
    ck.truncate_outputs(cut, 500)
    m = json.loads((cut / "manifest.json").read_text())
    m["status"] = "interrupted"
    (cut / "manifest.json").write_text(json.dumps(m))
    assert resume_run(cut, progress=False).status == "ok"
    _same_outputs(full, cut)


@pytest.mark.lammps
def test_a_truncated_checkpoint_falls_back_to_the_one_before(tmp_path):
    full = tmp_path / "full"
    _run("box", full, 3000, 250)
    cut = tmp_path / "cut"
    _as_if_killed(full, cut, 2600)
    # the kill hit while restart.2000 was written: only its first bytes are there
    r2000 = cut / "checkpoint" / "restart.2000"
    r2000.write_bytes(r2000.read_bytes()[:3000])
    assert [c.step for c in ck.list_checkpoints(cut)] == [2000]
    m = resume_run(cut, progress=False)
    # no readable checkpoint left: started over, still the same result
    assert m.segments[-1].from_step == 0
    _same_outputs(full, cut)


@pytest.mark.lammps
def test_resume_refuses_other_physics_and_finished_runs(tmp_path, cli):
    d = tmp_path / "r"
    _run("two-disk", d, 600, 100)
    code, _, err = cli("resume", d)
    assert code == 2 and "complete" in err and "run.steps" in err
    code, _, err = cli("resume", d, "--set", "contact.mu=0.1")
    assert code == 2 and "only run.steps" in err
    code, _, err = cli("run", "two-disk", "--out", d, "--resume", "--set", "contact.mu=0.1",
                       "--set", "run.steps=900")
    assert code == 2 and "contact.mu" in err


@pytest.mark.lammps
@pytest.mark.parametrize("compress", ["none", "gzip"])
def test_sigkill_half_way_then_resume_is_bit_for_bit(tmp_path, compress):
    """The real thing: `lammpsgran run` killed with SIGKILL half-way, `lammpsgran resume`.
    Gzipped, the kill leaves an unfinished gzip member and frames past the newest
    checkpoint; a second copy of the killed run, its newest checkpoint removed, resumes from
    the one before (more frames to cut back).  Both end as the uninterrupted run, readable
    by gzip, zcat, the project's reader and MDAnalysis."""
    args = ["box", "--set", "run.steps=30000", "--set", "run.dump_every=500", "--set",
            "run.checkpoint_every=2000", "--set", "particles.speed=0.5", "--quiet",
            "--set", f"run.dump.compress={compress}"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [
        str(Path(lammpsgran.__file__).parents[1]), os.environ.get("PYTHONPATH")])))
    cmd = [sys.executable, "-m", "lammpsgran.cli", "run", *args]
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert subprocess.run(cmd + ["--out", str(full)], env=env).returncode == 0
    p = subprocess.Popen(cmd + ["--out", str(cut)], env=env)
    while not frame_steps(cut) or frame_steps(cut)[-1] < 15000:
        time.sleep(0.01)
        assert p.poll() is None
    p.send_signal(signal.SIGKILL)
    p.wait()
    r = lammpsgran.open_run(cut)
    assert r.status == "incomplete" and "incomplete (stopped at step" in r.completion
    assert r.manifest.wall_time > 0
    older = tmp_path / "older"
    shutil.copytree(cut, older)
    newest = ck.list_checkpoints(older)[-1]
    for f in newest.files:
        f.unlink()
    for d in (cut, older):
        res = subprocess.run([sys.executable, "-m", "lammpsgran.cli", "resume", str(d),
                              "--quiet"], env=env, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        _same_outputs(full, d)
        a, b = list(iter_frames(full))[-1], list(iter_frames(d))[-1]
        assert np.array_equal(a.x, b.x)
        if compress == "gzip":
            _gzip_dumps_read_back(full, d)
    assert lammpsgran.open_run(older).manifest.segments[-1].from_step == newest.step - 2000


@pytest.mark.slow
def test_mpi_resume_continues_with_lammps_restart_semantics(tmp_path):
    """2 ranks: resumed from a checkpoint, the frames run on without gap or repeat, and the
    positions stay within 1e-9 m of the uninterrupted 2-rank run over 1000 settling steps."""
    full = tmp_path / "full"
    _run("box", full, 4000, 250, np_=2)
    cut = tmp_path / "cut"
    assert _as_if_killed(full, cut, 3600) == 3000
    m = resume_run(cut, progress=False)
    assert m.status == "ok" and m.nprocs == 2
    steps = frame_steps(cut)
    assert steps == list(range(0, 4001, 250))
    worst = max(float(np.abs(a.x - b.x).max()) for a, b in zip(iter_frames(full),
                                                               iter_frames(cut)))
    assert worst < 1e-9


@pytest.mark.lammps
def test_a_plugin_law_resumes_from_its_checkpoint_in_a_new_process(tmp_path):
    """The gran/ciamarra plugin's checkpoint is checked by a probe that loads the plugin as
    the deck does: in a fresh process (``lammpsgran resume``, a study's new worker) the probe
    once read the restart without it, judged every checkpoint unreadable and ran the whole
    run again from step 0.  Extended in a new process, the couette run continues from its
    last step and equals the longer run."""
    _run("couette", tmp_path / "long", 4000, 250)
    short = tmp_path / "short"
    _run("couette", short, 2000, 250)
    # RUNDIR as a user types it: relative to the working directory
    done = subprocess.run([sys.executable, "-m", "lammpsgran.cli", "resume", short.name,
                           "--steps", "4000", "--quiet"], capture_output=True, text=True,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    m = lammpsgran.open_run(short).manifest
    assert [(s.from_step, s.to_step) for s in m.segments] == [(0, 2000), (2000, 4000)]
    _same_outputs(tmp_path / "long", short)
