"""The frame loop: which frames a window holds, and one pass over the dumps that feeds every
analysis bound to a run (:func:`run_analyses`, :func:`run_windows`).

Each frame and contact frame in the union of the windows is parsed once, frames outside every
window are skipped unparsed, the contact geometry (:class:`~.contacts.Snapshot`) is computed
once per frame, and a dump cut short by a killed run ends the pass at its last complete frame.
Frames are read with the one run-directory reader (:class:`lammpsgran.rundir.reader.Run`,
behind ``lammpsgran.open_run``), so an analysis works on runs of either engine.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path

import numpy as np

from .contacts import Snapshot
from .errors import AnalysisInputError


def as_run(run_or_path):
    """A :class:`lammpsgran.rundir.reader.Run` from a Run or a path (clear error if not a
    run)."""
    if hasattr(run_or_path, "frames") and hasattr(run_or_path, "manifest"):
        return run_or_path
    if not isinstance(run_or_path, (str, Path)):
        raise TypeError(f"run = {run_or_path!r}: a Run (lammpsgran.open_run) or a "
                        "run-directory path; an analysis takes its run first, as in "
                        "MDAnalysis: CouetteProfiles(run, width=...)")
    from lammpsgran.rundir.reader import Run
    path = Path(run_or_path)
    if not path.is_dir():
        raise FileNotFoundError(f"{path} is not a run directory (no such directory)")
    return Run(path)


_BOUND = ("the run is bound when the analysis is made, as in MDAnalysis: "
          "CouetteProfiles(run).run(start=...), run_analyses([a, b], start=...)")


def _index(name: str, v):
    """A frame index or None; a run passed where an index goes says where the run goes."""
    if v is None:
        return None
    if isinstance(v, (str, Path)) or hasattr(v, "frame_steps"):
        raise TypeError(f"{name} = {v!r}: {_BOUND}")
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
        raise AnalysisInputError(name, v, "a whole frame index (negative counts from the end, "
                                 "as in MDAnalysis), or None; times go in t_start / t_stop [s]")
    return int(v)


def _check_window(start, stop, step, t_start, t_stop):
    start, stop, step = _index("start", start), _index("stop", stop), _index("step", step)
    if step is not None and step < 1:
        raise AnalysisInputError("step", step, "a whole number >= 1, or None (one pass reads "
                                 "the dumps forward: no negative step)")
    check_time_window(t_start, t_stop)
    return start, stop, step


def check_time_window(t_start, t_stop) -> None:
    """A clear error unless ``t_start``/``t_stop`` are times >= 0 [s] (or None) in order."""
    for name, v in (("t_start", t_start), ("t_stop", t_stop)):
        if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and math.isfinite(v) and v >= 0):
            raise AnalysisInputError(name, v, "a time >= 0 [s], or None")
    if t_start is not None and t_stop is not None and t_stop < t_start:
        raise AnalysisInputError("t_stop", t_stop, f"a time >= t_start = {t_start} s")


def _in_time(time: float, t_start, t_stop) -> bool:
    if t_start is not None and time < t_start - 1e-12 * max(1.0, abs(t_start)):
        return False
    if t_stop is not None and time > t_stop + 1e-12 * max(1.0, abs(t_stop)):
        return False
    return True


def _frame_list(frames, n: int) -> list[int]:
    """Sorted distinct frame indices from ``frames``: integers (negative from the end) or a
    boolean mask of the ``n`` frames, as MDAnalysis's ``run(frames=)`` takes them."""
    if isinstance(frames, (set, frozenset)):
        frames = sorted(frames, key=lambda k: (not isinstance(k, numbers.Integral), str(k)))
    arr = np.asarray(frames)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise AnalysisInputError("frames", f"a boolean mask of shape {arr.shape}",
                                     f"a mask of the {n} frames, or frame indices")
        return [int(k) for k in np.flatnonzero(arr)]
    if arr.size and (arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer)):
        raise AnalysisInputError("frames", frames, "frame indices (negative counts from the "
                                 "end) or a boolean mask of the frames")
    idx = arr.astype(int)
    bad = (idx < -n) | (idx >= n)
    if bad.any():
        raise AnalysisInputError("frames", int(idx[bad][0]), f"a frame index in [-{n}, {n - 1}]"
                                 " (the frames of traj.dump)")
    return sorted({int(k) % n for k in idx}) if n else []


def frame_times(run) -> tuple[float, float, int]:
    """(first, last frame time [s], number of frames) of a run's ``traj.dump`` (from the
    headers alone)."""
    dt = float(run.manifest.dt or 0.0)
    steps = run.frame_steps()
    if not steps:
        raise AnalysisInputError("RUNDIR", str(run.path), "a run directory whose traj.dump "
                                 "holds at least one complete frame")
    return steps[0] * dt, steps[-1] * dt, len(steps)


def chosen_frames(run, start=None, stop=None, step=None, t_start=None, t_stop=None,
            frames=None) -> list[int]:
    """Frame indices of ``run`` in a window: ``start:stop:step`` as a Python slice of the
    frames (negative indices count from the end, as MDAnalysis's ``check_slice_indices``
    reads them) or ``frames`` (indices or a boolean mask; not with start/stop/step), then
    narrowed to the times ``[t_start, t_stop]`` [s]; a clear error when it holds none."""
    start, stop, step = _check_window(start, stop, step, t_start, t_stop)
    dt = float(run.manifest.dt or 0.0)
    steps = run.frame_steps()
    n_all = len(steps)
    if frames is not None:
        if not (start is None and stop is None and step is None):
            raise AnalysisInputError("frames", "given with start/stop/step", "either frames or "
                                     "start/stop/step, not both (as in MDAnalysis)")
        candidates = _frame_list(frames, n_all)
    else:
        candidates = range(*slice(start, stop, step).indices(n_all))
    chosen = [k for k in candidates if _in_time(steps[k] * dt, t_start, t_stop)]
    if not chosen:
        raise AnalysisInputError(
            "frame window", {"start": start, "stop": stop, "step": step, "t_start": t_start,
                             "t_stop": t_stop, **({"frames": "..."} if frames is not None
                                                  else {})},
            f"a window holding at least one of the {n_all} frames of {run.path / 'traj.dump'}"
            + (f" (t = {steps[0] * dt:.4g} to {steps[-1] * dt:.4g} s)" if n_all else ""))
    return chosen


