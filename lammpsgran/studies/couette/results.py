"""The Couette study's results, computed from its runs' analyses: no page needed.

:func:`compute` takes what :func:`~.runs.run_study` gathered (the design, every finished
run's analysis from :mod:`.analysis`, G^2, what is missing, the sessions) and returns the
results as plain numbers, lists and verdicts -- what ``study.json`` holds and what the page
(:mod:`lammpsgran.report.couette_study_report`) and its CSVs show::

    from lammpsgran.studies.couette import results
    r = results.load("couette-study")              # a finished study's study.json
    [(row["mu"], row["phi_c"], row["interval"]) for row in r["phi_c_vs_mu"]]
    r = results.recompute("couette-study")         # again from the stored analyses

What it computes (every rule below is this module's; constants in capitals):

* **Runs used.**  A run enters the means only if it is steady by
  :mod:`lammpsgran.analysis.stationarity` (kinetic energy, pressure and coordination) and its
  wheel does not slip completely: a first layer turning at less than ``1 - SLIP_FULL`` (5%)
  of the wheel's rate is not a shear experiment, so such a run is *flagged* and enters no
  mean, criterion or exponent.  Every run, used or not, is in ``runs`` with its reason.
* **Points** (:func:`replica_means`): one per (group, packing fraction), the mean over its
  used replicas; each scalar's error is the replicas' standard error (std ddof = 1 / sqrt n;
  the block error over time where only one replica is used), with the replicas' block errors
  combined (``sqrt(sum e_i^2) / n``) beside it; ``P / k_n`` is also averaged in log space
  (``log10_pkn``: mean, standard error, the replicas' values).
* **The transition** of each group by one criterion, ``P / k_n = LEVEL`` (1e-4), its bracket
  and interval from the replicas (:func:`lammpsgran.analysis.transition.level_crossing`);
  the hinge fit beside it with its chi^2 at the replicas' errors, dropped where rejected.
  ``phi_c_vs_mu``: the friction scan at ``scan_omega``; ``phi_c_vs_omega``: the seed friction
  at every wheel speed, and ``slow_limit``: whether phi_c has stopped moving as the wheel
  slows (the two slowest speeds with a crossing agree within their intervals).
* **The regime** (:mod:`lammpsgran.analysis.regime`): the local rate exponent ``n`` of
  ``P`` against ``Omega`` for every fraction and pair of neighbouring wheel speeds of the
  seed friction (``rate_exponents``), each point's inertial number and regime
  (``regimes``); only quasi-static points are set against the experiment's 0.776.
* **Errors**: how much the block errors over time understate the replicas' spread
  (``error_understatement``), for the pressure, the coordination and the decay length.
* The shear band (decay length, points counted), the force tails, the stress ratio and
  fluidity, G^2, the experiment's cell against the scaled one, the study's wall time and its
  split, and the comparison with the experiment with what the data show (``comparison``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .design import MU_SEED

RESULTS_VERSION = 1
SLIP_FULL = 0.95          # wheel slip above which the wheel does not shear its first layer
HOWELL_PHI_C = 0.776      # Howell, Behringer & Veje, PRL 82, 5241 (1999), abstract
Z_LEVEL = 3.0             # isostatic coordination of frictional disks (mu -> infinity)
MIN_FORCES = 500          # contact forces a point needs for a force distribution
SCALARS = ("mean_packing_fraction", "mean_pressure", "mean_pressure_kinetic", "coordination",
           "rattler_fraction", "decay_length_d", "wheel_slip", "wheel_torque", "outer_torque",
           "force_tail", "tail_amplitude", "anisotropy", "chain_fraction", "inertial_number",
           "gamma_dot_layer", "pressure_layer", "pressure_over_kn", "turns", "window_turns")
PROFILE_KEYS = ("v_norm", "mu", "strain_rate", "pressure", "packing_fraction", "shear_stress")

# Published jamming values set beside phi_c(mu): only numbers read, for this study, in the
# text named (an abstract, a page, or a transcription named as such), with its address.
PUBLISHED_FRICTIONLESS = {
    "phi": 0.842, "short": "Katgert 2009",
    "source": ("G. Katgert, 'Flow and Jamming of 2D foams', seminar abstract, Edinburgh, "
               "16 Feb 2009: bidisperse 2D foam bubbles (frictionless) jam at phi_c = 0.842")}
# Silbert's table of 2D bidisperse soft disks jammed by decompression towards zero pressure.
# The paper's table itself could not be read here (its stored text is the abstract); these
# are its numbers as transcribed, table and row named, in another project's benchmark
# (address and commit below), so the page labels them a transcription.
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


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _arr(v) -> np.ndarray:
    return np.array([math.nan if x is None else x for x in np.atleast_1d(v)], dtype=float)


def _fin(values) -> list[float]:
    return [float(v) for v in values if math.isfinite(_f(v))]


def _mean_se(values) -> tuple[float, float, int]:
    """Mean, standard error (std ddof=1 / sqrt n; NaN for one value) and n of the finite
    values."""
    v = np.array(_fin(values))
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def _block(errors) -> float:
    """Block errors of n replicas combined into the error of their mean: sqrt(sum e^2)/n."""
    e = np.array(_fin(errors))
    return float(math.sqrt(np.sum(e ** 2)) / e.size) if e.size else math.nan


# ------------------------------------------------------------------------------ the runs
def slips_fully(p) -> bool:
    """The wheel does not shear the run's first layer (wheel slip above ``SLIP_FULL``)."""
    return _f(p.get("wheel_slip")) > SLIP_FULL


