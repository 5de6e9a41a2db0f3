"""One path for data: scene -> Plan -> engine -> run directory (+ manifest).

:func:`run_scene` is what ``lammpsgran run`` and :func:`lammpsgran.run` call.  Whatever the
engine, the run directory gets ``scene.toml`` (fully resolved), what the engine reads
(:meth:`~lammpsgran.engines.base.Engine.write_inputs`: LAMMPS's deck ``in.lammps`` and its
``atoms.data``), ``manifest.json`` and the dumps.  A run that fails keeps what it wrote and
records why in ``manifest.json`` (``status``).

The run's life: ``manifest.json`` says ``running`` and ``run.lock`` holds the pid and a
heartbeat while it goes (:mod:`lammpsgran.rundir.lifecycle`); SIGINT and SIGTERM end it
cleanly after the current step (``status: interrupted``, the signal and the last step in the
manifest); checkpoints go to ``checkpoint/`` (:mod:`lammpsgran.rundir.checkpoint`) and
:func:`resume_run` continues from the newest one, or extends a finished run.
"""

from __future__ import annotations

import platform
import time
from dataclasses import asdict
from pathlib import Path

from lammpsgran._version import __version__
from lammpsgran.engines import (DEFAULT_ENGINE, ENGINE_NAMES, artifacts, check_integrator,
                                engine_class, engine_for)
from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
from lammpsgran.engines.base import stop_on_signals
from lammpsgran.plan import Plan, make_plan
from lammpsgran.progress import bar as progress_bar
from lammpsgran.rundir import checkpoint as ckpt
from lammpsgran.rundir import lifecycle
from lammpsgran.rundir.format import SCENE, dump_summary
from lammpsgran.rundir.lifecycle import RunDirError, read_manifest
from lammpsgran.rundir.manifest import AtomType, Manifest, Segment, write_manifest
from lammpsgran.scene.model import Scene, load_scene, parse_override
from lammpsgran.setup.system import atom_types

ENGINES = ENGINE_NAMES


class _Progress:
    """A tqdm bar over steps with an estimate of time left (silent when disabled)."""

    def __init__(self, total: int, label: str, enabled: bool, start: int = 0, beat=None):
        self.bar = progress_bar(total, label, "step", enabled=enabled, initial=start,
                                unit_scale=True)
        self.last = start
        self.beat = beat      # the run.lock heartbeat (throttled itself)

    def __call__(self, step: int, total: int | None = None) -> None:
        if self.beat is not None:
            self.beat(step)
        if step > self.last:
            self.bar.update(step - self.last)
            self.last = step

    def close(self) -> None:
        self.bar.close()


def base_manifest(plan: Plan, engine: str, nprocs: int) -> Manifest:
    """The manifest of a run of ``plan`` on ``engine`` as it starts (status ``running``)."""
    import numpy
    s = plan.system
    _, table = atom_types(s)
    from lammpsgran.engines.lammps.styles import style_of
    try:
        choices = style_of(plan.law).choices(plan.law, plan.wall_law)
    except ValueError:          # a law LAMMPS has no rendering of: no deck, no deck choices
        choices = []
    law_run, wall_run = engine_class(engine).laws_run(plan)
    return Manifest(
        engine=engine, nprocs=nprocs, status="running", message="",
        scene=plan.scene.name, seed=plan.scene.particles.seed,
        dt=plan.dt, steps=plan.steps, dump_every=plan.dump_every,
        duration=plan.duration, gravity=tuple(plan.gravity),
        n_atoms=s.n, n_free=int(s.free.sum()), types=tuple(AtomType(**t) for t in table),
        law=plan.law.to_dict(),
        wall_law=plan.wall_law.to_dict() if plan.wall_law is not None else None,
        law_run=law_run.to_dict(),
        wall_law_run=wall_run.to_dict() if wall_run is not None else None,
        notes=plan.notes, energy_limit=plan.energy_limit, choices=choices,
        versions={"lammpsgran": __version__, "python": platform.python_version(),
                  "numpy": numpy.__version__},
        started=time.strftime("%Y-%m-%dT%H:%M:%S%z"))


