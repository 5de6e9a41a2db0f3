"""Stability diagnostics of one finished run directory (either engine): is it *stable*,
*inaccurate* or *unstable*, judged from its energy series, its escaped disks and its stopped
status; the peak contact force per frame.

:func:`classify` (the class and why), :func:`energy_series` (thermo energy plus the Hooke
family's spring energy), :func:`escapes` (free disks beyond the walls, frame by frame),
:func:`peak_forces` (largest contact force per frame); ``ENERGY_GROWTH``, ``CLASSES``.
The timestep sweep that runs a scene at many dts and classifies each run with these is
:mod:`lammpsgran.timestep.evidence.stability`.

Classifying a run
-----------------
The energy ``E`` is ``ke_trans + ke_rot + pe`` of ``thermo.csv`` (pe: LJ pair energy and
gravity) plus, for the Hooke family, the normal spring energy ``kn delta^2 / 2`` of every
touching pair in ``contacts.dump`` (the gran styles tally none; the tangential spring of
Cundall-Strack is left out).

* energy scale ``E_s``: conservative (LJ): the energy above the bottom of the wells,
  ``E0 + eps * (pairs in range at t = 0)`` -- for ``lj-pair`` exactly the oscillation energy;
  dissipative (Hooke family): the energy the run dissipated, ``E0 - min E``; both at least the
  initial kinetic energy.
* energy error: LJ ``max |E - E0| / E_s``; Hooke family -- energy can only decrease, so the
  error is the largest *gain*, ``max_t (E(t) - min_{s<=t} E(s)) / E_s``.
* **unstable**: the run stopped (manifest status ``unstable``/``error``: lost atoms, NaN,
  LAMMPS's ``fix halt`` on exploding kinetic energy), non-finite energy, a free disk that
  escaped (beyond the wall-disk centre line, outside the simulation box, or missing from a
  frame), or an energy error above ``ENERGY_GROWTH = 2`` (the energy grew by twice the energy
  in play; a stable linear oscillator released at rest stays below ``(w h)^2 / 4 < 1``).
* **inaccurate**: energy error above ``run.accuracy`` (default 1%).
* **stable**: otherwise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lammpsgran.rundir.format import iter_contacts, iter_frames, read_thermo
from lammpsgran.rundir.manifest import read_manifest
from lammpsgran.scene.model import load_scene

ENERGY_GROWTH = 2.0     # unstable when the energy error exceeds this (in units of E_s)
CLASSES = ("stable", "inaccurate", "unstable")


def _roles(manifest) -> dict[int, str]:
    return manifest.roles()


def escapes(rundir) -> dict:
    """Free disks that left the domain, frame by frame, from any run directory.

    A disk has escaped when its centre is beyond the line of wall-disk centres (box:
    ``[-r_w, W + r_w] x [-r_w, H + r_w]``; annulus: inside ``R_in - r_w`` or outside
    ``R_out + r_w``; open domain: outside the box), or when it is missing from the frame
    (LAMMPS lost it).  Returns ``{"steps": (F,), "escaped": (F,) int, "n_free": int,
    "first_step": step of the first escape or None}``.
    """
    rundir = Path(rundir)
    manifest = read_manifest(rundir)
    scene = load_scene(rundir / "scene.toml")
    roles = _roles(manifest)
    n_free = int(manifest.n_free)
    from lammpsgran.setup.walls import beyond_walls
    outside = beyond_walls(scene)
    steps, count = [], []
    for fr in iter_frames(rundir):
        free = np.array([roles.get(int(t)) == "free" for t in fr.type], dtype=bool)
        x = fr.x[free]
        bad = ~np.all(np.isfinite(x), axis=1)
        gone = n_free - int(free.sum())
        steps.append(fr.step)
        count.append(int(np.sum(outside(x) | bad)) + gone)
    count = np.asarray(count, dtype=int)
    first = int(np.asarray(steps)[np.argmax(count > 0)]) if np.any(count > 0) else None
    return {"steps": np.asarray(steps, dtype=int), "escaped": count, "n_free": n_free,
            "first_step": first}


def peak_forces(rundir) -> dict:
    """Largest contact force per frame: ``{"steps": (F,), "peak": (F,) [N], "overall": float}``
    (``contacts.dump``; non-finite forces count as ``inf``)."""
    steps, peak = [], []
    for c in iter_contacts(rundir):
        mag = c.magnitude
        steps.append(c.step)
        if len(mag) == 0:
            peak.append(0.0)
        else:
            peak.append(float(np.max(np.where(np.isfinite(mag), mag, np.inf))))
    peak = np.asarray(peak)
    return {"steps": np.asarray(steps, dtype=int), "peak": peak,
            "overall": float(peak.max()) if len(peak) else 0.0}


def energy_series(rundir, plan) -> tuple[np.ndarray, np.ndarray]:
    """``(steps (F,), E (F,) [J])``: thermo energy plus, for a contact law, the elastic
    energy of the touching pairs of ``contacts.dump`` (the law's own,
    :meth:`~lammpsgran.laws.ContactLaw.elastic_energy`; the grains' law for every pair)."""
    th = read_thermo(rundir)
    steps = th["step"].astype(int)
    e = th["ke_trans"] + th["ke_rot"] + th["pe"]
    if not plan.law.touching or len(steps) == 0:
        return steps, e
    spring: dict[int, float] = {}
    radius = np.concatenate([[0.0], plan.system.radius])      # by atom id
    for c in iter_contacts(rundir):
        if not len(c.id1):
            spring[c.step] = 0.0
            continue
        ri, rj = radius[c.id1.astype(int)], radius[c.id2.astype(int)]
        delta = np.clip(ri + rj - c.dist, 0.0, None)
        spring[c.step] = float(np.sum(plan.law.elastic_energy(delta, ri * rj / (ri + rj))))
    keep = np.array([int(s) in spring for s in steps], dtype=bool)
    steps, e = steps[keep], e[keep]
    return steps, e + np.array([spring[int(s)] for s in steps])



def classify(rundir, plan, manifest: dict, accuracy: float) -> tuple[str, str, float | None,
                                                                   dict]:
    """``(class, reason, energy_error, extras)`` of a finished run (module docstring)."""
    extras: dict = {}
    esc = escapes(rundir)
    extras["escaped"] = int(esc["escaped"].max()) if len(esc["escaped"]) else 0
    pf = peak_forces(rundir)
    extras["peak_force"] = pf["overall"]
    steps, e = energy_series(rundir, plan)
    err = None
    if len(e) >= 1 and np.all(np.isfinite(e)):
        e0 = e[0]
        if plan.law.touching:
            scale = max(e0 - float(e.min()), _ke0(rundir), 1e-30)
            gain = e - np.minimum.accumulate(e)
            err = float(gain.max() / scale)
        else:
            pairs0 = next(iter_contacts(rundir), None)
            n_pairs = len(pairs0.id1) if pairs0 is not None else 0
            scale = max(e0 + plan.law.energy_scale() * n_pairs, _ke0(rundir), 1e-30)
            err = float(np.max(np.abs(e - e0)) / scale)
    status = manifest.status
    if status != "ok":
        return "unstable", f"run stopped ({status}): {manifest.message}", err, extras
    if len(e) == 0 or not np.all(np.isfinite(e)):
        return "unstable", "non-finite energy", err, extras
    if extras["escaped"]:
        return ("unstable", f"{extras['escaped']} disk(s) escaped (first at step "
                f"{esc['first_step']})", err, extras)
    if err > ENERGY_GROWTH:
        return ("unstable", f"energy error {err:.3g} > {ENERGY_GROWTH:g} (energy growth)", err,
                extras)
    if err > accuracy:
        return "inaccurate", f"energy error {err:.3g} > accuracy {accuracy:g}", err, extras
    return "stable", f"energy error {err:.3g} <= accuracy {accuracy:g}", err, extras


def _ke0(rundir) -> float:
    th = read_thermo(rundir)
    if not len(th["step"]):
        return 0.0
    return float(th["ke_trans"][0] + th["ke_rot"][0])

