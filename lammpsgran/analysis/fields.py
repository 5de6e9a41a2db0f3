"""Coarse-grained continuum fields of a run: density, packing fraction, velocity, spin,
granular temperature, kinetic and contact stress, pressure, shear stress, mu, strain rate,
inertial number -- on a Cartesian grid (boxes) or in radial bins about the centre (annuli).

Definitions (Goldhirsch, Granular Matter 12, 239 (2010); Weinhart et al., Granular Matter 14,
289 (2012), the MercuryCG formulation), with a kernel ``W`` of width ``w``; sums over free
disks ``i`` and over contacts ``c`` touching a free disk; 2D, so densities are per area:

* density ``rho(x) = sum_i m_i W(x - x_i)`` [kg/m^2]; packing fraction ``phi(x) = sum_i pi
  R_i^2 W(x - x_i)``; momentum density ``p = sum_i m_i v_i W``; velocity ``V = p / rho``;
  spin ``omega = sum_i m_i omega_i W / rho`` [rad/s].
* kinetic stress ``sigma^k = sum_i m_i (v_i - V)(v_i - V) W = sum_i m_i v_i v_i W - p p /
  rho`` [N/m], with ``V`` the time-averaged local velocity (so velocity fluctuations in time
  count, as in the experiments' delta v); granular temperature ``T = tr(sigma^k) / (2 rho)``
  [m^2/s^2] (per degree of freedom) and ``delta v = sqrt(tr(sigma^k) / rho)`` [m/s].
* contact stress ``sigma^c_ab(x) = sum_c f_a b_b int_0^1 W(x - x_start - s b) ds`` [N/m] with
  ``f`` the force on the free disk and ``b`` its branch vector (:class:`.contacts.ContactGeometry`):
  ``x_i - x_j`` between free disks (the segment between centres), ``x_i - c`` for a wall
  contact, ``c`` the contact point: Weinhart's **boundary term** -- the wall is not part of
  the material, so its contacts integrate only over the free disk's half of the branch.
  The first index is the force's, the second the branch's; the tensor is not symmetric when
  tangential forces act.
* **Sign**: compression positive (``-1 x`` Weinhart's Cauchy stress), so the pressure of a
  jammed packing is positive: ``P = (sigma_xx + sigma_yy) / 2`` (2D: half the trace), total
  ``sigma = sigma^k + sigma^c``.  Units are N/m (force per length of the 2D layer); divide
  by ``particles.thickness`` for Pa.
* shear stress: boxes ``tau = sqrt(((s_xx - s_yy)/2)^2 + ((s_xy + s_yx)/2)^2)`` (the
  deviatoric invariant of the symmetric part); annuli the signed ``tau = sigma_theta r``
  (force azimuthal, branch radial: the torque carried across the circle of radius r is
  ``2 pi r^2 tau``); ``mu = tau / P``.
* strain rate: boxes ``gamma_dot = 2 sqrt(D'_xx^2 + D'_xy^2)`` of the deviatoric strain rate
  ``D' `` of ``V``; annuli ``shear_rate = r d(V_theta / r)/dr`` (signed) and ``strain_rate =
  |shear_rate|`` [1/s]; inertial number ``I = gamma_dot d sqrt(rho_s / P)`` with ``d`` the
  mean diameter and ``rho_s`` the disks' mass per area [kg/m^2] (GDR MiDi, EPJE 14, 341
  (2004), in 2D units).

Kernel and grids
----------------
Every quantity is deposited on the grid by cloud-in-cell (linear in r for annuli, bilinear on a
box's grid) and then convolved with a discrete Gaussian (``scipy.ndimage``, truncated at 3
standard deviations, taps normalised to sum 1) of standard deviation ``sqrt(w^2 - h^2/6)`` in
grid spacings: the cloud-in-cell tent adds the variance ``h^2/6``, so the total kernel has
variance ``w^2`` per axis. Both steps conserve every sum exactly, so ``integral(rho) = sum m_i``
and ``integral(sigma^c) = sum_c f (x) b`` to rounding (the grid is padded so no kernel leaves
it). Branches are sampled at ``n_q`` evenly spaced points, at most ``h / 4`` apart on a
Cartesian grid and ``h / 2`` in radial bins: the cloud-in-cell deposit of a sampled line
ripples at the grid spacing, by ``~(spacing / h)^2`` (measured on hand-made chains, whose
answer is exact: within 5e-4 of the exact line integral at ``h = w/4``,
``reference/analysis/checks.json``; integrals exact).  Annuli: the fields are azimuthal
averages -- each quantity is projected on the local ``(e_r, e_theta)`` at its own position
(branch samples at theirs), deposited in rings and divided by the ring area ``2 pi r h``; for
a 2D field this is ``W(r - r_i) / (2 pi r)`` with a 1D Gaussian ``W`` in r.

Because smoothing is linear, the analysis stores the deposits (time-averaged, in blocks) and
derives the fields at the end: :meth:`CoarseGrainedFields.at_width` re-derives them at
another width without reading the run again (the kernel-width plateau).
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .base import Analysis
from .contacts import cross
from .errors import AnalysisInputError
from .geometry import domain_info, polar_basis

CUTOFF = 3.0          # kernel truncation, in standard deviations
# branch samples per grid spacing, by grid dimension: the cloud-in-cell ripple of a sampled
# line falls as (spacing / h)^2; the radial grid's is 1D and needs fewer (module docstring)
SAMPLES_PER_H = {1: 2, 2: 4}
GEOMETRIES = ("auto", "cartesian", "polar")

# deposited quantities: per-disk ones, then per-contact-sample ones
DISK_Q = ("m", "a", "p0", "p1", "k00", "k11", "k01", "mw", "n")
CONTACT_Q = ("c00", "c01", "c10", "c11")
Q = DISK_Q + CONTACT_Q
IX = {k: n for n, k in enumerate(Q)}


class Grid:
    """Nodes of a 1D radial grid (``ndim = 1``) or a 2D Cartesian grid, spacing ``h`` [m]."""

    def __init__(self, lo, hi, h: float, ndim: int):
        self.h, self.ndim = float(h), ndim
        lo, hi = np.atleast_1d(lo).astype(float), np.atleast_1d(hi).astype(float)
        self.shape = tuple(int(math.ceil((b - a) / h)) + 1 for a, b in zip(lo, hi))[::-1]
        self.origin = lo
        self.axes = [lo[k] + h * np.arange(n) for k, n in enumerate(self.shape[::-1])]
        if ndim == 1:
            self.node_area = 2 * np.pi * np.maximum(self.axes[0], 0.0) * h
        else:
            self.node_area = np.full(self.shape, h * h)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def deposit(self, points: np.ndarray, values: np.ndarray, out: np.ndarray) -> None:
        """Cloud-in-cell: add values (S, q) at points (S,) radii or (S, 2) into out
        ``(q, *shape)``."""
        if values.shape[0] == 0:
            return
        flat = out.reshape(out.shape[0], -1)
        if self.ndim == 1:
            t = (points - self.origin[0]) / self.h
            k = np.floor(t).astype(np.int64)
            fr = t - k
            idx = np.concatenate([k, k + 1])
            wts = np.concatenate([1 - fr, fr])
        else:
            t = (points - self.origin) / self.h
            k = np.floor(t).astype(np.int64)
            fr = t - k
            nx = self.shape[1]
            idx, wts = [], []
            for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
                wx = fr[:, 0] if dx else 1 - fr[:, 0]
                wy = fr[:, 1] if dy else 1 - fr[:, 1]
                idx.append((k[:, 1] + dy) * nx + k[:, 0] + dx)
                wts.append(wx * wy)
            idx, wts = np.concatenate(idx), np.concatenate(wts)
        if idx.min() < 0 or idx.max() >= self.size:
            raise AnalysisInputError("coarse-graining grid", "a disk or contact outside it",
                                     "positions inside the domain (disks escaped?)")
        reps = wts.size // values.shape[0]
        for q in range(values.shape[1]):
            col = values[:, q]
            if not np.any(col):
                continue
            flat[q] += np.bincount(idx, weights=wts * np.tile(col, reps),
                                   minlength=self.size)

    def smooth(self, arr: np.ndarray, width: float) -> np.ndarray:
        """Gaussian smoothing of ``(q, *shape)`` to a total kernel variance ``width^2``."""
        from scipy import ndimage
        s = math.sqrt(max(width * width - self.h * self.h / 6.0, 0.0)) / self.h
        if s == 0:
            return arr.copy()
        if self.ndim == 1:
            return ndimage.gaussian_filter1d(arr, s, axis=-1, mode="constant",
                                             truncate=CUTOFF)
        return ndimage.gaussian_filter(arr, (0, s, s), mode="constant", truncate=CUTOFF)

    def integrate(self, density: np.ndarray) -> np.ndarray:
        """Sum of ``density * node area`` over the nodes (NaN counted as 0)."""
        return np.nansum(density * self.node_area, axis=tuple(range(-self.ndim, 0)))


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]


def _units(polar: bool) -> dict:
    u = {"density": "kg/m^2", "packing_fraction": "1", "velocity": "m/s", "spin": "rad/s",
         "temperature": "m^2/s^2", "fluctuation": "m/s", "kinetic_stress": "N/m",
         "contact_stress": "N/m", "stress": "N/m", "pressure": "N/m",
         "pressure_kinetic": "N/m", "pressure_contact": "N/m", "shear_stress": "N/m",
         "mu": "1", "strain_rate": "1/s", "inertial_number": "1", "contact_moment": "N m",
         "mean_packing_fraction": "1", "mean_pressure": "N/m", "mean_pressure_kinetic": "N/m",
         "mean_pressure_contact": "N/m"}
    return u


class CoarseGrainedFields(Analysis):
    """Coarse-grained fields of the free disks (module docstring), time-averaged with block
    errors.

    Parameters: ``width`` [m] (default: half the mean free-disk diameter for annuli, the
    mean diameter for boxes), ``geometry`` "auto" (polar for annuli, else Cartesian) |
    "cartesian" | "polar", ``spacing`` [m] (default ``w/4`` polar, ``w/2`` Cartesian),
    ``max_width`` [m] the largest width :meth:`at_width` may ask for (the grid is padded for
    it; default ``2 w``), ``blocks`` (see :mod:`.base`).

    Results (polar: arrays over ``r`` (R,) [m] with vector/tensor components ``(r, theta)``;
    Cartesian: arrays over ``(y, x)`` nodes ``(Y, X)`` with components ``(x, y)``):
    ``density`` [kg/m^2], ``packing_fraction``, ``velocity`` (2, ...) [m/s], ``spin``
    [rad/s], ``temperature`` [m^2/s^2], ``fluctuation`` (delta v) [m/s], ``kinetic_stress``,
    ``contact_stress``, ``stress`` (2, 2, ...) [N/m], ``pressure``, ``pressure_kinetic``,
    ``pressure_contact``, ``shear_stress`` [N/m], ``mu``, ``strain_rate`` [1/s],
    ``inertial_number``; polar also ``v_theta``, ``fluctuation_r``, ``fluctuation_theta``
    [m/s], ``shear_rate`` [1/s]; ``contact_moment`` (2, 2) [N m], the exact ``sum_c f (x) b``
    per frame (time-averaged), which ``integral("contact_stress")`` reproduces; domain
    means over the domain's area ``A`` (box ``W H``, annulus ``pi (R_out^2 - R_in^2)``):
    ``mean_packing_fraction`` (``sum pi R_i^2 / A``), ``mean_pressure`` =
    ``mean_pressure_contact`` (``tr(contact_moment) / (2 A)``, the virial) +
    ``mean_pressure_kinetic`` (``int tr(sigma^k) / 2 dA / A``) [N/m].
    Each with ``<name>_err``; ``x``, ``y`` or ``r`` the node coordinates.
    """

    needs_contacts = True
    units = {**_units(True), "v_theta": "m/s", "fluctuation_r": "m/s",
             "fluctuation_theta": "m/s", "shear_rate": "1/s", "r": "m", "x": "m", "y": "m"}

    def __init__(self, run, width: float | None = None, *, geometry: str = "auto",
                 spacing: float | None = None, max_width: float | None = None,
                 blocks: int = 8, verbose: bool = False):
        super().__init__(run, blocks=blocks, verbose=verbose)
        if geometry not in GEOMETRIES:
            raise AnalysisInputError("geometry", geometry, "one of " + ", ".join(GEOMETRIES))
        for name, v in (("width", width), ("spacing", spacing), ("max_width", max_width)):
            if v is not None and not (isinstance(v, (int, float)) and v > 0
                                      and math.isfinite(v)):
                raise AnalysisInputError(name, v, "a length > 0 [m], or None for the default")
        self.width_param, self.geometry_param = width, geometry
        self.spacing_param, self.max_width_param = spacing, max_width

    # ------------------------------------------------------------------ set-up
    def _prepare(self) -> None:
        first = next(self._run.frames(), None)
        if first is None:
            raise AnalysisInputError("traj.dump", str(self._run.path), "at least one frame")
        from .contacts import Snapshot
        snap0 = Snapshot(first, None, 0, 0.0, self._run.roles())
        self.domain = dom = domain_info(self._run, first, snap0.free)
        polar = self.geometry_param == "polar" or (self.geometry_param == "auto"
                                                  and dom.is_annulus)
        if polar and not dom.is_annulus and self.geometry_param == "polar":
            pass       # allowed: radial fields about the origin of any run
        self.polar = polar
        w = self.width_param or (0.5 * dom.d_mean if polar else dom.d_mean)
        if not math.isfinite(w):
            raise AnalysisInputError("width", w, "a length > 0 [m] (the run has no free disk "
                                     "to take a default from)")
        self.width = float(w)
        h = self.spacing_param or (w / 4 if polar else w / 2)
        if h > w * math.sqrt(6):
            raise AnalysisInputError("spacing", h, f"at most sqrt(6) x width = "
                                     f"{w * math.sqrt(6):.4g} m")
        self.max_width = float(self.max_width_param or 2 * w)
        pad = CUTOFF * 1.2 * max(self.max_width, w) + 2 * dom.d_max + 3 * h
        xs = first.x
        if polar:
            rr = np.hypot(xs[:, 0], xs[:, 1])
            lo = max(0.0, float(rr.min()) - pad)
            self.grid = Grid(lo, float(rr.max()) + pad, h, 1)
            self.r = self.grid.axes[0]
        else:
            self.grid = Grid(xs.min(0) - pad, xs.max(0) + pad, h, 2)
            self.x, self.y = self.grid.axes
        self._res_coords = {"r": self.r} if polar else {"x": self.x, "y": self.y}

    # ------------------------------------------------------------------ one frame
    def _single_frame(self, snap) -> dict:
        fr = snap.frame
        free = snap.free
        x, v, m = fr.x[free], fr.v[free], fr.mass[free]
        rad, w = fr.radius[free], fr.omega[free]
        g = np.zeros((len(Q),) + self.grid.shape)
        if self.polar:
            rr, er, et = polar_basis(x)
            v0 = np.einsum("ij,ij->i", v, er)
            v1 = np.einsum("ij,ij->i", v, et)
            where = rr
        else:
            v0, v1 = v[:, 0], v[:, 1]
            where = x
        disk = np.column_stack([m, np.pi * rad * rad, m * v0, m * v1, m * v0 * v0,
                                m * v1 * v1, m * v0 * v1, m * w, np.ones_like(m)])
        self.grid.deposit(where, disk, g[:len(DISK_Q)])
        geo = snap.geometry
        moment = np.zeros(4)
        if geo.i.size:
            f, b = geo.f, geo.b
            start = fr.x[geo.i] - b
            blen = np.hypot(b[:, 0], b[:, 1])
            per_h = SAMPLES_PER_H[1 if self.polar else 2]
            nq = max(2, int(math.ceil(per_h * float(blen.max()) / self.grid.h)) + 1)
            s = ((np.arange(nq) + 0.5) / nq)[None, :]
            if self.polar:
                # along x(s) = start + s b every projection on e_r = x / |x|, e_theta is
                # linear in s over |x(s)|: per-contact scalars, no per-sample vectors
                A, B = _dot(f, start)[:, None], _dot(f, b)[:, None]          # f . x(s)
                C, D = _dot(b, start)[:, None], _dot(b, b)[:, None]          # b . x(s)
                G, H = cross(start, f)[:, None], cross(b, f)[:, None]       # x(s) x f
                E = cross(start, b)[:, None]                                 # x(s) x b
                r2 = _dot(start, start)[:, None] + 2 * s * C + s * s * D
                fr_, ft_, br_ = A + s * B, G + s * H, C + s * D
                cont = np.stack([fr_ * br_, fr_ * E, ft_ * br_, ft_ * E], -1)
                cont = (cont / (nq * r2[..., None])).reshape(-1, 4)
                where = np.sqrt(r2).ravel()
            else:
                pts = (start[:, None, :] + s[..., None] * b[:, None, :]).reshape(-1, 2)
                per = np.column_stack([f[:, 0] * b[:, 0], f[:, 0] * b[:, 1], f[:, 1] * b[:, 0],
                                       f[:, 1] * b[:, 1]]) / nq
                cont = np.repeat(per, nq, axis=0)
                where = pts
            self.grid.deposit(where, cont, g[len(DISK_Q):])
            moment = np.einsum("ia,ib->ab", geo.f, geo.b).ravel()
        return {"g": g, "moment": moment}

    # ------------------------------------------------------------------ results
    def _derive(self, mean: dict, width: float | None = None) -> dict:
        with np.errstate(invalid="ignore", divide="ignore"):
            return self._derive_fields(mean, self.width if width is None else width)

    def _derive_fields(self, mean: dict, w: float) -> dict:
        sm = self.grid.smooth(mean["g"], w)
        area = self.grid.node_area
        q = {k: sm[IX[k]] for k in Q}
        mass = q["m"]
        rho = mass / area
        ok = rho > 1e-3 * self.domain.solid_density
        safe_m = np.where(ok, mass, np.nan)
        res = dict(self._res_coords)
        res["density"] = rho
        res["packing_fraction"] = q["a"] / area
        vel = np.stack([q["p0"], q["p1"]]) / safe_m
        res["velocity"] = vel
        res["spin"] = q["mw"] / safe_m
        K = np.empty((2, 2) + mass.shape)
        K[0, 0] = q["k00"] - q["p0"] ** 2 / safe_m
        K[1, 1] = q["k11"] - q["p1"] ** 2 / safe_m
        K[0, 1] = K[1, 0] = q["k01"] - q["p0"] * q["p1"] / safe_m
        K = np.where(ok, K, 0.0) / area
        C = np.stack([np.stack([q["c00"], q["c01"]]), np.stack([q["c10"], q["c11"]])]) / area
        S = K + C
        res["kinetic_stress"], res["contact_stress"], res["stress"] = K, C, S
        trK = K[0, 0] + K[1, 1]
        res["temperature"] = np.where(ok, trK / (2 * np.where(ok, rho, 1.0)), np.nan)
        res["fluctuation"] = np.sqrt(np.maximum(2 * res["temperature"], 0.0))
        res["pressure_kinetic"] = 0.5 * trK
        res["pressure_contact"] = 0.5 * (C[0, 0] + C[1, 1])
        P = res["pressure"] = 0.5 * (S[0, 0] + S[1, 1])
        d = self.domain.d_mean
        if self.polar:
            r = self.r
            res["v_theta"] = vel[1]
            res["fluctuation_r"] = np.sqrt(np.maximum(K[0, 0] / np.where(ok, rho, 1), 0)) \
                * np.where(ok, 1.0, np.nan)
            res["fluctuation_theta"] = np.sqrt(np.maximum(K[1, 1] / np.where(ok, rho, 1),
                                                          0)) * np.where(ok, 1.0, np.nan)
            tau = S[1, 0]                               # force theta, branch r
            with np.errstate(invalid="ignore", divide="ignore"):
                gd = r * np.gradient(vel[1] / np.where(r > 0, r, np.nan), r)
            res["shear_rate"] = gd
            gdot = np.abs(gd)
        else:
            tau = np.hypot(0.5 * (S[0, 0] - S[1, 1]), 0.5 * (S[0, 1] + S[1, 0]))
            h = self.grid.h
            uxy, uxx = np.gradient(vel[0], h, h)       # axis 0 is y
            uyy, uyx = np.gradient(vel[1], h, h)
            gdot = 2 * np.hypot(0.5 * (uxx - uyy), 0.5 * (uxy + uyx))
        res["shear_stress"] = tau
        with np.errstate(invalid="ignore", divide="ignore"):
            Pm = np.where(ok & (P > 0), P, np.nan)
            res["mu"] = tau / Pm
            res["strain_rate"] = gdot
            res["inertial_number"] = gdot * d * np.sqrt(self.domain.solid_density / Pm)
        res["contact_moment"] = M = mean["moment"].reshape(2, 2)
        # domain means: exact sums over the deposits / the domain's area (contact part from the
        # contact moment itself, kinetic part from the fluctuations about the local V)
        A = self.domain.area
        res["mean_packing_fraction"] = float(mean["g"][IX["a"]].sum() / A)
        res["mean_pressure_contact"] = float(0.5 * (M[0, 0] + M[1, 1]) / A)
        res["mean_pressure_kinetic"] = float(0.5 * np.sum(np.where(ok, trK, 0.0) * area) / A)
        res["mean_pressure"] = res["mean_pressure_contact"] + res["mean_pressure_kinetic"]
        return res

    def at_width(self, width: float) -> dict:
        """Every result (and ``<name>_err``) re-derived at kernel width ``width`` [m] from
        the same deposits (no second pass over the run)."""
        self._require()
        if not (width > 0 and width <= self.max_width * (1 + 1e-9)):
            raise AnalysisInputError("width", width, f"a length in (0, {self.max_width:.4g}] "
                                     "m (set max_width= when constructing)")
        res = self._derive(self._acc.mean, width)
        blocks = [self._derive(b, width) for b in self._acc.block_means]
        from .blocks import block_error
        for k in list(res):
            if k in ("r", "x", "y"):
                continue
            res[f"{k}_err"] = block_error([b[k] for b in blocks])
        return res

    def integral(self, name: str, width: float | None = None) -> np.ndarray:
        """``int field dA`` over the whole grid (e.g. ``integral("density")`` = the free
        disks' mass [kg]; ``integral("contact_stress")`` = sum_c f (x) b [N m], Cartesian
        components for a Cartesian grid)."""
        self._require()
        res = self._results if width is None else self._derive(self._acc.mean, width)
        return self.grid.integrate(np.nan_to_num(res[name]))

    # ------------------------------------------------------------------ plot
    def plot(self, path_or_ax=None, quantity: str = "pressure"):
        """Polar: the radial profile of ``quantity`` with its error band; Cartesian: a map."""
        self._require()
        def field(v):
            return np.shape(v) == self.grid.shape
        if quantity not in self._results or not field(self._results[quantity]):
            scal = [k for k, v in self._results.items()
                    if field(v) and k not in ("r", "x", "y") and not k.endswith("_err")]
            raise AnalysisInputError("quantity", quantity, "a scalar field: " +
                                     ", ".join(sorted(scal)))
        fig, ax, path = axes_for(path_or_ax)
        val, err = self._results[quantity], self._results.get(f"{quantity}_err")
        unit = self.units.get(quantity, "")
        label = f"{quantity.replace('_', ' ')} [{unit}]"
        if self.polar:
            sel = (self.r >= self.domain.r_in if math.isfinite(self.domain.r_in) else True)
            sel = sel & ((self.r <= self.domain.r_out) if math.isfinite(self.domain.r_out)
                         else True)
            x = self.r[sel]
            ax.plot(x, val[sel], "-", lw=1.2)
            if err is not None:
                ax.fill_between(x, (val - err)[sel], (val + err)[sel], alpha=0.3, lw=0)
            ax.set_xlabel("r [m]")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        else:
            im = ax.imshow(val, origin="lower", extent=(self.x[0], self.x[-1], self.y[0],
                                                        self.y[-1]), cmap="viridis")
            fig.colorbar(im, ax=ax, label=label)
            xlo, xhi, ylo, yhi = self.domain.bounds
            pad = 1.5 * self.domain.d_max
            ax.set_xlim(xlo - pad, xhi + pad)
            ax.set_ylim(ylo - pad, yhi + pad)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
        ax.set_title(f"w = {self.width * 1e3:.3g} mm; {self.blocks.describe()}", fontsize=8)
        return finish_figure(fig, path)
