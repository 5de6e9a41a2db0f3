"""A contact: its kinematics and the force terms the laws share.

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
    """Geometry and relative motion of M touching pairs, all (M,) arrays, SI units.

    ``d`` and ``vtr``, when given, are the (2, M) arrays whose rows are ``(dx, dy)`` and
    ``(vtr1, vtr2)``: one NumPy call then treats both components."""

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
    d: np.ndarray | None = None      # (2, M) rows dx, dy
    vtr: np.ndarray | None = None    # (2, M) rows vtr1, vtr2
    # set by a law that computes its contacts in pair granular's order (hertz-mindlin):
    n: np.ndarray | None = None      # (2, M) unit normal del / r
    vnn: np.ndarray | None = None    # (M,) (v_i - v_j) . n [m/s]
    r_eff: np.ndarray | None = None  # (M,) r_i r_j / (r_i + r_j) [m]


def kinematics(dx, dy, rsq, radsum, vrx, vry, wsum, meff) -> Kinematics:
    """Contact kinematics from separations and relative velocities (all (M,) arrays).

    dx, dy : ``x_i - x_j`` [m];  rsq : ``dx^2 + dy^2`` [m^2];  radsum : ``r_i + r_j`` [m];
    vrx, vry : ``v_i - v_j`` [m/s];  wsum : ``r_i w_i + r_j w_j`` [m/s];  meff : [kg].
    The arguments are left untouched (:func:`kinematics_owned` does the work on copies).
    """
    return kinematics_owned(np.vstack([dx, dy]), rsq, np.array(radsum, dtype=float),
                            np.vstack([vrx, vry]), np.array(wsum, dtype=float), meff)


def kinematics_owned(d, rsq, radsum, vr, wsum, meff) -> Kinematics:
    """:func:`kinematics` for arrays the caller hands over: ``d`` (2, M) rows ``dx, dy``
    [m], ``rsq`` (M,) [m^2], ``radsum`` (M,) [m], ``vr`` (2, M) ``v_i - v_j`` [m/s],
    ``wsum`` (M,) [m/s], ``meff`` (M,) [kg].  ``radsum``, ``vr`` and ``wsum`` are
    overwritten (they become ``overlap``, ``vtr`` and scratch); ``d``, ``rsq`` and ``meff``
    are kept and referenced by the result.

    Every operation writes into one of its own operands where it can, and treats both
    components in one call: on 13,712 doubles an operation whose output is a third array
    costs ~1.7x one done in place here (one more array through the cache), though in the
    engine, where the kinematics are a sixth of a step, the gain is a few percent.  The
    arithmetic is the same, in the same order, as the expressions in the comments, so the
    result is bit for bit that of the per-component form."""
    r = np.sqrt(rsq)
    rinv = np.divide(1.0, r)
    rsqinv = np.divide(1.0, rsq)
    p = np.multiply(vr, d)                          # (vrx dx, vry dy)
    vnnr = p[0]
    vnnr += p[1]                                    # vnnr = vrx dx + vry dy
    vn_scale = np.multiply(vnnr, rsqinv, out=p[1])
    s = np.multiply(d, vn_scale)                    # v_t = v_r - del vn_scale
    vr -= s
    wr = np.multiply(wsum, rinv, out=wsum)
    # then subtract the rolling part (z x n) (r_i w_i + r_j w_j):
    np.multiply(d, wr, out=s)
    vr[0] += s[1]                                   # vtr1 = (vrx - dx vn_scale) + dy wr
    vr[1] -= s[0]                                   # vtr2 = (vry - dy vn_scale) - dx wr
    overlap = np.subtract(radsum, r, out=radsum)
    return Kinematics(d[0], d[1], r, rinv, rsqinv, overlap, vnnr, vr[0], vr[1], meff, d, vr)


def viscous_coulomb(k: Kinematics, ccel, gamma_t: float, mu: float):
    """Tangential force of gran/hooke: viscous slip ``m_eff gamma_t |v_t|`` capped by
    Coulomb ``mu |F_n|``, opposing the slip (zero when there is no slip)."""
    fn = np.multiply(ccel, k.r)                     # fn = mu |ccel r|
    np.abs(fn, out=fn)
    fn *= mu
    vtr = k.vtr if k.vtr is not None else np.vstack([k.vtr1, k.vtr2])
    q = np.multiply(vtr, vtr)                       # |v_t|
    vrel = q[0]
    vrel += q[1]
    np.sqrt(vrel, out=vrel)
    # LAMMPS: ft = min(fn, m_eff gamma_t vrel) / vrel, or 0 when vrel == 0.  Written as
    # min(fn / vrel, m_eff gamma_t) it needs no branch: at vrel == 0 the quotient is inf or
    # NaN, np.fmin drops the NaN, and ft * vtr = 0 either way.
    with np.errstate(divide="ignore", invalid="ignore"):
        ft = np.divide(fn, vrel, out=fn)
    np.fmin(ft, np.multiply(k.meff, gamma_t, out=q[1]), out=ft)
    np.negative(ft, out=ft)
    fs = np.multiply(vtr, ft, out=q)                # (2, M): both components in one call
    return fs[0], fs[1]


def normal_force(k: Kinematics, kn: float, gamma_n: float, approach) -> np.ndarray:
    """``ccel = kn overlap / r - m_eff gamma_n approach / r^2`` in that order of operations."""
    ccel = kn * k.overlap
    ccel *= k.rinv
    t = k.meff * gamma_n
    t *= approach
    t *= k.rsqinv
    ccel -= t
    return ccel


# ------------------------------------------------------------- pair granular's order
#: the frame-update threshold of ``pair granular``'s slip history: the history is turned
#: into the tangent plane where ``|h . n| k_s > EPSILON F_scrit``
EPSILON = 1e-10


def granular_kinematics(d, rsq, radsum, vr, wsum, meff, r_eff) -> Kinematics:
    """Contact kinematics in LAMMPS ``pair granular``'s order (``granular_model.cpp``, 22 Jul
    2025): ``n = del / r`` first, ``v_nn = v_r . n``, ``v_t = v_r - v_nn n``, ``v_tr = v_t -
    w x n`` with ``w = R_i w_i + R_j w_j`` (not divided by r, as the stock styles do).  The
    same quantities as :func:`kinematics_owned`, rounded as that style rounds them; the
    arguments are left untouched.  ``n``, ``vnn`` and ``r_eff`` are set (``vnnr`` holds
    ``v_nn r``, the stock styles' quantity)."""
    r = np.sqrt(rsq)
    rinv = np.divide(1.0, r)
    n = np.multiply(d, rinv)
    vnn = vr[0] * n[0]
    vnn += vr[1] * n[1]
    vt = vr - n * vnn
    # w x n with w along z: (-w n_y, w n_x)
    vtr = np.empty_like(vt)
    np.add(vt[0], wsum * n[1], out=vtr[0])
    np.subtract(vt[1], wsum * n[0], out=vtr[1])
    overlap = np.subtract(radsum, r)
    return Kinematics(d[0], d[1], r, rinv, np.divide(1.0, rsq), overlap, vnn * r, vtr[0],
                      vtr[1], meff, d, vtr, n=n, vnn=vnn, r_eff=r_eff)


def history_spring(k: Kinematics, history, ks, damp, fscrit, dt: float, update):
    """The tangential force of ``pair granular``'s history models (``linear_history``,
    ``mindlin``) on M contacts, in its order: with ``update`` True (not a run's setup nor a
    dump-time ``single()``), where ``|h . n| k_s > EPSILON F_scrit`` the history ``h`` is
    turned into the tangent plane keeping its length, ``h <- (h - (h.n) n) |h| / |h -
    (h.n) n|``, then ``h += dt v_tr``; ``f_s = -damp v_tr - k_s h``; where ``|f_s| >
    F_scrit``: if ``|h| != 0``, ``h = -(F_scrit f_s / |f_s| + damp v_tr) / k_s`` (the spring
    length the capped force implies; also in a setup and in a dump's ``single()``
    (``update`` ``"setup"`` or ``"single"``), as LAMMPS does it: its ``single()`` writes
    into the stored history) and ``f_s`` scaled to ``F_scrit``, else ``f_s = 0``.  ``ks``,
    ``damp``, ``fscrit``: (M,) or scalars.  Returns ``(fs1, fs2, h)``."""
    n, vtr = k.n, k.vtr
    h = np.array(history, dtype=float)          # (2, M), a copy
    if update is True:
        rsht = h[0] * n[0] + h[1] * n[1]
        turn = np.abs(rsht) * ks > EPSILON * fscrit
        if np.any(turn):
            shrmag = np.sqrt(h[0] * h[0] + h[1] * h[1])
            p = h - n * rsht
            prj = np.sqrt(p[0] * p[0] + p[1] * p[1])
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(prj > 0, shrmag / prj, 0.0)
            h = np.where(turn, p * t, h)
        h += dt * vtr
    fs = -damp * vtr
    fs -= ks * h
    mag = np.sqrt(fs[0] * fs[0] + fs[1] * fs[1])
    over = mag > fscrit
    if over.any():
        hmag = np.sqrt(h[0] * h[0] + h[1] * h[1])
        idx = np.flatnonzero(over)
        slip = idx[hmag[idx] != 0.0]
        stuck = idx[hmag[idx] == 0.0]
        scale = np.broadcast_to(fscrit, mag.shape)[slip] * (1.0 / mag[slip])
        if update:
            hs = fs[:, slip] * scale
            hs += np.broadcast_to(damp, mag.shape)[slip] * vtr[:, slip]
            h[:, slip] = hs * (-1.0 / np.broadcast_to(ks, mag.shape)[slip])
        fs[:, slip] *= scale
        fs[:, stuck] = 0.0
    return fs[0], fs[1], h


def contact_point_torque(k: Kinematics, fs1, fs2):
    """``pair granular``'s torques, about the middle of the overlap: ``tor = (n x f_s)_z``
    and the lever's offset ``delta/2``, so that the engine's ``-(R_i - delta/2) tor`` is
    LAMMPS's ``dist_to_contact`` times ``-(n x f_s)``."""
    n = k.n
    return n[0] * fs2 - n[1] * fs1, 0.5 * k.overlap