def why_left_out(p) -> str:
    """Why a run enters no mean ("" when it is used)."""
    if not p.get("steady_reached"):
        return p.get("steady", "not steady")
    if slips_fully(p):
        return (f"the wheel slips completely (slip {_f(p.get('wheel_slip')):.3f} > "
                f"{SLIP_FULL:g}: the first layer turns at {1 - _f(p.get('wheel_slip')):.1%} "
                "of the wheel's rate)")
    return ""


def _log10_pkn(p) -> float:
    v = _f(p.get("pressure_over_kn"))
    if not math.isfinite(v):
        kn = _f(p.get("kn"))
        v = _f(p.get("mean_pressure")) / kn if kn > 0 else math.nan
    return math.log10(v) if v > 0 else math.nan


def replica_means(points) -> tuple[list[dict], list[dict]]:
    """One point per (group, packing fraction): the mean over its used replicas (module
    docstring).  Returns ``(means, left_out)``: the runs not used, each with ``why``."""
    groups: dict = {}
    left = []
    for p in points:
        why = why_left_out(p)
        if why:
            left.append({**{k: p.get(k) for k in ("name", "group", "role", "mu", "omega",
                                                   "phi_nominal", "seed", "wheel_slip",
                                                   "rundir")},
                         "why": why, "flag": "not steady" if not p.get("steady_reached")
                         else "wheel slips"})
            continue
        groups.setdefault((p.get("group", ""), p["phi_nominal"]), []).append(p)
    means = []
    for (group, phi), ps in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        ps = sorted(ps, key=lambda p: p["seed"])
        m = {k: v for k, v in ps[0].items() if k not in ("profile", "forces", "series",
                                                         "steadiness", "energy")}
        m["seeds"] = [p["seed"] for p in ps]
        m["n_replicas"] = len(ps)
        m["name"] = f"{group}/phi={phi:g}"
        m["runs"] = [p["name"] for p in ps]
        for k in SCALARS:
            mean, se, n = _mean_se([p.get(k) for p in ps])
            block = _block([p.get(f"{k}_err") for p in ps])
            m[k] = mean
            m[f"{k}_err"] = se if n >= 2 else block
            m[f"{k}_block_err"] = block
        logs = [_log10_pkn(p) for p in ps]
        lm, lse, ln_ = _mean_se(logs)
        m["log10_pkn"] = {"mean": lm, "se": lse, "n": ln_, "values": logs}
        xi = _mean_se([p["fluidity"]["xi_d"] for p in ps])
        m["fluidity"] = {**ps[0]["fluidity"], "xi_d": xi[0],
                         "xi_d_err": xi[1] if xi[2] >= 2 else _f(ps[0]["fluidity"]["xi_d_err"])}
        n = min(len(p["profile"]["distance_d"]) for p in ps)
        prof = {"distance_d": _arr(ps[0]["profile"]["distance_d"])[:n].tolist(),
                "r": _arr(ps[0]["profile"]["r"])[:n].tolist()}
        for k in PROFILE_KEYS:
            a = np.array([_arr(p["profile"][k])[:n] for p in ps])
            with np.errstate(invalid="ignore"):
                prof[k] = np.nanmean(a, axis=0).tolist()
                prof[f"{k}_err"] = ((np.nanstd(a, axis=0, ddof=1) / math.sqrt(len(ps))).tolist()
                                    if len(ps) >= 2 else
                                    _arr(ps[0]["profile"][f"{k}_err"])[:n].tolist())
        m["profile"] = prof
        nf = min(len(p["forces"]["pdf"]) for p in ps)
        pdf = np.array([_arr(p["forces"]["pdf"])[:nf] for p in ps])
        with np.errstate(invalid="ignore"):
            m["forces"] = {"force_centers": _arr(ps[0]["forces"]["force_centers"])[:nf].tolist(),
                           "pdf": np.nanmean(pdf, axis=0).tolist(),
                           "pdf_err": ((np.nanstd(pdf, axis=0, ddof=1) / math.sqrt(len(ps)))
                                       if len(ps) >= 2
                                       else _arr(ps[0]["forces"]["pdf_err"])[:nf]).tolist()}
        m["n_forces"] = int(sum(p.get("n_forces", 0) for p in ps))
        m["steady_reached"] = True
        m["t_start"] = float(np.mean([p["t_start"] for p in ps]))
        m["t_end"] = float(np.mean([p["t_end"] for p in ps]))
        means.append(m)
    return means, left


