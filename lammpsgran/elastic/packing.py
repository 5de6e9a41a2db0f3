"""Stresses in every disk of a packing, from a run directory's contact forces.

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

from lammpsgran.elastic.disk import Load, solve_disk
from lammpsgran.elastic.errors import ElasticInputError
from lammpsgran.rundir.synthetic import write_rundir  # noqa: F401  (used by synthetic_packing)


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
    from lammpsgran.rundir.format import CONTACTS, MANIFEST, SCENE, TRAJ, dump_file
    from lammpsgran.rundir.reader import Run
    rundir = Path(rundir)
    for name in (TRAJ, CONTACTS, SCENE, MANIFEST):
        path = dump_file(rundir, name) if name in (TRAJ, CONTACTS) else rundir / name
        if not path.exists():
            raise ElasticInputError("RUNDIR", str(rundir), f"a run directory with {name}")
    run = Run(rundir)
    try:
        thickness = float(run.scene["particles"]["thickness"])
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
                  poisson_ratio=None):
    """A :class:`~lammpsgran.elastic.disk.DiskSolution` (or None: no contact) for every disk,
    in id order, with ``balance="inertial"`` (see module docstring)."""
    sols = []
    for R, loads in zip(frame.radius, contact_loads(frame, width=width)):
        if not loads:
            sols.append(None)
            continue
        sols.append(solve_disk(R, loads, modes=modes, youngs_modulus=youngs_modulus,
                               poisson_ratio=poisson_ratio, balance="inertial"))
    return sols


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
