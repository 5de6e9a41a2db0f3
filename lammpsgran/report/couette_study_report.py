"""The Couette study's page: figures (PNG, a CSV of each beside it), the table and the fits.

:func:`write_report` takes the numbers of :func:`lammpsgran.studies.couette_study.run_study`
(per-run analyses and G^2) and writes ``report.html`` (``templates/couette_study.html.j2``),
``figures/*.png`` + ``figures/*.csv`` and ``study.json`` (every quoted number, the fits
included).  Each figure has axis labels with units, error bars (block averages over the
steady part of each run) and a caption ending in a one-line reading.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lammpsgran.plotting import pyplot as plt_module
from lammpsgran.plotting import save_figure, write_columns_csv, write_json

HOWELL_PHI_C = 0.776
Z_LEVEL = 3.0
MIN_FORCES = 500     # contact forces a run needs in its window for a force distribution
DRAGGED = 0.05       # first-layer v_theta / (Omega R_i) above which the wheel drags the grains
RATE_TOL = 0.10      # two wheel speeds agree within 10% (or 2 standard errors)
# The mu -> 0 limit beside our phi_c(mu), taken from a text read for this study (its abstract):
PUBLISHED_FRICTIONLESS = {
    "phi": 0.842, "short": "Katgert 2009",
    "source": ("G. Katgert, 'Flow and Jamming of 2D foams', seminar abstract, Edinburgh, "
               "16 Feb 2009: bidisperse 2D foam bubbles (frictionless) jam at phi_c = 0.842")}


# 2D frictional jamming beside phi_c(mu): Silbert's table of 2D bidisperse soft disks jammed
# by decompression towards zero pressure.  The paper's table itself could not be read here
# (its stored text is the abstract); these are its numbers as transcribed, table and row
# named, in another project's benchmark (address and commit below), so the page labels
# them a transcription.  The other 2D frictional papers (Shundyak et al. 2007; Papanikolaou
# et al. 2013; Otsuki & Hayakawa 2011) could not be read and give no number here.
SILBERT_2D = {
    "mu": [0.0, 0.001, 0.01, 0.1, 0.2, 0.5, 1.0, 10.0],
    "phi": [0.843, 0.843, 0.842, 0.836, 0.827, 0.801, 0.779, 0.767],
    "short": "Silbert 2010, 2D (transcribed)",
    "source": ("L. E. Silbert, Jamming of frictional spheres and random loose packing, Soft "
               "Matter 6, 2918 (2010), Table I, the 2D bidisperse row (soft disks brought to "
               "jamming by decompression, extrapolated to zero pressure); read as transcribed "
               "in github.com/ColtonKawamura/SoftPack, benchmarks/paper_figures/analyze.py "
               "and silbert_table.md at commit 2b29618 (the paper's table itself was not "
               "read here)")}

# Published jamming values set beside phi_c(mu): only numbers read, for this study, in the
# text named (an abstract, a page, or a transcription named as such), with its address.
PUBLISHED_JAMMING = [
    {"what": "the experiment: the transition of the sheared photoelastic disks",
     "value": "0.776", "mu": "not stated in the abstract",
     "source": "Howell, Behringer & Veje, Stress fluctuations in a 2D granular Couette "
               "experiment: a continuous transition, PRL 82, 5241 (1999), abstract"},
    {"what": "2D bidisperse foam bubbles (frictionless) jam at", "value": "0.842",
     "mu": "0",
     "source": "G. Katgert (Leiden), seminar abstract 'Flow and Jamming of 2D foams', "
               "Edinburgh, 16 Feb 2009 (www.ph.ed.ac.uk/events/2009/74972-flow-and-jamming-"
               "of-2d-foams); published as Katgert & van Hecke, EPL 92, 34002 (2010)"},
    {"what": "frictional spheres (3D, not 2D): phi_c falls from random close packing at "
             "mu = 0 to random loose packing as mu grows", "value": "no number in the "
                                                                    "abstract", "mu": "0-inf",
     "source": "L. E. Silbert, Jamming of frictional spheres and random loose packing, "
               "arXiv:1108.0012, abstract"},
    {"what": "2D bidisperse frictional disks, jammed by decompression to zero pressure",
     "value": ", ".join(f"{v:.3f} (mu = {m:g})" for m, v in zip(SILBERT_2D["mu"],
                                                                SILBERT_2D["phi"])),
     "mu": "0-10", "source": SILBERT_2D["source"]},
]
_csv = write_columns_csv      # a figure's data beside it
_save = save_figure


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _arr(v) -> np.ndarray:
    return np.array([math.nan if x is None else x for x in np.atleast_1d(v)], dtype=float)


def _by_rate(points):
    rates = sorted({p["omega"] for p in points})
    return {w: sorted([p for p in points if p["omega"] == w], key=lambda p: p["phi_nominal"])
            for w in rates}


def _fmt(v, e=None, digits=3) -> str:
    v = _f(v)
    if not math.isfinite(v):
        return "-"
    s = f"{v:.{digits}g}"
    if e is not None and math.isfinite(_f(e)):
        s += f" ± {_f(e):.2g}"
    return s


# ---------------------------------------------------------------------------- replicas
SCALARS = ("mean_packing_fraction", "mean_pressure", "mean_pressure_kinetic", "coordination",
           "rattler_fraction", "decay_length_d", "wheel_slip", "wheel_torque", "outer_torque",
           "force_tail", "tail_amplitude", "anisotropy", "chain_fraction")
PROFILE_KEYS = ("v_norm", "mu", "strain_rate", "pressure", "packing_fraction", "shear_stress")


def _mean_se(values) -> tuple[float, float, int]:
    """Mean, standard error (std ddof=1 / sqrt n; NaN for one value) and n of the finite
    values."""
    v = _arr(values)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def _block(errors) -> float:
    """Block errors of n replicas combined into the error of their mean: sqrt(sum e^2)/n."""
    e = _arr(errors)
    e = e[np.isfinite(e)]
    return float(math.sqrt(np.sum(e ** 2)) / e.size) if e.size else math.nan


def replica_means(points) -> tuple[list[dict], list[dict]]:
    """One point per (group, packing fraction): the mean over its steady replicas.

    Each scalar ``k`` becomes the replicas' mean with ``k_err`` their standard error
    (ddof = 1; the block error where only one replica is steady) and ``k_block_err`` the
    replicas' block errors combined (sqrt(sum e_i^2) / n); profiles and force distributions
    are averaged bin by bin with the replicas' standard error.  Returns ``(means,
    excluded)``: ``excluded`` are the runs not steady by the criterion, each with its
    ``steady`` reason; they enter no mean."""
    groups: dict = {}
    excluded = []
    for p in points:
        if not p["steady_reached"]:
            excluded.append(p)
            continue
        groups.setdefault((p.get("group", ""), p["phi_nominal"]), []).append(p)
    means = []
    for (group, phi), ps in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        ps = sorted(ps, key=lambda p: p["seed"])
        m = {k: v for k, v in ps[0].items() if k not in ("profile", "forces")}
        m["seeds"] = [p["seed"] for p in ps]
        m["n_replicas"] = len(ps)
        m["name"] = f"{group}/phi={phi:g}"
        m["runs"] = [p["name"] for p in ps]
        for k in SCALARS + ("inertial_number", "gamma_dot_wheel", "pressure_wheel", "turns"):
            mean, se, n = _mean_se([p.get(k) for p in ps])
            block = _block([p.get(f"{k}_err") for p in ps])
            m[k] = mean
            m[f"{k}_err"] = se if n >= 2 else block
            m[f"{k}_block_err"] = block
        xi = _mean_se([p["fluidity"]["xi_d"] for p in ps])
        m["fluidity"] = {**ps[0]["fluidity"], "xi_d": xi[0],
                         "xi_d_err": xi[1] if xi[2] >= 2 else _f(ps[0]["fluidity"]["xi_d_err"])}
        n = min(len(p["profile"]["distance_d"]) for p in ps)
        prof = {"distance_d": _arr(ps[0]["profile"]["distance_d"])[:n].tolist(),
                "r": _arr(ps[0]["profile"]["r"])[:n].tolist()}
        for k in PROFILE_KEYS:
            a = np.array([_arr(p["profile"][k])[:n] for p in ps])
            prof[k] = np.nanmean(a, axis=0).tolist() if len(ps) else []
            if len(ps) >= 2:
                prof[f"{k}_err"] = (np.nanstd(a, axis=0, ddof=1) / math.sqrt(len(ps))).tolist()
            else:
                prof[f"{k}_err"] = _arr(ps[0]["profile"][f"{k}_err"])[:n].tolist()
        m["profile"] = prof
        nf = min(len(p["forces"]["pdf"]) for p in ps)
        pdf = np.array([_arr(p["forces"]["pdf"])[:nf] for p in ps])
        m["forces"] = {"force_centers": _arr(ps[0]["forces"]["force_centers"])[:nf].tolist(),
                       "pdf": np.nanmean(pdf, axis=0).tolist(),
                       "pdf_err": ((np.nanstd(pdf, axis=0, ddof=1) / math.sqrt(len(ps)))
                                   if len(ps) >= 2 else _arr(ps[0]["forces"]["pdf_err"])[:nf]
                                   ).tolist()}
        m["n_forces"] = int(sum(p.get("n_forces", 0) for p in ps))
        m["steady_reached"] = True
        m["t_start"] = float(np.mean([p["t_start"] for p in ps]))
        m["t_end"] = float(np.mean([p["t_end"] for p in ps]))
        means.append(m)
    return means, excluded


def _role(points, role):
    return [p for p in points if p.get("role", "rate") == role]


def _group_of(points):
    out: dict = {}
    for p in points:
        out.setdefault(p.get("group", ""), []).append(p)
    return out


# ---------------------------------------------------------------------------- the fits
def fit_group(ps) -> dict:
    """The hinge fit of one group's replica means (pressure with replica errors), the
    coordination crossing of Z = 3, and where the fit's phi_c sits in the group's grid."""
    from lammpsgran.analysis.transition import crossing, locate_transition
    phi = [p["mean_packing_fraction"] for p in ps]
    tr = locate_transition(phi, [p["mean_pressure"] for p in ps],
                           [p["mean_pressure_err"] for p in ps])
    tr["z_crossing"] = crossing(phi, [p["coordination"] for p in ps], Z_LEVEL)
    p0 = ps[0] if ps else {}
    tr.update(group=p0.get("group", ""), role=p0.get("role", "rate"), mu=_f(p0.get("mu")),
              omega=_f(p0.get("omega")), scene=p0.get("scene", ""),
              grid=(min(phi) if phi else math.nan, max(phi) if phi else math.nan))
    # a phi_c at or beyond the first grid point is only an upper bound: nothing below it
    # was measured unjammed
    tr["at_edge"] = bool(math.isfinite(tr["phi_c"]) and phi and tr["phi_c"] <= min(phi))
    return tr


def fits(means) -> dict:
    """Every group's transition (group name -> :func:`fit_group`), and "rate" (the rate
    groups' means pooled: every wheel speed at the seed's friction)."""
    out = {g: fit_group(ps) for g, ps in _group_of(means).items()}
    rate = _role(means, "rate")
    if rate:
        out["rate"] = fit_group(rate)
        out["rate"]["group"] = "rate (all wheel speeds pooled: meaningful only if rate-independent)"
    return out


def seed_fit(tr, scan_omega) -> dict:
    """The headline transition: the seed friction's group at the friction scan's wheel
    speed (the wheel speeds are not pooled: the pressure depends on the rate here)."""
    return next((t for g, t in tr.items() if g != "rate" and t["role"] == "rate"
                 and t["omega"] == scan_omega), {"phi_c": math.nan, "phi_c_lo": math.nan,
                                                 "phi_c_hi": math.nan, "slope": math.nan,
                                                 "chi2": math.nan, "dof": 0})


def phi_c_vs_mu(means, tr, scan_omega) -> list[dict]:
    """phi_c of the scaled cell at the friction scan's wheel speed, per friction."""
    rows = []
    for g, t in tr.items():
        if g == "rate" or t["role"] == "experiment":
            continue
        if t["role"] == "rate" and t["omega"] != scan_omega:
            continue
        b = t.get("bracket", (math.nan, math.nan))
        rows.append({"mu": t["mu"], "phi_c": t["phi_c"], "phi_c_lo": t["phi_c_lo"],
                     "phi_c_hi": t["phi_c_hi"], "bracket_lo": _f(b[0]), "bracket_hi": _f(b[1]),
                     "omega_rad_s": t["omega"], "group": g,
                     "n_points": t["n"], "grid_lo": t["grid"][0], "grid_hi": t["grid"][1],
                     "upper_bound_only": t["at_edge"]})
    return sorted(rows, key=lambda r: r["mu"])


