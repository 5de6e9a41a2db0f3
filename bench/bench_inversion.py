"""Photoelastic inversion scored against real LAMMPS runs' forces, and side by side with
pepe-granular on the same images.

    .venv/bin/python -m pip install -c constraints.txt -e '.[pepe]'    # pepe and its pins
    .venv/bin/python bench/bench_inversion.py [--quick] [--no-pepe] [--out reference/inversion]

Runs (each once, cached in --runs): ``box`` (380 frictional disks settled under gravity, 1.5 s:
quasi-static) and ``couette`` at packing fraction 0.82 (sheared, 1 s: dynamic frames, every
disk inertially unbalanced).  From each, a crop of ~30-40 free disks is imaged at a median
radius of 30 and 60 px with 1 fringe at R/2 from a median contact (3 fringes: the noiseless
case only), degraded (noise 0.02 and 0.05 of full scale, 8-bit quantisation, 1 px Gaussian
blur, +-0.5 px jitter of centres and radii, contacts rendered as Gaussians of 0.03 rad, a
candidate gap of 0.2 for spurious candidates), inverted per disk and globally, and scored
(:mod:`lammpsgran.elastic.inversion.score`).  BLAS runs on one thread: times are one core's.

pepe-granular (``forceOptimize``, its default Nelder-Mead on the same pixels) gets the same
images, the same disks and contact angles, and lammpsgran's G^2 guess (or its mean: a flat
start); each contact side is scored against the truth (:func:`pepe_side_by_side`).  Writes
``scores.csv`` and ``pepe.csv`` to --out.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CONDITIONS = {
    "noiseless": {}, "noise 0.02": {"noise": 0.02}, "noise 0.05": {"noise": 0.05},
    "8-bit": {"quantise": 8}, "blur 1 px": {"blur": 1.0}, "jitter 0.5 px": {"jitter": 0.5},
    "width 0.03 rad": {"width": 0.03}, "spurious (gap 0.2)": {"gap": 0.2},
    "all: noise 0.02 + 8-bit + jitter 0.5 + width 0.03": {"noise": 0.02, "quantise": 8,
                                                         "jitter": 0.5, "width": 0.03},
}


def runs(base: Path) -> dict:
    """The two runs, made once with the package's own command line."""
    import subprocess
    base.mkdir(parents=True, exist_ok=True)
    lg = str(Path(sys.executable).with_name("lammpsgran"))
    spec = {"box": ["box", "--set", "run.duration=1.5", "--set", "run.dump_every=2000"],
            "couette": ["couette", "--set", "particles.packing_fraction=0.82", "--set",
                        "run.duration=1.0", "--set", "run.dump_every=5000"]}
    out = {}
    for name, args in spec.items():
        d = base / name
        if not (d / "manifest.json").exists():
            subprocess.run([lg, "run", *args, "--out", str(d)], check=True)
        out[name] = d
    return out


def crop(fr, name):
    """A window of ~30-40 free disks: the box's middle (off the heavily loaded floor), the
    couette's gap on the +x side."""
    free = fr.x[~fr.wall]
    if name == "box":
        x0, y0 = fr.x[:, 0].min() + 0.05, fr.x[:, 1].min() + 0.05
        return (x0, x0 + 0.06, y0, y0 + 0.05)
    c = 0.5 * (free.min(0) + free.max(0))
    rmid = 0.5 * (np.hypot(*(free - c).T).min() + np.hypot(*(free - c).T).max())
    return (c[0] + rmid - 0.03, c[0] + rmid + 0.03, c[1] - 0.03, c[1] + 0.03)


