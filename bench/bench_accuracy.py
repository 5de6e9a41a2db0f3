"""Issue 10's accuracy table, re-measured: a head-on pair with the couette scene's contact
constants, restitution and contact time read from the run directories of real runs, against
the exact values of the law each engine runs, for the worst onset phase.

    .venv/bin/python bench/bench_accuracy.py [--phases 16] [--accuracy 0.01]

The pair: ciamarra, kn = 3200 N/m, gamma_n = 1e4 1/s, gamma_t = 8000 1/s, mu = 0.28, two
7.4 mm disks (density 1200, thickness 3 mm) approaching at 0.1 m/s each, 0.1 mm apart.
Both engines run the exact loading-only law (LAMMPS as lammpsgran's ``gran/ciamarra`` plugin,
or, where it cannot be built, the ``gran/hooke`` mapping, whose restitution for this pair is
the exact law's, e = 0.4313, and whose contact time is its own).

**The onset phase** is swept by shifting the initial gap through ``--phases`` equal fractions
of one step's approach, ``v dt k / phases`` (the issue's 0.7 um steps were a fifth of
``v dt``): the contact then starts at every phase of a step.  ``e`` and ``t_c`` come from the
first and last frames (both in free flight, :func:`lammpsgran.timestep.evidence.tradeoff.
collision_observables`); the row's error is the worst phase's.

Rows: each engine (and NumPy integrator) at ``dt = "auto"`` for the given ``run.accuracy``
(the contract: every such row within it), and at the issue's fixed dts for reference.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import lammpsgran  # noqa: E402
from lammpsgran.plan import make_plan  # noqa: E402
from lammpsgran.scene.model import load_scene  # noqa: E402
from lammpsgran.timestep.evidence.tradeoff import collision_observables  # noqa: E402

D = 7.4e-3
GAP = 1e-4
SPEED = 0.1


def scene(gap, dt, integrator, accuracy):
    return {"name": "pair", "domain": {"shape": "open", "width": 0.06, "height": 0.03},
            "particles": {"diameters": [D], "density": 1200.0, "thickness": 0.003, "list": [
                {"x": 0.02, "y": 0.015, "vx": SPEED},
                {"x": 0.02 + D + gap, "y": 0.015, "vx": -SPEED}]},
            "contact": {"model": "ciamarra", "kn": 3200.0, "gamma_n": 1e4, "gamma_t": 8000.0,
                        "mu": 0.28},
            "run": {"dt": dt, "duration": GAP / (2 * SPEED) + 4e-3, "dump_every": 0,
                    "integrator": integrator, "accuracy": accuracy}}


def row(engine, integrator, dt, phases, accuracy, tmp: Path) -> dict:
    from lammpsgran.engines import engine_class
    plan = make_plan(load_scene(scene(GAP, dt, integrator, accuracy)))
    dt = plan.dt
    # the law the engine integrates (LAMMPS: the plugin, or its fallback)
    law = engine_class(engine).laws_run(plan)[0]
    m_eff = 0.5 * float(plan.system.mass[0])
    e_th, tc_th = law.collision(m_eff)
    es, tcs = [], []
    for k in range(phases):
        gap = GAP + 2 * SPEED * dt * k / phases
        out = tmp / f"{engine}-{integrator}-{dt:g}-{k}"
        m = lammpsgran.run(scene(gap, dt, integrator, accuracy), out, engine=engine,
                           progress=False)
        assert m.status == "ok", m.message
        e, tc = collision_observables(out)
        es.append(e)
        tcs.append(tc)
    es, tcs = np.array(es), np.array(tcs)
    de, dtc = es / e_th - 1, tcs / tc_th - 1
    style = (plan.notes.get("lammps_plugin") or {}).get("available")
    return {"engine": engine, "integrator": integrator, "dt": dt,
            "law": "gran/ciamarra" if style else "mapped gran/hooke",
            "auto": plan.notes.get("dt_auto"), "e_th": e_th, "tc_th": tc_th,
            "e": (es.min(), es.max()), "de": (de.min(), de.max()),
            "dtc": (dtc.min(), dtc.max()),
            "worst": float(max(np.abs(de).max(), np.abs(dtc).max()))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--phases", type=int, default=16)
    ap.add_argument("--accuracy", type=float, default=0.01)
    ap.add_argument("--fixed", action="store_true", help="also the issue's fixed-dt rows")
    args = ap.parse_args()
    cases = [("lammps", "velocity-verlet", "auto"), ("numpy", "velocity-verlet", "auto"),
             ("numpy", "predictor-corrector", "auto"), ("numpy", "leapfrog", "auto")]
    if args.fixed:
        cases += [("lammps", "velocity-verlet", 3.3e-5), ("lammps", "velocity-verlet", 1e-5),
                  ("lammps", "velocity-verlet", 1e-6), ("numpy", "velocity-verlet", 3.3e-5),
                  ("numpy", "velocity-verlet", 1e-5), ("numpy", "velocity-verlet", 1e-7),
                  ("numpy", "predictor-corrector", 3.3e-5),
                  ("numpy", "predictor-corrector", 1e-5), ("numpy", "midpoint", 1e-6)]
    rows = []
    with tempfile.TemporaryDirectory() as t:
        for engine, integ, dt in cases:
            rows.append((dt, row(engine, integ, dt, args.phases, args.accuracy, Path(t))))
            r = rows[-1][1]
            print(f"  {engine:6s} {integ:20s} dt {r['dt']:.3g}: worst {100 * r['worst']:.2f}%",
                  file=sys.stderr, flush=True)
    print(f"head-on pair, couette constants (ciamarra), {args.phases} onset phases (initial "
          f"gap + v dt k/{args.phases}), run.accuracy = {args.accuracy:g}")
    print(f"exact: e = {rows[0][1]['e_th']:.4f}, t_c = {rows[0][1]['tc_th']:.4g} s (of the law "
          "each engine runs)")
    print(f"{'engine (law)':28s} {'integrator':20s} {'dt':>12s} {'e (min..max)':>16s} "
          f"{'e error':>17s} {'t_c error':>17s} {'worst':>7s} {'predicted':>9s}  ok")
    for dt_in, r in rows:
        eng = f"LAMMPS ({r['law']})" if r["engine"] == "lammps" else "NumPy (exact ciamarra)"
        label = f"auto = {r['dt']:.3g}" if dt_in == "auto" else f"{r['dt']:.3g}"
        pred = r["auto"]["error_at_dt"] if r["auto"] else math.nan
        ok = "yes" if r["worst"] <= args.accuracy else ("no" if dt_in == "auto" else "-")
        print(f"{eng:28s} {r['integrator']:20s} {label:>12s} {r['e'][0]:.4f}..{r['e'][1]:.4f} "
              f"{100 * r['de'][0]:+7.2f}..{100 * r['de'][1]:+6.2f}% "
              f"{100 * r['dtc'][0]:+7.2f}..{100 * r['dtc'][1]:+6.2f}% "
              f"{100 * r['worst']:6.2f}% {100 * pred:8.2f}%  {ok}")
    print("ok: an auto row must be within run.accuracy at its worst phase (fixed rows: '-')")


if __name__ == "__main__":
    main()
