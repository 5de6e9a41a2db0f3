"""Linked-cell neighbour search in 2D (seed report section 2.3.1, "boxes").

The plane is cut into square cells at least as wide as the largest interaction reach, so a
disk can only interact with disks in its own cell and the eight around it.  Sorting the
disks by cell makes every cell a contiguous slice; a half stencil (own cell, then the cells
to the east, north-east, north and north-west... in a fixed order) visits each pair once.
All of it is vectorised: the candidates of every disk are generated at once with
``np.repeat``, so the cost is O(n) in the number of disks, never O(n^2).

The list is built with a *skin*: it holds every pair closer than ``reach + skin`` and is
rebuilt only when some disk has moved more than ``skin / 2`` since the last build (LAMMPS's
``neigh_modify every 1 delay 0 check yes``), because two disks that each moved less than
half the skin cannot have closed a gap larger than the skin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Half stencil: (dcx, dcy) offsets of the neighbouring cells whose pairs a cell owns.  The
# own cell (0, 0) is handled separately (pairs j > i inside the cell).
_HALF_STENCIL = ((1, -1), (1, 0), (1, 1), (0, 1))


def _expand(first: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For ranges ``[first[k], first[k] + count[k])`` return (k, index) for every element."""
    total = int(count.sum())
    owner = np.repeat(np.arange(len(count)), count)
    offset = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    return owner, np.repeat(first, count) + offset


