"""One elastic disk in plane stress: Airy / Michell series, Flamant point loads, body force.

The problem (seed report section 3, eq. 28-39): a disk of radius ``R`` centred at the origin,
static, plane stress, loaded on its rim.  Stresses ``T_ij`` are force per unit thickness per
length, i.e. true stresses [Pa] when loads are given per unit thickness [N/m]; tension is
positive.  Angles are polar angles in radians, counter-clockwise from +x.

Solution method
---------------
A plane-stress field without body force derives from an Airy function, biharmonic (eq. 35).
In the disk the regular biharmonic functions are the Michell series of eq. 36; written with
Kolosov-Muskhelishvili potentials (Muskhelishvili 1953, sec. 32-41; Barber, *Elasticity*,
ch. 8 and 19) the same series is::

    Airy = Re[ conj(z) phi(z) + chi(z) ],   psi(z) = chi'(z),
    phi(z) = sum_n alpha_n (z/R)^n,          psi(z) = sum_n beta_n (z/R)^n

    T_xx + T_yy            = 4 Re phi'(z)
    T_yy - T_xx + 2i T_xy  = 2 [ conj(z) phi''(z) + psi'(z) ]
    2 mu (u_x + i u_y)     = kappa phi(z) - z conj(phi'(z)) - conj(psi(z))
    mu = E / (2 (1 + nu)),  kappa = (3 - nu) / (1 + nu)          (plane stress)

Term by term, ``alpha_{n+1}`` carries the ``r^{n+2} cos/sin n theta`` terms of eq. 36 (``g_n``,
``c_n``; ``c_0``, ``h_1``, ``d_1`` for n = 0, 1) and ``beta_{n-1}`` the ``r^n cos/sin n theta``
terms (``e_n``, ``a_n``); :meth:`DiskSolution.airy_coefficients` returns them in the report's
names.  On ``r = R`` the rim traction ``g(theta) = T_rr - i T_rtheta = sum_k G_k e^{ik theta}``
(Fourier coefficients by FFT of the sampled boundary data) fixes the series mode by mode::

    alpha_{m+1} = R conj(G_{-m}) / (m + 1)                     m >= 1
    beta_{m-1}  = -(m + 1) alpha_{m+1} - R G_m / (m - 1)       m >= 2
    Re alpha_1  = R G_0 / 2
    G_1 = conj(F) / (2 pi R) = 0,   Im G_0 = -M / (2 pi R^2) = 0

the last line being the statement that the net force ``F`` and torque ``M`` of the tractions
vanish.  A displacement problem (``u_r``, ``u_theta`` on the rim; ``2 mu u = sum_k U_k e^{ik
theta}``) is solved the same way: ``alpha_k = U_k / kappa`` (k >= 2), ``kappa alpha_1 -
conj(alpha_1) = U_1``, ``beta_m = -(m + 2) alpha_{m+2} - conj(U_{-m})``.

Point loads (``Load(width=None)``) are not expanded in the series, whose partial sums do not
converge near the load: each is the Flamant field (Johnson, *Contact Mechanics*, eq. 2.15),
``T = -(2 / pi) (F . e) / rho  e (x) e`` radially from the load point, with potentials
``phi = -F/(2 pi) log(z - z_k)``, ``psi = conj(F)/(2 pi) log(z - z_k) + conj(z_k) F / (2 pi (z -
z_k))``.  On the rest of the rim it leaves the smooth traction ``T_rr + i T_rtheta = [e^{i
alpha_k} conj(F) - e^{-i theta} F] / (2 pi R)``, a trigonometric polynomial of degree 1 that the
series cancels exactly with two modes.  For two opposite loads this is the point-load
closed form (Hertz 1883, Frocht 1948: Flamant + uniform tension ``2P / (pi D)``); for any
balanced set it is the representation used in photoelastic force inversion (Majmudar &
Behringer, Nature 435, 1079 (2005)).

Unbalanced loads (``balance="inertial"``): a disk in a dynamic packing is not in equilibrium;
its rim forces give it an acceleration ``a = F / m`` and an angular acceleration ``M / I``.  In
the disk's accelerating frame the d'Alembert body force ``b = -rho (a + alpha_dot x r)`` (per
unit thickness: ``b = -F / (pi R^2) - 2 M / (pi R^4) z_hat x r``, independent of the density)
balances them exactly, and the static problem has a solution.  Particular solutions used::

    uniform b:     T_xx = -b_x x,  T_yy = -b_y y,  T_xy = 0
    rotational:    T_xy = beta (x^2 - y^2) / 2,  beta = 2 M / (pi R^4)

(both satisfy equilibrium and the plane-stress compatibility condition ``lap(T_xx + T_yy) = -(1
+ nu) div b`` with ``div b = 0``); the series corrects their rim tractions.  Centripetal terms
(angular velocity squared) are neglected: they are not set by the contact forces.

Where this differs from the seed report
---------------------------------------
* Eq. 29-32: Hooke's law is the *isotropic* one; eq. 30 should read ``T_ij = 2 mu eps_ij +
  lambda delta_ij eps_kk`` (not ``(mu + lambda)``); ``u_3 = 0`` (eq. 32) is plane strain, whereas
  thin disks are in plane stress (``T_i3 = 0``), which is what the Airy reduction uses.
* Eq. 40-43 are the *plane-strain* relations (``T_zz = nu (T_rr + T_thetatheta)`` follows from
  ``eps_zz = 0``), although the section says plane stress.  Plane stress has ``T_zz = 0`` and
  ``du_r/dr = (T_rr - nu T_thetatheta) / E``, ``(u_r + du_theta/dtheta) / r = (T_thetatheta -
  nu T_rr) / E``.  The report's Hooke matrix also lacks the factor ``1/E``.
* Eq. 43 (and the off-diagonal strain entry above it) uses ``r du_theta/dr``; the shear strain
  is ``(1/r) du_r/dtheta + r d(u_theta/r)/dr = (1/r) du_r/dtheta + du_theta/dr - u_theta/r``.
* Eq. 44-45 are therefore the plane-strain displacements (``kappa = 3 - 4 nu``), and eq. 45 has a
  sign slip: the ``g_n`` term must enter as ``(n r^{n-1} e_n - (4 nu - n - 4) r^{n+1} g_n) sin n
  theta`` (the report has ``+``), by symmetry with the ``c_n`` term.  The plane-stress
  displacements, from the potentials above, are (rigid motion omitted)::

    E u_r = 2(1-nu) c_0 r + (1-3nu) r^2 (h_1 cos + d_1 sin)
            + sum_n [ -(1+nu) n r^{n-1} (e_n cos n + a_n sin n)
                      + (2 - n - (n+2) nu) r^{n+1} (g_n cos n + c_n sin n) ]
    E u_t = (5+nu) r^2 (h_1 sin - d_1 cos)
            + sum_n [ (1+nu) n r^{n-1} (e_n sin n - a_n cos n)
                      + (n + 4 + n nu) r^{n+1} (g_n sin n - c_n cos n) ]

* Eq. 47: with tension positive, a load pushing into the disk is ``T_rr = -F``, not ``+F``; and
  ``F`` of eq. 46 is a traction [N/m^2], not a force: a load of total force ``P`` and angular
  standard deviation ``s`` is ``P / (sqrt(2 pi) s R) exp(-(theta - alpha)^2 / (2 s^2))``, i.e.
  eq. 46 with ``w = 1 / (2 s^2)``, ``A = P / (sqrt(2 pi) s R)``.
* Eq. 49-50: the second condition should be on the tangential displacement ``u_theta``
  (``u_{r theta}`` is not a displacement), and the data are lengths, not the force profile of
  eq. 46.  Rigid-body parts of prescribed displacements (the ``n = 1`` modes and the mean of
  ``u_theta``) carry no stress.
* A single load at ``(1, pi/2)`` (the seed's figure 5) has no static solution: the net force must
  vanish (``G_1 = 0`` above).  ``solve_disk`` refuses it (``balance="strict"``) or balances it by
  inertia (``balance="inertial"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lammpsgran.elastic.errors import ElasticInputError, in_range, one_of, positive, positive_int, real

BALANCES = ("strict", "inertial")
MAX_WIDTH = 1.0          # rad; wider Gaussians stop being "a load at an angle"
POINT_MODES = 8          # point loads only: the series carries a degree-3 trig polynomial
FUNCTION_MODES = 256     # boundary data given as functions or samples
MAX_MODES = 16384
GAUSS_DECAY = 7.0        # modes = GAUSS_DECAY / width: last coefficient ~ exp(-24.5)
BALANCE_RTOL = 1e-9


# ----------------------------------------------------------------------------- loads
@dataclass(frozen=True)
class Load:
    """A load on the rim of a disk.

    angle : float [rad]
        Polar angle of the load's centre, counter-clockwise from +x.
    force : float [N/m]
        Total normal force per unit thickness, positive pushing into the disk.
    width : float or None [rad]
        Standard deviation of the Gaussian profile in polar angle (seed eq. 46 with ``w = 1 /
        (2 width^2)``); ``None`` is a point load (the narrow limit, solved in closed form).
        Allowed (0, 1].
    tangential : float [N/m]
        Total tangential force per unit thickness, positive along +theta (counter-clockwise).
    """

    angle: float
    force: float
    width: float | None = None
    tangential: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "angle", real("Load.angle", self.angle))
        object.__setattr__(self, "force", real("Load.force", self.force))
        object.__setattr__(self, "tangential", real("Load.tangential", self.tangential))
        if self.width is not None:
            object.__setattr__(self, "width", in_range("Load.width", self.width, 0.0, MAX_WIDTH,
                                                       lo_open=True, unit="rad (or None)"))

    @property
    def vector(self) -> complex:
        """Force on the disk as a complex number ``F_x + i F_y`` [N/m] (for a point load)."""
        return complex((-self.force + 1j * self.tangential) * np.exp(1j * self.angle))

    def profile(self, theta, radius: float) -> np.ndarray:
        """Gaussian profile g(theta) [1/m], 2 pi-periodic, with ``int g R dtheta = 1``."""
        theta = np.asarray(theta, dtype=float)
        s = self.width
        d = np.angle(np.exp(1j * (theta - self.angle)))          # wrapped to (-pi, pi]
        g = np.zeros_like(d)
        for k in (-2, -1, 0, 1, 2):                               # periodic images
            g += np.exp(-0.5 * ((d + 2 * np.pi * k) / s) ** 2)
        return g / (math.sqrt(2 * np.pi) * s * radius)


def _as_loads(loads) -> list[Load]:
    if isinstance(loads, Load):
        return [loads]
    try:
        out = list(loads)
    except TypeError:
        raise ElasticInputError("loads", loads, "a Load or a sequence of Load") from None
    for i, ld in enumerate(out):
        if not isinstance(ld, Load):
            raise ElasticInputError(f"loads[{i}]", ld, "a Load(angle, force, width, tangential)")
    return out


def _next_pow2(n: int) -> int:
    return 1 << max(0, int(math.ceil(math.log2(max(n, 1)))))


# ----------------------------------------------------------------------------- kernels
def _horner(coef: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """sum_n coef[n] zeta^n, vectorised over zeta."""
    acc = np.zeros_like(zeta, dtype=complex)
    for c in coef[::-1]:
        acc = acc * zeta + c
    return acc


def _polyvals(coefs, zeta: np.ndarray) -> list:
    """Several polynomials ``sum_n c[n] zeta^n`` sharing the powers of ``zeta`` (1-D array).

    Powers by cumulative product, in chunks of points so memory stays ~64 MB; one matrix
    product evaluates all polynomials (much faster than Horner loops for many modes)."""
    deg = max(c.size for c in coefs)
    if deg <= 6:
        return [_horner(c, zeta) for c in coefs]
    Cm = np.zeros((deg, len(coefs)), dtype=complex)
    for k, c in enumerate(coefs):
        Cm[: c.size, k] = c
    out = np.empty((zeta.size, len(coefs)), dtype=complex)
    step = max(1, (1 << 22) // deg)
    for a in range(0, zeta.size, step):
        zc = zeta[a: a + step]
        V = np.empty((zc.size, deg), dtype=complex)
        V[:, 0] = 1.0
        if deg > 1:
            V[:, 1:] = zc[:, None]
            np.cumprod(V[:, 1:], axis=1, out=V[:, 1:])
        out[a: a + step] = V @ Cm
    return [out[:, k] for k in range(len(coefs))]


def _trim(coef: np.ndarray) -> np.ndarray:
    nz = np.nonzero(coef)[0]
    return coef[: nz[-1] + 1] if nz.size else coef[:1]


def flamant_stress(z: np.ndarray, zk: np.ndarray, Fk: np.ndarray):
    """Sum of Flamant fields of point forces ``Fk`` (complex [N/m]) at rim points ``zk`` [m].

    ``T = -(2/pi) (F . w) w (x) w / |w|^4`` with ``w = z - z_k`` (Flamant 1892; Johnson,
    *Contact Mechanics* eq. 2.15).  Returns ``(sxx, syy, sxy)`` [Pa], shaped like ``z``;
    infinite at a load point.
    """
    sxx = np.zeros(z.shape)
    syy = np.zeros(z.shape)
    sxy = np.zeros(z.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        for zc, F in zip(np.ravel(zk), np.ravel(Fk)):
            w = z - zc
            wx, wy = w.real, w.imag
            r2 = wx * wx + wy * wy
            f = -(2.0 / np.pi) * (F.real * wx + F.imag * wy) / (r2 * r2)
            sxx += f * wx * wx
            syy += f * wy * wy
            sxy += f * wx * wy
    return sxx, syy, sxy


def _flamant_rim_g(theta: np.ndarray, zk, Fk, R: float) -> np.ndarray:
    """``T_rr - i T_rtheta`` on the rim left by the Flamant fields (away from the loads)."""
    acc = np.zeros(theta.shape, dtype=complex)
    for zc, F in zip(zk, Fk):
        acc += np.exp(1j * np.angle(zc)) * np.conj(F) - np.exp(-1j * theta) * F
    return np.conj(acc / (2 * np.pi * R))


def _body_stress(x, y, b: complex, beta: float):
    return -b.real * x, -b.imag * y, 0.5 * beta * (x * x - y * y)


def _body_displacement(x, y, b: complex, beta: float, E: float, nu: float):
    bx, by = b.real, b.imag
    ux = (-0.5 * bx * x * x + nu * by * x * y - 0.5 * nu * bx * y * y
          - (1 + nu) * beta * y ** 3 / 3.0) / E
    uy = (-0.5 * by * y * y + nu * bx * x * y - 0.5 * nu * by * x * x
          + (1 + nu) * beta * x ** 3 / 3.0) / E
    return ux, uy


def _rim_g_from_cartesian(sxx, syy, sxy, theta) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    srr = sxx * c * c + syy * s * s + 2 * sxy * c * s
    srt = (syy - sxx) * c * s + sxy * (c * c - s * s)
    return srr - 1j * srt


def _series_from_traction(G: np.ndarray, R, M: int):
    """Michell coefficients (alpha (..., M+2), beta (..., M+1)) from rim Fourier coefficients
    G (..., Ng) of disks of radius R (scalar or (...,)): one disk, or many at once."""
    G = np.asarray(G)
    R = np.asarray(R, dtype=float)
    Rc = R[..., None]
    alpha = np.zeros(G.shape[:-1] + (M + 2,), dtype=complex)
    beta = np.zeros(G.shape[:-1] + (M + 1,), dtype=complex)
    m = np.arange(1, M + 1)
    alpha[..., m + 1] = Rc * np.conj(G[..., -m]) / (m + 1)
    alpha[..., 1] = R * G[..., 0].real / 2
    m = np.arange(2, M + 1)
    beta[..., m - 1] = -(m + 1) * alpha[..., m + 1] - Rc * G[..., m] / (m - 1)
    return alpha, beta


def _series_from_displacement(U: np.ndarray, kappa: float, M: int):
    """Michell coefficients from rim Fourier coefficients U of ``2 mu (u_x + i u_y)``."""
    alpha = np.zeros(M + 3, dtype=complex)
    beta = np.zeros(M + 1, dtype=complex)
    k = np.arange(2, M + 1)
    alpha[k] = U[k] / kappa
    alpha[1] = U[1].real / (kappa - 1) + 1j * U[1].imag / (kappa + 1)
    m = np.arange(1, M + 1)
    beta[m] = -(m + 2) * alpha[m + 2] - np.conj(U[-m])
    beta[0] = -np.conj(U[0]) - 2 * alpha[2]
    return alpha, beta


# ----------------------------------------------------------------------------- solution
class DiskSolution:
    """The stress and displacement field of one disk (returned by the ``solve_*`` functions).

    Attributes: ``radius`` [m], ``modes``, ``youngs_modulus`` [Pa] and ``poisson_ratio`` (None
    if not given; displacements need them), ``net_force`` (complex, [N/m]) and ``net_torque``
    [N] of the rim loads, ``body_force`` (complex, [N/m^3]) and ``body_torque_density``
    (``beta`` [N/m^4]) of the inertial balance (zero for ``balance="strict"``).
    """

    def __init__(self, radius, modes, E, nu, zk, Fk, alpha, beta, body=0j, beta_rot=0.0,
                 net_force=0j, net_torque=0.0, kind="traction"):
        self.radius, self.modes = float(radius), int(modes)
        self.youngs_modulus, self.poisson_ratio = E, nu
        self._zk = np.asarray(zk, dtype=complex).ravel()
        self._Fk = np.asarray(Fk, dtype=complex).ravel()
        self._alpha = np.zeros(2, dtype=complex)
        a = _trim(np.asarray(alpha, dtype=complex))
        if a.size > 2:
            self._alpha = a.copy()
        else:
            self._alpha[: a.size] = a
        self._beta = _trim(np.asarray(beta, dtype=complex)).copy()
        self.body_force, self.body_torque_density = complex(body), float(beta_rot)
        self.net_force, self.net_torque = complex(net_force), float(net_torque)
        self.kind = kind
        self._u_shift = 0j
        if kind == "traction":
            # gauge: no rotation and no translation at the centre
            rot = np.sum(self._Fk / (2 * np.pi * self._zk)).imag if self._zk.size else 0.0
            self._alpha[1] = self._alpha[1].real - 1j * self.radius * rot
            if E is not None:
                ux, uy = self._raw_displacement(np.zeros(1), np.zeros(1))
                self._u_shift = complex(ux[0], uy[0])

    # -- regular part -----------------------------------------------------------------
    def _series_derivs(self, zeta):
        a, b, R = self._alpha, self._beta, self.radius
        n, nb = np.arange(a.size), np.arange(b.size)
        shape = zeta.shape
        p1, p2, q1 = _polyvals([(n * a)[1:], (n * (n - 1) * a)[2:], (nb * b)[1:]],
                               zeta.ravel())
        return p1.reshape(shape) / R, p2.reshape(shape) / R ** 2, q1.reshape(shape) / R

    def stress(self, x, y):
        """Cartesian stresses ``(sxx, syy, sxy)`` [Pa] at points ``(x, y)`` [m] (any equal
        shapes, disk frame, origin at the centre); tension positive.  Infinite at a point load."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        z = x + 1j * y
        dphi, ddphi, dpsi = self._series_derivs(z / self.radius)
        tr = 4 * dphi.real
        D = 2 * (np.conj(z) * ddphi + dpsi)
        sxx, syy, sxy = 0.5 * (tr - D.real), 0.5 * (tr + D.real), 0.5 * D.imag
        if self._zk.size:
            fx, fy, fxy = flamant_stress(z, self._zk, self._Fk)
            sxx, syy, sxy = sxx + fx, syy + fy, sxy + fxy
        if self.body_force or self.body_torque_density:
            bx, by, bxy = _body_stress(x, y, self.body_force, self.body_torque_density)
            sxx, syy, sxy = sxx + bx, syy + by, sxy + bxy
        return sxx, syy, sxy

    def stress_polar(self, x, y):
        """Polar stresses ``(T_rr, T_thetatheta, T_rtheta)`` [Pa] about the disk centre."""
        sxx, syy, sxy = self.stress(x, y)
        th = np.arctan2(y, x)
        c, s = np.cos(th), np.sin(th)
        srr = sxx * c * c + syy * s * s + 2 * sxy * c * s
        stt = sxx * s * s + syy * c * c - 2 * sxy * c * s
        srt = (syy - sxx) * c * s + sxy * (c * c - s * s)
        return srr, stt, srt

    def principal_difference(self, x, y):
        """``sigma_1 - sigma_2`` [Pa] (in-plane principal stress difference, >= 0)."""
        sxx, syy, sxy = self.stress(x, y)
        return np.hypot(sxx - syy, 2 * sxy)

    def _need_material(self):
        if self.youngs_modulus is None or self.poisson_ratio is None:
            raise ElasticInputError("youngs_modulus/poisson_ratio", None,
                                    "E > 0 [Pa] and nu in (-1, 0.5] given to the solver",
                                    "displacements depend on the material")

    def _raw_displacement(self, x, y):
        E, nu, R = self.youngs_modulus, self.poisson_ratio, self.radius
        mu, kappa = E / (2 * (1 + nu)), (3 - nu) / (1 + nu)
        z = x + 1j * y
        zeta = z / R
        a, b = self._alpha, self._beta
        n = np.arange(a.size)
        phi, dphi_R, psi = (v.reshape(zeta.shape) for v in           # dphi_R = R phi'
                            _polyvals([a, (n * a)[1:], b], zeta.ravel()))
        u2mu = kappa * phi - zeta * np.conj(dphi_R) - np.conj(psi)
        with np.errstate(divide="ignore", invalid="ignore"):
            for zc, F in zip(self._zk, self._Fk):
                w = z - zc
                L = np.log(-w * np.exp(-1j * np.angle(zc)))   # branch cut outside the disk
                u2mu += (-F / (2 * np.pi) * (kappa * L + np.conj(L))
                         + np.conj(F) * w / (2 * np.pi * np.conj(w)))
        u = u2mu / (2 * mu)
        ux, uy = u.real, u.imag
        if self.body_force or self.body_torque_density:
            bx, by = _body_displacement(x, y, self.body_force, self.body_torque_density, E, nu)
            ux, uy = ux + bx, uy + by
        return ux, uy

    def displacement(self, x, y):
        """Displacements ``(ux, uy)`` [m] at points ``(x, y)`` [m].

        For traction problems the rigid-body motion is fixed by zero displacement and zero
        rotation at the centre; for displacement problems it is the one prescribed.  Needs
        ``youngs_modulus`` and ``poisson_ratio``.  Log-infinite at a point load.
        """
        self._need_material()
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ux, uy = self._raw_displacement(x, y)
        return ux - self._u_shift.real, uy - self._u_shift.imag

    def boundary_traction(self, theta):
        """Rim tractions ``(T_rr, T_rtheta)`` [Pa] at polar angles ``theta`` [rad], from the
        field (a check of the solution; infinite at point loads)."""
        theta = np.asarray(theta, dtype=float)
        R = self.radius
        srr, _, srt = self.stress_polar(R * np.cos(theta), R * np.sin(theta))
        return srr, srt

    def boundary_displacement(self, theta):
        """Rim displacements ``(u_r, u_theta)`` [m] at polar angles ``theta`` [rad]."""
        theta = np.asarray(theta, dtype=float)
        R = self.radius
        ux, uy = self.displacement(R * np.cos(theta), R * np.sin(theta))
        c, s = np.cos(theta), np.sin(theta)
        return ux * c + uy * s, -ux * s + uy * c

    def airy_coefficients(self) -> dict:
        """The regular part as the Airy series of seed eq. 36 (report's names).

        Returns ``{"c0", "h1", "d1", "a", "c", "e", "g"}`` with ``a[n], c[n], e[n], g[n]`` for
        n >= 2 (arrays indexed by n, entries 0 and 1 unused) in SI units (Airy function [N]).
        Point loads and body forces are not part of this series (closed forms, see module doc).
        """
        R = self.radius
        A = self._alpha / R ** np.arange(self._alpha.size)     # phi = sum A_m z^m
        B = self._beta / R ** np.arange(self._beta.size)       # psi = sum B_m z^m
        N = max(A.size, B.size + 1) + 1
        a, c, e, g = (np.zeros(N) for _ in range(4))
        for m in range(3, A.size):                              # n = m - 1 >= 2
            g[m - 1], c[m - 1] = A[m].real, -A[m].imag
        for n in range(2, B.size + 1):
            e[n], a[n] = B[n - 1].real / n, -B[n - 1].imag / n
        get = lambda arr, i: arr[i] if i < arr.size else 0j  # noqa: E731
        return {"c0": get(A, 1).real, "h1": get(A, 2).real, "d1": -get(A, 2).imag,
                "a": a, "c": c, "e": e, "g": g}

    @classmethod
    def from_airy(cls, radius, *, c0=0.0, h1=0.0, d1=0.0, a=(), c=(), e=(), g=(),
                  youngs_modulus=None, poisson_ratio=None):
        """A field given directly by Airy coefficients of seed eq. 36 (arrays indexed by n)."""
        R = positive("radius", radius, "m")
        N = max(len(a), len(c), len(e), len(g), 2) + 2
        A = np.zeros(N + 1, dtype=complex)
        B = np.zeros(N + 1, dtype=complex)
        A[1] += c0
        A[2] += h1 - 1j * d1
        for n in range(2, len(g)):
            A[n + 1] += g[n]
        for n in range(2, len(c)):
            A[n + 1] += -1j * c[n]
        for n in range(2, len(e)):
            B[n - 1] += n * e[n]
        for n in range(2, len(a)):
            B[n - 1] += -1j * n * a[n]
        alpha = A * R ** np.arange(A.size)
        beta = B * R ** np.arange(B.size)
        return cls(R, N, youngs_modulus, poisson_ratio, [], [], alpha, beta, kind="airy")


