"""G^2, the photoelastic stress proxy, on the package's own synthetic photoelastic images.

Experiments on photoelastic disks (Howell, Behringer & Veje, PRL 82, 5241 (1999); Daniels,
Kollmer & Puckett, Rev. Sci. Instrum. 88, 051808 (2017)) measure the squared intensity
gradient ``G^2`` of the polariscope image: it grows with the stress in a disk, and a
straight line calibrates it against the force.  Per pixel, as DanielsNonlinearLab's
``gsquare.m``::

    g1 = I(y, x-1) - I(y, x+1)          g3 = I(y-1, x+1) - I(y+1, x-1)
    g2 = I(y-1, x) - I(y+1, x)          g4 = I(y+1, x+1) - I(y-1, x-1)
    G^2(y, x) = g1^2/4 + g2^2/4 + g3^2/8 + g4^2/8

(intensities in [0, 1], differences over two pixels: ``G^2`` is per pixel^2 and depends on
the resolution, so ``m_per_pixel`` is reported).  ``gsquare.m``'s scalar divides the sum of
``G^2 / 4`` by ``(nx - 3)(ny - 3)`` (:func:`gsquare_m`); here the *per-disk* value is the mean of ``G^2`` over the
pixels within ``interior * R`` of the disk's centre (the rim, where the image jumps to the
background, is left out, as experiments mask each particle), and the *per-image* value the
mean over every free disk's interior pixels.

Images: :func:`lammpsgran.elastic.photoelastic.render_rundir` (dark field by default; each
disk's stress from its contact forces, wall contacts included).  One stress-optic
coefficient serves the whole run, or the calibration would mean nothing: ``stress_optic``
[1/Pa], or ``"auto"`` -- ``fringes`` fringes at R/2 from a contact carrying the 95th
percentile of the loads of the first analysed frame
(:func:`~lammpsgran.elastic.photoelastic.auto_stress_optic`), so that most disks show at most
a few fringes, which the image resolves (as experiments choose sheet and light for their
force range).

Calibration: ordinary least squares ``G^2 = slope * F + intercept`` over the disks of every
analysed frame with ``0 < F <= F_fit``, ``F`` [N] the sum of the magnitudes of the contact
forces on the disk (the quantity the experiments calibrate against) and ``F_fit`` the
``fit_quantile`` (default 0.75) quantile of ``F``: past a few fringes per disk the image no
longer resolves them and G^2 saturates (near 0.2 per px^2 for a dark field), so experiments
calibrate over the linear range only; per image ``G^2 = slope * P + intercept``
against the frame's contact pressure ``P = sum_c f . b / (2 A)`` [N/m] (A the domain area).
Errors are the OLS standard errors.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .base import Analysis
from .errors import AnalysisInputError
from .geometry import domain_info


LOAD_QUANTILE = 0.95


def _solutions(snap, thickness: float):
    """(solutions of every atom's disk, extent) as
    :func:`lammpsgran.elastic.photoelastic.render_rundir` has them: every atom's bounding box
    padded by 1% of its larger side."""
    from lammpsgran.elastic.run_stress import PackingFrame, solve_packing
    fr, cf = snap.frame, snap.contacts
    con = {"id1": cf.id1, "id2": cf.id2, "dist": cf.dist, "fn": cf.fn,
           "fnx": cf.fn_vec[:, 0], "fny": cf.fn_vec[:, 1], "ftx": cf.ft_vec[:, 0],
           "fty": cf.ft_vec[:, 1]}
    pf = PackingFrame(fr.step, fr.box, fr.id, fr.x, fr.radius, fr.mass, fr.v, fr.omega,
                      thickness, con, ~snap.free)
    sols = solve_packing(pf)
    lo = (fr.x - fr.radius[:, None]).min(0)
    hi = (fr.x + fr.radius[:, None]).max(0)
    pad = 0.01 * max(hi - lo)
    return sols, (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)


def render_snapshot(snap, thickness: float, *, pixels: int, stress_optic: float,
                    brightfield: bool = False):
    """The image :func:`lammpsgran.elastic.photoelastic.render_rundir` draws of this frame
    (same disk solutions, same extent: every atom's bounding box padded by 1% of its larger
    side; wall disks load their neighbours but are not drawn), built from the already
    parsed :class:`.base.Snapshot` instead of re-reading the whole dump for every frame.
    Returns (image (H, W), extent)."""
    from lammpsgran.elastic.photoelastic import render
    fr = snap.frame
    sols, extent = _solutions(snap, thickness)
    keep = snap.free
    return render(fr.x[keep], fr.radius[keep], sols.take(keep),
                  pixels=pixels, extent=extent, thickness=thickness,
                  stress_optic=stress_optic, brightfield=brightfield)


TILE = 1024     # pixels on a side of one rendered tile (G^2 of larger images goes tile by tile)


def tiled_disk_g2(snap, thickness: float, *, pixels: int, stress_optic: float,
                  brightfield: bool, interior: float, tile: int = TILE):
    """Per-free-disk mean G^2 of the image :func:`render_snapshot` draws, computed tile by
    tile: each tile of ``tile`` x ``tile`` pixels of the same pixel grid is rendered with a
    halo wide enough for its disks' masks and the gradient, so the numbers are those of the
    whole image while memory holds one tile (an 8192^2 image and its G^2 took 4.6 GB at 10^5
    disks).  Returns (disk_g2 (K,) over the free disks in row order, sum and count of the
    masked pixels, extent, pixel size h [m], the whole image and its G^2 when it fits in one
    tile else None, None)."""
    from lammpsgran.elastic.photoelastic import render
    fr = snap.frame
    sols, extent = _solutions(snap, thickness)
    rows = np.flatnonzero(snap.free)
    x, rad = fr.x[rows], fr.radius[rows]
    sol = sols.take(rows)
    # an unloaded disk paints intensity(0) = the background (dark or bright field alike), so
    # only loaded disks are drawn (a tenth of them in a 10^5-disk Couette cell: a tenth of
    # the pixels to evaluate).  What differs is only where an unloaded disk overlapped a
    # loaded one, at the rim: never within the masks (interior * R, interior <= 1, and
    # overlaps far below (1 - interior) R), so the G^2 numbers are unchanged
    loaded = sol.loaded
    xlo, xhi, ylo, yhi = extent
    h = max(xhi - xlo, yhi - ylo) / pixels
    W = max(1, int(math.ceil((xhi - xlo) / h - 1e-9)))
    H = max(1, int(math.ceil((yhi - ylo) / h - 1e-9)))
    disk_g2 = np.full(rows.size, np.nan)
    tot, npx = 0.0, 0
    lx, lr = x[loaded], rad[loaded]
    lsol = sol.take(loaded)
    if W <= tile and H <= tile:
        img, _ = render(lx, lr, lsol, pixels=pixels, extent=extent, thickness=thickness,
                        stress_optic=stress_optic, brightfield=brightfield)
        g2 = gsquared_image(img)
        disk_g2, tot, npx = disk_means(g2, x, interior * rad, xlo, ylo, h)
        return disk_g2, tot, npx, extent, h, img, g2
    halo = int(math.ceil(float(rad.max()) / h)) + 3
    ci = np.clip(np.floor((x[:, 0] - xlo) / h).astype(np.int64), 0, W - 1) // tile
    cj = np.clip(np.floor((x[:, 1] - ylo) / h).astype(np.int64), 0, H - 1) // tile
    for tj in range(-(-H // tile)):
        for ti in range(-(-W // tile)):
            mine = np.flatnonzero((ci == ti) & (cj == tj))
            if not mine.size:
                continue
            a, b = max(0, ti * tile - halo), min(W, (ti + 1) * tile + halo)
            c, d = max(0, tj * tile - halo), min(H, (tj + 1) * tile + halo)
            ext = (xlo + a * h, xlo + b * h, ylo + c * h, ylo + d * h)
            near = np.flatnonzero((lx[:, 0] + lr >= ext[0] - h) & (lx[:, 0] - lr <= ext[1] + h)
                                  & (lx[:, 1] + lr >= ext[2] - h) & (lx[:, 1] - lr <= ext[3] + h))
            if near.size:
                img, _ = render(lx[near], lr[near], lsol.take(near),
                                pixels=max(b - a, d - c), extent=ext, thickness=thickness,
                                stress_optic=stress_optic, brightfield=brightfield)
                g2 = gsquared_image(img)  # NaN on the tile's border: halo, never masked
            else:
                # no loaded disk reaches the tile: a uniform background, G^2 = 0 but on the
                # image's own one-pixel border (most of a 10^5-disk cell's tiles)
                g2 = np.zeros((d - c, b - a))
                if a == 0:
                    g2[:, 0] = np.nan
                if b == W:
                    g2[:, -1] = np.nan
                if c == 0:
                    g2[0] = np.nan
                if d == H:
                    g2[-1] = np.nan
            vals, t_sum, t_n = disk_means(g2, x[mine], interior * rad[mine], ext[0], ext[2], h)
            disk_g2[mine] = vals
            tot += t_sum
            npx += t_n
    return disk_g2, tot, npx, extent, h, None, None


def gsquared_image(image: np.ndarray) -> np.ndarray:
    """Per-pixel G^2 (H, W) of an intensity image (H, W), NaN on the one-pixel border."""
    img = np.asarray(image, dtype=float)
    out = np.full(img.shape, np.nan)
    if img.shape[0] < 3 or img.shape[1] < 3:
        return out
    c = (slice(1, -1), slice(1, -1))
    g1 = img[1:-1, :-2] - img[1:-1, 2:]
    g2 = img[:-2, 1:-1] - img[2:, 1:-1]
    g3 = img[:-2, 2:] - img[2:, :-2]
    g4 = img[2:, 2:] - img[:-2, :-2]
    out[c] = g1 * g1 / 4 + g2 * g2 / 4 + g3 * g3 / 8 + g4 * g4 / 8
    return out


def gsquare_m(image: np.ndarray) -> float:
    """The scalar of ``gsquare.m`` with its default limits: ``sum(G^2 / 4) / ((nx - 3)(ny -
    3))`` over the interior pixels (``diff(xlim) = nx - 3`` for ``xlim = [2, nx - 1]``)."""
    g = gsquared_image(image)
    ny, nx = g.shape
    return float(np.nansum(g / 4.0) / ((nx - 3) * (ny - 3)))


def disk_means(g2: np.ndarray, centres: np.ndarray, radii: np.ndarray, xlo: float,
               ylo: float, h: float, chunk: int = 4096):
    """Mean of ``g2`` (H, W) over the finite pixels whose centres lie within ``radii`` (K,)
    [m] of ``centres`` (K, 2) [m] (pixel (j, i) centred at ``(xlo + (i + 1/2) h, ylo + (j +
    1/2) h)``): ((K,) means, NaN for a disk with no such pixel; the sum and the count of
    every pixel used).  Vectorised over the disks, ``chunk`` at a time (one (chunk, m, m)
    stencil in memory, m the widest disk in pixels plus 2), where a Python loop over 10^5
    disks cost seconds a frame."""
    H, W = g2.shape
    out = np.full(len(radii), np.nan)
    if len(radii) == 0:
        return out, 0.0, 0
    m = int(math.ceil(2 * float(np.max(radii)) / h)) + 2
    off = np.arange(m)
    tot, npx = 0.0, 0
    for s in range(0, len(radii), chunk):
        c, R = centres[s:s + chunk], radii[s:s + chunk]
        i0 = np.floor((c[:, 0] - R - xlo) / h).astype(np.int64)
        j0 = np.floor((c[:, 1] - R - ylo) / h).astype(np.int64)
        i = i0[:, None, None] + off[None, None, :]                 # (k, 1, m)
        j = j0[:, None, None] + off[None, :, None]                 # (k, m, 1)
        px = xlo + (i + 0.5) * h - c[:, 0, None, None]
        py = ylo + (j + 0.5) * h - c[:, 1, None, None]
        ok = (px * px + py * py < (R * R)[:, None, None]) & (i >= 0) & (i < W) & (j >= 0) \
            & (j < H)
        vals = np.where(ok, g2[np.clip(j, 0, H - 1), np.clip(i, 0, W - 1)], np.nan)
        fin = np.isfinite(vals)
        cnt = fin.sum(axis=(1, 2))
        ssum = np.where(fin, vals, 0.0).sum(axis=(1, 2))
        with np.errstate(invalid="ignore", divide="ignore"):
            out[s:s + chunk] = np.where(cnt > 0, ssum / np.maximum(cnt, 1), np.nan)
        tot += float(ssum.sum())
        npx += int(cnt.sum())
    return out, tot, npx


def line_fit(x, y):
    """OLS ``y = a x + b``: (a, b, a_err, b_err, r, n)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    n = x.size
    if n < 3 or np.ptp(x) == 0:
        return (math.nan,) * 5 + (n,)
    xm, ym = x.mean(), y.mean()
    sxx = np.sum((x - xm) ** 2)
    a = np.sum((x - xm) * (y - ym)) / sxx
    b = ym - a * xm
    res = y - a * x - b
    s2 = np.sum(res ** 2) / (n - 2)
    a_err = math.sqrt(s2 / sxx)
    b_err = math.sqrt(s2 * (1 / n + xm * xm / sxx))
    sy = np.std(y)
    r = float(np.corrcoef(x, y)[0, 1]) if sy > 0 else math.nan
    return float(a), float(b), a_err, b_err, r, n


class GSquared(Analysis):
    """G^2 per disk and per image, and the G^2-force calibration line (module docstring).

    Parameters: ``pixels_per_radius`` (image resolution: pixels across a mean disk radius,
    default 12), ``stress_optic`` [1/Pa] or "auto", ``fringes`` (for "auto"), ``brightfield``,
    ``interior`` (fraction of the radius kept in each disk's mask, default 0.8),
    ``fit_quantile`` (the calibration's force range).  Rendering a
    frame costs about as much as solving every disk's elasticity problem: analyse a few
    frames (``step=``).

    Results: ``disk_g2`` (K,) [1/px^2], ``disk_force`` (K,) [N] over every disk of every analysed
    frame; ``image_g2`` (F,) [1/px^2], ``image_pressure`` (F,) [N/m]; ``slope`` [1/(px^2 N)],
    ``intercept``, ``r`` (Pearson) of the disk calibration, each with ``_err``, over ``disks``
    disks with forces up to ``fit_force_max`` [N]; ``image_slope`` [m/(px^2 N)],
    ``image_intercept``, ``image_r``; ``stress_optic`` [1/Pa] used, ``m_per_pixel`` [m];
    ``last_image``, ``last_g2`` (H, W) and ``last_extent`` for drawing (the images are None
    past :data:`TILE` pixels a side: those are analysed tile by tile and not kept whole).
    """

    needs_contacts = True
    units = {"disk_g2": "1/px^2", "disk_force": "N", "image_g2": "1/px^2",
             "image_pressure": "N/m", "slope": "1/(px^2 N)", "intercept": "1/px^2", "r": "1",
             "image_slope": "m/(px^2 N)", "image_intercept": "1/px^2", "image_r": "1",
             "stress_optic": "1/Pa", "m_per_pixel": "m", "disks": "1", "fit_force_max": "N"}

    def __init__(self, run, *, pixels_per_radius: float = 12.0, stress_optic="auto",
                 fringes: float = 1.0, brightfield: bool = False, interior: float = 0.8,
                 fit_quantile: float = 0.75, blocks: int = 8, verbose: bool = False):
        super().__init__(run, blocks=blocks, verbose=verbose)
        if not (isinstance(pixels_per_radius, (int, float)) and 2 <= pixels_per_radius <= 200):
            raise AnalysisInputError("pixels_per_radius", pixels_per_radius, "a number in "
                                     "[2, 200]")
        if not (stress_optic == "auto" or (isinstance(stress_optic, (int, float))
                                           and stress_optic > 0)):
            raise AnalysisInputError("stress_optic", stress_optic, "a coefficient > 0 [1/Pa] "
                                     "or 'auto'")
        if not fringes > 0:
            raise AnalysisInputError("fringes", fringes, "a number of fringes > 0")
        if not 0 < fit_quantile <= 1:
            raise AnalysisInputError("fit_quantile", fit_quantile, "a quantile in (0, 1]")
        self.fit_quantile = float(fit_quantile)
        if not 0 < interior <= 1:
            raise AnalysisInputError("interior", interior, "a fraction of the radius in (0, 1]")
        self.ppr, self.stress_optic_param = float(pixels_per_radius), stress_optic
        self.fringes, self.brightfield, self.interior = float(fringes), brightfield, interior

    def _prepare(self) -> None:
        from .contacts import Snapshot
        first = next(self._run.frames(), None)
        if first is None:
            raise AnalysisInputError("traj.dump", str(self._run.path), "at least one frame")
        snap = Snapshot(first, None, 0, 0.0, self._run.roles())
        self.domain = domain_info(self._run, first, snap.free)
        if not math.isfinite(self.domain.thickness):
            raise AnalysisInputError("scene.toml particles.thickness", None,
                                     "a thickness > 0 [m] (the stresses need it)")
        lo = (first.x - first.radius[:, None]).min(0)
        hi = (first.x + first.radius[:, None]).max(0)
        size = float(max(hi - lo)) * 1.02
        from lammpsgran.elastic.photoelastic import MAX_PIXELS
        self.pixels = int(min(MAX_PIXELS, max(16, math.ceil(size / (0.5 * self.domain.d_mean)
                                                            * self.ppr))))
        self.C = None if self.stress_optic_param == "auto" else float(self.stress_optic_param)
        self._disk_g2, self._disk_f, self._img_g2, self._img_p = [], [], [], []

    def _single_frame(self, snap) -> dict:
        from lammpsgran.elastic.photoelastic import auto_stress_optic
        fr, geo = snap.frame, snap.geometry
        t = self.domain.thickness
        mag = np.hypot(geo.f[:, 0], geo.f[:, 1])
        if self.C is None:
            if not np.any(mag > 0):
                return {}                     # nothing loaded yet: wait for a loaded frame
            # the load quantile, not the median: most disks then stay below a few fringes,
            # which the image resolves (the median rule saturates G^2 in dense packings)
            load = np.quantile(mag[mag > 0] / t, LOAD_QUANTILE)
            self.C = auto_stress_optic([load], fr.radius[snap.free], t, fringes=self.fringes)
        disk_g2, tot, npx, extent, h, img, g2 = tiled_disk_g2(
            snap, t, pixels=self.pixels, stress_optic=self.C, brightfield=self.brightfield,
            interior=self.interior)
        self.m_per_px = h
        rows = np.flatnonzero(snap.free)
        force = np.zeros(fr.id.size)
        np.add.at(force, geo.i, mag)
        jf = geo.free_pair
        np.add.at(force, geo.j[jf], mag[jf])
        self._disk_g2.append(disk_g2)
        self._disk_f.append(force[rows])
        self._img_g2.append(tot / npx if npx else math.nan)
        virial = float(np.einsum("ia,ia->", geo.f, geo.b))
        self._img_p.append(virial / (2 * self.domain.area))
        self.last_image, self.last_g2, self.last_extent = img, g2, extent
        return {}

    def _conclude(self) -> None:
        dg = np.concatenate(self._disk_g2) if self._disk_g2 else np.zeros(0)
        df = np.concatenate(self._disk_f) if self._disk_f else np.zeros(0)
        self._set("disk_g2", dg)
        self._set("disk_force", df)
        self._set("image_g2", np.asarray(self._img_g2))
        self._set("image_pressure", np.asarray(self._img_p))
        loaded = df > 0
        f_fit = float(np.quantile(df[loaded], self.fit_quantile)) if loaded.any() else math.nan
        sel = loaded & (df <= f_fit)
        self._set("fit_force_max", f_fit)
        a, b, ae, be, r, n = line_fit(df[sel], dg[sel])
        self._set("slope", a, ae)
        self._set("intercept", b, be)
        self._set("r", r)
        self._set("disks", n)
        a, b, ae, be, r, _ = line_fit(self._img_p, self._img_g2)
        self._set("image_slope", a, ae)
        self._set("image_intercept", b, be)
        self._set("image_r", r)
        self._set("stress_optic", math.nan if self.C is None else self.C)
        self._set("m_per_pixel", getattr(self, "m_per_px", math.nan))

    def plot(self, path_or_ax=None):
        """Per-disk G^2 against the force on the disk, with the calibration line."""
        self._require()
        fig, ax, path = axes_for(path_or_ax)
        f, g = self._results["disk_force"], self._results["disk_g2"]
        ax.plot(f * 1e3, g, ".", ms=2, alpha=0.4, label="disks")
        a, b = self._results["slope"], self._results["intercept"]
        if math.isfinite(a):
            xx = np.linspace(0, self._results["fit_force_max"], 20)
            ax.plot(xx * 1e3, a * xx + b, "r-", lw=2,
                    label=f"fit for F <= {self._results['fit_force_max'] * 1e3:.3g} mN: G^2 = "
                          f"{a:.3g} F + {b:.2g} (r = {self._results['r']:.2f})")
        ax.set_xlabel("sum of contact forces on the disk F [mN]")
        ax.set_ylabel("G^2 per disk [1/px^2]")
        ax.legend(fontsize=8, loc="upper left")
        ax.grid(alpha=0.3)
        ax.set_title(f"C = {self._results['stress_optic']:.3g} 1/Pa, "
                     f"{self._results['m_per_pixel'] * 1e3:.3g} mm/px, "
                     f"{self._results['image_g2'].size} images", fontsize=8)
        return finish_figure(fig, path)
