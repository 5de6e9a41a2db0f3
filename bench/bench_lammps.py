"""LAMMPS cost per atom-step for the built-in `box` and `couette` scenes, and the wrapper's
overhead against the plain `lmp` binary running the very same deck.

    .venv/bin/python bench/bench_lammps.py [--steps N] [--repeat K]

All numbers come from one run of this script, side by side:
* ns per atom-step from LAMMPS's own "Loop time" (log.lammps), in-process (1 rank, the
  lammpsgran wrapper with its progress callback), plain `lmp` (1 rank) and `mpiexec -n 2 lmp`;
* the wrapper's overhead: in-process loop time / plain lmp loop time, and the end-to-end wall
  time of `lammpsgran.run` (deck rendering, packing, LAMMPS start) / the plain `lmp` process.
Best of K repeats (default 3) to damp noise from the other core.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.engines.orchestrator import prepare, run_plan  # noqa: E402
from lammpsgran.engines.lammps.runner import run_subprocess  # noqa: E402

LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def loop_ns(rundir: Path) -> float:
    m = LOOP.search((rundir / "log.lammps").read_text())
    t, _, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    return 1e9 * t / (steps * atoms)


def bench(scene: str, steps: int, repeat: int, tmp: Path) -> dict:
    over = [f"run.steps={steps}", f"run.dump_every={max(1, steps // 10)}"]
    best = {}
    for k in range(repeat):
        d_in = tmp / f"{scene}-inproc-{k}"
        t0 = time.perf_counter()
        plan, out, deck = prepare(scene, d_in, over)
        m = run_plan(plan, out, deck, progress=False)
        wall_in = time.perf_counter() - t0
        assert m["status"] == "ok", m["message"]
        rows = {"inproc": (loop_ns(d_in), wall_in)}
        for label, nprocs in (("lmp-1", 0), ("mpi-2", 2)):
            d = tmp / f"{scene}-{label}-{k}"
            d.mkdir()
            (d / "in.lammps").write_text(deck)
            t0 = time.perf_counter()
            run_subprocess(d / "in.lammps", d, steps, nprocs=nprocs)
            rows[label] = (loop_ns(d), time.perf_counter() - t0)
        for key, (ns, wall) in rows.items():
            if key not in best or ns < best[key][0]:
                best[key] = (ns, wall)
    best["atoms"] = plan.system.n
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        print(f"steps per run: {args.steps}; best of {args.repeat}; ns per atom-step from "
              "LAMMPS's loop time")
        print(f"{'scene':8s} {'atoms':>6s} {'in-proc':>9s} {'lmp 1':>9s} {'mpi 2':>9s} "
              f"{'2r speedup':>10s} {'loop ovh':>9s} {'wall ovh':>9s}")
        for scene in ("box", "couette"):
            b = bench(scene, args.steps, args.repeat, Path(tmp))
            ns_in, w_in = b["inproc"]
            ns_1, w_1 = b["lmp-1"]
            ns_2, _ = b["mpi-2"]
            print(f"{scene:8s} {b['atoms']:6d} {ns_in:9.1f} {ns_1:9.1f} {ns_2:9.1f} "
                  f"{ns_1 / ns_2:10.2f} {ns_in / ns_1:9.3f} {w_in / w_1:9.3f}")
        print("loop ovh = in-process / plain lmp loop time (the progress callback's cost);\n"
              "wall ovh = whole lammpsgran.run (validation, packing, deck, LAMMPS start, run) /\n"
              "           whole plain `lmp -in in.lammps` process on the rendered deck.")


if __name__ == "__main__":
    main()