def _by_group(points) -> dict:
    out: dict = {}
    for p in points:
        out.setdefault(p.get("group", ""), []).append(p)
    return {g: sorted(ps, key=lambda p: p["phi_nominal"]) for g, ps in out.items()}


# ------------------------------------------------------------------------ the transition
def group_transition(ps) -> dict:
    """One group's transition (module docstring): the criterion's crossing with its bracket
    and interval, the hinge fit with its chi^2, the coordination's crossing of Z = 3."""
    from lammpsgran.analysis.transition import LEVEL, crossing, level_crossing, \
        locate_transition
    ps = sorted(ps, key=lambda p: p["phi_nominal"])
    phi = [p["mean_packing_fraction"] for p in ps]
    lc = level_crossing(phi, [p["log10_pkn"]["values"] for p in ps], math.log10(LEVEL))
    hinge = locate_transition(phi, [p["mean_pressure"] for p in ps],
                              [p["mean_pressure_err"] if p["n_replicas"] >= 2 else math.nan
                               for p in ps])
    p0 = ps[0] if ps else {}
    lo, hi = lc["interval"]
    blo, bhi = lc["bracket"]
    return {"group": p0.get("group", ""), "role": p0.get("role", ""), "mu": _f(p0.get("mu")),
            "wall_mu": _f(p0.get("wall_mu")), "omega": _f(p0.get("omega")),
            "scene": p0.get("scene", ""), "criterion": f"P / k_n = {LEVEL:g}",
            "phi_c": lc["phi_c"], "interval": [lo, hi], "open_below": lc["open_below"],
            "open_above": lc["open_above"], "bracket": [blo, bhi], "side": lc["side"],
            "bracketed": bool(math.isfinite(blo) and math.isfinite(bhi)),
            "points": lc["points"], "n_points": len(ps),
            "replicas": [p["n_replicas"] for p in ps],
            "grid": [min(phi) if phi else math.nan, max(phi) if phi else math.nan],
            "hinge": hinge,
            "z_crossing": crossing(phi, [p["coordination"] for p in ps], Z_LEVEL)}


def transitions(means) -> dict:
    """Every group's :func:`group_transition` (group name -> it)."""
    return {g: group_transition(ps) for g, ps in _by_group(means).items() if g}


def transition_row(t) -> dict:
    """One transition as a flat row (the CSVs' and the page's)."""
    h = t["hinge"]
    return {"mu": t["mu"], "wall_mu": t["wall_mu"], "omega_rad_s": t["omega"],
            "group": t["group"], "phi_c": t["phi_c"], "phi_c_lo": t["interval"][0],
            "phi_c_hi": t["interval"][1], "open_below": t["open_below"],
            "open_above": t["open_above"], "bracket_lo": t["bracket"][0],
            "bracket_hi": t["bracket"][1], "bracketed": t["bracketed"], "side": t["side"],
            "n_points": t["n_points"], "grid_lo": t["grid"][0], "grid_hi": t["grid"][1],
            "hinge_phi_c": h["phi_c"] if not h["rejected"] else math.nan,
            "hinge_chi2": h["chi2"], "hinge_dof": h["dof"], "hinge_p": h["p"],
            "hinge_rejected": h["rejected"], "z_crossing": t["z_crossing"]}


def phi_c_vs_mu(tr, scan_omega) -> list[dict]:
    """The scaled cell's transition at the friction scan's wheel speed, per friction."""
    rows = [transition_row(t) for t in tr.values() if t["role"] == "friction"
            or (t["role"] == "rate" and t["omega"] == scan_omega)]
    return sorted(rows, key=lambda r: r["mu"])


def phi_c_vs_omega(tr) -> list[dict]:
    """The seed friction's transition at every wheel speed (slowest first)."""
    return sorted([transition_row(t) for t in tr.values() if t["role"] == "rate"],
                  key=lambda r: r["omega_rad_s"])


def slow_limit(rows) -> dict:
    """Whether the transition has stopped moving as the wheel slows: the two slowest speeds
    whose groups cross the level agree within their intervals (``reached``); ``phi_c`` and
    ``interval`` the slowest one's; ``speeds`` the wheel speeds that cross."""
    crossed = [r for r in rows if math.isfinite(r["phi_c"])]
    out = {"reached": False, "phi_c": math.nan, "interval": [math.nan, math.nan],
           "omega": math.nan, "speeds": [r["omega_rad_s"] for r in crossed],
           "above_at": [r["omega_rad_s"] for r in rows if r["side"] == "above"],
           "below_at": [r["omega_rad_s"] for r in rows if r["side"] == "below"]}
    if not crossed:
        return out
    a = crossed[0]
    out.update(phi_c=a["phi_c"], interval=[a["phi_c_lo"], a["phi_c_hi"]],
               omega=a["omega_rad_s"])
    if len(crossed) >= 2:
        b = crossed[1]
        out["next_omega"], out["next_phi_c"] = b["omega_rad_s"], b["phi_c"]
        out["reached"] = bool(all(math.isfinite(v) for v in (a["phi_c_lo"], a["phi_c_hi"],
                                                              b["phi_c_lo"], b["phi_c_hi"]))
                              and a["phi_c_lo"] <= b["phi_c_hi"]
                              and b["phi_c_lo"] <= a["phi_c_hi"])
    return out


