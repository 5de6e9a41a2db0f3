"""The sweep directory: where each point's run directory stands (:func:`run_state`: the
judgment ``resume`` makes, or ``changed`` when its scene is not the point's), and
:func:`prepare`, which checks a directory against a sweep, writes ``sweep.toml`` and sorts
the points into finished and to run (a :class:`Plan`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .definition import SWEEP_FILE, SweepSpec, _saved_definition
from .errors import SweepError
from .table import _write_atomic


CHANGED = "changed"


def run_state(rundir: Path, resolved: dict):
    """Where a point's run directory stands: :func:`lammpsgran.rundir.lifecycle.run_state`
    (``new``, ``running``, ``interrupted``, ``finished``, ``failed``: the judgment ``resume``
    and ``report`` make too), or ``changed`` when its ``scene.toml`` is not this point's
    resolved scene (:func:`lammpsgran.rundir.lifecycle.same_scene`).  A re-run of the sweep
    keeps ``finished`` runs, resumes ``interrupted`` ones from their newest checkpoint (from
    step 0 when there is none) and runs ``new``, ``failed`` and ``changed`` ones from the
    start.  A run extended past the point's length by ``resume`` (``--steps N``,
    :func:`lammpsgran.rundir.lifecycle.extends_scene`: the point's run is its first part) is
    the point's run, finished or to be resumed to its new end, never run again from step 0;
    its row reports the longer run.  Returns a :class:`~lammpsgran.rundir.lifecycle.RunState`."""
    import dataclasses
    from lammpsgran.rundir import lifecycle
    st = lifecycle.run_state(rundir)
    if st.state != lifecycle.NEW and (Path(rundir) / "scene.toml").exists() \
            and not lifecycle.same_scene(rundir, resolved) \
            and not (st.state in (lifecycle.FINISHED, lifecycle.INTERRUPTED)
                     and lifecycle.extends_scene(rundir, resolved)):
        return dataclasses.replace(st, state=CHANGED)
    return st


@dataclass
class Plan:
    """What a sweep directory needs: every point's job, and which of them run."""

    spec: SweepSpec
    out: Path
    jobs: list          # every point, in order
    todo: list          # the jobs to run
    states: dict        # name -> run_state (a RunState) before the sweep started

    def describe(self) -> str:
        """"3 runs in DIR: 1 finished, 2 to run (1 resumed from a checkpoint, 1 from step
        0)", or "... every run finished: nothing to run" for a finished sweep."""
        n = len(self.jobs)
        head = f"{n} run{'s' if n != 1 else ''} in {self.out}: "
        if not self.todo:
            return head + ("every run finished: nothing to run; the table is rebuilt from "
                           "the run directories")
        todo = [self.states[j["name"]] for j in self.todo]
        resumed = sum(1 for st in todo if st.resumable)
        running = sum(1 for st in todo if st.state == "running")
        fresh = len(todo) - resumed - running
        parts = [f"{resumed} resumed from a checkpoint"] if resumed else []
        parts += [f"{fresh} from step 0"] if fresh else []
        parts += [f"{running} still running elsewhere"] if running else []
        return head + f"{n - len(todo)} finished, {len(todo)} to run ({', '.join(parts)})"


def prepare(spec: SweepSpec, out, *, force: bool = False) -> Plan:
    """Check ``out`` against ``spec`` (refusing another sweep's directory unless ``force``),
    write ``sweep.toml``, and sort the points into finished and to run."""
    out = Path(out).resolve()
    saved = _saved_definition(out)
    if saved is not None and saved != spec.definition() and not force:
        now = spec.definition()
        differ = [k for k in now if saved.get(k) != now[k]]
        raise SweepError("--out", str(out), "holds a different sweep (its sweep.toml differs "
                         f"in: {', '.join(differ)}); give another --out, or --force to replace "
                         "the definition (runs whose scene is unchanged are kept)")
    if saved is None and out.is_dir() and any(p.name != SWEEP_FILE for p in out.iterdir()):
        if not force:
            raise SweepError("--out", str(out), "exists and is not a sweep directory (no "
                             f"{SWEEP_FILE}); give a new or empty directory, or --force")
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(out / SWEEP_FILE, spec.to_toml().encode())
    jobs, todo, states = [], [], {}
    for p in spec.points:
        job = {**p.as_job(), "scene": spec.data, "overrides": spec.set + list(p.overrides),
               "resolved": spec.resolved[p.name], "rundir": str(out / p.name),
               "engine": spec.engine, "np": spec.np}
        jobs.append(job)
        states[p.name] = run_state(out / p.name, job["resolved"])
        if states[p.name].state != "finished":
            todo.append(job)
    return Plan(spec, out, jobs, todo, states)
