"""The Couette study's page: a view of its results, nothing computed here.

:func:`write_report` takes the results of :func:`lammpsgran.studies.couette.results.compute`
(``study.json``) and writes ``report.html`` (``templates/couette_study.html.j2``),
``figures/*.png`` with a CSV of each beside it, and the tables ``figures/table.csv`` (one
row per run), ``points.csv``, ``transition.csv``, ``transitions.csv``, ``phi-c-vs-mu.csv``,
``phi-c-vs-omega.csv``, ``rate-exponents.csv`` and ``regimes.csv``.  Every number on the page
is one of the results, formatted; each figure has axis labels with units, error bars from
the replicas and a caption ending in a one-line reading of what it shows.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lammpsgran.plotting import pyplot, save_figure, write_columns_csv
from lammpsgran.studies.couette.results import _arr, _f  # the results' own readers

DPI = 110
_csv = write_columns_csv
MARKERS = "os^Dv<>p"


def _save(fig, path) -> str:
    return save_figure(fig, path, dpi=DPI)


def _fmt(v, e=None, digits=3) -> str:
    v = _f(v)
    if not math.isfinite(v):
        return "-"
    s = f"{v:.{digits}g}"
    if e is not None and math.isfinite(_f(e)):
        s += f" ± {_f(e):.2g}"
    return s


def _iv(lo, hi, digits=4) -> str:
    lo, hi = _f(lo), _f(hi)
    return f"{lo:.{digits}f}-{hi:.{digits}f}" if math.isfinite(lo) and math.isfinite(hi) \
        else "-"


def _n_iv(n, lo, hi) -> str:
    """An exponent with its 95% interval, or why it has none."""
    if not math.isfinite(_f(n)):
        return "-"
    if math.isfinite(_f(lo)) and math.isfinite(_f(hi)):
        return f"{_f(n):.2f} [{_f(lo):.2f}, {_f(hi):.2f}]"
    return f"{_f(n):.2f} (no interval: a speed with one replica)"


def _bracket(r) -> str:
    """A transition's bracket, or the side it has."""
    lo, hi = _f(r.get("bracket_lo")), _f(r.get("bracket_hi"))
    if math.isfinite(lo) and math.isfinite(hi):
        return _iv(lo, hi)
    if math.isfinite(lo):
        return f"above {lo:.4f} (no fraction significantly above the level)"
    if math.isfinite(hi):
        return f"below {hi:.4f} (no fraction significantly below the level)"
    return "-"


def _by_omega(points, role="rate"):
    ws = sorted({p["omega"] for p in points if p.get("role") == role})
    return {w: sorted([p for p in points if p.get("role") == role and p["omega"] == w],
                      key=lambda p: p["phi_nominal"]) for w in ws}


def _group(points, name):
    return sorted([p for p in points if p.get("group") == name],
                  key=lambda p: p["phi_nominal"])


def _pkn(p):
    """(mean, lower, upper) of P / k_n from the replicas' log-space mean and standard
    error (the bar is one standard error either way)."""
    lg = p["log10_pkn"]
    m, se = _f(lg["mean"]), _f(lg["se"])
    if not math.isfinite(m):
        return math.nan, math.nan, math.nan
    se = se if math.isfinite(se) else 0.0
    return 10 ** m, 10 ** m - 10 ** (m - se), 10 ** (m + se) - 10 ** m


def _phi_c_label(r) -> str:
    if math.isfinite(_f(r.get("phi_c"))):
        return f"{r['phi_c']:.4f}"
    return {"above": "below the grid", "below": "above the grid"}.get(r.get("side"), "none")


# ----------------------------------------------------------------------------- figures
def fig_transition(res, fig_dir: Path) -> dict:
    """The seed friction at every wheel speed: P / k_n and Z against phi, the criterion's
    level and each speed's crossing."""
    plt = pyplot()
    level = res["constants"]["level"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.5, 4.4), layout="constrained")
    cols = {k: [] for k in ("omega_rad_s", "phi_scene", "phi", "n_replicas", "p_over_kn",
                            "p_over_kn_lo", "p_over_kn_hi", "coordination",
                            "coordination_err")}
    rows = {r["omega_rad_s"]: r for r in res["phi_c_vs_omega"]}
    cmap = plt.get_cmap("viridis")
    speeds = list(_by_omega(res["points"]))
    for k, (w, ps) in enumerate(_by_omega(res["points"]).items()):
        c = cmap(k / max(1, len(speeds) - 1) * 0.9)
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        y = np.array([_pkn(p) for p in ps])
        Z, Ze = _arr([p["coordination"] for p in ps]), _arr([p["coordination_err"] for p in ps])
        r = rows.get(w, {})
        a1.errorbar(phi, y[:, 0], yerr=[y[:, 1], y[:, 2]], fmt=MARKERS[k % 8] + "-", ms=5,
                    capsize=3, lw=1, color=c,
                    label=f"Omega = {w:g} rad/s: phi_c {_phi_c_label(r)}")
        a2.errorbar(phi, Z, yerr=Ze, fmt=MARKERS[k % 8] + "-", ms=5, capsize=3, lw=1, color=c,
                    label=f"Omega = {w:g} rad/s")
        if math.isfinite(_f(r.get("phi_c_lo"))):
            a1.plot([r["phi_c_lo"], r["phi_c_hi"]], [level, level], "-", color=c, lw=5,
                    alpha=0.35, solid_capstyle="butt")
        cols["omega_rad_s"] += [w] * len(ps)
        cols["phi_scene"] += [p["phi_nominal"] for p in ps]
        cols["phi"] += phi.tolist()
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
        cols["p_over_kn"] += y[:, 0].tolist()
        cols["p_over_kn_lo"] += (y[:, 0] - y[:, 1]).tolist()
        cols["p_over_kn_hi"] += (y[:, 0] + y[:, 2]).tolist()
        cols["coordination"] += Z.tolist()
        cols["coordination_err"] += Ze.tolist()
    a1.axhline(level, color="k", ls=":", lw=1, label=f"the criterion: P / k_n = {level:g}")
    h = res["constants"]["howell_phi_c"]
    for ax in (a1, a2):
        ax.axvline(h, color="r", ls="--", lw=1, label=f"Howell et al. 1999: {h}")
        ax.set_xlabel("packing fraction phi (free-disk area / cell area)")
        ax.grid(alpha=0.3, which="both")
    a2.axhline(res["constants"]["z_level"], color="0.5", ls=":", lw=1,
               label="Z = 3 (isostatic, mu -> infinity)")
    a1.set_yscale("log")
    a1.set_ylabel("P / k_n (2D pressure over the normal stiffness)")
    a2.set_ylabel("coordination Z (rattlers excluded)")
    a1.legend(fontsize=6.5)
    a2.legend(fontsize=6.5)
    sl = res["slow_limit"]
    reading = ("per wheel speed, phi_c = " + "; ".join(
        f"{r['omega_rad_s']:g} rad/s: {_phi_c_label(r)}"
        + (f" ({_iv(r['phi_c_lo'], r['phi_c_hi'])})" if math.isfinite(_f(r["phi_c_lo"]))
           else "") for r in res["phi_c_vs_omega"])
        + ("; the slow-wheel limit is reached" if sl["reached"] else
           "; the slow-wheel limit is not reached"))
    name = "transition"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: the dimensionless pressure P / k_n of the free disks (contact "
                        "plus kinetic, over the cell and the averaging window of each run; "
                        "geometric mean of the replicas, bars one standard error of the log) "
                        "against packing fraction at the seed's friction mu = 0.28, one "
                        "curve per wheel speed, with the transition's criterion P / k_n = "
                        f"{level:g} (dotted) and each speed's 95% interval of its crossing "
                        "(thick band). Right: coordination of the non-rattlers (replicas' "
                        f"standard errors). Reading: {reading}.")}


