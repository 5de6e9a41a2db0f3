"""What `dt = "auto"` gains over the fixed conservative t_c/50 on `couette`, and the accuracy
it keeps, measured side by side in one run.

    .venv/bin/python bench/bench_auto_dt.py [--duration 1.0] [--scene couette]

Both runs are real LAMMPS, same scene, same initial state; they differ in dt only.  The flow
is chaotic, so trajectories cannot be compared disk by disk; what is compared is what a
Couette experiment measures:

* the stated error measure of `run.accuracy` (worst-onset-phase relative error of the
  stiffest pair's restitution and contact time, from lammpsgran.timestep) at each dt;
* the azimuthal velocity profile v_theta / (Omega R_in), averaged over the second half;
* the mean kinetic energy and contact count over the second half.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.analysis.profiles import second_half  # noqa: E402
from lammpsgran.analysis import AzimuthalProfile, EnergySeries  # noqa: E402
from lammpsgran.engines.orchestrator import prepare, run_plan  # noqa: E402
from lammpsgran.plan import conservative_dt, smallest_m_eff  # noqa: E402
from lammpsgran.rundir.reader import Run  # noqa: E402
from lammpsgran.timestep import collision_error, peak_error  # noqa: E402


def loop_time(d: Path) -> float:
    return float(re.search(r"Loop time of ([\d.eE+-]+)", (d / "log.lammps").read_text()).group(1))


def observe(run_dir: Path) -> dict:
    r = Run(run_dir)
    e = EnergySeries(r).run().results
    half = len(e.time) // 2
    prof = AzimuthalProfile(r).run(**second_half(r)).results.normalised
    frames = list(r.contacts())
    return {"ke": float(np.mean(e.kinetic[half:])), "v_wheel": float(prof[0]),
            "v_3": float(prof[3]),
            "contacts": float(np.mean([len(c.id1) for c in frames[len(frames) // 2:]]))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default="couette")
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--accuracy", type=float, default=None, help="run.accuracy for auto "
                    "(default: the scene's)")
    ap.add_argument("--seeds", default="3,4,5", help="packings to average over (the flow is "
                    "chaotic: one realisation says little)")
    args = ap.parse_args()
    seeds = [int(x) for x in args.seeds.split(",")]
    obs = {"auto": [], "fixed": []}
    loops = {"auto": 0.0, "fixed": 0.0}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        for seed in seeds:
            over = [f"run.duration={args.duration}", "run.dump_every=0", f"particles.seed={seed}"]
            if args.accuracy:
                over.append(f"run.accuracy={args.accuracy}")
            plan_a, out_a, deck_a = prepare(args.scene, tmp / f"auto-{seed}", over)
            dt_c, rule_c = conservative_dt(plan_a.law, plan_a.system)
            plan_c, out_c, deck_c = prepare(args.scene, tmp / f"fixed-{seed}",
                                            over + [f"run.dt={dt_c!r}"])
            for key, plan, out, deck in (("auto", plan_a, out_a, deck_a),
                                         ("fixed", plan_c, out_c, deck_c)):
                m = run_plan(plan, out, deck, progress=False)
                assert m["status"] == "ok", m["message"]
                loops[key] += loop_time(out)
                obs[key].append(observe(out))
    m_eff = smallest_m_eff(plan_a.system)
    acc = plan_a.scene.run.accuracy
    ea, ec = (collision_error(plan_a.law, m_eff, 1.0, dt) for dt in (plan_a.dt, dt_c))
    pa, pc = (peak_error(plan_a.law, m_eff, dt) for dt in (plan_a.dt, dt_c))
    print(f"scene {args.scene}: {plan_a.system.n} atoms, {args.duration} s simulated, LAMMPS, "
          f"1 rank, packings (seeds) {seeds}")
    print(f"{'':30s} {'auto':>16s} {'t_c/50':>16s}")
    print(f"{'dt [s]':30s} {plan_a.dt:16.4g} {dt_c:16.4g}")
    print(f"{'steps per run':30s} {plan_a.steps:16d} {plan_c.steps:16d}")
    print(f"{'loop time, all runs [s]':30s} {loops['auto']:16.3f} {loops['fixed']:16.3f}")
    print(f"{'worst-phase e / t_c error':30s} {ea:16.4f} {ec:16.4f}   (run.accuracy = {acc})")
    print(f"{'peak contact force error':30s} {pa:16.4f} {pc:16.4f}")
    for key, label in (("ke", "mean KE, 2nd half [J]"), ("v_wheel", "v/(Omega R), 1st bin"),
                       ("v_3", "v/(Omega R), 4th bin"), ("contacts", "contacts, 2nd half")):
        a = np.array([o[key] for o in obs["auto"]])
        c = np.array([o[key] for o in obs["fixed"]])
        print(f"{label:30s} {a.mean():9.4g} ± {a.std(ddof=1):<6.2g} {c.mean():9.4g} ± "
              f"{c.std(ddof=1):<6.2g}")
    print(f"speed gained by auto: {loops['fixed'] / loops['auto']:.2f}x (LAMMPS loop time); "
          f"dt ratio {plan_a.dt / dt_c:.2f}")
    print("(± is the scatter between packings: differences inside it are chaos, not dt)")
    print(f"auto rule: {plan_a.notes['dt_rule']}")
    print(f"fixed rule: {rule_c}")


if __name__ == "__main__":
    main()
