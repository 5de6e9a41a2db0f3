"""Contact laws as pure functions of per-contact arrays.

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
  (``fix freeze``); this is computed once per neighbour list, see :mod:`.integrate`.

The laws
--------
:func:`hooke` -- ``pair gran/hooke`` (dampflag 1; ``kt`` unused).
:func:`cundall_strack` -- ``pair gran/hooke/history``.
:func:`ciamarra` -- seed report eq. 11-12, exact, with damping only while approaching.
:func:`lennard_jones` -- ``pair lj/cut`` (unshifted).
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


def _viscous_coulomb(k: Kinematics, ccel, gamma_t: float, mu: float):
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


def _normal(k: Kinematics, kn: float, gamma_n: float, approach) -> np.ndarray:
    """``ccel = kn overlap / r - m_eff gamma_n approach / r^2`` in that order of operations."""
    ccel = kn * k.overlap
    ccel *= k.rinv
    t = k.meff * gamma_n
    t *= approach
    t *= k.rsqinv
    ccel -= t
    return ccel


def hooke(k: Kinematics, kn: float, gamma_n: float, gamma_t: float, mu: float):
    """LAMMPS ``gran/hooke``: ``F_n = kn delta + m_eff gamma_n d(delta)/dt`` (damping in
    both phases, so slightly attractive at the very end of a contact) and
    ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) v_t/|v_t|``.

    Returns ``(ccel, fs1, fs2)``: normal force / r [N/m] (force on i is ``del * ccel``) and
    the tangential force on i [N].
    """
    ccel = _normal(k, kn, gamma_n, k.vnnr)
    fs1, fs2 = _viscous_coulomb(k, ccel, gamma_t, mu)
    return ccel, fs1, fs2


def ciamarra(k: Kinematics, kn: float, gamma_n: float, gamma_t: float, mu: float):
    """Seed report eq. 11-12 (Ciamarra, Coniglio & Nicodemi, PRL 92, 194301 (2004)), exact.

    ``F_n = kn delta + m_eff gamma_n (d delta/dt) H(d delta/dt)``.  How we read the report's
    ``|v_i^n| delta(v_i^n)`` ("delta" = Heaviside): the damping must act on the *approach
    rate* ``d delta/dt = -(v_i - v_j) . n`` and only while it is positive, i.e. while the
    disks are being pressed together.  Read literally (``v_i^n = v_i . n_ij`` with
    ``n_ij`` pointing from j to i) the Heaviside would switch the term on while the disks
    *separate* and push them apart, feeding energy in.  With our reading the damping term
    is >= 0 and acts on loading only, so the law dissipates (``F_n . d delta/dt >=
    kn delta d delta/dt``) and, since ``kn delta > 0`` during a contact, the normal force is
    never attractive.  Unloading is purely elastic.

    Shear: ``min(m_eff gamma_s |v_s|, mu |F_n|)`` opposing the *relative* surface slip at the
    contact (the report's ``v_i . s + theta_i' R_i`` uses disk i alone, which is not
    Galilean invariant) -- the same tangential force as gran/hooke with ``gamma_t = gamma_s``.

    Returns ``(ccel, fs1, fs2)`` as :func:`hooke`.
    """
    approach = np.minimum(k.vnnr, 0.0)       # vnnr < 0 <=> overlap growing
    ccel = _normal(k, kn, gamma_n, approach)
    fs1, fs2 = _viscous_coulomb(k, ccel, gamma_t, mu)
    return ccel, fs1, fs2


def cundall_strack(k: Kinematics, shear1, shear2, kn: float, kt: float, gamma_n: float,
                   gamma_t: float, mu: float, dt: float, update: bool):
    """LAMMPS ``gran/hooke/history`` (Cundall & Strack, Geotechnique 29, 47 (1979)).

    Normal force as :func:`hooke`.  ``shear`` (M,) x 2 [m] is the accumulated tangential
    displacement of each contact (zero for a new contact).  In LAMMPS's order:

    1. if ``update``: ``shear += vtr dt`` (the increment uses the relative surface velocity);
    2. ``shrmag = |shear|`` (taken *before* the projection);
    3. if ``update``: project ``shear`` onto the current tangent plane (remove its component
       along ``del``) -- the history follows the rotating contact;
    4. ``F_t = -(kt shear + m_eff gamma_t vtr)``;
    5. Coulomb: if ``|F_t| > mu |F_n|`` then, when ``shrmag != 0``, rescale ``F_t`` to
       ``mu |F_n|`` and set the history to the spring length consistent with it,
       ``shear = (fn/fs)(shear + m_eff gamma_t vtr / kt) - m_eff gamma_t vtr / kt``;
       when ``shrmag == 0`` the tangential force is zero.

    ``update`` is False on the setup force evaluation of a run (LAMMPS's
    ``update->setupflag``; step 0) and for the dump-time ``single()`` evaluation, which also
    does not keep the rescaled history (use the returned shear only when ``update``).

    Returns ``(ccel, fs1, fs2, shear1, shear2)``.
    """
    ccel = _normal(k, kn, gamma_n, k.vnnr)
    s1 = np.array(shear1, dtype=float, copy=True)
    s2 = np.array(shear2, dtype=float, copy=True)
    if update:
        s1 += k.vtr1 * dt
        s2 += k.vtr2 * dt
    shrmag = np.sqrt(s1 * s1 + s2 * s2)
    if update:
        rsht = (s1 * k.dx + s2 * k.dy) * k.rsqinv
        s1 -= rsht * k.dx
        s2 -= rsht * k.dy
    damp1 = k.meff * gamma_t * k.vtr1
    damp2 = k.meff * gamma_t * k.vtr2
    fs1 = -(kt * s1 + damp1)
    fs2 = -(kt * s2 + damp2)
    fs = np.sqrt(fs1 * fs1 + fs2 * fs2)
    fn = mu * np.abs(ccel * k.r)
    over = fs > fn
    if over.any():
        idx = np.flatnonzero(over)
        slip = idx[shrmag[idx] != 0.0]
        stuck = idx[shrmag[idx] == 0.0]
        scale = fn[slip] / fs[slip]
        if update and kt != 0.0:
            d1 = damp1[slip] / kt
            d2 = damp2[slip] / kt
            s1[slip] = scale * (s1[slip] + d1) - d1
            s2[slip] = scale * (s2[slip] + d2) - d2
        fs1[slip] *= scale
        fs2[slip] *= scale
        fs1[stuck] = 0.0
        fs2[stuck] = 0.0
    return ccel, fs1, fs2, s1, s2


def lj_coefficients(epsilon: float, sigma: float) -> tuple[float, float, float, float]:
    """``(lj1, lj2, lj3, lj4) = (48 eps s^12, 24 eps s^6, 4 eps s^12, 4 eps s^6)`` as in
    ``pair_lj_cut.cpp`` ``init_one``."""
    return (48.0 * epsilon * sigma**12, 24.0 * epsilon * sigma**6,
            4.0 * epsilon * sigma**12, 4.0 * epsilon * sigma**6)


def lennard_jones(rsq, epsilon: float, sigma: float, energy: bool = False):
    """LAMMPS ``lj/cut``: ``U = 4 eps ((s/r)^12 - (s/r)^6)`` (seed eq. 8-9), unshifted.

    rsq : (M,) squared distances [m^2] of pairs inside the cutoff.
    Returns ``fpair`` (M,) [N/m] -- the force on i is ``del * fpair`` -- and, if ``energy``,
    the pair energies (M,) [J] (else None).
    """
    lj1, lj2, lj3, lj4 = lj_coefficients(epsilon, sigma)
    r2inv = 1.0 / rsq
    r6inv = r2inv * r2inv * r2inv
    fpair = r6inv * (lj1 * r6inv - lj2) * r2inv
    e = r6inv * (lj3 * r6inv - lj4) if energy else None
    return fpair, e