def fig_friction(res, fig_dir: Path) -> dict:
    """P / k_n against phi for every friction at the scan's wheel speed; phi_c against mu."""
    plt = pyplot()
    level = res["constants"]["level"]
    rows = res["phi_c_vs_mu"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.5, 4.4), layout="constrained")
    cmap = plt.get_cmap("plasma")
    mus = [r["mu"] for r in rows]
    cols = {k: [] for k in ("mu", "phi", "p_over_kn", "p_over_kn_lo", "p_over_kn_hi",
                            "n_replicas", "wheel_slip")}
    for r in rows:
        ps = _group(res["points"], r["group"])
        c = cmap(mus.index(r["mu"]) / max(1, len(mus) - 1) * 0.85)
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        y = np.array([_pkn(p) for p in ps]) if ps else np.zeros((0, 3))
        a1.errorbar(phi, y[:, 0], yerr=[y[:, 1], y[:, 2]], fmt="o-", ms=4, capsize=2, lw=1,
                    color=c, label=f"mu = {r['mu']:g}: phi_c {_phi_c_label(r)}")
        cols["mu"] += [r["mu"]] * len(ps)
        cols["phi"] += phi.tolist()
        cols["p_over_kn"] += y[:, 0].tolist()
        cols["p_over_kn_lo"] += (y[:, 0] - y[:, 1]).tolist()
        cols["p_over_kn_hi"] += (y[:, 0] + y[:, 2]).tolist()
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
        cols["wheel_slip"] += [p["wheel_slip"] for p in ps]
    a1.axhline(level, color="k", ls=":", lw=1, label=f"P / k_n = {level:g}")
    a1.set_yscale("log")
    a1.set_xlabel("packing fraction phi")
    a1.set_ylabel("P / k_n")
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=6.5)
    ok = [r for r in rows if math.isfinite(_f(r["phi_c"]))]
    if ok:
        m = _arr([r["mu"] for r in ok])
        pc = _arr([r["phi_c"] for r in ok])
        lo, hi = _arr([r["phi_c_lo"] for r in ok]), _arr([r["phi_c_hi"] for r in ok])
        yerr = np.array([np.where(np.isfinite(lo), pc - lo, 0), np.where(np.isfinite(hi),
                                                                          hi - pc, 0)])
        a2.errorbar(m, pc, yerr=yerr, fmt="ko-", capsize=3, zorder=3,
                    label=f"this study: P / k_n = {level:g}, 95% interval")
        bl, bh = _arr([r["bracket_lo"] for r in ok]), _arr([r["bracket_hi"] for r in ok])
        for x, a, b in zip(m, bl, bh):
            if math.isfinite(a) and math.isfinite(b):
                a2.plot([x, x], [a, b], "-", color="0.6", lw=6, alpha=0.5, zorder=1)
        a2.plot([], [], "-", color="0.6", lw=6, alpha=0.5,
                label="bracket: grid fractions significantly below and above")
    pub = res["published"]
    h = res["constants"]["howell_phi_c"]
    a2.axhline(h, color="r", ls="--", lw=1, label=f"Howell et al. 1999 (photoelastic disks): {h}")
    a2.axhline(pub["frictionless"]["phi"], color="b", ls=":", lw=1,
               label=f"frictionless 2D bidisperse: {pub['frictionless']['phi']} "
                     f"({pub['frictionless']['short']})")
    sil = pub["silbert_2d"]
    shown = [(mm, v) for mm, v in zip(sil["mu"], sil["phi"]) if 0 < mm <= 1.5]
    a2.plot([mm for mm, _ in shown], [v for _, v in shown], "s--", color="tab:green", ms=5,
            lw=0.8, mfc="none", label=f"{sil['short']}: static, decompressed")
    a2.set_xlabel("friction coefficient of the grains mu "
                  f"(walls: {res['spec']['wall_mu']:g})")
    a2.set_ylabel("phi_c")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=6.5)
    reading = ("phi_c = " + ", ".join(f"{_phi_c_label(r)} at mu = {r['mu']:g}"
                                      + ("" if r["bracketed"] else " (not bracketed)")
                                      for r in rows)) if rows else "no friction scan"
    name = "friction"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: P / k_n against packing fraction for each friction coefficient "
                        f"of the grains at {res['spec']['scan_omega']:g} rad/s, the walls' "
                        f"friction held at {res['spec']['wall_mu']:g} (geometric replica "
                        "means, one standard error of the log). Right: the crossing of "
                        f"P / k_n = {level:g} against mu with its 95% interval and its "
                        "bracket, beside the experiment, the frictionless limit and Silbert's "
                        "2D frictional jamming values (static packings brought to zero "
                        "pressure: another protocol; read in a transcription of his Table "
                        f"I). Reading: {reading}.")}


def fig_rate(res, fig_dir: Path) -> dict:
    """P against Omega per packing fraction (seed friction), and the local exponents."""
    plt = pyplot()
    rate = [p for p in res["points"] if p["role"] == "rate"]
    phis = sorted({p["phi_nominal"] for p in rate})
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.5, 4.4), layout="constrained")
    cmap = plt.get_cmap("viridis")
    cols = {k: [] for k in ("phi_scene", "omega_rad_s", "p_over_kn", "p_over_kn_lo",
                            "p_over_kn_hi", "n_replicas")}
    for phi in phis:
        ps = sorted([p for p in rate if p["phi_nominal"] == phi], key=lambda p: p["omega"])
        c = cmap(phis.index(phi) / max(1, len(phis) - 1))
        w = _arr([p["omega"] for p in ps])
        y = np.array([_pkn(p) for p in ps])
        a1.errorbar(w, y[:, 0], yerr=[y[:, 1], y[:, 2]], fmt="o-", color=c, ms=4, capsize=2,
                    lw=1, label=f"phi = {phi:g}")
        cols["phi_scene"] += [phi] * len(ps)
        cols["omega_rad_s"] += w.tolist()
        cols["p_over_kn"] += y[:, 0].tolist()
        cols["p_over_kn_lo"] += (y[:, 0] - y[:, 1]).tolist()
        cols["p_over_kn_hi"] += (y[:, 0] + y[:, 2]).tolist()
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
        ex = [e for e in res["rate_exponents"] if e["phi_scene"] == phi]
        if ex:
            # dodged a little per fraction so that overlapping intervals stay readable
            dodge = 1.0 + 0.025 * (phis.index(phi) - 0.5 * (len(phis) - 1))
            xm = [math.sqrt(e["omega_slow"] * e["omega_fast"]) * dodge for e in ex]
            n = _arr([e["n"] for e in ex])
            lo, hi = _arr([e["n_lo"] for e in ex]), _arr([e["n_hi"] for e in ex])
            yerr = np.array([np.where(np.isfinite(lo), n - lo, 0),
                             np.where(np.isfinite(hi), hi - n, 0)])
            a2.errorbar(xm, n, yerr=yerr, fmt="o-", color=c, ms=4, capsize=2, lw=1,
                        label=f"phi = {phi:g}")
    if rate:
        ww = np.array([min(p["omega"] for p in rate), max(p["omega"] for p in rate)])
        ref = np.nanmax([_pkn(p)[0] for p in rate])
        a1.plot(ww, ref * (ww / ww[-1]) ** 2, "k--", lw=0.8, label="P ~ Omega^2 (Bagnold)")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("wheel speed Omega [rad/s]")
    a1.set_ylabel("P / k_n")
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=6.5, ncol=2)
    nqs = res["constants"]["n_qs"]
    a2.axhspan(-nqs, nqs, color="g", alpha=0.12,
               label=f"|n| <= {nqs:g}: rate-independent (a factor 2 per decade)")
    a2.axhline(2, color="k", ls="--", lw=0.8, label="n = 2: Bagnold (inertial)")
    a2.axhline(0, color="k", lw=0.6)
    a2.set_xscale("log")
    a2.set_xlabel("wheel speed, geometric middle of the pair [rad/s] (dodged per phi)")
    a2.set_ylabel("local exponent n = d ln P / d ln Omega (95% interval)")
    a2.grid(alpha=0.3, which="both")
    a2.legend(fontsize=6.5)
    rs = res["regime_summary"]
    dense = "; ".join(f"phi = {e['phi_scene']:g}, {e['omega_slow']:g}-{e['omega_fast']:g} "
                      f"rad/s: n = {_n_iv(e['n'], e['n_lo'], e['n_hi'])}"
                      for e in rs["exponents_densest"])
    reading = (f"below the densest fractions n = {rs['n_range_below'][0]:.2f}-"
               f"{rs['n_range_below'][1]:.2f}; at the densest, {dense}" if dense
               else "fewer than two wheel speeds")
    name = "rate-exponents"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}-data.csv",
                                                                  cols),
            "caption": ("Left: P / k_n against the wheel speed at the seed's friction, one line "
                        "per packing fraction (geometric replica means, one standard error of "
                        "the log), with Bagnold's P ~ Omega^2 for comparison. Right: the local "
                        "exponent between neighbouring wheel speeds, with its 95% interval "
                        "(Student's t for the replica count, Welch-Satterthwaite degrees of "
                        f"freedom; rate-exponents.csv). Reading: {reading}.")}