# ----------------------------------------------------------------------------- solvers
def _material(E, nu):
    if E is None and nu is None:
        return None, None
    if E is None or nu is None:
        missing = "youngs_modulus" if E is None else "poisson_ratio"
        raise ElasticInputError(missing, None, "given together with the other material constant")
    return (positive("youngs_modulus", E, "Pa"),
            in_range("poisson_ratio", nu, -1.0, 0.5, lo_open=True))


def _modes(modes, default):
    if modes is None:
        return default
    return positive_int("modes", modes, 2, MAX_MODES)


def _sample(name, data, theta):
    if data is None:
        return np.zeros_like(theta)
    if callable(data):
        v = np.broadcast_to(np.asarray(data(theta), dtype=float), theta.shape).copy()
    else:
        v = np.asarray(data, dtype=float)
        if v.shape != theta.shape:
            raise ElasticInputError(name, f"array of shape {v.shape}",
                                    f"a callable of theta or {theta.size} samples")
    if not np.all(np.isfinite(v)):
        raise ElasticInputError(name, "non-finite values", "finite tractions/displacements")
    return v


def _split_loads(loads, R, Ng, M):
    """Point loads -> (zk, Fk); Gaussian loads -> their exact Fourier coefficients (Ng,) of
    ``T_rr - i T_rtheta`` (a wrapped Gaussian: ``e^{-k^2 s^2 / 2 - i k alpha} / (2 pi R)``)."""
    k = np.fft.fftfreq(Ng, 1.0 / Ng)
    G = np.zeros(Ng, dtype=complex)
    used = np.abs(k) <= M + 2                        # the series reads |k| <= M
    k = k[used]
    zk, Fk, scale = [], [], 0.0
    for ld in loads:
        scale += abs(ld.force) + abs(ld.tangential)
        if ld.width is None:
            zk.append(R * np.exp(1j * ld.angle))
            Fk.append(ld.vector)
        else:
            G[used] += ((-ld.force - 1j * ld.tangential) / (2 * np.pi * R)
                        * np.exp(-0.5 * (k * ld.width) ** 2 - 1j * k * ld.angle))
    return np.array(zk, dtype=complex), np.array(Fk, dtype=complex), G, scale


