"""Cost of rendering a photoelastic frame of a 2,000-disk packing.

    .venv/bin/python bench/bench_photoelastic.py [RUNDIR] [--frame N] [--repeat K]

Without RUNDIR it builds a synthetic 2,000-disk packing with contact forces (a jittered
triangular lattice of bidisperse disks, ~5,600 contacts; lammpsgran.elastic.run_stress.
synthetic_packing) in a temporary run directory.  It times (a) point-load contacts (closed-form
Flamant fields; the series carries only the degree-3 remainder) at several image sizes, and
(b) Gaussian contacts of width 7 / modes at several mode counts, and prints a table of seconds
(best of --repeat) with the fitted growth exponents.  It also prints the diametral-compression
convergence table (error against modes) of reference/elastic/convergence.py.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lammpsgran.elastic.run_stress import (read_frame, solve_packing,  # noqa: E402
                                        synthetic_packing, write_rundir)
from lammpsgran.elastic.photoelastic import render  # noqa: E402


def best(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def slope(xs, ys):
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("rundir", nargs="?")
    ap.add_argument("--frame", type=int, default=-1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--pixels", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--modes", type=int, nargs="+", default=[16, 64, 256, 1024])
    ap.add_argument("--mode-pixels", type=int, default=1000)
    args = ap.parse_args(argv)

    tmp = None
    if args.rundir is None:
        tmp = tempfile.TemporaryDirectory()
        x, r, c = synthetic_packing(2000)
        run = write_rundir(Path(tmp.name) / "run", x, r, c, thickness=0.00635)
        print("synthetic packing: 2000 disks, R = 4-5 mm, t = 6.35 mm,"
              f" {c.shape[0]} contacts")
    else:
        run = Path(args.rundir)
    t_read, fr = best(lambda: read_frame(run, args.frame), 1)
    n_in = int(fr.ids.size)
    print(f"{run}: {n_in} disks, {fr.contacts['id1'].size} contacts; read {t_read:.3f} s")
    C = 3e-8   # a few fringes per loaded disk for these forces

    print("\n(a) point-load contacts")
    print(f"{'pixels':>8} {'image':>11} {'disk px':>9} {'solve s':>8} {'render s':>9} "
          f"{'total s':>8}")
    rows = []
    for px in args.pixels:
        ts, sols = best(lambda: solve_packing(fr), args.repeat)
        tr, (img, _) = best(lambda: render(fr.x, fr.radius, sols, pixels=px,
                                           thickness=fr.thickness, stress_optic=C),
                            args.repeat)
        n_disk_px = int(np.count_nonzero(img > 0))
        rows.append((px, img.size, ts, tr))
        print(f"{px:>8} {img.shape[1]:>5}x{img.shape[0]:<5} {n_disk_px:>9} {ts:>8.3f} "
              f"{tr:>9.3f} {ts + tr:>8.3f}")
    ps = [r[1] for r in rows]
    tr_ = [r[3] for r in rows]
    print(f"render time ~ (image pixels)^{slope(ps, tr_):.2f} over all sizes, "
          f"^{slope(ps[-2:], tr_[-2:]):.2f} between the two largest: "
          f"{(tr_[-1] - tr_[-2]) / (ps[-1] - ps[-2]) * 1e9:.0f} ns per image pixel; solving "
          "the disks does not depend on the image")

    print(f"\n(a') point loads, every disk at once against disk by disk "
          f"({args.mode_pixels} px, side by side)")
    from lammpsgran.elastic.disk import solve_disk
    from lammpsgran.elastic.run_stress import contact_loads

    def one_by_one():
        return [solve_disk(R_, lds, balance="inertial") if lds else None
                for R_, lds in zip(fr.radius, contact_loads(fr))]
    tb, batch = best(lambda: solve_packing(fr), args.repeat)
    t1, single = best(one_by_one, args.repeat)
    rb, _ = best(lambda: render(fr.x, fr.radius, batch, pixels=args.mode_pixels,
                                thickness=fr.thickness, stress_optic=C), args.repeat)
    r1, _ = best(lambda: render(fr.x, fr.radius, single, pixels=args.mode_pixels,
                                thickness=fr.thickness, stress_optic=C), args.repeat)
    print(f"solve: {tb:.3f} s at once, {t1:.3f} s disk by disk ({t1 / tb:.1f}x); "
          f"render: {rb:.3f} s against {r1:.3f} s ({r1 / rb:.1f}x)")

    print(f"\n(b) Gaussian contacts, width = 7 / modes, {args.mode_pixels} px")
    print(f"{'modes':>8} {'width rad':>10} {'solve s':>8} {'render s':>9} {'total s':>8}")
    mrows = []
    for m in args.modes:
        w = min(1.0, 7.0 / m)
        ts, sols = best(lambda: solve_packing(fr, width=w, modes=m), args.repeat)
        tr, _ = best(lambda: render(fr.x, fr.radius, sols, pixels=args.mode_pixels,
                                    thickness=fr.thickness, stress_optic=C), args.repeat)
        mrows.append((m, ts, tr))
        print(f"{m:>8} {w:>10.4f} {ts:>8.3f} {tr:>9.3f} {ts + tr:>8.3f}")
    ms = [r[0] for r in mrows]
    so, re = [r[1] for r in mrows], [r[2] for r in mrows]
    print(f"solve ~ modes^{slope(ms, so):.2f}, render ~ modes^{slope(ms, re):.2f} over all "
          f"mode counts; between the two largest solve ~ modes^{slope(ms[-2:], so[-2:]):.2f}, "
          f"render ~ modes^{slope(ms[-2:], re[-2:]):.2f} (linear once the series dominates)")

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reference" / "elastic"))
    import convergence
    print("\n(c) diametral compression, max error / (2P / pi D) at >= 0.1 R from the loads")
    print(convergence.table())
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