REGIME_STYLE = {"quasi-static": ("tab:green", "*"), "slow, rate-dependent": ("tab:olive", "P"),
                "slow, rate dependence not measured": ("0.5", "x"),
                "dense inertial": ("tab:blue", "o"), "collisional": ("tab:red", "^"),
                "no stress": ("k", ".")}


def fig_regimes(res, fig_dir: Path) -> dict:
    """Every point's inertial number against phi, marked by its regime; and its wheel slip."""
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.5, 4.4), layout="constrained")
    cols = {k: [] for k in ("group", "mu", "omega_rad_s", "phi", "I", "I_err", "n", "n_lo",
                            "n_hi", "regime", "wheel_slip")}
    seen = set()
    groups = sorted({r["group"] for r in res["regimes"]})
    for r in res["regimes"]:
        c, mk = REGIME_STYLE.get(r["regime"], ("k", "."))
        lab = r["regime"] if r["regime"] not in seen else None
        seen.add(r["regime"])
        a1.errorbar([r["phi"]], [r["I"]], yerr=[[0], [0]] if not math.isfinite(_f(r["I_err"]))
                    else [[min(r["I_err"], 0.9 * r["I"])], [r["I_err"]]], fmt=mk, color=c,
                    ms=6, capsize=2, label=lab)
        for k, v in (("group", r["group"]), ("mu", r["mu"]), ("omega_rad_s", r["omega"]),
                     ("phi", r["phi"]), ("I", r["I"]), ("I_err", r["I_err"]), ("n", r["n"]),
                     ("n_lo", r["n_lo"]), ("n_hi", r["n_hi"]), ("regime", r["regime"]),
                     ("wheel_slip", r["wheel_slip"])):
            cols[k].append(v)
    cmap = pyplot().get_cmap("tab10")
    for k, g in enumerate(groups):
        ps = [p for p in res["points"] if p["group"] == g]
        ps.sort(key=lambda p: p["phi_nominal"])
        a2.errorbar([p["mean_packing_fraction"] for p in ps], [p["wheel_slip"] for p in ps],
                    yerr=[p["wheel_slip_err"] for p in ps], fmt=MARKERS[k % 8] + "-",
                    color=cmap(k % 10), ms=4, capsize=2, lw=0.8, label=g)
    c = res["constants"]
    a1.axhline(c["I_quasi_static"], color="g", ls=":", lw=1)
    a1.axhline(c["I_collisional"], color="r", ls=":", lw=1)
    a1.set_yscale("log")
    a1.set_xlabel("packing fraction phi")
    a1.set_ylabel("inertial number of the sheared layer I = gamma_dot d / sqrt(P / rho_2D)")
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=7, title="regime", title_fontsize=7)
    a2.axhline(c["slip_full"], color="r", ls="--", lw=1,
               label=f"slip {c['slip_full']:g}: the wheel slips completely")
    a2.set_xlabel("packing fraction phi")
    a2.set_ylabel("wheel slip 1 - <v_theta / r> / Omega (first layer)")
    a2.set_ylim(0, 1.05)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=5.5, ncol=2)
    rs = res["regime_summary"]
    counts = ", ".join(f"{n} {k}" for k, n in sorted(rs["counts"].items()))
    flagged = [x for x in res["left_out"] if x["flag"] == "wheel slips"]
    reading = (f"{counts}; I spans {rs['I_range'][0]:.2g}-{rs['I_range'][1]:.2g}; "
               f"{len(flagged)} run{'s' if len(flagged) != 1 else ''} with a wheel slipping "
               "completely")
    name = "regimes"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: the inertial number of the sheared layer (its own strain rate "
                        "and pressure 0.5-2 d from the wheel; rho_2D = density x thickness) of "
                        "every point, marked by its regime: quasi-static needs I < "
                        f"{c['I_quasi_static']:g} (green dotted) and a rate exponent whose 95% "
                        f"interval lies within +-{c['n_qs']:g}; dense inertial up to I = "
                        f"{c['I_collisional']:g} (red dotted), collisional beyond (GDR MiDi "
                        "2004). Right: the wheel's slip at its first layer, every group; above "
                        f"{c['slip_full']:g} a run is flagged and enters no mean. Error bars: "
                        f"replicas' standard errors. Reading: {reading}.")}


def fig_profiles(res, fig_dir: Path) -> dict:
    """Velocity profiles of the seed friction, one panel per packing fraction, one line per
    wheel speed: v / (Omega R_i) against the distance from the wheel in diameters (the
    replicas' mean with its standard error); writes the figure and its CSV into
    ``fig_dir`` and returns the figure's entry for the page."""
    plt = pyplot()
    rates = _by_omega(res["points"])
    phis = sorted({p["phi_nominal"] for ps in rates.values() for p in ps})
    ncol = min(4, len(phis))
    nrow = int(math.ceil(len(phis) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.9 * nrow), squeeze=False,
                             sharex=True, sharey=True, layout="constrained")
    cols = {"phi": [], "omega_rad_s": [], "distance_d": [], "v_norm": [], "v_norm_err": []}
    cmap = plt.get_cmap("viridis")
    for ax, phi in zip(axes.flat, phis):
        for k, (w, ps) in enumerate(rates.items()):
            p = next((q for q in ps if q["phi_nominal"] == phi), None)
            if p is None:
                continue
            x, v, e = (_arr(p["profile"][c]) for c in ("distance_d", "v_norm", "v_norm_err"))
            sub = slice(None, None, 2)
            ax.errorbar(x[sub], v[sub], yerr=e[sub], fmt=".", ms=3, capsize=1, elinewidth=0.6,
                        color=cmap(k / max(1, len(rates) - 1) * 0.9),
                        label=f"Omega = {w:g} rad/s")
            n = x.size
            cols["phi"] += [phi] * n
            cols["omega_rad_s"] += [w] * n
            cols["distance_d"] += x.tolist()
            cols["v_norm"] += v.tolist()
            cols["v_norm_err"] += e.tolist()
        ax.set_yscale("log")
        ax.set_ylim(1e-3, 1.5)
        ax.set_title(f"phi = {phi:g}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    # one legend for every wheel speed (a panel may lack some): in a spare panel if any
    handles = {}
    for ax in axes.flat[:len(phis)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    order = sorted(handles, key=lambda lab: float(lab.split("=")[1].split()[0]))
    spare = list(axes.flat[len(phis):])
    for ax in spare:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("(r - R_i) / d")
    for ax in axes[:, 0]:
        ax.set_ylabel("v_theta / (Omega R_i)")
    for k in range(len(phis), nrow * ncol):     # the panel above a spare one: its own axis
        above = axes.flat[k - ncol]
        above.set_xlabel("(r - R_i) / d")
        above.xaxis.set_tick_params(labelbottom=True)
    (spare[0] if spare else axes.flat[0]).legend([handles[k] for k in order], order,
                                                 fontsize=7, loc="center" if spare else "best",
                                                 title="wheel speed")
    name = "velocity-profiles"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Azimuthal velocity normalised by the wheel's rim speed against the "
                        "distance from the wheel, every wheel speed of the seed's friction "
                        "overlaid (replica means), one panel per packing fraction; a "
                        "rate-independent flow has coinciding curves. Error bars: standard "
                        "errors over the replicas. Reading: the first point's value is 1 minus "
                        "the wheel's slip; the regimes figure gives each point's slip.")}