def _solve(R, Ng, M, g_applied, zk, Fk, balance, E, nu, scale, G_extra=None):
    """Core traction solve; g_applied (Ng,) = T_rr - i T_rtheta of distributed loads sampled
    at ``2 pi j / Ng``, G_extra their Fourier coefficients when known exactly."""
    theta = 2 * np.pi * np.arange(Ng) / Ng
    G_app = np.fft.fft(g_applied) / Ng
    if G_extra is not None:
        G_app = G_app + G_extra
    S = 2 * np.pi * R * np.conj(G_app[1]) + np.sum(Fk)                  # net force
    T = -2 * np.pi * R ** 2 * G_app[0].imag + R * np.sum(
        (np.conj(np.exp(1j * np.angle(zk))) * Fk).imag)                  # net torque
    tol = BALANCE_RTOL * max(scale, 1e-300)
    body, beta_rot = 0j, 0.0
    if abs(S) > tol or abs(T) > tol * R:
        if balance == "strict":
            raise ElasticInputError(
                "loads", f"net force ({S.real:.6g}, {S.imag:.6g}) N/m, net torque {T:.6g} N",
                "zero net force and torque for a static disk (|F| <= "
                f"{tol:.3g} N/m); balance them or pass balance='inertial'")
        body = -S / (np.pi * R ** 2)
        beta_rot = 2 * T / (np.pi * R ** 4)
    g = g_applied - _flamant_rim_g(theta, zk, Fk, R)
    if body or beta_rot:
        x, y = R * np.cos(theta), R * np.sin(theta)
        g = g - _rim_g_from_cartesian(*_body_stress(x, y, body, beta_rot), theta)
    G = np.fft.fft(g) / Ng
    if G_extra is not None:
        G = G + G_extra
    G[1] = 0.0                       # balanced by construction (checked above)
    G[0] = G[0].real
    alpha, beta = _series_from_traction(G, R, M)
    return DiskSolution(R, M, E, nu, zk, Fk, alpha, beta, body, beta_rot, S, T)


