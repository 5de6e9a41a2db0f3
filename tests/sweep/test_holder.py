"""A point another process holds (issue 33, item 5).

A sweep on a real ``dask scheduler`` whose worker was killed outright with its nanny left the
point's row "running" and the sweep incomplete: the killed worker, orphaned, stayed a zombie
where nothing reaped it, so its ``run.lock`` looked alive, and the rescheduled task returned
at once.  Now a lock is alive only if its writer is (not a zombie, not a process that reused
its pid), and a task whose point a live process really holds waits for it instead of
reporting it running.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lammpsgran.rundir import lifecycle
from lammpsgran.sweep import define, read_table

ROOT = Path(__file__).resolve().parents[2]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _lock(pid: int, started: float) -> dict:
    return {"pid": pid, "host": socket.gethostname(), "started": started,
            "heartbeat": time.time(), "step": 0}


def _zombie() -> subprocess.Popen:
    """A child that has exited and has not been waited for."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        stat = Path(f"/proc/{child.pid}/stat").read_text()
        if stat.rsplit(")", 1)[1].split()[0] == "Z":
            return child
        time.sleep(0.01)
    raise AssertionError("the child did not exit")


def test_a_lock_is_alive_only_while_its_writer_is():
    assert lifecycle.lock_alive(_lock(os.getpid(), time.time()))
    child = _zombie()
    try:
        # started after the child was: only the zombie rule can say it is dead
        assert not lifecycle.lock_alive(_lock(child.pid, time.time() + 60))
    finally:
        child.wait()
    assert not lifecycle.lock_alive(_lock(child.pid, time.time()))     # reaped: gone
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        assert lifecycle.lock_alive(_lock(sleeper.pid, time.time() + 5))
        # a lock written 100 s before this process existed: its pid was reused
        assert not lifecycle.lock_alive(_lock(sleeper.pid, time.time() - 100))
    finally:
        sleeper.kill()
        sleeper.wait()
    other = {**_lock(12345, time.time()), "host": "another-host"}
    assert lifecycle.lock_alive(other)                      # a fresh heartbeat elsewhere
    other["heartbeat"] = time.time() - lifecycle.STALE_AFTER - 1
    assert not lifecycle.lock_alive(other)


@pytest.mark.lammps
def test_a_task_waits_for_the_live_process_that_holds_its_point(tmp_path):
    """A second holder of the point (here a plain process running it) is waited for, and its
    run is the row: not run again, not reported as running."""
    from lammpsgran.sweep.directory import prepare
    from lammpsgran.sweep.task import run_point
    spec = define("box", {"contact.mu": [0.3]}, set=["particles.count=30", "run.duration=2"])
    job = prepare(spec, tmp_path / "sw").jobs[0]
    rundir = Path(job["rundir"])
    (tmp_path / "job.json").write_text(json.dumps(job, default=str))
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import json, sys\n"
         "from lammpsgran.engines.orchestrator import run_scene\n"
         "job = json.load(open(sys.argv[1]))\n"
         "run_scene(job['scene'], job['rundir'], engine=job['engine'],\n"
         "          overrides=job['overrides'], nprocs=1, progress=False)\n",
         str(tmp_path / "job.json")], env=_env(), stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while lifecycle.run_state(rundir).state != lifecycle.RUNNING:
            assert holder.poll() is None, holder.communicate()
            assert time.monotonic() < deadline, "the holder never started its run"
            time.sleep(0.02)
        row = run_point(job)
        assert holder.wait(timeout=60) == 0, holder.communicate()
    finally:
        if holder.poll() is None:
            holder.kill()
            holder.wait()
    assert row["status"] == "ok", row
    m = json.loads((rundir / "manifest.json").read_text())
    assert len(m["segments"]) == 1 and m["segments"][0]["status"] == "ok"    # the holder's


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args, log: Path) -> subprocess.Popen:
    return subprocess.Popen(args, env=_env(), stdout=log.open("w"), stderr=subprocess.STDOUT,
                            start_new_session=True)


@pytest.mark.slow
@pytest.mark.lammps
def test_a_worker_killed_with_its_nanny_on_a_real_scheduler(tmp_path):
    """``dask scheduler`` and ``dask worker`` processes as on a cluster; a worker and its
    nanny are SIGKILLed mid-run (so the worker is orphaned, as when a node's job is killed),
    a fresh worker joins, and the sweep ends with every row ok."""
    import psutil
    dask = str(Path(sys.executable).with_name("dask"))
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [_start([dask, "scheduler", "--host", "127.0.0.1", "--port",
                     address.rsplit(":", 1)[1], "--dashboard-address", ":0"],
                    tmp_path / "scheduler.log")]

    def worker(i):
        procs.append(_start([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                             "--name", f"w{i}", "--dashboard-address", ":0"],
                            tmp_path / f"worker{i}.log"))
    try:
        deadline = time.monotonic() + 60
        while True:                   # the scheduler listens before anything connects
            try:
                socket.create_connection(("127.0.0.1", int(address.rsplit(":", 1)[1])),
                                         timeout=1).close()
                break
            except OSError:
                assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
                assert time.monotonic() < deadline, "the scheduler never listened"
                time.sleep(0.1)
        worker(0)
        worker(1)
        out = tmp_path / "sw"
        sweep = subprocess.Popen(
            [sys.executable, "-m", "lammpsgran.cli", "sweep", "box", "--grid",
             "particles.seed=1:2:2", "--set", "particles.count=30", "--set",
             "run.duration=3", "--out", str(out), "--scheduler", address, "--quiet"],
            env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        target, deadline = None, time.monotonic() + 120
        while target is None:
            assert sweep.poll() is None, sweep.communicate()
            assert time.monotonic() < deadline, "no run started"
            for m in out.glob("p*/manifest.json"):
                try:
                    running = json.loads(m.read_text())["status"] == "running"
                except (OSError, ValueError):
                    continue
                lock = lifecycle.read_lock(m.parent)
                if running and lock and psutil.pid_exists(int(lock["pid"])):
                    target = int(lock["pid"])
            time.sleep(0.05)
        time.sleep(0.5)
        victim = psutil.Process(target)
        nanny = victim.parent()
        assert "worker" in " ".join(nanny.cmdline()), nanny.cmdline()
        for p in (nanny, *victim.children(recursive=True), victim):
            p.send_signal(signal.SIGKILL)
        worker(2)
        stdout, stderr = sweep.communicate(timeout=240)
        assert sweep.returncode == 0, (stdout, stderr)
        rows = read_table(out)
        assert [r["status"] for r in rows] == ["ok", "ok"], rows
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
