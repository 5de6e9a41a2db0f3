"""Photoelastic images: what a circular polariscope shows of stressed disks.

A disk of thickness ``t`` with in-plane principal stress difference ``sigma_1 - sigma_2`` retards
one polarisation by ``delta = 2 pi C t (sigma_1 - sigma_2) / lambda`` (stress-optic law, Maxwell
1853; Frocht 1941).  Between crossed circular polarisers (dark field) the transmitted
intensity is ``I = sin^2(delta / 2) = sin^2(pi C t (sigma_1 - sigma_2) / lambda)``; with
parallel analyser (bright field) ``I = cos^2(delta / 2)``.  ``f_sigma = lambda / C`` [N/m] is
the material fringe value: one fringe per ``f_sigma / t`` of stress difference.

Defaults (representative, not a calibration; calibrate your own sheet as Daniels, Kollmer &
Puckett, Rev. Sci. Instrum. 88, 051808 (2017) describe):

* ``WAVELENGTH = 550 nm``: green, the middle of the visible band (monochromatic light assumed).
* ``STRESS_OPTIC = 1.1e-9 1/Pa`` (1100 Brewster), i.e. ``f_sigma = 0.5 kN/m`` at 550 nm: the
  order of magnitude of soft polyurethane photoelastic sheet such as Vishay PSM-4 (the
  material of Howell, Behringer & Veje, PRL 82, 5241 (1999)); rigid photoelastic plastics
  (polycarbonate PSM-1, ~80 Brewster) are ~15x less sensitive.
* Thickness: the run's ``particles.thickness``.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.elastic.errors import ElasticInputError, positive, positive_int
from lammpsgran.plotting import save_figure

WAVELENGTH = 550e-9       # m
STRESS_OPTIC = 1.1e-9     # 1/Pa
MAX_PIXELS = 8192


def intensity(delta_sigma, thickness, stress_optic=STRESS_OPTIC, wavelength=WAVELENGTH,
              brightfield=False):
    """Polariscope intensity in [0, 1] for ``sigma_1 - sigma_2`` [Pa] (array), thickness [m],
    C [1/Pa], wavelength [m]: ``sin^2(pi C t dsigma / lambda)`` (dark field) or ``cos^2``."""
    phase = np.pi * stress_optic * thickness * np.asarray(delta_sigma) / wavelength
    s = np.sin(phase) ** 2
    out = 1.0 - s if brightfield else s
    return np.nan_to_num(out, nan=0.5)


def auto_stress_optic(loads_per_thickness, radii, thickness, wavelength=WAVELENGTH,
                      fringes=1.0):
    """A stress-optic coefficient [1/Pa] that puts ``fringes`` fringes at a distance R/2 from a
    contact carrying the median load (Flamant: ``dsigma ~ 2 P / (pi R/2)``).  For viewing
    simulations whose forces are far from a real material's range."""
    P = np.median(np.asarray(loads_per_thickness, dtype=float))
    R = np.median(np.asarray(radii, dtype=float))
    if not P > 0:
        raise ElasticInputError("contact forces", float(P), "a median contact force > 0")
    dsig = 2 * P / (np.pi * 0.5 * R)
    return fringes * wavelength / (thickness * dsig)


def bounding_extent(centres: np.ndarray, radii: np.ndarray, pad: float) -> tuple:
    """(xlo, xhi, ylo, yhi) [m] around all the disks, padded by ``pad`` of the larger side."""
    lo = (centres - radii[:, None]).min(0)
    hi = (centres + radii[:, None]).max(0)
    p = pad * max(hi - lo)
    return (lo[0] - p, hi[0] + p, lo[1] - p, hi[1] + p)


def _grid(extent, pixels):
    xlo, xhi, ylo, yhi = extent
    h = max(xhi - xlo, yhi - ylo) / pixels
    W = max(1, int(math.ceil((xhi - xlo) / h - 1e-9)))
    H = max(1, int(math.ceil((yhi - ylo) / h - 1e-9)))
    return h, W, H