# ----------------------------------------------------------------------------- the regime
def rate_exponents(runs, means) -> list[dict]:
    """The seed friction's local rate exponents: for every packing fraction, every pair of
    neighbouring wheel speeds that both have used replicas there
    (:func:`lammpsgran.analysis.regime.rate_exponent`, in log space, Student's t)."""
    from lammpsgran.analysis.regime import rate_exponent
    used = [p for p in runs if p.get("role") == "rate" and not why_left_out(p)]
    by = {}
    for p in used:
        by.setdefault(p["phi_nominal"], {}).setdefault(p["omega"], []).append(p)
    phi_of = {(m["phi_nominal"]): m["mean_packing_fraction"] for m in means
              if m.get("role") == "rate"}
    rows = []
    for phi in sorted(by):
        speeds = sorted(by[phi])
        for wa, wb in zip(speeds[:-1], speeds[1:]):
            e = rate_exponent([p["mean_pressure"] for p in by[phi][wa]],
                              [p["mean_pressure"] for p in by[phi][wb]], wa, wb)
            ia = _mean_se([p["inertial_number"] for p in by[phi][wa]])[0]
            ib = _mean_se([p["inertial_number"] for p in by[phi][wb]])[0]
            rows.append({"phi_scene": phi, "phi": phi_of.get(phi, phi), **e,
                         "I_slow": ia, "I_fast": ib})
    return rows


def regimes(means, exponents) -> list[dict]:
    """Every point's regime (:func:`lammpsgran.analysis.regime.classify`): its inertial
    number and, for the seed friction's wheel speeds, its local exponent -- the pair with the
    next slower speed, or for the slowest speed the pair with the next faster one."""
    from lammpsgran.analysis.regime import classify, rate_independent
    out = []
    for m in means:
        mine = [e for e in exponents if e["phi_scene"] == m["phi_nominal"]
                and m.get("role") == "rate" and m["omega"] in (e["omega_slow"],
                                                                e["omega_fast"])]
        e = next((e for e in mine if e["omega_fast"] == m["omega"]), None) or \
            next((e for e in mine if e["omega_slow"] == m["omega"]), None)
        n, lo, hi = (e["n"], e["n_lo"], e["n_hi"]) if e else (math.nan,) * 3
        out.append({"group": m["group"], "role": m["role"], "mu": m["mu"],
                    "omega": m["omega"], "phi_scene": m["phi_nominal"],
                    "phi": m["mean_packing_fraction"], "I": m["inertial_number"],
                    "I_err": m["inertial_number_err"], "pressure_over_kn":
                    m["pressure_over_kn"], "wheel_slip": m["wheel_slip"],
                    "n": n, "n_lo": lo, "n_hi": hi,
                    "n_pair": [e["omega_slow"], e["omega_fast"]] if e else [],
                    "rate_independent": rate_independent(lo, hi),
                    "regime": classify(m["inertial_number"], lo, hi)})
    return out


def _range(values) -> list[float]:
    v = _fin(values)
    return [min(v), max(v)] if v else [math.nan, math.nan]


def regime_summary(reg, exponents, scan_omega) -> dict:
    """Counts per regime; the exponents below and at the densest fractions; the quasi-static
    points."""
    counts = {}
    for r in reg:
        counts[r["regime"]] = counts.get(r["regime"], 0) + 1
    phis = sorted({e["phi_scene"] for e in exponents})
    dense = phis[-2:] if phis else []
    return {"counts": counts,
            "quasi_static": [r for r in reg if r["regime"] == "quasi-static"],
            "densest": dense,
            "exponents_densest": [e for e in exponents if e["phi_scene"] in dense],
            "n_range_below": _range([e["n"] for e in exponents if e["phi_scene"] not in dense]),
            "I_range": _range([r["I"] for r in reg]),
            "slowest_omega": min((r["omega"] for r in reg), default=math.nan),
            "I_at_scan": {f"{r['phi_scene']:g}": r["I"] for r in reg
                          if r["role"] == "rate" and r["omega"] == scan_omega}}


# ---------------------------------------------------------------------------- the errors
def error_understatement(means) -> dict:
    """How much the block errors over time understate the replicas' spread: per quantity,
    the ratio (replicas' standard error) / (block errors combined) over the points with 3 or
    more replicas -- median and range."""
    out = {}
    for k in ("mean_pressure", "coordination", "decay_length_d"):
        ratios = []
        for m in means:
            if m["n_replicas"] >= 3:
                se, be = _f(m.get(f"{k}_err")), _f(m.get(f"{k}_block_err"))
                if math.isfinite(se) and be > 0:
                    ratios.append(se / be)
        out[k] = {"median": float(np.median(ratios)) if ratios else math.nan,
                  "range": _range(ratios), "points": len(ratios)}
    return out


