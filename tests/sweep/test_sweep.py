"""Sweeps on Dask distributed: real LocalClusters (worker processes, one thread each), real
LAMMPS runs of a small box (30-40 disks, a few hundred steps), no mocks of Dask.

What is checked: the grid (lists, ranges, product, zip, seeds) and its validation before any
run (exit 2 naming the point and key); each run directory really holds its point's scene; the
results table (CSV and Parquet) and exit statuses 0 / 3 / 1; resume (finished runs skipped,
killed ones restarted, another definition refused unless --force); a worker killed mid-run
whose task Dask reschedules; Ctrl-C/SIGTERM and SIGKILL of the driver; ``--scheduler`` on a
LocalCluster started here; dask-jobqueue's job scripts and its local stand-in; the report.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from lammpsgran.sweep.clusters import jobqueue_cluster
from lammpsgran.sweep.grid import parse_values
from lammpsgran.sweep.directory import run_state
from lammpsgran.sweep.table import write_table
from lammpsgran.sweep import (PointError, SweepError, SweepExecutor, define, exit_status, read_table, sweep)

pytestmark = pytest.mark.lammps   # runs real LAMMPS

SMALL = ["particles.count=30", "run.steps=300"]
ROOT = Path(__file__).resolve().parents[1]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "lammpsgran.cli", *map(str, args)],
                          capture_output=True, text=True, env=_env(), timeout=timeout)


def _manifest(rundir: Path) -> dict:
    return json.loads((rundir / "manifest.json").read_text())


@pytest.fixture(scope="module")
def cluster():
    """A real LocalCluster: 2 worker processes, 1 thread each, on 127.0.0.1."""
    from distributed import LocalCluster
    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                     dashboard_address=":0")
    yield c
    c.close()


@pytest.fixture
def client(cluster):
    from distributed import Client
    with Client(cluster) as cl:
        yield cl


# ------------------------------------------------------------------------------- grid
def test_values_lists_ranges_and_vectors():
    assert parse_values("k", "0.76,0.78") == [0.76, 0.78]
    assert parse_values("k", "0.74:0.82:9") == [0.74, 0.75, 0.76, 0.77, 0.78, 0.79, 0.8,
                                                  0.81, 0.82]
    assert parse_values("k", "1:9:5") == [1, 3, 5, 7, 9]
    assert all(isinstance(v, int) for v in parse_values("k", "1:9:5"))
    assert parse_values("k", "gap,tangent,1.2") == ["gap", "tangent", 1.2]
    assert parse_values("k", "[0,-9.81],[0,-1]") == [[0, -9.81], [0, -1]]
    for bad in ("0.1:0.5", "0.1:0.5:0", "a:b:3", "0.1,,0.2", ""):
        with pytest.raises((SweepError, PointError)):
            define("box", [f"contact.mu={bad}"], set=SMALL)


def test_product_zip_seeds_and_names():
    spec = define("box", {"contact.mu": [0.1, 0.5], "contact.kn": [2000.0, 3200.0, 4000.0]},
                  set=SMALL, seeds=2)
    assert len(spec.points) == 2 * 3 * 2
    assert spec.keys == ["contact.mu", "contact.kn", "particles.seed"]
    assert {p.keys["particles.seed"] for p in spec.points} == {7, 8}   # box.toml: seed 7
    assert len({p.name for p in spec.points}) == len(spec.points)
    z = define("box", ["contact.mu=0.1,0.5", "contact.kn=2000,4000"], set=SMALL, zip=True)
    assert [p.keys for p in z.points] == [{"contact.mu": 0.1, "contact.kn": 2000},
                                          {"contact.mu": 0.5, "contact.kn": 4000}]
    # labels of 6 significant digits coincide; the index still keeps the names apart
    close = define("box", {"contact.mu": [0.1234561, 0.1234562]}, set=SMALL)
    assert len({p.name for p in close.points}) == 2
    # the resolved scene of each point carries its values
    p = spec.points[-1]
    assert spec.resolved[p.name]["contact"]["mu"] == p.keys["contact.mu"]
    assert spec.resolved[p.name]["particles"]["seed"] == p.keys["particles.seed"]
    with pytest.raises(SweepError, match="same number of values"):
        define("box", ["contact.mu=0.1,0.5", "contact.kn=1,2,3"], zip=True)
    with pytest.raises(SweepError, match="particles.seed"):
        define("box", ["particles.seed=1,2"], seeds=3)


def test_a_definition_reads_back_equal_from_sweep_toml(tmp_path):
    import numpy as np
    from lammpsgran import load_scene
    from lammpsgran.sweep.directory import prepare
    from lammpsgran.sweep import load_spec
    spec = define(load_scene("box", SMALL), {"contact.mu": np.linspace(0.1, 0.3, 3),
                                             "run.gravity": [(0.0, -9.81), (0.0, -1.62)]})
    prepare(spec, tmp_path / "sw")
    prepare(spec, tmp_path / "sw")             # the same sweep again: accepted
    again = load_spec(tmp_path / "sw")
    assert again.definition() == spec.definition()
    assert [p.name for p in again.points] == [p.name for p in spec.points]
    assert again.resolved == spec.resolved
    with pytest.raises(SweepError, match="different sweep"):
        prepare(define(load_scene("box", SMALL), {"contact.mu": [0.1]}), tmp_path / "sw")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("someone's files")
    with pytest.raises(SweepError, match="not a sweep directory"):
        prepare(spec, tmp_path / "busy")


def test_invalid_point_exits_2_naming_point_and_key_before_anything_runs(tmp_path):
    with pytest.raises(PointError) as err:
        define("box", ["contact.mu=0.2,-0.3"], set=SMALL)
    assert err.value.point.startswith("p001") and err.value.key == "contact.mu"
    out = tmp_path / "sw"
    r = _cli("sweep", "box", "--grid", "contact.mu=0.2,-0.3", *sum([["--set", s] for s in SMALL],
                                                                   []), "--out", out)
    assert r.returncode == 2, r.stderr
    assert "point p001_mu=-0.3" in r.stderr and "contact.mu = -0.3: must be >= 0" in r.stderr
    assert not out.exists()
    r = _cli("sweep", "box", "--grid", "contact.mux=0.1", "--out", out)
    assert r.returncode == 2 and "contact.mux" in r.stderr and "allowed keys" in r.stderr


# --------------------------------------------------------- run state and the task itself
def test_run_state_and_run_point_on_real_runs(tmp_path, monkeypatch):
    import lammpsgran
    from lammpsgran.sweep.directory import prepare
    from lammpsgran.sweep.task import run_point
    spec = define("box", {"contact.mu": [0.3]}, set=SMALL)
    plan = prepare(spec, tmp_path / "sw")
    job = plan.jobs[0]
    rundir = Path(job["rundir"])
    assert {n: st.state for n, st in plan.states.items()} == {job["name"]: "new"}
    assert plan.todo == [job]
    row = run_point(job)                      # in this process: real LAMMPS
    assert row["status"] == "ok" and run_state(rundir, job["resolved"]).state == "finished"
    first = (rundir / "manifest.json").stat().st_mtime_ns
    assert run_point(job)["status"] == "ok"   # idempotent: a finished run is only read
    assert (rundir / "manifest.json").stat().st_mtime_ns == first
    other = define("box", {"contact.mu": [0.4]}, set=SMALL)
    assert run_state(rundir, other.resolved[other.points[0].name]).state == "changed"
    m = _manifest(rundir)
    (rundir / "manifest.json").write_text(json.dumps({**m, "status": "running"}))
    assert run_state(rundir, job["resolved"]).state == "interrupted"   # no live lock: killed
    (rundir / "manifest.json").write_text(json.dumps({**m, "status": "error"}))
    assert run_state(rundir, job["resolved"]).state == "failed"
    (rundir / "manifest.json").unlink()
    assert run_state(rundir, job["resolved"]).state == "interrupted"
    # an interrupted run is resumed from its newest checkpoint (here the final one, so
    # nothing is left to run): a second segment, no restart
    (rundir / "manifest.json").write_text(json.dumps({**m, "status": "interrupted"}))
    assert run_point(job)["status"] == "ok"
    segments = _manifest(rundir)["segments"]
    assert [g["from_step"] for g in segments] == [0, m["steps"]], segments
    # finished by that resume (its scene.toml now spells run.dump_every out): still this
    # point's run, finished, and a recomputed task leaves it alone (issue 23)
    assert run_state(rundir, job["resolved"]).state == "finished"
    first = (rundir / "manifest.json").stat().st_mtime_ns
    assert run_point(job)["status"] == "ok"
    assert (rundir / "manifest.json").stat().st_mtime_ns == first
    # one that cannot be resumed (its manifest lost) is cleared and run again
    (rundir / "manifest.json").unlink()
    (rundir / "stale.txt").write_text("left by a killed attempt")
    assert run_point(job)["status"] == "ok"
    assert len(_manifest(rundir)["segments"]) == 1
    assert not (rundir / "stale.txt").exists()          # restarted from a clean directory


# ------------------------------------------------------------------ a sweep end to end
@pytest.mark.slow
def test_cli_sweep_table_resume_and_changed_definition(tmp_path):
    out = tmp_path / "sw"
    sets = sum([["--set", s] for s in SMALL], [])
    r = _cli("sweep", "box", "--grid", "contact.mu=0.1,0.5", "--seeds", "2", *sets,
             "--out", out, "--workers", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "4 runs" in r.stdout and "0 finished, 4 to run" in r.stdout
    assert "2 local worker processes" in r.stdout
    rows = read_table(out)
    assert [row["status"] for row in rows] == ["ok"] * 4
    assert {(row["contact.mu"], row["particles.seed"]) for row in rows} == \
        {(0.1, 7), (0.1, 8), (0.5, 7), (0.5, 8)}
    for row in rows:
        rundir = out / row["run"]
        m = _manifest(rundir)
        assert m["law"]["mu"] == row["contact.mu"] and m["seed"] == row["particles.seed"]
        assert row["steps_done"] == row["steps"] == 300 == m["steps_done"]
        assert row["wall_time"] == m["wall_time"] and row["ns_per_atom_step"] > 0
        assert row.get("summary_error") or "packing_fraction" in row   # summary module or why not
    # different seeds give different packings, so different runs
    a, b = (tomllib.loads((out / rows[i]["run"] / "scene.toml").read_text()) for i in (0, 1))
    assert a["particles"]["seed"] != b["particles"]["seed"]
    assert (out / "results.parquet").is_file()
    import pyarrow.parquet as pq
    pt = pq.read_table(out / "results.parquet").to_pylist()
    assert [p["run"] for p in pt] == [row["run"] for row in rows]
    assert [p["wall_time"] for p in pt] == [row["wall_time"] for row in rows]
    sweep_toml = tomllib.loads((out / "sweep.toml").read_text())
    assert sweep_toml["sweep"]["grid"] == {"contact.mu": [0.1, 0.5]}
    assert len(sweep_toml["points"]) == 4

    before = {row["run"]: (out / row["run"] / "manifest.json").stat().st_mtime_ns
              for row in rows}
    r = _cli("sweep", "box", "--grid", "contact.mu=0.1,0.5", "--seeds", "2", *sets,
             "--out", out, "--quiet")
    assert r.returncode == 0 and "every run finished: nothing to run" in r.stdout, r.stdout + r.stderr
    assert before == {row["run"]: (out / row["run"] / "manifest.json").stat().st_mtime_ns
                      for row in rows}
    assert [row["wall_time"] for row in read_table(out)] == [row["wall_time"] for row in rows]

    r = _cli("sweep", "box", "--grid", "contact.mu=0.1,0.7", "--seeds", "2", *sets,
             "--out", out, "--quiet")
    assert r.returncode == 2 and "different sweep" in r.stderr and "grid" in r.stderr
    r = _cli("sweep", "box", "--grid", "contact.mu=0.1,0.7", "--seeds", "2", *sets,
             "--out", out, "--quiet", "--force")
    # mu = 0.1 points are unchanged and kept; the mu = 0.7 ones (named p002, p003 like the
    # old mu = 0.5 runs, whose scene.toml now differs) run again
    assert r.returncode == 0 and "2 finished, 2 to run" in r.stdout, r.stdout + r.stderr
    assert {row["contact.mu"] for row in read_table(out)} == {0.1, 0.7}


def test_failed_and_unstable_runs_are_recorded_and_the_sweep_goes_on(tmp_path, client):
    # dt = 2e-3 s loses disks through the walls within 300 steps (unstable); a packing
    # fraction of 0.89 passes scene validation but no packing reaches it (error, at plan time)
    rows = sweep("box", {"run.dt": [2e-5, 2e-3]}, tmp_path / "u", set=SMALL, client=client)
    rows = rows.to_dict("records")
    assert [r["status"] for r in rows] == ["ok", "unstable"]
    assert "Lost atoms" in rows[1]["message"] or "exploded" in rows[1]["message"]
    assert exit_status(rows) == 3
    small_box = ["domain.width=0.05", "domain.height=0.05", "run.steps=300"]
    t = sweep("box", {"particles.packing_fraction": [0.5, 0.89]}, tmp_path / "f",
              set=small_box, client=client).to_dict("records")
    assert [r["status"] for r in t] == ["ok", "error"]
    assert "particles.packing_fraction" in t[1]["message"]
    assert exit_status(t) == 1 and exit_status(rows + t) == 1


def test_results_without_pandas_are_a_list_of_dicts(tmp_path, client, monkeypatch):
    import pyarrow as pa
    pa.table({"a": [1.0]}).to_pylist()   # pyarrow looks for pandas once, on first use
    monkeypatch.setitem(sys.modules, "pandas", None)     # as if pandas were not installed
    rows = sweep("box", {"contact.mu": [0.2]}, tmp_path / "np", set=SMALL, client=client)
    assert isinstance(rows, list) and rows[0]["status"] == "ok" and rows[0]["contact.mu"] == 0.2
    assert (tmp_path / "np" / "results.parquet").is_file()   # pyarrow needs no pandas


# ---------------------------------------------------------------- own client, faults
def test_executor_on_own_client_and_scheduler_address(tmp_path, cluster, client, cli):
    job = SweepExecutor(client).submit("box", ["particles.seed=1,2,3"], tmp_path / "ex",
                                       set=SMALL)
    assert len(job.futures) == 3 and not job.skipped
    table = job.result(timeout=120)
    assert list(table["status"]) == ["ok"] * 3 and list(table["particles.seed"]) == [1, 2, 3]
    # --scheduler: the command line connects to the LocalCluster started by this test
    code, out, err = cli("sweep", "box", "--grid", "particles.seed=4,5", *sum(
        [["--set", s] for s in SMALL], []), "--out", tmp_path / "sch",
        "--scheduler", cluster.scheduler_address, "--quiet")
    assert code == 0, err
    assert f"scheduler {cluster.scheduler_address} (2 workers now)" in out
    assert [r["status"] for r in read_table(tmp_path / "sch")] == ["ok", "ok"]
    code, out, err = cli("sweep", "box", "--out", tmp_path / "nos", "--set", "run.steps=10",
                         "--scheduler", "tcp://127.0.0.1:9", "--quiet")
    assert code == 2 and "no Dask scheduler answers" in err


def test_executor_takes_a_plain_process_pool(tmp_path):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        table = SweepExecutor(pool).submit("box", {"contact.mu": [0.2, 0.4]}, tmp_path / "pp",
                                           set=SMALL).result(timeout=120)
    assert list(table["status"]) == ["ok", "ok"]
    assert [_manifest(tmp_path / "pp" / r)["law"]["mu"] for r in table["run"]] == [0.2, 0.4]


@pytest.mark.slow
def test_worker_killed_mid_run_is_rescheduled_and_the_sweep_completes(tmp_path):
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as lc, Client(lc) as cl:
        out = tmp_path / "kill"
        job = SweepExecutor(cl, retries=2).submit("box", {"particles.seed": [7, 8]}, out,
                                                  set=["run.duration=1.5"])
        deadline = time.monotonic() + 60
        running = []
        while not running and time.monotonic() < deadline:
            running = [p.parent.name for p in out.glob("p*/manifest.json")
                       if _manifest(p.parent)["status"] == "running"]
            time.sleep(0.05)
        assert running, "no run started"
        time.sleep(0.3)
        name = running[0]
        key = job.futures[name].key
        addr = next(a for a, keys in cl.processing().items() if key in keys)
        pid = cl.run(os.getpid)[addr]
        os.kill(pid, signal.SIGKILL)
        table = job.result(timeout=180)
        assert list(table["status"]) == ["ok", "ok"]
        assert _manifest(out / name)["steps_done"] == _manifest(out / name)["steps"]
        story = cl.story(key)
        # the scheduler saw the worker go and put the task back: processing -> released,
        # then processing again on another worker, and finally memory
        sched = [s for s in story if s[0] == "scheduler"]
        lost = [i for i, s in enumerate(sched) if s[2] == "processing" and s[3] == "released"
                and "worker-cleanup" in str(s[5])]
        assert len(lost) == 1, sched
        assert "memory" in [s[3] for s in sched[lost[0]:]]


def _descendants(pid: int) -> list[int]:
    import psutil
    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def _alive(pids) -> list[int]:
    import psutil
    return [p for p in pids if psutil.pid_exists(p)
            and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]


def _wait_for_ok(out: Path, n: int, proc, timeout=120) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ok = sum(1 for p in out.glob("p*/manifest.json") if _manifest(p.parent)["status"] == "ok")
        if ok >= n:
            return ok
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("runs did not finish in time")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_driver_stopped_then_the_same_command_completes_only_the_missing_runs(tmp_path, sig):
    out = tmp_path / "sw"
    args = [sys.executable, "-m", "lammpsgran.cli", "sweep", "box", "--grid",
            "particles.seed=1:6:6", "--set", "run.duration=0.6", "--out", str(out),
            "--workers", "2", "--quiet"]
    proc = subprocess.Popen(args, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    _wait_for_ok(out, 2, proc)
    children = _descendants(proc.pid)
    assert len(children) >= 2             # the worker processes
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)          # Ctrl-C: the terminal signals the whole group
    else:
        proc.send_signal(sig)
    rc = proc.wait(timeout=60)
    _, err = proc.communicate()
    deadline = time.monotonic() + 20
    while _alive(children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(children), "workers outlived their driver"
    if sig != signal.SIGKILL:
        assert rc == {signal.SIGINT: 130, signal.SIGTERM: 143}[sig], err   # as `run`
        assert f"interrupted by {sig.name}" in err
        assert "Traceback" not in err      # the workers do not die one traceback each
        statuses = [r["status"] for r in read_table(out)]
        assert "pending" in statuses and "ok" in statuses, (statuses, err)
    else:
        assert rc == -signal.SIGKILL
    states = {p.name: run_state(p, tomllib.loads((p / "scene.toml").read_text()))
              for p in out.glob("p*") if (p / "scene.toml").exists()}
    finished = sum(1 for s in states.values() if s.state == "finished")
    assert 2 <= finished < 6
    r = subprocess.run(args, env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{finished} finished, {6 - finished} to run (" in r.stdout
    rows = read_table(out)
    assert [row["status"] for row in rows] == ["ok"] * 6
    assert [row["particles.seed"] for row in rows] == [1, 2, 3, 4, 5, 6]


# ---------------------------------------------------------------------- dask-jobqueue
def test_jobqueue_job_scripts_ask_for_the_right_resources():
    slurm = jobqueue_cluster("slurm", np=2, workers_per_job=2, queue="short", account="gran",
                             walltime="02:00:00", memory="8GB",
                             prologue=["source ~/venv/bin/activate"],
                             directives=["--constraint=skylake"])
    try:
        text = slurm.job_script()
    finally:
        slurm.close()
    for line in ("#SBATCH -p short", "#SBATCH -A gran", "#SBATCH -t 02:00:00",
                 "#SBATCH --cpus-per-task=4", "#SBATCH --constraint=skylake",
                 "source ~/venv/bin/activate"):
        assert line in text, text
    # two single-threaded workers: each runs one point (with its 2 ranks) at a time
    assert "--nthreads 1" in text and "--nworkers 2" in text
    pbs = jobqueue_cluster("pbs", np=1, queue="q", account="a", walltime="01:00:00",
                           memory="2GB")
    try:
        text = pbs.job_script()
    finally:
        pbs.close()
    assert "#PBS -l select=1:ncpus=1:mem=2GB" in text and "#PBS -q q" in text
    lsf = jobqueue_cluster("lsf", np=4, account="proj", walltime="01:00", memory="2GB")
    try:
        text = lsf.job_script()
    finally:
        lsf.close()
    assert "#BSUB -n 4" in text and '#BSUB -P "proj"' in text


def test_cli_prints_the_job_script_and_missing_jobqueue_is_a_clear_error(cli, monkeypatch):
    code, out, err = cli("sweep", "box", "--grid", "contact.mu=0.1,0.5", "--cluster",
                         "slurm", "--queue", "short", "--walltime", "00:30:00", "--np", "2",
                         "--job-script")
    assert code == 0, err
    assert out.startswith("#!/usr/bin/env bash") and "#SBATCH --cpus-per-task=2" in out
    assert "distributed.cli.dask_worker" in out
    monkeypatch.setitem(sys.modules, "dask_jobqueue", None)   # as if it were not installed
    with pytest.raises(SweepError, match=r"pip install 'lammpsgran\[cluster\]'"):
        jobqueue_cluster("slurm")
    code, out, err = cli("sweep", "box", "--cluster", "pbs", "--set", "run.steps=10",
                         "--out", "unused", "--job-script")
    assert code == 2 and "needs dask-jobqueue" in err


def test_jobqueue_local_stand_in_runs_a_sweep(tmp_path):
    # dask-jobqueue's LocalCluster: the same job machinery (job script, worker command,
    # scaling), with the "jobs" started as local processes instead of being submitted
    rows = sweep("box", {"contact.mu": [0.1, 0.3]}, tmp_path / "jq", set=SMALL,
                 cluster="local", cluster_options={"jobs": 2, "memory": "1GB"})
    assert list(rows["status"]) == ["ok", "ok"]


# ------------------------------------------------------------------------------ report
def test_report_averages_replicas_and_draws_only_observables(tmp_path, client, cli):
    import math
    from lammpsgran.analysis.summary import OBSERVABLES
    from lammpsgran.sweep import read_means
    out = tmp_path / "rep"
    sweep("box", {"contact.mu": [0.1, 0.5]}, out, set=SMALL, seeds=2, client=client)
    rows, means = read_table(out), read_means(out)
    # results-mean.csv: one row per mu, the seeds averaged away
    assert [m["contact.mu"] for m in means] == [0.1, 0.5]
    assert all("particles.seed" not in m and m["n_runs"] == m["n_ok"] == 2 for m in means)
    for m in means:
        a, b = (r for r in rows if r["contact.mu"] == m["contact.mu"])
        assert m["pressure"] == pytest.approx((a["pressure"] + b["pressure"]) / 2)
        assert m["pressure_sem"] == pytest.approx(abs(a["pressure"] - b["pressure"]) / 2)
        assert m["pressure_err"] == pytest.approx(
            math.hypot(a["pressure_err"], b["pressure_err"]) / 2)
        walls = [r["wall_time"] / (r["steps_done"] * r["dt"]) for r in (a, b)]
        assert m["wall_per_sim_s"] == pytest.approx(sum(walls) / 2)
    with open(out / "results-mean.csv", newline="") as f:
        header = next(csv.reader(f))
    assert header[:3] == ["contact.mu", "n_runs", "n_ok"]
    assert header.index("pressure") < header.index("wall_time")   # observables first
    code, stdout, err = cli("analyze", out / rows[0]["run"])   # the same table's units
    assert code == 0, err
    line = next(ln for ln in stdout.splitlines() if ln.strip().startswith("pressure "))
    assert " N/m " in line and line.rstrip().endswith(OBSERVABLES["pressure"][1])
    code, stdout, err = cli("report", out)
    assert code == 0, err
    page = (out / "report.html").read_text()
    figs = sorted(p.name for p in (out / "figures").glob("sweep-*.png"))
    drawn = {n[len("sweep-"):-len(".png")] for n in figs if not n.endswith("-replicas.png")}
    # observables that vary over the sweep, plus the one cost figure; no bookkeeping
    assert drawn - {"wall_per_sim_s"} <= set(OBSERVABLES) and "wall_per_sim_s" in drawn
    assert not drawn & {"n_frames", "t_start", "t_end", "wall_time", "steps_done",
                        "packing_fraction"}      # the box's packing fraction is a constant
    assert all(f"sweep-{n}-replicas.png" in figs for n in drawn)
    assert "standard error of the mean across replicas" in page
    assert "show each replica faintly" in page and "blocks ± " in page
    assert "<code>n_frames</code>" in page and "<code>packing_fraction</code>" in page
    assert "constant over the sweep" in page and "pressure [N/m]" in page
    for r in rows:
        assert f'href="{r["run"]}/report.html"' in page
        assert (out / r["run"] / "report.html").is_file()


@pytest.mark.parametrize("kw, message", [
    ({"np": 0}, "--np = 0: must be a whole number >= 1 (MPI ranks per run)"),
    ({"seeds": True}, "--seeds = True: must be a whole number >= 1 (runs per point)"),
    ({"engine": "gpu"}, "--engine = 'gpu': must be one of 'lammps', 'numpy'"),
    ({"zip": "yes"}, "--zip = 'yes': must be true or false")])
def test_the_sweeps_options_are_checked_by_their_declared_converters(kw, message):
    with pytest.raises(SweepError) as exc:
        define("box", {"contact.mu": [0.1]}, **kw)
    assert str(exc.value) == message


def test_a_stopped_sweep_gives_dasks_loggers_their_levels_back():
    import logging
    from lammpsgran.sweep.run import _quiet_teardown
    log = logging.getLogger("distributed.batched")
    log.setLevel(logging.INFO)
    restore = _quiet_teardown()
    assert not log.isEnabledFor(logging.CRITICAL)      # quiet while the driver tears down
    restore()
    assert log.level == logging.INFO and log.isEnabledFor(logging.INFO)
