"""Kill a Couette run half-way with SIGKILL, resume it, compare with the uninterrupted run.

    python bench/bench_resume.py [--scene couette] [--engines lammps,numpy,mpi] [--duration 0.5]

For each engine: ``lammpsgran run SCENE`` uninterrupted, then the same run killed with
SIGKILL once ``traj.dump`` passes half its frames, then ``lammpsgran resume``.  Prints
whether the three dumps are byte-identical, the largest difference of the final positions
[m and disk diameters] over all frames, and the wall times.  "mpi" is LAMMPS on 2 ranks
(plain lmp under mpiexec: the resume restores the checkpoint's forces through half-step
velocities, see lammpsgran/engines/lammps/checkpoint.py).
"""

from __future__ import annotations

import argparse
import filecmp
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lammpsgran.rundir.format import frame_steps, iter_frames  # noqa: E402
from lammpsgran.rundir.lifecycle import read_manifest  # noqa: E402

ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "lammpsgran.cli", *map(str, args)],
                            env=ENV, stdout=subprocess.DEVNULL, **kw)


def measure(scene: str, engine: str, work: Path, duration: float) -> dict:
    flags = ["--engine", "lammps", "--np", "2"] if engine == "mpi" else ["--engine", engine]
    flags += ["--set", f"run.duration={duration}"]
    full, cut = work / f"{engine}-full", work / f"{engine}-cut"
    t0 = time.perf_counter()
    assert cli("run", scene, *flags, "--out", full, "--quiet").wait() == 0
    t_full = time.perf_counter() - t0
    m = read_manifest(full)
    frames = len(frame_steps(full))
    p = cli("run", scene, *flags, "--out", cut, "--quiet")
    while len(frame_steps(cut)) < frames // 2:
        time.sleep(0.01)
    p.send_signal(signal.SIGKILL)
    p.wait()
    killed = read_manifest(cut)
    t0 = time.perf_counter()
    assert cli("resume", cut, "--quiet").wait() == 0
    t_resume = time.perf_counter() - t0
    resumed = read_manifest(cut)
    same = all(filecmp.cmp(full / n, cut / n, shallow=False)
               for n in ("traj.dump", "contacts.dump", "thermo.csv"))
    a, b = list(iter_frames(full)), list(iter_frames(cut))
    assert [f.step for f in a] == [f.step for f in b]
    dx = max(float(np.abs(x.x - y.x).max()) for x, y in zip(a, b))
    d_final = float(np.abs(a[-1].x - b[-1].x).max())
    start = resumed["segments"][-1]["from_step"]
    after = [(x.step, float(np.abs(x.x - y.x).max())) for x, y in zip(a, b) if x.step > start]
    diameter = 2 * float(np.mean(a[0].radius))
    return {"engine": engine, "steps": m["steps"], "killed_at": killed["steps_done"],
            "killed_status": killed["status"],
            "resumed_from": resumed["segments"][-1]["from_step"], "identical": same,
            "max_dx_m": dx, "final_dx_m": d_final, "final_dx_diameters": d_final / diameter,
            "first_after": after[0] if after else None,
            "t_full_s": t_full, "t_resume_s": t_resume}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="couette")
    ap.add_argument("--engines", default="lammps,numpy,mpi")
    ap.add_argument("--duration", type=float, default=0.5,
                    help="run.duration [s] (couette: 0.5 s is ~124k steps, ~20 checkpoints)")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench-resume-"))
    try:
        for engine in args.engines.split(","):
            r = measure(args.scene, engine, work, args.duration)
            print(f"{args.scene} [{r['engine']}]: {r['steps']} steps, SIGKILL at step "
                  f"{r['killed_at']} (reads as {r['killed_status']}), resumed from checkpoint "
                  f"{r['resumed_from']}: dumps byte-identical: {r['identical']}; final positions "
                  f"differ by {r['final_dx_m']:.3g} m ({r['final_dx_diameters']:.3g} diameters), "
                  f"worst frame {r['max_dx_m']:.3g} m; first frame after the resume (step "
                  f"{r['first_after'][0]}) {r['first_after'][1]:.3g} m; uninterrupted "
                  f"{r['t_full_s']:.1f} s, "
                  f"resume {r['t_resume_s']:.1f} s", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
