"""Contact forces from a photoelastic image: per-disk and global least-squares fits.

Both fits minimise the pixel residual ``I_model - I_observed`` with
``scipy.optimize.least_squares`` (trust-region reflective, box bounds ``q_n >= 0`` and
``|f_t / f_n| <= mu``, the analytic Jacobian of :mod:`.model`), from a G^2 initial guess:

* **per disk** (what PeGS and pepe-granular do): each disk's contacts fitted to that disk's
  pixels alone, so a contact gets two estimates, one from each of its disks, and Newton's
  third law holds only as well as they agree.  The contact's force is the estimate under
  which both disks' pixels fit better.
* **global**: one fit of every contact to every fitted disk's pixels, each contact's force
  shared by its two disks, so Newton's third law holds by construction; the Jacobian is sparse
  (a disk's pixels depend on its own contacts only).  It starts from the per-disk fit.

The start decides everything: the intensity is periodic in the force, and a fit started more
than about a fringe away converges to the wrong fringe order (from the right basin it converges
to rounding).  Per disk: the G^2 force (the ``gsquare.m`` stencil,
:func:`lammpsgran.elastic.photoelastic.gsquared_image`) of all its candidates, then each
contact's own from the G^2 near it, over pixels with coarse fringes only (fine fringes are the
first an optical blur washes out); a second start per contact by counting the fringes along
its diameter; one-contact residual scans over both starts' ranges pick each contact's basin
on the pixels whose fringes the image resolves (fringe density below ``alias``: nearer a
contact the pixels alias the fringes and carry no information a fit can use); the
least-squares fit; the mask and the fit again.  Disks go from sparse fringes to dense, each
starting from the contacts its whole, well-fitted neighbours have fitted already (held during
its first scans), so a heavily fringed disk inherits its neighbours' fringe orders.  A disk
whose residual stays far above the noise level (the better quarter of the disks') is fitted
again from its neighbours' forces, then from a few seeded random starts, the best kept.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lammpsgran.elastic.inversion.candidates import Candidates
from lammpsgran.elastic.inversion.model import DiskModel, disk_pixels, unit_fields

METHODS = ("global", "per-disk")
DEFAULT_METHOD = "global"
DEFAULT_RIM = 1.0          # px of the rim left out: the image jumps to the background there
DEFAULT_FRICTION = 1.0     # |f_t| <= mu f_n bound when the material's mu is not known
Q_GRID = np.geomspace(1e-3, 30.0, 40)   # trial normal forces, in units of R q-per-px
RESTART_ROUNDS = 3         # rounds of neighbour restarts while they help
STAGE0_PIXELS = 1500       # pixels of the first (basin-picking) fit of a disk
STAGE0_TOL = 1e-5          # ... at this tolerance: it only picks the basin and the mask
RANDOM_STARTS = 6          # seeded random restarts of a disk still in a wrong basin
MASK_MARGIN = 1.5          # the alias mask of 1.5x the current forces (a low guess is safe)
GLOBAL_NFEV = 30           # the global fit starts at the per-disk optimum: a few steps
LSMR_ITER = 20             # inner iterations per global step: inexact steps, fewer matvecs
RESTART_RMS = 0.02         # a disk fitted worse than this (rms intensity) is restarted
ALIAS = 0.3                # fringes per pixel above which a pixel is left out of a fit
G2_ALIAS = 0.1             # G^2 guesses use pixels below this fringe density (blur-proof)
COUNT_OUTER = 0.6          # fringe_count reads the profile from 0.6 R in to the contact
COUNT_PROMINENCE = 0.25    # an extremum of the profile must stand out by this much
COUNT_SPACING = 1.5        # px: extrema closer than this are aliased, the count stops
COUNT_SMOOTH = 0.5         # px: the profile smoothed over this (noise) before counting
SWEEPS = 2                 # passes of one-contact scans (scan_guess)
SCAN_COARSE = np.geomspace(0.02, 20.0, 39)   # x the G^2 force: ~20% steps
SCAN_WIDE = np.geomspace(0.3, 3.0, 80)      # around a start: 3% steps
SCAN_FINE = np.linspace(0.96, 1.04, 9)       # around the best: 1% steps
NEAR = 0.6                 # a contact's scan looks at the pixels within NEAR R of it


def _bad_rms(typical: float) -> float:
    """The residual above which a disk's fit is taken to have landed in a wrong basin:
    well above the typical disk's (the noise), with a floor for noiseless images."""
    return max(3.0 * typical, typical + RESTART_RMS)


class Interrupted(Exception):
    """The fit was stopped (KeyboardInterrupt); nothing of it is returned."""