# ---------------------------------------------------------------------------- figures
def fig_transition(points, tr, fig_dir: Path, scan_omega=None) -> dict:
    """Rate groups' replica means: P and Z against phi, one curve per wheel speed."""
    plt = plt_module()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cols = {}
    for k, (w, ps) in enumerate(_by_rate(points).items()):
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        P, Pe = _arr([p["mean_pressure"] for p in ps]), _arr([p["mean_pressure_err"] for p in ps])
        Z, Ze = _arr([p["coordination"] for p in ps]), _arr([p["coordination_err"] for p in ps])
        a1.errorbar(phi, P, yerr=Pe, fmt="os^D"[k % 4] + "-", ms=5, capsize=3, lw=1,
                    label=f"Omega = {w:g} rad/s")
        a2.errorbar(phi, Z, yerr=Ze, fmt="os^D"[k % 4] + "-", ms=5, capsize=3, lw=1,
                    label=f"Omega = {w:g} rad/s")
        cols.setdefault("group", []).extend([p["group"] for p in ps])
        cols.setdefault("mu", []).extend([p["mu"] for p in ps])
        cols.setdefault("omega_rad_s", []).extend([w] * len(ps))
        cols.setdefault("phi_scene", []).extend([p["phi_nominal"] for p in ps])
        cols.setdefault("phi", []).extend(phi.tolist())
        cols.setdefault("n_replicas", []).extend([p["n_replicas"] for p in ps])
        cols.setdefault("pressure_N_per_m", []).extend(P.tolist())
        cols.setdefault("pressure_err", []).extend(Pe.tolist())
        cols.setdefault("pressure_block_err", []).extend(
            [p["mean_pressure_block_err"] for p in ps])
        cols.setdefault("coordination", []).extend(Z.tolist())
        cols.setdefault("coordination_err", []).extend(Ze.tolist())
        cols.setdefault("rattler_fraction", []).extend(
            _arr([p["rattler_fraction"] for p in ps]).tolist())
        cols.setdefault("inertial_number", []).extend([p["inertial_number"] for p in ps])
    scan = next((p["omega"] for p in points), math.nan)
    fits_by_w = {v["omega"]: v for g, v in tr.items() if g != "rate" and v["role"] == "rate"}
    scan = scan_omega if scan_omega is not None else scan
    phis = _arr([p["mean_packing_fraction"] for p in points])
    for k, (w, ps) in enumerate(_by_rate(points).items()):
        v = fits_by_w.get(w, {"phi_c": math.nan})
        if not math.isfinite(v["phi_c"]):
            continue
        xx = np.linspace(np.nanmin(phis), np.nanmax(phis), 200)
        a1.plot(xx, v["slope"] * np.maximum(0, xx - v["phi_c"]), "-", color=f"C{k}", lw=0.8,
                alpha=0.7, label=f"hinge fit, Omega = {w:g}: phi_c = {v['phi_c']:.4f}")
    t = fits_by_w.get(scan, {"phi_c": math.nan})
    if math.isfinite(t["phi_c"]):
        for ax in (a1, a2):
            ax.axvspan(t["phi_c_lo"], t["phi_c_hi"], color="k", alpha=0.1)
    for ax in (a1, a2):
        ax.axvline(HOWELL_PHI_C, color="r", ls="--", lw=1, label="Howell et al. 1999: 0.776")
        ax.set_xlabel("packing fraction phi (free-disk area / cell area)")
        ax.grid(alpha=0.3)
    a2.axhline(Z_LEVEL, color="0.5", ls=":", lw=1, label="Z = 3 (isostatic, mu -> infinity)")
    a1.set_ylabel("mean pressure P [N/m] (2D; / thickness for Pa)")
    a1.set_yscale("symlog", linthresh=1e-3)
    a1.set_ylim(bottom=0)
    a2.set_ylabel("coordination Z (rattlers excluded)")
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    name = "transition"
    b = t.get("bracket", (math.nan, math.nan))
    per = "; ".join(f"Omega = {v['omega']:g} rad/s: {v['phi_c']:.4f} "
                    f"({v['phi_c_lo']:.4f}-{v['phi_c_hi']:.4f})"
                    for w, v in sorted(fits_by_w.items()) if math.isfinite(v["phi_c"]))
    reading = (f"at Omega = {scan:g} rad/s the mean stress leaves zero at phi_c = "
               f"{t['phi_c']:.4f} (interval {t['phi_c_lo']:.4f}-{t['phi_c_hi']:.4f}; per "
               f"speed: {per}) and rises above 5% of its largest value between phi = "
               f"{_f(b[0]):.3f} and {_f(b[1]):.3f}, against 0.776 in the experiment"
               if math.isfinite(t["phi_c"]) else "no run carries a measurable stress")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: mean pressure of the free disks (contact plus kinetic, "
                        "coarse-grained, averaged over the cell and the steady part of each run, "
                        "then over the replicas; symmetric-log axis) against packing fraction, "
                        "at the seed's friction mu = 0.28, one curve per wheel speed, each with "
                        "its hinge P = a max(0, phi - phi_c) (grey band: the Delta chi^2 "
                        "interval at the friction scan's wheel speed). Right: coordination of the non-rattlers. Error "
                        "bars: standard error over the replicas (independent packings); the "
                        "block errors over time are in the CSV beside them. "
                        f"Reading: {reading}.")}


