"""The flow rule against the collision rule on the default couette, over replicas (real
LAMMPS, 1 rank per run, on Dask workers like any sweep):

    .venv/bin/python bench/bench_flow_rule.py [--seeds 4] [--workers 2] [--out runs/bench-flow-rule]
        [--set KEY=VALUE ...]

One sweep, ``--grid run.dt_rule=collision,flow`` x ``--seeds`` packings (the same seeds for
both rules), every run analysed as ``lammpsgran analyze`` does.  Prints, per observable, the
replica mean +- standard error under each rule and their difference in units of the
combined standard error ``sqrt(se_collision^2 + se_flow^2)``; and the cost per simulated
second of each rule (loop + settling time over the run's duration, median over replicas)
with their ratio, measured side by side in this one sweep, and the median time per step
(a shared machine's load moves single runs by 2x: equal times per step mean the saving is
the dt ratio).  Resumable (re-run the same
command).  Nothing is written outside ``--out``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.analysis.summary import ANNULUS_KEYS, BASE_KEYS  # noqa: E402
from lammpsgran.timestep.evidence.converge import run_cost, run_steps  # noqa: E402
from lammpsgran.sweep import read_table, sweep  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default="couette")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/bench-flow-rule")
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    out = Path(args.out)
    sweep(args.scene, {"run.dt_rule": ["collision", "flow"]}, out, set=args.set,
          seeds=args.seeds, workers=args.workers, log=print)
    rows = [r for r in read_table(out) if r["status"] == "ok"]
    by = {rule: [r for r in rows if r["run.dt_rule"] == rule] for rule in ("collision", "flow")}
    import json
    info = {}
    for rule, rs in by.items():
        ms = [json.loads((out / r["run"] / "manifest.json").read_text()) for r in rs]
        cost = [run_cost(out / r["run"]) / m["duration"] for r, m in zip(rs, ms)]
        per_step = [run_cost(out / r["run"]) / run_steps(out / r["run"]) for r in rs]
        info[rule] = {"dt": ms[0]["dt"], "cost": statistics.median(cost), "n": len(rs),
                      "per_step": statistics.median(per_step),
                      "rule": ms[0]["notes"]["dt_rule"]}
    print(f"\n{args.scene} ({' '.join(args.set) or 'defaults'}), seeds "
          f"{sorted({r['particles.seed'] for r in rows})}, LAMMPS 1 rank per run")
    for rule, i in info.items():
        print(f"  {rule:9s} dt = {i['dt']:.4g} s, {i['n']} runs, {i['cost']:.3g} s of wall "
              f"time per simulated second, {1e3 * i['per_step']:.3g} ms per step (median)")
    print(f"  the flow rule is {info['collision']['cost'] / info['flow']['cost']:.3g}x cheaper "
          f"per simulated second (dt ratio {info['flow']['dt'] / info['collision']['dt']:.3g})")
    print(f"\n{'observable':18s} {'collision':>22s} {'flow':>22s} {'diff/combined se':>17s}")
    worst = 0.0
    for k in BASE_KEYS + ANNULUS_KEYS:
        stats = {}
        for rule, rs in by.items():
            v = [r[k] for r in rs if isinstance(r.get(k), (int, float)) and math.isfinite(r[k])]
            if len(v) < 2:
                break
            stats[rule] = (statistics.mean(v), statistics.stdev(v) / math.sqrt(len(v)))
        if len(stats) < 2:
            print(f"{k:18s} (fewer than two finite values)")
            continue
        (mc, sc), (mf, sf) = stats["collision"], stats["flow"]
        comb = math.hypot(sc, sf)
        if comb <= 1e-9 * max(abs(mc), abs(mf)):      # a closed cell's packing fraction
            print(f"{k:18s} {mc:11.5g} (constant) {mf:20.5g} (constant)")
            continue
        z = abs(mf - mc) / comb if comb > 0 else 0.0
        worst = max(worst, z)
        print(f"{k:18s} {mc:11.5g} +- {sc:<8.2g} {mf:11.5g} +- {sf:<8.2g} {z:17.2f}")
    print(f"\nlargest difference: {worst:.2f} combined standard errors")


if __name__ == "__main__":
    main()