def render(centres, radii, solutions, *, pixels=800, extent=None, thickness,
           stress_optic=STRESS_OPTIC, wavelength=WAVELENGTH, brightfield=False,
           quantity="intensity"):
    """Render disks to an image.

    centres (N, 2) [m], radii (N,) [m], solutions: N DiskSolution or None (unloaded disk);
    pixels: pixels along the longer side of ``extent`` = (xlo, xhi, ylo, yhi) [m] (default:
    the disks' bounding box).  Each pixel centre inside a disk gets that disk's field,
    evaluated vectorised over the pixels it covers.  quantity: "intensity" (polariscope, in [0,
    1]), or "dsigma" (sigma_1 - sigma_2 [Pa], NaN outside disks).  Returns (image (H, W) with
    row 0 at ``ylo``, extent).
    """
    from lammpsgran.elastic.run_stress import PackingSolutions
    pixels = positive_int("pixels", pixels, 8, MAX_PIXELS)
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float)
    sols = PackingSolutions.of(solutions)
    if len(sols) != len(radii):
        raise ElasticInputError("solutions", f"{len(sols)} of them",
                                f"one per disk ({len(radii)} disks)")
    if extent is None:
        extent = bounding_extent(centres, radii, 0.01)
    h, W, H = _grid(extent, pixels)
    xlo, _, ylo, _ = extent
    bg = np.nan if quantity == "dsigma" else (1.0 if brightfield else 0.0)
    img = np.full((H, W), bg)
    if not len(radii):
        return img, extent
    # each disk's box of pixel columns [i0, i1) and rows [j0, j1); every pixel of every box
    # at once (a Python loop over 10^5 disks cost seconds), disks in order so that where two
    # overlap the later one paints the pixel, as a loop over the disks would
    cx, cy = centres[:, 0], centres[:, 1]
    i0 = np.maximum(0, np.trunc((cx - radii - xlo) / h).astype(np.int64))
    i1 = np.minimum(W, np.trunc((cx + radii - xlo) / h).astype(np.int64) + 2)
    j0 = np.maximum(0, np.trunc((cy - radii - ylo) / h).astype(np.int64))
    j1 = np.minimum(H, np.trunc((cy + radii - ylo) / h).astype(np.int64) + 2)
    w, ht = np.maximum(i1 - i0, 0), np.maximum(j1 - j0, 0)
    area = w * ht
    ends = np.cumsum(area)
    budget = 1 << 19                                  # pixels per pass: ~10 MB temporaries
    first = 0
    while first < len(radii):
        last = int(np.searchsorted(ends, (ends[first - 1] if first else 0) + budget, "right"))
        last = max(last, first + 1)
        sel = np.arange(first, last)
        cnt = area[sel]
        owner = np.repeat(sel, cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        ii = i0[owner] + local % w[owner]
        jj = j0[owner] + local // w[owner]
        px = xlo + (ii + 0.5) * h - cx[owner]
        py = ylo + (jj + 0.5) * h - cy[owner]
        inside = px * px + py * py < radii[owner] * radii[owner]
        owner, ii, jj, px, py = owner[inside], ii[inside], jj[inside], px[inside], py[inside]
        ds = sols.principal_difference(owner, px, py)
        img[jj, ii] = ds if quantity == "dsigma" else \
            intensity(ds, thickness, stress_optic, wavelength, brightfield)
        first = last
    return img, extent


def _frame_index(rundir, frame: int) -> int:
    """The traj.dump frame index to image for ``frame``: a negative index counts back over the
    steps present in *both* dumps, so a run whose contacts.dump was cut shorter than its
    traj.dump (a crash) still images its last complete pair of frames."""
    from lammpsgran.rundir.format import CONTACTS, frame_steps
    if frame >= 0:
        return frame
    traj = frame_steps(rundir)
    both = sorted(set(traj) & set(frame_steps(rundir, CONTACTS)))
    if not both or -frame > len(both):
        return frame                 # read_frame says what is missing
    return traj.index(both[frame])


def render_rundir(rundir, frame=-1, *, pixels=800, width=None, modes=None,
                  stress_optic="auto", wavelength=WAVELENGTH, thickness=None,
                  brightfield=False, walls=False):
    """Photoelastic image of one frame of a run directory (box, Couette, ...).

    Contacts as point loads (``width=None``) or Gaussians of ``width`` [rad] with ``modes``;
    stress_optic [1/Pa] or ``"auto"`` (the default, :func:`auto_stress_optic`: simulated
    forces are rarely in a real sheet's range, and a fixed C shows most packings black or
    washed out; with no contact force in the frame, C falls back to ``STRESS_OPTIC``).
    thickness [m] defaults to the scene's ``particles.thickness``.  Wall (and wheel) disks,
    known from the manifest's atom types, load their neighbours but are drawn only with
    ``walls=True``: their supports are not in the contact list, so their own fields would be
    fiction.  A run without free disks is an error (there is nothing to image).
    Returns (image, extent, info dict).
    """
    from lammpsgran.elastic.run_stress import read_frame
    fr = read_frame(rundir, _frame_index(rundir, frame))
    return render_frame(fr, pixels=pixels, width=width, modes=modes, stress_optic=stress_optic,
                        wavelength=wavelength, thickness=thickness, brightfield=brightfield,
                        walls=walls, where=str(rundir))


def render_frame(fr, *, pixels=800, width=None, modes=None, stress_optic="auto",
                 wavelength=WAVELENGTH, thickness=None, brightfield=False, walls=False,
                 where="RUNDIR"):
    """:func:`render_rundir` of a frame already read (a
    :class:`~lammpsgran.elastic.run_stress.PackingFrame`), same arguments; ``where`` names the
    run in errors."""
    from lammpsgran.elastic.run_stress import solve_packing
    if fr.wall.all():
        raise ElasticInputError("RUNDIR", where, f"a run with free disks: this one has "
                                f"none ({int(fr.wall.sum())} wall disks), so no disk carries a "
                                "stress to image")
    t = fr.thickness if thickness is None else positive("thickness", thickness, "m")
    positive("wavelength", wavelength, "m")
    sols = solve_packing(fr, width=width, modes=modes)
    exposure = "given"
    if isinstance(stress_optic, str):
        if stress_optic != "auto":
            raise ElasticInputError("stress_optic", stress_optic,
                                    "a number > 0 [1/Pa] or 'auto'")
        f = np.hypot(fr.contacts["fnx"] + fr.contacts["ftx"], fr.contacts["fny"]
                     + fr.contacts["fty"]) / fr.thickness
        if f.size and np.median(f) > 0:
            stress_optic = auto_stress_optic(f, fr.radius, t, wavelength)
            exposure = "auto: one fringe at R/2 from a median contact"
        else:
            stress_optic = STRESS_OPTIC
            exposure = "default: no contact carries a force in this frame (the image is dark)"
    stress_optic = positive("stress_optic", stress_optic, "1/Pa")
    keep = np.ones(fr.ids.size, bool) if walls else ~fr.wall
    lo = (fr.x - fr.radius[:, None]).min(0)              # frame: every disk, walls included
    hi = (fr.x + fr.radius[:, None]).max(0)
    pad = 0.01 * max(hi - lo)
    extent = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)
    # in dark field an unloaded disk paints intensity(0), the background itself: drawing
    # only the loaded ones gives the same picture (at 10^5 disks with a tenth loaded, 10x
    # fewer pixels to evaluate)
    draw = keep & sols.loaded if not brightfield else keep
    img, extent = render(fr.x[draw], fr.radius[draw], sols.take(draw),
                         pixels=pixels, extent=extent, thickness=t, stress_optic=stress_optic,
                         wavelength=wavelength, brightfield=brightfield)
    info = {"step": fr.step, "disks": int(keep.sum()), "walls": int(fr.wall.sum()),
            "contacts": int(fr.contacts["id1"].size),
            "thickness": t, "stress_optic": stress_optic, "wavelength": wavelength,
            "fringe_value": wavelength / stress_optic, "exposure": exposure,
            "brightfield": bool(brightfield)}
    return img, extent, info


