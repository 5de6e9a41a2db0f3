"""Scale: 18k, 72k and 100k disks end to end, stage by stage, on this machine.

    .venv/bin/python bench/bench_scale.py            # the three sizes, 1 and 2 ranks, the
                                                     # 100-frame report, the chart
    .venv/bin/python bench/bench_scale.py --radii 0.6 --no-frames   # a quick look
    .venv/bin/python bench/bench_scale.py --report-only RUNDIR      # only the report stage of
                                                     # an existing run (e.g. the 100-frame one)

For each outer radius R (couette, ``--set domain.outer_radius=R --set run.steps=2000 --set
run.dump_every=1000``): the whole ``lammpsgran run`` process with a fresh packing cache
(wall time and peak RSS from ``/usr/bin/time -v``), the packing (manifest
``notes.plan_time``), LAMMPS's setup, settling stage and loop on 1 rank (manifest ``timings``:
LAMMPS's own "Loop time" of the run and of the settling stage's chunks in ``settle.log``, and
the rest of its wall time), the same run on 2 ranks (packing cached), and
``lammpsgran report`` of the run.  Then a 100-frame run of the largest size with gzipped
dumps, its report, and MDAnalysis reading the compressed trajectory.  Prints a table and
writes ``reference/figures/scale.png`` (cost per disk of each stage against N, log-log, with
fitted slopes: 0 means O(N)) and ``reference/figures/scale.json``.

``--report-only RUNDIR`` times ``lammpsgran report RUNDIR`` alone (wall time and peak RSS,
``--repeat`` times) and prints one JSON line per repeat: to measure report speed-ups without
rebuilding a 10^5-disk run.  Build that run once with the command ``frames_run`` uses::

    lammpsgran run couette --set domain.outer_radius=1.4 --set run.steps=2000 \
        --set run.dump_every=20 --set run.dump.compress=gzip --out DIR --quiet
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable


def timed(cmd: list[str], env: dict) -> tuple[float, float, str]:
    """(wall seconds, peak RSS MB, stderr) of one child under /usr/bin/time -v."""
    t0 = time.perf_counter()
    proc = subprocess.run(["/usr/bin/time", "-v"] + cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    return wall, (int(m.group(1)) / 1024 if m else float("nan")), proc.stderr


def cli(*args) -> list[str]:
    return [PY, "-m", "lammpsgran.cli", *map(str, args)]


def run_size(radius: float, work: Path, env: dict) -> dict:
    over = ["--set", f"domain.outer_radius={radius}", "--set", "run.steps=2000",
            "--set", "run.dump_every=1000"]
    one, two = work / f"R{radius}-1", work / f"R{radius}-2"
    # --np 1 said outright: the default (--np auto) takes 2 ranks from ~10^4 disks here
    wall, rss, _ = timed(cli("run", "couette", *over, "--out", one, "--np", 1, "--quiet"), env)
    m = json.loads((one / "manifest.json").read_text())
    wall2, rss2, _ = timed(cli("run", "couette", *over, "--out", two, "--np", 2, "--quiet"), env)
    m2 = json.loads((two / "manifest.json").read_text())
    rep, rep_rss, _ = timed(cli("report", one), env)
    t, t2 = m["timings"], m2["timings"]
    return {"R": radius, "n": m["n_atoms"], "n_free": m["n_free"], "whole": wall, "rss_mb": rss,
            "packing": m["notes"]["plan_time"], "cached": m["notes"]["packing_cached"],
            "setup": t["setup_time"], "settle": t.get("settle_time", 0.0),
            "loop": t["loop_time"], "procs": t.get("loop_procs"), "whole_2": wall2,
            "setup_2": t2["setup_time"], "procs_2": t2.get("loop_procs"), "loop_2": t2["loop_time"], "rss_2_mb": rss2,
            "report": rep, "report_rss_mb": rep_rss,
            "bytes_traj": m["dump"]["traj_bytes_per_atom_frame"],
            "bytes_contacts": m["dump"]["contacts_bytes_per_atom_frame"]}


def frames_run(radius: float, work: Path, env: dict) -> dict:
    out = work / f"R{radius}-frames"
    over = ["--set", f"domain.outer_radius={radius}", "--set", "run.steps=2000",
            "--set", "run.dump_every=20", "--set", "run.dump.compress=gzip"]
    wall, rss, _ = timed(cli("run", "couette", *over, "--out", out, "--np", 1, "--quiet"), env)
    m = json.loads((out / "manifest.json").read_text())
    rep, rep_rss, _ = timed(cli("report", out), env)
    code = ("import sys, time, lammpsgran; t = time.perf_counter(); "
            f"u = lammpsgran.open_run({str(out)!r}).universe(); n = 0\n"
            "for ts in u.trajectory: n += 1\n"
            "print('MDANALYSIS', n, len(u.atoms), time.perf_counter() - t, file=sys.stderr)")
    md, md_rss, err = timed([PY, "-c", code], env)      # one read, timed (it takes minutes)
    got = re.search(r"MDANALYSIS (\d+) (\d+)", err)
    return {"R": radius, "n": m["n_atoms"], "frames": m["dump"]["frames"], "whole": wall,
            "rss_mb": rss, "loop": m["timings"]["loop_time"], "report": rep,
            "report_rss_mb": rep_rss, "bytes_traj_gz": m["dump"]["traj_bytes_per_atom_frame"],
            "bytes_contacts_gz": m["dump"]["contacts_bytes_per_atom_frame"],
            "mdanalysis_s": md, "mdanalysis_rss_mb": md_rss,
            "mdanalysis_frames": int(got.group(1)) if got else None}


def report_only(rundir: Path, repeat: int) -> None:
    """Time ``lammpsgran report`` of an existing run (written to a temporary directory, so
    the run directory is left as it is)."""
    if not (rundir / "manifest.json").exists():
        raise SystemExit(f"--report-only: {rundir} is not a run directory (no manifest.json)")
    m = json.loads((rundir / "manifest.json").read_text())
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    for _ in range(max(1, repeat)):
        with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
            wall, rss, _ = timed(cli("report", rundir, "--out", Path(tmp) / "report.html"), env)
        print(json.dumps({"run": str(rundir), "n": m.get("n_atoms"),
                          "frames": m.get("dump", {}).get("frames"),
                          "compress": m.get("dump", {}).get("compress"),
                          "report_s": round(wall, 2), "report_rss_mb": round(rss, 1)}), flush=True)


def chart(rows: list[dict], path: Path) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = np.array([r["n"] for r in rows], float)
    stages = {"whole process": "whole", "packing": "packing", "LAMMPS setup": "setup",
              "settling (run.settle)": "settle", "loop (2000 steps)": "loop",
              "report": "report", "loop, 2 ranks": "loop_2"}
    fig, ax = plt.subplots(figsize=(7, 4.6))
    slopes = {}
    for label, key in stages.items():
        y = np.array([r[key] for r in rows], float) / n * 1e6
        ok = y > 0
        if ok.sum() >= 2:
            s = float(np.polyfit(np.log(n[ok]), np.log(y[ok]), 1)[0])
            slopes[label] = s
            label = f"{label}: slope {s:+.2f}"
        ax.loglog(n, y, "o-", label=label)
    ax.set_xlabel("atoms N")
    ax.set_ylabel("cost per atom [us]")
    ax.set_title("lammpsgran couette, 2000 steps: cost per atom of each stage\n"
                 "(1 rank unless marked; slope 0 = O(N); 2-core machine)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7.5)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return slopes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radii", default="0.6,1.2,1.4")
    ap.add_argument("--no-frames", action="store_true", help="skip the 100-frame run")
    ap.add_argument("--out", default=str(ROOT / "reference" / "figures" / "scale.png"))
    ap.add_argument("--report-only", metavar="RUNDIR",
                    help="time only `lammpsgran report RUNDIR` of an existing run")
    ap.add_argument("--repeat", type=int, default=1, help="repeats of --report-only")
    args = ap.parse_args()
    if args.report_only:
        report_only(Path(args.report_only), args.repeat)
        return
    radii = [float(r) for r in args.radii.split(",")]
    with tempfile.TemporaryDirectory(prefix="bench-scale-") as tmp:
        work = Path(tmp)
        env = {**os.environ, "LAMMPSGRAN_CACHE": str(work / "cache"),
               "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
        rows = []
        for r in radii:
            rows.append(run_size(r, work, env))
            print(json.dumps(rows[-1]), flush=True)
        frames = None if args.no_frames else frames_run(radii[-1], work, env)
        if frames:
            print(json.dumps(frames), flush=True)
    print("\n| disks | whole process | packing | LAMMPS setup / settling / loop, 1 rank | setup "
          "/ loop, 2 ranks | loop speed-up | report | peak RSS run / report |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']:,} (R = {r['R']} m) | {r['whole']:.1f} s | {r['packing']:.1f} s | "
              f"{r['setup']:.2f} / {r['settle']:.1f} / {r['loop']:.2f} s | "
              f"{r['setup_2']:.2f} / {r['loop_2']:.2f} s | "
              f"{r['loop'] / r['loop_2']:.2f}x | {r['report']:.1f} s | {r['rss_mb']:.0f} / "
              f"{r['report_rss_mb']:.0f} MB |")
    print("\nbytes per atom-frame (default %.16e text, 13 columns): traj "
          + ", ".join(f"{r['bytes_traj']:.0f}" for r in rows) + "; contacts "
          + ", ".join(f"{r['bytes_contacts']:.0f}" for r in rows))
    if frames:
        print(f"{frames['n']:,} atoms x {frames['frames']} frames, gzip: traj "
              f"{frames['bytes_traj_gz']:.0f} B/atom-frame, contacts "
              f"{frames['bytes_contacts_gz']:.0f}; run {frames['whole']:.0f} s "
              f"(loop {frames['loop']:.0f} s, {frames['rss_mb']:.0f} MB); report "
              f"{frames['report']:.1f} s, {frames['report_rss_mb']:.0f} MB; MDAnalysis read "
              f"{frames['mdanalysis_frames']} frames in {frames['mdanalysis_s']:.1f} s, "
              f"{frames['mdanalysis_rss_mb']:.0f} MB")
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    slopes = chart(rows, path)
    print("slopes of cost per atom against N (0 = O(N)): "
          + ", ".join(f"{k} {v:+.2f}" for k, v in slopes.items()))
    path.with_suffix(".json").write_text(json.dumps(
        {"sizes": rows, "frames_run": frames, "slopes": slopes,
         "date": time.strftime("%Y-%m-%d"), "command": " ".join(sys.argv)}, indent=1) + "\n")
    print(f"wrote {path} and {path.with_suffix('.json')}")


if __name__ == "__main__":
    main()
