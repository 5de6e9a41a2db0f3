"""What each modelling choice costs, measured side by side on the same scene in one run.

    .venv/bin/python bench/bench_choices.py [--steps N] [--write]

The scene is the built-in `box` enlarged to 0.4 m (about 2,000 disks settling under gravity).
Each pair differs in one choice only; ns per free-disk-step from LAMMPS's loop time, best of 3:

* tangential history: gran/hooke/history vs gran/hooke (mu = 0.28: different physics; and
  mu = 0, where both are the same physics and the deck generator picks gran/hooke);
* rotation: nve/sphere disc vs nve with mu = 0 (no torque: the same physics; the generator
  picks nve);
* walls: ghost disks vs two `fix wall/gran` planes (different physics: measured, not chosen);
* MPI ranks: 1 vs 2 at this size and at 4x the disks (`--np auto` uses the crossover).

`--write` stores the figures in lammpsgran/data/costs.json, which reports quote beside the
choices a deck made.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.engines.lammps.deck import render  # noqa: E402
from lammpsgran.engines.lammps.runner import run_inprocess, run_subprocess  # noqa: E402
from lammpsgran.plan import make_plan  # noqa: E402
from lammpsgran.scene.model import load_scene  # noqa: E402

LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
COSTS = Path(__file__).resolve().parent.parent / "lammpsgran" / "data" / "costs.json"


def ns_per_disk_step(deck: str, tmp: Path, tag: str, nprocs: int, repeat: int,
                     n_free: int) -> float:
    """Loop time per step per *free* disk [ns] (flat walls have no wall atoms, so per free
    disk is the fair unit), best of ``repeat``."""
    best = float("inf")
    for k in range(repeat):
        d = tmp / f"{tag}-{k}"
        d.mkdir()
        (d / "in.lammps").write_text(deck)
        run_subprocess(d / "in.lammps", d, 0, nprocs=nprocs)
        m = LOOP.search((d / "log.lammps").read_text())
        best = min(best, 1e9 * float(m.group(1)) / (int(m.group(3)) * n_free))
    return best


def mpi_start_overhead(tmp: Path, repeat: int) -> float:
    """Wall time [s] ``mpiexec -n 2 lmp`` costs beyond the in-process run of the same short
    deck (10 steps of the 0.4 m box: process and MPI start, the deck read twice over), best
    of ``repeat`` each, interleaved.  ``--np auto`` weighs the loop time 2 ranks would save
    against it (lammpsgran.engines.orchestrator.auto_ranks)."""
    deck = render(scene(0.4, 10), inline_atoms=True)
    best_in = best_mpi = float("inf")
    for k in range(repeat):
        a, b = tmp / f"start-in-{k}", tmp / f"start-mpi-{k}"
        for d in (a, b):
            d.mkdir()
            (d / "in.lammps").write_text(deck)
        t0 = time.perf_counter()
        run_inprocess(deck, a, 10)
        best_in = min(best_in, time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_subprocess(b / "in.lammps", b, 10, nprocs=2)
        best_mpi = min(best_mpi, time.perf_counter() - t0)
    return max(0.0, best_mpi - best_in)


def scene(width: float, steps: int, *over: str):
    return make_plan(load_scene("box", [f"domain.width={width}", f"domain.height={width}",
                                        "particles.packing_fraction=0.6", f"run.steps={steps}",
                                        f"run.dump_every={steps}", *over]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="store results in lammpsgran/data")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)

        def measure(label, deck, nprocs=0, plan=None):
            plan = plan or base
            ns = ns_per_disk_step(deck, tmp, re.sub(r"\W", "_", label), nprocs, args.repeat,
                                  int(plan.system.free.sum()))
            rows.append((label, ns))
            print(f"  {label:62s} {ns:8.1f} ns/disk-step", flush=True)
            return ns

        base = scene(0.4, args.steps)
        n = base.system.n
        print(f"box 0.4 m: {n} atoms ({int(base.system.free.sum())} free), {args.steps} steps, "
              f"best of {args.repeat}")
        cs = measure("cundall-strack (history, rotation, ghost walls, 1 rank)", render(base, inline_atoms=True))
        hk = measure("hooke, mu = 0.28 (no history)",
                     render(scene(0.4, args.steps, "contact.model='hooke'"), inline_atoms=True))
        mu0 = scene(0.4, args.steps, "contact.mu=0")     # deck picks gran/hooke + nve
        cheap = render(mu0, inline_atoms=True)
        hist_mu0 = re.sub(r"pair_style      gran/hooke (\S+) NULL (\S+) (\S+) 0.0 1",
                          lambda m: f"pair_style      gran/hooke/history {m.group(1)} "
                          f"{mu0.law.kt!r} {m.group(2)} {m.group(3)} 0.0 1", cheap)
        rot_mu0 = cheap.replace("fix             integrate free nve\n",
                                "fix             integrate free nve/sphere disc\n")
        c_cheap = measure("mu = 0: gran/hooke + nve (the generator's pick)", cheap)
        c_hist = measure("mu = 0: gran/hooke/history + nve (history kept)", hist_mu0)
        c_rot = measure("mu = 0: gran/hooke + nve/sphere disc (rotation kept)", rot_mu0)
        c_flat = measure("cundall-strack, flat fix wall/gran walls instead of ghost disks",
                         render(base, flat_walls=True))
        speedups = []
        for width in (0.15, 0.25, 0.4, 0.8):
            p = scene(width, args.steps) if width != 0.4 else base
            one = measure(f"cundall-strack, {width} m box ({p.system.n} atoms), 1 rank",
                          render(p, inline_atoms=True), plan=p)
            two = measure(f"cundall-strack, {width} m box ({p.system.n} atoms), 2 ranks",
                          render(p, inline_atoms=True), nprocs=2, plan=p)
            speedups.append((p.system.n, one / two))
    print("\nratios (cost of the choice):")
    ratios = {
        "history": c_hist / c_cheap, "history_mu028": cs / hk, "rotation": c_rot / c_cheap,
        "ghost_vs_flat_walls": cs / c_flat,
        **{f"two_ranks_{a}_atoms": sp for a, sp in speedups},
    }
    for k, v in ratios.items():
        print(f"  {k:26s} {v:6.3f}")
    # crossover for --np auto: where the 2-rank speed-up passes 1 (log-interpolated in atoms)
    import math
    crossover = None
    for (a0, s0), (a1, s1) in zip(speedups, speedups[1:]):
        if s0 < 1 <= s1:
            f = -math.log(s0) / (math.log(s1) - math.log(s0))
            crossover = int(math.exp(math.log(a0) + f * (math.log(a1) - math.log(a0))))
            break
    if crossover is None:
        crossover = speedups[0][0] if speedups[0][1] >= 1 else 2 * speedups[-1][0]
    print(f"  2 ranks pay off above about {crossover} atoms")
    with tempfile.TemporaryDirectory() as t:
        overhead = mpi_start_overhead(Path(t), args.repeat)
    print(f"  mpiexec -n 2 start overhead {overhead:.3f} s (beyond the in-process run)")
    if args.write:
        COSTS.parent.mkdir(parents=True, exist_ok=True)
        COSTS.write_text(json.dumps({
            "provenance": {"command": "python bench/bench_choices.py --write",
                           "date": time.strftime("%Y-%m-%d"), "machine": platform.machine(),
                           "cores": 2, "steps": args.steps, "atoms": n},
            "ns_per_disk_step": dict(rows), "ratios": ratios, "np_auto_crossover_atoms": crossover,
            "mpi_start_overhead_s": overhead,
        }, indent=2) + "\n")
        print(f"wrote {COSTS}")


if __name__ == "__main__":
    main()