def fig_friction(means, tr, rows, fig_dir: Path) -> dict:
    """P(phi) for every friction at the scan's wheel speed, and phi_c against mu."""
    plt = plt_module()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cmap = plt.get_cmap("plasma")
    mus = [r["mu"] for r in rows]
    cols = {"mu": [], "phi": [], "pressure_N_per_m": [], "pressure_err": [],
            "n_replicas": []}
    for r in rows:
        ps = sorted(_group_of(means).get(r["group"], []), key=lambda p: p["phi_nominal"])
        c = cmap(mus.index(r["mu"]) / max(1, len(mus) - 1) * 0.85)
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        P, Pe = _arr([p["mean_pressure"] for p in ps]), _arr([p["mean_pressure_err"] for p in ps])
        a1.errorbar(phi, P, yerr=Pe, fmt="o-", ms=4, capsize=2, lw=1, color=c,
                    label=f"mu = {r['mu']:g}")
        t = tr[r["group"]]
        if math.isfinite(t["phi_c"]):
            xx = np.linspace(np.nanmin(phi), np.nanmax(phi), 100)
            a1.plot(xx, t["slope"] * np.maximum(0, xx - t["phi_c"]), "-", color=c, lw=0.7,
                    alpha=0.6)
        cols["mu"] += [r["mu"]] * len(ps)
        cols["phi"] += phi.tolist()
        cols["pressure_N_per_m"] += P.tolist()
        cols["pressure_err"] += Pe.tolist()
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
    a1.set_yscale("symlog", linthresh=1e-3)
    a1.set_ylim(bottom=0)
    a1.set_xlabel("packing fraction phi")
    a1.set_ylabel("mean pressure P [N/m]")
    a1.grid(alpha=0.3)
    if a1.get_legend_handles_labels()[0]:
        a1.legend(fontsize=7)
    ok = [r for r in rows if math.isfinite(r["phi_c"])]
    if ok:
        m = _arr([r["mu"] for r in ok])
        pc = _arr([r["phi_c"] for r in ok])
        lo, hi = _arr([r["phi_c_lo"] for r in ok]), _arr([r["phi_c_hi"] for r in ok])
        a2.errorbar(m, pc, yerr=[pc - lo, hi - pc], fmt="ko-", capsize=3,
                    label="this study (hinge fit, Delta chi^2 interval)")
        for r in ok:
            if r["upper_bound_only"]:
                a2.annotate("upper bound", (r["mu"], r["phi_c"]), fontsize=7,
                            textcoords="offset points", xytext=(4, -10))
    a2.axhline(HOWELL_PHI_C, color="r", ls="--", lw=1,
               label="Howell et al. 1999 (photoelastic disks): 0.776")
    a2.axhline(PUBLISHED_FRICTIONLESS["phi"], color="b", ls=":", lw=1,
               label=f"frictionless 2D bidisperse limit: {PUBLISHED_FRICTIONLESS['phi']} "
                     f"({PUBLISHED_FRICTIONLESS['short']})")
    shown = [(m, v) for m, v in zip(SILBERT_2D["mu"], SILBERT_2D["phi"]) if 0 < m <= 1.5]
    a2.plot([m for m, _ in shown], [v for _, v in shown], "s--", color="tab:green", ms=5,
            lw=0.8, mfc="none",
            label=f"{SILBERT_2D['short']}: 2D disks jammed by decompression")
    a2.set_xlabel("friction coefficient mu")
    a2.set_ylabel("phi_c")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=7)
    name = "friction"
    reading = ("phi_c = " + ", ".join(f"{r['phi_c']:.4f} ({r['phi_c_lo']:.4f}-"
                                       f"{r['phi_c_hi']:.4f}) at mu = {r['mu']:g}"
                                       + (" (upper bound)" if r["upper_bound_only"] else "")
                                       for r in ok) if ok else "no friction has a fit")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: mean pressure against packing fraction for each friction "
                        "coefficient, at one wheel speed, replica means with their standard "
                        "errors, and each hinge fit. Right: the hinge's phi_c against mu with "
                        "its interval, beside the experiment, the frictionless limit and "
                        "Silbert's 2D frictional jamming values (static packings brought to "
                        "zero pressure: a different protocol from a sheared cell; read in a "
                        "transcription of his Table I, the source below). "
                        f"Reading: {reading}.")}


def rate_verdicts(means, tol: float = RATE_TOL) -> list[dict]:
    """Per packing fraction of the rate groups: each faster wheel against the slowest --
    the pressure ratio with its error, and the velocity profiles' median |log ratio| within
    4 d of the wheel (where both exceed 1% of the rim speed) with its median size in error
    bars.  ``agree``: the pressures differ by less than ``tol`` or 2 standard errors, and
    the profiles by less than ``tol`` or 2 error bars."""
    out = []
    rates = _by_rate(_role(means, "rate"))
    speeds = sorted(rates, key=abs)
    if len(speeds) < 2:
        return out
    slow = {p["phi_nominal"]: p for p in rates[speeds[0]]}
    for w in speeds[1:]:
        for p in rates[w]:
            q = slow.get(p["phi_nominal"])
            if q is None:
                continue
            P1, P0 = _f(p["mean_pressure"]), _f(q["mean_pressure"])
            e1, e0 = _f(p["mean_pressure_err"]), _f(q["mean_pressure_err"])
            ratio = P1 / P0 if P0 > 0 else math.nan
            ratio_err = (abs(ratio) * math.hypot(e1 / P1, e0 / P0)
                         if P0 > 0 and P1 > 0 else math.nan)
            x = _arr(p["profile"]["distance_d"])
            v1, v0 = _arr(p["profile"]["v_norm"]), _arr(q["profile"]["v_norm"])
            s1, s0 = _arr(p["profile"]["v_norm_err"]), _arr(q["profile"]["v_norm_err"])
            n = min(v1.size, v0.size)
            band = (x[:n] >= 0.5) & (x[:n] <= 4) & (v1[:n] > 0.01) & (v0[:n] > 0.01)
            if band.any():
                dv = float(np.nanmedian(np.abs(np.log(v1[:n][band] / v0[:n][band]))))
                zv = float(np.nanmedian(np.abs(v1[:n] - v0[:n])[band]
                                        / np.hypot(s1[:n], s0[:n])[band]))
            else:
                dv = zv = math.nan
            p_ok = math.isfinite(ratio) and (abs(ratio - 1) < tol or
                                             abs(ratio - 1) < 2 * ratio_err)
            v_ok = math.isfinite(dv) and (dv < tol or zv < 2)
            out.append({"phi": p["phi_nominal"], "omega_slow": speeds[0], "omega": w,
                        "I_slow": _f(q["inertial_number"]), "I": _f(p["inertial_number"]),
                        "pressure_ratio": ratio, "pressure_ratio_err": ratio_err,
                        "profile_log_diff": dv, "profile_diff_in_errors": zv,
                        "pressure_agrees": bool(p_ok), "profile_agrees": bool(v_ok),
                        "agree": bool(p_ok and v_ok),
                        # agreeing only because the ratio's error is large: |ratio - 1|
                        # beyond tol, inside 2 standard errors (not resolved, not shown equal)
                        "unresolved": bool(p_ok and v_ok and not abs(ratio - 1) < tol)})
    return out


def rate_range(verdicts) -> dict:
    """The range of inertial numbers over which the rate groups are rate-independent: the
    I values (slow and fast runs alike) of every pair that agrees, and the smallest I of a
    faster run that does not; ``n_unresolved`` of the agreeing pairs agree only within their
    (large) errors, their pressures more than ``RATE_TOL`` apart; ``ratio_lo``/``ratio_hi``
    the range of the pressure ratios (faster / slowest)."""
    good = [v for v in verdicts if v["agree"]]
    ratios = [v["pressure_ratio"] for v in verdicts if math.isfinite(v["pressure_ratio"])]
    bad = [v for v in verdicts if not v["agree"] and math.isfinite(v["I"])]
    Is = [x for v in good for x in (v["I_slow"], v["I"]) if math.isfinite(x)]
    return {"I_lo": min(Is) if Is else math.nan, "I_hi": max(Is) if Is else math.nan,
            "phis": sorted({v["phi"] for v in good}),
            "first_fail_I": min((v["I"] for v in bad), default=math.nan),
            "n_agree": len(good), "n_pairs": len(verdicts),
            "n_unresolved": sum(bool(v.get("unresolved")) for v in good),
            "ratio_lo": min(ratios, default=math.nan), "ratio_hi": max(ratios, default=math.nan)}


def fig_inertial(means, verdicts, fig_dir: Path) -> dict:
    """Pressure against the inertial number, one line per packing fraction across the wheel
    speeds; and the pressure relative to the slowest wheel's."""
    plt = plt_module()
    rate = _role(means, "rate")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cmap = plt.get_cmap("viridis")
    phis = sorted({p["phi_nominal"] for p in rate})
    cols = {"phi": [], "omega_rad_s": [], "inertial_number": [], "inertial_number_err": [],
            "gamma_dot_wheel_per_s": [], "pressure_N_per_m": [], "pressure_err": []}
    for phi in phis:
        ps = sorted([p for p in rate if p["phi_nominal"] == phi], key=lambda p: abs(p["omega"]))
        c = cmap(phis.index(phi) / max(1, len(phis) - 1))
        I, Ie = _arr([p["inertial_number"] for p in ps]), _arr([p["inertial_number_err"]
                                                                for p in ps])
        P, Pe = _arr([p["mean_pressure"] for p in ps]), _arr([p["mean_pressure_err"] for p in ps])
        a1.errorbar(I, P, xerr=Ie, yerr=Pe, fmt="o-", color=c, ms=4, capsize=2, lw=1,
                    label=f"phi = {phi:.3f}")
        cols["phi"] += [phi] * len(ps)
        cols["omega_rad_s"] += [p["omega"] for p in ps]
        cols["inertial_number"] += I.tolist()
        cols["inertial_number_err"] += Ie.tolist()
        cols["gamma_dot_wheel_per_s"] += [p["gamma_dot_wheel"] for p in ps]
        cols["pressure_N_per_m"] += P.tolist()
        cols["pressure_err"] += Pe.tolist()
        vs = [v for v in verdicts if v["phi"] == phi]
        if vs:
            a2.errorbar([v["I"] for v in vs], [v["pressure_ratio"] for v in vs],
                        yerr=[v["pressure_ratio_err"] for v in vs], fmt="o-", color=c, ms=4,
                        capsize=2, lw=1)
    from matplotlib.ticker import NullFormatter
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())    # the minor labels overlapped
        ax.set_xlabel("inertial number at the wheel I = gamma_dot d / sqrt(P / rho_2D)")
        ax.grid(alpha=0.3, which="both")
    a1.set_yscale("log")
    a1.set_ylabel("mean pressure P [N/m]")
    a1.legend(fontsize=6.5)
    a2.axhspan(1 - RATE_TOL, 1 + RATE_TOL, color="g", alpha=0.1,
               label=f"within {RATE_TOL:.0%} of the slowest wheel")
    a2.axhline(1, color="k", lw=0.8)
    a2.set_yscale("log")
    a2.set_ylabel("P(Omega) / P(slowest Omega)")
    a2.legend(fontsize=7)
    rr = rate_range(verdicts)
    name = "inertial-number"
    reading = ((f"{rr['n_agree']} of {rr['n_pairs']} (phi, faster wheel) pairs agree with the "
                f"slowest wheel in pressure and profile; they span I = {rr['I_lo']:.2g}-"
                f"{rr['I_hi']:.2g} (phi = {', '.join(f'{v:.3f}' for v in rr['phis'])})"
                if rr["n_agree"] else "no faster wheel agrees with the slowest in both "
                "pressure and profile")
               + (f"; the first disagreement is at I = {rr['first_fail_I']:.2g}"
                  if math.isfinite(rr["first_fail_I"]) else ""))
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: mean pressure against each point's inertial number at the "
                        "wheel (strain rate and pressure of the profile 0.5-2 d from the wheel, "
                        "rho_2D = density x thickness, so P / rho_2D is a squared velocity), "
                        "one line per packing fraction across the wheel speeds; a "
                        "quasi-static (rate-independent) flow keeps P flat as I grows, an "
                        "inertial one has P ~ gamma_dot^2. Right: the pressure of each faster "
                        "wheel over the slowest's at the same phi. Error bars: standard errors "
                        f"over the replicas. Reading: {reading}.")}