def fig_experiment(res, fig_dir: Path) -> dict:
    """The experiment's own cell (``couette-howell``) beside the scaled cell at the scan's
    wheel speed: P / k_n and the decay length against the packing fraction; figure, CSV
    and the page's entry as :func:`fig_profiles`."""
    plt = pyplot()
    scan = res["spec"]["scan_omega"]
    exp = sorted([p for p in res["points"] if p["role"] == "experiment"],
                 key=lambda p: p["phi_nominal"])
    scaled = sorted([p for p in res["points"] if p["role"] == "rate" and p["omega"] == scan],
                    key=lambda p: p["phi_nominal"])
    ec = res["experiment_cell"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cols = {k: [] for k in ("cell", "omega_rad_s", "rim_speed_m_s", "phi", "p_over_kn",
                            "decay_length_d", "decay_length_d_err", "n_free", "n_replicas")}
    for ps, label, fmt, tr in ((scaled, "scaled cell (built-in couette)", "o-", ec["scaled"]),
                               (exp, "experiment's cell (couette-howell)", "s-",
                                ec["transition"])):
        if not ps:
            continue
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        y = np.array([_pkn(p) for p in ps])
        L, Le = _arr([p["decay_length_d"] for p in ps]), _arr([p["decay_length_d_err"]
                                                               for p in ps])
        lab = label + (f": phi_c {_phi_c_label(tr)}" if tr else "")
        a1.errorbar(phi, y[:, 0], yerr=[y[:, 1], y[:, 2]], fmt=fmt, ms=5, capsize=3, lw=1,
                    label=lab)
        a2.errorbar(phi, L, yerr=Le, fmt=fmt, ms=5, capsize=3, lw=1, label=label)
        n = len(ps)
        cols["cell"] += [ps[0]["scene"]] * n
        cols["omega_rad_s"] += [p["omega"] for p in ps]
        cols["rim_speed_m_s"] += [p["omega"] * p["inner_radius"] for p in ps]
        cols["phi"] += phi.tolist()
        cols["p_over_kn"] += y[:, 0].tolist()
        cols["decay_length_d"] += L.tolist()
        cols["decay_length_d_err"] += Le.tolist()
        cols["n_free"] += [p["n_free"] for p in ps]
        cols["n_replicas"] += [p["n_replicas"] for p in ps]
    h = res["constants"]["howell_phi_c"]
    for ax in (a1, a2):
        ax.axvline(h, color="r", ls="--", lw=1, label=f"Howell et al. 1999: {h}")
        ax.set_xlabel("packing fraction phi")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    a1.axhline(res["constants"]["level"], color="k", ls=":", lw=1)
    a1.set_yscale("log")
    a1.set_ylabel("P / k_n")
    a2.set_ylabel("shear-band decay length lambda / d")
    common = ec["common"]
    reading = ("at the fractions both cells ran, the experiment's cell has "
               + ", ".join(f"{c['pressure_ratio']:.2g}x the pressure and lambda = "
                           f"{_f(c['lambda_experiment']):.2f} d against "
                           f"{_f(c['lambda_scaled']):.2f} d at phi = {c['phi_scene']:g}"
                           for c in common) if common else "no fraction in common")
    name = "experiment-cell"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("The experiment's own cell (couette-howell: its wheel and ring radii "
                        "and disk sizes, see the scene's description for which are sourced) "
                        "beside the scaled built-in cell, at the same rim speed and friction "
                        "(mu = 0.28): P / k_n (left) and the shear band's decay length (right) "
                        "against packing fraction. Error bars: standard errors over the "
                        f"replicas. Reading: {reading}.")}


def fig_decay(res, fig_dir: Path) -> dict:
    """The shear band's decay length [d] against the packing fraction, one line per wheel
    speed of the seed friction (errors from the replicas); figure, CSV and entry as
    :func:`fig_profiles`."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.6, 4.1))
    cols = {}
    cmap = plt.get_cmap("viridis")
    rates = _by_omega(res["points"])
    for k, (w, ps) in enumerate(rates.items()):
        phi = _arr([p["mean_packing_fraction"] for p in ps])
        lam = _arr([p["decay_length_d"] for p in ps])
        le = _arr([p["decay_length_d_err"] for p in ps])
        ax.errorbar(phi, lam, yerr=le, fmt=MARKERS[k % 8] + "-", ms=5, capsize=3, lw=1,
                    color=cmap(k / max(1, len(rates) - 1) * 0.9), label=f"Omega = {w:g} rad/s")
        cols.setdefault("omega_rad_s", []).extend([w] * len(ps))
        cols.setdefault("phi", []).extend(phi.tolist())
        cols.setdefault("decay_length_d", []).extend(lam.tolist())
        cols.setdefault("decay_length_d_err", []).extend(le.tolist())
        cols.setdefault("fit_window_lo_d", []).extend([_f(p["fit_window_d"][0]) for p in ps])
        cols.setdefault("fit_window_hi_d", []).extend([_f(p["fit_window_d"][1]) for p in ps])
        cols.setdefault("n_replicas", []).extend([p["n_replicas"] for p in ps])
    h = res["constants"]["howell_phi_c"]
    ax.axvline(h, color="r", ls="--", lw=1, label=f"Howell et al.: {h}")
    ax.set_xlabel("packing fraction phi")
    ax.set_ylabel("shear-band decay length lambda / d")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    pts = [p for ps in rates.values() for p in ps]
    lam_all = _arr([p["decay_length_d"] for p in pts])
    ok = np.isfinite(lam_all)
    reading = (f"lambda ranges over {np.nanmin(lam_all):.2f}-{np.nanmax(lam_all):.2f} d "
               f"({ok.sum()} of {lam_all.size} points with a fit; each point the mean of its "
               "replicas' fits)" if ok.any()
               else "no point has a velocity profile above 1% of the wheel speed to fit")
    name = "decay-length"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Decay length of the azimuthal velocity, lambda in mean diameters d, "
                        "from a weighted exponential fit of v_theta / (Omega R_i) from half a "
                        "diameter off the wheel to where it drops below 1% (Veje, Howell & "
                        "Behringer 1999 measured this profile in the experiment), at the "
                        "seed's friction. Error bars: standard errors over the replicas (the "
                        f"fit of each replica). Reading: {reading}.")}


def fig_forces(res, fig_dir: Path) -> dict:
    """The contact-force distribution P(f / <f>), one panel per wheel speed, one line per
    packing fraction (points with fewer than the constants' ``min_forces`` forces left
    out); figure, CSV and entry as :func:`fig_profiles`."""
    plt = pyplot()
    rates = _by_omega(res["points"])
    fig, axes = plt.subplots(1, len(rates), figsize=(4.6 * len(rates), 3.9), squeeze=False,
                             sharey=True, layout="constrained")
    cmap = plt.get_cmap("viridis")
    phis = sorted({p["phi_nominal"] for ps in rates.values() for p in ps})
    cols = {"omega_rad_s": [], "phi": [], "f_over_mean": [], "pdf": [], "pdf_err": []}
    min_f = res["constants"]["min_forces"]
    for ax, (w, ps) in zip(axes[0], rates.items()):
        for p in ps:
            if p.get("n_forces", 0) < min_f:
                continue
            c = cmap(phis.index(p["phi_nominal"]) / max(1, len(phis) - 1))
            x, y, e = (_arr(p["forces"][k]) for k in ("force_centers", "pdf", "pdf_err"))
            ok = y > 0
            beta, amp = _f(p["force_tail"]), _f(p["tail_amplitude"])
            ax.errorbar(x[ok], y[ok], yerr=e[ok], fmt="o", ms=3, capsize=1.5, color=c,
                        elinewidth=0.6, label=f"phi = {p['phi_nominal']:g}: beta = "
                                              f"{_fmt(beta, p['force_tail_err'])}")
            if math.isfinite(beta):
                xx = np.linspace(1, 4, 20)
                ax.plot(xx, amp * np.exp(-beta * xx), "-", color=c, lw=1)
            n = x.size
            cols["omega_rad_s"] += [w] * n
            cols["phi"] += [p["phi_nominal"]] * n
            cols["f_over_mean"] += x.tolist()
            cols["pdf"] += y.tolist()
            cols["pdf_err"] += e.tolist()
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 3)
        ax.set_xlabel("normal contact force f / <f>")
        ax.set_title(f"Omega = {w:g} rad/s", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=5.5)
    axes[0, 0].set_ylabel("P(f / <f>)")
    ft = res["force_tails"]
    top = ft["most_loaded"]
    reading = (f"in the most loaded point ({top['group']}, phi = {top['phi_scene']:g}) "
               f"beta = {_fmt(top['beta'], top['beta_err'])}; the points span beta = "
               f"{ft['range'][0]:.2f}-{ft['range'][1]:.2f}" if top
               else "no point has enough contacts for a tail fit")
    name = "force-distribution"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Distribution of the normal contact forces (wall contacts included), "
                        "normalised by each frame's mean, over the averaging window, replica "
                        "means, at the seed's friction, with the exponential tail fitted on "
                        "f/<f> in [1, 4] (lines); points with fewer than "
                        f"{min_f} contact forces are not drawn. Error bars: replicas' "
                        f"standard errors. Reading: {reading}.")}


def fig_g2(res, fig_dir: Path) -> dict:
    """The photoelastic image's G^2 against the pressure [N/m] of every rendered frame, by
    packing fraction, with the study's one stress-optic calibration; figure, CSV and entry
    as :func:`fig_profiles`."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.6, 4.2))
    by_dir = {p["rundir"]: p for p in res["runs"]}
    cmap = plt.get_cmap("viridis")
    g2 = res["g2"]
    phis = sorted({by_dir[g["rundir"]]["phi_nominal"] for g in g2 if g["rundir"] in by_dir}) \
        or [0.0]
    cols = {"run": [], "phi": [], "omega_rad_s": [], "time_s": [], "pressure_N_per_m": [],
            "image_g2": []}
    for g in g2:
        p = by_dir.get(g["rundir"])
        if p is None:
            continue
        P, G = _arr(g["image_pressure"]), _arr(g["image_g2"])
        c = cmap(phis.index(p["phi_nominal"]) / max(1, len(phis) - 1))
        ax.plot(P, G, "o", color=c, ms=5, alpha=0.85)
        n = P.size
        cols["run"] += [f"{p.get('group', '')}/{g['name']}"] * n
        cols["phi"] += [p["phi_nominal"]] * n
        cols["omega_rad_s"] += [p["omega"]] * n
        cols["time_s"] += _arr(g["times"]).tolist()
        cols["pressure_N_per_m"] += P.tolist()
        cols["image_g2"] += G.tolist()
    fit = res["g2_fit"]
    if math.isfinite(_f(fit["slope"])):
        xx = np.linspace(0, np.nanmax(cols["pressure_N_per_m"]), 20)
        ax.plot(xx, fit["slope"] * xx + fit["intercept"], "r-",
                label=f"G^2 = ({fit['slope']:.3g} +- {fit['slope_err']:.2g}) P "
                      f"{'-' if fit['intercept'] < 0 else '+'} {abs(fit['intercept']):.2g}, "
                      f"r = {fit['r']:.3f}")
        ax.legend(fontsize=8)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(min(phis), max(phis)))
    fig.colorbar(sm, ax=ax, label="packing fraction phi")
    ax.set_xlabel("contact pressure of the frame P [N/m]")
    ax.set_ylabel("mean G^2 over the disks' interiors [1/px^2]")
    ax.grid(alpha=0.3)
    reading = (f"G^2 rises linearly with the pressure (slope {fit['slope']:.3g} +- "
               f"{fit['slope_err']:.2g} per N/m, r = {fit['r']:.3f} over {fit['n']} images)"
               if math.isfinite(_f(fit["slope"])) else "too few loaded images")
    name = "gsquared-pressure"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("G^2 (gsquare.m's squared intensity gradient) of synthetic dark-field "
                        "photoelastic images of frames of the averaging window, against the "
                        "frame's contact pressure; one stress-optic coefficient for the whole "
                        f"study, C = {_f(res['stress_optic']):.3g} 1/Pa; one replica per "
                        "packing fraction at the friction scan's wheel speed. An image has no "
                        f"error bar: each point is one frame. Reading: {reading}.")}