def ours(runs_, radii, quick):
    import scipy.optimize  # noqa: F401 - its OpenBLAS loaded before threadpool_limits
    from threadpoolctl import threadpool_limits
    from lammpsgran.elastic.inversion.benchmark import friction_of, run_case
    from lammpsgran.elastic.inversion.degrade import Degradation
    from lammpsgran.elastic.inversion.frames import image_frame
    from lammpsgran.elastic.run_stress import read_frame
    from lammpsgran.rundir.reader import Run
    rows = []
    conds = dict(list(CONDITIONS.items())[:3]) if quick else CONDITIONS
    with threadpool_limits(1):
        for name, d in runs_.items():
            fr = read_frame(d, -1)
            mu = friction_of(Run(d), 1.0)
            for R in radii:
                for fringes in (1.0, 3.0):
                    for label, kw in conds.items():
                        if fringes != 1.0 and label != "noiseless":
                            continue
                        deg = Degradation(**kw)
                        imaged = image_frame(fr, radius_px=R, fringes=fringes,
                                             region=crop(fr, name), width=deg.width)
                        for method in ("per-disk", "global"):
                            c = run_case(imaged, deg, method=method, friction=mu)
                            s = c.scores
                            row = {"frame": name, "R_px": R, "fringes": fringes,
                                   "condition": label, "method": method, **{
                                       k: s[k] for k in (
                                           "disks", "resolved", "normal_median", "normal_p90",
                                           "tangential_p90", "lost", "lost_fraction",
                                           "spurious", "spurious_kept", "residual_median",
                                           "newton_median", "seconds_per_disk")}}
                            rows.append(row)
                            print(f"{name:8s} R={R:<3g} f={fringes:g} {label:50s} {method:8s} "
                                  f"n={s['resolved']:3d} med={100 * s['normal_median']:8.3g}% "
                                  f"p90={100 * s['normal_p90']:8.3g}% "
                                  f"tan90={100 * s['tangential_p90']:7.3g}% lost={s['lost']:2d} "
                                  f"spur={s['spurious_kept']}/{s['spurious']} "
                                  f"t/disk={s['seconds_per_disk']:.3f} s", flush=True)
    return rows


def pepe_side_by_side(runs_, n_disks=12):
    """pepe's forceOptimize and lammpsgran's per-disk fit on the same disks of the box crop
    (R = 30 px, 1 fringe), at noise 0, 0.02 and 0.05; CPU seconds (both on one thread; pepe's
    numba kernels compiled by a first call outside the timing).  lammpsgran: ``invert``
    per-disk over the whole crop (its time per disk), each contact side of the first
    ``n_disks`` disks scored; pepe: the same disks and contact angles, its default optimiser
    (Nelder-Mead through lmfit; its ``least_squares`` method fails on this lmfit), started
    from lammpsgran's G^2 guess ("G^2 start") and from that guess's mean on every contact
    ("flat start"), contacts neither added nor removed."""
    import scipy.optimize  # noqa: F401
    from threadpoolctl import threadpool_limits
    from pepe.analysis import forceOptimize
    from pepe.simulate import genSyntheticResponse
    from lammpsgran.elastic.inversion.benchmark import friction_of
    from lammpsgran.elastic.inversion.candidates import find_candidates
    from lammpsgran.elastic.inversion.degrade import Degradation, degrade_image
    from lammpsgran.elastic.inversion.fit import invert
    from lammpsgran.elastic.inversion.frames import image_frame
    from lammpsgran.elastic.run_stress import read_frame
    from lammpsgran.rundir.reader import Run
    fr = read_frame(runs_["box"], -1)
    mu = friction_of(Run(runs_["box"]), 1.0)
    imaged = image_frame(fr, radius_px=30, fringes=1.0, region=crop(fr, "box"))
    truth = imaged.truth
    key = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(truth["i"], truth["j"]))}
    cand = find_candidates(imaged.x, imaged.y, imaged.r, keep=imaged.fit)
    H = imaged.image.shape[0]
    fs, P, npq = imaged.fringe_value, imaged.px_per_m, imaged.newton_per_q
    med = np.median(np.hypot(truth["fn"], truth["ft"]))
    rows = []
    genSyntheticResponse(np.array([0.1]), np.zeros(1), np.zeros(1), fs, 20.0, P, False,
                         (51, 51), np.array([25.0, 25.0]))
    warm = True                                  # forceOptimize's numba kernels compile on
    for noise in (0.0, 0.02, 0.05):              # its first call: one untimed call first
        img = degrade_image(imaged.image, Degradation(noise=noise), np.random.default_rng(0))
        with threadpool_limits(1):
            t0 = time.process_time()
            inv = invert(img, imaged.x, imaged.y, imaged.r, candidates=cand, fit=imaged.fit,
                         friction=mu, method="per-disk", newton_per_q=npq)
            ours_t = (time.process_time() - t0) / max(int(imaged.fit.sum()), 1)
        models = [m for m in inv.models if m.contacts.size
                  and m.pixels.size >= 0.9 * np.pi * (imaged.r[m.disk] - 1) ** 2][:n_disks]
        down = img[::-1].copy()                     # pepe reads image rows top down
        err = {"lammpsgran per-disk": [], "pepe, G^2 start": [], "pepe, flat start": []}
        pepe_t = {"pepe, G^2 start": 0.0, "pepe, flat start": 0.0}
        for m in models:
            R = imaged.r[m.disk]
            side = (cand.i[m.contacts] != m.disk).astype(int)
            ours = inv.sides[m.contacts, side, 0] * npq
            guess = np.maximum(inv.guess[m.contacts] * npq, 1e-9)
            beta = m.angles + np.pi / 2                  # pepe's contact angle (its image
            centre = np.array([H - 1 - imaged.y[m.disk], imaged.x[m.disk]])  # agrees 1e-10)
            found = {}
            if warm:
                forceOptimize(guess, beta, np.zeros(beta.size), R, centre, down, fs, P, False,
                              parametersToFit=["f", "a"], allowAddForces=False,
                              allowRemoveForces=False, useTolerance=False,
                              forceBounds=(0, 20 * float(guess.max())),
                              alphaBounds=(-np.arctan(mu), np.arctan(mu)), maxEvals=5)
                warm = False
            for label, start in (("pepe, G^2 start", guess),
                                 ("pepe, flat start", np.full(guess.size, guess.mean()))):
                t0 = time.process_time()
                try:
                    fA, _bA, aA, _r = forceOptimize(
                        start, beta, np.zeros(beta.size), R, centre, down, fs, P, False,
                        parametersToFit=["f", "a"], allowAddForces=False,
                        allowRemoveForces=False, useTolerance=False,
                        forceBounds=(0, 20 * float(guess.max())),
                        alphaBounds=(-np.arctan(mu), np.arctan(mu)))
                    fA = np.asarray(fA, float)[:beta.size] * np.cos(np.asarray(aA, float)[
                        :beta.size])
                except Exception as exc:   # noqa: BLE001 - a peer's failure is a result
                    print(f"pepe failed on disk {m.disk}: {type(exc).__name__}: {exc}")
                    fA = np.full(beta.size, np.nan)
                pepe_t[label] += time.process_time() - t0
                found[label] = fA
            for k, c in enumerate(m.contacts):
                t = key.get((int(cand.i[c]), int(cand.j[c])))
                if t is None or truth["fn"][t] < 0.05 * med:
                    continue
                fn = truth["fn"][t]
                err["lammpsgran per-disk"].append(abs(ours[k] - fn) / fn)
                for label in found:
                    err[label].append(abs(found[label][k] - fn) / fn)
        for label, e in err.items():
            e = np.asarray(e, float)
            sec = ours_t if label.startswith("lammpsgran") else pepe_t[label] / max(len(models), 1)
            row = {"tool": label, "noise": noise, "disks": len(models),
                   "contact_sides": int(e.size), "normal_median": float(np.nanmedian(e)),
                   "normal_p90": float(np.nanpercentile(e, 90)),
                   "lost": int(np.sum(e > 0.9)), "seconds_per_disk": sec}
            rows.append(row)
            print(f"{label:20s} noise={noise:<5g} sides={e.size:3d} "
                  f"median={100 * row['normal_median']:.3g}% p90={100 * row['normal_p90']:.3g}% "
                  f"lost={row['lost']} t/disk={sec:.3f} s", flush=True)
    return rows


