"""Cost of the granular analysis per frame: coarse-grained fields and the contact network, for
~1,000 and ~20,000 disks, on annuli (radial bins) and boxes (a Cartesian grid).

    .venv/bin/python bench/bench_analysis.py [--sizes 1000 20000] [--frames 11] [--repeat 3]
                                             [--keep DIR]

It builds real LAMMPS runs -- the built-in ``couette`` scene with ``domain.outer_radius``
raised until it holds the requested number of disks, and the ``box`` scene (no gravity) with
its side raised likewise, both at packing fraction 0.8, a few hundred steps, ``--frames``
frames -- then times, interleaved ``--repeat`` times (the machine is shared: pairs measured
side by side beat absolute numbers), one pass over the frames of

* ``read``: the loop alone (parsing ``traj.dump`` and ``contacts.dump``, the contact geometry);
* ``fields``: :class:`CoarseGrainedFields` (default width: d/2 radial, d Cartesian);
* ``network``: :class:`ContactNetwork` (coordination, forces, fabric, force chains);
* ``both``: the two in one pass (what ``summarize`` runs, plus the Couette extras there);

and prints the marginal seconds per frame of each (from passes over all frames and over the
first one), the analysis beyond reading, and the fixed cost of a pass (set-up, and deriving the
results with their block errors at the end).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import lammpsgran  # noqa: E402
from lammpsgran.analysis import (Analysis, CoarseGrainedFields, ContactNetwork,  # noqa: E402
                                 run_analyses)

PHI = 0.8


class ReadOnly(Analysis):
    """The frame loop with the contact geometry, nothing else."""
    needs_contacts = True

    def _single_frame(self, snap):
        snap.geometry
        return {}


def scene_for(kind: str, n: int) -> list[str]:
    sc = lammpsgran.load_scene(kind)
    d2 = sum(f * d * d for d, f in zip(sc.particles.diameters, sc.particles.fractions))
    area = n * math.pi * d2 / 4 / PHI
    if kind == "couette":
        r_in = sc.domain.inner_radius
        geo = [f"domain.outer_radius={math.sqrt(area / math.pi + r_in * r_in):.5f}"]
    else:
        side = math.sqrt(area)
        geo = [f"domain.width={side:.5f}", f"domain.height={side:.5f}", "run.gravity=[0,0]",
               "particles.speed=0.0"]
    return geo + [f"particles.packing_fraction={PHI}"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 20000])
    ap.add_argument("--frames", type=int, default=11)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep", help="keep the runs in this directory")
    args = ap.parse_args(argv)
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench-analysis-"))
    steps = 300
    rows = []
    for kind in ("couette", "box"):
        for n in args.sizes:
            out = root / f"{kind}-{n}"
            if not (out / "manifest.json").exists():
                t0 = time.perf_counter()
                m = lammpsgran.run(kind, out, progress=False, overrides=scene_for(kind, n) + [
                    f"run.steps={steps}", f"run.dump_every={steps // (args.frames - 1)}"])
                print(f"built {out.name}: {m.n_free} free disks, {steps} steps in "
                      f"{time.perf_counter() - t0:.1f} s", flush=True)
            run = lammpsgran.open_run(out)
            nfr = sum(1 for _ in run.frames())
            kinds = {"read": lambda: [ReadOnly(run)],
                     "fields": lambda: [CoarseGrainedFields(run)],
                     "network": lambda: [ContactNetwork(run)],
                     "both": lambda: [CoarseGrainedFields(run), ContactNetwork(run)]}
            t_all = {k: [] for k in kinds}
            t_one = {k: [] for k in kinds}
            for _ in range(args.repeat):
                for key, make in kinds.items():
                    for stop, store in ((None, t_all), (1, t_one)):
                        t0 = time.perf_counter()
                        run_analyses(make(), stop=stop)
                        store[key].append(time.perf_counter() - t0)
            # marginal cost of a frame, and the fixed cost of a pass (set-up, deriving the
            # results and their block errors), from passes over all frames and over one
            per = {k: (statistics.median(t_all[k]) - statistics.median(t_one[k])) / (nfr - 1)
                   for k in kinds}
            fixed = {k: statistics.median(t_one[k]) - per[k] for k in kinds}
            f = CoarseGrainedFields(run).run(stop=1)
            grid = "x".join(str(s) for s in f.grid.shape)
            rows.append((kind, run.manifest.n_free, grid, per, fixed))
            print(f"  {kind} {run.manifest.n_free}: per frame " + ", ".join(
                f"{k} {v * 1e3:.1f} ms" for k, v in per.items()) + "; fixed per pass " +
                ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in fixed.items()), flush=True)
    print(f"\nseconds per frame (marginal: passes over all {args.frames} frames and over one, "
          "medians of interleaved repeats); 'beyond reading' subtracts the loop alone")
    print(f"{'geometry':9s} {'disks':>6s} {'grid':>9s} {'read':>8s} {'fields':>8s} "
          f"{'network':>8s} {'both':>8s} | {'fields-read':>11s} {'network-read':>12s} | "
          f"{'fixed: fields':>13s} {'network':>8s}")
    for kind, n, grid, m, fx in rows:
        print(f"{kind:9s} {n:6d} {grid:>9s} {m['read']:8.3f} {m['fields']:8.3f} "
              f"{m['network']:8.3f} {m['both']:8.3f} | {m['fields'] - m['read']:11.3f} "
              f"{m['network'] - m['read']:12.3f} | {fx['fields']:13.3f} {fx['network']:8.3f}")
    if not args.keep:
        import shutil
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
