"""Walls of ghost disks and packing generation: a :class:`Scene` becomes a :class:`System`.

Walls (seed report 2.3.2).  Ghost disks sit *outside* the domain, tangent to its boundary, so
the free region is exactly the domain: a box's wall-disk centres lie on the rectangle
``[-r_w, W + r_w] x [-r_w, H + r_w]``, an annulus's on the circles ``R_in - r_w`` (the inner
wheel) and ``R_out + r_w``.  Neighbouring wall disks are ``spacing * d_w`` apart (centre to
centre, rounded down so that a side holds a whole number of them): ``gap`` (1.75) leaves
holes of ``0.75 d_w`` through which a fast soft disk can squeeze, ``tangent`` (1) closes the
wall, ``overlap`` (0.5) makes it smoother and stiffer.

How wall disks enter the contact law: frozen wall disks are infinitely massive (LAMMPS
``fix freeze`` rule), so a free disk of mass ``m`` meets a wall with ``m_eff = m``; the
rotating wheel's disks are moved, not frozen, and keep their own mass (``m_eff = m m_w /
(m + m_w)``).  See :mod:`lammpsgran.setup.system`.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.errors import SceneError
from lammpsgran.scene.model import Scene
from lammpsgran.scene.schema.limits import HEX_PACKING
from lammpsgran.setup.walls import box_wall, ring, simulation_box
from lammpsgran.setup.system import FREE, WALL, WHEEL, System

# --------------------------------------------------------------------------- packing
# How a packing is made, and why it scales.  Disk centres start at uniformly random points
# (an amorphous start: a lattice start is faster but leaves a crystal, and the jamming and
# shear-band physics of a Couette cell needs a disordered packing); then the harmonic overlap
# energy  E = sum_pairs max(0, r_i + r_j - d_ij)^2 / 2  is minimised by FIRE (Bitzek et al.,
# PRL 97, 170201, 2006) with the disks confined to the domain.  Every step costs O(N): pairs
# come from a Verlet list (reach r_i + r_j + skin) built over a linked-cell grid and rebuilt
# only when a disk has moved half the skin, forces are gathered with bincount, and nothing
# is ever N x N.  The number of FIRE steps depends on how close the packing fraction is to
# jamming, not on N (measured: ~250 at 0.80, ~500 at 0.82, bidisperse 0.0074/0.0089 m;
# bench/bench_scale.py), so the whole packing is O(N).  The FIRE constants were tuned on
# those scenes: a maximum step of 0.5 (in units where a unit overlap pushes with unit force
# on a unit mass) needs 2.5x fewer steps than 1.0.
ALGORITHM = "random-fire-cells/1"   # part of the cache key: change it when packings change
MAX_OVERLAP = 0.01      # of the smallest diameter, after packing generation
TARGET_OVERLAP = 0.5 * MAX_OVERLAP   # what relaxation aims for (the limit is then kept)
# A scene with a settled start (run.settle, see settled_start) relaxes much further: a sheared
# run must not start by releasing the packing's overlaps (their spring energy, up to
# TARGET_OVERLAP of a diameter per contact, exceeds the kinetic energy of the sheared flow).
# Measured on the couette cell (992 disks): 445 FIRE steps at 0.74 and 837 at 0.80 instead
# of 226 and 401, a fraction of a second; near jamming (0.82) FIRE stalls at ~2e-3 d with
# the overlaps nearly balanced, and the settling stage of the run does the rest.
SETTLED_TARGET_OVERLAP = 1e-5
# Near and above jamming random starts stall with overlaps over the limit (0.83 in the couette
# cell: 1.5%).  There the packing is compressed in place instead (the O'Hern et al., PRE 68,
# 011306 (2003) protocol, quasi-statically): the scene's disks, shrunk to COMPRESS_SPAN
# below the packing fraction, are placed at random and relaxed; then they grow in steps of
# COMPRESS_STEP, each relaxed by FIRE from the last to force balance (the stall rule
# COMPRESS_STALL, not the random starts' quicker one), and of COMPRESS_FINE once a step
# leaves overlaps.  Measured on the
# couette cell (992-1030 disks, seeds 3-5): the packing stays overlap-free (below the settled
# target 1e-5 d) up to its frictionless jamming point, 0.823-0.826 -- below the bulk 2D
# value (~0.84): the walls' layers hold fewer disks -- and above it keeps the force-balanced
# overlaps that the geometry requires, growing with phi - phi_J (largest 0.3% of the smallest
# diameter at 0.825, 1.0% at 0.830; mean 0.2% at 0.830).  The limit MAX_OVERLAP applies as
# to random starts, so the densest couette packing is ~0.830.  Random starts come first, so
# every packing they reach is unchanged (and its cache entry with it).
COMPRESS_SPAN = 0.03
COMPRESS_STEP = 0.002
COMPRESS_FINE = 0.0005
COMPRESS_STALL = (5000, 0.99)        # FIRE's stall rule once jamming is near: to force balance
COMPRESS_MAX_STEPS = 200000          # FIRE steps per compression step
COMPRESS_STREAM = 1000               # the random stream of the compression's start
PROGRESS_MIN_DISKS = 5000            # a progress bar on stderr from this many disks on
MAX_STEPS = 20000                    # FIRE steps per attempt, whatever N
STALL_WINDOW = 500                   # steps over which the largest overlap must fall by
STALL_FACTOR = 0.9                   # ... at least 10%, or the attempt has jammed
SKIN = 0.8                           # Verlet skin, in units of the smallest radius (0.4 and
                                     # 1.2 were measured 1.4x and 1.05x slower)
# Peak memory of generate_packing per disk (tracemalloc, 20k-100k disks: ~0.9 kB; packing
# fraction 0.82 bidisperse), with a margin of 2 for allocator slack and denser candidates.
BYTES_PER_DISK = 2000
BYTES_FIXED = 50e6
_FIRE = {"dt0": 0.1, "dt_max": 0.5, "n_min": 2, "f_inc": 1.1, "f_dec": 0.5, "alpha0": 0.1,
         "f_alpha": 0.99}
_HALF_STENCIL = ((1, -1), (1, 0), (1, 1), (0, 1))


def _count_key(scene: Scene) -> tuple[str, object]:
    p = scene.particles
    if p.packing_fraction:
        return "particles.packing_fraction", p.packing_fraction
    return "particles.count", p.count


def packing_size(scene: Scene) -> int:
    """Number of free disks the scene's ``count`` or ``packing_fraction`` asks for."""
    p = scene.particles
    if p.packing_fraction:
        mean_area = sum(f * math.pi * (0.5 * d) ** 2 for f, d in zip(p.fractions, p.diameters))
        return int(round(p.packing_fraction * scene.domain.area / mean_area))
    return int(p.count)