def steadiness_summary(runs, groups) -> dict:
    """How many runs are steady, which series held the others back, how many were
    continued and to how many turns."""
    length = {g["name"]: g["duration"] for g in groups}
    longer = [p for p in runs if p.get("group") in length
              and _f(p.get("duration")) > 1.01 * length[p["group"]]]
    limiting, failures = {}, {}
    for p in runs:
        st = p.get("steadiness", {})
        if p.get("steady_reached"):
            lim = st.get("limiting", "")
            limiting[lim] = limiting.get(lim, 0) + 1
        for f in st.get("failures", []):
            key = f.split(" (")[0]
            failures[key] = failures.get(key, 0) + 1
    ke_only = [p for p in runs if p.get("steadiness")
               and p["steadiness"]["kinetic_energy"]["t_steady"] < p["t_start"] - 1e-9]
    return {"runs": len(runs), "steady": sum(bool(p.get("steady_reached")) for p in runs),
            "limiting": limiting, "failures": failures, "continued": len(longer),
            "continued_steady": sum(bool(p.get("steady_reached")) for p in longer),
            "continued_turns": sorted({round(_f(p.get("turns")), 1) for p in longer}),
            "later_than_kinetic": len(ke_only)}


# ------------------------------------------------------------------ shear band and forces
def decay_lengths(means) -> dict:
    """The shear band's decay length per point (points, not runs, are counted)."""
    rows = [{"group": m["group"], "role": m["role"], "mu": m["mu"], "omega": m["omega"],
             "phi": m["mean_packing_fraction"], "phi_scene": m["phi_nominal"],
             "lambda_d": m["decay_length_d"], "lambda_d_err": m["decay_length_d_err"],
             "n_replicas": m["n_replicas"]} for m in means]
    fit = [r for r in rows if math.isfinite(_f(r["lambda_d"]))]
    scaled = [r for r in fit if r["role"] != "experiment"]
    return {"points": rows, "with_fit": len(fit), "n_points": len(rows),
            "range_scaled": _range([r["lambda_d"] for r in scaled]),
            "range_experiment": _range([r["lambda_d"] for r in fit
                                        if r["role"] == "experiment"])}


def force_tails(means) -> dict:
    """The force tail's beta per point with at least ``MIN_FORCES`` contact forces; the most
    loaded point's; the range."""
    rows = [{"group": m["group"], "role": m["role"], "mu": m["mu"], "omega": m["omega"],
             "phi_scene": m["phi_nominal"], "beta": m["force_tail"],
             "beta_err": m["force_tail_err"], "pressure": m["mean_pressure"],
             "pressure_over_kn": m["pressure_over_kn"], "n_forces": m["n_forces"]}
            for m in means if m.get("n_forces", 0) >= MIN_FORCES
            and math.isfinite(_f(m["force_tail"]))]
    top = max(rows, key=lambda r: _f(r["pressure"]), default=None)
    return {"points": rows, "most_loaded": top, "range": _range([r["beta"] for r in rows]),
            "skipped": [m["name"] for m in means if m.get("n_forces", 0) < MIN_FORCES]}


def mu_profiles(means, scan_omega) -> dict:
    """At the most loaded packing fraction of the seed friction: the stress ratio against
    ``(R_i / r)^2`` more than 3 kernel widths from either wall, its slope ``mu_w`` (least
    squares through 0: torque balance ``mu = mu_w (R_i / r)^2`` where P is uniform) and
    range, and the fluidity length, per wheel speed."""
    rate = [m for m in means if m["role"] == "rate" and math.isfinite(_f(m["mean_pressure"]))]
    if not rate:
        return {"phi_scene": math.nan, "speeds": []}
    top = max(rate, key=lambda m: m["mean_pressure"])["phi_nominal"]
    rows = []
    for m in sorted([m for m in rate if m["phi_nominal"] == top], key=lambda m: m["omega"]):
        pr = {c: _arr(v) for c, v in m["profile"].items()}
        x, r = pr["distance_d"], pr["r"]
        w_d = m["width"] / m["d_mean"]
        x_max = (m["outer_radius"] - m["inner_radius"]) / m["d_mean"]
        inner = (x >= 3 * w_d) & (x <= x_max - 3 * w_d) & np.isfinite(pr["mu"])
        s2 = (m["inner_radius"] / r) ** 2
        mu = np.abs(pr["mu"])
        mu_w = float(np.sum(mu[inner] * s2[inner]) / np.sum(s2[inner] ** 2)) \
            if inner.sum() >= 3 else math.nan
        rows.append({"omega": m["omega"], "mu_w": mu_w, "inner": inner.tolist(),
                     "mu_min": float(np.nanmin(mu[inner])) if inner.any() else math.nan,
                     "mu_max": float(np.nanmax(mu[inner])) if inner.any() else math.nan,
                     "xi_d": _f(m["fluidity"]["xi_d"]), "xi_d_err": _f(m["fluidity"]["xi_d_err"]),
                     "name": m["name"]})
    return {"phi_scene": top, "speeds": rows}