def save_png(image, path, *, dpi_scale=1):
    """Write a [0, 1] grey image as PNG, row 0 at the bottom (y up)."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    img = np.asarray(image, dtype=float)
    if dpi_scale > 1:
        img = np.kron(img, np.ones((dpi_scale, dpi_scale)))
    plt.imsave(str(path), np.clip(img, 0, 1), cmap="gray", vmin=0.0, vmax=1.0, origin="lower")
    return path


def write_scaled_image(image, extent, info: dict, path, *, fringes: float = 3.0):
    """The image with its fringe scale: a strip below it showing the intensity the
    polariscope gives for ``sigma_1 - sigma_2`` from 0 to ``fringes`` fringes, labelled in
    the stress unit (MPa ... mPa) that keeps its numbers readable (one fringe = ``lambda / (C
    t)``), so the reader can turn a band count into a stress.
    ``info`` is :func:`render_rundir`'s.  Writes a PNG; returns ``path``."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    img = np.clip(np.asarray(image, dtype=float), 0, 1)
    xlo, xhi, ylo, yhi = extent
    aspect = (yhi - ylo) / max(xhi - xlo, 1e-300)
    width = 6.0
    height = width * aspect + 1.5
    fig = plt.figure(figsize=(width, height))
    ax = fig.add_axes([0.02, 1.3 / height, 0.96, (width * aspect) / height * 0.93])
    ax.imshow(img, extent=extent, origin="lower", cmap="gray", vmin=0, vmax=1,
              interpolation="nearest")
    ax.set_axis_off()
    per = info["wavelength"] / (info["stress_optic"] * info["thickness"])   # Pa per fringe
    ax.set_title(f"step {info['step']}: {info['disks']} disks, {info['contacts']} contacts; "
                 f"C = {info['stress_optic']:.3g} 1/Pa, t = {info['thickness']:g} m",
                 fontsize=9)
    sc = fig.add_axes([0.08, 0.5 / height, 0.84, 0.3 / height])
    # the stress unit that keeps the scale's numbers between ~0.1 and ~1000
    unit, u = next(((n, f) for n, f in (("MPa", 1e6), ("kPa", 1e3), ("Pa", 1.0), ("mPa", 1e-3))
                    if fringes * per >= 0.5 * f), ("µPa", 1e-6))
    ds = np.linspace(0.0, fringes * per, 600)
    strip = intensity(ds, info["thickness"], info["stress_optic"], info["wavelength"],
                      info.get("brightfield", False))
    sc.imshow(strip[None, :], extent=(0, fringes * per / u, 0, 1), aspect="auto",
              cmap="gray", vmin=0, vmax=1)
    sc.set_yticks([])
    ticks = np.arange(0, fringes + 0.01, 0.5) * per / u
    sc.set_xticks(ticks)
    sc.set_xticklabels([f"{t:.3g}" for t in ticks], fontsize=8)
    sc.set_xlabel(f"σ₁ − σ₂ [{unit}]   (one fringe = {per / u:.3g} {unit}; "
                  f"{info.get('exposure', '')})", fontsize=8)
    top = sc.secondary_xaxis("top", functions=(lambda k: k * u / per, lambda n: n * per / u))
    top.set_xticks(np.arange(0, fringes + 0.01, 1.0))
    top.tick_params(labelsize=8)
    top.set_xlabel("fringe order", fontsize=8, labelpad=1)
    save_figure(fig, path, dpi=max(80, int(len(img[0]) / (0.96 * width))), tight=False,
                facecolor="white")
    return path