def _write(path: Path, rows: list) -> None:
    if not rows:
        return
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", default=str(ROOT / "bench" / "runs-inversion"))
    p.add_argument("--out", default=None, help="write scores.csv and pepe.csv here")
    p.add_argument("--quick", action="store_true", help="three conditions, R = 30 px only")
    p.add_argument("--no-pepe", action="store_true")
    p.add_argument("--only-pepe", action="store_true", help="the pepe comparison alone")
    p.add_argument("--pepe-disks", type=int, default=12)
    p.add_argument("--radii", type=float, nargs="+", default=None)
    p.add_argument("--frames", nargs="+", choices=("box", "couette"), default=None,
                   help="only these runs' frames (default both)")
    a = p.parse_args(argv)
    rs = runs(Path(a.runs))
    radii = a.radii or ([30.0] if a.quick else [30.0, 60.0])
    chosen = {k: v for k, v in rs.items() if a.frames is None or k in a.frames}
    rows = [] if a.only_pepe else ours(chosen, radii, a.quick)
    prow = []
    if not a.no_pepe:
        try:
            import pepe.analysis  # noqa: F401
        except ImportError as exc:
            print(f"pepe-granular not installed ({exc}): pip install -e '.[pepe]'")
        else:
            prow = pepe_side_by_side(rs, a.pepe_disks)
    if a.out:
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        if rows:
            _write(out / "scores.csv", rows)
        if prow:
            _write(out / "pepe.csv", prow)
    return 0


if __name__ == "__main__":
    sys.exit(main())
