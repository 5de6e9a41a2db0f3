"""The forward model of a photoelastic disk, linear in its contact forces, and its Jacobian.

A disk of radius ``R`` loaded at rim angles ``alpha_k`` by point forces with normal part
``f_n`` (pushing in) and tangential part ``f_t`` (along +theta) has, in plane stress, the
field of :mod:`lammpsgran.elastic.disk`: the Flamant fields of the loads, the Michell series
that cancels their rim traction, and the d'Alembert body force that balances whatever net
force and torque the loads leave (``balance="inertial"``; zero for a balanced disk).  Every
part is linear in ``(f_n, f_t)``, so the complex deviator ::

    D = T_yy - T_xx + 2 i T_xy,        |D| = sigma_1 - sigma_2,

is ``D = sum_k f_n,k N_k + f_t,k T_k`` with unit fields ``N_k``, ``T_k`` that depend on the
geometry alone.  A unit load at angle ``alpha`` on a disk of radius ``R`` is the reference
load (at angle 0 on the unit disk) rotated and scaled: ``D(z) = e^{-2 i alpha}
D_ref(z e^{-i alpha} / R) / R`` (``T_xx - T_yy + 2 i T_xy`` turns as ``e^{2 i alpha}``, and
``D`` is minus its conjugate).

Units.  Lengths in pixels; a force ``F`` [N] enters as ``q = F P / f_sigma`` (``P`` pixels per
metre, ``f_sigma`` the material fringe value [N/m]), so the polariscope phase is ``pi q |D|``
with ``D`` per pixel, and the dark-field intensity ``sin^2(pi |D|)`` (bright field ``cos^2``):
``I = sin^2(pi t (sigma_1 - sigma_2) / f_sigma)`` with the thickness ``t`` cancelling (stress
= force / (t length)).  This is PeGS's and pepe-granular's convention for ``f_sigma``.

Unknowns per contact: ``q_n >= 0`` and ``u = f_t / f_n`` in ``[-mu, mu]``, so the Coulomb
cone is a box bound (what ``scipy.optimize.least_squares`` takes) and a contact set to zero
carries no tangential force either.  The Jacobian is analytic: ``dI/dq_n = s pi Re(conj(D)
(N + u T)) / |D|``, ``dI/du = s pi q_n Re(conj(D) T) / |D|`` with ``s = +-sin(2 pi |D|)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def reference_fields():
    """The series coefficients of the two reference loads (unit normal and unit tangential
    force at angle 0 on the unit disk, inertially balanced), from the package's own solver:
    ``{"n": (alpha, beta, F, b, beta_rot), "t": (...)}`` with ``alpha``, ``beta`` the
    Kolosov-Muskhelishvili series (complex arrays), ``F`` the load as a complex force, ``b``
    the body force and ``beta_rot`` the body torque density."""
    from lammpsgran.elastic.disk import Load, solve_disk
    out = {}
    for key, load in (("n", Load(0.0, 1.0)), ("t", Load(0.0, 0.0, None, 1.0))):
        s = solve_disk(1.0, [load], balance="inertial")
        out[key] = (s._alpha.copy(), s._beta.copy(), complex(s._Fk[0]), s.body_force,
                    s.body_torque_density)
    return out


def reference_deviator(zeta: np.ndarray, key: str) -> np.ndarray:
    """``D = T_yy - T_xx + 2 i T_xy`` of reference load ``key`` ("n" or "t") at points
    ``zeta`` (complex array, unit disk frame, load at ``zeta = 1``) [per unit force]."""
    alpha, beta, F, b, beta_rot = reference_fields()[key]
    z = np.asarray(zeta, dtype=complex)
    n = np.arange(alpha.size)
    # series: D = 2 (conj(z) phi'' + psi'), phi = sum alpha_n z^n, psi = sum beta_n z^n
    ddphi = np.zeros(z.shape, complex)
    for k in range(alpha.size - 1, 1, -1):
        ddphi = ddphi * z + n[k] * (n[k] - 1) * alpha[k]
    dpsi = np.zeros(z.shape, complex)
    for k in range(beta.size - 1, 0, -1):
        dpsi = dpsi * z + k * beta[k]
    D = 2 * (np.conj(z) * ddphi + dpsi)
    # Flamant: T = -(2/pi) (F.w) w (x) w / |w|^4 gives D = (2/pi) (F.w) / w^2, w = z - 1
    w = z - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        D = D + (2.0 / np.pi) * (F.real * w.real + F.imag * w.imag) / (w * w)
    # body force: T_xx = -b_x x, T_yy = -b_y y, T_xy = beta (x^2 - y^2) / 2
    x, y = z.real, z.imag
    return D + b.real * x - b.imag * y + 1j * beta_rot * (x * x - y * y)


def unit_fields(dx: np.ndarray, dy: np.ndarray, radius: float, angles: np.ndarray) -> np.ndarray:
    """The unit fields of loads at rim ``angles`` (K,) [rad] of a disk of ``radius`` [px] at
    pixel offsets ``(dx, dy)`` (P,) [px] from its centre: (P, 2K) complex, columns ``N_0, T_0,
    N_1, T_1, ...`` [1/px per unit q]."""
    z = np.asarray(dx, float) + 1j * np.asarray(dy, float)
    out = np.empty((z.size, 2 * len(angles)), complex)
    for k, a in enumerate(np.asarray(angles, float)):
        rot = np.exp(-1j * a)
        zeta = z * rot / radius
        out[:, 2 * k] = rot * rot * reference_deviator(zeta, "n") / radius
        out[:, 2 * k + 1] = rot * rot * reference_deviator(zeta, "t") / radius
    return out


def intensity_of(D: np.ndarray, brightfield: bool) -> np.ndarray:
    """Polariscope intensity of deviators ``D`` (already scaled by q): ``sin^2(pi |D|)`` or
    ``cos^2``."""
    s = np.sin(np.pi * np.abs(D)) ** 2
    return 1.0 - s if brightfield else s


@dataclass
class DiskModel:
    """One disk's pixels and unit fields.

    disk: its row in the disk table; pixels (P,) flat indices into the image; dx, dy (P,)
    [px] offsets from the centre; observed (P,) intensities; contacts (K,) indices into the
    candidate list, angles (K,) [rad] where they touch this disk; U (P, 2K) complex unit
    fields (:func:`unit_fields`).
    """

    disk: int
    pixels: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    observed: np.ndarray
    contacts: np.ndarray
    angles: np.ndarray
    U: np.ndarray

    def subset(self, keep: np.ndarray) -> "DiskModel":
        """The same disk restricted to pixels ``keep`` (P,) bool."""
        return DiskModel(self.disk, self.pixels[keep], self.dx[keep], self.dy[keep],
                         self.observed[keep], self.contacts, self.angles, self.U[keep])

    def fringe_density(self, qn: np.ndarray, radius: float) -> np.ndarray:
        """Fringes per pixel (P,) that the contacts' Flamant near fields put at each pixel,
        ``sum_k 2 q_k / (pi rho_k^2)`` (``rho_k`` [px] the distance to contact k): the
        gradient of the fringe order ``q |D|`` with ``|D| ~ 2 / (pi rho)``.  Where it exceeds
        ~1/2 the pixels alias the fringes."""
        z = self.dx + 1j * self.dy
        out = np.zeros(z.size)
        for q, a in zip(qn, self.angles):
            rho2 = np.abs(z - radius * np.exp(1j * a)) ** 2
            out += 2.0 * q / (np.pi * np.maximum(rho2, 1e-12))
        return out

    def deviator(self, qn: np.ndarray, u: np.ndarray) -> np.ndarray:
        """D (P,) complex for this disk's contacts' ``q_n`` (K,) and ``u`` (K,)."""
        c = np.empty(2 * qn.size)
        c[0::2], c[1::2] = qn, qn * u
        return self.U @ c

    def intensity(self, qn, u, brightfield: bool) -> np.ndarray:
        """Model intensity (P,)."""
        return intensity_of(self.deviator(qn, u), brightfield)

    def residual_and_jacobian(self, qn, u, brightfield: bool, jac: bool = True):
        """(residual (P,) = model - observed, Jacobian (P, 2K) with columns ``d/dq_n,
        d/du`` per contact, or None)."""
        D = self.deviator(qn, u)
        a = np.abs(D)
        ph = np.pi * a
        s = np.sin(ph)
        model = s * s
        if brightfield:
            model = 1.0 - model
        r = model - self.observed
        if not jac:
            return r, None
        # dI/dD-direction: +-sin(2 phase) pi conj(D)/|D|; where |D| = 0 the intensity is
        # stationary (sin(0) = 0), so the direction does not matter: take 0
        g = np.sin(2 * ph) * np.pi
        if brightfield:
            g = -g
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(a > 0, g / a, 0.0) * np.conj(D)
        Un, Ut = self.U[:, 0::2], self.U[:, 1::2]
        dn = (w[:, None] * (Un + Ut * u[None, :])).real
        du = (w[:, None] * Ut).real * qn[None, :]
        J = np.empty((D.size, 2 * qn.size))
        J[:, 0::2], J[:, 1::2] = dn, du
        return r, J


def disk_pixels(cx: float, cy: float, radius: float, shape: tuple, rim: float):
    """Pixels of an image of ``shape`` (H, W) (pixel (j, i) centred at ``(i, j)`` [px], y up)
    whose centres lie within ``radius - rim`` of ``(cx, cy)``: (flat indices, dx, dy)."""
    H, W = shape
    r = radius - rim
    if r <= 0:
        e = np.zeros(0)
        return e.astype(np.intp), e, e
    i0, i1 = max(0, int(math.floor(cx - r))), min(W - 1, int(math.ceil(cx + r)))
    j0, j1 = max(0, int(math.floor(cy - r))), min(H - 1, int(math.ceil(cy + r)))
    if i1 < i0 or j1 < j0:
        e = np.zeros(0)
        return e.astype(np.intp), e, e
    ii, jj = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1))
    dx, dy = ii.ravel() - cx, jj.ravel() - cy
    keep = dx * dx + dy * dy < r * r
    return (jj.ravel() * W + ii.ravel())[keep], dx[keep], dy[keep]