def shared_run(analyses):
    """The one Run that every analysis of a pass is bound to (a clear error otherwise)."""
    runs = {}
    for a in analyses:
        if not callable(getattr(a, "_frame", None)):
            raise TypeError(f"{a!r} is not an analysis of frames (lammpsgran.analysis."
                            "Analysis): it has no frame loop to share")
        if a._run is None:
            raise AnalysisInputError(type(a).__name__, "made without a run",
                                     f"{type(a).__name__}(run, ...) with a Run or a path")
        runs.setdefault(str(Path(a._run.path).resolve()), a._run)
    if len(runs) != 1:
        raise AnalysisInputError("analyses", sorted(runs) or "none",
                                 "analyses bound to one run directory (one pass reads one run)")
    return next(iter(runs.values()))


def run_analyses(analyses, start=None, stop=None, step=None, frames=None, verbose=None, *,
                 t_start=None, t_stop=None):
    """Drive several :class:`~lammpsgran.analysis.base.Analysis` objects, all bound to one run, through **one**
    pass over its frames (each frame and contact frame in the window parsed once, frames
    outside it not at all, the contact geometry computed once).  ``start``/``stop``/``step``
    or ``frames``: frame indices as MDAnalysis's ``run`` takes them; ``t_start``/``t_stop``
    [s]: a time window (inclusive) narrowing them; ``verbose``: a progress bar (default: if
    any analysis was made with ``verbose=True``).  Returns the analyses."""
    analyses = list(analyses)
    if not analyses:
        raise AnalysisInputError("analyses", [], "at least one frame analysis")
    shared_run(analyses)
    if verbose is None:
        verbose = any(a._verbose for a in analyses)
    window = {"start": start, "stop": stop, "step": step, "frames": frames,
              "t_start": t_start, "t_stop": t_stop}
    return run_windows([(analyses, window)], verbose=verbose)


def run_windows(groups, *, verbose: bool = False):
    """Several :func:`run_analyses` calls, each with its own window, in **one** pass over
    the dumps: ``groups`` is a list of ``(analyses, window)`` with ``window`` a dict of
    ``start, stop, step, t_start, t_stop`` (or ``frames``), every analysis bound to the same
    run.  Every frame in the union of the windows is parsed once and handed to the analyses
    whose window holds it (a 10^5-disk gzip run decompresses its dumps once instead of once
    per figure).  Returns the groups' analyses, in order, each finished exactly as
    :func:`run_analyses` would finish it.  ``verbose``: a bar over the frames on stderr,
    shown once the pass has taken 2 s.  A dump cut short (a killed run) ends the pass at
    its last complete frame."""
    groups = [(list(analyses), window) for analyses, window in groups]
    run = shared_run([a for analyses, _ in groups for a in analyses])
    plan = [(analyses, chosen_frames(run, **(window or {}))) for analyses, window in groups]
    everything = sorted(set().union(*(set(c) for _, c in plan)))
    member = [(a, set(c)) for analyses, c in plan for a in analyses]
    got = _loop([a for a, _ in member], run, everything, {id(a): c for a, c in member},
                verbose)
    for analyses, c in plan:
        idx = [k for k in c if k in got]
        if not idx:
            raise AnalysisInputError("traj.dump", str(run.path / "traj.dump"),
                                     "complete frames in the window (the file is cut short)")
        for a in analyses:
            a._end(np.asarray(idx, dtype=int), np.asarray([got[k] for k in idx]))
    return [a for analyses, _ in plan for a in analyses]


def _loop(analyses, run, chosen: list[int], only: dict, verbose: bool = False) -> dict:
    """One pass over the frames ``chosen`` (the others are skipped by the run-directory
    reader without parsing); ``only``: id(analysis) -> the frame indices it takes.  Returns
    {index: time [s]} of the frames read (fewer than chosen when the dump is cut short)."""
    dt = float(run.manifest.dt or 0.0)
    roles = run.roles()
    need_contacts = any(a.needs_contacts for a in analyses)
    for a in analyses:
        a._begin()
    keep = set(chosen)
    contacts = run.contacts(frames=keep) if need_contacts else None
    pending = None
    read = {}
    from lammpsgran.progress import bar as progress_bar
    bar = progress_bar(len(chosen), f"{run.path.name}: frames", "frame", delay=2.0,
                       leave=False, enabled=bool(verbose), mininterval=0.1)
    for index, frame in zip(chosen, run.frames(frames=keep)):
        bar.update()
        time = frame.step * dt
        cf = None
        if contacts is not None:
            # contacts.dump holds the same steps as traj.dump; skip any extra ones
            while pending is None or pending.step < frame.step:
                pending = next(contacts, None)
                if pending is None:
                    break
            if pending is not None and pending.step == frame.step:
                cf = pending
        snap = Snapshot(frame, cf, index, time, roles)
        for a in analyses:
            if index in only[id(a)]:
                a._frame(snap)
        read[index] = time
    bar.close()
    return read
