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
(m + m_w)``).  See :mod:`lammpsgran.system`.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.scene.model import HEX_PACKING, Scene, SceneError
from lammpsgran.setup.walls import box_wall, ring, simulation_box
from lammpsgran.setup.system import FREE, WALL, WHEEL, System

MAX_OVERLAP = 0.01      # of the smallest diameter, after packing generation


# --------------------------------------------------------------------------- packing
def _species_radii(scene: Scene, rng: np.random.Generator) -> np.ndarray:
    p = scene.particles
    areas = [math.pi * (0.5 * d) ** 2 for d in p.diameters]
    if p.packing_fraction:
        n = round(p.packing_fraction * scene.domain.area / sum(f * a for f, a in
                                                              zip(p.fractions, areas)))
    else:
        n = p.count
    counts = [int(round(n * f)) for f in p.fractions]
    counts[int(np.argmax(p.fractions))] += n - sum(counts)
    radii = np.concatenate([np.full(c, 0.5 * d) for c, d in zip(counts, p.diameters)])
    rng.shuffle(radii)
    return radii


def _confine(x: np.ndarray, r: np.ndarray, scene: Scene) -> np.ndarray:
    dom = scene.domain
    if dom.shape == "annulus":
        rho = np.hypot(x[:, 0], x[:, 1])
        rho = np.where(rho == 0, 1e-30, rho)
        target = np.clip(rho, dom.inner_radius + r, dom.outer_radius - r)
        return x * (target / rho)[:, None]
    return np.column_stack([np.clip(x[:, 0], r, dom.width - r),
                            np.clip(x[:, 1], r, dom.height - r)])


def _random_points(n: int, r: np.ndarray, scene: Scene, rng) -> np.ndarray:
    dom = scene.domain
    if dom.shape == "annulus":
        lo, hi = dom.inner_radius + r, dom.outer_radius - r
        rho = np.sqrt(rng.uniform(lo**2, hi**2))
        a = rng.uniform(0, 2 * math.pi, n)
        return np.column_stack([rho * np.cos(a), rho * np.sin(a)])
    return np.column_stack([rng.uniform(r, dom.width - r), rng.uniform(r, dom.height - r)])


def _inside(pts: np.ndarray, margin: float, scene: Scene) -> np.ndarray:
    dom = scene.domain
    if dom.shape == "annulus":
        rho = np.hypot(pts[:, 0], pts[:, 1])
        return (rho >= dom.inner_radius + margin) & (rho <= dom.outer_radius - margin)
    return ((pts[:, 0] >= margin) & (pts[:, 0] <= dom.width - margin)
            & (pts[:, 1] >= margin) & (pts[:, 1] <= dom.height - margin))


def _lattice_points(n: int, r: np.ndarray, scene: Scene, rng) -> np.ndarray:
    """``n`` sites of the coarsest triangular lattice that still fits ``n`` disks in a box.

    Dense random packings jam before 0.82 once walls cost them density; a triangular lattice
    with random vacancies and random species is a start from which relaxation reaches it."""
    dom = scene.domain
    lo, hi, lo_y, hi_y = 0.0, dom.width, 0.0, dom.height

    def sites(a):
        rows = np.arange(lo_y, hi_y + a, a * math.sqrt(3) / 2)
        cols = np.arange(lo, hi + a, a)
        gx, gy = np.meshgrid(cols, rows)
        gx = gx + (np.arange(len(rows))[:, None] % 2) * 0.5 * a
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        return pts[_inside(pts, 0.5 * a, scene)]

    a_lo, a_hi = 0.5 * 2 * r.min(), 2 * 2 * r.max()
    for _ in range(40):
        mid = 0.5 * (a_lo + a_hi)
        if len(sites(mid)) >= n:
            a_lo = mid
        else:
            a_hi = mid
    pts = sites(a_lo)
    pick = rng.choice(len(pts), size=n, replace=False)
    return pts[pick] + rng.normal(scale=0.02 * a_lo, size=(n, 2))


def _relax(x, r, scene, tol: float, iters: int) -> tuple[np.ndarray, float]:
    """Push overlapping disks apart (Jacobi sweeps of half the overlap each) inside the domain."""
    from scipy.spatial import cKDTree
    n = len(x)
    worst = 0.0
    for it in range(iters):
        if it % 10 == 0:   # pairs within reach; rebuilt often enough as disks move < r/10 each
            pairs = cKDTree(x).query_pairs(2.2 * r.max(), output_type="ndarray")
            i, j = pairs[:, 0], pairs[:, 1]
        if len(i) == 0:
            return x, 0.0
        dx = x[i] - x[j]
        d = np.hypot(dx[:, 0], dx[:, 1])
        ov = r[i] + r[j] - d
        worst = float(ov.max(initial=0.0))
        if worst < tol:
            return x, worst
        hit = ov > 0
        nvec = dx[hit] / np.maximum(d[hit], 1e-30)[:, None]
        push = 0.5 * 1.02 * ov[hit][:, None] * nvec
        move = np.zeros_like(x)
        for k in range(2):
            move[:, k] += np.bincount(i[hit], push[:, k], minlength=n)
            move[:, k] -= np.bincount(j[hit], push[:, k], minlength=n)
        x = _confine(x + move, r, scene)
    return x, worst