def prepare(scene, out, overrides=None, engine: str = DEFAULT_ENGINE,
            exist: str = "replace") -> tuple[Plan, Path]:
    """Validate, resolve and write scene.toml and the engine's inputs into ``out``; ``exist``
    says what to do with a directory that is not empty
    (:func:`lammpsgran.rundir.lifecycle.claim`).  Nothing is written before the scene
    validates, its plan resolves and the engine is known to run it."""
    from lammpsgran.setup.cache import STATS
    sc = scene if isinstance(scene, Scene) and not overrides else load_scene(scene, overrides)
    # before anything is planned: the engine runs the scene's integrator and its law
    # (invalid inputs)
    check_integrator(engine, sc.run.integrator)
    check_law(engine, sc)
    hits, t0 = STATS["hits"], time.perf_counter()
    plan = make_plan(sc)
    # what resolving the scene cost (the packing, mostly) and whether the cache served it
    plan.notes["plan_time"] = time.perf_counter() - t0
    plan.notes["packing_cached"] = STATS["hits"] > hits
    out = lifecycle.claim(out, exist, artifacts())
    write_inputs(plan, out, engine)
    return plan, out


def check_law(engine: str, scene: Scene) -> None:
    """An input error before anything is planned when ``engine`` does not run the scene's
    law (LAMMPS with a law that has no LAMMPS rendering)."""
    from lammpsgran.laws import law_class
    engine_class(engine).check_law(law_class(scene.contact.model))


def write_inputs(plan: Plan, out: Path, engine: str = DEFAULT_ENGINE) -> list[str]:
    """The run directory's inputs: scene.toml and what ``engine`` reads
    (:meth:`~lammpsgran.engines.base.Engine.write_inputs`); returns the names written."""
    out.mkdir(parents=True, exist_ok=True)
    (out / SCENE).write_text(plan.scene.to_toml())
    return [SCENE] + engine_class(engine).write_inputs(plan, out)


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


def machine_cores() -> int:
    """The machine's core count (:func:`os.cpu_count`): fixed for a machine, unlike its load."""
    import os
    return int(os.cpu_count() or 1)


def auto_ranks(plan: Plan, cores: int | None = None) -> tuple[int, dict]:
    """``--np auto`` (the default of ``lammpsgran run``): 2 ranks when the scene is above the
    measured crossover in atoms, the loop time they save (the measured 2-rank speedup at this
    size applied to the predicted 1-rank loop) exceeds what starting ``mpiexec`` costs, and
    the machine has 2 cores or more (``cores``, default :func:`machine_cores`); else 1
    (in-process).

    The choice depends on the scene and the machine only, never on what else runs (the
    load average): a 1-rank and a 2-rank run of a chaotic flow part by a diameter within
    seconds (issue 18: 1.47 d over 10^6 box steps), and the same command must give the same
    run.  On a busy machine 2 ranks may then run slower than 1; ``--np 1`` says so."""
    costs = measured_costs()
    crossover = costs.get("np_auto_crossover_atoms", 2000)
    overhead = costs.get("mpi_start_overhead_s", MPI_START_OVERHEAD_S)
    cores = machine_cores() if cores is None else int(cores)
    atoms = plan.system.n
    speedup = _two_rank_speedup(costs, atoms)
    ns = [v for k, v in costs.get("ns_per_disk_step", {}).items() if "1 rank" in k]
    ns1 = float(min(ns)) if ns else 50.0
    loop1 = 1e-9 * ns1 * atoms * plan.steps
    saving = loop1 * (1.0 - 1.0 / speedup) if speedup > 1 else 0.0
    n = 2 if atoms >= crossover and saving > overhead and cores >= 2 else 1
    if atoms < crossover:
        why = f"{atoms} atoms < the measured crossover of {crossover} atoms"
    elif saving > overhead and cores < 2:
        why = (f"{atoms} atoms >= the measured crossover of {crossover} atoms and 2 ranks "
               f"would pay ({speedup:.2f}x), but this machine has {cores} core")
    else:
        why = (f"{atoms} atoms >= the measured crossover of {crossover} atoms; 2 ranks "
               f"measured {speedup:.2f}x faster here would save ~{saving:.2g} s of a "
               f"~{loop1:.2g} s loop, {'more' if n == 2 else 'less'} than the {overhead:g} s "
               f"mpiexec start ({cores} cores here)")
    return n, {"choice": f"{n} MPI rank{'s' if n > 1 else ''}", "key": "ranks", "reason": why}


