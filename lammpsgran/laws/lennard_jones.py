"""``lennard-jones`` -- LAMMPS ``pair lj/cut`` (seed eq. 8-9):
``U = 4 eps ((sigma/r)^12 - (sigma/r)^6)`` for ``r < cutoff``, unshifted; central forces, no
torque (the deck uses ``atom_style atomic`` and integrates no rotation).

The small oscillation about the minimum ``r_min = 2^(1/6) sigma`` has
``w^2 = U''(r_min) / m_eff = 57.146 eps / (sigma^2 m_eff)``: the one home of that frequency.

Its 1-D head-on model (what ``dt = "auto"`` integrates, :func:`lammpsgran.timestep.collide`)
is the separation ``r`` of two disks under the law's own central force
(:meth:`LennardJones.collision_accel`, from :meth:`LennardJones.central_force`) with the energy
:meth:`LennardJones.collision_energy`, whose error over a collision the accuracy bounds.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.laws import params as P
from lammpsgran.laws.base import ContactLaw, as_pair, register

R_MIN_OVER_SIGMA = 2.0 ** (1.0 / 6.0)


def lj_force(r, epsilon: float, sigma: float):
    """Magnitude of the LJ force [N] at distance r (positive = repulsive), seed eq. 9."""
    sr6 = (sigma / r) ** 6
    return 24.0 * epsilon * (2.0 * sr6 * sr6 - sr6) / r


def lj_stiffness(r, epsilon: float, sigma: float):
    """``U''(r)`` [N/m]: ``(24 eps / r^2) (26 (s/r)^12 - 7 (s/r)^6)``."""
    sr6 = (sigma / r) ** 6
    return 24.0 * epsilon * (26.0 * sr6 * sr6 - 7.0 * sr6) / r**2


def lj_coefficients(epsilon: float, sigma: float) -> tuple[float, float, float, float]:
    """``(lj1, lj2, lj3, lj4) = (48 eps s^12, 24 eps s^6, 4 eps s^12, 4 eps s^6)`` as in
    ``pair_lj_cut.cpp`` ``init_one``."""
    return (48.0 * epsilon * sigma**12, 24.0 * epsilon * sigma**6,
            4.0 * epsilon * sigma**12, 4.0 * epsilon * sigma**6)


@register
class LennardJones(ContactLaw):
    name = "lennard-jones"
    about = "12-6 pair potential within a cutoff, unshifted (LAMMPS lj/cut; seed eq. 8-9)"
    parameters = (P.EPSILON, P.SIGMA, P.CUTOFF)
    example = {"epsilon": 1e-6}      # a soft well: a collision lasts ~40 steps at 2e-6 s
    touching = False

    @property
    def r_min(self) -> float:
        return R_MIN_OVER_SIGMA * self.sigma

    def reach(self, radius_max: float) -> float:
        return self.cutoff

    def energy_scale(self) -> float:
        return self.epsilon

    def frequency(self, pair, d: float | None = None) -> float:
        """Small-oscillation frequency [rad/s] about ``d`` (default ``r_min``):
        ``w = sqrt(U''(d) / m_eff)``."""
        return math.sqrt(lj_stiffness(self.r_min if d is None else d, self.epsilon, self.sigma)
                         / as_pair(pair).m_eff)

    def time_unit(self, pair) -> float:
        """The period ``2 pi / w`` of the small oscillation about ``r_min`` [s]."""
        return 2.0 * math.pi / self.frequency(pair)

    def stability_mode(self, pair) -> tuple[float, float]:
        return self.frequency(pair), 0.0

    def summary(self) -> str:
        return (f"lennard-jones eps = {self.epsilon:g} J, sigma = {self.sigma:g} m, "
                f"cutoff = {self.cutoff:g} m")

    def central_force(self, rsq, energy: bool = False):
        """LAMMPS ``lj/cut`` on M pairs inside the cutoff: ``rsq`` (M,) squared distances
        [m^2].  Returns ``fpair`` (M,) [N/m] -- the force on i is ``del * fpair`` -- and, if
        ``energy``, the pair energies (M,) [J] (else None)."""
        lj1, lj2, lj3, lj4 = lj_coefficients(self.epsilon, self.sigma)
        r2inv = 1.0 / rsq
        r6inv = r2inv * r2inv * r2inv
        fpair = r6inv * (lj1 * r6inv - lj2) * r2inv
        e = r6inv * (lj3 * r6inv - lj4) if energy else None
        return fpair, e

    # ------------------------------------------------------------ the 1-D head-on model
    def collision_accel(self, pair):
        """``accel(r, u)``: ``d^2 r / dt^2`` [m/s^2] of the separation ``r`` [m] of a pair
        (``u = dr/dt``) under the law's own :meth:`central_force` (repulsive positive), zero
        beyond the cutoff; ``r`` is kept above ``1e-3 sigma`` so an unstable step cannot
        divide by zero."""
        m, rc, floor = as_pair(pair).m_eff, self.cutoff, 1e-3 * self.sigma

        def accel(r, u):
            r = np.maximum(np.asarray(r, dtype=float), floor)
            fpair, _ = self.central_force(r * r)
            return np.where(r < rc, fpair * r, 0.0) / m
        return accel

    def collision_energy(self, pair):
        """``energy(r, u)`` [J] of the 1-D pair: ``m_eff u^2 / 2`` plus the pair energy,
        shifted by ``U(cutoff)`` (``lj/cut``'s energy jumps there by ``U(rc)``, its force does
        not: that jump is no error of the integration)."""
        m, rc, floor = as_pair(pair).m_eff, self.cutoff, 1e-3 * self.sigma
        u_rc = float(self.central_force(np.array([rc * rc]), energy=True)[1][0])

        def energy(r, u):
            r = np.maximum(np.asarray(r, dtype=float), floor)
            _, e = self.central_force(r * r, energy=True)
            return 0.5 * m * np.asarray(u) ** 2 + np.where(r < rc, e - u_rc, 0.0)
        return energy