def g2_fit(g2) -> dict:
    """The line G^2 = a P + b through every image of the study."""
    from lammpsgran.analysis.gsquared import line_fit
    X = [x for g in g2 for x in _arr(g["image_pressure"]).tolist()]
    Y = [y for g in g2 for y in _arr(g["image_g2"]).tolist()]
    a, b, ae, be, r, n = line_fit(X, Y)
    return {"slope": a, "slope_err": ae, "intercept": b, "intercept_err": be, "r": r, "n": n}


def experiment_cell(means, tr, scan_omega) -> dict:
    """The experiment's own cell against the scaled cell at the same rim speed: both
    transitions, the pressure ratio and both decay lengths at the fractions both ran."""
    exp = {m["phi_nominal"]: m for m in means if m["role"] == "experiment"}
    scaled = {m["phi_nominal"]: m for m in means if m["role"] == "rate"
              and m["omega"] == scan_omega}
    te = next((t for t in tr.values() if t["role"] == "experiment"), None)
    ts = next((t for t in tr.values() if t["role"] == "rate" and t["omega"] == scan_omega),
              None)
    common = []
    for phi in sorted(set(exp) & set(scaled)):
        e, s = exp[phi], scaled[phi]
        common.append({"phi_scene": phi, "pressure_ratio": _f(e["mean_pressure"])
                       / _f(s["mean_pressure"]) if _f(s["mean_pressure"]) > 0 else math.nan,
                       "lambda_experiment": e["decay_length_d"],
                       "lambda_scaled": s["decay_length_d"], "I_experiment":
                       e["inertial_number"], "I_scaled": s["inertial_number"]})
    return {"transition": transition_row(te) if te else None,
            "scaled": transition_row(ts) if ts else None,
            "common": common}


# ------------------------------------------------------------------------------ wall time
def wall_time(sessions: list) -> dict:
    """The study's wall time from its sessions (``sessions.json``: a study stopped and
    resumed is the sum of its sessions) and its split: runs, the continued runs that were
    not steady, analyses, G^2, results, page; and the worker time of the runs per group."""
    rows = sessions or []
    keys = ("runs_s", "extend_s", "analysis_s", "g2_s", "results_s", "report_s")
    parts = {k: sum(_f(r.get(k)) for r in rows if math.isfinite(_f(r.get(k)))) for k in keys}
    total = sum(_f(r.get("total_s")) for r in rows if math.isfinite(_f(r.get("total_s"))))
    cluster = next((r.get("cluster") for r in rows if r.get("cluster")), "?")
    worker = next((r.get("worker_run_s") for r in reversed(rows) if r.get("worker_run_s")),
                  {}) or {}
    return {"total_s": total, **parts, "sessions": len(rows), "cluster": cluster,
            "worker_run_s": worker, "worker_total_s": float(sum(_fin(worker.values())))}


# ----------------------------------------------------------------------------- comparison
def _fmt(v, e=None, digits=3) -> str:
    v = _f(v)
    if not math.isfinite(v):
        return "-"
    s = f"{v:.{digits}g}"
    if e is not None and math.isfinite(_f(e)):
        s += f" +- {_f(e):.2g}"
    return s


def _pc(r) -> str:
    if not math.isfinite(_f(r.get("phi_c"))):
        return {"above": "below the grid (every fraction above the level)",
                "below": "above the grid (no fraction reaches the level)"}.get(r.get("side"),
                                                                                "none")
    lo, hi = _f(r["phi_c_lo"]), _f(r["phi_c_hi"])
    iv = (f" ({lo:.4f}-{hi:.4f}{', open' if r['open_below'] or r['open_above'] else ''})"
          if math.isfinite(lo) else " (no interval: a fraction with one replica)")
    return f"{r['phi_c']:.4f}{iv}"


