"""Report figures of the granular analysis of one run, each with a CSV of what it plots.

``granular_figures(run, out_dir) -> [{"src", "caption", "csv"}, ...]`` writes PNGs (and
CSVs) into ``out_dir`` and returns their file names (relative to ``out_dir``; ``csv`` None
for a map) with a caption that ends in a one-line reading of the figure.  What is drawn
depends on the scene: annuli get the Couette profiles (velocity with the shear-band fit,
spin and fluctuations, packing fraction and pressure, mu against (R_i/r)^2, the wheel
torque); boxes get maps of the packing fraction and the pressure; every granular run gets
the force distribution, coordination and fabric, force chains and the G^2 calibration.
Averages are over the steady part (:func:`.summary.default_start`: from the steady-state
start of :mod:`.steady`, at most half-way).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lammpsgran.plotting import save_figure, write_columns_csv
from lammpsgran.laws import law_of
from lammpsgran.scene.kind import FLOW_MIN_DISKS

from lammpsgran.plotting import pyplot

from .frames import run_analyses

G2_FRAMES = 4        # frames rendered for the G^2 calibration (each costs a full solve)
# fewer free disks make no network or continuum (a two-disk collision): the rule by which
# lammpsgran.scene.kind calls such a scene a collision scene, not a flow
MIN_DISKS = FLOW_MIN_DISKS


_csv = write_columns_csv      # a figure's data beside it
_save = save_figure


def _eb(ax, x, y, e, **kw):
    ax.errorbar(x, y, yerr=e, fmt=kw.pop("fmt", "."), ms=kw.pop("ms", 3), capsize=1.5,
                elinewidth=0.7, **kw)


def _window_note(a) -> str:
    b = a.blocks
    return (f"Averaged over t = {b.t_start:.3g}-{b.t_end:.3g} s ({b.n_frames} frames); error "
            f"bars: {b.n_blocks} blocks of {b.block_time:.3g} s.")


# ------------------------------------------------------------------------ annulus figures
def _couette_figures(C, out: Path, tag: str) -> list[dict]:
    plt = pyplot()
    dom = C.domain
    x = C.results.distance_d
    xmax = (dom.r_out - dom.r_in) / dom.d_mean
    sel = (x >= 0) & (x <= xmax)
    sub = np.flatnonzero(sel)[::2]          # nodes are w/4 apart: every other one is plenty
    res, err = C.results, C.results
    figs = []
    note = _window_note(C)
    w_d = C.width / dom.d_mean

    # velocity profile and the shear-band fit
    fig, ax = plt.subplots(figsize=(6.4, 4))
    _eb(ax, x[sub], res["v_norm"][sub], err["v_norm_err"][sub], label="v_theta / (Omega R_i)")
    lam, lam_e = res["decay_length_d"], res["decay_length_d_err"]
    if math.isfinite(lam):
        lo, hi = res["fit_window_d"]
        xx = np.linspace(lo, hi, 50)
        ax.plot(xx, res["decay_amplitude"] * np.exp(-xx / lam), "r-", lw=2,
                label=f"exp fit on [{lo:.1f}, {hi:.1f}] d: lambda = {lam:.2f} +- {lam_e:.2f} d")
    pos = res["v_norm"][sel]
    pos = pos[np.isfinite(pos) & (pos > 0)]
    if pos.size:     # a wheel that does not move (a v0 run at rest) has nothing to log-scale
        ax.set_yscale("log")
        ax.set_ylim(max(pos.min() * 0.5, 1e-4), 1.5)
    ax.set_xlabel("distance from the wheel (r - R_i) / d")
    ax.set_ylabel(r"$v_\theta / (\Omega R_i)$")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"kernel width w = {w_d:.2g} d, d = {dom.d_mean * 1e3:.3g} mm", fontsize=9)
    name = f"{tag}-couette-velocity"
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "distance_d": x[sel], "r_m": C.r[sel], "v_norm": res["v_norm"][sel],
        "v_norm_err": err["v_norm_err"][sel]}),
        "caption": (f"Azimuthal velocity of the disks against the distance from the wheel "
                    f"(Veje, Howell & Behringer 1999 measured an exponential decay over a few "
                    f"diameters). {note} Reading: the shear band decays over lambda = "
                    f"{lam:.2f} +- {lam_e:.2f} mean diameters; the first layer slips "
                    f"({100 * res['wheel_slip']:.0f}% slower than the wheel).")})

    # spin and velocity fluctuations
    fig, ax = plt.subplots(figsize=(6.4, 4))
    _eb(ax, x[sub], res["spin_norm"][sub], err["spin_norm_err"][sub], label="spin omega / Omega")
    _eb(ax, x[sub], res["dv_norm"][sub], err["dv_norm_err"][sub],
        label="fluctuation delta v / (Omega R_i)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("distance from the wheel (r - R_i) / d")
    ax.set_ylabel("normalised by the wheel's Omega, Omega R_i")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    name = f"{tag}-couette-spin"
    k_dv = int(np.nanargmax(np.where(sel, res["dv_norm"], np.nan)))
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "distance_d": x[sel], "spin_norm": res["spin_norm"][sel],
        "spin_norm_err": err["spin_norm_err"][sel], "dv_norm": res["dv_norm"][sel],
        "dv_norm_err": err["dv_norm_err"][sel]}),
        "caption": (f"Disk spin and rms velocity fluctuation (about the local mean velocity) "
                    f"against the distance from the wheel. {note} Reading: the fluctuations "
                    f"peak at {res['dv_norm'][k_dv]:.2g} Omega R_i, {x[k_dv]:.1f} d from the "
                    f"wheel; the spin is {res['spin_norm'][sel][0]:.2g} Omega at the wheel.")})

    # packing fraction and pressure
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    _eb(a1, x[sub], res["packing_fraction"][sub], err["packing_fraction_err"][sub])
    a1.set_xlabel("distance from the wheel (r - R_i) / d")
    a1.set_ylabel("packing fraction phi")
    a1.grid(alpha=0.3)
    _eb(a2, x[sub], res["pressure"][sub], err["pressure_err"][sub], label="P (total)")
    _eb(a2, x[sub], res["pressure_kinetic"][sub], err["pressure_kinetic_err"][sub],
        label="kinetic part")
    a2.set_xlabel("distance from the wheel (r - R_i) / d")
    a2.set_ylabel("pressure P [N/m]")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    name = f"{tag}-couette-density-pressure"
    bulk = sel & (x > 3 * w_d + 0.5) & (x < xmax - 3 * w_d - 0.5)
    phi_b = float(np.nanmean(res["packing_fraction"][bulk])) if bulk.any() else math.nan
    phi_w = float(res["packing_fraction"][np.flatnonzero(sel & (x >= 0.5))[0]])
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "distance_d": x[sel], "packing_fraction": res["packing_fraction"][sel],
        "packing_fraction_err": err["packing_fraction_err"][sel],
        "pressure_N_per_m": res["pressure"][sel], "pressure_err": err["pressure_err"][sel],
        "pressure_kinetic": res["pressure_kinetic"][sel],
        "pressure_kinetic_err": err["pressure_kinetic_err"][sel]}),
        "caption": (f"Coarse-grained packing fraction and pressure (compression positive, "
                    f"N/m of the 2D layer; divide by the thickness for Pa; walls enter as the "
                    f"boundary term). Near the walls the kernel reaches outside the material, "
                    f"so the first and last 3 w are smoothed edges. {note} Reading: phi = "
                    f"{phi_w:.3f} half a diameter from the wheel against {phi_b:.3f} in the "
                    f"bulk; mean pressure {res['mean_pressure']:.3g} +- "
                    f"{err['mean_pressure_err']:.2g} N/m.")})

    # mu against (R_i / r)^2 (Kamrin & Koval 2012)
    fig, ax = plt.subplots(figsize=(6.4, 4))
    with np.errstate(divide="ignore"):
        s2 = (dom.r_in / C.r) ** 2
    inner = sel & (x >= 3 * w_d) & (x <= xmax - 3 * w_d)
    sub2 = np.flatnonzero(inner)[::2]
    _eb(ax, s2[sub2], res["mu"][sub2], err["mu_err"][sub2], label="mu = tau / P")
    mu_w = math.nan
    ok = inner & np.isfinite(res["mu"])
    if ok.sum() >= 3:
        mu_w = float(np.sum(res["mu"][ok] * s2[ok]) / np.sum(s2[ok] ** 2))
        xx = np.linspace(0, s2[ok].max(), 20)
        ax.plot(xx, mu_w * xx, "r-", label=f"torque balance mu_w (R_i/r)^2, mu_w = {mu_w:.3f}")
    ax.set_xlabel("(R_i / r)^2")
    ax.set_ylabel("stress ratio mu = tau / P")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    name = f"{tag}-couette-mu"
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "r_m": C.r[inner], "Ri_over_r_sq": s2[inner], "mu": res["mu"][inner],
        "mu_err": err["mu_err"][inner], "shear_stress_N_per_m": res["shear_stress"][inner],
        "shear_stress_err": err["shear_stress_err"][inner],
        "strain_rate_per_s": res["strain_rate"][inner],
        "inertial_number": res["inertial_number"][inner]}),
        "caption": (f"Stress ratio against (R_i/r)^2, more than 3 w from either wall. Torque "
                    f"balance makes r^2 tau constant, so mu = mu_w (R_i/r)^2 where P is "
                    f"uniform (Kamrin & Koval, PRL 108, 178301 (2012)). {note} Reading: the "
                    f"least-squares mu_w is {mu_w:.3f}; departures from the line are where "
                    f"P(r) varies.")})

    # wheel torque: series and the torque-balance check
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    t = C.times
    T = C.results.series["wheel_torque"]
    a1.plot(t, T * 1e3, lw=0.6, color="0.4", label="per frame")
    Tm, Te = res["wheel_torque"], res["wheel_torque_err"]
    a1.axhline(Tm * 1e3, color="r", label=f"mean {Tm * 1e3:.3g} +- {Te * 1e3:.2g} mN m")
    a1.axhspan((Tm - Te) * 1e3, (Tm + Te) * 1e3, color="r", alpha=0.2)
    a1.set_xlabel("time [s]")
    a1.set_ylabel("wheel torque on the grains [mN m]")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    _eb(a2, x[sub], res["torque_profile"][sub] * 1e3, err["torque_profile_err"][sub] * 1e3,
        label="2 pi r^2 tau(r)")
    a2.axhline(Tm * 1e3, color="r", label="wheel torque")
    a2.axhline(-res["outer_torque"] * 1e3, color="g", ls="--", label="- outer ring torque")
    a2.set_xlabel("distance from the wheel (r - R_i) / d")
    a2.set_ylabel("torque [mN m]")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    name = f"{tag}-couette-torque"
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "time_s": t, "wheel_torque_N_m": T, "outer_torque_N_m": C.results.series["outer_torque"]}),
        "caption": (f"Left: torque the wheel applies to the grains, from the wheel contacts at "
                    f"each frame. Right: the torque carried across each circle, 2 pi r^2 tau "
                    f"(contact plus kinetic shear stress), which torque balance makes equal to "
                    f"it in steady state. {note} Reading: wheel {Tm * 1e3:.3g} +- "
                    f"{Te * 1e3:.2g} mN m, outer ring {res['outer_torque'] * 1e3:.3g} mN m.")})
    return figs


def _box_figures(F, out: Path, tag: str) -> list[dict]:
    plt = pyplot()
    res = F.results
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    ext = (F.x[0], F.x[-1], F.y[0], F.y[-1])
    im = a1.imshow(res.packing_fraction, origin="lower", extent=ext, cmap="viridis")
    fig.colorbar(im, ax=a1, label="packing fraction phi")
    im = a2.imshow(res.pressure, origin="lower", extent=ext, cmap="magma")
    fig.colorbar(im, ax=a2, label="pressure P [N/m]")
    xlo, xhi, ylo, yhi = F.domain.bounds
    pad = 1.5 * F.domain.d_max
    for ax in (a1, a2):
        ax.plot([xlo, xhi, xhi, xlo, xlo], [ylo, ylo, yhi, yhi, ylo], "w-", lw=0.8)
        ax.set_xlim(xlo - pad, xhi + pad)
        ax.set_ylim(ylo - pad, yhi + pad)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    name = f"{tag}-fields"
    rel = res.pressure_err / np.where(np.abs(res.pressure) > 0, np.abs(res.pressure), np.nan)
    inside = ((F.x[None, :] > xlo) & (F.x[None, :] < xhi) & (F.y[:, None] > ylo)
              & (F.y[:, None] < yhi))
    return [{"src": _save(fig, out / f"{name}.png"), "csv": None,
             "caption": (f"Coarse-grained packing fraction and pressure (Gaussian kernel w = "
                         f"{F.width * 1e3:.3g} mm; compression positive, N/m; white: the "
                         f"walls' line). {_window_note(F)} Reading: mean packing fraction "
                         f"{res.mean_packing_fraction:.3f}, mean pressure "
                         f"{res.mean_pressure:.3g} +- {res.mean_pressure_err:.2g} N/m; median "
                         f"relative error of P inside the walls "
                         f"{np.nanmedian(rel[inside]) * 100:.0f}%.")}]


# ------------------------------------------------------------------------ network figures
def _network_figures(N, out: Path, tag: str) -> list[dict]:
    plt = pyplot()
    figs = []
    note = _window_note(N)
    r = N.results
    name = f"{tag}-force-distribution"
    fig = N.plot(None)
    ax = fig.axes[0]
    ax.set_title(f"{int(np.nansum(N._acc.total['ftot']))} contact forces", fontsize=9)
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "f_over_mean": r["force_centers"], "pdf": r["pdf"], "pdf_err": r["pdf_err"]}),
        "caption": (f"Distribution of the normal contact forces, normalised by the mean of each "
                    f"frame (wall contacts included), with the exponential tail fitted on "
                    f"[{N.tail_from:g}, {N.tail_to:g}]. {note} Reading: P(f/<f>) ~ "
                    f"exp(-{r['force_tail']:.2f} f/<f>) (+- {r['force_tail_err']:.2f}); "
                    f"{100 * r['tail_fraction']:.0f}% of the contacts carry more than the "
                    f"mean.")})

    fig = plt.figure(figsize=(10, 3.8), layout="constrained")
    a1 = fig.add_subplot(1, 2, 1)
    k = np.arange(r["z_distribution"].size)
    a1.bar(k, r["z_distribution"], yerr=r["z_distribution_err"], capsize=2, color="C0")
    a1.set_xlabel("contacts per disk (non-rattlers)")
    a1.set_ylabel("fraction of disks")
    a1.grid(alpha=0.3)
    a2 = fig.add_subplot(1, 2, 2, projection="polar")
    th = np.radians(np.concatenate([r["normal_angles"], r["normal_angles"] + 180]))
    p = np.concatenate([r["normal_pdf"], r["normal_pdf"]])
    a2.bar(th, p, width=np.radians(5), color="C1", alpha=0.8)
    tt = np.linspace(0, 2 * np.pi, 200)
    a, tf = r["anisotropy"], math.radians(r["fabric_angle"])
    a2.plot(tt, (1 + a * np.cos(2 * (tt - tf))) / 180.0, "k-", lw=1)
    ref = "e_r (radial, 0 deg)" if N.polar else "x (0 deg)"
    a2.set_title(f"contact normals from {ref} [1/deg]", fontsize=9)
    a2.set_rlabel_position(112)
    a2.tick_params(axis="y", labelsize=7)
    name = f"{tag}-coordination-fabric"
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "contacts": k, "fraction": r["z_distribution"], "fraction_err": r["z_distribution_err"],
        "normal_angle_deg": r["normal_angles"], "normal_pdf": r["normal_pdf"],
        "normal_pdf_err": r["normal_pdf_err"]}),
        "caption": (f"Left: contacts per free disk, rattlers (fewer than 2 contacts, removed "
                    f"iteratively) excluded. Right: distribution of the contact-normal "
                    f"directions and the fabric tensor's (1 + a cos 2(theta - theta_F))/pi. "
                    f"{note} Reading: Z = {r['coordination']:.2f} +- "
                    f"{r['coordination_err']:.2f}, rattlers {100 * r['rattler_fraction']:.0f}%,"
                    f" fabric anisotropy a = {a:.3f} along {r['fabric_angle']:.0f} deg.")})

    fig = plt.figure(figsize=(14, 4.3), layout="constrained")
    a0 = fig.add_subplot(1, 3, 1)
    N.plot_chains(a0)
    a1 = fig.add_subplot(1, 3, 2)
    L = r["chain_lengths"]
    okL = L >= N.min_chain
    a1.bar(L[okL], r["chain_length_pdf"][okL], yerr=r["chain_length_pdf_err"][okL], capsize=1,
           color="crimson")
    a1.set_yscale("log")
    a1.set_xlabel(f"chain length [disks] (last bar: {L[-1]} or more)")
    a1.set_ylabel("fraction of chains")
    a1.grid(alpha=0.3)
    a2 = fig.add_subplot(1, 3, 3)
    a2.bar(r["chain_angles"], r["chain_angle_pdf"], width=180 / r["chain_angles"].size * 0.9,
           yerr=r["chain_angle_pdf_err"], capsize=1, color="crimson")
    a2.set_xlabel("chain orientation from " + ("the radial direction" if N.polar else "x")
                  + " [deg]")
    a2.set_ylabel("probability density [1/deg]")
    a2.grid(alpha=0.3)
    name = f"{tag}-force-chains"
    mean_len = float(np.nansum(L * np.nan_to_num(r["chain_length_pdf"])))
    figs.append({"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "length": L[okL], "length_fraction": r["chain_length_pdf"][okL],
        "length_fraction_err": r["chain_length_pdf_err"][okL],
        "angle_deg": r["chain_angles"], "angle_pdf": r["chain_angle_pdf"],
        "angle_pdf_err": r["chain_angle_pdf_err"]}),
        "caption": (f"Force chains: disks whose major principal stress exceeds the mean, linked "
                    f"where the branch lies within {N.chain_angle:g} deg of both disks' major "
                    f"stress directions, groups of at least {N.min_chain} (Peters et al. "
                    f"2005); left the last frame, then length and orientation distributions. "
                    f"{note} Reading: {r['chains_per_frame']:.1f} chains per frame holding "
                    f"{100 * r['chain_fraction']:.0f}% of the disks, mean length "
                    f"{mean_len:.1f} disks.")})
    return figs


def _g2_window(run, start: float) -> dict:
    """The frames the G^2 calibration renders: ``G2_FRAMES`` or so, evenly from ``start``."""
    from .frames import frame_times
    first, last, n = frame_times(run)
    k0 = int(math.ceil((start - first) / max(last - first, 1e-300) * (n - 1)))
    # ceil: (n - k0) // G2_FRAMES rendered G2_FRAMES + 1 frames whenever it divided evenly
    # or nearly (5 of 51); each costs a full elastic solve and render
    return {"start": k0, "step": max(1, -(-(n - k0) // G2_FRAMES))}


def _g2_figure(G, out: Path, tag: str) -> list[dict]:
    r = G.results
    if not r["disk_g2"].size or not math.isfinite(r["slope"]):
        return []
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    G.plot(a1)
    a2.errorbar(r["image_pressure"], r["image_g2"], fmt="o", ms=4)
    if math.isfinite(r["image_slope"]):
        xx = np.linspace(0, np.nanmax(r["image_pressure"]), 10)
        a2.plot(xx, r["image_slope"] * xx + r["image_intercept"], "r-",
                label=f"r = {r['image_r']:.2f}")
        a2.legend(fontsize=8)
    a2.set_xlabel("contact pressure of the frame [N/m]")
    a2.set_ylabel("mean G^2 over the disks [1/px^2]")
    a2.grid(alpha=0.3)
    name = f"{tag}-gsquared"
    return [{"src": _save(fig, out / f"{name}.png"), "csv": _csv(out / f"{name}.csv", {
        "time_s": G.times, "image_pressure_N_per_m": r["image_pressure"],
        "image_g2": r["image_g2"]}),
        "caption": (f"G^2 (squared intensity gradient, gsquare.m) of the synthetic dark-field "
                    f"images of {len(G.times)} frames, against the sum of the contact forces "
                    f"on each disk (left; calibration line for F up to its "
                    f"{100 * G.fit_quantile:.0f}th percentile, where the image still resolves "
                    f"the fringes) and the frame's pressure (right). One stress-optic "
                    f"coefficient, C = {r['stress_optic']:.3g} 1/Pa. Reading: G^2 = "
                    f"{r['slope']:.3g} +- {r['slope_err']:.1g} per N (r = {r['r']:.2f}) per "
                    f"disk; per image r = {r['image_r']:.2f}.")}]


def granular_figures(run, out_dir, *, start: float | None = None, tag: str | None = None,
                     gsquared: bool = True, also=(), progress: bool = False) -> list[dict]:
    """Write the granular-analysis figures of ``run`` (a Run or a path) into ``out_dir``;
    returns ``[{"src": png name, "caption": text, "csv": csv name or None}, ...]`` (names
    relative to ``out_dir``).  Nothing for a Lennard-Jones run (no contact network), a run
    with fewer than 2 frames or fewer than ``MIN_DISKS`` free disks.  ``start`` [s]: the averaging window's start (default
    :func:`.summary.default_start`); ``tag``: file-name prefix (default the run directory's name);
    ``gsquared``: also render photoelastic images for the G^2 calibration; ``also``: more
    ``(analyses, window)`` groups (:func:`.frames.run_windows`) to run in the same pass over
    the dumps (the report's velocity profile), run on their own when no figure is drawn;
    ``progress``: a bar over the frames of that pass (:func:`.frames.run_windows`)."""
    from .frames import as_run
    from .couette import CouetteProfiles
    from .fields import CoarseGrainedFields
    from .network import ContactNetwork
    from .frames import frame_times
    from .frames import run_windows
    run = as_run(run)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tag = tag or run.path.name
    also = list(also)

    def nothing() -> list:
        if also:
            run_windows(also, verbose=progress)
        return []
    law = law_of(run.manifest.law)
    if law is not None and not law.touching:
        return nothing()
    if int(run.manifest.n_free) < MIN_DISKS:
        return nothing()
    from lammpsgran.rundir.format import CONTACTS, TRAJ, dump_file
    if not dump_file(run.path, TRAJ).exists() or not dump_file(run.path, CONTACTS).exists():
        return nothing()
    first, last, n = frame_times(run)
    if n < 2:
        return nothing()
    if start is None:
        from .summary import default_start
        start = default_start(run)
    annulus = run.scene.domain.shape == "annulus"
    fields = CouetteProfiles(run) if annulus else CoarseGrainedFields(run)
    net = ContactNetwork(run)
    groups = [([fields, net], {"t_start": start})]
    G = None
    if gsquared:
        from .gsquared import GSquared
        G = GSquared(run)
        groups.append(([G], _g2_window(run, start)))
    # one pass over the dumps for every analysis (each parsed frame feeds all that want it)
    run_windows(groups + also, verbose=progress)
    figs = _couette_figures(fields, out, tag) if annulus else _box_figures(fields, out, tag)
    figs += _network_figures(net, out, tag)
    if G is not None:
        figs += _g2_figure(G, out, tag)
    return figs
