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


def key(fields: dict) -> str:
    """The entry name for ``fields`` (what a packing depends on, JSON-able)."""
    text = json.dumps(fields, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def path_for(fields: dict) -> Path | None:
    root = directory()
    return None if root is None else root / f"{key(fields)}.npz"


def load(fields: dict, valid) -> tuple[np.ndarray, np.ndarray] | None:
    """The cached packing for ``fields`` (positions (N, 2), radii (N,) [m]), or None; an
    entry whose key differs or that ``valid(x, radii)`` rejects is treated as corrupt."""
    path = path_for(fields)
    if path is None:
        return None
    if not path.is_file():
        STATS["misses"] += 1
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            got = None
            if str(data["key"]) == key(fields):
                x, r = np.asarray(data["x"], float), np.asarray(data["radii"], float)
                got = (x, r) if valid(x, r) else None
    except Exception:   # noqa: BLE001 - any unreadable entry is rebuilt, never trusted
        got = None
    if got is None:
        STATS["corrupt"] += 1
        return None
    STATS["hits"] += 1
    return got


def store(fields: dict, x: np.ndarray, radii: np.ndarray) -> Path | None:
    """Write the packing atomically; a cache that cannot be written is skipped."""
    path = path_for(fields)
    if path is None:
        return None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, key=np.array(key(fields)), x=np.asarray(x, float),
                         radii=np.asarray(radii, float),
                         fields=np.array(json.dumps(fields, default=repr)))
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:
        return None
    STATS["stores"] += 1
    return path
