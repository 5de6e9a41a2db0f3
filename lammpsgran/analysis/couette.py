"""Couette-cell profiles of an annulus run: the shear band, wheel slip and wheel torque.

Experiments this is comparable with: Veje, Howell & Behringer, PRE 59, 739 (1999) and
Howell, Behringer & Veje, PRL 82, 5241 (1999) (2D Couette of photoelastic disks: the
azimuthal velocity decays roughly exponentially from the wheel over a few grain diameters);
Losert et al., PRL 85, 1428 (2000); Vatsa, Daniels, Nott et al., JFM (2025) (a dilated layer at
the inner cylinder); Kamrin & Koval, PRL 108, 178301 (2012) (torque balance: ``mu(r) = mu_w
(R_i / r)^2`` in a 2D annulus).

:class:`CouetteProfiles` is :class:`~.fields.CoarseGrainedFields` in radial bins (kernel width
``w``, default half the mean diameter ``d``) with, per frame:

* **wheel torque** ``T = sum_c c x f`` [N m] over the contacts of the inner boundary (the
  wheel's disks; contact points ``c`` from the wheel disks' positions), ``f`` the force on
  the free disk: the torque the wheel applies to the grains, counter-clockwise positive (the
  sign of ``walls.inner_omega`` when the wheel drives).  ``outer_torque``: the same at the
  outer ring (``-T`` in steady state).  Torque balance makes ``2 pi r^2 tau(r)`` equal to
  ``T`` at every radius in steady state (``torque_profile``).
* **wall tractions** [N/m]: ``sum (-f . e_r) / (2 pi R_c)`` at the outer ring (the radial
  stress it carries, compression positive) and ``sum (f . e_r) / (2 pi R_c)`` at the wheel;
  ``R_c`` is the mean radius of the contact points.
* **wheel slip** ``1 - <v_theta / r> / Omega`` over the free disks of the first layer (centre
  within one largest diameter of the wheel's surface ``R_i``): 0 when the first layer turns
  with the wheel, 1 when it stands still.

Shear-band decay length: a weighted least-squares fit of ``ln(v_theta / (Omega R_i)) = ln A -
x / lambda_d`` with ``x = (r - R_i) / d`` and weights ``(v / err_v)^2`` (the block errors of
the mean profile), over the window ``x`` from ``FIT_X0 = 0.5`` (the first layer's centres) to
the last point before the profile drops below ``floor`` (default 1% of the wheel speed) or
reaches the outer layer.  ``decay_length_d`` is ``lambda_d`` (in mean diameters);
``decay_length_d_err`` the block error of the same fit made on each block's profile;
``fit_window_d`` the window.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .blocks import block_error
from .contacts import cross
from .errors import AnalysisInputError
from .fields import CUTOFF, CoarseGrainedFields
from .geometry import polar_basis

FIT_X0 = 0.5          # fit window start, in mean diameters from the wheel's surface
FLOOR = 0.01          # fit window end: v_theta / (Omega R_i) below this


def fit_exponential(x, y, err):
    """Weighted least squares of ``ln y = ln A - x / lam``; points with y <= 0 or no error
    are dropped.  Returns (lam, A, lam_err_from_the_fit, n_points)."""
    x, y, err = (np.asarray(a, dtype=float) for a in (x, y, err))
    ok = np.isfinite(x) & np.isfinite(y) & (y > 0) & np.isfinite(err) & (err > 0)
    if ok.sum() < 3:
        return math.nan, math.nan, math.nan, int(ok.sum())
    X, L = x[ok], np.log(y[ok])
    wgt = (y[ok] / err[ok]) ** 2
    A = np.column_stack([np.ones_like(X), X])
    Aw = A * wgt[:, None]
    cov = np.linalg.inv(A.T @ Aw)
    c0, c1 = cov @ (Aw.T @ L)
    if not c1 < 0:
        return math.nan, math.nan, math.nan, int(ok.sum())
    lam = -1.0 / c1
    return float(lam), float(math.exp(c0)), float(math.sqrt(cov[1, 1]) * lam * lam), \
        int(ok.sum())


class CouetteProfiles(CoarseGrainedFields):
    """Profiles of an annulus run against the distance from the wheel (module docstring).

    Parameters: ``width`` [m] (default d/2), ``floor`` (fit window end, fraction of the
    wheel speed), plus those of :class:`CoarseGrainedFields`.

    Results, over ``r`` (R,) [m] and ``distance_d = (r - R_i) / d``: ``v_norm`` =
    ``v_theta / (Omega R_i)``, ``spin_norm`` = ``omega / Omega``, ``dv_norm`` = ``delta v /
    (Omega R_i)``, ``torque_profile`` = ``2 pi r^2 tau`` [N m], and every field of
    :class:`CoarseGrainedFields`; scalars ``wheel_torque``, ``outer_torque`` [N m],
    ``outer_traction``, ``inner_traction`` [N/m], ``wheel_slip``, ``decay_length_d`` with
    ``<name>_err``; ``decay_amplitude``, ``fit_window_d`` (x_lo, x_hi), ``fit_points``;
    ``series["wheel_torque"]`` [N m] per analysed frame (``times``).
    """

    units = {**CoarseGrainedFields.units, "distance_d": "1", "v_norm": "1", "spin_norm": "1",
             "dv_norm": "1", "torque_profile": "N m", "wheel_torque": "N m",
             "outer_torque": "N m", "outer_traction": "N/m", "inner_traction": "N/m",
             "outer_contact_radius": "m", "inner_contact_radius": "m",
             "wheel_slip": "1", "decay_length_d": "1", "decay_amplitude": "1",
             "fit_window_d": "1", "fit_points": "1"}

    def __init__(self, run, width: float | None = None, *, floor: float = FLOOR, **kw):
        kw.setdefault("geometry", "polar")
        if kw["geometry"] != "polar":
            raise AnalysisInputError("geometry", kw["geometry"], "'polar' (Couette profiles "
                                     "are radial)")
        super().__init__(run, width, **kw)
        if not 0 < floor < 1:
            raise AnalysisInputError("floor", floor, "a fraction of the wheel speed in (0, 1)")
        self.floor = floor

    def _prepare(self) -> None:
        super()._prepare()
        dom = self.domain
        if not dom.is_annulus:
            raise AnalysisInputError("domain.shape", self.scene.domain.shape,
                                     "'annulus' (Couette profiles need a wheel and a ring)")
        self.r_mid = 0.5 * (dom.r_in + dom.r_out)
        self.wheel_speed = dom.omega * dom.r_in
        self._window = None

    def _single_frame(self, snap) -> dict:
        out = super()._single_frame(snap)
        geo, fr = snap.geometry, snap.frame
        wall = ~geo.free_pair
        rc, er, _ = polar_basis(geo.c[wall])
        f = geo.f[wall]
        inner = rc < self.r_mid          # the wheel, whatever its role (a still wheel is a wall)
        torque = cross(geo.c[wall], f)
        fr_r = np.einsum("ij,ij->i", f, er)
        T_in, T_out = float(torque[inner].sum()), float(torque[~inner].sum())
        x = fr.x[snap.free]
        r, er_d, et_d = polar_basis(x)
        vt = np.einsum("ij,ij->i", fr.v[snap.free], et_d)
        first = r < self.domain.r_in + self.domain.d_max
        self._record("wheel_torque", T_in)
        self._record("outer_torque", T_out)
        out["walls"] = np.array([
            T_in, T_out,
            float(-fr_r[~inner].sum()), float(rc[~inner].sum()), float((~inner).sum()),
            float(fr_r[inner].sum()), float(rc[inner].sum()), float(inner.sum()),
            float(np.sum(vt[first] / r[first])), float(first.sum())])
        return out

    def _derive_fields(self, mean: dict, w: float) -> dict:
        res = super()._derive_fields(mean, w)
        dom = self.domain
        T_in, T_out, Fo, Ro, no, Fi, Ri, ni, om, nf = mean["walls"]
        res["wheel_torque"], res["outer_torque"] = float(T_in), float(T_out)
        res["outer_traction"] = float(Fo / (2 * np.pi * Ro / no)) if no else math.nan
        res["inner_traction"] = float(Fi / (2 * np.pi * Ri / ni)) if ni else math.nan
        res["outer_contact_radius"] = float(Ro / no) if no else math.nan
        res["inner_contact_radius"] = float(Ri / ni) if ni else math.nan
        res["wheel_slip"] = float(1 - (om / nf) / dom.omega) if nf and dom.omega else math.nan
        r = self.r
        res["distance_d"] = (r - dom.r_in) / dom.d_mean
        ws = self.wheel_speed
        res["v_norm"] = res["v_theta"] / ws if ws else np.full_like(r, np.nan)
        res["spin_norm"] = res["spin"] / dom.omega if dom.omega else np.full_like(r, np.nan)
        res["dv_norm"] = res["fluctuation"] / ws if ws else np.full_like(r, np.nan)
        res["torque_profile"] = 2 * np.pi * r * r * res["shear_stress"]
        if self._window is not None:
            lam, amp, _, n = self._fit(res)
            res["decay_length_d"], res["decay_amplitude"] = lam, amp
        return res

    # -- the balance checks of the coarse-grained stress
    def checks(self) -> dict:
        """The coarse-grained stress against the walls' contact forces, each as ``{"field",
        "wall", "rel", "rel_err", "r"}`` (``rel = field / wall - 1`` with its block error;
        ``r`` [m] where the field is read: 3 kernel widths inside the mean radius of the
        wall's contact points, the nearest radius the wall's end of the material does not
        smooth):

        * ``torque``: ``2 pi r^2 tau(r)`` (contact + kinetic) against the wheel torque
          (steady state: torque balance);
        * ``outer_radial_stress``: ``sigma_rr`` (contact + kinetic) against the outer ring's
          traction ``t = sum(-f . e_r) / (2 pi R_c)``; not equal even in a perfect
          measurement: the static radial balance ``d(r sigma_rr)/dr = sigma_thetatheta``
          makes ``sigma_rr`` change between ``r`` and ``R_c`` by the curvature term
          ``~ (R_c - r) / r * (sigma_rr - sigma_thetatheta)``, a few per cent where the
          layering next to the wall makes the stress anisotropic;
        * ``outer_radial_balance``: that balance integrated across the wall, ``r
          sigma_rr(r) + int_r^inf sigma_thetatheta dr`` against ``R_c t`` (exact up to the
          disks' inertia and O(w^2/r^2));
        * ``inner_radial_stress``, ``inner_radial_balance``: the same at the wheel
          (``r sigma_rr(r) - int_0^r sigma_thetatheta dr`` against ``R_c t_in``).
        """
        self._require()
        w = self.width
        spec = {"torque": ("torque", "wheel_torque", "inner_contact_radius", +1),
                "outer_radial_stress": ("srr", "outer_traction", "outer_contact_radius", -1),
                "outer_radial_balance": ("balance", "outer_traction", "outer_contact_radius",
                                         -1),
                "inner_radial_stress": ("srr", "inner_traction", "inner_contact_radius", +1),
                "inner_radial_balance": ("balance", "inner_traction", "inner_contact_radius",
                                         +1)}
        blocks = [self._derive(b) for b in self._acc.block_means]
        h, r = self.grid.h, self.r
        out = {}
        for name, (kind, wall, rad, side) in spec.items():
            def pair(res):
                rc = res[rad]
                if not math.isfinite(rc):
                    return math.nan, math.nan, math.nan
                k = int(np.argmin(np.abs(r - (rc + side * CUTOFF * w))))
                if kind == "torque":
                    return float(res["torque_profile"][k]), float(res[wall]), float(r[k])
                srr, stt = res["stress"][0, 0], np.nan_to_num(res["stress"][1, 1])
                if kind == "srr":
                    return float(srr[k]), float(res[wall]), float(r[k])
                # trapezoid from node k to the grid's end (outer) or from its start (inner)
                part = stt[k:] if side < 0 else stt[:k + 1]
                integral = h * (part.sum() - 0.5 * part[0] - 0.5 * part[-1])
                lhs = r[k] * srr[k] + (integral if side < 0 else -integral)
                return float(lhs), float(rc * res[wall]), float(r[k])
            f, wv, rk = pair(self._results)
            rels = [p[0] / p[1] - 1 for p in map(pair, blocks) if p[1]]
            out[name] = {"field": f, "wall": wv, "rel": f / wv - 1 if wv else math.nan,
                         "rel_err": block_error(rels) if rels else math.nan, "r": rk}
        return out

    # -- the shear-band fit, once the mean profile has its errors
    def _fit(self, res, err=None):
        x = res["distance_d"]
        lo, hi = self._window
        sel = (x >= lo) & (x <= hi)
        e = self._fit_err if err is None else err
        return fit_exponential(x[sel], res["v_norm"][sel], e[sel])

    def _conclude(self) -> None:
        res = self._results
        x, v = res["distance_d"], res["v_norm"]
        err = self._results.get("v_norm_err")
        x_max = (self.domain.r_out - self.domain.r_in) / self.domain.d_mean - 0.5
        lam = amp = lam_err = math.nan
        window = (math.nan, math.nan)
        n = 0
        if self.wheel_speed and err is not None:
            k0 = int(np.searchsorted(x, FIT_X0))
            k = k0
            while k < x.size and x[k] <= x_max and np.isfinite(v[k]) and v[k] > self.floor:
                k += 1
            if k - k0 >= 3:
                window = (float(x[k0]), float(x[k - 1]))
                self._window = window
                # an error floor: a bin whose blocks happen to agree must not dominate
                self._fit_err = np.maximum(np.nan_to_num(err, nan=np.inf),
                                           0.02 * np.abs(np.nan_to_num(v)))
                lam, amp, fit_err, n = self._fit(res)
                blocks = [self._derive(b) for b in self._acc.block_means]
                lam_err = block_error([b["decay_length_d"] for b in blocks])
                if not math.isfinite(lam_err):
                    lam_err = fit_err
        self._set("decay_length_d", lam, lam_err)
        self._set("decay_amplitude", amp)
        self._set("fit_window_d", window)
        self._set("fit_points", n)

    # -- plots
    def plot(self, path_or_ax=None, quantity: str = "v_norm"):
        """``quantity`` against the distance from the wheel (d), with its error bars; for
        ``v_norm`` on a log axis with the exponential fit."""
        self._require()
        if quantity not in ("v_norm", "spin_norm", "dv_norm", "packing_fraction", "pressure",
                            "mu", "torque_profile", "temperature", "shear_stress",
                            "strain_rate", "inertial_number"):
            return super().plot(path_or_ax, quantity)
        fig, ax, path = axes_for(path_or_ax)
        x = self._results["distance_d"]
        xmax = (self.domain.r_out - self.domain.r_in) / self.domain.d_mean
        sel = (x >= 0) & (x <= xmax)
        y, e = self._results[quantity], self._results.get(f"{quantity}_err")
        ax.errorbar(x[sel][::2], y[sel][::2], yerr=None if e is None else e[sel][::2],
                    fmt=".", ms=3, lw=0.8, capsize=0)
        if quantity == "v_norm":
            ax.set_yscale("log")
            lam, amp = self._results["decay_length_d"], self._results["decay_amplitude"]
            if math.isfinite(lam):
                lo, hi = self._results["fit_window_d"]
                xx = np.linspace(lo, hi, 50)
                lam_err = self._results["decay_length_d_err"]
                ax.plot(xx, amp * np.exp(-xx / lam), "r-",
                        label=f"fit: lambda = {lam:.2f} +- {lam_err:.2f} d")
                ax.legend(fontsize=8)
            ax.set_ylim(bottom=max(1e-4, float(np.nanmin(np.where(y[sel] > 0, y[sel],
                                                                   np.nan))) * 0.5))
        ax.set_xlabel("distance from the wheel (r - R_i) / d")
        ax.set_ylabel(quantity.replace("_", " ") + f" [{self.units.get(quantity, '')}]")
        ax.grid(alpha=0.3)
        return finish_figure(fig, path)
