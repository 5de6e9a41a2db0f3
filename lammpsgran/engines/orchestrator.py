"""One path for data: scene -> Plan -> engine -> run directory (+ manifest).

:func:`run_scene` is what ``lammpsgran run`` and :func:`lammpsgran.run` call.  Whatever the
engine, the run directory gets ``scene.toml`` (fully resolved), ``in.lammps`` (the deck, which
the NumPy engine mirrors), ``manifest.json`` and the dumps.  A run that fails keeps what it
wrote and records why in ``manifest.json`` (``status``).
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

from lammpsgran._version import __version__
from lammpsgran.engines.lammps.deck import DATA_FILE, choices, render, write_atoms_data
from lammpsgran.engines import ENGINE_NAMES, engine_for
from lammpsgran.plan import Plan, make_plan
from lammpsgran.rundir.format import DECK, SCENE, dump_summary, write_manifest
from lammpsgran.scene.model import Scene, load_scene
from lammpsgran.setup.system import atom_types

ENGINES = ENGINE_NAMES


class _Progress:
    """A tqdm bar over steps with an estimate of time left (silent when disabled)."""

    def __init__(self, total: int, label: str, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=label, unit="step", unit_scale=True,
                            dynamic_ncols=True, file=sys.stderr, mininterval=0.5)
        self.last = 0

    def __call__(self, step: int, total: int | None = None) -> None:
        if self.bar is not None and step > self.last:
            self.bar.update(step - self.last)
            self.last = step

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def base_manifest(plan: Plan, engine: str, nprocs: int) -> dict:
    import numpy
    s = plan.system
    _, table = atom_types(s)
    return {
        "engine": engine, "nprocs": nprocs, "status": "running", "message": "",
        "scene": plan.scene.name, "seed": plan.scene.particles.seed,
        "dt": plan.dt, "steps": plan.steps, "dump_every": plan.dump_every,
        "duration": plan.duration, "gravity": list(plan.gravity),
        "n_atoms": s.n, "n_free": int(s.free.sum()), "types": table,
        "law": plan.law.to_dict(), "notes": plan.notes, "energy_limit": plan.energy_limit,
        "choices": choices(plan),
        "versions": {"lammpsgran": __version__, "python": platform.python_version(),
                     "numpy": numpy.__version__},
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def prepare(scene, out, overrides=None, engine: str = "lammps") -> tuple[Plan, Path, str]:
    """Validate, resolve and write scene.toml and in.lammps into ``out``."""
    from lammpsgran.setup.cache import STATS
    sc = scene if isinstance(scene, Scene) and not overrides else load_scene(scene, overrides)
    hits, t0 = STATS["hits"], time.perf_counter()
    plan = make_plan(sc, engine)
    # what resolving the scene cost (the packing, mostly) and whether the cache served it
    plan.notes["plan_time"] = time.perf_counter() - t0
    plan.notes["packing_cached"] = STATS["hits"] > hits
    out = Path(out)
    return plan, out, write_inputs(plan, out)


def write_inputs(plan: Plan, out: Path) -> str:
    """The run directory's inputs: scene.toml, in.lammps and the atoms.data it reads (atoms
    and initial velocities); returns the deck."""
    out.mkdir(parents=True, exist_ok=True)
    (out / SCENE).write_text(plan.scene.to_toml())
    deck = render(plan)
    (out / DECK).write_text(deck)
    write_atoms_data(plan, out / DATA_FILE)
    return deck


def measured_costs() -> dict:
    """``lammpsgran/data/costs.json``: what each modelling choice cost when measured by
    ``bench/bench_choices.py --write`` (empty if absent)."""
    import json as _json
    from importlib import resources
    path = resources.files("lammpsgran") / "data" / "costs.json"
    return _json.loads(path.read_text()) if path.is_file() else {}


#: wall time [s] ``mpiexec -n 2 lmp`` costs beyond the in-process run before its loop starts
#: (process start, MPI init, reading the deck), measured by ``bench/bench_lammps.py`` on
#: the development machine; ``costs.json`` may override it (``mpi_start_overhead_s``).
MPI_START_OVERHEAD_S = 0.6


def _two_rank_speedup(costs: dict, atoms: int) -> float:
    """2-rank speedup at ``atoms``, interpolated in log(atoms) between the sizes
    ``bench/bench_choices.py`` measured (``ratios.two_ranks_<N>_atoms``); 1 if unmeasured."""
    import re
    pts = sorted((int(m.group(1)), float(v)) for k, v in costs.get("ratios", {}).items()
                 if (m := re.fullmatch(r"two_ranks_(\d+)_atoms", k)))
    if not pts:
        return 1.0
    import numpy as np
    n, r = np.array([p[0] for p in pts], float), np.array([p[1] for p in pts])
    return float(np.interp(np.log(max(atoms, 1)), np.log(n), r))


def _idle_cores(load: float | None = None) -> float:
    """Cores not busy with other work: ``cpu_count - load`` (the 1-minute load average,
    which counts this process too, so one idle core beside ours reads as >= 1)."""
    import os
    if load is None:
        try:
            load = os.getloadavg()[0]
        except OSError:
            return float(os.cpu_count() or 1)
    return float(os.cpu_count() or 1) - load


def auto_ranks(plan: Plan, load: float | None = None) -> tuple[int, dict]:
    """``--np auto`` (the default of ``lammpsgran run``): 2 ranks when the scene is above the
    measured crossover in atoms, the loop time they save (the measured 2-rank speedup at this
    size applied to the predicted 1-rank loop) exceeds what starting ``mpiexec`` costs, and a
    second core is idle (on a machine shared with other work, measured here, 2 ranks run
    *slower* than 1); else 1 (in-process).  ``load``: the load average to judge by (default:
    the machine's, :func:`os.getloadavg`)."""
    costs = measured_costs()
    crossover = costs.get("np_auto_crossover_atoms", 2000)
    overhead = costs.get("mpi_start_overhead_s", MPI_START_OVERHEAD_S)
    atoms = plan.system.n
    speedup = _two_rank_speedup(costs, atoms)
    ns = [v for k, v in costs.get("ns_per_disk_step", {}).items() if "1 rank" in k]
    ns1 = float(min(ns)) if ns else 50.0
    loop1 = 1e-9 * ns1 * atoms * plan.steps
    saving = loop1 * (1.0 - 1.0 / speedup) if speedup > 1 else 0.0
    idle = _idle_cores(load)
    n = 2 if atoms >= crossover and saving > overhead and idle >= 0.7 else 1
    if atoms < crossover:
        why = f"{atoms} atoms < the measured crossover of {crossover} atoms"
    elif saving > overhead and idle < 0.7:
        why = (f"{atoms} atoms >= the measured crossover of {crossover} atoms and 2 ranks "
               f"would pay on an idle machine ({speedup:.2f}x), but only "
               f"{max(idle, 0.0):.1f} core is idle (load average)")
    else:
        why = (f"{atoms} atoms >= the measured crossover of {crossover} atoms; 2 ranks "
               f"measured {speedup:.2f}x faster here would save ~{saving:.2g} s of a "
               f"~{loop1:.2g} s loop, {'more' if n == 2 else 'less'} than the {overhead:g} s "
               "mpiexec start")
    return n, {"choice": f"{n} MPI rank{'s' if n > 1 else ''}", "key": "ranks", "reason": why}


def run_plan(plan: Plan, out: Path, deck: str | None = None, *, engine: str = "lammps",
             nprocs=1, progress: bool = True) -> dict:
    """Run a prepared ``plan`` (``out`` holds its scene.toml and deck, see :func:`prepare`)
    on ``engine`` ("lammps" or "numpy") with ``nprocs`` MPI ranks (or "auto"); writes and
    returns the manifest."""
    out = Path(out)
    if engine not in ENGINE_NAMES:
        raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINE_NAMES)}")
    rank_choice = None
    if nprocs == "auto":
        nprocs, rank_choice = auto_ranks(plan) if engine == "lammps" else (1, None)
    runner = engine_for(engine, nprocs)
    manifest = base_manifest(plan, runner.name, runner.nprocs)
    if rank_choice:
        manifest["choices"].append(rank_choice)
    write_manifest(out, manifest)
    bar = _Progress(plan.steps, f"{plan.scene.name} [{engine}]", progress)
    t0 = time.perf_counter()
    try:
        result = runner.run(plan, out, bar)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    timings = dict(result.timings)
    done = result.steps_done if result.steps_done is not None else (
        plan.steps if result.status == "ok" else None)
    run_time = timings.get("run_time", wall)
    manifest["versions"].update(result.versions)
    manifest.update(status=result.status, message=result.message, wall_time=wall,
                    timings=timings, steps_done=done)
    if done and result.status == "ok":
        manifest["ns_per_atom_step"] = 1e9 * run_time / (done * plan.system.n)
    manifest["dump"] = {**asdict(plan.dump), **dump_summary(
        out, plan.system.n, (done or 0) // plan.dump_every + 1)}
    if result.status == "unstable":
        from lammpsgran.plan import conservative_dt
        suggestion = 0.5 * min(plan.dt, conservative_dt(plan.law, plan.system)[0])
        manifest["suggested_dt"] = suggestion
        manifest["message"] += f"; try run.dt = {suggestion:.3g} s"
    write_manifest(out, manifest)
    return manifest


def execute(plan: Plan, out, *, engine: str = "lammps", nprocs=1, progress: bool = False) -> dict:
    """Write ``plan``'s scene.toml and deck into ``out`` and run it: the path for a plan a
    study changed (``dataclasses.replace(plan, ...)``) rather than one made from a scene."""
    out = Path(out)
    write_inputs(plan, out)
    return run_plan(plan, out, engine=engine, nprocs=nprocs, progress=progress)


def run_scene(scene, out, *, engine="lammps", overrides=None, nprocs=1, progress=True) -> dict:
    plan, out, deck = prepare(scene, out, overrides, engine)
    return run_plan(plan, out, deck, engine=engine, nprocs=nprocs, progress=progress)


def manifest_json(manifest: dict) -> str:
    return json.dumps(manifest, indent=2, sort_keys=True, default=str)
