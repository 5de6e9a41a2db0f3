"""A sweep killed outright (SIGKILL of the driver, which takes its workers with it) and run
again: every point is judged from its run directory by the one judgment
(:func:`lammpsgran.rundir.lifecycle.run_state`) that ``resume`` makes too.

Issue 23: a point finished by a resume (segments ``[0 -> killed], [k -> end, ok]``) was run
again from step 0 by the next invocation, because the resume writes ``run.dump_every`` out
into ``scene.toml`` and the sweep took that for another scene.  Each test here kills a real
sweep (real LAMMPS, real Dask workers) once a point is past its checkpoints, re-runs the same
command and asserts which points ran and from which step; then a third invocation on the
finished sweep must run nothing and leave every manifest's bytes and mtime untouched.

The runs are a tiny box (30 disks, ~1 s of LAMMPS each) with a checkpoint every 10,000 of its
100,000 steps, so the kill lands between checkpoints.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lammpsgran.rundir import lifecycle
from lammpsgran.rundir.checkpoint import list_checkpoints
from lammpsgran.sweep import read_table

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
STEPS, EVERY = 100_000, 10_000
TINY = ["particles.count=30", f"run.steps={STEPS}", f"run.checkpoint_every={EVERY}"]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _args(out: Path, grid: str, workers: int) -> list[str]:
    sets = sum((["--set", s] for s in TINY), [])
    return [sys.executable, "-m", "lammpsgran.cli", "sweep", "box", "--grid", grid, *sets,
            "--out", str(out), "--workers", str(workers), "--quiet"]


def _segments(rundir: Path) -> list[tuple]:
    m = json.loads((rundir / "manifest.json").read_text())
    return [(g["from_step"], g.get("to_step"), g.get("status")) for g in m["segments"]]


def _past_checkpoints(rundir: Path, n: int = 2, beyond: int = 0) -> bool:
    """``rundir``'s run holds ``n`` checkpoints past step ``beyond`` and has gone on writing
    frames after the newest, so its files are whole when the kill comes (a kill while LAMMPS
    writes one tears it, and a resume takes the one before: see the two-worker test)."""
    steps = [c.step for c in list_checkpoints(rundir) if c.step > beyond]
    if len(steps) < n:
        return False
    last = lifecycle.last_step_on_disk(rundir)
    return last is not None and last > steps[-1]


def _kill_when(args, ready, timeout=120.0) -> None:
    """Start the sweep, SIGKILL the driver as soon as ``ready()`` holds, and wait until its
    workers are gone (they die with it: ``PR_SET_PDEATHSIG``)."""
    import psutil
    proc = subprocess.Popen(args, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        while not ready():
            assert proc.poll() is None, ("the sweep ended before the kill", proc.communicate())
            assert time.monotonic() < deadline, "the sweep never got there"
            time.sleep(0.005)
        children = psutil.Process(proc.pid).children(recursive=True)
        proc.kill()
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
        proc.communicate()
    gone, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, "workers outlived their driver"
    assert proc.returncode == -signal.SIGKILL


def _rerun(args) -> subprocess.CompletedProcess:
    r = subprocess.run(args, env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r


def _stamp(out: Path) -> dict:
    return {p.parent.name: (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(out.glob("p*/manifest.json"))}


def _states(out: Path) -> dict:
    return {p.name: lifecycle.run_state(p) for p in sorted(out.glob("p*"))}


def _third_run_touches_nothing(out: Path, args) -> None:
    before, table = _stamp(out), (out / "results.csv").read_bytes()
    r = _rerun(args)
    assert "every run finished: nothing to run" in r.stdout, r.stdout
    assert _stamp(out) == before            # not one manifest rewritten
    assert (out / "results.csv").read_bytes() == table      # the same table, not re-analysed
    assert [row["status"] for row in read_table(out)] == ["ok"] * len(before)
    assert all(st.state == lifecycle.FINISHED for st in _states(out).values())


def test_one_worker_killed_after_the_second_points_second_checkpoint(tmp_path):
    out = tmp_path / "sw"
    args = _args(out, "contact.mu=0.1,0.2,0.3", workers=1)
    names = ["p000_mu=0.1", "p001_mu=0.2", "p002_mu=0.3"]
    _kill_when(args, lambda: _past_checkpoints(out / names[1]))
    st = _states(out)
    assert st[names[0]].state == lifecycle.FINISHED
    assert st[names[1]].state == lifecycle.INTERRUPTED and st[names[1]].status == "incomplete"
    assert st[names[1]].resumable and st[names[1]].checkpoint >= 2 * EVERY
    assert names[2] not in st or st[names[2]].state in (lifecycle.NEW, lifecycle.INTERRUPTED)
    resume_from = st[names[1]].checkpoint
    first = _stamp(out)[names[0]]

    r = _rerun(args)                                    # second invocation
    assert "1 finished, 2 to run (1 resumed from a checkpoint, 1 from step 0)" in r.stdout
    assert _stamp(out)[names[0]] == first               # the finished point is left alone
    assert _segments(out / names[0]) == [(0, STEPS, "ok")]
    # the killed point: its killed segment is a gap the resumed one covers
    assert _segments(out / names[1]) == [(0, None, None), (resume_from, STEPS, "ok")]
    assert _segments(out / names[2]) == [(0, STEPS, "ok")]
    st = _states(out)
    assert st[names[1]].state == lifecycle.FINISHED and st[names[1]].gaps == 1

    _third_run_touches_nothing(out, args)                # third invocation
    assert _segments(out / names[1]) == [(0, None, None), (resume_from, STEPS, "ok")]


def test_two_workers_killed_mid_sweep(tmp_path):
    out = tmp_path / "sw"
    args = _args(out, "contact.mu=0.1,0.2,0.3,0.4", workers=2)

    def some_point_past_two_checkpoints():
        return any(_past_checkpoints(p) and lifecycle.run_state(p).state
                   != lifecycle.FINISHED for p in out.glob("p*"))

    _kill_when(args, some_point_past_two_checkpoints)
    before = _states(out)
    killed = {n: s for n, s in before.items() if s.state == lifecycle.INTERRUPTED}
    assert any(s.resumable for s in killed.values()), before
    finished = _stamp(out)
    finished = {n: v for n, v in finished.items() if before[n].state == lifecycle.FINISHED}

    _rerun(args)
    after = _stamp(out)
    for n, v in finished.items():                       # kept, byte for byte
        assert after[n] == v
    for p in sorted(out.glob("p*")):
        segs = _segments(p)
        assert segs[-1][1:] == (STEPS, "ok"), (p.name, segs)
        st = before.get(p.name)
        if st is None or st.state == lifecycle.NEW or st.segments == 0:
            # not started, or killed before its first manifest (while packing): from scratch
            assert segs == [(0, STEPS, "ok")]
        elif st.state == lifecycle.INTERRUPTED:
            # resumed from the checkpoint it had, or from step 0 when it had none; the kill
            # lands anywhere in this point's run, so it may have torn the newest checkpoint
            # (LAMMPS was writing it): the resume then takes the one before
            allowed = {st.checkpoint or 0} | ({st.checkpoint - EVERY} if st.checkpoint else set())
            assert segs[:-1] == [(0, None, None)] and segs[-1][0] in allowed, (p.name, segs)
    assert len(after) == 4
    _third_run_touches_nothing(out, args)


def test_a_point_killed_twice_finishes_in_three_segments(tmp_path):
    out = tmp_path / "sw"
    args = _args(out, "contact.mu=0.3", workers=1)
    rundir = out / "p000_mu=0.3"
    _kill_when(args, lambda: _past_checkpoints(rundir))
    first = lifecycle.run_state(rundir)
    assert first.resumable, first
    a = first.checkpoint
    # killed again two checkpoints after the resume started
    _kill_when(args, lambda: len(_segments(rundir)) == 2 and _past_checkpoints(rundir, 2, a))
    second = lifecycle.run_state(rundir)
    assert second.resumable and second.checkpoint > a and second.gaps == 1, second
    assert "killed" in second.describe()
    b = second.checkpoint
    _rerun(args)
    assert _segments(rundir) == [(0, None, None), (a, None, None), (b, STEPS, "ok")]
    st = lifecycle.run_state(rundir)
    assert st.state == lifecycle.FINISHED and st.segments == 3 and st.gaps == 2
    assert "3 segments, 2 killed" in st.describe()
    _third_run_touches_nothing(out, args)