def fig_experiment(means, tr, fig_dir: Path, scan_omega) -> dict:
    """The scaled cell and the experiment's own cell side by side: pressure and decay
    length against packing fraction."""
    plt = plt_module()
    exp = sorted(_role(means, "experiment"), key=lambda p: p["phi_nominal"])
    scaled = sorted([p for p in _role(means, "rate") if p["omega"] == scan_omega],
                    key=lambda p: p["phi_nominal"])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cols = {"cell": [], "omega_rad_s": [], "rim_speed_m_s": [], "phi": [],
            "pressure_N_per_m": [], "pressure_err": [], "decay_length_d": [],
            "decay_length_d_err": [], "n_free": [], "n_replicas": []}
    for ps, label, fmt in ((scaled, "scaled cell (built-in couette)", "o-"),
                           (exp, "experiment's cell (couette-howell)", "s-")):
        if not ps:
            continue
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        P, Pe = _arr([p["mean_pressure"] for p in ps]), _arr([p["mean_pressure_err"] for p in ps])
        L, Le = _arr([p["decay_length_d"] for p in ps]), _arr([p["decay_length_d_err"]
                                                               for p in ps])
        t = tr.get(ps[0]["group"], {"phi_c": math.nan})
        lab = label + (f": phi_c = {t['phi_c']:.4f}" if math.isfinite(t["phi_c"]) else "")
        a1.errorbar(phi, P, yerr=Pe, fmt=fmt, ms=5, capsize=3, lw=1, label=lab)
        a2.errorbar(phi, L, yerr=Le, fmt=fmt, ms=5, capsize=3, lw=1, label=label)
        n = len(ps)
        cols["cell"] += [ps[0]["scene"]] * n
        cols["omega_rad_s"] += [p["omega"] for p in ps]
        cols["rim_speed_m_s"] += [p["omega"] * p["inner_radius"] for p in ps]
        cols["phi"] += phi.tolist()
        cols["pressure_N_per_m"] += P.tolist()
        cols["pressure_err"] += Pe.tolist()
        cols["decay_length_d"] += L.tolist()
        cols["decay_length_d_err"] += Le.tolist()
        cols["n_free"] += [p["n_free"] for p in ps]
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
    for ax in (a1, a2):
        ax.axvline(HOWELL_PHI_C, color="r", ls="--", lw=1, label="Howell et al. 1999: 0.776")
        ax.set_xlabel("packing fraction phi")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    a1.set_yscale("symlog", linthresh=1e-3)
    a1.set_ylim(bottom=0)
    a1.set_ylabel("mean pressure P [N/m]")
    a2.set_ylabel("shear-band decay length lambda / d")
    name = "experiment-cell"
    te = tr.get(exp[0]["group"], {"phi_c": math.nan}) if exp else {"phi_c": math.nan}
    reading = (f"the experiment's cell has phi_c = {te['phi_c']:.4f} ({te['phi_c_lo']:.4f}-"
               f"{te['phi_c_hi']:.4f})" if math.isfinite(te["phi_c"]) else
               "the experiment's cell has no hinge fit (too few steady points or no stress)")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("The experiment's own cell (couette-howell: its wheel and ring radii "
                        "and disk sizes, see the scene's description for which are sourced) "
                        "beside the scaled built-in cell, at the same rim speed and friction "
                        "(mu = 0.28): mean pressure (left) and the shear band's decay length "
                        "(right) against packing fraction. Error bars: standard errors over "
                        f"the replicas. Reading: {reading}.")}


def fig_decay(points, fig_dir: Path) -> dict:
    plt = plt_module()
    fig, ax = plt.subplots(figsize=(6.4, 4))
    cols = {}
    for k, (w, ps) in enumerate(_by_rate(points).items()):
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        lam = _arr([p["decay_length_d"] for p in ps])
        le = _arr([p["decay_length_d_err"] for p in ps])
        ax.errorbar(phi, lam, yerr=le, fmt="os^D"[k % 4] + "-", ms=5, capsize=3, lw=1,
                    label=f"Omega = {w:g} rad/s")
        cols.setdefault("omega_rad_s", []).extend([w] * len(ps))
        cols.setdefault("phi", []).extend(phi.tolist())
        cols.setdefault("decay_length_d", []).extend(lam.tolist())
        cols.setdefault("decay_length_d_err", []).extend(le.tolist())
        cols.setdefault("fit_window_lo_d", []).extend([_f(p["fit_window_d"][0]) for p in ps])
        cols.setdefault("fit_window_hi_d", []).extend([_f(p["fit_window_d"][1]) for p in ps])
        cols.setdefault("wheel_slip", []).extend(_arr([p["wheel_slip"] for p in ps]).tolist())
    ax.axvline(HOWELL_PHI_C, color="r", ls="--", lw=1, label="Howell et al.: 0.776")
    ax.set_xlabel("packing fraction phi")
    ax.set_ylabel("shear-band decay length lambda / d")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    lam_all = _arr([p["decay_length_d"] for p in points])
    ok = np.isfinite(lam_all)
    reading = (f"lambda ranges over {np.nanmin(lam_all):.2f}-{np.nanmax(lam_all):.2f} d "
               f"({ok.sum()} of {lam_all.size} runs with a fit)" if ok.any()
               else "no run has a velocity profile above 1% of the wheel speed to fit")
    name = "decay-length"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Decay length of the azimuthal velocity, lambda in mean diameters d, "
                        "from a weighted exponential fit of v_theta / (Omega R_i) from half a "
                        "diameter off the wheel to where it drops below 1% (Veje, Howell & "
                        "Behringer 1999 measured this profile in the experiment). Error bars: "
                        "standard errors over the replicas (the fit of each replica). "
                        f"Reading: {reading}.")}


def fig_profiles(points, fig_dir: Path) -> dict:
    plt = plt_module()
    rates = _by_rate(points)
    phis = sorted({p["phi_nominal"] for p in points})
    ncol = min(4, len(phis))
    nrow = int(math.ceil(len(phis) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.9 * nrow), squeeze=False,
                             sharex=True, sharey=True, layout="constrained")
    cols = {"phi": [], "omega_rad_s": [], "distance_d": [], "v_norm": [], "v_norm_err": []}
    diffs = []
    for ax, phi in zip(axes.flat, phis):
        curves = {}
        for k, (w, ps) in enumerate(rates.items()):
            p = next((q for q in ps if q["phi_nominal"] == phi), None)
            if p is None:
                continue
            x, v, e = (_arr(p["profile"][c]) for c in ("distance_d", "v_norm", "v_norm_err"))
            sub = slice(None, None, 2)
            ax.errorbar(x[sub], v[sub], yerr=e[sub], fmt=".", ms=3, capsize=1, elinewidth=0.6,
                        color=f"C{k}", label=f"Omega = {w:g} rad/s")
            curves[w] = (x, v, e)
            n = x.size
            cols["phi"] += [phi] * n
            cols["omega_rad_s"] += [w] * n
            cols["distance_d"] += x.tolist()
            cols["v_norm"] += v.tolist()
            cols["v_norm_err"] += e.tolist()
        ax.set_yscale("log")
        ax.set_ylim(1e-3, 1.5)
        ax.set_title(f"phi = {phi:.3f}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    for ax in axes.flat[len(phis):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("(r - R_i) / d")
    for ax in axes[:, 0]:
        ax.set_ylabel("v_theta / (Omega R_i)")
    axes.flat[0].legend(fontsize=7)
    name = "rate-independence"
    verdicts = rate_verdicts(points)
    if verdicts:
        reading = "within 4 d of the wheel, each faster wheel's profile against the slowest's " \
            f"(Omega = {verdicts[0]['omega_slow']:g} rad/s) differs by a median of " + ", ".join(
                f"{100 * v['profile_log_diff']:.0f}% ({v['profile_diff_in_errors']:.1f} error "
                f"bars) at phi = {v['phi']:.3f}, Omega = {v['omega']:g}"
                for v in verdicts if math.isfinite(v["profile_log_diff"]))
    else:
        reading = "fewer than two wheel speeds"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Azimuthal velocity normalised by the wheel's rim speed against the "
                        "distance from the wheel, every wheel speed overlaid (replica means), one "
                        "panel per packing fraction; rate independence means the curves "
                        "coincide. Error bars: standard errors over the replicas. "
                        f"Reading: {reading}."), "verdicts": verdicts}