@dataclass
class Inversion:
    """What :func:`invert` found.

    candidates: the :class:`Candidates` fitted; qn, qt (M,): each candidate's normal and
    tangential force in q units (``F = q f_sigma / P``); fn, ft (M,) [N] when ``newton_per_q``
    was given (else q); sides (M, 2, 2): per-disk estimates ``(q_n, q_t)`` from disk i and disk
    j (NaN where that disk was not fitted); guess (M,) the G^2 initial q_n; fitted (N,) bool;
    rms (N,) per-disk rms intensity residual (NaN for disks not fitted); pixels (N,) pixels
    used per disk; method; seconds: wall times of the stages and ``cpu``, the CPU time of the
    whole; nfev: residual evaluations.
    """

    candidates: Candidates
    qn: np.ndarray
    qt: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    sides: np.ndarray
    guess: np.ndarray
    fitted: np.ndarray
    rms: np.ndarray
    pixels: np.ndarray
    method: str
    seconds: dict = field(default_factory=dict)
    nfev: int = 0
    models: list = field(default_factory=list, repr=False)
    brightfield: bool = False
    shape: tuple = ()

    def model_image(self, background=None) -> np.ndarray:
        """The fitted image (H, W): each fitted disk's model at its pixels, ``background``
        (default: the dark- or bright-field background) elsewhere."""
        H, W = self.shape
        bg = (1.0 if self.brightfield else 0.0) if background is None else background
        out = np.full(H * W, bg, float)
        for m in self.models:
            k = m.contacts
            out[m.pixels] = m.intensity(self.qn[k], _ratio(self.qn[k], self.qt[k]),
                                        self.brightfield)
        return out.reshape(H, W)

    def fitted_pixels(self) -> np.ndarray:
        """(H, W) bool: the pixels the model covers (every fitted disk's, within its rim)."""
        H, W = self.shape
        out = np.zeros(H * W, bool)
        for m in self.models:
            out[m.pixels] = True
        return out.reshape(H, W)

    def newton_residual(self) -> np.ndarray:
        """Per contact fitted from both sides: ``|F_i - F_j| / max(|F_i|, |F_j|)`` of its two
        per-disk estimates (NaN otherwise); 0 for the global fit by construction."""
        a, b = self.sides[:, 0], self.sides[:, 1]
        d = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
        s = np.maximum(np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(s > 0, d / s, 0.0)


def _ratio(qn, qt):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(qn > 0, qt / np.where(qn > 0, qn, 1.0), 0.0)


def build_models(image, x, y, r, cand: Candidates, fit, *, rim: float = DEFAULT_RIM):
    """A :class:`DiskModel` for every fitted disk (``fit`` (N,) bool) of an image (H, W) (row
    0 at the bottom, pixel (j, i) centred at ``(i, j)`` [px])."""
    image = np.asarray(image, float)
    flat = image.ravel()
    contacts_of = [[] for _ in range(len(r))]
    for c, (a, b) in enumerate(zip(cand.i, cand.j)):
        contacts_of[a].append(c)
        contacts_of[b].append(c)
    models = []
    for d in np.flatnonzero(fit):
        pix, dx, dy = disk_pixels(x[d], y[d], r[d], image.shape, rim)
        cs = np.asarray(contacts_of[d], np.intp)
        ang = cand.angle_on(cs, d) if cs.size else np.zeros(0)
        U = unit_fields(dx, dy, r[d], ang) if cs.size else np.zeros((pix.size, 0), complex)
        models.append(DiskModel(int(d), pix, dx, dy, flat[pix], cs, ang, U))
    return models


# ----------------------------------------------------------------------------- G^2 guess
def _neighbours(pixels: np.ndarray, W: int) -> np.ndarray:
    """(P, 8) positions in ``pixels`` (sorted flat indices) of each pixel's neighbours, in
    the order (j, i-1), (j, i+1), (j-1, i), (j+1, i), (j-1, i+1), (j+1, i-1), (j+1, i+1),
    (j-1, i-1); -1 where the neighbour is not a pixel of the disk."""
    offs = np.array([-1, 1, -W, W, -W + 1, W - 1, W + 1, -W - 1])
    want = pixels[:, None] + offs[None, :]
    pos = np.searchsorted(pixels, want)
    pos = np.clip(pos, 0, pixels.size - 1)
    return np.where(pixels[pos] == want, pos, -1)


def _g2(values: np.ndarray, nb: np.ndarray) -> np.ndarray:
    """G^2 (..., P) of intensities ``values`` (..., P) with neighbour table ``nb``; NaN where
    a neighbour is missing (the same stencil as ``gsquared_image``)."""
    v = np.concatenate([values, np.full(values.shape[:-1] + (1,), np.nan)], axis=-1)
    n = v[..., nb]                                     # (..., P, 8); -1 -> the NaN column
    g1, g2 = n[..., 0] - n[..., 1], n[..., 2] - n[..., 3]
    g3, g4 = n[..., 4] - n[..., 5], n[..., 6] - n[..., 7]
    return g1 * g1 / 4 + g2 * g2 / 4 + g3 * g3 / 8 + g4 * g4 / 8


def _match(target: float, curve: np.ndarray, grid: np.ndarray) -> float:
    """The smallest grid value (log-interpolated) at which ``curve`` reaches ``target``."""
    above = np.flatnonzero(curve >= target)
    if not above.size:
        return float(grid[np.nanargmax(curve)])
    k = above[0]
    if k == 0:
        return float(grid[0])
    c0, c1 = curve[k - 1], curve[k]
    t = 0.0 if c1 <= c0 else (target - c0) / (c1 - c0)
    if grid[k - 1] <= 0:
        return float(grid[k - 1] + t * (grid[k] - grid[k - 1]))
    return float(np.exp(np.log(grid[k - 1]) + t * (np.log(grid[k]) - np.log(grid[k - 1]))))


def g2_scale(m: DiskModel, radius: float, W: int, brightfield: bool) -> float:
    """The one normal force [q] on all of a disk's candidates whose model image has the
    observed disk's mean G^2 (module docstring)."""
    from lammpsgran.elastic.inversion.model import intensity_of
    nb = _neighbours(m.pixels, W)
    obs = _g2(m.observed, nb)
    ok = np.isfinite(obs)
    if not ok.any() or not m.contacts.size:
        return 0.1 * radius
    grid = Q_GRID * radius
    Dall = m.U[:, 0::2].sum(axis=1)
    model = _g2(intensity_of(grid[:, None] * Dall[None, :], brightfield), nb)
    q = _match(float(np.mean(obs[ok])), np.nanmean(np.where(ok, model, np.nan), axis=1), grid)
    # again over the pixels whose fringes stay coarse at twice that force: finer fringes are
    # the first an optical blur washes out, and their G^2 would pull the force down
    fine = ok & (m.fringe_density(np.full(m.contacts.size, 2 * q), radius) < G2_ALIAS)
    if fine.sum() >= 16:
        with np.errstate(invalid="ignore"):
            q = _match(float(np.mean(obs[fine])),
                       np.nanmean(np.where(fine, model, np.nan), axis=1), grid)
    return q


def g2_contacts(m: DiskModel, q: float, radius: float, W: int, brightfield: bool,
                sweeps: int = 2, alias: float = ALIAS) -> np.ndarray:
    """Per-contact normal forces (K,) [q] from G^2: for each contact, the force whose model
    has the observed mean G^2 over the pixels within NEAR R of it (the disk's other contacts
    held), over pixels whose fringes the image resolves at twice the disk's G^2 force (where
    the pixels alias the fringes G^2 no longer grows with the force).  G^2 grows
    monotonically with the force where the fringes are resolved, so this picks the fringe
    order that the pixel residual alone cannot."""
    from lammpsgran.elastic.inversion.model import intensity_of
    K = m.contacts.size
    nb = _neighbours(m.pixels, W)
    obs = _g2(m.observed, nb)
    N = m.U[:, 0::2]
    qs = np.full(K, float(q))
    ok = np.isfinite(obs) & (m.fringe_density(np.full(K, 2 * q), radius) < min(alias, G2_ALIAS))
    z = m.dx + 1j * m.dy
    grid = np.r_[0.0, float(q) * SCAN_COARSE]
    # each contact's G^2 is evaluated on the pixels near it (and their neighbours) only
    local = []
    for k in range(K):
        d = np.abs(z - radius * np.exp(1j * m.angles[k]))
        rows = np.flatnonzero(d < NEAR * radius + 1.5)
        local.append((rows, _neighbours(m.pixels[rows], W), (d[rows] < NEAR * radius)
                      & ok[rows]))
    for _ in range(sweeps):
        for k in range(K):
            rows, lnb, near = local[k]
            if near.sum() < 4:
                continue
            rest = N[rows] @ qs - qs[k] * N[rows, k]
            vals = _g2(intensity_of(rest[None, :] + grid[:, None] * N[None, rows, k],
                                    brightfield), lnb)
            with np.errstate(invalid="ignore"):
                curve = np.nanmean(np.where(near & np.isfinite(vals), vals, np.nan), axis=1)
            if not np.isfinite(curve).any():
                continue
            near = rows[near]
            target = float(np.mean(obs[near]))
            qs[k] = _match(target, curve, grid) if target > curve[0] else 0.0
    return qs


def fringe_count(image: np.ndarray, cx: float, cy: float, radius: float, angles,
                 brightfield: bool, inner: float = 1.0, outer: float = COUNT_OUTER):
    """Per-contact normal forces (K,) [q] by counting fringes, as one reads them by eye: along
    the diameter from each contact, from ``outer`` R in towards the contact, the intensity
    profile's extrema (two per fringe; found with :func:`scipy.signal.find_peaks` on the
    profile smoothed over a pixel, prominence COUNT_PROMINENCE) until they come closer than
    COUNT_SPACING px (the pixels stop resolving the fringes there).  The contact's own
    Flamant field dominates near it, so ``q = (counted fringes) / (|N(rho_in)| -
    |N(rho_out)|)`` with ``N`` its unit field along the ray.  NaN where fewer than two
    extrema are found (under a fringe: G^2 decides).  Unlike G^2 it does not saturate when
    fringes crowd, nor fall when the optics blur them."""
    from scipy.ndimage import gaussian_filter1d, map_coordinates
    from scipy.signal import find_peaks
    from lammpsgran.elastic.inversion.model import unit_fields
    out = np.full(len(angles), np.nan)
    step = 0.25
    rho = np.arange(inner, outer * radius, step)              # distance from the contact
    for k, a in enumerate(angles):
        e = np.exp(1j * a)
        z = radius * e * (1.0 - rho / radius)                 # towards the centre
        prof = map_coordinates(image, [cy + z.imag, cx + z.real], order=1, mode="nearest")
        prof = gaussian_filter1d(prof, COUNT_SMOOTH / step)
        pk = np.sort(np.r_[find_peaks(prof, prominence=COUNT_PROMINENCE)[0],
                           find_peaks(-prof, prominence=COUNT_PROMINENCE)[0]])[::-1]
        if pk.size < 2:
            continue
        # from the outside in, while the extrema stay resolved
        gaps = -np.diff(rho[pk])
        stop = np.flatnonzero(gaps < COUNT_SPACING)
        n_ext = (stop[0] + 1) if stop.size else pk.size
        if n_ext < 2:
            continue
        lo, hi = rho[pk[n_ext - 1]], rho[pk[0]]
        U = unit_fields(np.array([(radius - lo) * e.real, (radius - hi) * e.real]),
                        np.array([(radius - lo) * e.imag, (radius - hi) * e.imag]),
                        radius, np.array([a]))[:, 0]
        dN = abs(U[0]) - abs(U[1])
        if dN > 0:
            out[k] = 0.5 * (n_ext - 1) / dN
    return out


def scan_guess(m: DiskModel, q: float, radius: float, brightfield: bool,
               sweeps: int = SWEEPS, start=None, hold=None, ratio=None,
               alt=None) -> np.ndarray:
    """Initial normal forces (K,) [q]: from ``q`` on every candidate (or ``start``),
    ``sweeps`` passes of one-contact scans, each contact's force set to the grid value (0,
    or ``q`` times a geometric grid, then refined around the best) with the least residual
    over the pixels within NEAR R of that contact, the other contacts held.  The image is
    periodic in the force, so a least-squares fit started more than about a fringe away
    converges to the wrong fringe order; near its contact a disk's image is that contact's,
    so the scans pick the basin one contact at a time."""
    from lammpsgran.elastic.inversion.model import intensity_of
    K = m.contacts.size
    N = m.U[:, 0::2]
    qs = np.full(K, float(q)) if start is None else np.asarray(start, float).copy()
    u = np.zeros(K) if ratio is None else np.asarray(ratio, float)
    Nu = N + m.U[:, 1::2] * u[None, :]               # a contact's field at its f_t / f_n
    N = Nu
    D = N @ qs
    z = m.dx + 1j * m.dy
    near = [np.flatnonzero(np.abs(z - radius * np.exp(1j * a)) < NEAR * radius)
            for a in m.angles]
    hold = np.zeros(K, bool) if hold is None else np.asarray(hold, bool)
    for _ in range(sweeps):
        for k in np.flatnonzero(~hold):
            p = near[k] if near[k].size >= 4 else np.arange(z.size)
            rest = D[p] - qs[k] * N[p, k]
            best = qs[k]
            # a restart (some contacts held) scans the others over the whole range
            first = np.r_[0.0, float(q) * SCAN_COARSE] if hold.any() else \
                np.r_[0.0, max(qs[k], 1e-2 * q) * SCAN_WIDE]
            if alt is not None and np.isfinite(alt[k]) and alt[k] > 0 and not hold.any():
                first = np.r_[first, alt[k] * SCAN_WIDE]     # a second start's range too
            for grid in (first, None):
                if grid is None:
                    if best == 0.0:
                        break
                    grid = best * SCAN_FINE
                res = intensity_of(rest[None, :] + grid[:, None] * N[None, p, k], brightfield)
                cost = np.sum((res - m.observed[None, p]) ** 2, axis=1)
                best = float(grid[int(np.argmin(cost))])
            D += (best - qs[k]) * N[:, k]
            qs[k] = best
    return qs


# ----------------------------------------------------------------------------- the fits
class _Cached:
    """Residual and Jacobian computed together (least_squares asks for them one after the
    other at the same x)."""

    def __init__(self, compute):
        self.compute, self.x, self.value = compute, None, None

    def __call__(self, x):
        if self.x is None or not np.array_equal(x, self.x):
            self.x, self.value = x.copy(), self.compute(x)
        return self.value


def _fit_disk(m: DiskModel, q0, friction, brightfield, tol, max_nfev, u0=None):
    from scipy.optimize import least_squares
    K = m.contacts.size
    both = _Cached(lambda x: m.residual_and_jacobian(x[0::2], x[1::2], brightfield))
    lo = np.tile([0.0, -friction], K)
    hi = np.tile([np.inf, friction], K)
    x0 = np.empty(2 * K)
    x0[0::2] = np.maximum(q0, 1e-6 * max(float(np.max(q0, initial=0.0)), 1e-3))
    x0[1::2] = 0.0 if u0 is None else np.clip(u0, -friction, friction)
    res = least_squares(lambda x: both(x)[0], x0, jac=lambda x: both(x)[1], bounds=(lo, hi),
                        method="trf", x_scale="jac", ftol=tol, xtol=tol, gtol=tol,
                        max_nfev=max_nfev)
    return res.x, float(np.sqrt(np.mean(res.fun ** 2))) if res.fun.size else 0.0, res.nfev


@dataclass
class DiskFit:
    """One disk's per-disk fit: guess (K,) the initial q_n; x (2K,) fitted ``(q_n, u)`` per
    contact; keep (P,) bool the pixels fitted (fringes resolved); rms over them; nfev."""

    guess: np.ndarray
    x: np.ndarray
    keep: np.ndarray
    rms: float
    nfev: int


def fit_one_disk(m: DiskModel, radius: float, W: int, friction: float, brightfield: bool,
                 tol: float, max_nfev: int, start=None, hold=None, ratio=None,
                 alias: float = ALIAS, counted=None) -> DiskFit:
    """One disk's contacts: the G^2 forces (:func:`g2_contacts`, or ``start`` (K,)), the
    one-contact scans and a least-squares fit on the pixels whose fringes the image resolves
    (fringe density < ALIAS at the current forces), then the scans and the fit again with the
    mask of the fitted forces."""
    q = g2_scale(m, radius, W, brightfield)
    K = m.contacts.size
    qn = np.full(K, q) if start is None else np.asarray(start, float)
    if start is not None and np.any(qn > 0):
        q = float(np.median(qn[qn > 0]))
    nfev = 0
    guess = None
    for stage in range(2):
        # the mask of somewhat larger forces: a contact guessed low would otherwise bring its
        # aliased pixels into the fit
        keep = m.fringe_density(MASK_MARGIN * np.maximum(qn, 0.0), radius) < alias
        if keep.sum() < 4 * K:           # a disk all fringes: use them all
            keep[:] = True
        sub = m.subset(keep)
        if stage == 0 and start is None:
            begin = g2_contacts(m, q, radius, W, brightfield, alias=alias)
        else:
            begin = qn
        q0 = scan_guess(sub, q, radius, brightfield, start=begin,
                        hold=hold if stage == 0 else None,
                        alt=counted if stage == 0 else None,
                        ratio=ratio if stage == 0 else xf[1::2])
        guess = q0 if guess is None else guess
        # stage 0 only picks the basin and the mask: a loose tolerance on a pixel subsample
        # (about STAGE0_PIXELS) does; stage 1 converges on every resolved pixel
        fit_on = sub
        if stage == 0 and sub.pixels.size > 2 * STAGE0_PIXELS:
            every = int(sub.pixels.size // STAGE0_PIXELS)
            pick = np.zeros(sub.pixels.size, bool)
            pick[::every] = True
            fit_on = sub.subset(pick)
        xf, e, nf = _fit_disk(fit_on, q0, friction, brightfield,
                              STAGE0_TOL if stage == 0 else tol, max_nfev,
                              ratio if stage == 0 else xf[1::2])
        if stage == 0 and fit_on is not sub:
            r0 = sub.residual_and_jacobian(xf[0::2], xf[1::2], brightfield, jac=False)[0]
            e = float(np.sqrt(np.mean(r0 ** 2)))
        nfev += nf
        qn = xf[0::2]
    return DiskFit(guess, xf, keep, e, nfev)


def _global_fit(models, x0, friction, brightfield, tol, max_nfev):
    """One least-squares over every contact that a fitted disk sees, CSR Jacobian."""
    from scipy.optimize import least_squares
    from scipy.sparse import csr_matrix
    cols = np.unique(np.concatenate([m.contacts for m in models] + [np.zeros(0, np.intp)]))
    where = {int(c): k for k, c in enumerate(cols)}
    local = [np.array([where[int(c)] for c in m.contacts], np.intp) for m in models]
    rows = sum(m.pixels.size for m in models)
    # the sparsity pattern is fixed: each pixel row of disk d holds that disk's 2K columns
    indptr = [np.zeros(1, np.int64)]
    indices = []
    end = 0
    for m, lc in zip(models, local):
        w = 2 * lc.size
        c2 = np.empty(w, np.int64)
        c2[0::2], c2[1::2] = 2 * lc, 2 * lc + 1
        indices.append(np.tile(c2, m.pixels.size))
        indptr.append(end + w * np.arange(1, m.pixels.size + 1))
        end += w * m.pixels.size
    indptr = np.concatenate(indptr)
    indices = np.concatenate(indices) if indices else np.zeros(0, np.int64)
    n = 2 * cols.size

    def compute(x):
        qn, u = x[0::2], x[1::2]
        rs, js = [], []
        for m, lc in zip(models, local):
            r, J = m.residual_and_jacobian(qn[lc], u[lc], brightfield)
            rs.append(r)
            js.append(J.ravel())
        data = np.concatenate(js) if js else np.zeros(0)
        return np.concatenate(rs), csr_matrix((data, indices, indptr), shape=(rows, n))

    both = _Cached(compute)
    lo = np.tile([0.0, -friction], cols.size)
    hi = np.tile([np.inf, friction], cols.size)
    xs = np.empty(n)
    xs[0::2] = np.maximum(x0[cols, 0], 1e-9)
    xs[1::2] = np.clip(x0[cols, 1], -friction, friction)
    res = least_squares(lambda x: both(x)[0], xs, jac=lambda x: both(x)[1], bounds=(lo, hi),
                        method="trf", tr_solver="lsmr", tr_options={"maxiter": LSMR_ITER},
                        x_scale="jac", ftol=tol, xtol=tol,
                        gtol=tol, max_nfev=max_nfev)
    return cols, res.x, res.nfev


def invert(image, x, y, r, *, candidates: Candidates, fit=None, brightfield: bool = False,
           friction: float = DEFAULT_FRICTION, rim: float = DEFAULT_RIM,
           method: str = DEFAULT_METHOD, newton_per_q: float = 1.0, tol: float = 1e-8,
           max_nfev: int = 200, alias: float = ALIAS, progress=None) -> Inversion:
    """Fit the contact forces of the candidates to an image.

    image (H, W) intensities in [0, 1], row 0 at the bottom (y up), pixel (j, i) centred at
    ``(i, j)`` [px]; x, y, r (N,) disk centres and radii [px]; candidates: the contacts to fit
    (:func:`~lammpsgran.elastic.inversion.candidates.find_candidates`); fit (N,) bool: the
    disks whose pixels are fitted (default all; the others -- walls, disks cut by the image
    edge -- only load their fitted neighbours); friction: the bound ``|f_t| <= mu f_n``; rim
    [px]: pixels within ``rim`` of a disk's edge left out; method: "global" or "per-disk"
    (module docstring); newton_per_q: ``f_sigma / P`` [N per q], so that ``fn``, ``ft`` come
    out in newtons; alias: the fringe density [fringes/px] above which pixels are left out
    (lower it for a blurred image: a point-spread function of width s [px] washes out
    fringes finer than ~2 pi s); progress: a :func:`lammpsgran.progress.bar` over the disks
    (updated as each is fitted).  A KeyboardInterrupt raises :class:`Interrupted`.
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    x, y, r = (np.asarray(v, float) for v in (x, y, r))
    N = r.size
    fit = np.ones(N, bool) if fit is None else np.asarray(fit, bool)
    image = np.asarray(image, float)
    M = len(candidates)
    models = build_models(image, x, y, r, candidates, fit, rim=rim)
    t1 = time.perf_counter()
    sides = np.full((M, 2, 2), np.nan)
    guess_side = np.full((M, 2), np.nan)
    side_rms = np.full((M, 2), np.nan)
    by_disk = {m.disk: m for m in models}
    rms = np.full(N, np.nan)
    pixels = np.zeros(N, np.intp)
    nfev = 0
    fits: dict[int, DiskFit] = {}
    def neighbours_known(m, good):
        """Starts (q_n, u) of a disk's contacts from neighbours fitted well, and which."""
        start = np.full(m.contacts.size, np.nan)
        ratio = np.zeros(m.contacts.size)
        for k, c in enumerate(m.contacts):
            other = candidates.j[c] if candidates.i[c] == m.disk else candidates.i[c]
            f = fits.get(int(other))
            if f is not None and f.rms <= good and int(other) in whole:
                at = int(np.flatnonzero(by_disk[int(other)].contacts == c)[0])
                start[k], ratio[k] = f.x[2 * at], f.x[2 * at + 1]
        return start, ratio, np.isfinite(start)

    try:
        # sparse fringes first (the observed G^2), each disk starting from what its
        # neighbours fitted already: the contacts they share are held in its first scans,
        # so heavily fringed disks inherit the fringe order of their easier neighbours
        # a disk cut by the image edge is fitted from fewer pixels: it lends no start
        whole = {m.disk for m in models
                 if m.pixels.size >= 0.9 * np.pi * max(r[m.disk] - rim, 0.0) ** 2}
        order = sorted(models, key=lambda m: float(np.nanmean(_g2(
            m.observed, _neighbours(m.pixels, image.shape[1])))) if m.pixels.size > 8 else 0.0)
        done_rms = []
        for m in order:
            pixels[m.disk] = m.pixels.size
            if m.contacts.size:
                counted = fringe_count(image, x[m.disk], y[m.disk], r[m.disk], m.angles,
                                       brightfield)
                good = _bad_rms(float(np.percentile(done_rms, 25))) if len(done_rms) >= 4 \
                    else RESTART_RMS
                start, ratio, hold = neighbours_known(m, good)
                if hold.any() and not hold.all():
                    rest = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield,
                                        tol, max_nfev, alias=alias, counted=counted)
                    start = np.where(hold, start, rest.x[0::2])
                    ratio = np.where(hold, ratio, rest.x[1::2])
                    f = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield,
                                     tol, max_nfev, start=np.maximum(start, 0.0), hold=hold,
                                     ratio=ratio, alias=alias)
                    nfev += rest.nfev + f.nfev
                    f = f if f.rms <= rest.rms else rest
                elif hold.all():
                    f = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield,
                                     tol, max_nfev, start=np.maximum(start, 0.0), hold=hold,
                                     ratio=ratio, alias=alias)
                    nfev += f.nfev
                else:
                    f = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield,
                                     tol, max_nfev, alias=alias, counted=counted)
                    nfev += f.nfev
                fits[m.disk] = f
                done_rms.append(f.rms)
            if progress is not None:
                progress.update(1)
        # a disk fitted much worse than the typical disk (the noise level) landed in a wrong
        # basin: fit it again from its neighbours' estimates of the contacts they share
        # the noise level: the residual of the better-fitted quarter of the disks (when many
        # disks are in wrong basins, the median is one of them)
        typical = float(np.percentile([f.rms for f in fits.values()], 25)) if fits else 0.0
        # (held during its first scans), in rounds while that helps
        for _round in range(RESTART_ROUNDS):
            bad = [m for m in models if m.disk in fits and fits[m.disk].rms > _bad_rms(typical)]
            better = 0
            for m in bad:
                start = fits[m.disk].x[0::2].copy()
                ratio = fits[m.disk].x[1::2].copy()
                hold = np.zeros(m.contacts.size, bool)
                for k, c in enumerate(m.contacts):
                    other = candidates.j[c] if candidates.i[c] == m.disk else candidates.i[c]
                    f = fits.get(int(other))
                    if f is not None and f.rms <= _bad_rms(typical):
                        om = by_disk[int(other)]
                        at = int(np.flatnonzero(om.contacts == c)[0])
                        start[k], ratio[k] = f.x[2 * at], f.x[2 * at + 1]
                        hold[k] = True
                again = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield, tol,
                                     max_nfev, start=start, hold=hold, ratio=ratio,
                                     alias=alias)
                nfev += again.nfev
                # still in a wrong basin: a few seeded random starts about the best so far
                # (each force x [1/2, 2], the neighbours' held), the best residual kept
                rng = np.random.default_rng(int(m.disk))
                for _try in range(RANDOM_STARTS if again.rms > _bad_rms(typical) else 0):
                    base = again if again.rms < fits[m.disk].rms else fits[m.disk]
                    trial = np.where(hold, start, base.x[0::2] * np.exp(
                        rng.uniform(-np.log(2), np.log(2), hold.size)))
                    t = fit_one_disk(m, r[m.disk], image.shape[1], friction, brightfield,
                                     tol, max_nfev, start=np.maximum(trial, 1e-3 * r[m.disk]),
                                     ratio=np.where(hold, ratio, base.x[1::2]), alias=alias)
                    nfev += t.nfev
                    if t.rms < again.rms:
                        again = t
                    if again.rms <= _bad_rms(typical):
                        break
                if again.rms < fits[m.disk].rms:
                    better += again.rms <= _bad_rms(typical)
                    fits[m.disk] = again
            if not better:
                break
    except KeyboardInterrupt:
        raise Interrupted from None
    for m in models:
        f = fits.get(m.disk)
        if f is None:
            rms[m.disk] = float(np.sqrt(np.mean((m.observed - (1.0 if brightfield else 0.0))
                                                ** 2))) if m.pixels.size else np.nan
            continue
        rms[m.disk] = f.rms
        side = (candidates.i[m.contacts] != m.disk).astype(int)
        sides[m.contacts, side, 0] = f.x[0::2]
        sides[m.contacts, side, 1] = f.x[0::2] * f.x[1::2]
        side_rms[m.contacts, side] = f.rms
        guess_side[m.contacts, side] = f.guess
    t2 = time.perf_counter()
    # a contact's per-disk estimate: the side of the disk fitted better (a disk in a wrong
    # basin would drag a mean of the two sides with it)
    pick = np.where(np.nan_to_num(side_rms[:, 1], nan=np.inf)
                    < np.nan_to_num(side_rms[:, 0], nan=np.inf), 1, 0)
    rows = np.arange(M)
    est = np.nan_to_num(sides[rows, pick])
    guess = np.nan_to_num(guess_side[rows, pick])
    qn, qt = est[:, 0].copy(), est[:, 1].copy()
    # where the two sides disagree, the value under which both disks' pixels fit better
    # together (a disk can fit a wrong value of one contact about as well as the right one,
    # when that contact's pixels alias or another contact compensates)
    sub_of = {m.disk: m.subset(fits[m.disk].keep) for m in models if m.disk in fits}
    both = np.all(np.isfinite(sides[:, :, 0]), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        differ = both & (np.abs(sides[:, 0, 0] - sides[:, 1, 0])
                         > 1e-3 * np.maximum(np.abs(sides[:, 0, 0]), np.abs(sides[:, 1, 0])))
    for c in np.flatnonzero(differ):
        disks = [int(candidates.i[c]), int(candidates.j[c])]
        costs = []
        for side in (0, 1):
            tot = 0.0
            for d in disks:
                sm = sub_of[d]
                kq, kt = qn[sm.contacts].copy(), qt[sm.contacts].copy()
                at = sm.contacts == c
                kq[at], kt[at] = sides[c, side, 0], sides[c, side, 1]
                res = sm.residual_and_jacobian(kq, _ratio(kq, kt), brightfield, jac=False)[0]
                tot += float(np.sum(res ** 2))
            costs.append(tot)
        best = int(np.argmin(costs))
        qn[c], qt[c] = sides[c, best, 0], sides[c, best, 1]
    # the global fit shares each contact between its disks; a disk whose per-disk fit stayed
    # in a wrong basin would pull its neighbours' forces towards its own misfit, so it is
    # left out (its contacts are fitted to their other disks)
    good = _bad_rms(typical)
    fitted_models = [m.subset(fits[m.disk].keep) for m in models
                     if m.disk in fits and fits[m.disk].rms <= good]
    if method == "global" and fitted_models:
        try:
            x0 = np.c_[qn, _ratio(qn, qt)]
            cols, xs, nf = _global_fit(fitted_models, x0, friction, brightfield, tol,
                                       GLOBAL_NFEV)
        except KeyboardInterrupt:
            raise Interrupted from None
        nfev += nf
        qn[cols], qt[cols] = xs[0::2], xs[0::2] * xs[1::2]
        for m in fitted_models:
            k = m.contacts
            res = m.residual_and_jacobian(qn[k], _ratio(qn[k], qt[k]), brightfield,
                                          jac=False)[0]
            rms[m.disk] = float(np.sqrt(np.mean(res ** 2)))
    t3 = time.perf_counter()
    return Inversion(candidates, qn, qt, qn * newton_per_q, qt * newton_per_q, sides, guess,
                     fit, rms, pixels, method,
                     {"models": t1 - t0, "per_disk": t2 - t1, "global": t3 - t2,
                      "total": t3 - t0,
                      # CPU time: on a shared host the wall time counts the waits for a core
                      "cpu": time.process_time() - c0}, nfev, models, bool(brightfield),
                     image.shape)
