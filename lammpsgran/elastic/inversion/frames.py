"""A run frame as an experimenter would see it: the photoelastic image at a chosen
resolution, the disks in pixels, and the run's own contact forces to score a fit against.

Pixel convention (:mod:`.model`): pixel (j, i) of the image array (row 0 at the bottom, y up)
is centred at ``(i, j)`` [px]; a disk at ``x`` [m] sits at ``(x - xlo) / h - 1/2`` [px] for the
renderer's pixel size ``h`` and lower corner ``xlo``
(:func:`lammpsgran.elastic.photoelastic.render` puts pixel centres at ``xlo + (i + 1/2) h``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lammpsgran.elastic.errors import ElasticInputError


@dataclass
class ImagedFrame:
    """An image of a run frame and its truth.

    image (H, W) [0, 1], row 0 at the bottom; x, y, r (N,) [px] of every atom (walls too);
    ids (N,) atom ids; wall (N,) bool; fit (N,) bool: free disks with their centre in the image (the
    ones to fit: centre in the image, so at least about half of the disk shows); px_per_m [px/m]; fringe_value f_sigma [N/m]; truth: dict of (C,) arrays
    ``i j fn ft`` (disk rows, local normal force pushing in and tangential force along +theta
    of disk i [N]) of the run's contacts; step; brightfield; width: contact width of the render
    [rad] (None: point loads); extent [m] of the image.
    """

    image: np.ndarray
    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    ids: np.ndarray
    wall: np.ndarray
    fit: np.ndarray
    px_per_m: float
    fringe_value: float
    truth: dict
    step: int
    brightfield: bool
    width: float | None
    extent: tuple

    @property
    def newton_per_q(self) -> float:
        """Newtons per unit of the model's force ``q`` (:mod:`.model`): ``f_sigma / P``."""
        return self.fringe_value / self.px_per_m


def true_contacts(fr) -> dict:
    """The run's contacts as local forces: ``{"i", "j", "fn", "ft"}`` (C,) with ``i < j``
    disk rows, ``fn`` the normal force pushing into disk i and ``ft`` the tangential force
    on disk i along +theta (counter-clockwise) [N], as
    :func:`~lammpsgran.elastic.run_stress.contact_loads` loads the disks."""
    con = fr.contacts
    if not con or con["id1"].size == 0:
        e = np.zeros(0)
        return {"i": e.astype(np.intp), "j": e.astype(np.intp), "fn": e, "ft": e}
    i, j = fr.index_of(con["id1"]), fr.index_of(con["id2"])
    F = (con["fnx"] + con["ftx"]) + 1j * (con["fny"] + con["fty"])
    swap = i > j
    F = np.where(swap, -F, F)                     # the force on the lower row
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    d = (fr.x[j, 0] - fr.x[i, 0]) + 1j * (fr.x[j, 1] - fr.x[i, 1])
    loc = np.conj(d / np.abs(d)) * F
    return {"i": i.astype(np.intp), "j": j.astype(np.intp), "fn": -loc.real, "ft": loc.imag}


def image_frame(fr, *, radius_px: float = 30.0, fringes: float = 2.0, width=None,
                brightfield: bool = False, region=None, wavelength: float = 550e-9) -> ImagedFrame:
    """Render frame ``fr`` (a :class:`~lammpsgran.elastic.run_stress.PackingFrame`) for
    inversion.

    radius_px: the median free-disk radius in pixels (sets the pixel size); fringes: the
    exposure, ``fringes`` fringes at R/2 from a contact carrying the median load
    (:func:`~lammpsgran.elastic.photoelastic.auto_stress_optic`); width: contacts rendered as
    Gaussians of this angular standard deviation [rad] (the fit assumes point loads); region:
    (xlo, xhi, ylo, yhi) [m] to image (default the whole frame); wall disks load their
    neighbours and are not drawn (their supports are not in the contact list).
    """
    from lammpsgran.elastic.run_stress import solve_packing
    from lammpsgran.elastic.photoelastic import auto_stress_optic, render
    if fr.wall.all():
        raise ElasticInputError("RUNDIR", "frame", "a frame with free disks")
    R_med = float(np.median(fr.radius[~fr.wall]))
    h = R_med / float(radius_px)
    if region is None:
        lo = (fr.x - fr.radius[:, None]).min(0)
        hi = (fr.x + fr.radius[:, None]).max(0)
        pad = 0.01 * max(hi - lo)
        region = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)
    xlo, xhi, ylo, yhi = region
    W = int(np.ceil((xhi - xlo) / h))
    H = int(np.ceil((yhi - ylo) / h))
    extent = (xlo, xlo + W * h, ylo, ylo + H * h)
    truth = true_contacts(fr)
    t = fr.thickness
    F = np.hypot(truth["fn"], truth["ft"])
    if not F.size or not np.median(F) > 0:
        raise ElasticInputError("RUNDIR", "frame", "a frame whose contacts carry force")
    C = auto_stress_optic(F / t, fr.radius[~fr.wall], t, wavelength, fringes)
    sols = solve_packing(fr, width=width)
    draw = ~fr.wall
    # only the disks that reach the region are painted
    near = draw & (fr.x[:, 0] + fr.radius > xlo) & (fr.x[:, 0] - fr.radius < extent[1]) \
        & (fr.x[:, 1] + fr.radius > ylo) & (fr.x[:, 1] - fr.radius < extent[3])
    img, _ = render(fr.x[near], fr.radius[near], sols.take(near), pixels=max(W, H),
                    extent=extent, thickness=t, stress_optic=C, wavelength=wavelength,
                    brightfield=brightfield)
    img = img[:H, :W]
    x = (fr.x[:, 0] - xlo) / h - 0.5
    y = (fr.x[:, 1] - ylo) / h - 0.5
    r = fr.radius / h
    # fitted: every free disk whose centre is in the image (at least about half of it
    # shows); a disk cut by the edge still tells its contacts' forces from what shows
    inside = (x > -0.5) & (x < W - 0.5) & (y > -0.5) & (y < H - 0.5)
    return ImagedFrame(img, x, y, r, fr.ids.copy(), fr.wall.copy(), draw & inside, 1.0 / h,
                       wavelength / C, truth, int(fr.step), bool(brightfield), width, extent)