def fig_forces(points, fig_dir: Path) -> dict:
    plt = plt_module()
    rates = _by_rate(points)
    fig, axes = plt.subplots(1, len(rates), figsize=(5.4 * len(rates), 4), squeeze=False,
                             sharey=True, layout="constrained")
    cmap = plt.get_cmap("viridis")
    phis = sorted({p["phi_nominal"] for p in points})
    cols = {"omega_rad_s": [], "phi": [], "f_over_mean": [], "pdf": [], "pdf_err": []}
    tails = []
    skipped = set()
    for ax, (w, ps) in zip(axes[0], rates.items()):
        for p in ps:
            if p.get("n_forces", MIN_FORCES) < MIN_FORCES:
                skipped.add(p["phi_nominal"])
                continue
            c = cmap(phis.index(p["phi_nominal"]) / max(1, len(phis) - 1))
            x, y, e = (_arr(p["forces"][k]) for k in ("force_centers", "pdf", "pdf_err"))
            ok = y > 0
            beta, amp = _f(p["force_tail"]), _f(p["tail_amplitude"])
            ax.errorbar(x[ok], y[ok], yerr=e[ok], fmt="o", ms=3, capsize=1.5, color=c,
                        elinewidth=0.6,
                        label=f"phi = {p['phi_nominal']:.3f}: beta = "
                              f"{_fmt(beta, p['force_tail_err'])}")
            if math.isfinite(beta):
                xx = np.linspace(1, 4, 20)
                ax.plot(xx, amp * np.exp(-beta * xx), "-", color=c, lw=1)
                tails.append((w, p["phi_nominal"], beta, _f(p["force_tail_err"]),
                              _f(p["mean_pressure"])))
            n = x.size
            cols["omega_rad_s"] += [w] * n
            cols["phi"] += [p["phi_nominal"]] * n
            cols["f_over_mean"] += x.tolist()
            cols["pdf"] += y.tolist()
            cols["pdf_err"] += e.tolist()
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 3)
        ax.set_xlabel("normal contact force f / <f>")
        ax.set_title(f"Omega = {w:g} rad/s (lines: exp(-beta f/<f>) fitted on [1, 4])",
                     fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5)
    axes[0, 0].set_ylabel("P(f / <f>)")
    name = "force-distribution"
    jammed = [t for t in tails if math.isfinite(t[4]) and t[4] > 0]
    dense = max(jammed, key=lambda t: t[4]) if jammed else None
    reading = (f"in the most loaded run (phi = {dense[1]:.3f}, Omega = {dense[0]:g} rad/s) "
               f"P(f/<f>) ~ exp(-{dense[2]:.2f} f/<f>) (+- {dense[3]:.2f}); the tails of the "
               f"runs span beta = {min(t[2] for t in tails):.2f}-{max(t[2] for t in tails):.2f}"
               if dense else "no run has enough contacts for a tail fit")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Distribution of the normal contact forces (wall contacts included), "
                        "normalised by each frame's mean, over the steady part of each run, "
                        "with the exponential tail fitted on f/<f> in [1, 4] as the "
                        "photoelastic experiments do (Howell et al. 1999)"
                        + (f"; not drawn: runs with fewer than {MIN_FORCES} contact forces in "
                           f"their window (phi = {', '.join(f'{v:.3f}' for v in sorted(skipped))})"
                           if skipped else "")
                        + f". Error bars: block averages. Reading: {reading}."),
            "tails": tails}


def fig_g2(points, g2, stress_optic, fig_dir: Path) -> dict:
    from lammpsgran.analysis.gsquared import line_fit
    plt = plt_module()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    by_dir = {p["rundir"]: p for p in points}   # run names repeat across groups
    cmap = plt.get_cmap("viridis")
    phis = sorted({by_dir[g["rundir"]]["phi_nominal"] for g in g2}) or [0.0]
    cols = {"run": [], "phi": [], "omega_rad_s": [], "time_s": [], "pressure_N_per_m": [],
            "image_g2": []}
    X, Y = [], []
    for g in g2:
        p = by_dir[g["rundir"]]
        P, G = _arr(g["image_pressure"]), _arr(g["image_g2"])
        c = cmap(phis.index(p["phi_nominal"]) / max(1, len(phis) - 1))
        ax.plot(P, G, "o", color=c, ms=5, alpha=0.85)
        X += P.tolist()
        Y += G.tolist()
        n = P.size
        cols["run"] += [f"{p.get('group', '')}/{g['name']}"] * n
        cols["phi"] += [p["phi_nominal"]] * n
        cols["omega_rad_s"] += [p["omega"]] * n
        cols["time_s"] += _arr(g["times"]).tolist()
        cols["pressure_N_per_m"] += P.tolist()
        cols["image_g2"] += G.tolist()
    a, b, ae, be, r, n = line_fit(X, Y)
    if math.isfinite(a):
        xx = np.linspace(0, np.nanmax(X), 20)
        ax.plot(xx, a * xx + b, "r-", label=f"G^2 = ({a:.3g} +- {ae:.2g}) P + {b:.2g}, r = {r:.3f}")
        ax.legend(fontsize=8)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(min(phis), max(phis)))
    fig.colorbar(sm, ax=ax, label="packing fraction phi")
    ax.set_xlabel("contact pressure of the frame P [N/m]")
    ax.set_ylabel("mean G^2 over the disks' interiors [1/px^2]")
    ax.grid(alpha=0.3)
    name = "gsquared-pressure"
    reading = (f"G^2 rises linearly with the pressure (slope {a:.3g} +- {ae:.2g} per N/m, "
               f"r = {r:.3f} over {n} images)" if math.isfinite(a) else "too few loaded images")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("G^2 (gsquare.m's squared intensity gradient) of synthetic dark-field "
                        "photoelastic images of frames of the steady part of every run, "
                        "against the frame's contact pressure; one stress-optic coefficient "
                        f"for the whole study, C = {stress_optic:.3g} 1/Pa; one replica per "
                        "packing fraction at one wheel speed. An image has no error bar: each "
                        f"point is one frame. Reading: {reading}."),
            "fit": {"slope": a, "slope_err": ae, "intercept": b, "r": r, "n": n}}


def fig_mu(points, fig_dir: Path) -> dict:
    """mu against (R_i/r)^2 and the fluidity decay for the most loaded fraction, both rates."""
    plt = plt_module()
    loaded = [p for p in points if math.isfinite(_f(p["mean_pressure"]))]
    top = max(loaded, key=lambda p: p["mean_pressure"])["phi_nominal"]
    chosen = sorted([p for p in points if p["phi_nominal"] == top], key=lambda p: p["omega"])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cols = {"omega_rad_s": [], "r_m": [], "Ri_over_r_sq": [], "mu": [], "mu_err": [],
            "distance_d": [], "fluidity_per_s": [], "fluidity_err": []}
    notes = []
    for k, p in enumerate(chosen):
        pr = {c: _arr(v) for c, v in p["profile"].items()}
        x, r = pr["distance_d"], pr["r"]
        w_d = p["width"] / p["d_mean"]
        x_max = (p["outer_radius"] - p["inner_radius"]) / p["d_mean"]
        inner = (x >= 3 * w_d) & (x <= x_max - 3 * w_d) & np.isfinite(pr["mu"])
        s2 = (p["inner_radius"] / r) ** 2
        mu, mue = np.abs(pr["mu"]), pr["mu_err"]
        sub = np.flatnonzero(inner)[::2]
        a1.errorbar(s2[sub], mu[sub], yerr=mue[sub], fmt="os"[k % 2], ms=3, capsize=1.5,
                    color=f"C{k}", label=f"Omega = {p['omega']:g} rad/s")
        mu_w = float(np.sum(mu[inner] * s2[inner]) / np.sum(s2[inner] ** 2)) \
            if inner.sum() >= 3 else math.nan
        if math.isfinite(mu_w):
            xx = np.linspace(0, s2[inner].max(), 20)
            a1.plot(xx, mu_w * xx, "-", color=f"C{k}", lw=1,
                    label=f"mu_w (R_i/r)^2, mu_w = {mu_w:.3f}")
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.abs(pr["strain_rate"]) / mu
            ge = np.abs(pr["strain_rate_err"]) / mu
        fl = p["fluidity"]
        lo_w, hi_w = (_f(v) for v in fl["window"])
        shown = (x >= (lo_w if math.isfinite(lo_w) else 3 * w_d)) & \
            (x <= max(hi_w if math.isfinite(hi_w) else 0.0, x_max - 3 * w_d))
        ok = shown & np.isfinite(g) & (g > 0)
        sub = np.flatnonzero(ok)[::2]
        a2.errorbar(x[sub], g[sub], yerr=ge[sub], fmt="os"[k % 2], ms=3, capsize=1.5,
                    color=f"C{k}", label=f"Omega = {p['omega']:g} rad/s")
        xi, xie = _f(fl["xi_d"]), _f(fl["xi_d_err"])
        if math.isfinite(xi):
            lo, hi = fl["window"]
            xx = np.linspace(lo, hi, 30)
            a2.plot(xx, _f(fl["amplitude"]) * np.exp(-xx / xi), "-", color=f"C{k}", lw=1.2,
                    label=f"fit: xi = {xi:.2f} +- {xie:.2f} d")
        notes.append((p["omega"], mu_w, xi, xie,
                      float(np.nanmin(mu[inner])) if inner.any() else math.nan,
                      float(np.nanmax(mu[inner])) if inner.any() else math.nan))
        n = int(inner.sum())
        cols["omega_rad_s"] += [p["omega"]] * n
        cols["r_m"] += r[inner].tolist()
        cols["Ri_over_r_sq"] += s2[inner].tolist()
        cols["mu"] += mu[inner].tolist()
        cols["mu_err"] += mue[inner].tolist()
        cols["distance_d"] += x[inner].tolist()
        cols["fluidity_per_s"] += g[inner].tolist()
        cols["fluidity_err"] += ge[inner].tolist()
        cols.setdefault("fit_window_d", []).extend([f"{lo_w:.3g}-{hi_w:.3g}"] * n)
    a1.set_xlabel("(R_i / r)^2")
    a1.set_ylabel("stress ratio |mu| = |tau| / P")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7)
    a2.set_yscale("log")
    a2.set_xlabel("(r - R_i) / d")
    a2.set_ylabel("fluidity g = |gamma_dot| / |mu| [1/s]")
    a2.grid(alpha=0.3, which="both")
    a2.legend(fontsize=7)
    fig.suptitle(f"phi = {top:.3f} (the most loaded packing fraction)", fontsize=10)
    name = "mu-fluidity"
    parts = []
    for w, mu_w, xi, xie, mlo, mhi in notes:
        parts.append(f"Omega = {w:g} rad/s: mu_w = {mu_w:.3f} (|mu| from {mlo:.2f} to "
                     f"{mhi:.2f} across the cell), fluidity length xi = {_fmt(xi, xie)} d")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: stress ratio against (R_i/r)^2 more than 3 kernel widths from "
                        "either wall; torque balance makes r^2 tau constant, so mu = mu_w "
                        "(R_i/r)^2 where the pressure is uniform (Kamrin & Koval, PRL 108, "
                        "178301 (2012)). Right: the fluidity g = gamma_dot / mu from the "
                        "shear band's fit window outwards, whose decay "
                        "away from the wheel the nonlocal model sets by the cooperativity "
                        "length xi = A d / sqrt|mu - mu_s|; fitted as exp(-x/xi) over the "
                        "shear band's window. Error bars: block averages. Reading: "
                        + "; ".join(parts) + "."), "notes": notes}