def fig_mu(res, fig_dir: Path) -> dict:
    """mu against (R_i/r)^2 and the fluidity decay for the most loaded fraction."""
    plt = pyplot()
    mp = res["mu_profiles"]
    by = {p["name"]: p for p in res["points"]}
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    cols = {"omega_rad_s": [], "r_m": [], "Ri_over_r_sq": [], "mu": [], "mu_err": [],
            "distance_d": [], "fluidity_per_s": [], "fluidity_err": []}
    cmap = plt.get_cmap("viridis")
    for k, row in enumerate(mp["speeds"]):
        p = by[row["name"]]
        c = cmap(k / max(1, len(mp["speeds"]) - 1) * 0.9)
        pr = {q: _arr(v) for q, v in p["profile"].items()}
        x, r = pr["distance_d"], pr["r"]
        inner = np.array(row["inner"], dtype=bool)
        s2 = (p["inner_radius"] / r) ** 2
        mu, mue = np.abs(pr["mu"]), pr["mu_err"]
        sub = np.flatnonzero(inner)[::2]
        a1.errorbar(s2[sub], mu[sub], yerr=mue[sub], fmt=MARKERS[k % 8], ms=3, capsize=1.5,
                    color=c, label=f"Omega = {row['omega']:g} rad/s")
        if math.isfinite(_f(row["mu_w"])) and inner.any():
            xx = np.linspace(0, s2[inner].max(), 20)
            a1.plot(xx, row["mu_w"] * xx, "-", color=c, lw=1,
                    label=f"mu_w (R_i/r)^2, mu_w = {row['mu_w']:.3f}")
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.abs(pr["strain_rate"]) / mu
            ge = np.abs(pr["strain_rate_err"]) / mu
        fl = p["fluidity"]
        lo_w, hi_w = (_f(v) for v in fl["window"])
        ok = inner & np.isfinite(g) & (g > 0)
        sub = np.flatnonzero(ok)[::2]
        a2.errorbar(x[sub], g[sub], yerr=ge[sub], fmt=MARKERS[k % 8], ms=3, capsize=1.5,
                    color=c, label=f"Omega = {row['omega']:g} rad/s")
        if math.isfinite(_f(row["xi_d"])):
            xx = np.linspace(lo_w, hi_w, 30)
            a2.plot(xx, _f(fl["amplitude"]) * np.exp(-xx / row["xi_d"]), "-", color=c, lw=1.2,
                    label=f"fit: xi = {_fmt(row['xi_d'], row['xi_d_err'])} d")
        n = int(inner.sum())
        cols["omega_rad_s"] += [row["omega"]] * n
        cols["r_m"] += r[inner].tolist()
        cols["Ri_over_r_sq"] += s2[inner].tolist()
        cols["mu"] += mu[inner].tolist()
        cols["mu_err"] += mue[inner].tolist()
        cols["distance_d"] += x[inner].tolist()
        cols["fluidity_per_s"] += g[inner].tolist()
        cols["fluidity_err"] += ge[inner].tolist()
    a1.set_xlabel("(R_i / r)^2")
    a1.set_ylabel("stress ratio |mu| = |tau| / P")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=6.5)
    a2.set_yscale("log")
    a2.set_xlabel("(r - R_i) / d")
    a2.set_ylabel("fluidity g = |gamma_dot| / |mu| [1/s]")
    a2.grid(alpha=0.3, which="both")
    a2.legend(fontsize=6.5)
    fig.suptitle(f"phi = {mp['phi_scene']:g} (the most loaded packing fraction)", fontsize=10)
    reading = "; ".join(f"Omega = {row['omega']:g} rad/s: mu_w = {_f(row['mu_w']):.3f} (|mu| "
                        f"from {_f(row['mu_min']):.2f} to {_f(row['mu_max']):.2f} across the "
                        f"cell), xi = {_fmt(row['xi_d'], row['xi_d_err'])} d"
                        for row in mp["speeds"])
    name = "mu-fluidity"
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("Left: stress ratio against (R_i/r)^2 more than 3 kernel widths from "
                        "either wall; torque balance makes r^2 tau constant, so mu = mu_w "
                        "(R_i/r)^2 where the pressure is uniform (Kamrin & Koval, PRL 108, "
                        "178301 (2012)). Right: the fluidity g = gamma_dot / mu, whose decay "
                        "away from the wheel the nonlocal model sets by the cooperativity "
                        "length xi = A d / sqrt|mu - mu_s|, fitted as exp(-x/xi) over the "
                        "shear band's window. Error bars: replicas' standard errors. "
                        f"Reading: {reading}.")}