def comparison(res) -> list[dict]:
    """Item by item against the experiment: ours beside the published value, its source, and
    what the data show about the difference (from these results, not a guess)."""
    rows = res["phi_c_vs_mu"]
    reg, rs = res["regimes"], res["regime_summary"]
    sl = res["slow_limit"]
    qs = rs["quasi_static"]
    qs_text = (f"{len(qs)} quasi-static point{'s' if len(qs) != 1 else ''} ("
               + ", ".join(f"phi = {r['phi_scene']:g} at {r['omega']:g} rad/s" for r in qs)
               + ")" if qs else "no quasi-static point")
    scan_I = [r["I"] for r in reg if r["role"] in ("rate", "friction")
              and r["omega"] == res["spec"]["scan_omega"]]
    I_lo, I_hi = _range(scan_I)
    out = []
    seed = next((r for r in rows if r["mu"] == MU_SEED), None)
    ours = ("; ".join(f"mu = {r['mu']:g}: {_pc(r)}" for r in rows)
            + f" (P / k_n = 1e-4 at {res['spec']['scan_omega']:g} rad/s, walls' mu "
            f"{res['spec']['wall_mu']:g})")
    if math.isfinite(sl["phi_c"]):
        ours += (f"; mu = 0.28 at the slowest wheel that crosses ({sl['omega']:g} rad/s): "
                 f"{sl['phi_c']:.4f}")
    qs_phic = [r for r in qs if seed and math.isfinite(seed["phi_c"])]
    why = (f"the transition points at {res['spec']['scan_omega']:g} rad/s are not "
           f"quasi-static: their layers' inertial numbers span I = {I_lo:.2g}-{I_hi:.2g} "
           f"(quasi-static needs I < 1e-3 and n near 0); {qs_text}. "
           + (f"phi_c at the two slowest speeds that cross ({sl['omega']:g} and "
              f"{_f(sl.get('next_omega')):g} rad/s) agrees within their 95% intervals, "
              "the study's rule for the slow-wheel limit; no slower wheel was run"
              if sl["reached"] else
              "The slow-wheel limit of phi_c is not reached: it still moves between the "
              "slowest speeds that cross, or too few cross")
           + (". So no number of ours is set against 0.776" if not qs else
              ". Only the quasi-static points' transition is comparable with 0.776"))
    out.append({"quantity": "phi_c (the stress carried by a rigid network: P / k_n = 1e-4)",
                "ours": ours, "published": f"{HOWELL_PHI_C} (the sheared photoelastic disks, "
                "quasi-static); 2D frictional jamming, static and decompressed: " + ", ".join(
                    f"{v:.3f} at mu = {m:g}" for m, v in zip(SILBERT_2D["mu"], SILBERT_2D["phi"])
                    if m in (0.1, 0.5, 1.0)),
                "source": "Howell, Behringer & Veje, PRL 82, 5241 (1999), abstract; Silbert, "
                          "Soft Matter 6, 2918 (2010), Table I, 2D row, as transcribed",
                "why": why, "comparable": bool(qs_phic)})
    ex = res["rate_exponents"]
    dense = rs["exponents_densest"]
    def n_iv(e):
        if math.isfinite(_f(e["n_lo"])) and math.isfinite(_f(e["n_hi"])):
            return f"{e['n']:.2f} [{e['n_lo']:.2f}, {e['n_hi']:.2f}]"
        return f"{e['n']:.2f} (no interval: one replica)"

    n_text = ", ".join(f"{n_iv(e)} at phi = {e['phi_scene']:g}, {e['omega_slow']:g}-"
                       f"{e['omega_fast']:g} rad/s" for e in dense) or "none measured"
    lo, hi = rs["n_range_below"]
    out.append({"quantity": "rate dependence of the stress: n = d ln P / d ln Omega",
                "ours": (f"n = {lo:.2f}-{hi:.2f} below the densest fractions; at the densest "
                         f"(95% intervals, Student's t): {n_text}" if ex else "no rate series"),
                "published": "rate-independent in the slowly sheared experiment; later Duke "
                             "work: the stress grows linearly in ln(shear rate) (weak, not "
                             "none)",
                "source": "Howell et al. (1999), abstract; Behringer, Bi, Chakraborty, Henkes "
                          "& Hartley, arXiv:0810.4891 (abstract)",
                "why": (f"the sheared layers' inertial numbers are I = {rs['I_range'][0]:.2g}-"
                        f"{rs['I_range'][1]:.2g} over every point, "
                        + (f"{rs['I_range'][0] / 1e-3:.0f} times the quasi-static bound 1e-3 "
                           "or more" if rs['I_range'][0] >= 1e-3 else
                           "some below the quasi-static bound 1e-3")
                        + ", so the stress carries the grains' inertia "
                        "(Bagnold's n = 2 for a volume-controlled inertial flow) wherever "
                        f"n is well above 0; {qs_text}")})
    lam = res["decay_lengths"]
    out.append({"quantity": "shear band: decay length of v_theta, in mean diameters",
                "ours": (f"{lam['range_scaled'][0]:.2f}-{lam['range_scaled'][1]:.2f} d in the "
                         f"scaled cell ({lam['with_fit']} of {lam['n_points']} points with a "
                         "fit)" + (f"; {lam['range_experiment'][0]:.2f}-"
                                   f"{lam['range_experiment'][1]:.2f} d in the experiment's "
                                   "cell" if math.isfinite(lam["range_experiment"][0]) else "")),
                "published": "the experiment's own number is in Veje, Howell & Behringer's "
                             "body, which could not be read for this study; Couette shear "
                             "bands in general: 'a typical thickness of five to ten grain "
                             "diameters'",
                "source": "Veje, Howell & Behringer, PRE 59, 739 (1999) (not read); Fenistein, "
                          "van de Meent & van Hecke, cond-mat/0310409, introduction",
                "why": "no number of the experiment to set it against"
                       + ("; see the experiment's cell below for how the band changes with "
                          "the cell's size" if math.isfinite(lam["range_experiment"][0])
                          else "")})
    ft = res["force_tails"]
    top = ft["most_loaded"]
    out.append({"quantity": "force distribution's tail: P(f/<f>) ~ exp(-beta f/<f>) on [1, 4]",
                "ours": (f"beta = {_fmt(top['beta'], top['beta_err'])} in the most loaded point "
                         f"({top['group']}, phi = {top['phi_scene']:g}); the points span "
                         f"{ft['range'][0]:.2f}-{ft['range'][1]:.2f}" if top else "no tail fit"),
                "published": "Howell et al.'s abstract: the force distributions change as "
                             "gamma -> gamma_c (no exponent there); a static 3D bead pack: "
                             "beta = 1.8",
                "source": "Howell et al. (1999), abstract; Lovoll, Maloy & Flekkoy, PRE 60 "
                          "(5) (1999), abstract (a different, static 3D system)",
                "why": "no exponent of the experiment was read to compare with"})
    return out