def fig_steady(points, fig_dir: Path, all_runs=None) -> dict:
    """Kinetic energy against time of ``points`` (one replica per point); the reading counts
    ``all_runs``."""
    all_runs = points if all_runs is None else all_runs
    plt = plt_module()
    rates = _by_rate(points)
    fig, axes = plt.subplots(1, len(rates), figsize=(5.4 * len(rates), 3.8), squeeze=False,
                             sharey=True, layout="constrained")
    cmap = plt.get_cmap("viridis")
    phis = sorted({p["phi_nominal"] for p in points})
    cols = {"omega_rad_s": [], "phi": [], "time_s": [], "ke_J": []}
    for ax, (w, ps) in zip(axes[0], rates.items()):
        for p in ps:
            c = cmap(phis.index(p["phi_nominal"]) / max(1, len(phis) - 1))
            t, e = _arr(p["energy"]["time"]), _arr(p["energy"]["ke"])
            ax.plot(t, np.maximum(e, 1e-12), color=c, lw=0.8, label=f"phi = {p['phi_nominal']:.3f}")
            ax.axvline(p["t_start"], color=c, ls=":", lw=0.8)
            cols["omega_rad_s"] += [w] * t.size
            cols["phi"] += [p["phi_nominal"]] * t.size
            cols["time_s"] += t.tolist()
            cols["ke_J"] += e.tolist()
        ax.set_yscale("log")
        ax.set_xlabel("time since the wheel started [s]")
        ax.set_title(f"Omega = {w:g} rad/s (dotted: start of the averaging window)",
                     fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6.5)
    axes[0, 0].set_ylabel("kinetic energy of the grains [J]")
    name = "steady-state"
    reached = sum(p["steady_reached"] for p in all_runs)
    starts = [p["t_steady"] for p in all_runs if p["steady_reached"]]
    reading = (f"{reached} of {len(all_runs)} runs of the whole study reach the steady state "
               "before half-way "
               + (f"(at {min(starts):.2g}-{max(starts):.2g} s); " if starts else "; ")
               + "the others are listed on the page and enter no mean or fit")
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Kinetic energy of the grains of the first replica of every point at the "
                        "seed's friction from t = 0 (the wheel starts "
                        "after the settling stage). Steady state: the first block after which "
                        "no block mean leaves the last half's mean by more than 3 times that "
                        "half's block spread, with no significant trend in the last half "
                        "(lammpsgran.analysis.steady). There is no error bar on a time series. "
                        f"Reading: {reading}.")}


# ---------------------------------------------------------------------------- the page
def _table(means) -> list[list[str]]:
    rows = []
    for p in sorted(means, key=lambda p: (ROLE_ORDER.get(p.get("role", "rate"), 9),
                                         p.get("mu", 0), abs(p["omega"]), p["phi_nominal"])):
        rows.append([p.get("role", "rate"), f"{_f(p.get('mu')):g}", f"{p['omega']:.4g}",
                     f"{p['phi_nominal']:.4f}", f"{p['n_replicas']}",
                     _fmt(p["mean_pressure"], p["mean_pressure_err"]),
                     _fmt(p["mean_pressure_block_err"], None, 2),
                     _fmt(p["coordination"], p["coordination_err"]),
                     _fmt(p["decay_length_d"], p["decay_length_d_err"]),
                     _fmt(p["inertial_number"], p["inertial_number_err"], 2),
                     _fmt(p["force_tail"], p["force_tail_err"]),
                     f"{_f(p.get('turns')):.2g}"])
    return rows


TABLE_FIRST = ("run", "group", "role", "scene", "phi_scene", "omega_rad_s", "mu", "seed",
               "steady_reached", "t_steady", "t_start", "t_end", "turns", "n_free", "dt",
               "wall_time")


def _summary_csv(points, path: Path) -> str:
    """The study's table, one row per run (steady or not), every number with its block
    error over time, the inertial number and why a run is left out."""
    keys = SCALARS + ("inertial_number", "gamma_dot_wheel", "pressure_wheel")
    cols = {k: [] for k in TABLE_FIRST}
    for p in sorted(points, key=lambda p: (p.get("group", ""), p["phi_nominal"], p["seed"])):
        row = {"run": p["name"], "group": p.get("group", ""), "role": p.get("role", "rate"),
               "scene": p.get("scene", ""), "phi_scene": p["phi_nominal"],
               "omega_rad_s": p["omega"], "mu": p.get("mu"), "seed": p.get("seed"),
               "steady_reached": bool(p["steady_reached"]), "t_steady": p["t_steady"],
               "t_start": p["t_start"], "t_end": p["t_end"], "turns": p.get("turns"),
               "n_free": p["n_free"], "dt": p.get("dt"), "wall_time": p["wall_time"]}
        for k, v in row.items():
            cols[k].append(v if isinstance(v, (str, bool, int)) else _f(v))
        for k in keys:
            cols.setdefault(k, []).append(_f(p.get(k)))
            if k not in ("inertial_number", "gamma_dot_wheel", "pressure_wheel"):
                cols.setdefault(f"{k}_err", []).append(_f(p.get(f"{k}_err")))
        cols.setdefault("fluidity_length_d", []).append(_f(p["fluidity"]["xi_d"]))
        cols.setdefault("fluidity_length_d_err", []).append(_f(p["fluidity"]["xi_d_err"]))
        cols.setdefault("excluded_because", []).append(
            "" if p["steady_reached"] else p.get("steady", "not steady"))
    return _csv(path, cols)


def _points_csv(means, path: Path) -> str:
    """The replica means of every group (what the fits use), one row per (group, phi)."""
    keys = ("mean_packing_fraction", "mean_pressure", "coordination", "rattler_fraction",
            "decay_length_d", "force_tail", "inertial_number", "wheel_slip")
    cols = {"group": [], "role": [], "scene": [], "mu": [], "omega_rad_s": [], "phi_scene": [],
            "n_replicas": [], "seeds": []}
    for p in sorted(means, key=lambda p: (p["group"], p["phi_nominal"])):
        cols["group"].append(p["group"])
        cols["role"].append(p["role"])
        cols["scene"].append(p.get("scene", ""))
        cols["mu"].append(_f(p["mu"]))
        cols["omega_rad_s"].append(_f(p["omega"]))
        cols["phi_scene"].append(p["phi_nominal"])
        cols["n_replicas"].append(p["n_replicas"])
        cols["seeds"].append(" ".join(str(s) for s in p["seeds"]))
        for k in keys:
            cols.setdefault(k, []).append(_f(p[k]))
            cols.setdefault(f"{k}_err", []).append(_f(p[f"{k}_err"]))
            cols.setdefault(f"{k}_block_err", []).append(_f(p[f"{k}_block_err"]))
    return _csv(path, cols)


ROLE_ORDER = {"rate": 0, "friction": 1, "experiment": 2}


