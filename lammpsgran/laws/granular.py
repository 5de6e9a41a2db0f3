"""Contact kinematics of the Hooke family and the force terms its laws share.

Nothing here knows about neighbour lists or atoms: every function takes (M,) arrays that
describe M touching pairs ``(i, j)`` and returns (M,) arrays.  Conventions follow LAMMPS's
``src/GRANULAR/pair_gran_hooke.cpp`` and ``pair_gran_hooke_history.cpp`` (22 Jul 2025),
re-derived for 2D (z components and x/y angular velocities are zero):

* ``del = x_i - x_j`` (so ``n = del / r`` points from j to i), ``r = |del|``.
* ``vnnr = (v_i - v_j) . del``; the overlap grows at ``d(delta)/dt = -vnnr / r``.
* relative surface velocity at the contact point ``vtr = v_t - (r_i w_i + r_j w_j) z x n``;
  in components ``vtr = (vt_x + dy * wr, vt_y - dx * wr)`` with ``wr = (r_i w_i + r_j w_j)/r``.
* the normal force on i is ``del * ccel`` (``ccel`` = normal force / r, positive = repulsive);
  ``fn = r * ccel`` is what ``compute pair/local force`` reports.
* the tangential force on i is ``(fs1, fs2)``; on j it is ``-(fs1, fs2)``.  Both disks get
  the torque ``-r_k * (n x fs)_z``: the lever arm is the full radius of each disk (the
  contact point is taken on each disk's undeformed surface).
* ``m_eff = m_i m_j / (m_i + m_j)``, replaced by the other disk's mass when one is frozen
  (``fix freeze``); the NumPy engine computes it once per neighbour list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Kinematics:
    """Geometry and relative motion of M touching pairs, all (M,) arrays, SI units."""

    dx: np.ndarray       # del_x = x_i - x_j [m]
    dy: np.ndarray
    r: np.ndarray        # centre distance [m]
    rinv: np.ndarray     # 1/r [1/m]
    rsqinv: np.ndarray   # 1/r^2 [1/m^2]
    overlap: np.ndarray  # r_i + r_j - r [m]
    vnnr: np.ndarray     # (v_i - v_j) . del [m^2/s]
    vtr1: np.ndarray     # relative tangential surface velocity [m/s]
    vtr2: np.ndarray
    meff: np.ndarray     # effective mass [kg]


def kinematics(dx, dy, rsq, radsum, vrx, vry, wsum, meff) -> Kinematics:
    """Contact kinematics from separations and relative velocities (all (M,) arrays).

    dx, dy : ``x_i - x_j`` [m];  rsq : ``dx^2 + dy^2`` [m^2];  radsum : ``r_i + r_j`` [m];
    vrx, vry : ``v_i - v_j`` [m/s];  wsum : ``r_i w_i + r_j w_j`` [m/s];  meff : [kg].
    """
    # Written with in-place operations (the same arithmetic, in the same order, as the
    # expressions in the comments): each fresh temporary costs a pass through memory, and
    # measured on 200,000 contacts the chained form was ~1.5x slower.
    r = np.sqrt(rsq)
    rinv = np.divide(1.0, r)
    rsqinv = np.divide(1.0, rsq)
    vnnr = vrx * dx                                 # vnnr = vrx dx + vry dy
    t = vry * dy
    vnnr += t
    vn_scale = vnnr * rsqinv
    wr = wsum * rinv
    # v_t = v_r - v_n, then subtract the rolling part (z x n) (r_i w_i + r_j w_j):
    vtr1 = dx * vn_scale                            # vtr1 = (vrx - dx vn_scale) + dy wr
    np.subtract(vrx, vtr1, out=vtr1)
    vtr1 += np.multiply(dy, wr, out=t)
    vtr2 = np.multiply(dy, vn_scale, out=vn_scale)  # vtr2 = (vry - dy vn_scale) - dx wr
    np.subtract(vry, vtr2, out=vtr2)
    vtr2 -= np.multiply(dx, wr, out=wr)
    overlap = np.subtract(radsum, r, out=t)
    return Kinematics(dx, dy, r, rinv, rsqinv, overlap, vnnr, vtr1, vtr2, meff)


def viscous_coulomb(k: Kinematics, ccel, gamma_t: float, mu: float):
    """Tangential force of gran/hooke: viscous slip ``m_eff gamma_t |v_t|`` capped by
    Coulomb ``mu |F_n|``, opposing the slip (zero when there is no slip)."""
    fn = np.multiply(ccel, k.r)                     # fn = mu |ccel r|
    np.abs(fn, out=fn)
    fn *= mu
    vrel = k.vtr1 * k.vtr1                          # |v_t|
    t = k.vtr2 * k.vtr2
    vrel += t
    np.sqrt(vrel, out=vrel)
    # LAMMPS: ft = min(fn, m_eff gamma_t vrel) / vrel, or 0 when vrel == 0.  Written as
    # min(fn / vrel, m_eff gamma_t) it needs no branch: at vrel == 0 the quotient is inf or
    # NaN, np.fmin drops the NaN, and ft * vtr = 0 either way.
    with np.errstate(divide="ignore", invalid="ignore"):
        ft = np.divide(fn, vrel, out=fn)
    np.fmin(ft, np.multiply(k.meff, gamma_t, out=t), out=ft)
    np.negative(ft, out=ft)
    return np.multiply(ft, k.vtr1, out=vrel), np.multiply(ft, k.vtr2, out=ft)


def normal_force(k: Kinematics, kn: float, gamma_n: float, approach) -> np.ndarray:
    """``ccel = kn overlap / r - m_eff gamma_n approach / r^2`` in that order of operations."""
    ccel = kn * k.overlap
    ccel *= k.rinv
    t = k.meff * gamma_n
    t *= approach
    t *= k.rsqinv
    ccel -= t
    return ccel