# ------------------------------------------------------------------------------ the whole
def compute(study: dict) -> dict:
    """The study's results (module docstring) from what :func:`~.runs.run_study` gathered:
    ``spec``, ``groups``, ``points`` (every finished run's analysis), ``g2``,
    ``stress_optic``, ``missing``, ``expected``, ``timing``, ``sessions``."""
    spec, groups = study["spec"], study["groups"]
    runs = study["points"]
    for p in runs:
        p["used"] = not why_left_out(p)
        p["left_out_because"] = why_left_out(p)
        p["slips_fully"] = slips_fully(p)
    means, left = replica_means(runs)
    tr = transitions(means)
    scan = spec["scan_omega"]
    exps = rate_exponents(runs, means)
    reg = regimes(means, exps)
    omega_rows = phi_c_vs_omega(tr)
    res = {"version": RESULTS_VERSION, "spec": spec, "groups": groups, "runs": runs,
           "points": means, "left_out": left, "missing": study.get("missing", []),
           "expected": study.get("expected", len(runs)), "g2": study.get("g2", []),
           "stress_optic": study.get("stress_optic", math.nan),
           "timing": study.get("timing", {}), "sessions": study.get("sessions", []),
           "constants": {"slip_full": SLIP_FULL, "howell_phi_c": HOWELL_PHI_C,
                         "z_level": Z_LEVEL, "min_forces": MIN_FORCES},
           "transitions": tr, "transition_rows": [transition_row(t) for t in tr.values()],
           "phi_c_vs_mu": phi_c_vs_mu(tr, scan),
           "phi_c_vs_omega": omega_rows, "slow_limit": slow_limit(omega_rows),
           "rate_exponents": exps, "regimes": reg,
           "regime_summary": regime_summary(reg, exps, scan),
           "error_understatement": error_understatement(means),
           "steadiness": steadiness_summary(runs, groups),
           "decay_lengths": decay_lengths(means), "force_tails": force_tails(means),
           "mu_profiles": mu_profiles(means, scan), "g2_fit": g2_fit(study.get("g2", [])),
           "experiment_cell": experiment_cell(means, tr, scan),
           "wall_time": wall_time(study.get("sessions", [])),
           "published": {"frictionless": PUBLISHED_FRICTIONLESS, "silbert_2d": SILBERT_2D,
                         "jamming": PUBLISHED_JAMMING}}
    from lammpsgran.analysis.regime import CONFIDENCE, I_COLLISIONAL, I_QUASI_STATIC, N_QS
    from lammpsgran.analysis.transition import LEVEL, REJECT_P
    res["constants"].update(level=LEVEL, reject_p=REJECT_P, confidence=CONFIDENCE,
                            I_quasi_static=I_QUASI_STATIC, I_collisional=I_COLLISIONAL,
                            n_qs=N_QS)
    res["comparison"] = comparison(res)
    return res


def load(out) -> dict:
    """The results a study wrote (``out/study.json``)."""
    path = Path(out) / "study.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no study here (run `lammpsgran study couette --out "
                                f"{out}` first)")
    return json.loads(path.read_text())


def recompute(out, note: str | None = None) -> dict:
    """:func:`compute` again from the analyses ``out/study.json`` holds (after a change to
    this module; nothing is run or analysed).  ``note``: replaces the design's note (the
    ``--note`` option) when given."""
    saved = load(out)
    if note is not None:
        saved["spec"]["note"] = note
    return compute({"spec": saved["spec"], "groups": saved["groups"],
                    "points": saved["runs"], "g2": saved.get("g2", []),
                    "stress_optic": saved.get("stress_optic", math.nan),
                    "missing": saved.get("missing", []), "expected": saved.get("expected"),
                    "timing": saved.get("timing", {}), "sessions": saved.get("sessions", [])})