def solve_disk(radius, loads, *, modes=None, youngs_modulus=None, poisson_ratio=None,
               balance="strict") -> DiskSolution:
    """Stress field of a disk of radius ``radius`` [m] loaded on its rim by ``loads``.

    Parameters
    ----------
    radius : float
        The disk's radius [m].
    loads : Load or sequence of Load
        Forces per unit thickness [N/m]; point loads (``width=None``) in closed form (Flamant),
        Gaussian loads through the Airy series (their Fourier coefficients are exact; the
        closed-form and body-force remainders are sampled and transformed by FFT).
    modes : int, optional
        Number of Fourier modes of the series.  Default: 8 with point loads only (exact), else
        ``7 / min(width)`` rounded up to a power of two (last coefficient ~ 1e-11 of the first).
    youngs_modulus, poisson_ratio : float, optional
        Young's modulus [Pa] and Poisson's ratio: needed only for displacements (plane
        stress).
    balance : "strict" or "inertial"
        "strict": loads with non-zero net force or torque are an error naming the residual.
        "inertial": the residual is balanced by the d'Alembert body force of the disk's
        rigid-body acceleration (uniform) and angular acceleration (linear in r), see module
        docstring; use this for a disk in a dynamic packing.

    Returns
    -------
    DiskSolution
        With ``.stress(x, y)`` [Pa] and ``.displacement(x, y)`` [m].
    """
    R = positive("radius", radius, "m")
    balance = one_of("balance", balance, BALANCES)
    E, nu = _material(youngs_modulus, poisson_ratio)
    loads = _as_loads(loads)
    widths = [ld.width for ld in loads if ld.width is not None]
    if widths:
        default = min(MAX_MODES, max(16, _next_pow2(math.ceil(GAUSS_DECAY / min(widths)))))
    else:
        default = POINT_MODES
    M = _modes(modes, default)
    Ng = _next_pow2(max(4 * M + 8, 64))
    zk, Fk, G, scale = _split_loads(loads, R, Ng, M)
    return _solve(R, Ng, M, np.zeros(Ng, dtype=complex), zk, Fk, balance, E, nu, scale, G)


