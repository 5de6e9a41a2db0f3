"""How far to trust a run's averages: each observable's error budget.

:func:`error_budget` gives, for every observable of a summary
(:func:`lammpsgran.analysis.summary.summarize`) that has a block error, its ``statistical``
error and where it comes from (``statistical_source``): the spread of the run's replicas when
the run is one of a sweep's seeds (``replica_std`` over ``replicas`` packings, and
``replica_mean``), else its block error (``block``, which understates the run-to-run spread
of a chaotic flow: run replicas); and, when timestep evidence exists (a ``converge.json``
given, one up to three levels above the run, or the packaged
``lammpsgran/data/flow-dt.json``, each only when it measured the same flow: the same resolved
scene but for dt, seed and run length), ``timestep``: the systematic error the run's dt
contributes (:func:`lammpsgran.timestep.evidence.converge.timestep_error`), and
``timestep_source``.  ``lammpsgran analyze RUNDIR --json`` prints it as ``errors``.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np


def replicas(rundir, names) -> dict:
    """The same point's runs in a sweep with seeds (``rundir``'s parent): per observable of
    ``names`` ``{"replica_std", "replica_mean", "replicas"}``, from the sweep's results
    table ({} for a run that is not one of a sweep's seeds)."""
    from lammpsgran.sweep import RESULTS_CSV, SEED_KEY, SWEEP_FILE, read_table
    rundir = Path(rundir)
    sweepdir = rundir.resolve().parent
    if not ((sweepdir / SWEEP_FILE).is_file() and (sweepdir / RESULTS_CSV).is_file()):
        return {}
    grid = list(tomllib.loads((sweepdir / SWEEP_FILE).read_text())["sweep"].get("grid", {}))
    rows = read_table(sweepdir)
    me = next((r for r in rows if r.get("run") == rundir.resolve().name), None)
    if me is None or SEED_KEY not in me:
        return {}
    same = [r for r in rows if r.get("status") == "ok" and all(r.get(k) == me.get(k)
                                                                 for k in grid)]
    out = {}
    for k in names:
        vals = np.array([r[k] for r in same if isinstance(r.get(k), (int, float))
                         and math.isfinite(r[k])], float)
        if len(vals) > 1:
            out[k] = {"replica_std": float(np.std(vals, ddof=1)),
                      "replica_mean": float(np.mean(vals)), "replicas": len(vals)}
    return out


def find_evidence(rundir, given, scene: dict) -> tuple[dict | None, str | None]:
    """The timestep evidence for a run of ``scene`` (its ``scene.toml`` as dicts) and where
    it came from: ``given`` (a converge.json or its directory), else a converge.json up to
    three levels above ``rundir``, else the packaged one -- the last two only when they
    measured the same flow (:func:`lammpsgran.timestep.evidence.converge.flow_identity`)."""
    from importlib.resources import files
    from lammpsgran.timestep.evidence.converge import (EVIDENCE_FILE, flow_identity,
                                                       load_evidence)
    if given:
        return load_evidence(given), str(given)
    me = flow_identity(scene)
    for up in list(Path(rundir).resolve().parents)[:3]:
        if (up / EVIDENCE_FILE).is_file():
            ev = load_evidence(up / EVIDENCE_FILE)
            if ev.get("identity") == me:
                return ev, str(up / EVIDENCE_FILE)
    packaged = files("lammpsgran") / "data" / "flow-dt.json"
    if packaged.is_file():
        ev = json.loads(packaged.read_text())
        if ev.get("identity") == me:
            return ev, "lammpsgran/data/flow-dt.json"
    return None, None


def error_budget(rundir, summary: dict, evidence=None) -> dict:
    """Each observable's statistical error and, with evidence, the timestep's (module
    docstring); ``evidence``: a converge.json to use (None: look for one)."""
    from lammpsgran.rundir.reader import Run
    from lammpsgran.timestep.evidence.converge import timestep_error
    names = [k for k in summary if f"{k}_err" in summary]
    run = Run(rundir)
    reps = replicas(rundir, names)
    ev, source = find_evidence(rundir, evidence, run.scene_data)
    dt = float(run.manifest.dt)
    out = {}
    for k in names:
        e = {"block": summary[f"{k}_err"]}
        if k in reps:
            e.update(reps[k], statistical=reps[k]["replica_std"],
                     statistical_source=f"spread of {reps[k]['replicas']} replicas (seeds) "
                                        "of this sweep point")
        else:
            e.update(statistical=summary[f"{k}_err"], statistical_source="block averages "
                     "over time (they can understate the run-to-run spread: run replicas)")
        if ev is not None:
            ts = timestep_error(ev, k, dt)
            if ts is not None:
                e.update(timestep=ts["systematic"], timestep_rel=ts["systematic_rel"],
                         timestep_source=source)
        out[k] = e
    return out
