"""The checks of the coarse-grained fields, measured (issue 12, item 2), and the kernel-width
plateau figure.

    .venv/bin/python reference/analysis/checks.py [--run DIR] [--out reference/analysis]

Writes ``checks.json`` (every number below) and ``plateau.png``.  ``--run DIR`` reuses a
Couette run made with the same overrides (``COUETTE``); without it the script runs the built-in ``couette`` scene at packing fraction
0.82 for 1 s (dumps every 20 steps; ~16 s of LAMMPS on one core) and a NumPy-engine ``box``
for the Cartesian grid.  Averages from t = 0.4 s (the torque profile is flat from there).

1. hand-made, exact answers: a wall - 3 disks - wall chain (every vertical section carries
   F) on the Cartesian grid; 12 radial chains of 6 disks between wheel and ring (``sigma_rr
   2 pi r = n F``) in radial bins;
2. conservation on real runs: ``int rho = `` free-disk mass; ``int sigma^c = sum f (x) b``
   (Cartesian: every component; radial bins: the trace, the invariant of the local frame);
3. the wall balances of a sheared Couette cell (:meth:`CouetteProfiles.checks`): wheel
   torque against ``2 pi r^2 tau`` at ``R_i + 3 w``; radial stress and radial balance at the
   outer ring and at the wheel;
4. the plateau: bulk and mid-gap values at w = d/4, d/2, d.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import lammpsgran  # noqa: E402
from lammpsgran.analysis import CoarseGrainedFields, CouetteProfiles  # noqa: E402
from lammpsgran.rundir.synthetic import write_rundir  # noqa: E402

COUETTE = ["particles.packing_fraction=0.82", "run.duration=1.0", "run.dump_every=20"]
T_START = 0.4
WIDTHS = (0.25, 0.5, 1.0)


def chain_check(tmp: Path) -> dict:
    R, F = 4e-3, 0.25
    x = np.array([[0, 0], [2 * R, 0], [4 * R, 0], [6 * R, 0], [8 * R, 0]], float)
    rows = [[a, a + 1, 2 * R, F, -F, 0.0, 0.0, 0.0] for a in range(1, 5)]
    d = write_rundir(tmp / "chain", x, np.full(5, R), rows, thickness=3e-3,
                     types=[2, 1, 1, 1, 2], roles={1: "free", 2: "wall"})
    f = CoarseGrainedFields(d, width=R / 2, spacing=R / 8).run()
    section = f.results.contact_stress[0, 0].sum(axis=0) * f.grid.h
    reach = 3 * f.width + 2 * f.grid.h
    inside = (f.x > R + reach) & (f.x < 7 * R - reach)
    return {"what": "wall chain, int sigma_xx dy / F - 1 between the contact points",
            "max_abs_error": float(np.abs(section[inside] / F - 1).max()),
            "integral_error": float(f.integral("contact_stress")[0, 0] / (6 * R * F) - 1)}


def rings_check(tmp: Path) -> dict:
    sys.path.insert(0, str(ROOT))
    from tests.analysis._runs import radial_chains
    d, g = radial_chains(tmp / "rings")
    c = CouetteProfiles(d, width=2e-3).run()
    reach = 3 * c.width + 2 * c.grid.h
    inside = (c.r > g["c_in"] + reach) & (c.r < g["c_out"] - reach)
    err = (c.results.contact_stress[0, 0][inside] * 2 * np.pi * c.r[inside]
           / (g["n"] * g["force"]) - 1)
    ck = c.checks()
    return {"what": "12 radial chains, sigma_rr 2 pi r / (n F) - 1",
            "max_abs_error": float(np.abs(err).max()),
            "outer_radial_balance": ck["outer_radial_balance"]["rel"],
            "inner_radial_balance": ck["inner_radial_balance"]["rel"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", help="a Couette run directory to reuse")
    ap.add_argument("--out", default=str(ROOT / "reference" / "analysis"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="analysis-checks-"))
    res = {"hand_made": {"cartesian_chain": chain_check(tmp), "radial_chains": rings_check(tmp)}}

    run = Path(args.run) if args.run else tmp / "couette"
    if not args.run:
        lammpsgran.run("couette", run, overrides=COUETTE, progress=False)
    box = tmp / "box"
    lammpsgran.run("box", box, engine="numpy", overrides=["run.duration=0.1"], progress=False)

    c = CouetteProfiles(run).run(t_start=T_START)      # w = d/2; at_width up to 2 w = d
    first = next(lammpsgran.open_run(run).frames())
    roles = lammpsgran.open_run(run).roles()
    free = np.array([roles[int(t)] == "free" for t in first.type])
    b = CoarseGrainedFields(box).run()
    bfirst = next(lammpsgran.open_run(box).frames())
    broles = lammpsgran.open_run(box).roles()
    bfree = np.array([broles[int(t)] == "free" for t in bfirst.type])
    M = c.results.contact_moment
    I = c.integral("contact_stress")
    res["conservation"] = {
        "couette_mass": float(c.integral("density") / first.mass[free].sum() - 1),
        "couette_contact_trace": float((I[0, 0] + I[1, 1]) / np.trace(M) - 1),
        "box_mass": float(b.integral("density") / bfirst.mass[bfree].sum() - 1),
        "box_contact_tensor": float(np.abs(b.integral("contact_stress")
                                           - b.results.contact_moment).max()
                                    / np.abs(b.results.contact_moment).max())}
    res["couette"] = {"scene": "couette " + " ".join(f"--set {o}" for o in COUETTE),
                      "t_start": T_START,
                      "blocks": c.blocks.describe(), "width_d": c.width / c.domain.d_mean,
                      "checks": c.checks(), "wheel_torque": c.results.wheel_torque,
                      "wheel_torque_err": c.results.wheel_torque_err,
                      "decay_length_d": c.results.decay_length_d,
                      "decay_length_d_err": c.results.decay_length_d_err,
                      "fit_window_d": c.results.fit_window_d, "wheel_slip": c.results.wheel_slip}

    # the plateau
    d, dom = c.domain.d_mean, c.domain
    mid = 0.5 * (dom.r_in + dom.r_out)
    k = int(np.argmin(np.abs(c.r - mid)))
    bulk = (c.r > dom.r_in + 3.5 * d) & (c.r < dom.r_out - 3.5 * d)
    plateau = {}
    views = {w: c.at_width(w * d) for w in WIDTHS}
    for w, v in views.items():
        plateau[f"w={w:g}d"] = {
            "bulk_packing_fraction": float(np.mean(v["packing_fraction"][bulk])),
            "bulk_pressure": float(np.mean(v["pressure"][bulk])),
            "bulk_mu": float(np.nanmean(v["mu"][bulk])),
            "mid_torque_profile": float(v["torque_profile"][k]),
            "mid_v_norm": float(v["v_norm"][k]),
            "v_norm_at_2d": float(v["v_norm"][int(np.argmin(np.abs(c.r - dom.r_in - 2 * d)))])}
    res["plateau"] = {"bulk": f"r - R_i in [3.5 d, {(dom.r_out - dom.r_in) / d - 3.5:.2f} d]",
                      "mid_gap_r": float(c.r[k]), "values": plateau}
    (out / "checks.json").write_text(json.dumps(res, indent=2) + "\n")

    from lammpsgran.plotting import pyplot, save_figure
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), layout="constrained")
    x = c.results.distance_d
    sel = (x >= 0) & (x <= (dom.r_out - dom.r_in) / d)
    for (name, label, log), ax in zip(
            (("v_norm", r"$v_\theta / (\Omega R_i)$", True), ("packing_fraction", "phi", False),
             ("pressure", "pressure P [N/m]", False), ("torque_profile",
                                                       "2 pi r^2 tau [N m]", False)),
            axes.ravel()):
        for w, v in views.items():
            ax.plot(x[sel], v[name][sel], lw=1.2, label=f"w = {w:g} d")
            ax.fill_between(x[sel], (v[name] - v[f"{name}_err"])[sel],
                            (v[name] + v[f"{name}_err"])[sel], alpha=0.2, lw=0)
        if log:
            ax.set_yscale("log")
        ax.set_xlabel("distance from the wheel (r - R_i) / d")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.axvspan(3.5, (dom.r_out - dom.r_in) / d - 3.5, color="0.9", zorder=-1)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Kernel-width plateau: the same Couette run coarse-grained at three widths "
                 "(grey: the bulk, 3.5 d from the walls)", fontsize=10)
    save_figure(fig, out / "plateau.png", dpi=110, tight=False)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
