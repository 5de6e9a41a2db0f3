"""Flow-level dt convergence of a short Couette run (real LAMMPS, 1 rank): does the timestep
that meets ``run.accuracy`` for one collision keep what a sheared dense flow measures?

    .venv/bin/python bench/bench_flow_dt.py [--duration 1.0] [--seeds 3,4,5]
        [--dts 3.3e-5,1.6e-5,8e-6,4e-6,2e-6,1e-6] [--out reference/figures]

For each dt and packing (seed), the built-in ``couette`` scene runs ``--duration`` seconds;
over the second half it records

* the mean kinetic energy of the free disks (``thermo.csv``, translational + rotational),
* a virial pressure from ``contacts.dump``, ``P = sum_contacts fn * dist / (2 A)`` with ``A``
  the annulus area (wall contacts included; the tangential force is normal to the centre
  line and does no virial work),
* the azimuthal velocity profile ``v_theta / (Omega R_in)`` in 12 radial bins.

Each is compared with the same packing at the smallest dt (the flow is chaotic, so only
averages compare; the spread between packings at one dt is the scatter a difference must
exceed to mean anything).  Writes ``flow-dt-convergence.png`` and ``.json`` into ``--out``
and prints a table of relative deviations.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.analysis import AzimuthalProfile  # noqa: E402
from lammpsgran.engines.orchestrator import prepare, run_plan  # noqa: E402
from lammpsgran.rundir.format import read_thermo  # noqa: E402
from lammpsgran.rundir.reader import Run  # noqa: E402


def observe(rundir: Path, area: float) -> dict:
    run = Run(rundir)
    th = read_thermo(rundir)
    half = len(th["step"]) // 2
    ke = float(np.mean((th["ke_trans"] + th["ke_rot"])[half:]))
    contacts = list(run.contacts())
    press = [float(np.sum(c.fn * c.dist)) / (2 * area) for c in contacts[len(contacts) // 2:]]
    prof = AzimuthalProfile().compute(run)
    return {"ke": ke, "pressure": float(np.mean(press)),
            "profile": [float(x) for x in prof.normalised], "r": [float(x) for x in prof.distance]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--seeds", default="3,4,5")
    ap.add_argument("--dts", default="3.3e-5,1.6e-5,8e-6,4e-6,2e-6,1e-6")
    ap.add_argument("--out", default="reference/figures")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    dts = sorted((float(x) for x in args.dts.split(",")), reverse=True)
    res: dict = {}
    auto = None
    with tempfile.TemporaryDirectory() as t:
        for seed in seeds:
            for dt in dts:
                over = [f"run.duration={args.duration}", f"particles.seed={seed}",
                        f"run.dt={dt!r}", "run.dump_every=" + str(max(1, round(
                            args.duration / dt / 200)))]
                plan, out, deck = prepare("couette", Path(t) / f"{seed}-{dt:g}", over)
                if auto is None:
                    auto = prepare("couette", Path(t) / "auto", [])[0].dt
                t0 = time.perf_counter()
                m = run_plan(plan, out, deck, progress=False)
                assert m["status"] == "ok", m["message"]
                dom = plan.scene.domain
                area = math.pi * (dom.outer_radius**2 - dom.inner_radius**2)
                res[(seed, dt)] = observe(out, area)
                print(f"seed {seed} dt {dt:.3g}: KE {res[(seed, dt)]['ke']:.4g} J, "
                      f"P {res[(seed, dt)]['pressure']:.4g} N/m ({time.perf_counter() - t0:.0f} s)",
                      flush=True)
    ref = dts[-1]
    rows = []
    print(f"\ncouette, {args.duration} s, LAMMPS 1 rank, packings {seeds}; deviations from "
          f"dt = {ref:g} s of the same packing (mean ± spread over packings); auto dt = "
          f"{auto:.3g} s")
    print(f"{'dt [s]':>9s} {'KE':>16s} {'pressure':>16s} {'profile (max bin)':>18s}")
    for dt in dts:
        dke = np.array([res[(s, dt)]["ke"] / res[(s, ref)]["ke"] - 1 for s in seeds])
        dp = np.array([res[(s, dt)]["pressure"] / res[(s, ref)]["pressure"] - 1 for s in seeds])
        dprof = np.array([np.max(np.abs(np.array(res[(s, dt)]["profile"]) -
                                        np.array(res[(s, ref)]["profile"])))
                          for s in seeds])
        rows.append({"dt": dt, "ke": dke.tolist(), "pressure": dp.tolist(),
                     "profile": dprof.tolist()})
        print(f"{dt:9.3g} {100 * dke.mean():+7.2f}% ± {100 * dke.std():4.2f} "
              f"{100 * dp.mean():+7.2f}% ± {100 * dp.std():4.2f} {dprof.mean():10.4f} ± "
              f"{dprof.std():.4f}")
    between = {k: float(np.std([res[(s, ref)][k] for s in seeds]) /
                        np.mean([res[(s, ref)][k] for s in seeds])) for k in ("ke", "pressure")}
    print(f"packing-to-packing scatter at dt = {ref:g}: KE {100 * between['ke']:.1f}%, "
          f"P {100 * between['pressure']:.1f}%")
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "flow-dt-convergence.json").write_text(json.dumps(
        {"duration": args.duration, "seeds": seeds, "dts": dts, "auto_dt": auto, "rows": rows,
         "scatter_between_packings": between,
         "runs": {f"{s}:{dt!r}": v for (s, dt), v in res.items()}}, indent=1))
    chart(res, seeds, dts, auto, outdir / "flow-dt-convergence.png", args.duration)
    print(f"wrote {outdir / 'flow-dt-convergence.png'}")


def chart(res, seeds, dts, auto, path: Path, duration: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ref = dts[-1]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, key, label in ((axes[0], "ke", "mean kinetic energy"),
                           (axes[1], "pressure", "virial pressure")):
        for s in seeds:
            ax.semilogx(dts, [100 * (res[(s, dt)][key] / res[(s, ref)][key] - 1) for dt in dts],
                        "o-", ms=4, label=f"packing {s}")
        ax.axhspan(-1, 1, color="0.85", zorder=0, label="within 1%")
        ax.axvline(auto, color="k", ls=":", lw=1, label=f"auto dt {auto:.2g} s")
        ax.set_xlabel("dt [s]")
        ax.set_ylabel(f"{label}: deviation from dt = {ref:g} s [%]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    ax = axes[2]
    s0 = seeds[0]
    cmap = plt.get_cmap("viridis")
    for k, dt in enumerate(dts):
        r = np.array(res[(s0, dt)]["r"])
        ax.plot(r, res[(s0, dt)]["profile"], "o-", ms=3, color=cmap(k / max(1, len(dts) - 1)),
                label=f"dt = {dt:.2g} s")
    ax.set_xlabel("distance from the wheel [m]")
    ax.set_ylabel("v_theta / (Omega R_in)")
    ax.set_title(f"velocity profile, packing {s0}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(f"couette, {duration:g} s, second half averaged: flow observables against dt "
                 "(LAMMPS)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
