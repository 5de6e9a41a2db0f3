"""The page of one photoelastic inversion: the image, the fitted image, their residual, true
against fitted forces and a map of the errors (``lammpsgran invert``).  It only draws and
formats what :mod:`lammpsgran.elastic.inversion` computed."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    from lammpsgran.plotting import pyplot
    return pyplot()


def images_figure(observed, fitted, path, *, brightfield: bool, mask=None) -> str:
    """Three panels: the image, the fitted image, and their difference over the fitted
    pixels ``mask`` (image rows as given: row 0 at the bottom)."""
    from lammpsgran.plotting import save_figure
    plt = _plt()
    H, W = observed.shape
    fig, axes = plt.subplots(1, 3, figsize=(13, 13 * H / (3 * W) + 0.6), layout="constrained")
    diff = fitted - observed
    if mask is not None:
        diff = np.where(mask, diff, np.nan)
    lim = max(float(np.nanmax(np.abs(diff), initial=0.0)), 1e-12)
    for ax, img, title, cmap, vmin, vmax in (
            (axes[0], observed, "image", "gray", 0, 1),
            (axes[1], fitted, "fitted", "gray", 0, 1),
            (axes[2], diff, f"fitted - image, fitted pixels (±{lim:.2g})", "RdBu_r", -lim,
             lim)):
        im = ax.imshow(img, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax,
                       interpolation="nearest")
        ax.set_title(title, fontsize=10)
        ax.set_axis_off()
    fig.colorbar(im, ax=axes[2], fraction=0.046, pad=0.02)
    axes[0].set_title(f"image ({'bright' if brightfield else 'dark'} field)", fontsize=10)
    return save_figure(fig, path)


def scatter_figure(rows: dict, path) -> str:
    """Fitted against true normal and tangential forces [N], one point per true contact."""
    from lammpsgran.plotting import save_figure
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, t, f, name in ((axes[0], rows["fn_true"], rows["fn_fit"], "normal"),
                           (axes[1], rows["ft_true"], rows["ft_fit"], "tangential")):
        ok = rows["true"]
        t, f = t[ok], f[ok]
        lo = float(min(t.min(initial=0), f.min(initial=0)))
        hi = float(max(t.max(initial=1e-30), f.max(initial=1e-30)))
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=1, zorder=0)
        ax.scatter(t, f, s=9, color="C0")
        ax.set_xlabel(f"true {name} force [N]")
        ax.set_ylabel(f"fitted {name} force [N]")
        ax.set_title(f"{name}: {ok.sum()} contacts", fontsize=10)
    spur = ~rows["true"]
    if spur.any():
        axes[0].scatter(np.zeros(spur.sum()), rows["fn_fit"][spur], s=12, marker="x",
                        color="C3", label="spurious candidates")
        axes[0].legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def network_figure(x, y, r, fitted_disks, seg_i, seg_j, values, path, *, label: str,
                   cmap: str = "viridis", vmax=None, shape=None, title="") -> str:
    """Disks (outlines; fitted ones shaded) and contacts as segments between centres coloured
    by ``values`` (per segment)."""
    from matplotlib.collections import EllipseCollection, LineCollection
    from lammpsgran.plotting import save_figure
    plt = _plt()
    H, W = shape
    fig, ax = plt.subplots(figsize=(7, 7 * H / W + 0.6))
    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy",
                                        offsets=np.c_[x, y], transOffset=ax.transData,
                                        facecolors=np.where(fitted_disks, "0.93", "white"),
                                        edgecolors="0.6", linewidths=0.5))
    segs = np.stack([np.c_[x[seg_i], y[seg_i]], np.c_[x[seg_j], y[seg_j]]], axis=1)
    v = np.asarray(values, float)
    lc = LineCollection(segs, array=v, cmap=cmap, linewidths=2.2)
    lc.set_clim(0, float(vmax) if vmax is not None else max(float(np.nanmax(v, initial=0)), 1e-30))
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, fraction=0.046, pad=0.02, label=label)
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(-0.5, H - 0.5)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=10)
    return save_figure(fig, path)


def write_page(out: Path, *, title: str, settings: list, scores: list, figures: list,
               files: list, notes: list) -> Path:
    """``out/inversion.html`` from rows already formatted: settings and scores as (name,
    value[, target, met]) tuples, figures as dicts (src, caption), files as (name, what)."""
    from lammpsgran._version import __version__
    from lammpsgran.jinja import render
    html = render("inversion.html.j2", title=title, version=__version__, settings=settings,
                  scores=scores, figures=figures, files=files, notes=notes)
    path = Path(out) / "inversion.html"
    path.write_text(html)
    return path


# ----------------------------------------------------------------------------- the commands
def _fmt(v, pct=False):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    return f"{100 * v:.3g}%" if pct else (f"{v:.4g}" if isinstance(v, float) else str(v))


def score_rows(s: dict, degraded: bool) -> list:
    """(name, value, target, met) rows of the scores (targets of issue 30)."""
    lim_med, lim_p90 = (0.03, 0.10) if degraded else (0.001, 0.01)
    rows = [
        ("normal force error, median", _fmt(s["normal_median"], True), f"<= {100 * lim_med:g}%",
         bool(s["normal_median"] <= lim_med)),
        ("normal force error, 90th percentile", _fmt(s["normal_p90"], True),
         f"<= {100 * lim_p90:g}%", bool(s["normal_p90"] <= lim_p90)),
        ("tangential error / |F|, 90th percentile", _fmt(s["tangential_p90"], True), "<= 10%",
         bool(s["tangential_p90"] <= 0.10)),
        ("contacts lost", f"{s['lost']} of {s['resolved']} ({_fmt(s['lost_fraction'], True)})",
         "< 2%", bool(s["lost_fraction"] < 0.02)),
        ("spurious candidates rejected", f"{s['spurious'] - s['spurious_kept']} of "
         f"{s['spurious']} ({_fmt(s['spurious_rejected_fraction'], True)})", ">= 95%",
         bool(s["spurious_rejected_fraction"] >= 0.95)),
        ("gross errors: off by more than the median true force (worst, of the largest "
         "true force)", f"{s.get('gross', 0)} ({_fmt(s.get('worst_of_max_force'))}x)", "0",
         bool(s.get("gross", 0) == 0)),
        ("per-disk rms residual, median / 90th", f"{_fmt(s['residual_median'])} / "
         f"{_fmt(s['residual_p90'])}", "", None),
        ("time per disk", f"{s['seconds_per_disk']:.3g} CPU s ({s['disks']} disks, "
         f"{s['seconds']:.3g} s wall)", "<= 0.05 s (one core)",
         bool(s["seconds_per_disk"] <= 0.05)),
        ("weak contacts (< 5% of the median force), not in the errors",
         f"{s['weak']}; their error median {_fmt(s['weak_error_median_of_median_force'], True)} "
         "of the median force", "", None),
    ]
    if s["method"] == "per-disk":
        rows.append(("Newton's third law: |F_i - F_j| / |F| of the two sides, median / 90th",
                     f"{_fmt(s['newton_median'], True)} / {_fmt(s['newton_p90'], True)}", "",
                     None))
    return rows


def _threads(n=1):
    """BLAS on one thread: the fit's matrices are small, and a second BLAS thread only waits
    (on a shared host, milliseconds per call)."""
    # threadpoolctl limits the BLAS libraries loaded when it is entered: scipy's own
    # OpenBLAS loads with scipy.linalg, which the fit imports lazily, so load it first (left
    # at 2 threads it spun: 1.8 against 0.19 CPU s per disk, measured)
    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:        # pragma: no cover - a dependency of MDAnalysis
        import contextlib
        return contextlib.nullcontext()
    return threadpool_limits(n)


def invert_rundir(rundir, out, *, frame=-1, degradation, radius_px=30.0, fringes=2.0,
                  method="global", brightfield=False, friction=None, progress=True,
                  command="") -> dict:
    """``lammpsgran invert RUNDIR``: render frame ``frame``, degrade, invert, score against
    the run's contact forces; writes ``forces.csv``, ``inversion.json`` and
    ``inversion.html`` (with its figures) into ``out``.  Returns the JSON dict."""
    from lammpsgran.elastic.inversion.benchmark import friction_of, run_case
    from lammpsgran.elastic.inversion.fit import DEFAULT_FRICTION
    from lammpsgran.elastic.inversion.frames import image_frame
    from lammpsgran.elastic.inversion.score import match
    from lammpsgran.elastic.run_stress import read_frame
    from lammpsgran.plotting import write_columns_csv, write_json
    from lammpsgran.progress import bar
    from lammpsgran.rundir.reader import Run
    fr = read_frame(rundir, frame)
    mu = friction if friction is not None else friction_of(Run(rundir), DEFAULT_FRICTION)
    imaged = image_frame(fr, radius_px=radius_px, fringes=fringes, width=degradation.width,
                         brightfield=brightfield)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with bar(int(imaged.fit.sum()), "invert", "disk", enabled=progress, delay=1.0) as pb, \
            _threads():
        case = run_case(imaged, degradation, method=method, friction=mu, progress=pb)
    inv, s = case.inversion, case.scores
    mt = match(inv, imaged.truth, imaged.fit)
    t = mt["true"]
    spur = np.flatnonzero(mt["cand"]["spurious"])
    ids = imaged.ids
    rows = {
        "id1": np.r_[ids[t["i"]], ids[inv.candidates.i[spur]]],
        "id2": np.r_[ids[t["j"]], ids[inv.candidates.j[spur]]],
        "true": np.r_[np.ones(t["i"].size, bool), np.zeros(spur.size, bool)],
        "fn_true": np.r_[t["fn"], np.zeros(spur.size)],
        "ft_true": np.r_[t["ft"], np.zeros(spur.size)],
        "fn_fit": np.r_[t["fn_fit"], inv.fn[spur]],
        "ft_fit": np.r_[t["ft_fit"], inv.ft[spur]],
        "candidate": np.r_[t["candidate"], np.ones(spur.size, bool)],
    }
    write_columns_csv(out / "forces.csv", {k: (v.astype(int) if v.dtype == bool else v)
                                           for k, v in rows.items()})
    info = {"command": command, "rundir": str(rundir), "step": imaged.step,
            "settings": {**degradation.as_dict(), "method": method, "radius_px": radius_px,
                         "fringes_at_half_radius": fringes, "brightfield": bool(brightfield),
                         "friction_bound": mu, "fringe_value_N_per_m": imaged.fringe_value,
                         "px_per_m": imaged.px_per_m, "image_shape": list(case.image.shape)},
            "scores": s, "seconds": inv.seconds}
    # the degraded image and the (jittered) disk table as a camera and a particle detector
    # would hand them over: `invert --image` on them repeats this inversion
    _write_image_inputs(out, case)
    info["image_command"] = (
        f"lammpsgran invert --image {out / 'image.png'} --disks {out / 'disks.csv'} "
        f"--fringe-constant {imaged.fringe_value:.10g} --px-per-m {imaged.px_per_m:.10g}"
        + (" --brightfield" if brightfield else "") + f" --friction {mu:g}")
    write_json(out / "inversion.json", info)
    _page_figures_rundir(out, case, rows, t)
    degraded = bool(degradation.noise or degradation.blur or degradation.jitter
                    or degradation.quantise or degradation.width)
    settings = [("run", f"{rundir} (step {imaged.step})"), ("condition", degradation.label),
                ("fit", f"{method}; |f_t| <= {mu:g} f_n"),
                ("image", f"{case.image.shape[1]} x {case.image.shape[0]} px, "
                 f"{'bright' if brightfield else 'dark'} field, median R = {radius_px:g} px, "
                 f"exposure: {fringes:g} fringe(s) at R/2 from a median contact"),
                ("fringe value f_sigma", f"{imaged.fringe_value:.4g} N/m at "
                 f"{imaged.px_per_m:.4g} px/m"),
                ("disks fitted / candidates", f"{s['disks']} / {len(inv.candidates)}")]
    figures = [{"src": "images.png", "caption": "the image the fit saw, the fitted image, "
                "and their difference"},
               {"src": "true_vs_fitted.png", "caption": "fitted against true forces, one point "
                "per contact of the run (crosses: spurious candidates)"},
               {"src": "error_map.png", "caption": "relative normal-force error of each "
                "contact (segments between centres; shaded disks were fitted)"},
               {"src": "network.png", "caption": "the fitted force network against the true "
                "one (segment width and colour: |F|)"}]
    write_page(out, title=f"{Path(rundir).name}, step {imaged.step}, {degradation.label}",
               settings=settings, scores=score_rows(s, degraded), figures=figures,
               files=[("forces.csv", "one row per true contact and spurious candidate: ids, "
                       "true and fitted normal and tangential forces [N]"),
                      ("inversion.json", "the scores and the settings"),
                      ("image.png", "the image the fit saw (16-bit grey, as a camera's)"),
                      ("disks.csv", "the disks as handed to the fit (x, y, r in px, y down; "
                       "fit = 0: a wall or a disk out of view): `lammpsgran invert --image "
                       "image.png --disks disks.csv` repeats the inversion (the command is "
                       "in inversion.json)")],
               notes=["Normal error: |f_n,fit - f_n,true| / f_n,true over contacts carrying at "
                      "least 5% of the median force; tangential: |f_t,fit - f_t,true| / |F|; "
                      "lost: fitted below 10% of the true normal force (or no candidate); "
                      "spurious kept: a candidate that is no contact fitted above 5% of the "
                      "median force."])
    return info


def _write_image_inputs(out: Path, case) -> None:
    """``image.png`` (16-bit grey, row 0 at the top) and ``disks.csv`` (x, y, r [px] in the
    image's axes, y down) of the fitted disks."""
    from PIL import Image
    img = np.clip(case.image, 0.0, 1.0)[::-1]
    Image.fromarray(np.round(img * 65535).astype(np.uint16)).save(out / "image.png")
    H, W = case.image.shape
    fit = case.frame.fit
    # the fitted disks, and (fit = 0) the walls and disks out of view that touch them
    near = np.zeros(fit.size, bool)
    cand = case.inversion.candidates
    near[cand.i] = True
    near[cand.j] = True
    keep = fit | near
    with open(out / "disks.csv", "w") as fh:
        fh.write("x,y,r,fit\n")
        for x, y, r, f in zip(case.x[keep], (H - 1) - case.y[keep], case.r[keep], fit[keep]):
            fh.write(f"{x:.6f},{y:.6f},{r:.6f},{int(f)}\n")


def _page_figures_rundir(out, case, rows, t):
    imaged, inv = case.frame, case.inversion
    fitted = inv.model_image()
    images_figure(case.image, fitted, out / "images.png", brightfield=imaged.brightfield,
                  mask=inv.fitted_pixels())
    scatter_figure(rows, out / "true_vs_fitted.png")
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(t["fn_fit"] - t["fn"]) / t["fn"]
    F = np.hypot(t["fn"], t["ft"])
    weak = F < 0.05 * np.median(F)
    network_figure(imaged.x, imaged.y, imaged.r, imaged.fit, t["i"][~weak], t["j"][~weak],
                   np.clip(err[~weak], 0, 0.2), out / "error_map.png",
                   label="relative normal-force error (clipped at 20%)", cmap="viridis",
                   vmax=0.2, shape=case.image.shape, title="normal-force error per contact")
    _network_pair(imaged, inv, t, out / "network.png", case.image.shape)


def _network_pair(imaged, inv, t, path, shape):
    from matplotlib.collections import LineCollection
    from lammpsgran.plotting import save_figure
    plt = _plt()
    H, W = shape
    fig, axes = plt.subplots(1, 2, figsize=(12, 6 * H / W + 0.7))
    x, y = imaged.x, imaged.y
    Ft = np.hypot(t["fn"], t["ft"])
    cand = inv.candidates
    Ff = np.hypot(inv.fn, inv.ft)
    top = max(float(Ft.max(initial=0)), 1e-30)
    for ax, (i, j, F), name in ((axes[0], (t["i"], t["j"], Ft), "true"),
                                (axes[1], (cand.i, cand.j, Ff), "fitted")):
        segs = np.stack([np.c_[x[i], y[i]], np.c_[x[j], y[j]]], axis=1)
        # widths and colours on the true forces' scale (a fitted force above it: the widest)
        lc = LineCollection(segs, array=F, cmap="inferno_r",
                            linewidths=0.5 + 3.5 * np.minimum(F / top, 1.0))
        lc.set_clim(0, top)
        ax.add_collection(lc)
        ax.set_xlim(-0.5, W - 0.5)
        ax.set_ylim(-0.5, H - 0.5)
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.set_title(f"{name} force network", fontsize=10)
    fig.colorbar(lc, ax=axes, fraction=0.03, pad=0.02, label="|F| [N]")
    return save_figure(fig, path)


def invert_image(image_path, disks_path, out, *, fringe_constant, px_per_m, brightfield=False,
                 method="global", friction=None, gap=None, progress=True, command="") -> dict:
    """``lammpsgran invert --image``: an experimenter's image and disk table (checked before
    any fitting); writes ``forces.csv`` (rows name disks by their 0-based row of DISKS.csv),
    ``inversion.json`` and ``inversion.html`` into ``out``."""
    from lammpsgran.elastic.inversion.candidates import DEFAULT_GAP, find_candidates
    from lammpsgran.elastic.inversion.fit import DEFAULT_FRICTION, invert
    from lammpsgran.elastic.inversion.image import image_rows, load_disks, load_image, \
        to_model_axes
    from lammpsgran.errors import InputError
    from lammpsgran.plotting import write_columns_csv, write_json
    from lammpsgran.progress import bar
    for key, v in (("--fringe-constant", fringe_constant), ("--px-per-m", px_per_m)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise InputError(key, v, "a finite number > 0" + (" [N/m]" if "fringe" in key
                                                              else " [px/m]"))
    mu = DEFAULT_FRICTION if friction is None else friction
    gap = DEFAULT_GAP if gap is None else gap
    img = load_image(image_path)
    x, y, r, fit = load_disks(disks_path, img.shape)
    up, xm, ym = to_model_axes(img, x, y)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cand = find_candidates(xm, ym, r, gap=gap, keep=fit)
    with bar(int(fit.sum()), "invert", "disk", enabled=progress, delay=1.0) as pb, _threads():
        inv = invert(up, xm, ym, r, candidates=cand, fit=fit, brightfield=brightfield,
                     friction=mu, method=method, newton_per_q=fringe_constant / px_per_m,
                     progress=pb)
    rows = image_rows(inv, xm, ym, inv.rms)
    write_columns_csv(out / "forces.csv", rows)
    info = {"command": command, "image": str(image_path), "disks": str(disks_path),
            "settings": {"fringe_constant_N_per_m": fringe_constant, "px_per_m": px_per_m,
                         "brightfield": bool(brightfield), "method": method,
                         "friction_bound": mu, "gap": gap, "image_shape": list(img.shape)},
            "disks_fitted": int(fit.sum()), "boundary_disks": int((~fit).sum()),
            "candidates": len(cand),
            "contacts_with_force": int((inv.fn > 0.05 * np.median(inv.fn[inv.fn > 0])
                                        if (inv.fn > 0).any() else inv.fn > 0).sum()),
            "residual_median": float(np.nanmedian(inv.rms[fit])),
            "seconds": inv.seconds,
            "seconds_per_disk": inv.seconds["cpu"] / max(int(fit.sum()), 1)}
    write_json(out / "inversion.json", info)
    fitted = inv.model_image()
    images_figure(up, fitted, out / "images.png", brightfield=brightfield,
                  mask=inv.fitted_pixels())
    F = np.hypot(inv.fn, inv.ft)
    network_figure(xm, ym, r, fit, cand.i, cand.j, F, out / "network.png",
                   label="|F| [N]", cmap="inferno_r", shape=up.shape, title="fitted forces")
    write_page(out, title=Path(image_path).name,
               settings=[("image", f"{image_path} ({img.shape[1]} x {img.shape[0]} px, "
                          f"{'bright' if brightfield else 'dark'} field)"),
                         ("disks", f"{disks_path}: {int(fit.sum())} disks fitted, "
                          f"{int((~fit).sum())} boundary disks, {len(cand)} candidate "
                          "contacts"),
                         ("fringe value f_sigma", f"{fringe_constant:g} N/m at {px_per_m:g} "
                          "px/m"), ("fit", f"{method}; |f_t| <= {mu:g} f_n")],
               scores=[("per-disk rms residual, median", _fmt(info["residual_median"]), "",
                        None),
                       ("time per disk", f"{info['seconds_per_disk']:.3g} CPU s", "", None)],
               figures=[{"src": "images.png", "caption": "the image, the fitted image and "
                         "their difference"},
                        {"src": "network.png", "caption": "fitted contact forces"}],
               files=[("forces.csv", "one row per candidate contact: disk rows i, j of "
                       "DISKS.csv, fn, ft [N] (ft > 0 counter-clockwise on disk i as the image "
                       "is viewed), fx, fy on disk i in the image's axes, both disks' rms "
                       "residuals"), ("inversion.json", "the settings and timings")],
               notes=["No ground truth for an experiment's image: the residual says how well "
                      "the fitted forces reproduce the image, not how right they are."])
    return info


# ----------------------------------------------------------------------------- the run report
REPORT_RADIUS_PX = 20.0     # the run report's inversion: small disks keep it to seconds
REPORT_FRINGES = 1.0


def report_blocks(run, fig_dir: Path, rel: Path, tag: str) -> list:
    """The blocks the run report shows with ``--inversion``: the last frame's photoelastic
    image inverted (global fit, noiseless, median R = 20 px, 1 fringe at R/2) and the fitted
    force network beside the true one, with the scores; a note when the frame cannot be
    inverted (no free disks, no contact force)."""
    from lammpsgran.elastic.errors import ElasticInputError
    from lammpsgran.elastic.inversion.benchmark import friction_of, run_case
    from lammpsgran.elastic.inversion.degrade import Degradation
    from lammpsgran.elastic.inversion.frames import image_frame
    from lammpsgran.elastic.inversion.score import match
    from lammpsgran.elastic.run_stress import read_frame
    from lammpsgran.report import blocks
    try:
        fr = read_frame(run.path, -1)
        imaged = image_frame(fr, radius_px=REPORT_RADIUS_PX, fringes=REPORT_FRINGES)
    except ElasticInputError as exc:
        return [blocks.heading("Photoelastic inversion of the last frame"),
                blocks.note(f"Not inverted: {exc}")]
    with _threads():
        case = run_case(imaged, Degradation(), method="global",
                        friction=friction_of(run, 1.0))
    s = case.scores
    t = match(case.inversion, imaged.truth, imaged.fit)["true"]
    name = f"{tag}-inversion-network.png"
    _network_pair(imaged, case.inversion, t, fig_dir / name, case.image.shape)
    rows = [(r[0], r[1]) for r in score_rows(s, degraded=False)]
    return [blocks.heading("Photoelastic inversion of the last frame"),
            blocks.figure(str(rel / name), f"step {imaged.step}: the force network fitted "
                          "to the frame's photoelastic image (right) beside the run's own "
                          f"(left); median R = {REPORT_RADIUS_PX:g} px, {REPORT_FRINGES:g} "
                          "fringe at R/2 from a median contact, no noise, global fit"),
            blocks.table(rows, ("score", "value")),
            blocks.note("lammpsgran invert RUNDIR scores any frame under noise, blur, "
                        "quantisation and jitter, with the full page.")]
