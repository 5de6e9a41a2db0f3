"""A cache of generated packings, keyed by the scene fields a packing depends on.

A packing of 10^5 disks takes seconds to make and is the same every time for the same scene
and seed, so the second run of a scene reads it back instead (``generate_packing`` calls
:func:`load` and :func:`store`).

* Location: ``$LAMMPSGRAN_CACHE`` (a directory), else ``$XDG_CACHE_HOME/lammpsgran/packings``,
  else ``~/.cache/lammpsgran/packings``.  ``LAMMPSGRAN_CACHE=off`` (or ``0``, ``no``,
  ``none``, ``false``) disables it.
* Key: a SHA-256 of the packing algorithm's version and of the fields the packing depends on
  (domain shape and size; particles count or packing fraction, diameters, fractions, seed),
  so a change of density, walls, contact law or run settings reuses the packing, and any
  change that would give another packing does not.
* One ``<key>.npz`` per packing (positions and radii as float64, exact), written to a
  temporary file and renamed into place, so a reader never sees half a file.
* An entry is checked when read (its key, shapes, finite values, the radii the scene asks
  for, every disk inside the domain, no overlap above the packing limit); a corrupt or
  foreign entry is ignored, counted in :data:`STATS`, and rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

OFF = ("off", "0", "no", "none", "false", "")
STATS = {"hits": 0, "misses": 0, "stores": 0, "corrupt": 0}


def directory() -> Path | None:
    """The cache directory, or None when the cache is disabled."""
    env = os.environ.get("LAMMPSGRAN_CACHE")
    if env is not None:
        return None if env.strip().lower() in OFF else Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "lammpsgran" / "packings"


def key_fields(scene) -> dict:
    """What a packing depends on (and nothing else)."""
    from lammpsgran.setup.packing import ALGORITHM, MAX_OVERLAP, TARGET_OVERLAP
    d, p = scene.domain, scene.particles
    dims = ({"inner_radius": d.inner_radius, "outer_radius": d.outer_radius}
            if d.shape == "annulus" else {"width": d.width, "height": d.height})
    return {"algorithm": ALGORITHM, "max_overlap": MAX_OVERLAP, "target": TARGET_OVERLAP,
            "shape": d.shape, **dims,
            "count": p.count, "packing_fraction": p.packing_fraction,
            "diameters": list(p.diameters), "fractions": list(p.fractions), "seed": p.seed}


def key(scene) -> str:
    text = json.dumps(key_fields(scene), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def path_for(scene) -> Path | None:
    root = directory()
    return None if root is None else root / f"{key(scene)}.npz"


def _valid(scene, k: str, data) -> tuple[np.ndarray, np.ndarray] | None:
    from lammpsgran.setup.packing import MAX_OVERLAP, _Relaxation, packing_size
    if str(data["key"]) != k:
        return None
    x, r = np.asarray(data["x"], float), np.asarray(data["radii"], float)
    n = packing_size(scene)
    if x.shape != (n, 2) or r.shape != (n,) or not (np.isfinite(x).all() and np.isfinite(r).all()):
        return None
    p = scene.particles
    counts = [int(round(n * f)) for f in p.fractions]
    counts[int(np.argmax(p.fractions))] += n - sum(counts)
    want = np.sort(np.concatenate([np.full(c, 0.5 * d) for c, d in zip(counts, p.diameters)]))
    if not np.array_equal(np.sort(r), want):
        return None
    relax = _Relaxation(scene, r, {})
    X = np.ascontiguousarray(x.T) / relax.unit
    held = X.copy()
    relax.confine(held, None)
    if not np.allclose(held, X, rtol=0, atol=1e-9):   # a disk outside the domain
        return None
    if relax.worst_overlap(X) / 2.0 > MAX_OVERLAP:
        return None
    return x, r


def load(scene) -> tuple[np.ndarray, np.ndarray] | None:
    """The cached packing of ``scene`` (positions (N, 2), radii (N,) [m]), or None."""
    path = path_for(scene)
    if path is None:
        return None
    if not path.is_file():
        STATS["misses"] += 1
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            got = _valid(scene, key(scene), data)
    except Exception:   # noqa: BLE001 - any unreadable entry is rebuilt, never trusted
        got = None
    if got is None:
        STATS["corrupt"] += 1
        return None
    STATS["hits"] += 1
    return got


def store(scene, x: np.ndarray, radii: np.ndarray) -> Path | None:
    """Write the packing atomically; a cache that cannot be written is skipped."""
    path = path_for(scene)
    if path is None:
        return None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, key=np.array(key(scene)), x=np.asarray(x, float),
                         radii=np.asarray(radii, float),
                         fields=np.array(json.dumps(key_fields(scene), default=repr)))
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:
        return None
    STATS["stores"] += 1
    return path