def _fire(x, r, scene, tol: float, iters: int) -> tuple[np.ndarray, float]:
    """FIRE minimisation (Bitzek et al., PRL 97, 170201, 2006) of the harmonic overlap energy
    ``sum ov^2 / 2`` inside the domain; finishes what overlap pushing leaves near jamming.
    Lengths are in units of the smallest radius so the FIRE constants are dimensionless."""
    from scipy.spatial import cKDTree
    n, unit = len(x), float(r.min())
    X, R = x / unit, r / unit
    dt, dt_max, alpha, n_pos = 0.1, 1.0, 0.1, 0
    v = np.zeros_like(X)
    worst = math.inf
    for it in range(iters):
        if it % 10 == 0:
            pairs = cKDTree(X).query_pairs(2.2 * R.max(), output_type="ndarray")
            i, j = pairs[:, 0], pairs[:, 1]
        if len(i) == 0:
            return X * unit, 0.0
        dx = X[i] - X[j]
        d = np.hypot(dx[:, 0], dx[:, 1])
        ov = np.maximum(R[i] + R[j] - d, 0.0)
        worst = float(ov.max(initial=0.0)) * unit
        if worst < tol:
            break
        fp = (ov / np.maximum(d, 1e-30))[:, None] * dx
        f = np.empty_like(X)
        for k in range(2):
            f[:, k] = np.bincount(i, fp[:, k], minlength=n) - np.bincount(j, fp[:, k], minlength=n)
        if float(np.sum(f * v)) > 0:
            v = (1 - alpha) * v + alpha * np.linalg.norm(v) * f / max(np.linalg.norm(f), 1e-300)
            n_pos += 1
            if n_pos > 5:
                dt, alpha = min(dt * 1.1, dt_max), alpha * 0.99
        else:
            v[:] = 0.0
            dt, alpha, n_pos = dt * 0.5, 0.1, 0
        v = v + dt * f
        want = X + dt * v
        X = _confine(want * unit, r, scene) / unit
        v[~np.isclose(X, want, rtol=0, atol=1e-12)] = 0.0   # stopped by a wall
    return X * unit, worst


def generate_packing(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Disk centres (N, 2) and radii (N,) [m] at the scene's count or packing fraction.

    Random positions at a low density, then radii grown in stages to full size while overlaps
    are relaxed away (a soft Lubachevsky-Stillinger compression).  Raises :class:`SceneError`
    naming ``particles.packing_fraction`` when the largest overlap left exceeds 1% of the
    smallest diameter.
    """
    best = None
    for attempt in range(3):   # near jamming a few random starts fail; the seed picks them all
        rng = np.random.default_rng([scene.particles.seed, attempt])
        try:
            return _pack_once(scene, rng)
        except SceneError as exc:
            best = exc
            if getattr(exc, "overlap_ratio", 0.0) > 3 * MAX_OVERLAP:
                break   # hopelessly jammed: another start will not rescue it
    raise best


def _pack_once(scene: Scene, rng) -> tuple[np.ndarray, np.ndarray]:
    radii = _species_radii(scene, rng)
    n = len(radii)
    if n == 0:
        return np.zeros((0, 2)), radii
    phi = float(np.sum(math.pi * radii**2) / scene.domain.area)
    key = "particles.packing_fraction" if scene.particles.packing_fraction else "particles.count"
    val = scene.particles.packing_fraction or scene.particles.count
    if phi > HEX_PACKING:
        raise SceneError(key, val, f"covers {phi:.3f} of the domain; no packing exceeds 0.9069")
    tol = 0.5 * MAX_OVERLAP * 2 * radii.min()
    if phi > 0.7 and scene.domain.shape != "annulus":
        # a triangular lattice with vacancies matches straight walls
        x = _confine(_lattice_points(n, radii, scene, rng), radii, scene)
    else:
        # random start, radii grown in stages (curved walls defeat a lattice)
        x = _random_points(n, radii, scene, rng)
        stages = 30 if phi > 0.7 else 12
        for k in range(1, stages + 1):
            scale = math.sqrt(min(1.0, (0.35 + (phi - 0.35) * k / stages) / phi)) \
                if phi > 0.35 else 1.0
            x, _ = _relax(x, radii * scale, scene, tol * scale, 100)
            if phi > 0.7:
                x, _ = _fire(x, radii * scale, scene, tol * scale, 1500)
    x, worst = _relax(x, radii, scene, tol, 3000)
    if worst >= tol:
        x, worst = _fire(x, radii, scene, tol, 20000)
    if worst > MAX_OVERLAP * 2 * radii.min():
        exc = SceneError(key, val, f"out of reach here: after relaxation the largest overlap is "
                         f"{worst / (2 * radii.min()):.1%} of the smallest diameter (limit "
                         f"{MAX_OVERLAP:.0%}); lower it (random packings jam near 0.82-0.84, "
                         "less near walls)")
        exc.overlap_ratio = worst / (2 * radii.min())
        raise exc
    return x, radii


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
