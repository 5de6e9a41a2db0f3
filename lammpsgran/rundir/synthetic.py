"""A run directory from given arrays: one frame of disks and contacts, in the format both
engines write (for tests, benchmarks and analyses checked against known answers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lammpsgran.rundir.manifest import AtomType, Manifest, write_manifest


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
    types = np.ones(n) if types is None else np.asarray(types, dtype=float)
    table = []
    for k, role in (roles or {}).items():
        sel = types == int(k)
        if sel.any():
            table.append(AtomType(int(k), role, float(radius[sel][0]), float(mass[sel][0]),
                                  int(sel.sum())))
    free = sum(t.count for t in table if t.role == "free") if table else n
    write_manifest(path, Manifest(engine="synthetic", dt=dt, steps=step, steps_done=step,
                                  status="ok", n_atoms=n, n_free=free, types=tuple(table)))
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