def fig_steady(res, fig_dir: Path) -> dict:
    """Kinetic energy, pressure and coordination against time of the first replica of every
    packing fraction at the seed's friction and the scan's wheel speed."""
    plt = pyplot()
    scan = res["spec"]["scan_omega"]
    runs = [p for p in res["runs"] if p.get("role") == "rate" and p["omega"] == scan]
    first = {}
    for p in sorted(runs, key=lambda p: p["seed"]):
        first.setdefault(p["phi_nominal"], p)
    shown = [first[k] for k in sorted(first)]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.9), layout="constrained")
    cmap = plt.get_cmap("viridis")
    cols = {"phi": [], "time_s": [], "pressure_N_per_m": [], "coordination": []}
    kcols = {"phi": [], "time_s": [], "ke_J": []}
    for k, p in enumerate(shown):
        c = cmap(k / max(1, len(shown) - 1))
        s = p["series"]
        t, P, Z = _arr(s["time"]), _arr(s["pressure"]), _arr(s["coordination"])
        te, E = _arr(s["energy_time"]), _arr(s["energy"])
        axes[0].plot(te, np.maximum(E, 1e-12), color=c, lw=0.8,
                     label=f"phi = {p['phi_nominal']:g}"
                           + ("" if p["steady_reached"] else " (not steady)"))
        axes[1].plot(t, np.maximum(P, 1e-9), color=c, lw=0.8)
        axes[2].plot(t, Z, color=c, lw=0.8)
        for ax in axes:
            ax.axvline(p["t_start"], color=c, ls=":", lw=0.8)
        cols["phi"] += [p["phi_nominal"]] * t.size
        cols["time_s"] += t.tolist()
        cols["pressure_N_per_m"] += P.tolist()
        cols["coordination"] += Z.tolist()
        kcols["phi"] += [p["phi_nominal"]] * te.size
        kcols["time_s"] += te.tolist()
        kcols["ke_J"] += E.tolist()
    for ax, lab in zip(axes, ("kinetic energy of the grains [J]", "pressure P [N/m]",
                              "coordination Z (non-rattlers)")):
        ax.set_xlabel("time since the wheel started [s]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    # the wheel's start (from rest: 1e-12 J) would take most of the energy axis; show the
    # flow, from a decade below the smallest energy of any run's second half
    late = [e for p in shown for t_, e in zip(_arr(p["series"]["energy_time"]),
                                              _arr(p["series"]["energy"]))
            if t_ >= 0.5 * p["t_end"] and e > 0]
    if late:
        axes[0].set_ylim(bottom=0.1 * min(late))
    axes[0].legend(fontsize=6.5)
    st = res["steadiness"]
    lim = ", ".join(f"{n} by the {k.replace('_', ' ')}" for k, n in sorted(st["limiting"].items())
                    if k)
    fails = "; ".join(f"{n} x {k}" for k, n in sorted(st["failures"].items()))
    reading = (f"{st['steady']} of {st['runs']} runs of the whole study are steady on all "
               f"three series (the window's start set {lim}); {st['later_than_kinetic']} "
               "start later than the kinetic energy alone would have them start"
               + (f"; failures: {fails}" if fails else ""))
    name = "steady-state"
    _csv(fig_dir / "steady-state-energy.csv", kcols)
    return {"src": _save(fig, fig_dir / f"{name}.png"), "csv": _csv(fig_dir / f"{name}.csv",
                                                                  cols),
            "caption": ("The three series each run is judged steady on, for the first replica "
                        "of every packing fraction at the seed's friction and "
                        f"{scan:g} rad/s, from t = 0 (the wheel starts after the settling "
                        "stage): kinetic energy (from thermo.csv; steady-state-energy.csv), "
                        "pressure and coordination (dotted: the start of each run's averaging "
                        "window). A series is steady from the first block after which no "
                        "block mean leaves the last half's mean by more than 3 times that "
                        "half's block spread, and must not drift over the window beyond 3 "
                        "standard errors of its slope (lammpsgran.analysis.stationarity). No "
                        f"error bar on a time series. Reading: {reading}.")}


# ------------------------------------------------------------------------------- tables
TABLE_FIRST = ("run", "group", "role", "scene", "phi_scene", "omega_rad_s", "mu", "wall_mu",
               "seed", "used", "left_out_because", "steady_reached", "t_start", "t_end",
               "turns", "window_turns", "n_free", "dt", "wall_time")
RUN_SCALARS = ("mean_packing_fraction", "mean_pressure", "pressure_over_kn", "coordination",
               "rattler_fraction", "wheel_slip", "inertial_number", "gamma_dot_layer",
               "pressure_layer", "gamma_dot_wheel_nominal", "decay_length_d", "wheel_torque",
               "force_tail", "anisotropy", "chain_fraction")


def table_columns(res) -> dict:
    """``table.csv``: one row per run (used or not) with its wall friction, slip, inertial
    number, steadiness (each series' start and drift over the window), its point's local
    rate exponent and regime, every number with its block error over time."""
    reg = {(r["group"], r["phi_scene"]): r for r in res["regimes"]}
    cols = {k: [] for k in TABLE_FIRST}
    for p in sorted(res["runs"], key=lambda p: (p.get("group", ""), p["phi_nominal"],
                                                p["seed"])):
        row = {"run": p["name"], "group": p.get("group", ""), "role": p.get("role", ""),
               "scene": p.get("scene", ""), "phi_scene": p["phi_nominal"],
               "omega_rad_s": p["omega"], "mu": p["mu"], "wall_mu": p.get("wall_mu"),
               "seed": p["seed"], "used": bool(p.get("used")),
               "left_out_because": p.get("left_out_because", ""),
               "steady_reached": bool(p["steady_reached"]), "t_start": p["t_start"],
               "t_end": p["t_end"], "turns": p.get("turns"), "window_turns":
               p.get("window_turns"), "n_free": p["n_free"], "dt": p.get("dt"),
               "wall_time": p["wall_time"]}
        for k, v in row.items():
            cols[k].append(v if isinstance(v, (str, bool, int)) else _f(v))
        for k in RUN_SCALARS:
            cols.setdefault(k, []).append(_f(p.get(k)))
            if f"{k}_err" in p:
                cols.setdefault(f"{k}_err", []).append(_f(p.get(f"{k}_err")))
        st = p.get("steadiness", {})
        for s in ("kinetic_energy", "pressure", "coordination"):
            d = st.get(s, {})
            cols.setdefault(f"{s}_t_steady", []).append(_f(d.get("t_steady")))
            cols.setdefault(f"{s}_window_change", []).append(_f(d.get("window_change")))
            cols.setdefault(f"{s}_window_drifts", []).append(bool(d.get("window_drifts")))
        cols.setdefault("steady_set_by", []).append(st.get("limiting", ""))
        r = reg.get((p.get("group", ""), p["phi_nominal"]), {})
        for k in ("n", "n_lo", "n_hi"):
            cols.setdefault(f"point_{k}", []).append(_f(r.get(k)))
        cols.setdefault("point_regime", []).append(r.get("regime", "") if p.get("used")
                                                   else "")
        cols.setdefault("fluidity_length_d", []).append(_f(p["fluidity"]["xi_d"]))
    return cols


def points_columns(res) -> dict:
    """The points' table (one row per group and packing fraction, the replicas' means and
    errors) as CSV columns: ``{name: [values]}``."""
    keys = ("mean_packing_fraction", "mean_pressure", "pressure_over_kn", "coordination",
            "rattler_fraction", "decay_length_d", "force_tail", "inertial_number",
            "wheel_slip")
    cols = {k: [] for k in ("group", "role", "scene", "mu", "wall_mu", "omega_rad_s",
                            "phi_scene", "n_replicas", "seeds", "log10_p_over_kn",
                            "log10_p_over_kn_se")}
    for p in sorted(res["points"], key=lambda p: (p["group"], p["phi_nominal"])):
        for k, v in (("group", p["group"]), ("role", p["role"]), ("scene", p.get("scene", "")),
                     ("mu", _f(p["mu"])), ("wall_mu", _f(p.get("wall_mu"))),
                     ("omega_rad_s", _f(p["omega"])), ("phi_scene", p["phi_nominal"]),
                     ("n_replicas", p["n_replicas"]),
                     ("seeds", " ".join(str(s) for s in p["seeds"])),
                     ("log10_p_over_kn", _f(p["log10_pkn"]["mean"])),
                     ("log10_p_over_kn_se", _f(p["log10_pkn"]["se"]))):
            cols[k].append(v)
        for k in keys:
            cols.setdefault(k, []).append(_f(p[k]))
            cols.setdefault(f"{k}_err", []).append(_f(p[f"{k}_err"]))
            cols.setdefault(f"{k}_block_err", []).append(_f(p[f"{k}_block_err"]))
    return cols


PHI_C_KEYS = ("mu", "wall_mu", "omega_rad_s", "phi_c", "phi_c_lo", "phi_c_hi", "open_below",
              "open_above", "bracket_lo", "bracket_hi", "bracketed", "side", "n_points",
              "grid_lo", "grid_hi", "hinge_phi_c", "hinge_chi2", "hinge_dof", "hinge_p",
              "hinge_rejected", "z_crossing", "group")
EXPONENT_KEYS = ("phi_scene", "phi", "omega_slow", "omega_fast", "n", "n_lo", "n_hi",
                 "n_err", "dof", "t", "n_slow", "n_fast", "I_slow", "I_fast")


def _rows_csv(path, rows, keys) -> str:
    return _csv(path, {k: [r.get(k) for r in rows] for k in keys})


def write_tables(res, fig_dir: Path) -> dict:
    """Every table of the page as CSV; returns their file names."""
    out = {"table": _csv(fig_dir / "table.csv", table_columns(res)),
           "points": _csv(fig_dir / "points.csv", points_columns(res)),
           "phi_c_vs_mu": _rows_csv(fig_dir / "phi-c-vs-mu.csv", res["phi_c_vs_mu"],
                                    PHI_C_KEYS),
           "phi_c_vs_omega": _rows_csv(fig_dir / "phi-c-vs-omega.csv", res["phi_c_vs_omega"],
                                       PHI_C_KEYS),
           "transitions": _rows_csv(fig_dir / "transitions.csv",
                                    res["transition_rows"], PHI_C_KEYS),
           "rate_exponents": _rows_csv(fig_dir / "rate-exponents.csv", res["rate_exponents"],
                                       EXPONENT_KEYS),
           "regimes": _rows_csv(fig_dir / "regimes.csv", res["regimes"],
                                ("group", "role", "mu", "omega", "phi_scene", "phi", "I",
                                 "I_err", "pressure_over_kn", "wheel_slip", "n", "n_lo",
                                 "n_hi", "rate_independent", "regime"))}
    rate = [p for p in res["points"] if p["role"] == "rate"]
    out["transition"] = _csv(fig_dir / "transition.csv", {
        "omega_rad_s": [p["omega"] for p in rate], "phi_scene": [p["phi_nominal"] for p in rate],
        "phi": [p["mean_packing_fraction"] for p in rate],
        "n_replicas": [p["n_replicas"] for p in rate],
        "log10_p_over_kn": [_f(p["log10_pkn"]["mean"]) for p in rate],
        "log10_p_over_kn_se": [_f(p["log10_pkn"]["se"]) for p in rate],
        "mean_pressure": [p["mean_pressure"] for p in rate],
        "mean_pressure_err": [p["mean_pressure_err"] for p in rate],
        "coordination": [p["coordination"] for p in rate],
        "coordination_err": [p["coordination_err"] for p in rate],
        "inertial_number": [p["inertial_number"] for p in rate]})
    return out


# ------------------------------------------------------------------------------- the page
def _sentence_wall(w) -> str:
    if not w.get("sessions"):
        return "not logged"
    parts = [f"runs {w['runs_s'] / 60:.1f} min"]
    if w.get("extend_s"):
        parts.append(f"continuing runs not steady {w['extend_s'] / 60:.1f} min")
    parts += [f"analyses {w['analysis_s']:.0f} s", f"G^2 {w['g2_s']:.0f} s",
              f"results {w.get('results_s', 0):.0f} s", f"page {w['report_s']:.0f} s"]
    return (f"{w['total_s'] / 60:.1f} min for the whole study on {w['cluster']} "
            f"({w['sessions']} session{'s' if w['sessions'] != 1 else ''}: a stopped study "
            "resumed where it stopped): " + ", ".join(parts)
            + " (this session's page time is in study.json, not here)")


def _worker_split(res) -> str:
    w = res["wall_time"]
    wr = w.get("worker_run_s") or {}
    total = sum(_f(v) for v in wr.values() if math.isfinite(_f(v))) or math.nan
    kinds: dict = {}
    for g in res["groups"]:
        kind = ("slow wheels" if g.get("slow") else g["role"])
        kinds[kind] = kinds.get(kind, 0.0) + _f(wr.get(g["name"], 0.0))
    return ", ".join(f"{k} {v / 3600:.2f} h ({v / total:.0%})" for k, v in kinds.items() if v)


def design_sentence(res) -> str:
    """The design run, beside the command's default one, and the study's own note on why
    (``--note``)."""
    from lammpsgran.studies.couette.design import define
    groups = res["groups"]
    n = sum(len(g["fractions"]) * g["seeds"] for g in groups)
    slow = sorted({g["omega"] for g in groups if g.get("slow")})
    default = define()
    dslow = sorted(default.slow_omegas)
    text = (f"{n} runs in {len(groups)} groups"
            + (f", slow wheels {', '.join(f'{w:g}' for w in slow)} rad/s" if slow else
               ", no slow wheel")
            + f"; the command's default design asks for {default.n_runs} runs in "
            f"{len(default.groups())} groups"
            + (f", its slow wheels down to {dslow[0]:g} rad/s" if dslow else ""))
    note = str(res["spec"].get("note") or "").strip()
    return text + (f". Why this design: {note}" if note else "")


def facts(res) -> list[tuple[str, str]]:
    """The page's summary rows ``[(label, text)]``: the design, runs used and left out,
    steadiness, regimes, the slow-wheel limit, the error understatement and what is not
    done."""
    spec = res["spec"]
    runs = res["runs"]
    n_free = {}
    for p in runs:
        n_free.setdefault(p.get("scene", ""), set()).add(p["n_free"])
    st = res["steadiness"]
    rs = res["regime_summary"]
    sl = res["slow_limit"]
    eu = res["error_understatement"]
    left = res["left_out"]
    missing = res["missing"]
    slowest_done = min((p["omega"] for p in runs if p.get("role") == "rate"), default=math.nan)
    slowest_asked = min((g["omega"] for g in res["groups"] if g["role"] == "rate"),
                        default=math.nan)
    dts = sorted({(p.get("scene", ""), f"{p['dt']:.4g}") for p in runs})
    qs = rs["quasi_static"]
    out = [
        ("cells", "; ".join(f"{s}: {min(v)}-{max(v)} free disks" for s, v in n_free.items())),
        ("the walls' grip", f"the wall and wheel disks meet the grains with mu = "
                            f"{spec['wall_mu']:g} in every group ([walls.contact] mu): only "
                            "the grains' friction varies across the friction scan; rough "
                            "wheels in the experiments drag the first layer"),
        ("design", design_sentence(res)),
        ("groups", "; ".join(f"{g['name']}: {len(g['fractions'])} fractions x {g['seeds']} "
                             f"replicas, {g['duration']:.4g} s ({g['turns']:.3g} turns)"
                             for g in res["groups"])),
        ("time step", "; ".join(f"{s}: dt = {dt} s" for s, dt in dts)),
        ("steadiness", f"{st['steady']} of {st['runs']} runs steady on kinetic energy, "
                       f"pressure and coordination; {st['continued']} continued past their "
                       f"length ({st['continued_steady']} steady after it)"
                       + (f"; {st['later_than_kinetic']} runs' windows start later than the "
                          "kinetic energy alone would set them" if st["later_than_kinetic"]
                          else "")),
        ("left out", (f"{len(left)} of {len(runs)} runs: "
                      + ", ".join(f"{sum(1 for x in left if x['flag'] == f)} {f}"
                                  for f in ("not steady", "wheel slips")))
         if left else "none"),
        ("done", (f"all {res['expected']} runs finished" if not missing else
                  f"{len(runs)} of {res['expected']} runs finished; {len(missing)} not "
                  "(listed in 'Not done')")
         + f"; slowest wheel reached {slowest_done:g} rad/s (asked: {slowest_asked:g})"),
        ("wall time", _sentence_wall(res["wall_time"]) + "; worker time of the runs: "
         + _worker_split(res)),
        ("transition", f"one criterion, P / k_n = {res['constants']['level']:g}, in every "
                       "group; bracket and 95% interval from the replicas, no error floor"),
        ("phi_c(mu)", "; ".join(f"mu = {r['mu']:g}: {_phi_c_label(r)}"
                                + (f" ({_iv(r['phi_c_lo'], r['phi_c_hi'])}; bracket "
                                   f"{_bracket(r)})"
                                   if math.isfinite(_f(r["phi_c"])) else "")
                                for r in res["phi_c_vs_mu"]) or "no friction scan"),
        ("slow-wheel limit", (f"reached by this study's rule: phi_c = {sl['phi_c']:.4f} at "
                              f"{sl['omega']:g} rad/s, which agrees within the 95% intervals "
                              f"with {_f(sl.get('next_phi_c')):.4f} at "
                              f"{_f(sl.get('next_omega')):g} rad/s (the two slowest speeds "
                              "that cross; no slower wheel was run, so this is agreement "
                              "within wide intervals, not a limit shown to hold)"
                              if sl["reached"] else
                              "not reached (" + (f"the slowest crossing, {sl['omega']:g} rad/s"
                                                 f": {sl['phi_c']:.4f}" if
                                                 math.isfinite(sl["phi_c"]) else
                                                 "no slow wheel crosses the level")
                              + (f"; every fraction above the level at "
                                 f"{', '.join(f'{w:g}' for w in sl['above_at'])} rad/s"
                                 if sl["above_at"] else "")
                              + (f"; none reaches it at "
                                 f"{', '.join(f'{w:g}' for w in sl['below_at'])} rad/s"
                                 if sl["below_at"] else "") + ")")),
        ("regimes", ", ".join(f"{n} {k}" for k, n in sorted(rs["counts"].items()))
         + ("; quasi-static: " + ", ".join(f"phi = {r['phi_scene']:g} at {r['omega']:g} rad/s"
                                           for r in qs) if qs else "; no point is quasi-static")),
        ("errors", "block errors over time understate the replicas' spread by a median "
                   + ", ".join(f"{eu[k]['median']:.2g}x ({eu[k]['range'][0]:.2g}-"
                               f"{eu[k]['range'][1]:.2g}x over {eu[k]['points']} points) for "
                               f"the {lab}" for k, lab in (("mean_pressure", "pressure"),
                                                           ("coordination", "coordination"),
                                                           ("decay_length_d", "decay length"))
                               if eu[k]["points"])),
    ]
    return out


def phi_c_rows(res) -> list[list[str]]:
    """The page's phi_c(mu) table: one row per friction with phi_c, its interval, bracket
    and the hinge fit's verdict (chi^2, dof, p)."""
    rows = []
    for r in res["phi_c_vs_mu"]:
        if not math.isfinite(_f(r["hinge_chi2"])):
            h = "no fit (fewer than 3 fractions with 2 or more replicas)"
        else:
            h = (("rejected" if r["hinge_rejected"] else f"{_f(r['hinge_phi_c']):.4f}")
                 + f" (chi^2 {_f(r['hinge_chi2']):.3g} / {r['hinge_dof']}, "
                 + (f"p = {_f(r['hinge_p']):.2g})" if math.isfinite(_f(r["hinge_p"]))
                    else "no degree of freedom)"))
        rows.append([f"{r['mu']:g}", _phi_c_label(r), _iv(r["phi_c_lo"], r["phi_c_hi"])
                     + (" (open)" if r["open_below"] or r["open_above"] else ""),
                     _bracket(r),
                     _iv(r["grid_lo"], r["grid_hi"], 3), h,
                     f"{_f(r['z_crossing']):.4f}" if math.isfinite(_f(r["z_crossing"]))
                     else "-"])
    return rows


def point_rows(res) -> list[list[str]]:
    """The page's points table: one row per (group, packing fraction), rate groups first,
    with P / k_n, the pressure with its replica and block errors, coordination and the
    regime."""
    reg = {(r["group"], r["phi_scene"]): r for r in res["regimes"]}
    order = {"rate": 0, "friction": 1, "experiment": 2}
    rows = []
    for p in sorted(res["points"], key=lambda p: (order.get(p["role"], 9), p["mu"],
                                                  p["omega"], p["phi_nominal"])):
        r = reg.get((p["group"], p["phi_nominal"]), {})
        pk = _pkn(p)
        rows.append([p["role"], f"{_f(p['mu']):g}", f"{p['omega']:.4g}", f"{p['phi_nominal']:g}",
                     str(p["n_replicas"]), _fmt(pk[0], None, 3),
                     _fmt(p["mean_pressure"], p["mean_pressure_err"]),
                     _fmt(p["mean_pressure_block_err"], None, 2),
                     _fmt(p["coordination"], p["coordination_err"]),
                     _fmt(p["wheel_slip"], p["wheel_slip_err"], 2),
                     _fmt(p["inertial_number"], p["inertial_number_err"], 2),
                     _n_iv(r.get("n"), r.get("n_lo"), r.get("n_hi")), r.get("regime", ""),
                     _fmt(p["decay_length_d"], p["decay_length_d_err"]),
                     f"{_f(p.get('turns')):.2g}"])
    return rows


def exponent_rows(res) -> list[list[str]]:
    """The page's rate-exponent table: fraction, wheel-speed pair, n with its 95% interval,
    degrees of freedom, replicas and the inertial numbers at both speeds."""
    return [[f"{e['phi_scene']:g}", f"{e['omega_slow']:g}-{e['omega_fast']:g}",
             f"{e['n']:.2f}", _iv(e["n_lo"], e["n_hi"], 2),
             f"{_f(e['dof']):.1f}" if math.isfinite(_f(e["dof"])) else "-",
             f"{e['n_slow']}/{e['n_fast']}", f"{_f(e['I_slow']):.2g}-{_f(e['I_fast']):.2g}"]
            for e in res["rate_exponents"]]


def not_done_rows(missing) -> list[list[str]]:
    """The page's 'Not done' table: one row per run the study asked for and does not have."""
    return [[m["group"], f"{_f(m.get('mu')):g}", f"{_f(m.get('omega')):.4g}",
             f"{_f(m.get('phi')):g}", str(m.get("seed", "")), m.get("state", ""),
             str(m.get("message", ""))[:160]] for m in missing]


def write_report(res: dict, out) -> Path:
    """Figures, CSVs and ``report.html`` of a study's results into ``out``."""
    from lammpsgran._version import __version__
    from lammpsgran.jinja import render
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    pts = res["points"]
    rate = [p for p in pts if p["role"] == "rate"]
    scan = res["spec"]["scan_omega"]
    has_exp = any(p["role"] == "experiment" for p in pts) and any(p["omega"] == scan
                                                                  for p in rate)
    drawn = [(bool(rate), fig_transition), (bool(res["phi_c_vs_mu"]), fig_friction),
             (bool(res["rate_exponents"]), fig_rate), (bool(res["regimes"]), fig_regimes),
             (bool(rate), fig_profiles), (has_exp, fig_experiment), (bool(rate), fig_decay),
             (bool(rate), fig_forces), (bool(res["g2"]), fig_g2),
             (bool(res["mu_profiles"]["speeds"]), fig_mu),
             (any(p.get("role") == "rate" and p["omega"] == scan for p in res["runs"]),
              fig_steady)]
    figs = [draw(res, fig_dir) for ok, draw in drawn if ok]
    tables = write_tables(res, fig_dir)
    html = render("couette_study.html.j2", version=__version__, facts=facts(res) if res["runs"]
                  else [("done", f"0 of {res['expected']} runs finished")],
                  header=["role", "mu", "Omega [rad/s]", "phi (scene)", "replicas", "P / k_n",
                          "P [N/m]", "P block err", "Z", "wheel slip", "I (layer)",
                          "n (local)", "regime", "lambda / d", "turns"],
                  rows=point_rows(res), exponents=exponent_rows(res),
                  tables={k: f"figures/{v}" for k, v in tables.items()},
                  figures=[{"src": f"figures/{f['src']}", "csv": f"figures/{f['csv']}",
                            "caption": f["caption"]} for f in figs],
                  comparison=res["comparison"], left_out=res["left_out"],
                  published=res["published"]["jamming"], phi_c_rows=phi_c_rows(res),
                  howell=res["constants"]["howell_phi_c"], level=res["constants"]["level"],
                  not_done=not_done_rows(res["missing"]), expected=res["expected"],
                  wall_mu=f"{_f(res['spec']['wall_mu']):g}")
    page = out / "report.html"
    page.write_text(html)
    return page