def rank_choice(plan: Plan, engine: str, nprocs) -> tuple[int, dict | None]:
    """The MPI ranks ``nprocs`` (a number or "auto") means for ``plan`` on ``engine``, and
    the ``choices`` entry of an "auto" that LAMMPS resolved (None otherwise)."""
    if nprocs != "auto":
        return nprocs, None
    return auto_ranks(plan) if engine_class(engine).mpi else (1, None)


def run_plan(plan: Plan, out: Path, *, engine: str = DEFAULT_ENGINE, nprocs=1,
             progress: bool = True, resume=None, previous: Manifest | None = None) -> Manifest:
    """Run a prepared ``plan`` (``out`` holds its scene.toml and the engine's inputs, see
    :func:`prepare`) on ``engine`` (a name of :data:`~lammpsgran.engines.ENGINE_NAMES`) with
    ``nprocs`` MPI ranks (or "auto"); writes and
    returns the manifest.  ``resume`` (a :class:`~lammpsgran.rundir.checkpoint.Checkpoint`,
    the outputs cut back to it) and ``previous`` (the manifest so far) continue a run: see
    :func:`resume_run`."""
    out = Path(out)
    engine_class(engine)        # an unknown engine is refused, naming the ones there are
    check_integrator(engine, plan.notes.get("integrator", DEFAULT_INTEGRATOR))
    nprocs, ranks = rank_choice(plan, engine, nprocs)
    runner = engine_for(engine, nprocs)
    setting = plan.scene.run.checkpoint_every
    runner.checkpoint_every = ckpt.interval(setting, plan.steps)
    runner.write_final_checkpoint = ckpt.enabled(setting)
    runner.resume_from = resume
    start = resume.step if resume is not None else 0
    if resume is None:
        ckpt.clear(out)       # a fresh run never leaves an older run's checkpoints behind
    manifest = base_manifest(plan, runner.name, runner.nprocs)
    if ranks:
        manifest.choices.append(ranks)
    segments = []
    if previous is not None:
        manifest.started = previous.started or manifest.started
        segments = list(previous.segments)
    manifest.checkpoint_every = runner.checkpoint_every
    started = time.time()
    segment = Segment(started=time.strftime("%Y-%m-%dT%H:%M:%S%z"), from_step=start,
                      engine=runner.name, nprocs=runner.nprocs)
    manifest.segments = segments + [segment]
    manifest.steps_done = start
    write_manifest(out, manifest)
    beat = lifecycle.Heartbeat(out, started, start)
    bar = _Progress(plan.steps, f"{plan.scene.name} [{engine}]", progress, start, beat)
    t0 = time.perf_counter()
    try:
        with stop_on_signals() as stop:
            result = runner.run(plan, out, bar)
            signal_name = stop.name if result.status == "interrupted" else None
        done = result.steps_done if result.steps_done is not None else (
            plan.steps if result.status == "ok" else None)
        if done is not None:
            bar(done)                 # the last callback came before the end: show 100%
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    timings = dict(result.timings)
    # the time loop alone: LAMMPS's own "Loop time" where there is one (under mpiexec the
    # process's wall time also holds MPI start, reading the deck and the setup)
    run_time = timings.get("loop_time", timings.get("run_time", wall))
    earlier = sum(float(g.wall_time or 0.0) for g in segments)
    manifest.versions.update(result.versions)
    segment.to_step, segment.wall_time, segment.status = done, wall, result.status
    manifest.status, manifest.message = result.status, result.message
    manifest.wall_time, manifest.timings, manifest.steps_done = earlier + wall, timings, done
    if done and result.status == "ok" and done > start:
        manifest.ns_per_atom_step = 1e9 * run_time / ((done - start) * plan.system.n)
    manifest.dump = {**asdict(plan.dump), **dump_summary(
        out, plan.system.n, (done or 0) // plan.dump_every + 1)}
    if result.status == "unstable":
        from lammpsgran.plan import conservative_dt
        suggestion = 0.5 * min(plan.dt, conservative_dt(plan.law, plan.system)[0])
        manifest.suggested_dt = suggestion
        manifest.message += f"; try run.dt = {suggestion:.3g} s"
    if result.status == "interrupted":
        manifest.signal = signal_name
        last = ckpt.list_checkpoints(out, runner.checkpoint_parts)
        where = (f"from its checkpoint at step {last[-1].step}" if last
                 else "from the start (no checkpoint yet)")
        manifest.message = (f"{manifest.completion}; `lammpsgran resume {out}` "
                            f"continues it {where}")
    write_manifest(out, manifest)
    lifecycle.remove_lock(out)
    ckpt.prune(out, runner.checkpoint_parts, keep=2)
    return manifest


def execute(plan: Plan, out, *, engine: str = DEFAULT_ENGINE, nprocs=1,
            progress: bool = False) -> Manifest:
    """Write ``plan``'s scene.toml and the engine's inputs into ``out`` and run it: the path
    for a plan a study changed (``dataclasses.replace(plan, ...)``) rather than one made from
    a scene."""
    out = lifecycle.claim(out, "replace", artifacts())
    write_inputs(plan, out, engine)
    return run_plan(plan, out, engine=engine, nprocs=nprocs, progress=progress)


#: what a resume may change: the run's length and its checkpoints, nothing of the physics
RESUMABLE_KEYS = ("run.steps", "run.duration", "run.checkpoint_every")
_LENGTH_KEYS = ("steps", "duration", "checkpoint_every", "dump_every")


def _physics(scene_dict: dict) -> dict:
    import copy
    d = copy.deepcopy(scene_dict)
    for k in _LENGTH_KEYS:
        d.get("run", {}).pop(k, None)
    return d


def resume_run(rundir, *, overrides=None, nprocs=None, progress: bool = True) -> Manifest:
    """Continue the run in ``rundir`` from its newest checkpoint: an interrupted or killed run
    to its end, or a finished one to a new length (``overrides`` ``run.steps=N`` or
    ``run.duration=T``).  The dumps are cut back to the checkpoint's step and appended to,
    so no frame appears twice; the manifest keeps one ``segments`` entry per stretch of
    running.  ``nprocs``: MPI ranks for LAMMPS (default: as before)."""
    rundir = Path(rundir)
    m = read_manifest(rundir)
    status = m.status
    # where the run stands is judged in one place, as `sweep` and `report` judge it
    state = lifecycle.run_state(rundir)
    if state.state == lifecycle.RUNNING:
        raise RunDirError(f"RUNDIR = {str(rundir)!r}: the run is still going (pid "
                          f"{(lifecycle.read_lock(rundir) or {}).get('pid')}); nothing to resume")
    if state.state == lifecycle.FAILED or status == "unstable":
        raise RunDirError(f"RUNDIR = {str(rundir)!r}: the run ended {status} ({m.message}); "
                          "resuming would repeat that: change the scene and run it again")
    for item in overrides or []:
        key = ".".join(parse_override(item)[0])
        if key not in RESUMABLE_KEYS:
            raise RunDirError(f"--set {item}: a resume continues the same physics; only "
                              f"{', '.join(RESUMABLE_KEYS)} may change")
    engine = m.engine or DEFAULT_ENGINE
    # dump_every and dt stay those of the run (dump_every 0 would follow the new length);
    # a scene.toml of lammpsgran 0.1 in today's schema (Run.scene)
    from lammpsgran.rundir.reader import Run
    sc = load_scene(Run(rundir).scene, [f"run.dump_every={int(m.dump_every)}",
                                        *(overrides or [])])
    check_integrator(engine, sc.run.integrator)
    plan = make_plan(sc)
    if plan.dt != m.dt or plan.system.n != m.n_atoms:
        raise RunDirError(f"RUNDIR = {str(rundir)!r}: scene.toml no longer resolves to this run "
                          f"(dt {plan.dt!r} vs {m.dt!r}, {plan.system.n} vs "
                          f"{m.n_atoms} atoms); was it edited, or lammpsgran changed?")
    done = m.steps_done or 0
    if state.state == lifecycle.FINISHED and plan.steps <= done:
        raise RunDirError(f"RUNDIR = {str(rundir)!r}: the run is complete ({done} steps); give "
                          f"--set run.steps=N with N > {done} (or a longer run.duration) to "
                          "extend it")
    try:
        runner_engine = engine_for(engine, 1 if nprocs in (None, "auto") else nprocs)
    except ValueError as exc:
        raise RunDirError(str(exc)) from None
    if nprocs is None:
        nprocs = m.nprocs
    usable = [c for c in ckpt.list_checkpoints(rundir, runner_engine.checkpoint_parts)
              if c.step <= plan.steps]
    resume = None
    for c in reversed(usable):
        if runner_engine.can_resume(c):
            resume = c
            break
    write_inputs(plan, rundir, engine)
    if resume is None:
        ckpt.remove_outputs(rundir)
    else:
        # LAMMPS's fix print, reopened in append mode, writes its (empty) title first: the
        # last row is left without its newline for it to complete
        ckpt.truncate_outputs(rundir, resume.step, thermo_final_newline=runner_engine.thermo_final_newline)
    return run_plan(plan, rundir, engine=engine, nprocs=nprocs, progress=progress,
                    resume=resume, previous=m)


def run_scene(scene, out, *, engine=DEFAULT_ENGINE, overrides=None, nprocs=1, progress=True,
              exist: str = "replace", on_plan=None) -> Manifest:
    """Run a scene into ``out``.  ``exist``: "refuse" (a non-empty ``out`` is an error),
    "force" (replace the run there), "replace" (the Python default: replace a run there,
    write into any other directory) or "resume" (continue or extend the run there if it is
    this scene, else start it).  ``on_plan(plan)`` is called before a fresh run starts."""
    if exist == "resume" and lifecycle.is_run_dir(out):
        return _resume_scene(scene, Path(out), overrides, engine, nprocs, progress)
    plan, out = prepare(scene, out, overrides, engine,
                        exist="refuse" if exist == "resume" else exist)
    if on_plan is not None:
        on_plan(plan)
    return run_plan(plan, out, engine=engine, nprocs=nprocs, progress=progress)


def _resume_scene(scene, out: Path, overrides, engine, nprocs, progress) -> Manifest:
    import tomllib
    sc = load_scene(scene, overrides)
    old = tomllib.loads((out / SCENE).read_text())
    if _physics(old) != _physics(sc.to_dict()):
        a, b = _physics(old), _physics(sc.to_dict())
        diff = sorted(f"{sec}.{k}" for sec in set(a) | set(b) if isinstance(a.get(sec), dict)
                      for k in set(a.get(sec, {})) | set(b.get(sec, {}))
                      if a.get(sec, {}).get(k) != b.get(sec, {}).get(k))
        raise RunDirError(f"--resume: {str(out)!r} holds a run of another scene (differs in "
                          f"{', '.join(diff) or 'name/description'}); give --force to replace "
                          "it or another --out")
    m = read_manifest(out)
    if m.engine != engine:
        raise RunDirError(f"--resume: {str(out)!r} was run with --engine {m.engine}, "
                          f"not {engine}")
    length = (f"run.steps={sc.run.steps}" if sc.run.steps else
              f"run.duration={sc.run.duration!r}")
    over = [length, f"run.checkpoint_every={sc.run.checkpoint_every!r}"
            if sc.run.checkpoint_every != "auto" else 'run.checkpoint_every="auto"']
    return resume_run(out, overrides=over, nprocs=nprocs, progress=progress)