def cell_candidates(x: np.ndarray, cell_size: float, max_cells: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Candidate pairs ``(a, b)`` (each unordered pair once) from a linked-cell grid.

    x : (2, N) array [m] (component-major) -- centre positions.
    cell_size : [m] the smallest allowed cell width (the interaction reach).
    Every pair closer than ``cell_size`` is among the candidates; others may be too.
    """
    n = x.shape[1]
    if n < 2:
        e = np.zeros(0, dtype=np.intp)
        return e, e
    lo = x.min(axis=1)
    span = np.maximum(x.max(axis=1) - lo, 0.0)
    cs = float(cell_size)
    if not cs > 0.0:          # a zero reach: no pair can interact, any grid will do
        cs = float(max(span.max(), 1.0))
    max_cells = max_cells or (4 * n + 16)
    cs = max(cs, float(span.max()) / max_cells)   # never more cells per side than max_cells
    # A huge box with few disks would make a huge, empty grid; widen the cells instead.
    while (int(span[0] / cs) + 1) * (int(span[1] / cs) + 1) > max_cells:
        cs *= 1.5
    nx = int(span[0] / cs) + 1
    ny = int(span[1] / cs) + 1
    cx = np.minimum(((x[0] - lo[0]) / cs).astype(np.intp), nx - 1)
    cy = np.minimum(((x[1] - lo[1]) / cs).astype(np.intp), ny - 1)
    cell = cx * ny + cy
    # any order within a cell will do: the pairs are sorted by their unique key at the end,
    # and NumPy's default (vectorised) sort is ~5x faster than the stable one (measured)
    order = np.argsort(cell)
    counts = np.bincount(cell, minlength=nx * ny)
    start = np.cumsum(counts) - counts

    scell = cell[order]
    scx, scy = cx[order], cy[order]
    pos = np.arange(n)
    firsts = [pos + 1]                                   # own cell: later members only
    nums = [start[scell] + counts[scell] - pos - 1]
    for dcx, dcy in _HALF_STENCIL:
        ncx, ncy = scx + dcx, scy + dcy
        ok = (ncx >= 0) & (ncx < nx) & (ncy >= 0) & (ncy < ny)
        nc = np.where(ok, ncx * ny + ncy, 0)
        firsts.append(start[nc])
        nums.append(np.where(ok, counts[nc], 0))
    src, dst = _expand(np.concatenate(firsts), np.concatenate(nums))
    # take(mode="clip") rather than fancy indexing: the indices are in range by
    # construction, and skipping the bounds check makes each gather ~2x faster (measured)
    a = order.take(np.tile(pos, len(firsts)).take(src, mode="clip"), mode="clip")
    b = order.take(dst, mode="clip")
    return a, b


@dataclass
class NeighborList:
    """Pairs ``i < j`` (internal indices) closer than their reach plus the skin.

    Arrays are (P,), sorted by ``key = i * N + j`` so that per-pair state (the tangential
    history) can be carried across rebuilds with ``np.searchsorted``.  With ``split`` (see
    :func:`neighbor_pairs`) the pairs that involve a flagged disk get ``N^2`` added to their
    key, so they come after all the others, from index :attr:`first` on: the engine applies
    the walls' own law to that tail (``[walls.contact]``).
    """

    i: np.ndarray
    j: np.ndarray
    key: np.ndarray
    #: index of the first pair with a flagged disk (``len`` when nothing was split)
    first: int = -1

    def __post_init__(self):
        if self.first < 0:
            self.first = len(self.i)

    def __len__(self) -> int:
        return len(self.i)


def neighbor_pairs(x: np.ndarray, cutoff: float, radius: np.ndarray | None = None,
                   exclude: np.ndarray | None = None,
                   split: np.ndarray | None = None) -> NeighborList:
    """All pairs with ``|x_i - x_j| < cutoff (+ r_i + r_j if radius is given)``.

    Parameters
    ----------
    x : (2, N) array [m] (component-major) or (N, 2)
        Centre positions.
    cutoff : float
        Interaction range beyond contact [m] (the skin for granular laws; the LJ cutoff
        plus the skin for Lennard-Jones).
    radius : (N,) array [m] or None
        The disks' radii.
    exclude : (N,) bool array or None
        Pairs with *both* disks flagged are left out (LAMMPS ``neigh_modify exclude``
        between wall and wheel groups: they never interact).
    split : (N,) bool array or None
        Pairs with *one* disk flagged go after all the others (:attr:`NeighborList.first`);
        None keeps the plain ``i * N + j`` order.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim == 2 and x.shape[0] != 2 and x.shape[1] == 2:
        x = np.ascontiguousarray(x.T)
    n = x.shape[1]
    rmax = float(radius.max()) if radius is not None and n else 0.0
    a, b = cell_candidates(x, cutoff + 2.0 * rmax)
    # gathers with take(mode="clip"): a and b are in range (see cell_candidates)
    d = x.take(a, axis=1, mode="clip")
    d -= x.take(b, axis=1, mode="clip")
    d *= d
    rsq = d[0]
    rsq += d[1]
    if radius is None:
        reach = cutoff
    else:
        reach = radius.take(a, mode="clip")
        reach += cutoff                      # (cutoff + r_a) + r_b, the order it always had
        reach += radius.take(b, mode="clip")
    keep = rsq < reach * reach
    if exclude is not None:
        keep &= ~(exclude.take(a, mode="clip") & exclude.take(b, mode="clip"))
    kept = keep.nonzero()[0]
    a, b = a.take(kept, mode="clip"), b.take(kept, mode="clip")
    i, j = np.minimum(a, b), np.maximum(a, b)
    key = i.astype(np.int64) * n + j
    if split is not None:
        key += (split.take(i, mode="clip") | split.take(j, mode="clip")) * (np.int64(n) * n)
    order = np.argsort(key)    # keys are unique: any sort gives this order; the default is fastest
    key = key.take(order, mode="clip")
    first = int(np.searchsorted(key, np.int64(n) * n)) if split is not None else -1
    return NeighborList(i=i.take(order, mode="clip"), j=j.take(order, mode="clip"), key=key,
                        first=first)


def brute_force_pairs(x: np.ndarray, cutoff: float, radius: np.ndarray | None = None,
                      exclude: np.ndarray | None = None) -> np.ndarray:
    """O(N^2) reference for tests: sorted keys ``i * N + j`` of the pairs neighbor_pairs finds."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] != 2:
        x = x.T
    n = x.shape[1]
    i, j = np.triu_indices(n, 1)
    d2 = (x[0, i] - x[0, j]) ** 2 + (x[1, i] - x[1, j]) ** 2
    reach = cutoff if radius is None else cutoff + radius[i] + radius[j]
    keep = d2 < reach * reach
    if exclude is not None:
        keep &= ~(exclude[i] & exclude[j])
    return np.sort(i[keep].astype(np.int64) * n + j[keep])
