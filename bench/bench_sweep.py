"""Sweeps on Dask: speed-up on 2 workers, resume after a SIGKILL of the driver, and a worker
killed mid-run.

    .venv/bin/python bench/bench_sweep.py [--runs 8] [--duration 5] [--pairs 2]
                                          [--only speedup,overhead,resume,worker]

* speedup: the same RUNS runs of the box scene (seeds 1..RUNS, ``run.duration`` DURATION s)
  one after another in this process with ``lammpsgran.run``, against the whole command
  ``lammpsgran sweep box --grid particles.seed=1:RUNS:RUNS --workers 2`` (its Python start,
  LocalCluster start and shutdown included).  PAIRS interleaved pairs; each pair's ratio.
* overhead: one run in this process against the same run as a task on a 1-worker
  LocalCluster, interleaved; and the time a LocalCluster takes to start.
* resume: the sweep's driver gets SIGKILL once half the runs are finished; the same command
  then runs only the missing ones (counted from its own report and from the manifests it
  rewrote), and its table equals that of an uninterrupted sweep in every deterministic column
  (all but wall_time and ns_per_atom_step).
* worker: a worker process of a LocalCluster is killed (SIGKILL) while it runs a point; the
  scheduler reschedules the task (its story is printed), the sweep completes.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

NONDETERMINISTIC = {"wall_time", "ns_per_atom_step"}


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def sweep_cmd(out: Path, runs: int, duration: float, workers: int = 2) -> list[str]:
    return [sys.executable, "-m", "lammpsgran.cli", "sweep", "box", "--grid",
            f"particles.seed=1:{runs}:{runs}", "--set", f"run.duration={duration}",
            "--out", str(out), "--workers", str(workers), "--quiet"]


def sequential(out: Path, runs: int, duration: float) -> float:
    import lammpsgran
    t0 = time.perf_counter()
    for seed in range(1, runs + 1):
        m = lammpsgran.run("box", out / f"seed{seed}", overrides=[
            f"run.duration={duration}", f"particles.seed={seed}"], progress=False)
        assert m.status == "ok", m.message
    return time.perf_counter() - t0


def parallel(out: Path, runs: int, duration: float) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(sweep_cmd(out, runs, duration), env=_env(), capture_output=True,
                       text=True)
    wall = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    return wall


SPIN = "import time\nt = time.perf_counter()\nn = 0\nwhile n < 10_000_000: n += 1\n" \
       "print(time.perf_counter() - t)"


def capacity() -> float:
    """How many cores two CPU-bound processes get right now: 2 t(one alone) / t(two at
    once), 2.0 on an idle 2-core machine (the machine is shared with other jobs)."""
    def spin(n):
        procs = [subprocess.Popen([sys.executable, "-c", SPIN], stdout=subprocess.PIPE,
                                  text=True) for _ in range(n)]
        return max(float(p.communicate()[0]) for p in procs)
    one = spin(1)
    two = spin(2)
    return 2 * one / two


def bench_speedup(tmp: Path, runs: int, duration: float, pairs: int) -> None:
    print(f"speedup: {runs} runs of box, run.duration = {duration} s, 2 cores "
          f"(os.getloadavg before: {os.getloadavg()[0]:.2f})")
    ratios = []
    for k in range(pairs):
        cap = capacity()
        ts = sequential(tmp / f"seq{k}", runs, duration)
        tp = parallel(tmp / f"par{k}", runs, duration)
        ratios.append(ts / tp)
        per_run = [json.loads((tmp / f"seq{k}" / f"seed{s}" / "manifest.json").read_text())
                   ["wall_time"] for s in range(1, runs + 1)]
        par_run = [r["wall_time"] for r in _table(tmp / f"par{k}")]
        print(f"  pair {k}: one after another {ts:6.1f} s (runs {min(per_run):.2f}-"
              f"{max(per_run):.2f} s, sum {sum(per_run):.1f}), sweep on 2 workers {tp:6.1f} s "
              f"(runs {min(par_run):.2f}-{max(par_run):.2f} s, sum {sum(par_run):.1f}), "
              f"ratio {ts / tp:.2f}x (load {os.getloadavg()[0]:.2f}; two processes got "
              f"{cap:.2f} cores just before)")
    print(f"  ratio: {', '.join(f'{r:.2f}x' for r in ratios)} (best {max(ratios):.2f}x)")


def _manifests(out: Path) -> dict:
    return {p.parent.name: json.loads(p.read_text()) for p in out.glob("p*/manifest.json")}


def _table(out: Path) -> list[dict]:
    from lammpsgran.sweep import read_table
    return read_table(out)


def bench_resume(tmp: Path, runs: int, duration: float) -> None:
    import psutil
    out, ref = tmp / "killed", tmp / "uninterrupted"
    print(f"resume: {runs} runs, driver SIGKILLed after half of them")
    proc = subprocess.Popen(sweep_cmd(out, runs, duration), env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while sum(m["status"] == "ok" for m in _manifests(out).values()) < runs // 2:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    deadline = time.monotonic() + 10     # and one run under way, so the kill cuts it short
    while not any(m["status"] == "running" for m in _manifests(out).values()) \
            and time.monotonic() < deadline:
        time.sleep(0.02)
    children = [p.pid for p in psutil.Process(proc.pid).children(recursive=True)]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(1.0)
    alive = [p for p in children if psutil.pid_exists(p)
             and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
    before = _manifests(out)
    ok = sorted(n for n, m in before.items() if m["status"] == "ok")
    partial = sorted(n for n, m in before.items() if m["status"] != "ok")
    print(f"  at the kill: {len(ok)} ok, {len(partial)} interrupted ({', '.join(partial)}), "
          f"{runs - len(before)} not started; worker processes still alive: {len(alive)}")
    stamp = {n: (out / n / "manifest.json").stat().st_mtime_ns for n in ok}
    r = subprocess.run(sweep_cmd(out, runs, duration), env=_env(), capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if "to run" in ln)
    kept = sum(stamp[n] == (out / n / "manifest.json").stat().st_mtime_ns for n in ok)
    rerun = runs - kept
    print(f"  same command again: '{line.split(': ', 1)[1]}'; {kept} finished runs untouched, "
          f"{rerun} run")
    r = subprocess.run(sweep_cmd(ref, runs, duration), env=_env(), capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    a, b = _table(out), _table(ref)
    cols = [c for c in a[0] if c not in NONDETERMINISTIC]
    same = all([ra.get(c) for c in cols] == [rb.get(c) for c in cols] for ra, rb in zip(a, b))
    runs_equal = all((out / n / "thermo.csv").read_bytes() == (ref / n / "thermo.csv").read_bytes()
                     for n in (row["run"] for row in a))
    print(f"  table against an uninterrupted sweep: {len(a)} rows, columns {cols}: "
          f"{'equal' if same else 'DIFFERENT'}; thermo.csv of every run byte-identical: "
          f"{runs_equal}")


def bench_worker(tmp: Path, duration: float) -> None:
    from distributed import Client, LocalCluster

    from lammpsgran.sweep import SweepExecutor
    out = tmp / "worker"
    print("worker: SIGKILL of the worker process running a point")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as lc, Client(lc) as cl:
        job = SweepExecutor(cl, retries=2).submit("box", {"particles.seed": [1, 2, 3, 4]}, out,
                                                  set=[f"run.duration={duration}"])
        running = []
        while not running:
            running = [n for n, m in _manifests(out).items() if m["status"] == "running"]
            time.sleep(0.05)
        time.sleep(0.5)
        name = running[0]
        key = job.futures[name].key
        addr = next(a for a, keys in cl.processing().items() if key in keys)
        pid = cl.run(os.getpid)[addr]
        t_kill = time.time()
        os.kill(pid, signal.SIGKILL)
        t0 = time.perf_counter()
        table = job.result(timeout=600)
        story = [s for s in cl.story(key) if s[0] == "scheduler"]
        moves = " -> ".join(f"{s[3]}" for s in story)
        m = json.loads((out / name / "manifest.json").read_text())
        started = time.mktime(time.strptime(m["started"], "%Y-%m-%dT%H:%M:%S%z"))
        print(f"  killed worker pid {pid} running {name}; the sweep finished "
              f"{time.perf_counter() - t0:.1f} s later: statuses {list(table['status'])}")
        print(f"  {name}: scheduler story {moves}; its manifest started "
              f"{started - t_kill:+.0f} s from the kill (the rerun), steps {m['steps_done']} "
              f"of {m['steps']}")


def _one_run(rundir: str, seed: int, duration: float) -> float:
    import lammpsgran
    m = lammpsgran.run("box", rundir, overrides=[f"run.duration={duration}",
                                                 f"particles.seed={seed}"], progress=False)
    return m.wall_time


def bench_overhead(tmp: Path, duration: float, pairs: int) -> None:
    """What Dask adds to one run: the same run in this process and as a task on a 1-worker
    LocalCluster, interleaved (one core busy either way, so load affects both alike)."""
    from distributed import Client, LocalCluster
    print(f"overhead: one box run (run.duration = {duration} s) in-process vs a task on a "
          "1-worker LocalCluster")
    t0 = time.perf_counter()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as lc, Client(lc) as cl:
        start = time.perf_counter() - t0
        for k in range(pairs):
            a = _one_run(str(tmp / f"oh-in{k}"), 1, duration)
            t1 = time.perf_counter()
            b = cl.submit(_one_run, str(tmp / f"oh-dask{k}"), 1, duration, pure=False).result()
            task = time.perf_counter() - t1
            print(f"  pair {k}: in-process {a:.2f} s, on the worker {b:.2f} s "
                  f"(task round trip {task:.2f} s), ratio {b / a:.2f}")
    print(f"  LocalCluster start (1 worker): {start:.1f} s")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration", type=float, default=5.0, help="run.duration of the "
                    "speed-up runs [s] (resume and worker use a fifth of it)")
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--only", default="speedup,overhead,resume,worker")
    args = ap.parse_args()
    parts = args.only.split(",")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = Path(tmp)
        if "speedup" in parts:
            bench_speedup(tmp, args.runs, args.duration, args.pairs)
        if "overhead" in parts:
            bench_overhead(tmp, args.duration / 2, 3)
        if "resume" in parts:
            bench_resume(tmp, args.runs, args.duration / 5)
        if "worker" in parts:
            bench_worker(tmp, args.duration / 2)


if __name__ == "__main__":
    main()
