"""One analysed frame and the geometry of its contacts, computed once and shared by every
analysis of a pass (:class:`Snapshot`, :class:`ContactGeometry`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import AnalysisInputError


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the 2D cross product of (..., 2) arrays."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass
class ContactGeometry:
    """The contacts of one frame that touch a free disk, in the form the stress needs.

    Every row has a free disk ``i`` (row index into the frame) receiving the force ``f``
    (M, 2) [N] (normal plus tangential) from its partner ``j``.  Free-free pairs appear once
    (``i`` is the lower id); a free-wall pair has the free disk as ``i``.  ``c`` (M, 2) [m]
    is the contact point, on the line of centres in the middle of the overlap,
    ``c = x_i - n (R_i - delta / 2)``, ``n = (x_i - x_j) / |x_i - x_j|``, ``delta = R_i + R_j
    - |x_i - x_j|`` (it needs the wall disk's position: wall disks are atoms of
    ``traj.dump``).  ``b`` (M, 2) [m] is the branch vector the contact stress integrates
    over: ``x_i - x_j`` between free disks, ``x_i - c`` for a wall contact (the boundary term
    of Weinhart et al., Granular Matter 14, 289 (2012): the wall is not part of the
    coarse-grained material, so the branch ends at the contact point).  ``partner`` (M,) is
    the partner's role: "free", "wall" or "wheel"; ``fn`` (M,) [N] the signed normal force
    (positive repulsive).
    """

    i: np.ndarray
    j: np.ndarray
    f: np.ndarray
    fn: np.ndarray
    c: np.ndarray
    b: np.ndarray
    n: np.ndarray
    partner: np.ndarray

    @property
    def free_pair(self) -> np.ndarray:
        return self.partner == "free"


class Snapshot:
    """One analysed frame: the trajectory frame, its contact frame and derived geometry.

    ``frame`` (:class:`lammpsgran.rundir.Frame`), ``contacts``
    (:class:`lammpsgran.rundir.ContactFrame` or None), ``index`` (0-based frame index in
    ``traj.dump``), ``time`` [s], ``role`` (N,) str per atom, ``free`` (N,) bool.  The contact
    geometry (:class:`ContactGeometry`) is computed once and shared by every analysis of a
    :func:`run_analyses` loop.
    """

    def __init__(self, frame, contacts, index: int, time: float, roles: dict[int, str]):
        self.frame, self.contacts, self.index, self.time = frame, contacts, index, time
        types = frame.type.astype(int)
        if roles:
            # per type, not per atom: a Python loop over 10^5 atoms cost ~30 ms a frame
            kinds, inverse = np.unique(types, return_inverse=True)
            table = np.array([roles.get(int(t), "free") for t in kinds], dtype=object)
            self.role = table[inverse.reshape(-1)]
        else:   # a hand-made directory without a types table: every atom is a free disk
            self.role = np.full(types.size, "free", dtype=object)
        self.free = self.role == "free"

    @cached_property
    def geometry(self) -> ContactGeometry:
        fr, cf = self.frame, self.contacts
        if cf is None:
            raise AnalysisInputError("contacts.dump", f"no frame at step {fr.step}",
                                     "a contact frame at every trajectory step")
        ids = fr.id
        a = np.searchsorted(ids, cf.id1)
        b = np.searchsorted(ids, cf.id2)
        a = np.clip(a, 0, ids.size - 1)
        b = np.clip(b, 0, ids.size - 1)
        ok = (ids[a] == cf.id1) & (ids[b] == cf.id2)
        if not ok.all():
            bad = int(np.concatenate([cf.id1, cf.id2])[~np.concatenate([ok, ok])][0])
            raise AnalysisInputError("contacts.dump id", bad, "an atom id of traj.dump at "
                                     f"step {fr.step}")
        f = cf.fn_vec + cf.ft_vec                  # on id1
        fa, fb = self.free[a], self.free[b]
        keep = fa | fb                             # wall-wall pairs carry nothing we analyse
        # the free disk is row i; if only id2 is free the force on it is -f
        swap = (~fa) & fb
        i = np.where(swap, b, a)[keep]
        j = np.where(swap, a, b)[keep]
        f = np.where(swap[:, None], -f, f)[keep]
        fn = cf.fn[keep]
        xi, xj = fr.x[i], fr.x[j]
        d = xi - xj
        dist = np.hypot(d[:, 0], d[:, 1])
        n = d / np.maximum(dist, 1e-300)[:, None]
        ri, rj = fr.radius[i], fr.radius[j]
        delta = ri + rj - dist
        c = xi - n * (ri - 0.5 * delta)[:, None]
        partner = self.role[j].astype(str)
        branch = np.where((partner == "free")[:, None], d, xi - c)
        return ContactGeometry(i=i, j=j, f=f, fn=fn, c=c, b=branch, n=n, partner=partner)
