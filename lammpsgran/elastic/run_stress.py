"""Stresses in every disk of a finished run's frame, from its contact forces (the run's disk
stresses; :mod:`lammpsgran.setup.packing` is what makes packings).

Each touching pair in ``contacts.dump`` loads both disks: on disk ``i`` a load at the polar
angle of the direction from its centre to the other disk's centre, with normal component
(pushing in) and tangential component (along +theta) of the force on ``i``; the other disk gets
minus that force.  Wall disks are atoms, so wall contacts are ordinary rows.  Forces in the
run are in newtons on disks of thickness ``t``; the disk solution takes forces per unit
thickness, so they are divided by ``t`` (``particles.thickness`` in ``scene.toml``) and the
stresses come out in Pa.

In a dynamic frame the contact forces on a disk are not balanced (the disk accelerates; gravity
is a body force we do not see in the contacts), so every disk is solved with
``balance="inertial"``: the residual force and torque are balanced by the d'Alembert body
force of the disk's rigid-body acceleration (see :mod:`.disk`).  With gravity this body force
is (contact force sum)/area, i.e. gravity minus the true acceleration, which is exactly right
for a static packing under gravity.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lammpsgran.elastic.disk import DiskSolution, Load, solve_disk
from lammpsgran.elastic.errors import ElasticInputError
from lammpsgran.rundir.synthetic import write_rundir


@dataclass
class PackingFrame:
    """One frame of a run: atoms sorted by id, touching contacts only; SI units.

    ids (N,) int, x (N, 2) [m], radius (N,) [m], mass (N,) [kg], v (N, 2) [m/s], omega (N,)
    [1/s]; contacts: dict of (M,) arrays ``id1 id2 dist fn fnx fny ftx fty`` [m, N];
    thickness [m]; box (xlo, xhi, ylo, yhi) [m]; wall (N,) bool, from the roles of the atom
    types in ``manifest.json`` (all False if the manifest does not list them).
    """

    step: int
    box: tuple
    ids: np.ndarray
    x: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    thickness: float
    contacts: dict = field(default_factory=dict)
    wall: np.ndarray | None = None   # (N,) bool: frozen wall / wheel disks (manifest "types")

    def index_of(self, ids) -> np.ndarray:
        """Row indices of atom ids."""
        pos = np.searchsorted(self.ids, ids)
        pos = np.clip(pos, 0, self.ids.size - 1)
        if np.any(self.ids[pos] != ids):
            bad = np.asarray(ids)[self.ids[pos] != ids][0]
            raise ElasticInputError("contacts.dump id", int(bad), "an atom id of traj.dump")
        return pos


def read_frame(rundir, frame: int = -1) -> PackingFrame:
    """Frame ``frame`` (0-based, negative from the end) of a run directory and its contacts at
    the same step, through the one run-directory reader (:class:`lammpsgran.rundir.reader.Run`,
    which keeps the complete frames of a dump cut short by a crash).
    """
    from lammpsgran.rundir.format import CONTACTS, SCENE, TRAJ, dump_file
    from lammpsgran.rundir.manifest import MANIFEST
    from lammpsgran.rundir.reader import Run
    rundir = Path(rundir)
    for name in (TRAJ, CONTACTS, SCENE, MANIFEST):
        path = dump_file(rundir, name) if name in (TRAJ, CONTACTS) else rundir / name
        if not path.exists():
            raise ElasticInputError("RUNDIR", str(rundir), f"a run directory with {name}")
    run = Run(rundir)
    try:
        thickness = float(run.scene.particles.thickness)
    except KeyError:
        raise ElasticInputError("scene.toml particles.thickness", None, "a thickness > 0 [m]")
    # frame indices from the steps alone (no frame parsed), then only the one frame parsed
    total = len(run.frame_steps())
    if not total:
        raise ElasticInputError("RUNDIR", str(rundir), "a traj.dump with at least one frame")
    if not -total <= frame < total:
        raise ElasticInputError("frame", frame, f"an index in [{-total}, {total - 1}]")
    k = frame % total
    picked = next(run.frames(frames={k}), None)
    if picked is None:   # the dump changed under us (a run still writing it)
        raise ElasticInputError("frame", frame, f"an index in [{-total}, {total - 1}]")
    fr = picked
    out = PackingFrame(fr.step, fr.box, fr.id, fr.x, fr.radius, fr.mass, fr.v, fr.omega,
                       thickness)
    walls = [t for t, role in run.roles().items() if role in ("wall", "wheel")]
    out.wall = np.isin(fr.type, walls)
    # both dumps are written on the same steps, so frame k of contacts.dump is the one; a
    # scan over the rest is the fallback for a dump written otherwise
    first = next(run.contacts(frames={k}), None)
    candidates = [first] if first is not None and first.step == fr.step else run.contacts()
    for c in candidates:
        if c.step != fr.step:
            continue
        out.contacts = {"id1": c.id1, "id2": c.id2, "dist": c.dist, "fn": c.fn,
                        "fnx": c.fn_vec[:, 0], "fny": c.fn_vec[:, 1],
                        "ftx": c.ft_vec[:, 0], "fty": c.ft_vec[:, 1]}
        break
    else:
        raise ElasticInputError("frame", frame, f"a step present in contacts.dump (step {fr.step})")
    return out


def contact_loads(frame: PackingFrame, *, width=None):
    """Per-disk rim loads from the frame's contacts, per unit thickness.

    Returns a list (one entry per atom, in id order) of lists of :class:`Load`; ``width``
    [rad] gives every contact a Gaussian profile instead of a point load.
    """
    con = frame.contacts
    loads = [[] for _ in range(frame.ids.size)]
    if not con or con["id1"].size == 0:
        return loads
    i = frame.index_of(con["id1"])
    j = frame.index_of(con["id2"])
    F = ((con["fnx"] + con["ftx"]) + 1j * (con["fny"] + con["fty"])) / frame.thickness
    d = (frame.x[j, 0] - frame.x[i, 0]) + 1j * (frame.x[j, 1] - frame.x[i, 1])
    n = d / np.abs(d)
    for a, b, nn, FF in zip(i, j, n, F):
        for disk, direction, force in ((a, nn, FF), (b, -nn, -FF)):
            local = np.conj(direction) * force          # (-normal + i tangential)
            loads[disk].append(Load(float(np.angle(direction)), float(-local.real),
                                    width, float(local.imag)))
    return loads


def solve_packing(frame: PackingFrame, *, width=None, modes=None, youngs_modulus=None,
                  poisson_ratio=None) -> "PackingSolutions":
    """The elastic solution of every disk of a frame, in id order, with
    ``balance="inertial"`` (see module docstring), as a :class:`PackingSolutions`: item ``k``
    is disk ``k``'s :class:`~lammpsgran.elastic.disk.DiskSolution` (None: no contact).

    With point loads (``width=None``, what contact forces are) every disk is solved at once,
    vectorised over the disks (``_solve_point_loads``); Gaussian loads go disk by disk
    through :func:`~lammpsgran.elastic.disk.solve_disk`."""
    if width is None:
        return _solve_point_loads(frame, modes=modes, youngs_modulus=youngs_modulus,
                                  poisson_ratio=poisson_ratio)
    sols = []
    for R, loads in zip(frame.radius, contact_loads(frame, width=width)):
        if not loads:
            sols.append(None)
            continue
        sols.append(solve_disk(R, loads, modes=modes, youngs_modulus=youngs_modulus,
                               poisson_ratio=poisson_ratio, balance="inertial"))
    return PackingSolutions.of(sols)


# the arrays of a point-load PackingSolutions: per disk, per load (grouped by disk, ``ptr``
# and ``count`` say where), and the scalars all disks share
_PER_DISK = ("R", "alpha", "beta", "body", "beta_rot", "S", "T", "c1", "c2", "c3")
_PER_LOAD = ("zk", "Fk", "zkx", "zky", "gx", "gy")
_SCALARS = ("modes", "E", "nu")


class PackingSolutions:
    """The stress fields of the disks of a packing: a sequence of DiskSolution-or-None that
    also evaluates ``sigma_1 - sigma_2`` at many points of many disks in one vectorised pass
    (:meth:`principal_difference`), which is what images of 10^5 disks need (a Python call per
    disk cost ~0.2 ms, 20 s a frame).

    Two forms: *point-load* fields from :func:`_solve_point_loads`, held as arrays (per disk:
    radius, the Michell coefficients, the d'Alembert body force; per load, grouped by disk:
    rim point and force), or a plain list of DiskSolution (``PackingSolutions.of``), whose
    points are evaluated disk by disk.
    """

    def __init__(self, n: int, *, sols=None, arrays=None):
        self._n = int(n)
        self._sols = sols
        self._a = arrays
        if sols is not None:
            self.loaded = np.array([s is not None for s in sols], bool)
        else:
            self.loaded = arrays["count"] > 0

    @classmethod
    def of(cls, solutions) -> "PackingSolutions":
        """A sequence of DiskSolution or None (or a PackingSolutions, returned as is)."""
        if isinstance(solutions, PackingSolutions):
            return solutions
        sols = list(solutions)
        return cls(len(sols), sols=sols)

    def __len__(self) -> int:
        return self._n

    def __iter__(self):
        return (self[k] for k in range(self._n))

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(self._n)[k]]
        k = range(self._n)[k]
        if self._sols is not None:
            return self._sols[k]
        a = self._a
        if not a["count"][k]:
            return None
        lo, hi = a["ptr"][k], a["ptr"][k + 1]
        return DiskSolution(a["R"][k], a["modes"], a["E"], a["nu"], a["zk"][lo:hi],
                            a["Fk"][lo:hi], a["alpha"][k], a["beta"][k], a["body"][k],
                            a["beta_rot"][k], a["S"][k], a["T"][k])

    def take(self, rows) -> "PackingSolutions":
        """The solutions of disks ``rows`` (int indices or a boolean mask), in that order."""
        rows = np.asarray(rows)
        rows = np.flatnonzero(rows) if rows.dtype == bool else rows.astype(np.intp).ravel()
        if self._sols is not None:
            return PackingSolutions(rows.size, sols=[self._sols[k] for k in rows])
        a = self._a
        cnt = a["count"][rows]
        ptr = np.zeros(rows.size + 1, dtype=np.intp)
        np.cumsum(cnt, out=ptr[1:])
        src = np.repeat(a["ptr"][rows], cnt) + (np.arange(int(ptr[-1])) - np.repeat(ptr[:-1], cnt))
        out = {k: a[k] for k in _SCALARS}
        out.update({k: a[k][rows] for k in _PER_DISK})
        out.update({k: a[k][src] for k in _PER_LOAD})
        out.update(ptr=ptr, count=cnt)
        return PackingSolutions(rows.size, arrays=out)

    def principal_difference(self, disk, x, y) -> np.ndarray:
        """``sigma_1 - sigma_2`` [Pa] at points ``(x, y)`` (P,) [m], each relative to the centre
        of its disk ``disk`` (P,) (an index into this sequence); 0 in an unloaded disk."""
        disk = np.asarray(disk, dtype=np.intp)
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        out = np.zeros(x.shape)
        if self._sols is not None:
            # runs of equal disk index (render hands the points over disk by disk)
            cut = np.flatnonzero(np.diff(disk)) + 1
            for lo, hi in zip(np.r_[0, cut], np.r_[cut, disk.size]):
                sol = self._sols[disk[lo]] if hi > lo else None
                if sol is not None:
                    out[lo:hi] = sol.principal_difference(x[lo:hi], y[lo:hi])
            return out
        step = 1 << 19                    # points at a time: ~30 temporaries of 8 MB
        for s in range(0, x.size, step):
            d, px, py = disk[s:s + step], x[s:s + step], y[s:s + step]
            keep = np.flatnonzero(self._a["count"][d] > 0)
            if keep.size:
                sxx, syy, sxy = self._stress(d[keep], px[keep], py[keep])
                out[s:s + step][keep] = np.hypot(sxx - syy, 2 * sxy)
        return out

    def _stress(self, d, x, y):
        """(sxx, syy, sxy) [Pa] of the point-load fields: what ``DiskSolution.stress`` gives,
        the series, the Flamant fields and the body-force field, vectorised over disks."""
        a = self._a
        z = x + 1j * y
        zeta = z / a["R"][d]
        c1, c2, c3 = a["c1"], a["c2"], a["c3"]

        def horner(C):
            acc = np.zeros(zeta.shape, dtype=complex)
            for k in range(C.shape[1] - 1, -1, -1):
                acc = acc * zeta + C[d, k]
            return acc

        dphi, ddphi, dpsi = horner(c1), horner(c2), horner(c3)
        tr = 4 * dphi.real
        D = 2 * (np.conj(z) * ddphi + dpsi)
        sxx, syy, sxy = 0.5 * (tr - D.real), 0.5 * (tr + D.real), 0.5 * D.imag
        cnt, ptr = a["count"][d], a["ptr"][d]
        zx, zy, gx, gy = a["zkx"], a["zky"], a["gx"], a["gy"]
        idx = None
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(int(cnt.max(initial=0))):
                if idx is None and 2 * np.count_nonzero(cnt > k) >= cnt.size:
                    # most points' disks have a k-th load: a pass over every point, a disk
                    # without one repeating its last load with zero force (gathers only; no
                    # scatter, no compaction)
                    j = ptr + np.minimum(k, cnt - 1)
                    on = cnt > k
                    wx, wy = x - zx[j], y - zy[j]
                    r2 = wx * wx + wy * wy
                    f = np.where(on, (gx[j] * wx + gy[j] * wy) / (r2 * r2), 0.0)
                    fx = f * wx
                    sxx += fx * wx
                    sxy += fx * wy
                    syy += f * wy * wy
                    continue
                # the few points left: only those whose disk has a k-th load
                idx = np.flatnonzero(cnt > k) if idx is None else idx[cnt[idx] > k]
                j = ptr[idx] + k
                wx, wy = x[idx] - zx[j], y[idx] - zy[j]
                r2 = wx * wx + wy * wy
                f = (gx[j] * wx + gy[j] * wy) / (r2 * r2)
                sxx[idx] += f * wx * wx
                syy[idx] += f * wy * wy
                sxy[idx] += f * wx * wy
        b, beta = a["body"][d], a["beta_rot"][d]
        return sxx - b.real * x, syy - b.imag * y, sxy + 0.5 * beta * (x * x - y * y)


def _solve_point_loads(frame: PackingFrame, *, modes=None, youngs_modulus=None,
                       poisson_ratio=None) -> PackingSolutions:
    """Every disk of ``frame`` under its contacts as point loads, vectorised over the disks.

    The same solution, step for step, as :func:`~lammpsgran.elastic.disk.solve_disk` (point
    loads, ``balance="inertial"``) disk by disk: per disk the net force ``S`` and torque
    ``T`` of its loads; if either exceeds ``BALANCE_RTOL`` of the load scale, the d'Alembert
    body force ``-S / (pi R^2)`` and torque density ``2 T / (pi R^4)``; the rim traction the
    Flamant fields and the body force leave, ``(conj(A) - e^{i theta} conj(S)) / (2 pi R)``
    with ``A = sum_k e^{i alpha_k} conj(F_k)`` (minus the body-force rim traction), by FFT on
    the same grid; the Michell series from its Fourier coefficients.  Checked against the
    disk-by-disk solution in ``tests/elastic/test_run_stress_batch.py``."""
    from lammpsgran.elastic import disk as dk
    n = frame.ids.size
    con = frame.contacts
    M = dk._modes(modes, dk.POINT_MODES)
    Ng = dk._next_pow2(max(4 * M + 8, 64))
    E, nu = dk._material(youngs_modulus, poisson_ratio)
    if con and con["id1"].size:
        i = frame.index_of(con["id1"])
        j = frame.index_of(con["id2"])
        F = ((con["fnx"] + con["ftx"]) + 1j * (con["fny"] + con["fty"])) / frame.thickness
        dvec = (frame.x[j, 0] - frame.x[i, 0]) + 1j * (frame.x[j, 1] - frame.x[i, 1])
        e = dvec / np.abs(dvec)
        # loads of contact c: on i at e with F, on j at -e with -F; grouped by disk, each
        # disk's loads in contact order (contact_loads' order)
        owner = np.stack([i, j], axis=1).ravel()
        e = np.stack([e, -e], axis=1).ravel()
        F = np.stack([F, -F], axis=1).ravel()
        order = np.argsort(owner, kind="stable")
        owner, e, F = owner[order], e[order], F[order]
    else:
        owner = np.zeros(0, dtype=np.intp)
        e = F = np.zeros(0, dtype=complex)
    count = np.bincount(owner, minlength=n)
    ptr = np.zeros(n + 1, dtype=np.intp)
    np.cumsum(count, out=ptr[1:])
    R = np.asarray(frame.radius, dtype=float)
    ang = np.angle(e)
    e = np.exp(1j * ang)                     # as Load.angle carries it
    local = np.conj(e) * F                   # -normal + i tangential, as contact_loads has it
    force, tang = -local.real, local.imag
    F = (-force + 1j * tang) * e             # Load.vector
    zk = R[owner] * e

    def per_disk(v):
        return (np.bincount(owner, weights=v.real, minlength=n)
                + 1j * np.bincount(owner, weights=v.imag, minlength=n))

    S = per_disk(F)
    A = per_disk(e * np.conj(F))
    T = R * per_disk(np.conj(e) * F).imag
    scale = np.bincount(owner, weights=np.abs(force) + np.abs(tang), minlength=n)
    tol = dk.BALANCE_RTOL * np.maximum(scale, 1e-300)
    unbalanced = (np.abs(S) > tol) | (np.abs(T) > tol * R)
    body = np.where(unbalanced, -S / (np.pi * R ** 2), 0j)
    beta_rot = np.where(unbalanced, 2 * T / (np.pi * R ** 4), 0.0)
    theta = 2 * np.pi * np.arange(Ng) / Ng
    alpha = np.zeros((n, M + 2), dtype=complex)
    beta = np.zeros((n, M + 1), dtype=complex)
    for s in range(0, n, 8192):               # (8192, Ng) complex at a time
        sl = slice(s, min(n, s + 8192))
        r = R[sl, None]
        g = -((np.conj(A[sl, None]) - np.exp(1j * theta) * np.conj(S[sl, None]))
              / (2 * np.pi * r))
        xr, yr = r * np.cos(theta), r * np.sin(theta)
        g = g - dk._rim_g_from_cartesian(*dk._body_stress(xr, yr, body[sl, None],
                                                          beta_rot[sl, None]), theta)
        G = np.fft.fft(g, axis=-1) / Ng
        G[:, 1] = 0.0
        G[:, 0] = G[:, 0].real
        alpha[sl], beta[sl] = dk._series_from_traction(G, R[sl], M)
    # the coefficients the stress needs, divided by R once per disk, not once per pixel
    na, nb = np.arange(M + 2), np.arange(M + 1)
    last = max(2, int(np.max(np.nonzero(np.any(alpha != 0, axis=0))[0], initial=0)) + 1)
    c1 = (na * alpha)[:, 1:last] / R[:, None]
    c2 = (na * (na - 1) * alpha)[:, 2:max(last, 3)] / R[:, None] ** 2
    lastb = max(2, int(np.max(np.nonzero(np.any(beta != 0, axis=0))[0], initial=0)) + 1)
    c3 = (nb * beta)[:, 1:lastb] / R[:, None]
    return PackingSolutions(n, arrays={
        "R": R, "count": count, "ptr": ptr, "zk": zk, "Fk": F, "alpha": alpha, "beta": beta,
        # the Flamant fields' load points and -(2/pi) F, as real arrays (the stress loop's)
        "zkx": zk.real.copy(), "zky": zk.imag.copy(), "gx": -(2.0 / np.pi) * F.real,
        "gy": -(2.0 / np.pi) * F.imag,
        "body": body, "beta_rot": beta_rot, "S": S, "T": T, "c1": c1, "c2": c2, "c3": c3,
        "modes": M, "E": E, "nu": nu})


# ----------------------------------------------------------------------------- writing
def synthetic_packing(n: int = 2000, *, seed: int = 0, radius=(4e-3, 5e-3), force=0.05,
                      friction=0.3):
    """A dense random 2D packing of ``n`` bidisperse disks with contact forces (for benchmarks
    and tests; not a mechanical equilibrium).  Disks on a jittered triangular lattice, touching
    neighbours get normal forces ~ exponential(force) [N] and tangential forces up to
    ``friction`` times that.  Returns (x (n, 2), radius (n,), contacts (M, 8))."""
    rng = np.random.default_rng(seed)
    r = rng.choice(np.asarray(radius, dtype=float), n)
    a = 2 * max(radius) * 1.0
    cols = int(np.ceil(np.sqrt(n * 2 / np.sqrt(3))))
    k = np.arange(n)
    row, col = k // cols, k % cols
    x = np.c_[(col + 0.5 * (row % 2)) * a, row * a * np.sqrt(3) / 2]
    x += rng.normal(scale=0.02 * a, size=x.shape)
    from scipy.spatial import cKDTree
    pairs = cKDTree(x).query_pairs(a * 1.05, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[j] - x[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    nrm = d / dist[:, None]
    fn = rng.exponential(force, i.size)
    ft = friction * fn * rng.uniform(-1, 1, i.size)
    fvec = -fn[:, None] * nrm                    # repulsive: on id1, away from id2
    tvec = ft[:, None] * np.c_[-nrm[:, 1], nrm[:, 0]]
    contacts = np.c_[i + 1, j + 1, dist, fn, fvec, tvec]
    return x, r, contacts
