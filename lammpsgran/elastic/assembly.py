"""Several touching disks: equilibrium plus displacement continuity at the contacts.

The seed's three-disk example (section 3, figures 6-7): external tractions on the system,
unknown contact forces, and the condition that the two disks' material points at each contact
move together.  Unknowns: per contact ``c`` (disks ``i``, ``j``) a normal force ``N_c`` (pushing
into both) and a tangential force ``T_c`` (the load ``Load(alpha, N_c, width, T_c)`` on both
disks, ``alpha`` the polar angle of the contact seen from each disk: the force on ``j`` is minus
the force on ``i``); per disk a rigid motion ``(t_x, t_y, omega)``.  Equations: force and torque
balance of every disk (3 per disk) and continuity of both displacement components at every
contact (2 per contact)::

    u_i(P_c) + t_i + omega_i z_hat x (P_c - x_i) = u_j(P_c) + t_j + omega_j z_hat x (P_c - x_j)

with ``u_i`` the elastic displacement of disk ``i`` (the disk solution of :mod:`.disk`, linear
in its loads: built from unit-load solutions) and the rigid motion of disk 0 fixed.  Contacts are
Gaussian loads of angular width ``contact_width`` (a point load's displacement is log-infinite
at the load).  For a statically determinate contact network (the three-disk triangle with
friction) equilibrium alone fixes the forces and continuity fixes the rigid motions; for an
indeterminate one continuity also selects the forces.  Contacts are bonded (no slip), small
strain, and the geometry is the undeformed one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lammpsgran.elastic.disk import Load, solve_disk
from lammpsgran.elastic.errors import ElasticInputError, in_range, positive


@dataclass
class Assembly:
    """Result of :func:`solve_assembly`.

    centres (N, 2) [m], radii (N,) [m], contacts (C, 2) disk indices, normal (C,) and
    tangential (C,) contact forces [N/m], rigid (N, 3) rigid motions ``(t_x, t_y, omega)`` [m,
    m, rad], solutions: N DiskSolution, residual: max ``|equation residual|`` (relative).
    """

    centres: np.ndarray
    radii: np.ndarray
    contacts: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    rigid: np.ndarray
    solutions: list
    residual: float

    def contact_points(self) -> np.ndarray:
        """(C, 2) contact points [m] on the line of centres."""
        i, j = self.contacts[:, 0], self.contacts[:, 1]
        d = self.centres[j] - self.centres[i]
        return self.centres[i] + d * (self.radii[i] / np.hypot(d[:, 0], d[:, 1]))[:, None]

    def displacement(self, disk: int, x, y):
        """Total (elastic + rigid) displacement [m] of disk ``disk`` at global points."""
        cx, cy = self.centres[disk]
        ux, uy = self.solutions[disk].displacement(np.asarray(x) - cx, np.asarray(y) - cy)
        tx, ty, w = self.rigid[disk]
        return ux + tx - w * (np.asarray(y) - cy), uy + ty + w * (np.asarray(x) - cx)

    def continuity_gap(self) -> np.ndarray:
        """(C,) ``|u_i - u_j|`` [m] at the contact points (zero when continuity holds)."""
        P = self.contact_points()
        gaps = []
        for (i, j), p in zip(self.contacts, P):
            ui = np.array(self.displacement(i, p[0], p[1]))
            uj = np.array(self.displacement(j, p[0], p[1]))
            gaps.append(np.hypot(*(ui - uj)))
        return np.array(gaps)


def solve_assembly(centres, radii, contacts, external, *, contact_width=0.05,
                   youngs_modulus, poisson_ratio, modes=None) -> Assembly:
    """Static disks in contact under external rim loads.

    centres (N, 2) [m]; radii (N,) [m]; contacts: (C, 2) pairs of disk indices (touching: centre
    distance = R_i + R_j within 1e-6); external: list of ``(disk index, Load)`` per unit
    thickness [N/m], globally balanced; contact_width [rad] of the Gaussian contact loads;
    youngs_modulus [Pa], poisson_ratio (plane stress).  See module docstring.
    """
    X = np.asarray(centres, dtype=float).reshape(-1, 2)
    Rr = np.asarray(radii, dtype=float)
    N = X.shape[0]
    if Rr.shape != (N,) or np.any(Rr <= 0):
        raise ElasticInputError("radii", radii, f"{N} radii > 0 [m]")
    con = np.asarray(contacts, dtype=int).reshape(-1, 2)
    w = in_range("contact_width", contact_width, 0.0, 1.0, lo_open=True, unit="rad")
    E = positive("youngs_modulus", youngs_modulus, "Pa")
    nu = in_range("poisson_ratio", poisson_ratio, -1.0, 0.5, lo_open=True)
    C = con.shape[0]
    ang = np.zeros((C, 2))
    for c, (i, j) in enumerate(con):
        d = X[j] - X[i]
        dist = np.hypot(*d)
        if abs(dist - Rr[i] - Rr[j]) > 1e-6 * (Rr[i] + Rr[j]):
            raise ElasticInputError(f"contacts[{c}]", (int(i), int(j)),
                                    "pairs of touching disks (distance R_i + R_j)")
        ang[c] = np.arctan2(d[1], d[0]), np.arctan2(-d[1], -d[0])
    # contact points of every disk, in its own frame
    pts = [[] for _ in range(N)]
    slot = {}
    for c, (i, j) in enumerate(con):
        for side, disk in enumerate((i, j)):
            slot[(c, side)] = len(pts[disk])
            pts[disk].append(Rr[disk] * np.exp(1j * ang[c, side]))
    kw = dict(youngs_modulus=E, poisson_ratio=nu, balance="inertial", modes=modes)

    def response(disk, loads):
        sol = solve_disk(Rr[disk], loads, **kw)
        p = np.array(pts[disk]) if pts[disk] else np.zeros(0, complex)
        ux, uy = sol.displacement(p.real, p.imag)
        return sol.net_force, sol.net_torque, ux + 1j * uy

    nu_ = 2 * C + 3 * N
    A = np.zeros((3 * N + 2 * C + 3, nu_))
    rhs = np.zeros(A.shape[0])
    # displacement at contact points from unknowns and from external loads
    U = [np.zeros((len(pts[d]), nu_), complex) for d in range(N)]
    U0 = [np.zeros(len(pts[d]), complex) for d in range(N)]
    for c, (i, j) in enumerate(con):
        for side, disk in enumerate((i, j)):
            for k, unit in enumerate((Load(ang[c, side], 1.0, w), Load(ang[c, side], 0.0, w, 1.0))):
                F, T, u = response(disk, [unit])
                col = 2 * c + k
                A[3 * disk, col] += F.real
                A[3 * disk + 1, col] += F.imag
                A[3 * disk + 2, col] += T
                U[disk][:, col] += u
    for disk, ld in external:
        if not 0 <= disk < N or not isinstance(ld, Load):
            raise ElasticInputError("external", (disk, ld), f"(disk index in [0, {N - 1}], Load)")
        F, T, u = response(disk, [ld])
        rhs[3 * disk: 3 * disk + 3] -= (F.real, F.imag, T)
        U0[disk] += u
    # rigid motions: columns 2C + 3 d + (0, 1, 2)
    for d in range(N):
        base = 2 * C + 3 * d
        p = np.array(pts[d]) if pts[d] else np.zeros(0, complex)
        U[d][:, base] += 1.0
        U[d][:, base + 1] += 1j
        U[d][:, base + 2] += 1j * p                      # omega z_hat x r
    row = 3 * N
    for c, (i, j) in enumerate(con):
        di = U[i][slot[(c, 0)]] - U[j][slot[(c, 1)]]
        d0 = U0[i][slot[(c, 0)]] - U0[j][slot[(c, 1)]]
        A[row], rhs[row] = di.real, -d0.real
        A[row + 1], rhs[row + 1] = di.imag, -d0.imag
        row += 2
    for k in range(3):                                   # gauge: disk 0 does not move
        A[row + k, 2 * C + k] = 1.0
    scale_f = max(1e-300, max((abs(ld.force) + abs(ld.tangential) for _, ld in external),
                              default=1.0))
    # equilibrium rows in force units, continuity rows in lengths: weight them alike
    Wt = np.ones(A.shape[0])
    Wt[3 * N: 3 * N + 2 * C] = E / scale_f
    Wt[2:3 * N:3] /= Rr
    sol, *_ = np.linalg.lstsq(A * Wt[:, None], rhs * Wt, rcond=None)
    res = np.max(np.abs((A @ sol - rhs) * Wt)) / scale_f
    if res > 1e-6:
        raise ElasticInputError("external", "loads", "loads balanced over the whole assembly "
                                f"(equations left with relative residual {res:.3g})")
    Nf, Tf = sol[0:2 * C:2], sol[1:2 * C:2]
    rigid = sol[2 * C:].reshape(N, 3)
    sols = []
    for d in range(N):
        loads = [ld for dd, ld in external if dd == d]
        for c, (i, j) in enumerate(con):
            for side, disk in enumerate((i, j)):
                if disk == d:
                    loads.append(Load(ang[c, side], Nf[c], w, Tf[c]))
        sols.append(solve_disk(Rr[d], loads, **kw))
    return Assembly(X, Rr, con, Nf, Tf, rigid, sols, res)


def three_disks(radius=0.01, force=100.0, *, width=0.05, youngs_modulus=4e6,
                poisson_ratio=0.5, modes=None) -> Assembly:
    """The seed's three-disk example: three equal touching disks on a triangle, each pushed
    toward the centroid by an external Gaussian load ``force`` [N/m] of ``width`` [rad] at its
    outer pole.  By symmetry each contact carries ``force / sqrt(3)`` and no tangential force."""
    R = positive("radius", radius, "m")
    a = np.pi / 2 + 2 * np.pi / 3 * np.arange(3)              # disk directions from centroid
    rc = 2 * R / np.sqrt(3)                                   # centroid to centre
    X = rc * np.c_[np.cos(a), np.sin(a)]
    external = [(k, Load(a[k], force, width)) for k in range(3)]
    return solve_assembly(X, [R] * 3, [(0, 1), (1, 2), (2, 0)], external,
                          contact_width=width, youngs_modulus=youngs_modulus,
                          poisson_ratio=poisson_ratio, modes=modes)