def _boundary_grid(data, M: int, extra: int, samples) -> tuple[int, np.ndarray]:
    """Number of boundary samples and their angles: the length of sampled data (which must
    resolve ``2 M + extra`` values), else a power of two >= 8 M (or ``samples``)."""
    arr = next((d for d in data if d is not None and not callable(d)), None)
    if arr is not None:
        Ng = np.asarray(arr).size
        if Ng < 2 * M + extra:
            raise ElasticInputError("modes", M, f"<= {(Ng - extra) // 2} for {Ng} boundary "
                                    "samples")
    else:
        Ng = _next_pow2(max(8 * M, 64)) if samples is None else positive_int(
            "samples", samples, 2 * M + extra, 1 << 24)
    return Ng, 2 * np.pi * np.arange(Ng) / Ng


def solve_disk_traction(radius, normal, tangential=None, *, modes=None, samples=None,
                        youngs_modulus=None, poisson_ratio=None, balance="strict",
                        loads=()) -> DiskSolution:
    """Traction problem with boundary data as functions of the polar angle.

    Parameters
    ----------
    radius : float
        The disk's radius [m].
    normal : callable or array
        ``theta -> T_rr(R, theta)`` [Pa], or its samples at ``2 pi j / N``: the normal
        traction, tension positive (a pressure p is ``-p``).
    tangential : callable or array, optional
        The same for ``T_rtheta(R, theta)`` [Pa]; default zero.
    modes : int, optional
        Fourier modes kept (default 256).
    samples : int, optional
        FFT grid size (default 8 modes, a power of two; discontinuous data alias as
        1 / samples).
    youngs_modulus, poisson_ratio, balance
        As for :func:`solve_disk`.
    loads : sequence of Load
        Extra :class:`Load` objects (point or Gaussian) superposed on the data.

    Returns
    -------
    DiskSolution
    """
    R = positive("radius", radius, "m")
    balance = one_of("balance", balance, BALANCES)
    E, nu = _material(youngs_modulus, poisson_ratio)
    M = _modes(modes, FUNCTION_MODES)
    Ng, theta = _boundary_grid((normal, tangential), M, 3, samples)
    g = _sample("normal", normal, theta) - 1j * _sample("tangential", tangential, theta)
    scale = float(np.mean(np.abs(g))) * 2 * np.pi * R
    zk, Fk, G, s2 = _split_loads(_as_loads(loads), R, Ng, M)
    return _solve(R, Ng, M, g, zk, Fk, balance, E, nu, scale + s2, G)


