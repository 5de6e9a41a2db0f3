"""Running the Couette study on Dask: submission, continuation of runs not steady,
resumption, and its wall time.

:func:`run_study` submits every group's sweeps replica by replica
(:func:`~.design.replica_plan`: the slow wheels last), analyses every finished run on the
workers (:mod:`.analysis`), continues each run that is not steady from its last checkpoint
by its own length (``extend`` rounds at most; the sweep keeps an extended run as its point's,
:func:`lammpsgran.rundir.lifecycle.extends_scene`) and analyses it again, renders G^2 of
one replica per packing fraction, computes the study's results (:func:`.results.compute`),
writes them as ``study.json`` and hands them to the page writer it is given.

The study directory::

    runs/<group>/seed<k>/  one sweep per group and replica (sweep.toml, results.csv, a run
                           directory per packing fraction)
    analysis/<group>/      each run's analysis as JSON (a killed study does not analyse it
                           again)
    study.json             the results (:mod:`.results`) and every run's analysis
    sessions.json          each invocation's wall time and its split
    report.html            the page, figures/*.png with a CSV of each, table.csv, ...

Re-running the same command into the same directory resumes it: finished runs and analyses
are kept, interrupted runs resume from their checkpoints.  Ctrl-C or SIGTERM stop it cleanly
(the workers' runs are interrupted, resumable runs) and log the session.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from lammpsgran.plotting import write_json

from .analysis import analyze_cached, g2_point, stress_optic_for
from .design import Group, StudySpec, define, expected_points, replica_plan

SESSIONS = "sessions.json"
STUDY_JSON = "study.json"


def _rows(table) -> list[dict]:
    if hasattr(table, "to_dict"):
        return table.to_dict("records")
    return list(table)


def _finished(out: Path, groups) -> int:
    """How many of the design's runs are finished (:func:`finished_runs`'s judge): a
    directory left by a grid or group no longer in the design is not counted."""
    return len(finished_runs(out, groups)[0])


def sweep_dir(out: Path, group: Group, seed: int) -> Path:
    return Path(out) / "runs" / group.name / f"seed{seed}"


def finished_runs(out: Path, groups) -> tuple[list[tuple], list[dict]]:
    """The study's finished run directories ``[(group, rundir), ...]`` (one judge:
    :func:`lammpsgran.rundir.lifecycle.run_state`) and the runs that are not finished, each
    with its state (``new``: never started; ``interrupted``: stopped, resumable; ``failed``
    with the run's message)."""
    from lammpsgran.rundir.lifecycle import FINISHED, run_state
    from lammpsgran.scene import load_scene
    done, missing = [], []
    for g, seed in replica_plan(groups):
        d = sweep_dir(out, g, seed)
        found = {}
        for rd in sorted(d.glob("*/scene.toml")) if d.is_dir() else []:
            try:
                phi = round(float(load_scene(rd).particles.packing_fraction), 6)
            except Exception:  # noqa: BLE001 - a half-written run dir is simply not done
                continue
            st = run_state(rd.parent)
            # a sweep whose grid changed may leave a stale directory at the same fraction
            # (an interrupted point of the old grid): the finished one is the point's
            if phi not in found or (st.state == FINISHED and found[phi][1].state != FINISHED):
                found[phi] = (rd.parent, st)
        for phi in g.fractions:
            rd, st = found.get(round(float(phi), 6), (None, None))
            if st is not None and (st.state == FINISHED or continuation_stopped(rd, st)):
                done.append((g, rd))
            else:
                missing.append({"group": g.name, "role": g.role, "mu": g.mu,
                                "omega": g.omega, "phi": float(phi), "seed": seed,
                                "state": st.state if st is not None else "new",
                                "message": getattr(st, "message", "") if st else ""})
    return done, missing


def continuation_stopped(rundir, state) -> bool:
    """A finished run whose continuation (:func:`extend_run`) was stopped -- a study stopped
    at a deadline while it extended runs not steady: its first segment ran its whole length
    and ended ok, a later one was interrupted.  Such a run is used as it stands (every frame
    written so far is analysed; it is not continued again)."""
    from lammpsgran.rundir.lifecycle import INTERRUPTED, read_manifest
    if state.state != INTERRUPTED or state.segments < 2:
        return False
    try:
        segs = read_manifest(rundir).segments
    except (OSError, ValueError):
        return False
    return segs[0].status == "ok"


def extend_run(rundir, duration: float) -> dict:
    """Continue the finished run in ``rundir`` from its last checkpoint to ``duration`` [s]
    of shear (:func:`lammpsgran.engines.orchestrator.resume_run`, on a worker); returns its
    status and message, never raises for the run's own failure (the run stays as it was)."""
    from lammpsgran.engines.orchestrator import resume_run
    try:
        m = resume_run(rundir, overrides=[f"run.duration={float(duration)!r}"],
                       progress=False)
        return {"rundir": str(rundir), "status": m.status, "message": m.message}
    except Exception as exc:  # noqa: BLE001 - reported on the page, the study goes on
        return {"rundir": str(rundir), "status": "error",
                "message": f"{type(exc).__name__}: {exc}"}


def extend_and_analyze(rundir, duration: float, cache) -> tuple[dict, dict]:
    """:func:`extend_run`, then :func:`~.analysis.analyze_cached` of the run as it stands
    (one task on a worker)."""
    return extend_run(rundir, duration), analyze_cached(rundir, cache)


def extension_due(group: Group, point: dict, extend: int) -> float | None:
    """The run length [s] to continue a run not steady to (one more of its group's length),
    or None when it is steady or already ``extend`` times extended."""
    if point.get("steady_reached") or extend <= 0:
        return None
    done = float(point.get("duration") or 0.0)
    k = round(done / group.duration)       # lengths run so far (the manifest's steps x dt)
    if k >= extend + 1 or done <= 0:
        return None
    return group.duration * (k + 1)


# ------------------------------------------------------------------------- signals, logs
_STOPPED_BY = {"name": "SIGINT"}   # which signal stopped the study (the CLI's exit status)


@contextmanager
def _term_as_interrupt():
    """SIGTERM stops the study as Ctrl-C does (the runs are resumable either way)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        _STOPPED_BY["name"] = "SIGTERM"
        raise KeyboardInterrupt

    _STOPPED_BY["name"] = "SIGINT"
    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def logged_sessions(out: Path) -> list[dict]:
    """The sessions ``out/sessions.json`` holds (none for a new study)."""
    try:
        return json.loads((Path(out) / SESSIONS).read_text())
    except (OSError, ValueError):
        return []


SESSION_KEYS = ("runs_s", "extend_s", "analysis_s", "g2_s", "results_s", "report_s",
                "total_s", "finished_only", "interrupted")


def session_row(timing: dict, before: int, after: int) -> dict:
    """One invocation's line of ``sessions.json``: its wall times and the finished runs
    before and after it."""
    return {"ended_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "cluster": timing.get("cluster"), "finished_before": before,
            "finished_after": after, **{k: timing.get(k) for k in SESSION_KEYS},
            "worker_run_s": timing.get("worker_run_s")}


def record_session(out: Path, timing: dict, before: int, after: int) -> list[dict]:
    """Append this invocation (its wall times, and the finished runs before and after it) to
    ``out/sessions.json`` and return every session so far: a study that was stopped and
    resumed is the sum of its sessions."""
    sessions = [*logged_sessions(out), session_row(timing, before, after)]
    write_json(Path(out) / SESSIONS, sessions)
    return sessions


def _results(futures, each=None) -> list:
    """The futures' results in their order, read as each finishes (a Ctrl-C in between
    leaves no half-done gather behind to print its error when the workers stop);
    ``each(n, k, result)`` is called as the n-th result (of future k) comes in."""
    from distributed import as_completed
    slot = {f.key: k for k, f in enumerate(futures)}
    out = [None] * len(futures)
    for n, f in enumerate(as_completed(futures), 1):
        k = slot[f.key]
        out[k] = f.result()
        if each is not None:
            each(n, k, out[k])
    return out


def _stopped(session, out, groups, timing, reused, n_runs, t0, jobs=()):
    """Ctrl-C or SIGTERM: stop the workers (the runs they had are interrupted and resume
    next time), log the session, and return the :class:`SweepInterrupted` to raise."""
    from lammpsgran import sweep as sw
    if session.owns_cluster:
        session.stop_workers()
    for job in jobs:
        job.cancel()
    timing.setdefault("runs_s", time.perf_counter() - t0)
    timing["total_s"] = time.perf_counter() - t0
    timing["interrupted"] = True
    finished = _finished(out, groups)
    record_session(out, timing, reused, finished)
    return sw.SweepInterrupted(finished, n_runs, out, signal=_STOPPED_BY["name"])


def _extend_unsteady(out, spec, session, done, caches, points, timing, reused, n_runs, say,
                     t0) -> list:
    """Continue every finished run not steady by its group's length, round by round (at
    most ``spec.extend`` rounds), on the workers, and analyse it again; returns the points
    (the same order as ``done``).  Ctrl-C or SIGTERM stops it as it stops the runs: the
    extended runs are interrupted runs that the next invocation resumes."""
    client = session.client
    groups = spec.groups()
    t1 = time.perf_counter()
    timing["extended"] = timing.get("extended", {})
    failed = set()      # runs whose extension did not end ok: not tried again
    pending = []        # futures in flight, cancelled on a stop
    with _term_as_interrupt():
        try:
            for _ in range(spec.extend):
                due = [(i, extension_due(g, p, spec.extend)) for i, ((g, _), p)
                       in enumerate(zip(done, points)) if i not in failed]
                # the cheapest first, as the runs go (the slowest wheels last): a study
                # stopped at a deadline has continued as many runs as it could, and a
                # continuation of a slow wheel (~1 worker-hour at 0.03 rad/s) does not hold
                # up the minutes-long ones
                due = sorted([(i, d) for i, d in due if d is not None],
                             key=lambda item: points[item[0]]["wall_time"])
                if not due:
                    break
                say(f"study couette: {len(due)} run{'s' if len(due) != 1 else ''} not "
                    f"steady: continuing each by its own length ("
                    + ", ".join(f"{done[i][0].name}/{done[i][1].parent.name}/"
                                f"{points[i]['name']} to {d:.4g} s" for i, d in due[:4])
                    + (", ..." if len(due) > 4 else "") + ")")
                futures = [client.submit(extend_and_analyze, str(done[i][1]), d, caches[i],
                                         pure=False) for i, d in due]
                pending.extend(futures)

                def arrived(n, k, result, due=due):     # progress, run by run
                    end, point = result
                    i, d = due[k]
                    key = f"{done[i][0].name}/{done[i][1].parent.name}/{done[i][1].name}"
                    timing["extended"][key] = {"to_s": d, "status": end["status"],
                                              "message": end["message"]}
                    points[i] = point
                    if end["status"] != "ok":
                        failed.add(i)
                        say(f"study couette: {key}: the extension ended {end['status']} "
                            f"({end['message']}); the run is judged as it stands")
                    say(f"study couette: continued {n} of {len(due)}: {key} to {d:.4g} s, "
                        + ("steady" if point.get("steady_reached") else "not steady")
                        + f" ({time.perf_counter() - t0:.0f} s)")

                again = [point for _, point in _results(futures, arrived)]
                pending.clear()
                steady = sum(bool(p.get("steady_reached")) for p in again)
                say(f"study couette: {steady} of {len(due)} continued runs steady now "
                    f"({time.perf_counter() - t0:.0f} s)")
        except KeyboardInterrupt:
            timing["extend_s"] = time.perf_counter() - t1
            raise _stopped(session, out, groups, timing, reused, n_runs, t0, pending) from None
    timing["extend_s"] = time.perf_counter() - t1
    return points


def run_study(out, spec: StudySpec | None = None, *, workers: int | None = None,
              scheduler: str | None = None, progress: bool = False, log=None,
              finished_only: bool = False, write_page=None) -> dict:
    """Run the study into ``out`` (a directory); returns its results
    (:func:`.results.compute`, also ``out/study.json``).  ``write_page(results, out)``: the
    page's writer, called with them (the command line passes
    :func:`lammpsgran.report.couette_study_report.write_report`; None: results only, no
    page).  ``workers``: local Dask worker processes (default: the cores); ``scheduler``:
    the address of a running Dask scheduler instead.  Re-running into the same ``out``
    resumes it (finished runs and their analyses are kept); Ctrl-C or SIGTERM stop the
    workers and raise :class:`~lammpsgran.sweep.SweepInterrupted`.  ``finished_only``: run
    nothing; analyse the runs finished so far and write the results (and page), which list
    every run not done (a study stopped at a deadline)."""
    from lammpsgran import sweep as sw
    from .results import compute, wall_time
    say = log or (lambda line: None)
    spec = spec or define()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    groups = spec.groups()
    plan = replica_plan(groups)
    n_runs = sum(g.runs for g in groups)
    reused = _finished(out, groups)
    t0 = time.perf_counter()
    session = sw.start_session(workers=workers, scheduler=scheduler, runs=n_runs)
    say(f"study couette: {n_runs} runs in {len(groups)} groups on {session.description} "
        f"({reused} finished before); the walls' friction {spec.wall_mu:g}"
        + ("; running nothing (--finished-only)" if finished_only else ""))
    jobs = []
    timing = {"cluster": session.description, "n_runs": n_runs, "reused_runs": reused,
              "finished_only": finished_only}
    try:
        if not finished_only:
            with _term_as_interrupt():
                try:
                    executor = sw.SweepExecutor(session.client)
                    for g, seed in plan:
                        # force: the group's directory is the study's own; a changed
                        # option replaces its definition and keeps every run whose scene
                        # is unchanged (the sweep's rule), instead of refusing to resume
                        jobs.append((g, seed, executor.submit(
                            g.scene, g.grid, sweep_dir(out, g, seed),
                            set=[*g.overrides, f"particles.seed={seed}"],
                            engine=spec.engine, force=True)))
                    for g, seed, job in jobs:
                        rows = _rows(job.result(progress=False))
                        ok = sum(r.get("status") == "ok" for r in rows)
                        say(f"study couette: {g.name} seed {seed}: {ok} of {len(rows)} runs "
                            f"ok ({time.perf_counter() - t0:.0f} s, {_finished(out, groups)} of "
                            f"{n_runs} finished)")
                except KeyboardInterrupt:
                    raise _stopped(session, out, groups, timing, reused, n_runs, t0,
                                   [job for *_, job in jobs]) from None
        timing["runs_s"] = time.perf_counter() - t0
        done, missing = finished_runs(out, groups)
        caches = [str(out / "analysis" / g.name / rd.parent.name / f"{rd.name}.json")
                  for g, rd in done]
        say(f"study couette: {len(done)} of {n_runs} runs finished"
            + (f" ({len(missing)} not: listed on the page)" if missing else "")
            + "; analysing them")
        t1 = time.perf_counter()
        client = session.client
        with _term_as_interrupt():
            try:
                points = _results(client.map(analyze_cached, [str(rd) for _, rd in done],
                                             caches, pure=False))
            except KeyboardInterrupt:
                raise _stopped(session, out, groups, timing, reused, n_runs, t0) from None
        timing["analysis_s"] = time.perf_counter() - t1
        if not finished_only and spec.extend:
            points = _extend_unsteady(out, spec, session, done, caches, points, timing,
                                      reused, n_runs, say, t0)
        for (g, _), p in zip(done, points):
            p.update(group=g.name, role=g.role)
            p.pop("_manifest_mtime_ns", None)
        t1 = time.perf_counter()
        # G^2 of one replica per packing fraction at the friction scan's wheel speed: the
        # images cost a full elastic solve each and the calibration needs only the spread
        # of pressures
        g2_runs = [p for p in points if p["role"] == "rate" and p["omega"] == spec.scan_omega
                   and p["seed"] == min(q["seed"] for q in points if q["group"] == p["group"])]
        g2, C = [], math.nan
        if points and spec.g2_frames:
            loaded = max(g2_runs or points, key=lambda p: p["mean_pressure"]
                         if math.isfinite(p["mean_pressure"] or math.nan) else -1)
            with _term_as_interrupt():
                try:
                    C = _results([client.submit(stress_optic_for, loaded["rundir"],
                                                pure=False)])[0]
                    g2 = _results(client.map(g2_point, [p["rundir"] for p in g2_runs],
                                             [C] * len(g2_runs),
                                             [p["t_start"] for p in g2_runs],
                                             [spec.g2_frames] * len(g2_runs), pure=False))
                except KeyboardInterrupt:
                    raise _stopped(session, out, groups, timing, reused, n_runs, t0) from None
        timing["g2_s"] = time.perf_counter() - t1
    finally:
        session.close()
    timing["worker_run_s"] = {g.name: sum(p["wall_time"] for p in points
                                          if p.get("group") == g.name) for g in groups}
    t1 = time.perf_counter()
    study = {"spec": spec.as_dict(), "groups": [g.__dict__ | {"turns": g.turns}
                                                for g in groups],
             "points": points, "g2": g2, "stress_optic": C, "missing": missing,
             "expected": len(expected_points(groups)), "timing": timing,
             "sessions": [*logged_sessions(out), session_row(timing, reused,
                                                              len(done))]}
    results = compute(study)
    timing["results_s"] = time.perf_counter() - t1
    results["wall_time"] = wall_time(study["sessions"][:-1]
                                     + [session_row(timing, reused, len(done))])
    write_json(out / STUDY_JSON, results)
    t1 = time.perf_counter()
    if write_page is not None:
        write_page(results, out)
    timing["report_s"] = time.perf_counter() - t1
    timing["total_s"] = time.perf_counter() - t0
    sessions = record_session(out, timing, reused, len(done))
    # study.json gets this session's page time too (the page itself cannot quote it)
    results["wall_time"] = wall_time(sessions)
    results["sessions"] = sessions
    write_json(out / STUDY_JSON, results)
    say(f"study couette: results in {out / STUDY_JSON}"
        + (f", the page at {out / 'report.html'}" if write_page is not None else "")
        + f" ({timing['total_s']:.0f} s in all)")
    return results