def memory_estimate(n: int) -> float:
    """Peak bytes :func:`generate_packing` needs for ``n`` disks (measured, with a margin)."""
    return BYTES_FIXED + BYTES_PER_DISK * float(n)


def available_memory() -> float | None:
    """``MemAvailable`` of ``/proc/meminfo`` [bytes], or None where there is none."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        return None
    return None


def check_memory(scene: Scene, n: int) -> None:
    """Refuse, before allocating anything, a packing that would not fit in memory."""
    need, have = memory_estimate(n), available_memory()
    if have is not None and need > have:
        key, val = _count_key(scene)
        raise SceneError(key, val, f"asks for {n:,} disks; packing them needs about "
                         f"{need / 1e9:.1f} GB and this machine has {have / 1e9:.1f} GB "
                         "available (/proc/meminfo MemAvailable); ask for fewer disks or "
                         "generate the packing on a larger machine")


def _species_radii(scene: Scene, rng: np.random.Generator) -> np.ndarray:
    p = scene.particles
    n = packing_size(scene)
    counts = [int(round(n * f)) for f in p.fractions]
    counts[int(np.argmax(p.fractions))] += n - sum(counts)
    radii = np.concatenate([np.full(c, 0.5 * d) for c, d in zip(counts, p.diameters)])
    rng.shuffle(radii)
    return radii


def _random_points(n: int, r: np.ndarray, scene: Scene, rng) -> np.ndarray:
    dom = scene.domain
    if dom.shape == "annulus":
        lo, hi = dom.inner_radius + r, dom.outer_radius - r
        rho = np.sqrt(rng.uniform(lo**2, hi**2))
        a = rng.uniform(0, 2 * math.pi, n)
        return np.column_stack([rho * np.cos(a), rho * np.sin(a)])
    return np.column_stack([rng.uniform(r, dom.width - r), rng.uniform(r, dom.height - r)])


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """Sum of a * b without BLAS: a threaded BLAS dot on a machine shared with other work
    was measured 10-50x slower than this (thread contention), for no gain at this size."""
    return float(np.einsum("ij,ij->", a, b))


class _Relaxation:
    """FIRE over the overlap energy of disks confined to the domain, in units of the
    smallest radius ``unit`` (so the FIRE constants are dimensionless).  Positions are
    component-major ``(2, N)`` arrays.  ``work`` counts what the cost is made of: steps,
    list rebuilds, candidate pairs looked at, pair terms evaluated."""

    def __init__(self, scene: Scene, radii: np.ndarray, work: dict):
        self.unit = float(radii.min())
        self.R = radii / self.unit
        self.n = len(radii)
        dom = scene.domain
        self.annulus = dom.shape == "annulus"
        u = self.unit
        if self.annulus:
            self.r_in, self.r_out = dom.inner_radius / u, dom.outer_radius / u
            self.lo = np.array([-self.r_out, -self.r_out])
            self.span = np.array([2 * self.r_out, 2 * self.r_out])
        else:
            self.width, self.height = dom.width / u, dom.height / u
            self.lo = np.zeros(2)
            self.span = np.array([self.width, self.height])
        self.work = work
        for k in ("steps", "rebuilds", "candidates", "pair_terms"):
            work.setdefault(k, 0)

    # ------------------------------------------------------------------ neighbours
    def pairs(self, X: np.ndarray, skin: float):
        """Pairs (i, j, r_i + r_j) with ``d_ij < r_i + r_j + skin``, each once: O(N)."""
        n, R = self.n, self.R
        cs = 2.0 * float(R.max()) + skin
        max_cells = 4 * n + 16   # a huge domain with few disks: widen the cells instead
        while (int(self.span[0] / cs) + 1) * (int(self.span[1] / cs) + 1) > max_cells:
            cs *= 1.5
        nx, ny = int(self.span[0] / cs) + 1, int(self.span[1] / cs) + 1
        cx = np.clip(((X[0] - self.lo[0]) / cs).astype(np.intp), 0, nx - 1)
        cy = np.clip(((X[1] - self.lo[1]) / cs).astype(np.intp), 0, ny - 1)
        cell = cx * ny + cy
        order = np.argsort(cell, kind="stable")
        counts = np.bincount(cell, minlength=nx * ny)
        start = np.cumsum(counts) - counts
        scell, scx, scy = cell[order], cx[order], cy[order]
        pos = np.arange(n)
        firsts, nums = [pos + 1], [start[scell] + counts[scell] - pos - 1]   # own cell
        for dx, dy in _HALF_STENCIL:
            ncx, ncy = scx + dx, scy + dy
            ok = (ncx >= 0) & (ncx < nx) & (ncy >= 0) & (ncy < ny)
            nc = np.where(ok, ncx * ny + ncy, 0)
            firsts.append(start[nc])
            nums.append(np.where(ok, counts[nc], 0))
        first, num = np.concatenate(firsts), np.concatenate(nums)
        total = int(num.sum())
        owner = np.repeat(np.arange(len(num)), num)
        b = order[np.repeat(first, num) + (np.arange(total) - np.repeat(np.cumsum(num) - num,
                                                                          num))]
        a = order[np.tile(pos, len(firsts))[owner]]
        self.work["candidates"] += total
        sr = R[a] + R[b]
        dx = X[0, a] - X[0, b]
        dy = X[1, a] - X[1, b]
        keep = dx * dx + dy * dy < (sr + skin) ** 2
        self.work["rebuilds"] += 1
        return a[keep], b[keep], sr[keep]

    def worst_overlap(self, X: np.ndarray) -> float:
        """Largest overlap [units] over all pairs, from a fresh list (the final check)."""
        i, j, sr = self.pairs(X, 0.0)
        if len(i) == 0:
            return 0.0
        d = np.hypot(X[0, i] - X[0, j], X[1, i] - X[1, j])
        return float(np.max(sr - d, initial=0.0))

    # --------------------------------------------------------------- confinement
    def confine(self, X: np.ndarray, V: np.ndarray | None) -> None:
        """Project disks back inside the domain; a disk held by a wall loses the velocity
        component into it (the projection is exact, so no disk ever overlaps a ghost wall:
        those sit outside the domain, tangent to it)."""
        R = self.R
        if self.annulus:
            rho2 = X[0] * X[0] + X[1] * X[1]
            lo, hi = self.r_in + R, self.r_out - R
            hit = np.flatnonzero((rho2 < lo * lo) | (rho2 > hi * hi))
            if len(hit) == 0:
                return
            rho = np.maximum(np.sqrt(rho2[hit]), 1e-30)
            target = np.clip(rho, lo[hit], hi[hit])
            ux, uy = X[0, hit] / rho, X[1, hit] / rho
            X[0, hit] = ux * target
            X[1, hit] = uy * target
            if V is not None:
                vr = V[0, hit] * ux + V[1, hit] * uy
                V[0, hit] -= vr * ux
                V[1, hit] -= vr * uy
            return
        for k, length in ((0, self.width), (1, self.height)):
            c = np.clip(X[k], R, length - R)
            if V is not None:
                V[k][c != X[k]] = 0.0
            X[k] = c

    # ----------------------------------------------------------------------- FIRE
    def fire(self, X: np.ndarray, tol: float, bar=None, *, stall=(STALL_WINDOW, STALL_FACTOR),
             max_steps: int = MAX_STEPS) -> tuple[np.ndarray, float]:
        """Minimise until the largest overlap is below ``tol`` [units], or until it stalls:
        ``stall = (window, factor)``, the largest overlap has not fallen below ``factor``
        times its value ``window`` steps before (the caller judges the result).  Returns
        (X, largest overlap [units])."""
        n, w, c = self.n, self.work, _FIRE
        window, factor = stall
        V = np.zeros_like(X)
        F = np.empty_like(X)
        dt, alpha, n_pos = c["dt0"], c["alpha0"], 0
        ref = X.copy()
        i, j, sr = self.pairs(X, SKIN)
        worst, history = math.inf, []
        for step in range(max_steps):
            moved = (X[0] - ref[0]) ** 2 + (X[1] - ref[1]) ** 2
            if float(moved.max()) > (0.5 * SKIN) ** 2:
                ref = X.copy()
                i, j, sr = self.pairs(X, SKIN)
            w["steps"] += 1
            w["pair_terms"] += len(i)
            dx = X[0, i] - X[0, j]
            dy = X[1, i] - X[1, j]
            d = np.sqrt(dx * dx + dy * dy)
            ov = sr - d
            k = np.flatnonzero(ov > 0)
            worst = float(ov[k].max()) if len(k) else 0.0
            if bar is not None:
                bar(worst)
            if worst < tol:
                break
            history.append(worst)
            if len(history) > window:
                if worst > factor * history[-window - 1]:
                    break   # no longer improving: below the limit it will do, else jammed
            g = ov[k] / np.maximum(d[k], 1e-30)
            ik, jk = i[k], j[k]
            for axis, comp in ((0, dx), (1, dy)):
                fk = g * comp[k]
                F[axis] = np.bincount(ik, fk, n) - np.bincount(jk, fk, n)
            power = _dot(F, V)
            if power > 0:
                n_pos += 1
                if n_pos > c["n_min"]:
                    dt, alpha = min(dt * c["f_inc"], c["dt_max"]), alpha * c["f_alpha"]
            else:   # going uphill: stop, and restart with a shorter step
                V[:] = 0.0
                n_pos, dt, alpha = 0, dt * c["f_dec"], c["alpha0"]
            V += dt * F
            # FIRE's mixing: steer the velocity towards the force, keeping its magnitude
            vnorm, fnorm = math.sqrt(_dot(V, V)), math.sqrt(_dot(F, F))
            if fnorm > 0:
                V *= 1.0 - alpha
                V += (alpha * vnorm / fnorm) * F
            X += dt * V
            self.confine(X, V)
        return X, worst


class _Bar:
    """Packing progress on stderr: the largest overlap's way down to the target, on a log
    scale (the relaxation's steps are not known in advance)."""

    def __init__(self, n: int, target: float):
        from lammpsgran.progress import bar
        self.tqdm = bar(100, f"packing {n:,} disks", "%", leave=False)
        self.target, self.first, self.done = target, None, 0

    def __call__(self, worst: float) -> None:
        if self.first is None:
            self.first = max(worst, self.target * 1.0001)
        if worst <= self.target:
            frac = 1.0
        else:
            frac = math.log(self.first / worst) / math.log(self.first / self.target)
        pct = int(100 * min(max(frac, 0.0), 1.0))
        if pct > self.done:
            self.tqdm.update(pct - self.done)
            self.done = pct

    def close(self) -> None:
        self.tqdm.close()


def settled_start(scene) -> bool:
    """Whether the run starts settled (``run.settle``): a given settling time > 0, or
    ``"auto"`` for the sheared scenes -- an annulus whose wheel turns, with a generated
    packing at rest (``particles.speed = 0``).  Such a packing is relaxed to
    :data:`SETTLED_TARGET_OVERLAP`, and the run
    settles it with the wheel still before t = 0 (:func:`lammpsgran.plan.settle_plan`)."""
    want = getattr(scene.run, "settle", 0)
    if want == "auto":
        # a scene that gives its disks an initial speed wants them moving: not settled
        return (scene.domain.shape == "annulus" and bool(scene.walls.inner_omega)
                and not scene.particles.list and not scene.particles.speed)
    return bool(want)


def relax_target(scene) -> float:
    """The largest overlap, in smallest diameters, the packing relaxation aims for."""
    return SETTLED_TARGET_OVERLAP if settled_start(scene) else TARGET_OVERLAP


def cache_fields(scene) -> dict:
    """What a packing depends on (and nothing else)."""
    d, p = scene.domain, scene.particles
    dims = ({"inner_radius": d.inner_radius, "outer_radius": d.outer_radius}
            if d.shape == "annulus" else {"width": d.width, "height": d.height})
    return {"algorithm": ALGORITHM, "max_overlap": MAX_OVERLAP, "target": relax_target(scene),
            "shape": d.shape, **dims,
            "count": p.count, "packing_fraction": p.packing_fraction,
            "diameters": list(p.diameters), "fractions": list(p.fractions), "seed": p.seed}


def _cached_packing_is_valid(scene, x: np.ndarray, r: np.ndarray) -> bool:
    """A cached entry is trusted only when it is a packing this scene could have made: the
    right count and radii, every disk inside the domain, no overlap above the limit."""
    n = packing_size(scene)
    if x.shape != (n, 2) or r.shape != (n,) or not (np.isfinite(x).all() and np.isfinite(r).all()):
        return False
    p = scene.particles
    counts = [int(round(n * f)) for f in p.fractions]
    counts[int(np.argmax(p.fractions))] += n - sum(counts)
    want = np.sort(np.concatenate([np.full(c, 0.5 * d) for c, d in zip(counts, p.diameters)]))
    if not np.array_equal(np.sort(r), want):
        return False
    relax = _Relaxation(scene, r, {})
    X = np.ascontiguousarray(x.T) / relax.unit
    held = X.copy()
    relax.confine(held, None)
    if not np.allclose(held, X, rtol=0, atol=1e-9):   # a disk outside the domain
        return False
    if relax.worst_overlap(X) / 2.0 > MAX_OVERLAP:
        return False
    return True


def generate_packing(scene: Scene, *, progress: bool | None = None, work: dict | None = None,
                     cache: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Disk centres (N, 2) and radii (N,) [m] at the scene's count or packing fraction.

    Random points, then FIRE on the overlap energy inside the domain (see the comment above
    ``ALGORITHM``): O(N) time and memory.  The same seed gives the same packing.  Results
    are cached by the packing-relevant fields of the scene (:mod:`lammpsgran.setup.cache`;
    ``LAMMPSGRAN_CACHE=off`` disables it).  ``progress``: a bar on stderr (None: from
    ``PROGRESS_MIN_DISKS`` disks on).  ``work``: a dict that receives the work counters.

    Raises :class:`SceneError` naming ``particles.count`` or ``particles.packing_fraction``
    when the memory estimate exceeds the available memory, and when the largest overlap left
    exceeds 1% of the smallest diameter (out of reach).
    """
    from lammpsgran.setup import cache as packing_cache
    work = {} if work is None else work
    n = packing_size(scene)
    if n == 0:
        return np.zeros((0, 2)), np.zeros(0)
    fields = cache_fields(scene)
    hit = (packing_cache.load(fields, lambda x, r: _cached_packing_is_valid(scene, x, r))
           if cache else None)
    if hit is not None:
        work["cached"] = True
        return hit
    work["cached"] = False
    check_memory(scene, n)
    show = n >= PROGRESS_MIN_DISKS if progress is None else progress
    packed, refused, attempts = None, None, 0
    for attempt in range(3):   # near jamming a few random starts fail; the seed picks them all
        rng = np.random.default_rng([scene.particles.seed, attempt])
        attempts += 1
        try:
            packed = _pack_once(scene, rng, work, show)
            work["method"] = "random"
            break
        except SceneError as exc:
            refused = exc
            if getattr(exc, "overlap_ratio", 0.0) > 3 * MAX_OVERLAP:
                break   # hopelessly jammed: another random start will not rescue it
    if packed is None:
        # beyond the random starts' reach (near and above jamming): compress in place
        rng = np.random.default_rng([scene.particles.seed, COMPRESS_STREAM])
        packed = _compress(scene, rng, work, show, refused)
        work["method"] = "compressed"
    x, radii = packed
    work["attempts"] = attempts
    if cache:
        packing_cache.store(fields, x, radii)
    return x, radii


def _pack_once(scene: Scene, rng, work: dict, show: bool) -> tuple[np.ndarray, np.ndarray]:
    radii = _species_radii(scene, rng)
    n = len(radii)
    phi = float(np.sum(math.pi * radii**2) / scene.domain.area)
    key, val = _count_key(scene)
    if phi > HEX_PACKING:
        raise SceneError(key, val, f"covers {phi:.3f} of the domain; no packing exceeds 0.9069")
    relax = _Relaxation(scene, radii, work)
    X = np.ascontiguousarray(_random_points(n, radii, scene, rng).T) / relax.unit
    # number the disks along strips of cells: neighbours then sit close in memory, which
    # makes every gather over pairs cache-friendly (the ids of the packing follow too)
    strip = np.floor((X[1] - relax.lo[1]) / (4.0 * relax.R.max())).astype(np.intp)
    order = np.lexsort((X[0], strip))
    X, radii = np.ascontiguousarray(X[:, order]), radii[order]
    relax = _Relaxation(scene, radii, work)
    relax.confine(X, None)
    d_min = 2.0   # the smallest diameter, in units of the smallest radius
    target = relax_target(scene)
    bar = _Bar(n, target * d_min) if show else None
    try:
        X, _ = relax.fire(X, target * d_min, bar)
    finally:
        if bar is not None:
            bar.close()
    worst = relax.worst_overlap(X) / d_min
    work["largest_overlap"] = worst
    if worst > MAX_OVERLAP:
        exc = SceneError(key, val, f"out of reach here: after relaxation the largest overlap is "
                         f"{worst:.1%} of the smallest diameter (limit {MAX_OVERLAP:.0%}); lower "
                         "it (random packings jam near 0.82-0.84, less near walls)")
        exc.overlap_ratio = worst
        raise exc
    return np.ascontiguousarray(X.T) * relax.unit, radii


def _compress(scene: Scene, rng, work: dict, show: bool, refused: SceneError
              ) -> tuple[np.ndarray, np.ndarray]:
    """A packing at the scene's packing fraction by compression in place (the comment at
    ``COMPRESS_SPAN``): the scene's disks shrunk to ``COMPRESS_SPAN`` below it, placed at
    random and relaxed, then grown back in steps, each relaxed by FIRE to force balance from
    the last.  Raises ``refused`` (the random starts' error, with this method's result) when
    the largest overlap left exceeds :data:`MAX_OVERLAP`."""
    radii = _species_radii(scene, rng)
    n = len(radii)
    area = scene.domain.area
    phi = float(np.sum(math.pi * radii ** 2) / area)
    cur = max(phi - COMPRESS_SPAN, 0.5 * phi)
    scale = math.sqrt(cur / phi)
    relax = _Relaxation(scene, radii * scale, work)
    X = np.ascontiguousarray(_random_points(n, radii * scale, scene, rng).T) / relax.unit
    strip = np.floor((X[1] - relax.lo[1]) / (4.0 * relax.R.max())).astype(np.intp)
    order = np.lexsort((X[0], strip))      # memory order along strips, as _pack_once
    X, radii = np.ascontiguousarray(X[:, order]), radii[order]
    target = relax_target(scene)
    history = []
    bar = None
    if show:
        from lammpsgran.progress import bar as progress_bar
        bar = progress_bar(max(1, int(math.ceil((phi - cur) / COMPRESS_FINE))),
                           f"compressing {n:,} disks to {phi:.4f}", "step", leave=False)
    pos = None
    try:
        while True:
            relax = _Relaxation(scene, radii * scale, work)
            X = X if pos is None else np.ascontiguousarray(pos) / relax.unit
            relax.confine(X, None)
            X, worst = relax.fire(X, target * 2.0, stall=COMPRESS_STALL,
                                  max_steps=COMPRESS_MAX_STEPS)
            pos = X * relax.unit
            history.append((cur, relax.worst_overlap(X) / 2.0 * scale))
            if bar is not None:
                bar.update()
            if cur >= phi:
                break
            # overlaps that no longer relax away: jamming is near, finer steps
            cur = min(phi, cur + (COMPRESS_FINE if history[-1][1] > target else COMPRESS_STEP))
            scale = math.sqrt(cur / phi)
    finally:
        if bar is not None:
            bar.close()
    worst = history[-1][1]
    # the first step whose force-balanced packing keeps overlaps: the jamming point of the
    # frictionless compression (the largest overlap beyond it grows with phi - phi_J)
    jammed = next((c for c, w in history if w > target), math.nan)
    work.update(largest_overlap=worst, compression=history, phi_jammed=jammed)
    if worst > MAX_OVERLAP:
        ok = [c for c, w in history if w <= MAX_OVERLAP]
        key, val = _count_key(scene)
        exc = SceneError(key, val, f"out of reach here: random starts leave overlaps of "
                         f"{getattr(refused, 'overlap_ratio', math.nan):.1%}, and compressed in "
                         f"place the packing jams near {jammed:.4f} and keeps overlaps of "
                         f"{worst:.1%} of the smallest diameter (limit {MAX_OVERLAP:.0%}); "
                         f"at most {max(ok, default=math.nan):.4f} here")
        exc.overlap_ratio = worst
        raise exc
    return np.ascontiguousarray(pos.T), radii


def initial_velocities(n: int, speed: float, rng) -> np.ndarray:
    """Random velocities (n, 2) with rms speed ``speed`` and zero mean (n > 1)."""
    if n == 0 or speed == 0:
        return np.zeros((n, 2))
    v = rng.normal(size=(n, 2))
    if n > 1:
        v -= v.mean(axis=0)
    return v * (speed / math.sqrt(np.mean(np.sum(v**2, axis=1))))


# ---------------------------------------------------------------------------- system
def build_system(scene: Scene) -> System:
    """The initial :class:`System` of a validated scene: free disks first, then walls."""
    p, dom, w = scene.particles, scene.domain, scene.walls
    if p.list:
        x = np.array([[q.x, q.y] for q in p.list], float)
        radii = np.array([0.5 * q.diameter for q in p.list])
        v = np.array([[q.vx, q.vy] for q in p.list], float)
        om = np.array([q.omega for q in p.list], float)
        role = np.array([WALL if q.fixed else FREE for q in p.list], int)
        v[role == WALL] = 0.0
        om[role == WALL] = 0.0
    else:
        x, radii = generate_packing(scene)
        rng = np.random.default_rng(p.seed + 1_000_003)
        v = initial_velocities(len(x), p.speed, rng)
        om = np.zeros(len(x))
        role = np.full(len(x), FREE, int)

    parts_x, parts_r, parts_role = [x], [radii], [role]
    parts_v, parts_om = [v], [om]
    dw, ratio = scene.wall_diameter, w.spacing_ratio
    center = np.zeros(2)
    if w.kind == "ghost":
        if dom.shape == "box":
            walls = [(box_wall(dom.width, dom.height, dw, ratio), WALL)]
        else:
            inner = ring(dom.inner_radius - 0.5 * dw, dw, ratio)
            outer = ring(dom.outer_radius + 0.5 * dw, dw, ratio)
            walls = [(inner, WHEEL if w.inner_omega else WALL), (outer, WALL)]
        for pts, r_ in walls:
            parts_x.append(pts)
            parts_r.append(np.full(len(pts), 0.5 * dw))
            parts_role.append(np.full(len(pts), r_, int))
            if r_ == WHEEL:
                rel = pts - center
                parts_v.append(w.inner_omega * np.column_stack([-rel[:, 1], rel[:, 0]]))
                parts_om.append(np.full(len(pts), w.inner_omega))
            else:
                parts_v.append(np.zeros_like(pts))
                parts_om.append(np.zeros(len(pts)))
    xs = np.vstack(parts_x)
    rs = np.concatenate(parts_r)
    mass = p.density * math.pi * rs**2 * p.thickness
    return System(x=xs, v=np.vstack(parts_v), omega=np.concatenate(parts_om), radius=rs,
                  mass=mass, role=np.concatenate(parts_role), box=simulation_box(scene),
                  wheel_center=center, wheel_omega=w.inner_omega if dom.shape == "annulus" else 0.0)