def comparison(means, tr, rows, verdicts, tails, scan_omega) -> list[dict]:
    """Item by item against the experiment: ours (with errors) beside the published value,
    its source, and why they differ.  Only numbers taken from a text read for this study
    are quoted; where the papers' bodies could not be read, the row says so."""
    rate = seed_fit(tr, scan_omega)
    ours_pc = (f"{rate.get('phi_c', math.nan):.4f} ({rate.get('phi_c_lo', math.nan):.4f}-"
               f"{rate.get('phi_c_hi', math.nan):.4f}), mu = 0.28, Omega = {scan_omega:g} rad/s"
               if math.isfinite(rate.get("phi_c", math.nan)) else "no fit")
    exp_fit = next((t for g, t in tr.items() if g != "rate" and t["role"] == "experiment"),
                   None)
    if exp_fit and math.isfinite(exp_fit["phi_c"]):
        ours_pc += (f"; the experiment's cell: {exp_fit['phi_c']:.4f} "
                    f"({exp_fit['phi_c_lo']:.4f}-{exp_fit['phi_c_hi']:.4f})")
    fr = [r for r in rows if math.isfinite(r["phi_c"])]
    near = min(fr, key=lambda r: abs(r["phi_c"] - HOWELL_PHI_C)) if fr else None
    scaled = [p for p in _role(means, "rate") if p["omega"] == scan_omega]
    lam = [(p["phi_nominal"], p["decay_length_d"], p["decay_length_d_err"]) for p in scaled
           if math.isfinite(_f(p["decay_length_d"]))]
    rr = rate_range(verdicts)
    dense = [t for t in tails if math.isfinite(t[2])]
    top = max(dense, key=lambda t: t[4]) if dense else None
    above = [p for p in sorted(scaled, key=lambda p: p["phi_nominal"])
             if math.isfinite(rate.get("phi_c", math.nan)) and p["phi_nominal"] > rate["phi_c"]]
    shape = ("; ".join(f"P({p['phi_nominal']:.3f}) = {_fmt(p['mean_pressure'], p['mean_pressure_err'])}"
                       f" N/m" for p in above[:4]) or "no point above phi_c")
    return [
        {"quantity": "phi_c (where the mean stress leaves zero)", "ours": ours_pc
            + (f"; mu = {near['mu']:g} comes closest: {near['phi_c']:.4f}" if near else ""),
         "published": "0.776; 2D frictional jamming (static, decompressed): "
                      + ", ".join(f"{v:.3f} at mu = {m:g}" for m, v in
                                  zip(SILBERT_2D["mu"], SILBERT_2D["phi"])
                                  if m in (0.1, 0.5, 1.0)),
         "source": "Howell, Behringer & Veje, PRL 82, 5241 (1999), abstract (gamma_c ~ "
                   "0.776); Silbert, Soft Matter 6, 2918 (2010), Table I, 2D row, as "
                   "transcribed (see the table of published values)",
         "why": "friction and preparation set phi_c (see the friction figure: a higher mu jams "
                "looser); the disks here are soft linear springs without the experiment's "
                "basal friction, and the packing is made at rest, not by shearing"},
        {"quantity": "the shape of the stress rise above phi_c",
         "ours": f"hinge slope {rate.get('slope', math.nan):.3g} N/m per unit phi, "
                 f"chi^2 = {rate.get('chi2', math.nan):.3g} for {rate.get('dof', 0)} dof; "
                 + shape,
         "published": "a continuous rise with the mean stress as order parameter (the "
                      "fitted form is in the paper's body, which could not be read here)",
         "source": "Howell, Behringer & Veje (1999), abstract",
         "why": "a linear-spring law gives P ~ (phi - phi_c) near onset; the photoelastic "
                "disks' Hertz-like contacts and the experiment's compressibility near "
                "gamma_c make the rise's form differ"},
        {"quantity": "shear band: decay length of v_theta, in mean diameters",
         "ours": ", ".join(f"{_fmt(l, e)} d at phi = {phi:.3f}" for phi, l, e in lam)
                 or "no fit",
         "published": "the experiment's own number is in Veje, Howell & Behringer's body, "
                      "which could not be read for this study; Couette shear bands in "
                      "general: 'a typical thickness of five to ten grain diameters'",
         "source": "Veje, Howell & Behringer, PRE 59, 739 (1999) (not read); Fenistein, van "
                   "de Meent & van Hecke, cond-mat/0310409, introduction (citing Howell et "
                   "al. among the Couette cells)",
         "why": "the wheel's roughness (here a ring of ghost disks) and the cell's width "
                "(12 d here, wider in the experiment) set how far the band reaches"},
        {"quantity": "rate independence",
         "ours": (f"{rr['n_agree']} of {rr['n_pairs']} (phi, faster wheel) pairs agree with "
                  f"the slowest wheel within {RATE_TOL:.0%} or 2 standard errors in pressure "
                  "and profile"
                  + (f", over I = {rr['I_lo']:.2g}-{rr['I_hi']:.2g}" if rr["n_agree"] else "")
                  + (f" ({rr['n_unresolved']} of them only within their large errors, their "
                     f"pressures more than {RATE_TOL:.0%} apart: not resolved, not shown "
                     "equal)" if rr.get("n_unresolved") else "")
                  + (f"; pressure ratios faster / slowest wheel {rr['ratio_lo']:.2g}-"
                     f"{rr['ratio_hi']:.3g}" if math.isfinite(rr.get("ratio_lo", math.nan))
                     else "")
                  + (f"; disagreement from I = {rr['first_fail_I']:.2g}"
                     if math.isfinite(rr["first_fail_I"]) else "")),
         "published": "the stress grows linearly in ln(shear rate) in slowly sheared "
                      "granular systems (weak, not none)",
         "source": "Behringer, Bi, Chakraborty, Henkes & Hartley, arXiv:0810.4891 "
                   "(abstract, on the Duke Couette experiments)",
         "why": "rate independence needs I << 1 (quasi-static); near phi_c our soft cell's "
                "pressure is so small that even the slowest wheel gives I of order 0.1 "
                "(I = gamma_dot d / sqrt(P / rho_2D) grows as P -> 0), where the stress grows "
                "with the rate; the experiment's own I is not computed here (its pressures "
                "and rates are in the papers' bodies, which could not be read)"},
        {"quantity": "force distribution's tail: P(f/<f>) ~ exp(-beta f/<f>) on [1, 4]",
         "ours": (f"beta = {_fmt(top[2], top[3])} in the most loaded point (phi = {top[1]:.3f}, "
                  f"Omega = {top[0]:g} rad/s); the points span beta = "
                  f"{min(t[2] for t in dense):.2f}-{max(t[2] for t in dense):.2f}"
                  if top else "no tail fit"),
         "published": "the force distributions change as gamma -> gamma_c (no number in the "
                      "abstract); for comparison, a static 3D bead pack: beta = 1.8",
         "source": "Howell et al. (1999), abstract; Lovoll, Maloy & Flekkoy, PRE 60 (5), Nov 1999 "
                   "(1999), abstract (a different, static 3D system)",
         "why": "the tail depends on how far above phi_c and on the friction and the law; "
                "the experiment measured forces photoelastically on a subset of disks"},
    ]


def _empty_report(study: dict, out: Path, fig_dir: Path) -> Path:
    """The page of a study with no finished run yet: what it asks for and what is not done."""
    from lammpsgran._version import __version__
    from lammpsgran.jinja import render
    missing = study.get("missing", [])
    expected = study.get("expected", len(missing))
    for name in ("table", "transition"):
        _csv(fig_dir / f"{name}.csv", {k: [] for k in TABLE_FIRST})
    _csv(fig_dir / "phi-c-vs-mu.csv", {k: [] for k in ("mu", "phi_c", "phi_c_lo", "phi_c_hi")})
    write_json(out / "study.json", {**study, "fits": {}, "phi_c_vs_mu": [], "excluded": []})
    wall = wall_time(study.get("sessions", []), study.get("timing", {}))
    facts = [("done", f"0 of {expected} runs finished"), ("wall time", wall["sentence"])]
    page = out / "report.html"
    page.write_text(render("couette_study.html.j2", version=__version__, facts=facts,
                           header=[], rows=[], table_csv="figures/table.csv",
                           points_csv="figures/table.csv", figures=[], comparison=[],
                           excluded=[], missing=missing, published=PUBLISHED_JAMMING,
                           phi_c_rows=[], frictionless=PUBLISHED_FRICTIONLESS,
                           howell=HOWELL_PHI_C, not_done=not_done_rows(missing),
                           expected=expected))
    return page


def wall_time(sessions: list, timing: dict) -> dict:
    """The study's wall time from its sessions (``sessions.json``: a study stopped and
    resumed is the sum of its sessions) and its split: runs, the continued runs that were
    not steady, analyses, G^2, report.
    Without sessions, this invocation's ``timing``."""
    rows = sessions or [timing]
    parts = {k: sum(_f(r.get(k)) for r in rows if math.isfinite(_f(r.get(k))))
             for k in ("runs_s", "extend_s", "analysis_s", "g2_s", "report_s")}
    total = sum(_f(r.get("total_s")) for r in rows if math.isfinite(_f(r.get("total_s"))))
    cluster = next((r.get("cluster") for r in rows if r.get("cluster")), "?")
    n = len(rows)
    sentence = (f"{total / 60:.1f} min for the whole study on {cluster} ({n} session"
                f"{'s' if n != 1 else ''}: a stopped study resumed where it stopped): runs "
                f"{parts['runs_s'] / 60:.1f} min"
                + (f", continuing runs not steady {parts['extend_s'] / 60:.1f} min"
                   if parts["extend_s"] else "")
                + f", analyses {parts['analysis_s']:.0f} s, G^2 "
                f"{parts['g2_s']:.0f} s, report {parts['report_s']:.0f} s")
    return {"total_s": total, **parts, "sessions": n, "cluster": cluster,
            "sentence": sentence}


def extended_sentence(points, groups) -> str:
    """How many runs were continued (run longer than their group's length) and how many of
    them are steady now."""
    length = {g["name"]: g["duration"] for g in groups}
    longer = [p for p in points if p.get("group") in length
              and _f(p.get("duration")) > 1.01 * length[p["group"]]]
    if not longer:
        return "none needed it"
    steady = sum(bool(p["steady_reached"]) for p in longer)
    turns = sorted({f"{_f(p.get('turns')):.2g}" for p in longer}, key=float)
    return (f"{len(longer)} run{'s' if len(longer) != 1 else ''} continued, to "
            f"{' or '.join(turns)} wheel turns; {steady} of them steady after it")


