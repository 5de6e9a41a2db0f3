"""Warnings about valid scenes that probably do not do what their author wants.

:func:`scene_warnings` never raises: a scene that loads is runnable, and these are advice the
command line prints (``lammpsgran: warning: ...``) before it runs.  Invalid input is a
:class:`~lammpsgran.errors.SceneError` instead (:mod:`.model`).
"""

from __future__ import annotations

import math

from lammpsgran.converters import fmt
from lammpsgran.scene import schema as S

# Packing generation (lammpsgran.setup.packing) relaxes overlaps with numpy over all disks,
# in time proportional to their number: measured 3.1 s for 1e4 and 34 s for 1e5 disks (72 and
# 96 MB) at packing fraction 0.5 on the 2-core development machine.
LARGE_PACKING = 50_000
PACKING_S_PER_DISK = 3.4e-4
OVERLAP_WARN = 0.01     # explicit disks overlapping by more than 1% of the smaller diameter


def scene_warnings(scene) -> list[str]:
    """Advice on a validated scene, one sentence per item (empty when nothing looks odd):
    no free disks, disks falling out of an open domain, explicit disks that start overlapping,
    very large packings."""
    out: list[str] = []
    p, dom = scene.particles, scene.domain
    n = S.disk_count(scene)
    if p.list:
        free = sum(not q.fixed for q in p.list)
        if free == 0:
            out.append("particles.list: every disk is fixed = true: no free disks, nothing "
                       "moves")
    elif n == 0:
        key = "particles.packing_fraction" if p.packing_fraction else "particles.count"
        val = p.packing_fraction if p.packing_fraction else p.count
        out.append(f"{key} = {fmt(val)} gives no free disks: the run moves only the walls")
    if n > LARGE_PACKING and not p.list:
        out.append(f"particles: {n} disks to pack, which takes roughly "
                   f"{n * PACKING_S_PER_DISK / 60:.0f} min before the run starts "
                   f"({PACKING_S_PER_DISK * 1e3:.2f} ms per disk measured)")
    g = math.hypot(*scene.run.gravity)
    if dom.shape == "open" and g > 0 and n:
        out.append("domain.shape = 'open' with gravity: disks fall out of the box, and LAMMPS "
                   "stops the run when it loses them (exit 3)")
    out += _overlaps(scene)
    return out


def _overlaps(scene) -> list[str]:
    lst = scene.particles.list
    if len(lst) < 2:
        return []
    import numpy as np
    from scipy.spatial import cKDTree
    x = np.array([[q.x, q.y] for q in lst], float)
    r = np.array([0.5 * q.diameter for q in lst])
    pairs = cKDTree(x).query_pairs(2 * r.max(), output_type="ndarray")
    if not len(pairs):
        return []
    i, j = pairs.T
    ov = r[i] + r[j] - np.hypot(*(x[i] - x[j]).T)
    rel = ov / (2 * np.minimum(r[i], r[j]))
    bad = np.flatnonzero(rel > OVERLAP_WARN)
    if not len(bad):
        return []
    k = bad[np.argmax(rel[bad])]
    return [f"particles.list: {len(bad)} pair(s) of disks start overlapping, the worst "
            f"(list[{i[k]}] and list[{j[k]}]) by {rel[k]:.1%} of the smaller diameter: they "
            "start with a large repulsive force"]
