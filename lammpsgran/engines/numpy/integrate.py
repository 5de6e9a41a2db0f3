"""Time integration: velocity Verlet with rotation, in LAMMPS's order.

One step (``step(state, model) -> state``), as ``run`` does it with the deck's fixes:

1. ``initial_integrate``: free disks (``fix nve/sphere disc``, or ``fix nve`` for LJ)
   ``v += (dt/2) f/m``, ``x += dt v``, ``omega += (dt/2) torque / I`` with ``I = m r^2 / 2``;
   wheel disks are placed by ``fix move rotate`` at ``t = (step + 1) dt`` (exact rotation
   of their initial position, ``v = omega x (x - c)``, their spin set to the wheel's);
   wall disks never move.
2. neighbour list rebuilt if some disk moved more than half the skin since the last build.
3. forces: pair law, then ``fix gravity`` on free disks, then ``fix freeze`` zeroes the force
   and torque of wall disks (wheel disks keep theirs).
4. ``final_integrate``: free disks ``v += (dt/2) f/m``, ``omega += (dt/2) torque / I``.

State lives in a small dataclass; arrays are component-major ``(2, N)`` and disks are held
in an internal order -- free disks first, then walls, then wheel disks -- so that every
update is a contiguous slice.  ``Model.perm`` maps internal index -> System index.  For speed
the arrays of a state are updated in place; ``step`` returns the same object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lammpsgran.laws import ContactLaw
from lammpsgran.setup.system import FREE, WALL, WHEEL, System
from lammpsgran.engines.numpy import cells

DISC_INERTIA = 0.5     # fix nve/sphere disc: I = 0.5 m r^2
MY_2PI = 2.0 * math.pi


@dataclass
class Model:
    """Everything constant during a run (internal disk order, SI units)."""

    law: ContactLaw
    dt: float
    perm: np.ndarray           # (N,) internal index -> System index
    n_free: int
    n_wall: int
    radius: np.ndarray         # (N,)
    mass: np.ndarray           # (N,)
    frozen: np.ndarray         # (N,) bool -- WALL (fix freeze)
    fixed: np.ndarray          # (N,) bool -- not FREE (wall or wheel): pairs of two excluded
    dtfm: np.ndarray           # (N,) dt/2 / m
    dtirot: np.ndarray         # (N,) dt/2 / (I/(m r^2)) / (r^2 m)
    gacc: tuple[float, float]  # gravity acceleration applied to free disks [m/s^2]
    skin: float
    box: tuple[float, float, float, float]
    wheel_point: np.ndarray = field(default_factory=lambda: np.zeros(2))
    wheel_sign: float = 1.0
    wheel_rate: float = 0.0    # LAMMPS omega_rotate = 2 pi / period >= 0
    wheel_x0: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)))
    neg_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))   # -r: torque lever
    gforce: tuple = (0.0, 0.0)   # (2, n_free) m g of the free disks [N]
    wheel_reach: float = 0.0   # largest distance of a wheel disk from the wheel's centre [m]

    @property
    def n(self) -> int:
        return len(self.mass)

    @property
    def wheel(self) -> slice:
        return slice(self.n_free + self.n_wall, self.n)

    #: the law's ``touching`` capability (disks with a size and a spin; forces while they
    #: overlap), kept as a plain field: it is read several times a step
    touching: bool = True
    #: the law of the pairs of a free disk and a wall or wheel disk (``[walls.contact]``),
    #: or None: every pair has ``law`` (and the neighbour list is not split)
    wall_law: ContactLaw | None = None
    #: some law of this model takes torques about the middle of the overlap
    contact_lever: bool = False
    #: some law of this model needs the pairs' r_eff (``ContactLaw.curved``)
    curved: bool = False


@dataclass
class State:
    """Dynamic state (internal order, component-major)."""

    x: np.ndarray              # (2, N) [m]
    v: np.ndarray              # (2, N) [m/s]
    omega: np.ndarray          # (N,) [rad/s]
    f: np.ndarray              # (2, N) [N] after fixes (gravity, freeze)
    torque: np.ndarray         # (N,) [N m]
    step: int = 0
    nlist: cells.NeighborList | None = None
    x_build: np.ndarray | None = None      # positions at the last neighbour build
    pair_meff: np.ndarray | None = None    # (P,) per list pair
    pair_radsum: np.ndarray | None = None  # (P,)
    pair_reff: np.ndarray | None = None    # (P,) r_i r_j / (r_i + r_j) (curved laws only)
    pair_cut2: np.ndarray | None = None    # (P,) squared interaction range
    shear: np.ndarray | None = None        # (2, P) tangential history (cundall-strack)
    pair_energy: float = 0.0               # LJ energy at the last evaluation [J]
    rebuilds: int = 0
    rw: np.ndarray | None = None           # (N,) r * omega, scratch of a force evaluation
    ij: np.ndarray | None = None           # (2, P) the list's i and j stacked
    out: np.ndarray | None = None          # (3, P) scratch: fx, fy, tor of the contacts
    iout: np.ndarray | None = None         # (2, P) scratch: i, j of the contacts
    tmp: np.ndarray | None = None          # (3, N) scratch of a step
    free_views: tuple | None = None        # views of the free disks' slices, see free_slices
    # upper bound [m] on how far any disk has moved along x or y since the last neighbour
    # build, kept by step() (see _maybe_rebuild); inf = unknown, check exactly
    drift: float = math.inf
    drift_step: int = -1                   # the step the bound was last brought to


def make_model(system: System, law: ContactLaw, dt: float, gravity=(0.0, 0.0),
               skin: float | None = None, wall_law: ContactLaw | None = None
               ) -> tuple[Model, State]:
    """Internal model and initial state for ``system`` (which is not modified).  ``wall_law``:
    the law of free-disk/wall-disk pairs (``[walls.contact]``), None for ``law`` everywhere."""
    perm = np.argsort(system.role, kind="stable")
    role = system.role[perm]
    n_free = int(np.sum(role == FREE))
    n_wall = int(np.sum(role == WALL))
    radius = system.radius[perm].copy()
    mass = system.mass[perm].copy()
    dtf = 0.5 * dt
    dtfm = dtf / mass
    with np.errstate(divide="ignore"):
        dtirot = (dtf / DISC_INERTIA) / (radius * radius * mass)
    if skin is None:
        skin = default_skin(system, law)
    gx, gy = (float(gravity[0]), float(gravity[1]))
    g = math.hypot(gx, gy)
    # fix gravity <|g|> vector gx/|g| gy/|g| 0: acceleration magnitude * unit vector.
    gacc = (g * (gx / g), g * (gy / g)) if g > 0 else (0.0, 0.0)
    model = Model(law=law, dt=float(dt), perm=perm, n_free=n_free, n_wall=n_wall,
                  radius=radius, mass=mass, frozen=role == WALL, fixed=role != FREE,
                  dtfm=dtfm, dtirot=dtirot, gacc=gacc, skin=float(skin), box=system.box)
    model.neg_radius = -radius
    model.touching = bool(law.touching)
    model.wall_law = wall_law
    laws = (law,) if wall_law is None else (law, wall_law)
    model.contact_lever = any(getattr(lw, "contact_lever", False) for lw in laws)
    model.curved = any(lw.curved for lw in laws)
    model.gforce = (mass[:n_free] * gacc[0], mass[:n_free] * gacc[1])
    x = np.ascontiguousarray(system.x[perm].T)
    if n_free + n_wall < system.n:
        w = system.wheel_omega
        model.wheel_point = system.wheel_center.copy()
        model.wheel_sign = 1.0 if w >= 0 else -1.0
        if w != 0.0:
            period = MY_2PI / abs(w)            # the deck's `fix move rotate ... period`
            model.wheel_rate = MY_2PI / period  # LAMMPS: omega_rotate = MY_2PI / period
        model.wheel_x0 = x[:, model.wheel].copy()
        rel = model.wheel_x0 - model.wheel_point[:, None]
        model.wheel_reach = float(np.sqrt((rel * rel).sum(axis=0)).max())
    v = np.ascontiguousarray(system.v[perm].T)
    omega = system.omega[perm].copy()
    walls = slice(n_free, n_free + n_wall)
    v[:, walls] = 0.0          # walls rest (the deck gives them no velocity)
    omega[walls] = 0.0
    if not law.touching:
        omega[:] = 0.0         # LJ decks use atom_style atomic: no spin at all
    state = State(x=x, v=v, omega=omega, f=np.zeros((2, system.n)), torque=np.zeros(system.n))
    return model, state


def default_skin(system: System, law: ContactLaw) -> float:
    """Neighbour skin [m] when the caller gives none -- the deck's choice
    (:func:`lammpsgran.engines.lammps.deck.skin`): a quarter of the smallest free diameter (granular) or a
    tenth of the cutoff (LJ).  The skin changes the cost, never the trajectory."""
    if not law.touching:
        return 0.1 * law.cutoff
    free = system.radius[system.free]
    return 0.25 * 2.0 * float(free.min() if len(free) else system.radius.min())


# ------------------------------------------------------------------------ neighbours
def build_neighbors(state: State, model: Model) -> None:
    """Rebuild the neighbour list, carrying the tangential history of surviving pairs."""
    law = model.law
    # with a wall law the pairs with a wall or wheel disk go last (nl.first on), so that each
    # block of the list has one law; without one the list is what it always was
    split = model.fixed if model.wall_law is not None else None
    if model.touching:
        nl = cells.neighbor_pairs(state.x, model.skin, radius=model.radius, exclude=model.fixed,
                                  split=split)
    else:
        nl = cells.neighbor_pairs(state.x, law.cutoff + model.skin, exclude=model.fixed,
                                  split=split)
    i, j = nl.i, nl.j
    mi, mj = model.mass[i], model.mass[j]
    meff = mi * mj / (mi + mj)
    # fix freeze rule of the gran styles: a frozen partner is infinitely heavy.
    meff = np.where(model.frozen[i], mj, meff)
    meff = np.where(model.frozen[j], mi, meff)
    radsum = model.radius[i] + model.radius[j]
    if law.history or (model.wall_law is not None and model.wall_law.history):
        shear = np.zeros((2, len(nl)))
        if state.nlist is not None and len(state.nlist) and len(nl):
            old = state.nlist.key
            pos = np.minimum(np.searchsorted(old, nl.key), len(old) - 1)
            hit = old[pos] == nl.key
            shear[:, hit] = state.shear[:, pos[hit]]
        state.shear = shear
    state.nlist = nl
    # each its own contiguous (P,) array: a block takes them row by row, because a (2, b-a)
    # slice of a stacked (2, P) array is not contiguous and take() copies it whole first
    state.pair_radsum, state.pair_meff = radsum, meff
    if model.curved:        # r_eff = r_i r_j / (r_i + r_j), for laws of curvature (Hertz)
        state.pair_reff = model.radius[i] * model.radius[j] / radsum
    state.ij = np.vstack([i, j])
    state.out = None
    state.pair_cut2 = radsum * radsum if model.touching else \
        np.full(len(nl), law.cutoff * law.cutoff)
    state.x_build = state.x.copy()
    state.rebuilds += 1
    state.drift, state.drift_step = 0.0, state.step


def needs_rebuild(state: State, model: Model) -> bool:
    d = np.subtract(state.x, state.x_build, out=_scratch(state)[:2])
    np.multiply(d, d, out=d)
    if not d.shape[1]:
        return False
    return bool(np.add(d[0], d[1], out=d[0]).max() > 0.25 * model.skin**2)


def _maybe_rebuild(state: State, model: Model, moved: float) -> None:
    """Rebuild the list when :func:`needs_rebuild` says so, skipping that exact test while a
    cheap bound proves it false.  ``moved`` is the largest ``|dt v_x|`` or ``|dt v_y|`` the
    free disks just drifted by (``x += dt v``); wheel disks move along their circle by at
    most ``wheel_rate * wheel_reach * dt``.  Summed over the steps since the build, ``drift``
    bounds every disk's displacement per component, so ``|dx|^2 <= 2 drift^2``: while that
    is below the threshold no disk can have moved half the skin and the exact test (four
    passes over the positions) would say no.  The steps on which the list is rebuilt are
    therefore the exact test's, LAMMPS's, and the trajectory is the same bit for bit."""
    if state.drift_step == state.step - 1:
        reach = model.wheel_rate * model.wheel_reach * model.dt \
            if model.wheel.start < model.n else 0.0
        state.drift += max(moved, reach)
    elif state.x_build is not None and state.x.size:
        # positions changed outside step() (a checkpoint loaded, another integrator): the
        # bound starts afresh from the displacements themselves
        d = np.subtract(state.x, state.x_build, out=_scratch(state)[:2])
        state.drift = float(np.abs(d, out=d).max())
    else:
        state.drift = math.inf
    state.drift_step = state.step
    # 0.99: a margin for the rounding of the sums, far larger than it can be
    if 2.0 * state.drift * state.drift < 0.99 * 0.25 * model.skin ** 2:
        return
    if needs_rebuild(state, model):
        build_neighbors(state, model)


def _scratch(state: State) -> np.ndarray:
    """(3, N) buffer reused by every step: the per-atom updates then write into memory that
    is already in cache instead of fresh temporaries (measured -15% for those updates)."""
    if state.tmp is None or state.tmp.shape != (3, state.x.shape[1]):
        state.tmp = np.empty((3, state.x.shape[1]))
    return state.tmp


# ------------------------------------------------------------------------------ forces
@dataclass
class PairTerms:
    """The touching (or in-range) pairs of one force evaluation, all (M,) arrays."""

    c: np.ndarray          # indices into the neighbour list
    i: np.ndarray
    j: np.ndarray
    dx: np.ndarray         # x_i - x_j [m]
    dy: np.ndarray
    rsq: np.ndarray
    ccel: np.ndarray       # normal force / r (granular) or fpair (LJ) [N/m]
    fs1: np.ndarray        # tangential force on i [N] (zeros for LJ)
    fs2: np.ndarray
    fx: np.ndarray         # total pair force on i [N]
    fy: np.ndarray
    tor: np.ndarray | None = None   # (n x fs)_z [N]: torque on k is -(r_k - offset) * tor
    energy: np.ndarray | None = None
    #: how much shorter than the radius each lever is (pair granular's contact point at the
    #: middle of the overlap: delta/2), or None (the full radius)
    offset: np.ndarray | None = None


# The neighbour list is evaluated in blocks of at most this many pairs, so that the
# temporaries of a force evaluation stay in the processor's cache (2 MB of L2 per core here).
# Measured at 100,000 disks (274,000 list pairs), evaluation only, ns per atom-step: blocks of
# 4096 / 8192 / 16384 / 32768 / 65536 pairs -> 106 / 98 / 94 / 101 / 114; smaller blocks lose
# to the fixed cost of ~60 NumPy calls per block.
CHUNK = 16384
# Gathers use mode="clip": the indices are always in range, and skipping numpy's bounds check
# makes each gather ~35% faster (measured); it never changes a value.
CLIP = "clip"


def _blocks(p: int, start: int = 0):
    """Blocks ``(a, b)`` of at most :data:`CHUNK` pairs over ``start:start + p``."""
    n = max(1, -(-p // CHUNK))
    size = max(1, -(-p // n))
    return [(start + a, start + min(a + size, p)) for a in range(0, p, size)] or \
        [(start, start)]


def _law_blocks(state: State, model: Model, law: ContactLaw | None = None):
    """``(law, a, b)``: the blocks of the neighbour list with the law each is evaluated with
    -- the grains' law, then (``[walls.contact]``) the walls' law on the tail of the list
    that holds the pairs with a wall or wheel disk (:attr:`cells.NeighborList.first`).
    ``law`` given: that law on every block."""
    p = len(state.nlist)
    if model.wall_law is None or law is not None:
        return [(law or model.law, a, b) for a, b in _blocks(p)]
    first = state.nlist.first
    out = [(model.law, a, b) for a, b in _blocks(first)] if first else []
    if p > first:
        out += [(model.wall_law, a, b) for a, b in _blocks(p - first, first)]
    return out or [(model.law, 0, 0)]


def _block_terms(state: State, model: Model, law: ContactLaw, a: int, b: int,
                 update_history: bool, energy: bool, out: np.ndarray | None = None,
                 iout: np.ndarray | None = None) -> list:
    """The law on the touching pairs among neighbour-list pairs ``a:b``: the fields of
    :class:`PairTerms` (c, i, j, dx, dy, rsq, ccel, fs1, fs2, fx, fy, tor, energy) and, for
    Cundall-Strack, the new history (2, M).  ``out`` (3, >= M), if given, receives fx, fy,
    tor (granular laws), and ``iout`` (2, >= M) intp, if given, i and j (the returned i
    and j are then views of it)."""
    # Each array is gathered for both components at once ((2, N).take(..., axis=1)), and the
    # touching pairs kept with one take per stacked array: half the NumPy calls of gathering
    # component by component, which is most of what a small system's step costs.
    pij = state.ij[:, a:b]
    x = state.x
    g = x.take(pij[0], axis=1, mode=CLIP)
    d = x.take(pij[1], axis=1, mode=CLIP)
    g -= d                                            # dx, dy
    np.multiply(g, g, out=d)
    rsq_all = d[0]
    rsq_all += d[1]                                   # rsq = dx dx + dy dy
    # (flatnonzero then take(mode="clip") is ~1.7x faster than compress, measured.)
    # (.nonzero()[0] is np.flatnonzero without its two Python wrappers.)
    cm = np.less(rsq_all, state.pair_cut2[a:b]).nonzero()[0]
    gc = g.take(cm, axis=1, mode=CLIP)
    dx, dy = gc
    rsq = rsq_all.take(cm, mode=CLIP)
    if iout is None:
        ci, cj = pij.take(cm, axis=1, mode=CLIP)
    else:           # row by row: take(out=) wants a contiguous destination
        ci = pij[0].take(cm, mode=CLIP, out=iout[0, :len(cm)])
        cj = pij[1].take(cm, mode=CLIP, out=iout[1, :len(cm)])
    # the list indices of the contacts: only history laws and callers that ask for
    # every field need them (the shift costs a pass over the contacts); None otherwise
    cc = (cm + a if a else cm) if iout is None or law.history else None
    if not law.touching:
        fpair, e = law.central_force(rsq, energy)
        z = np.zeros(len(rsq))
        return [cc, ci, cj, dx, dy, rsq, fpair, z, z, dx * fpair, dy * fpair, None, e, None,
                None]
    # row by row: a (2, b - a) slice of the (2, P) array is not contiguous, and take()
    # would copy it whole first (measured: 2.4x the cost of the two row takes)
    radsum = state.pair_radsum[a:b].take(cm, mode=CLIP)
    meff = state.pair_meff[a:b].take(cm, mode=CLIP)
    vr = state.v.take(ci, axis=1, mode=CLIP)
    vr -= state.v.take(cj, axis=1, mode=CLIP)
    rw = state.rw
    wsum = rw.take(ci, mode=CLIP)
    wsum += rw.take(cj, mode=CLIP)
    # radsum, vr and wsum are this block's own: the kinematics may overwrite them
    r_eff = state.pair_reff[a:b].take(cm, mode=CLIP) if law.curved else None
    k = law.contact_kinematics(gc, rsq, radsum, vr, wsum, meff, r_eff)
    history = state.shear.take(cc, axis=1, mode=CLIP) if law.history else None
    ccel, fs1, fs2, new = law.pair_force(k, history, model.dt, update_history)
    shear = None if new is None else np.asarray(new)     # (2, M); a law may return it so
    m = len(rsq)
    rows = 4 if model.contact_lever else 3
    buf = (np.empty((rows, m)) if out is None else out)[:, :m]
    fx, fy, tor = buf[:3]
    np.multiply(dx, ccel, out=fx)
    fx += fs1
    np.multiply(dy, ccel, out=fy)
    fy += fs2
    offset = None
    if law.contact_lever:     # torques about the middle of the overlap (pair granular)
        tq, off = law.pair_torque(k, fs1 if out is None else fs1.copy(), fs2)
        tor[...] = tq
        offset = buf[3]
        offset[...] = off
    else:
        np.multiply(dx, fs2, out=tor)
        if out is None:
            tor -= dy * fs1
        else:           # only fx, fy, tor are wanted: fs1 is free to hold dy fs1
            tor -= np.multiply(fs1, dy, out=fs1)
        tor *= k.rinv
        if rows == 4:   # another law of this model shortens its levers; this one does not
            buf[3] = 0.0
            offset = buf[3]
    return [cc, ci, cj, dx, dy, rsq, ccel, fs1, fs2, fx, fy, tor, None, shear, offset]


def _evaluate(state: State, model: Model, law: ContactLaw | None, update_history: bool,
              energy: bool, fields) -> list:
    """Run the law block by block (each block with its own law, :func:`_law_blocks`; ``law``
    None: the model's); return the requested PairTerms fields (concatenated over blocks).
    Cundall-Strack history is stored block by block: each block owns its slice of the
    neighbour list, whose pairs that do not touch lose their history (LAMMPS unsets them)."""
    if model.touching:
        state.rw = model.radius * state.omega
    # compute_forces wants only (i, j, fx, fy, tor): the blocks write fx, fy, tor straight
    # into one (3, P) buffer, so nothing but i and j is concatenated afterwards (at 100,000
    # disks the concatenation cost 6 ns per atom-step).
    direct = model.touching and tuple(fields) == _FORCE_FIELDS
    rows = 4 if model.contact_lever else 3
    if direct and (state.out is None or state.out.shape[1] < len(state.nlist)
                   or state.out.shape[0] != rows):
        state.out = np.empty((rows, len(state.nlist)))
        state.iout = np.empty((2, len(state.nlist)), np.intp)
    parts, m = [], 0
    for blaw, a, b in _law_blocks(state, model, law):
        # a dump's evaluation ("single") keeps its history changes only for a law whose
        # LAMMPS single() writes them (pair granular's Coulomb rescale, ContactLaw.
        # dump_writes_history); for the others it is an evaluation that keeps nothing
        upd = update_history
        if upd == "single" and not blaw.dump_writes_history:
            upd = False
        t = _block_terms(state, model, blaw, a, b, upd, energy,
                         out=state.out[:, m:] if direct else None,
                         iout=state.iout[:, m:] if direct else None)
        if blaw.history and upd:
            state.shear[:, a:b] = 0.0
            # row by row: a 1-D integer-index assignment is ~5x faster than the 2-D
            # shear[:, c] = new (and ~3x faster than put), measured on 9,400 contacts
            state.shear[0][t[0]] = t[13][0]
            state.shear[1][t[0]] = t[13][1]
        m += len(t[5])
        parts.append([t[k] for k in fields])
    if len(parts) == 1:
        return parts[0]
    if direct:     # the blocks wrote their contacts one after another into the buffers
        fx, fy, tor = state.out[:3, :m]
        offset = state.out[3, :m] if model.contact_lever else None
        return [state.iout[0, :m], state.iout[1, :m], fx, fy, tor, None, offset]
    return [None if parts[0][k] is None else np.concatenate([p[k] for p in parts])
            for k in range(len(fields))]


_FORCE_FIELDS = (1, 2, 9, 10, 11, 12, 14)     # i, j, fx, fy, tor, energy, lever offset


def pair_terms(state: State, model: Model, *, update_history: bool, energy: bool = False,
               law: ContactLaw | None = None) -> PairTerms:
    """Evaluate the contact law on every touching pair of the current neighbour list.

    ``update_history`` False: the tangential history is neither advanced nor stored (an
    evaluation); ``"single"``: LAMMPS's dump-time ``single()`` (``compute pair/local``),
    which for pair granular's history models keeps the Coulomb rescale of a sliding
    contact's history (:attr:`~lammpsgran.laws.ContactLaw.dump_writes_history`);
    ``"setup"``: a run's setup evaluation (not advanced, rescale kept).
    """
    f = _evaluate(state, model, law, update_history, energy, (*range(13), 14))
    return PairTerms(*f[:13], offset=f[13])


def compute_forces(state: State, model: Model, *, setup: bool = False,
                   energy: bool = False) -> None:
    """Pair forces and torques, then gravity on free disks and the freeze of wall disks."""
    # only what the accumulation needs is gathered from the blocks: i, j, fx, fy, tor, energy
    # a run's setup keeps the history's Coulomb rescale but does not advance it (see
    # CundallStrack.pair_force): "setup", not False
    i, j, fx, fy, tor, e, offset = _evaluate(state, model, None, "setup" if setup else True,
                                             energy, _FORCE_FIELDS)
    accumulate(state, model, i, j, fx, fy, tor, e if energy else None, offset)


def accumulate(state: State, model: Model, i, j, fx, fy, tor, e=None, offset=None) -> None:
    """Per-contact forces (on ``i``, minus on ``j``) and torques summed into ``state.f`` and
    ``state.torque``, then gravity on the free disks and the freeze of the wall disks; ``e``
    (per-contact energies, or None) sets ``state.pair_energy``.  The torque on disk ``k`` of
    a contact is ``-r_k tor`` (the full radius as lever, the stock styles') plus ``offset
    tor`` where a law's lever is shorter (``offset``, or None).  The one assembly of forces
    for every integrator."""
    n = model.n
    if model.touching:
        np.add(np.bincount(i, tor, n), np.bincount(j, tor, n), out=state.torque)
        state.torque *= model.neg_radius
        if offset is not None:
            lever = np.multiply(offset, tor)
            state.torque += np.bincount(i, lever, n)
            state.torque += np.bincount(j, lever, n)
    np.subtract(np.bincount(i, fx, n), np.bincount(j, fx, n), out=state.f[0])
    np.subtract(np.bincount(i, fy, n), np.bincount(j, fy, n), out=state.f[1])
    nf = model.n_free
    if model.gacc != (0.0, 0.0):
        state.f[0, :nf] += model.gforce[0]
        state.f[1, :nf] += model.gforce[1]
    if model.touching:
        # fix freeze (granular decks only: LJ walls are simply not integrated, and their
        # forces stay in the dump).
        frozen = slice(nf, nf + model.n_wall)
        state.f[:, frozen] = 0.0
        state.torque[frozen] = 0.0
    if e is not None:
        state.pair_energy = float(e.sum())


# ---------------------------------------------------------------------------- stepping
def place_wheel(state: State, model: Model, step: int) -> None:
    """``fix move rotate``: wheel disks at time ``step * dt`` (exact rotation of x0)."""
    w = model.wheel
    if w.start == w.stop:
        return
    arg = model.wheel_rate * (step * model.dt)
    cosine, sine = math.cos(arg), math.sin(arg)
    s = model.wheel_sign
    a0 = model.wheel_x0[0] - model.wheel_point[0]
    a1 = model.wheel_x0[1] - model.wheel_point[1]
    disp0 = a0 * cosine + (-(s * a1)) * sine      # b = runit x a = (-s a1, s a0)
    disp1 = a1 * cosine + (s * a0) * sine
    state.x[0, w] = model.wheel_point[0] + disp0
    state.x[1, w] = model.wheel_point[1] + disp1
    state.v[0, w] = model.wheel_rate * (-(s * disp1))
    state.v[1, w] = model.wheel_rate * (s * disp0)
    if model.touching:       # atom_style atomic (LJ) carries no spin
        state.omega[w] = model.wheel_rate * s


def setup(state: State, model: Model) -> PairTerms:
    """LAMMPS ``run`` setup: neighbour list and the step-0 forces (history not advanced)."""
    build_neighbors(state, model)
    return compute_forces(state, model, setup=True, energy=True)


def step(state: State, model: Model, *, energy: bool = False) -> State:
    """Advance one timestep (velocity Verlet, LAMMPS order); returns ``state``."""
    v, f, x, omega, torque, dtfm, dtirot, t2, t1 = free_slices(state, model)
    # The first half kick scales f and torque in place: compute_forces overwrites both
    # before anything reads them again, and an update in place streams one array less.
    f *= dtfm
    v += f                                                    # v += dt/2 f/m
    np.add(x, np.multiply(model.dt, v, out=t2), out=x)        # x += dt v
    # the largest move of a free disk along x or y this step (for _maybe_rebuild)
    moved = float(np.abs(t2, out=t2).max()) if t2.size else 0.0
    if model.touching:
        torque *= dtirot
        omega += torque
    state.step += 1
    place_wheel(state, model, state.step)
    _maybe_rebuild(state, model, moved)
    compute_forces(state, model, energy=energy)
    np.add(v, np.multiply(dtfm, f, out=t2), out=v)
    if model.touching:
        np.add(omega, np.multiply(dtirot, torque, out=t1), out=omega)
    return state


def free_slices(state: State, model: Model) -> tuple:
    """The free disks' slices ``(v, f, x, omega, torque, dtfm, dtirot)`` and two scratch
    slices, made once and kept: slicing them afresh every step cost ~4 us per step (3 ns per
    atom-step at 1,000 disks, measured).  Remade if an array of the state was replaced."""
    fv = state.free_views
    if fv is None or fv[0].base is not state.v or fv[1].base is not state.f \
            or fv[2].base is not state.x or fv[3].base is not state.omega \
            or fv[4].base is not state.torque or fv[7].base is not _scratch(state):
        nf = model.n_free
        tmp = _scratch(state)
        fv = state.free_views = (state.v[:, :nf], state.f[:, :nf], state.x[:, :nf],
                                 state.omega[:nf], state.torque[:nf], model.dtfm[:nf],
                                 model.dtirot[:nf], tmp[:2, :nf], tmp[2, :nf])
    return fv