def solve_disk_displacement(radius, radial, tangential=None, *, youngs_modulus,
                            poisson_ratio, modes=None, samples=None) -> DiskSolution:
    """Displacement problem: ``u_r(R, theta)`` and ``u_theta(R, theta)`` [m] prescribed.

    radial, tangential : callable theta -> displacement [m], or arrays of samples at angles
    ``2 pi j / N``.  Always solvable (no balance condition); the rigid-body part of the data
    (modes n = 1 and the mean rotation) is kept as rigid motion and carries no stress.
    """
    R = positive("radius", radius, "m")
    E, nu = _material(youngs_modulus, poisson_ratio)
    if E is None:
        raise ElasticInputError("youngs_modulus", None, "> 0 [Pa] (needed for a displacement "
                                "problem)")
    M = _modes(modes, FUNCTION_MODES)
    Ng, theta = _boundary_grid((radial, tangential), M, 5, samples)
    ur = _sample("radial", radial, theta)
    ut = _sample("tangential", tangential, theta)
    mu, kappa = E / (2 * (1 + nu)), (3 - nu) / (1 + nu)
    u = (ur + 1j * ut) * np.exp(1j * theta)
    U = np.fft.fft(2 * mu * u) / Ng
    alpha, beta = _series_from_displacement(U, kappa, M)
    return DiskSolution(R, M, E, nu, [], [], alpha, beta, kind="displacement")
