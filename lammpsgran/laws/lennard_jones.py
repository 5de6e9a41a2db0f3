"""``lennard-jones`` -- LAMMPS ``pair lj/cut`` (seed eq. 8-9):
``U = 4 eps ((sigma/r)^12 - (sigma/r)^6)`` for ``r < cutoff``, unshifted; central forces, no
torque (the deck uses ``atom_style atomic`` and integrates no rotation).

The small oscillation about the minimum ``r_min = 2^(1/6) sigma`` has
``w^2 = U''(r_min) / m_eff = 57.146 eps / (sigma^2 m_eff)``: the one home of that frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lammpsgran.laws.base import ContactLaw, _f, register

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
@dataclass
class LennardJones(ContactLaw):
    name = "lennard-jones"
    parameters = ("epsilon", "sigma", "cutoff")
    granular = False

    @property
    def r_min(self) -> float:
        return R_MIN_OVER_SIGMA * self.sigma

    def frequency(self, m_eff: float, d: float | None = None) -> float:
        """Small-oscillation frequency [rad/s] about ``d`` (default ``r_min``):
        ``w = sqrt(U''(d) / m_eff)``."""
        return math.sqrt(lj_stiffness(self.r_min if d is None else d, self.epsilon, self.sigma)
                         / m_eff)

    def time_unit(self, m_eff: float) -> float:
        """The period ``2 pi / w`` of the small oscillation about ``r_min`` [s]."""
        return 2.0 * math.pi / self.frequency(m_eff)

    def stability_mode(self, m_eff: float) -> tuple[float, float]:
        return self.frequency(m_eff), 0.0

    def summary(self) -> str:
        return (f"lennard-jones eps = {self.epsilon:g} J, sigma = {self.sigma:g} m, "
                f"cutoff = {self.cutoff:g} m")

    def lammps_pair(self, notes: dict) -> tuple[str, str]:
        return (f"lj/cut {_f(self.cutoff)}", "")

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
