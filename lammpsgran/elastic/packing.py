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

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lammpsgran.elastic.disk import Load, solve_disk
from lammpsgran.elastic.errors import ElasticInputError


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


def _frames(path: Path):
    """Yield (step, box, header columns, rows (n, k) float) of a LAMMPS text dump."""
    with open(path) as fh:
        lines = fh.read().split("\n")
    i, n = 0, len(lines)
    while i < n:
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        step = int(lines[i + 1])
        count = int(lines[i + 3])
        box = [tuple(float(v) for v in lines[i + 5 + k].split()[:2]) for k in range(3)]
        cols = lines[i + 8].split()[2:]
        body = lines[i + 9: i + 9 + count]
        rows = (np.loadtxt(body, ndmin=2) if count else np.zeros((0, len(cols))))
        yield step, (box[0][0], box[0][1], box[1][0], box[1][1]), cols, rows
        i += 9 + count


def _thickness(rundir: Path) -> float:
    import tomllib
    p = rundir / "scene.toml"
    if not p.exists():
        raise ElasticInputError("RUNDIR", str(rundir), "a run directory with scene.toml")
    with open(p, "rb") as fh:
        scene = tomllib.load(fh)
    try:
        return float(scene["particles"]["thickness"])
    except KeyError:
        raise ElasticInputError("scene.toml particles.thickness", None, "a thickness > 0 [m]")


def read_frame(rundir, frame: int = -1) -> PackingFrame:
    """Read frame ``frame`` (0-based, negative from the end) of ``traj.dump`` and the
    ``contacts.dump`` frame at the same step.  Small and replaceable by ``lammpsgran.rundir``.
    """
    rundir = Path(rundir)
    for name in ("traj.dump", "contacts.dump"):
        if not (rundir / name).exists():
            raise ElasticInputError("RUNDIR", str(rundir), f"a run directory with {name}")
    thickness = _thickness(rundir)
    traj = list(_frames(rundir / "traj.dump"))
    if not traj:
        raise ElasticInputError("RUNDIR", str(rundir), "a traj.dump with at least one frame")
    if not -len(traj) <= frame < len(traj):
        raise ElasticInputError("frame", frame, f"an index in [{-len(traj)}, {len(traj) - 1}]")
    step, box, cols, rows = traj[frame]
    c = {name: rows[:, k] for k, name in enumerate(cols)}
    order = np.argsort(c["id"])
    get = lambda k, d=0.0: c[k][order] if k in c else np.full(order.size, d)  # noqa: E731
    out = PackingFrame(step, box, get("id").astype(int), np.c_[get("x"), get("y")],
                       get("radius"), get("mass"), np.c_[get("vx"), get("vy")], get("omegaz"),
                       thickness)
    out.wall = np.zeros(order.size, bool)
    try:
        types = json.loads((rundir / "manifest.json").read_text()).get("types", [])
        walls = [t["type"] for t in types if t.get("role") in ("wall", "wheel")]
        out.wall = np.isin(get("type").astype(int), walls)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass                                   # no roles known: every disk is rendered
    for cstep, _, ccols, crows in _frames(rundir / "contacts.dump"):
        if cstep != step:
            continue
        cc = {name: crows[:, k] for k, name in enumerate(ccols)}
        m = crows.shape[0]
        con = {k: cc.get(k, np.zeros(m)) for k in ("dist", "fn", "fnx", "fny", "ftx", "fty")}
        con["id1"] = cc["id1"].astype(int)
        con["id2"] = cc["id2"].astype(int)
        touching = (con["fn"] != 0) | (con["ftx"] != 0) | (con["fty"] != 0)
        out.contacts = {k: v[touching] for k, v in con.items()}
        break
    else:
        raise ElasticInputError("frame", frame, f"a step present in contacts.dump (step {step})")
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
def write_rundir(path, x, radius, contacts, *, thickness, mass=None, step=0, dt=1e-5,
                 types=None, roles=None):
    """Write a minimal run directory (for tests and benchmarks): scene.toml, manifest.json,
    one-frame traj.dump and contacts.dump.  contacts: (M, 8) array ``id1 id2 dist fn fnx fny
    ftx fty`` with 1-based atom ids; types: (N,) atom types (default 1); roles: {type: role}
    listed in the manifest (e.g. ``{1: "free", 2: "wall"}``)."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    x = np.asarray(x, dtype=float)
    radius = np.asarray(radius, dtype=float)
    n = radius.size
    mass = np.full(n, 1e-3) if mass is None else np.asarray(mass, dtype=float)
    lo, hi = (x - radius[:, None]).min(0), (x + radius[:, None]).max(0)
    box = f"{lo[0]:.16e} {hi[0]:.16e}\n{lo[1]:.16e} {hi[1]:.16e}\n-5.0e-01 5.0e-01\n"
    (path / "scene.toml").write_text(f"[particles]\nthickness = {thickness!r}\n")
    manifest = {"engine": "synthetic", "dt": dt, "steps": step}
    if roles:
        manifest["types"] = [{"type": int(k), "role": v} for k, v in roles.items()]
    (path / "manifest.json").write_text(json.dumps(manifest))
    types = np.ones(n) if types is None else np.asarray(types, dtype=float)
    rows = np.c_[np.arange(1, n + 1), types, x, np.zeros((n, 4)), np.zeros(n), radius,
                 mass, np.zeros((n, 2))]
    with open(path / "traj.dump", "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff pp\n"
                 f"{box}ITEM: ATOMS id type x y z vx vy vz omegaz radius mass fx fy\n")
        np.savetxt(fh, rows, fmt=["%d", "%d"] + ["%.16e"] * 11)
    contacts = np.asarray(contacts, dtype=float).reshape(-1, 8)
    with open(path / "contacts.dump", "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{contacts.shape[0]}\n"
                 f"ITEM: BOX BOUNDS ff ff pp\n{box}ITEM: ENTRIES id1 id2 dist fn fnx fny ftx fty\n")
        np.savetxt(fh, contacts, fmt=["%d", "%d"] + ["%.16e"] * 6)
    return path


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