def write_report(study: dict, out) -> Path:
    """Figures, CSVs, ``study.json`` and ``report.html`` of a finished study into ``out``."""
    from lammpsgran._version import __version__
    from lammpsgran.jinja import render
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    points = study["points"]
    spec, timing = study["spec"], study["timing"]
    if not points:
        return _empty_report(study, out, fig_dir)
    scan_omega = spec.get("scan_omega")
    means, excluded = replica_means(points)
    tr = fits(means)
    rows = phi_c_vs_mu(means, tr, scan_omega)
    rate_means = _role(means, "rate")
    verdicts = rate_verdicts(rate_means)
    rate_runs = _role(points, "rate")
    first = [p for p in rate_runs
             if p["seed"] == min(q["seed"] for q in rate_runs if q["group"] == p["group"])]
    # a stopped study may have no steady point of a kind yet: its figures are left out (the
    # page's 'Not done' and 'Runs left out' say why), the others drawn
    has_exp = bool(_role(means, "experiment")) or any(p["omega"] == scan_omega
                                                      for p in rate_means)
    drawn = [(bool(rate_means), lambda: fig_transition(rate_means, tr, fig_dir, scan_omega)),
             (bool(rows), lambda: fig_friction(means, tr, rows, fig_dir)),
             (bool(rate_means), lambda: fig_inertial(means, verdicts, fig_dir)),
             (bool(rate_means), lambda: fig_profiles(rate_means, fig_dir)),
             (has_exp, lambda: fig_experiment(means, tr, fig_dir, scan_omega)),
             (bool(rate_means), lambda: fig_decay(rate_means, fig_dir)),
             (bool(rate_means), lambda: fig_forces(rate_means, fig_dir)),
             (bool(study["g2"]), lambda: fig_g2(points, study["g2"], study["stress_optic"],
                                                 fig_dir)),
             (bool(rate_means), lambda: fig_mu(rate_means, fig_dir)),
             (bool(first), lambda: fig_steady(first, fig_dir, points))]
    figs = [draw() for ok, draw in drawn if ok]
    extras = {f["src"]: {k: v for k, v in f.items() if k not in ("src", "csv", "caption")}
              for f in figs}
    tails = extras.get("force-distribution.png", {}).get("tails", [])
    comp = comparison(means, tr, rows, verdicts, tails, scan_omega)
    table_csv = _summary_csv(points, fig_dir / "table.csv")
    points_csv = _points_csv(means, fig_dir / "points.csv")
    _csv(fig_dir / "phi-c-vs-mu.csv", {k: [r[k] for r in rows] for k in (
        "mu", "phi_c", "phi_c_lo", "phi_c_hi", "bracket_lo", "bracket_hi", "omega_rad_s",
        "n_points", "grid_lo",
        "grid_hi", "upper_bound_only", "group")} if rows else
        {k: [] for k in ("mu", "phi_c", "phi_c_lo", "phi_c_hi")})
    fit_rows = [t for g, t in tr.items()]
    _csv(fig_dir / "fits.csv", {
        "group": [t["group"] for t in fit_rows], "role": [t["role"] for t in fit_rows],
        "mu": [t["mu"] for t in fit_rows], "omega_rad_s": [t["omega"] for t in fit_rows],
        "phi_c": [t["phi_c"] for t in fit_rows], "phi_c_lo": [t["phi_c_lo"] for t in fit_rows],
        "phi_c_hi": [t["phi_c_hi"] for t in fit_rows],
        "slope_N_per_m": [t["slope"] for t in fit_rows], "chi2": [t["chi2"] for t in fit_rows],
        "dof": [t["dof"] for t in fit_rows], "n_points": [t["n"] for t in fit_rows],
        "z_crossing": [t["z_crossing"] for t in fit_rows],
        "upper_bound_only": [t["at_edge"] for t in fit_rows]})
    _csv(fig_dir / "rate-verdicts.csv", {k: [v[k] for v in verdicts] for k in (
        verdicts[0] if verdicts else {"phi": 0})})
    study = {**study, "fits": tr, "phi_c_vs_mu": rows, "rate_verdicts": verdicts,
             "rate_range": rate_range(verdicts), "comparison": comp, "figures": extras,
             "excluded": [{"run": p["name"], "group": p.get("group", ""),
                           "why": p.get("steady", "")} for p in excluded]}
    p0 = points[0]
    groups = study.get("groups", [])
    t = seed_fit(tr, scan_omega)
    per_speed = "; ".join(f"Omega = {v['omega']:g}: {v['phi_c']:.4f} ({v['phi_c_lo']:.4f}-"
                          f"{v['phi_c_hi']:.4f})" for g, v in sorted(tr.items(), key=lambda kv:
                                                                     _f(kv[1]["omega"]))
                          if g != "rate" and v["role"] == "rate" and math.isfinite(v["phi_c"]))
    n_free = {}
    for p in points:
        n_free.setdefault(p.get("scene", ""), set()).add(p["n_free"])
    wr = timing.get("worker_run_s", {})
    total_w = sum(wr.values()) or math.nan
    missing = study.get("missing", [])
    expected = study.get("expected", len(points) + len(missing))
    wall = wall_time(study.get("sessions", []), timing)
    dts = {}
    for p in points:     # one line per (cell, dt): the rule's text names a run's disk count
        dts.setdefault((p.get("scene", ""), f"{p['dt']:.4g}"), p.get("dt_rule", ""))
    facts = [
        ("cells", "; ".join(f"{s}: {min(v)}-{max(v)} free disks" for s, v in n_free.items())
         + f"; scaled cell R_i = {p0['inner_radius']:g} m, R_o = {p0['outer_radius']:g} m"),
        ("groups", "; ".join(f"{g['name']}: {len(g['fractions'])} packing fractions x "
                             f"{g['seeds']} replicas, {g['duration']:.3g} s each"
                             for g in groups)),
        ("run length", (f"{spec['turns']:g} wheel turns per run (Omega t_end = "
                        f"{2 * spec['turns']:g} pi), from a settled start"
                        if spec.get("turns") else f"{spec.get('duration')} s per run "
                        "(fixed, not turns)")
                       + (f"; a run not steady is continued from its last checkpoint by its "
                          f"own length, up to {spec['extend']} time"
                          f"{'s' if spec['extend'] != 1 else ''} "
                          f"({extended_sentence(points, groups)})"
                          if spec.get("extend") else "")),
        ("time step", "; ".join(f"{s}: dt = {dt} s ({rule or 'given'})"
                                for (s, dt), rule in sorted(dts.items()))),
        ("replicas", "independent packings (particles.seed); a point is the mean of its "
                     "steady replicas, its error their standard error; block errors beside"),
        ("excluded", (f"{len(excluded)} of {len(points)} runs not steady by the criterion "
                      "(listed below)") if excluded else f"none: all {len(points)} runs "
                                                            "steady by the criterion"),
        ("done", (f"all {expected} runs finished" if not missing else
                  f"{len(points)} of {expected} runs finished; {len(missing)} not (listed in "
                  "'Not done' below: they enter no mean, fit or figure)")),
        ("wall time", wall["sentence"] + "; worker time in the runs by group kind: " + ", ".join(
            f"{k} {v:.0f} s ({v / total_w:.0%})" for k, v in wr.items() if v)),
        ("transition", (f"hinge fit to the replica means at mu = 0.28, Omega = {scan_omega:g} "
                        f"rad/s: phi_c = {t['phi_c']:.4f} ({t['phi_c_lo']:.4f}-"
                        f"{t['phi_c_hi']:.4f}, chi^2 = {t['chi2']:.3g} for {t['dof']} dof); per "
                        f"wheel speed: {per_speed}"
                        if math.isfinite(t["phi_c"]) else "no stress rise in the grid")),
        ("phi_c(mu)", ", ".join(f"mu = {r['mu']:g}: {r['phi_c']:.4f} ({r['phi_c_lo']:.4f}-"
                                f"{r['phi_c_hi']:.4f})" + (" upper bound" if
                                                           r["upper_bound_only"] else "")
                                for r in rows) or "no friction scan"),
    ]
    write_json(out / "study.json", study)
    html = render("couette_study.html.j2", version=__version__, facts=facts,
                  header=["role", "mu", "Omega [rad/s]", "phi (scene)", "replicas",
                          "P [N/m]", "P block err", "Z", "lambda / d", "I (wheel)",
                          "force tail beta", "turns"],
                  rows=_table(means), table_csv=f"figures/{table_csv}",
                  points_csv=f"figures/{points_csv}",
                  figures=[{"src": f"figures/{f['src']}", "csv": f"figures/{f['csv']}",
                            "caption": f["caption"]} for f in figs],
                  comparison=comp, excluded=study["excluded"], missing=missing,
                  published=PUBLISHED_JAMMING,
                  phi_c_rows=[[f"{r['mu']:g}", f"{r['phi_c']:.4f}",
                               f"{r['phi_c_lo']:.4f}-{r['phi_c_hi']:.4f}",
                               f"{r['bracket_lo']:.3f}-{r['bracket_hi']:.3f}",
                               f"{r['grid_lo']:.3f}-{r['grid_hi']:.3f}",
                               "yes" if r["upper_bound_only"] else ""] for r in rows],
                  frictionless=PUBLISHED_FRICTIONLESS, howell=HOWELL_PHI_C,
                  not_done=not_done_rows(missing), expected=expected)
    page = out / "report.html"
    page.write_text(html)
    return page


def rewrite_report(out) -> Path:
    """Rewrite the figures and ``report.html`` of a finished study from its ``study.json``
    (no run, no analysis): after a change to the report only."""
    path = Path(out) / "study.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no study here (run `lammpsgran study couette --out "
                                f"{out}` first)")
    study = json.loads(path.read_text())
    return write_report({k: v for k, v in study.items() if k not in ("fits", "figures")}, out)


def not_done_rows(missing) -> list[list[str]]:
    """The page's 'Not done' table: one row per run the study asked for and does not have."""
    return [[m["group"], f"{_f(m.get('mu')):g}", f"{_f(m.get('omega')):.4g}",
             f"{_f(m.get('phi')):g}", str(m.get("seed", "")), m.get("state", ""),
             str(m.get("message", ""))[:160]] for m in missing]

