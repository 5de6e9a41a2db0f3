"""Analysis objects over a run directory, in the MDAnalysis / freud shape.

Two bases:

* :class:`Analysis` -- freud style, for analyses that are not a loop over frames (a timestep
  sweep, the thermo series): ``compute(...)`` returns ``self``, results are properties, reading
  one before ``compute`` says what to call.
* :class:`FrameAnalysis` -- MDAnalysis style (the contract of
  ``MDAnalysis.analysis.base.AnalysisBase``): the run is bound at construction,
  ``CouetteProfiles(run, width=...)`` with a Run or a path; ``.run(start=, stop=, step=,
  frames=, verbose=)`` (plus ``t_start=``/``t_stop=`` in seconds) owns the loop over the
  trajectory frames and their contact frames and returns ``self``; afterwards ``results``
  is an ``MDAnalysis.analysis.results.Results`` (``a.results.pressure``, with
  ``a.results.pressure_err``; ``a.units["pressure"]``), and ``frames``, ``times`` [s],
  ``n_frames`` say which frames were analysed; ``a.plot(path_or_ax)`` draws them.
  Subclasses implement ``_prepare`` (once), ``_single_frame(snap)`` (one frame, returns the
  frame's *samples*) and ``_derive(mean)`` (results from averaged samples).

Why not subclass ``AnalysisBase``: its loop is one analysis over one MDAnalysis reader,
indexed frame by frame.  Here :func:`run_windows` drives every analysis of a report
through one pass over ``traj.dump`` and ``contacts.dump`` together (each parsed once, the
contact geometry computed once, frames outside every window skipped unparsed, a dump cut
short by a killed run ending the pass at its last complete frame), and averages each
frame's samples in time blocks for the errors.  An ``AnalysisBase`` subclass would need an
MDAnalysis reader that attaches the contact frame to each timestep and would still read the
dumps once per analysis.  So the base matches the contract instead: the same constructor,
``run`` signature and attributes; what differs (a frame argument to ``_single_frame``, time
windows, forward-only steps, an error for an empty window) is in the README's analysis
section.

Averages and errors
-------------------
A frame's samples are additive quantities (masses, momenta, force-moment sums deposited on a
grid, counts, ...).  The time average of every sample is taken first; results, which may be
non-linear in the samples (velocity = momentum / mass, mu = tau / P, a fitted decay length),
are derived from the averages.  Errors come from **block averaging over time** (Flyvbjerg &
Petersen, J. Chem. Phys. 91, 461 (1989)): the analysed frames are cut into consecutive blocks
of ``block_frames`` frames, the results are derived from each block's averages, and

    err = std(block results, ddof=1) / sqrt(n_blocks).

Blocks are built on the fly (pairs merge whenever ``2 * blocks`` are complete), so the loop
needs neither the frame count in advance nor memory for every frame: ``n_blocks`` ends
between ``blocks`` and ``2 * blocks - 1`` (fewer when there are fewer frames; frames of an
incomplete last block count in the mean, not in the error).  The error is honest only when a
block is longer than the correlation time of the quantity: ``block_time`` [s] says how long a
block is.  With fewer than 2 blocks every error is NaN.

Frames are read with the one run-directory reader (:class:`lammpsgran.rundir.reader.Run`, behind ``lammpsgran.open_run``), so an analysis
works on runs of either engine.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from lammpsgran.errors import InputError

DEFAULT_BLOCKS = 8


class NotComputedError(AttributeError):
    pass


class AnalysisInputError(InputError):
    """Bad input to an analysis: names the parameter, the value and what is allowed."""

    @property
    def name(self) -> str:
        return self.key


class Analysis:
    """freud-style base: ``compute(...) -> self``; results as properties."""

    _results: tuple[str, ...] = ()
    _how = ".compute(run)"

    def __init__(self):
        self._computed = False

    def _require(self):
        if not self._computed:
            raise NotComputedError(f"{type(self).__name__}: call {self._how} before reading "
                                   "its results")

    def compute(self, run) -> "Analysis":  # pragma: no cover - abstract
        raise NotImplementedError


# ------------------------------------------------------------------------------ helpers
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


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the 2D cross product of (..., 2) arrays."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass
class ContactGeometry:
    """The contacts of one frame that touch a free disk, in the form the stress needs.

    Every row has a free disk ``i`` (row index into the frame) receiving the force ``f``
    (M, 2) [N] (normal plus tangential) from its partner ``j``.  Free-free pairs appear once
    (``i`` is the lower id); a free-wall pair has the free disk as ``i``.  ``c`` (M, 2) [m]
    is the contact point, on the line of centres in the middle of the overlap,
    ``c = x_i - n (R_i - delta / 2)``, ``n = (x_i - x_j) / |x_i - x_j|``, ``delta = R_i + R_j
    - |x_i - x_j|`` (it needs the wall disk's position: wall disks are atoms of
    ``traj.dump``).  ``b`` (M, 2) [m] is the branch vector the contact stress integrates
    over: ``x_i - x_j`` between free disks, ``x_i - c`` for a wall contact (the boundary term
    of Weinhart et al., Granular Matter 14, 289 (2012): the wall is not part of the
    coarse-grained material, so the branch ends at the contact point).  ``partner`` (M,) is
    the partner's role: "free", "wall" or "wheel"; ``fn`` (M,) [N] the signed normal force
    (positive repulsive).
    """

    i: np.ndarray
    j: np.ndarray
    f: np.ndarray
    fn: np.ndarray
    c: np.ndarray
    b: np.ndarray
    n: np.ndarray
    partner: np.ndarray

    @property
    def free_pair(self) -> np.ndarray:
        return self.partner == "free"


class Snapshot:
    """One analysed frame: the trajectory frame, its contact frame and derived geometry.

    ``frame`` (:class:`lammpsgran.rundir.Frame`), ``contacts``
    (:class:`lammpsgran.rundir.ContactFrame` or None), ``index`` (0-based frame index in
    ``traj.dump``), ``time`` [s], ``role`` (N,) str per atom, ``free`` (N,) bool.  The contact
    geometry (:class:`ContactGeometry`) is computed once and shared by every analysis of a
    :func:`run_analyses` loop.
    """

    def __init__(self, frame, contacts, index: int, time: float, roles: dict[int, str]):
        self.frame, self.contacts, self.index, self.time = frame, contacts, index, time
        types = frame.type.astype(int)
        if roles:
            # per type, not per atom: a Python loop over 10^5 atoms cost ~30 ms a frame
            kinds, inverse = np.unique(types, return_inverse=True)
            table = np.array([roles.get(int(t), "free") for t in kinds], dtype=object)
            self.role = table[inverse.reshape(-1)]
        else:   # a hand-made directory without a types table: every atom is a free disk
            self.role = np.full(types.size, "free", dtype=object)
        self.free = self.role == "free"

    @cached_property
    def geometry(self) -> ContactGeometry:
        fr, cf = self.frame, self.contacts
        if cf is None:
            raise AnalysisInputError("contacts.dump", f"no frame at step {fr.step}",
                                     "a contact frame at every trajectory step")
        ids = fr.id
        a = np.searchsorted(ids, cf.id1)
        b = np.searchsorted(ids, cf.id2)
        a = np.clip(a, 0, ids.size - 1)
        b = np.clip(b, 0, ids.size - 1)
        ok = (ids[a] == cf.id1) & (ids[b] == cf.id2)
        if not ok.all():
            bad = int(np.concatenate([cf.id1, cf.id2])[~np.concatenate([ok, ok])][0])
            raise AnalysisInputError("contacts.dump id", bad, "an atom id of traj.dump at "
                                     f"step {fr.step}")
        f = cf.fn_vec + cf.ft_vec                  # on id1
        fa, fb = self.free[a], self.free[b]
        keep = fa | fb                             # wall-wall pairs carry nothing we analyse
        # the free disk is row i; if only id2 is free the force on it is -f
        swap = (~fa) & fb
        i = np.where(swap, b, a)[keep]
        j = np.where(swap, a, b)[keep]
        f = np.where(swap[:, None], -f, f)[keep]
        fn = cf.fn[keep]
        xi, xj = fr.x[i], fr.x[j]
        d = xi - xj
        dist = np.hypot(d[:, 0], d[:, 1])
        n = d / np.maximum(dist, 1e-300)[:, None]
        ri, rj = fr.radius[i], fr.radius[j]
        delta = ri + rj - dist
        c = xi - n * (ri - 0.5 * delta)[:, None]
        partner = self.role[j].astype(str)
        branch = np.where((partner == "free")[:, None], d, xi - c)
        return ContactGeometry(i=i, j=j, f=f, fn=fn, c=c, b=branch, n=n, partner=partner)


@dataclass
class Blocks:
    """What the block averages were: frames analysed, block length and count."""

    n_frames: int
    n_blocks: int
    block_frames: int
    block_time: float      # [s], block_frames * the mean frame interval
    t_start: float         # [s], first analysed frame
    t_end: float           # [s], last analysed frame

    def describe(self) -> str:
        return (f"{self.n_frames} frames, t = {self.t_start:.4g}-{self.t_end:.4g} s; errors "
                f"from {self.n_blocks} blocks of {self.block_frames} frames "
                f"({self.block_time:.3g} s)")


class BlockAccumulator:
    """Running sums of per-frame samples, kept as time blocks that merge pairwise.

    ``add(samples)`` with a dict of arrays (same keys and shapes every frame).  ``mean`` is
    the average over every frame added; ``block_means`` the averages of the complete blocks.
    """

    def __init__(self, blocks: int = DEFAULT_BLOCKS):
        if int(blocks) != blocks or blocks < 2:
            raise AnalysisInputError("blocks", blocks, "a whole number >= 2")
        self.target = int(blocks)
        self.size = 1                      # frames per block
        self.done: list[dict] = []         # sums of complete blocks
        self.current: dict | None = None
        self.in_current = 0
        self.total: dict | None = None
        self.n = 0

    @staticmethod
    def _add(acc: dict | None, s: dict) -> dict:
        if acc is None:
            return {k: np.array(v, dtype=float, copy=True) for k, v in s.items()}
        for k, v in s.items():
            acc[k] += v
        return acc

    def add(self, samples: dict) -> None:
        self.total = self._add(self.total, samples)
        self.n += 1
        self.current = self._add(self.current, samples)
        self.in_current += 1
        if self.in_current == self.size:
            self.done.append(self.current)
            self.current, self.in_current = None, 0
            if len(self.done) == 2 * self.target:
                merged = []
                for a, b in zip(self.done[0::2], self.done[1::2]):
                    for k in a:
                        a[k] += b[k]
                    merged.append(a)
                self.done = merged
                self.size *= 2

    @property
    def mean(self) -> dict:
        return {k: v / self.n for k, v in (self.total or {}).items()}

    @property
    def block_means(self) -> list[dict]:
        return [{k: v / self.size for k, v in b.items()} for b in self.done]


def block_error(values: list) -> np.ndarray | float:
    """``std(values, ddof=1) / sqrt(n)`` over the first axis (NaN with fewer than 2)."""
    if len(values) < 2:
        v0 = np.asarray(values[0], dtype=float) if values else np.nan
        return np.full_like(v0, np.nan) if np.ndim(v0) else math.nan
    arr = np.asarray(values, dtype=float)
    import warnings
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # all-NaN bins: NaN error
        err = np.nanstd(arr, axis=0, ddof=1) / np.sqrt(np.sum(np.isfinite(arr), axis=0))
    return err if np.ndim(err) else float(err)


# --------------------------------------------------------------------------- frame loop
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
    for name, v in (("t_start", t_start), ("t_stop", t_stop)):
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise AnalysisInputError(name, v, "a time >= 0 [s], or None")
    if t_start is not None and t_stop is not None and t_stop < t_start:
        raise AnalysisInputError("t_stop", t_stop, f"a time >= t_start = {t_start} s")
    return start, stop, step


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


def _chosen(run, start=None, stop=None, step=None, t_start=None, t_stop=None,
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


def _shared_run(analyses):
    """The one Run that every analysis of a pass is bound to (a clear error otherwise)."""
    runs = {}
    for a in analyses:
        if not isinstance(a, FrameAnalysis):
            raise TypeError(f"{a!r} is not a frame analysis (FrameAnalysis): it has no frame "
                            "loop to share")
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
    """Drive several :class:`FrameAnalysis` objects, all bound to one run, through **one**
    pass over its frames (each frame and contact frame in the window parsed once, frames
    outside it not at all, the contact geometry computed once).  ``start``/``stop``/``step``
    or ``frames``: frame indices as MDAnalysis's ``run`` takes them; ``t_start``/``t_stop``
    [s]: a time window (inclusive) narrowing them; ``verbose``: a progress bar (default: if
    any analysis was made with ``verbose=True``).  Returns the analyses."""
    analyses = list(analyses)
    if not analyses:
        raise AnalysisInputError("analyses", [], "at least one frame analysis")
    _shared_run(analyses)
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
    run = _shared_run([a for analyses, _ in groups for a in analyses])
    plan = [(analyses, _chosen(run, **(window or {}))) for analyses, window in groups]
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


class FrameAnalysis(Analysis):
    """MDAnalysis-style base (``MDAnalysis.analysis.base.AnalysisBase``'s contract): the
    data is bound at construction, ``FrameAnalysis(run, ..., verbose=False)`` with ``run`` a
    :class:`lammpsgran.rundir.reader.Run` or a run-directory path, and ``.run(start=,
    stop=, step=, frames=, verbose=, t_start=, t_stop=)`` owns the loop over its frames and
    contact frames and returns ``self``.

    Subclasses set ``units`` (result name -> unit string) and ``needs_contacts``, and
    implement

    * ``_prepare(self)`` -- once per run, with ``self._run`` (the Run), ``self.scene``,
      ``self.manifest`` set;
    * ``_single_frame(self, snap) -> dict`` -- the samples of one :class:`Snapshot` (dict of
      arrays, same keys and shapes every frame; averaged with block errors), and optionally
      ``self._record(name, value)`` for a time series (unlike MDAnalysis, the frame comes
      as an argument and the samples are returned: the base averages them in blocks);
    * ``_derive(self, mean: dict) -> dict`` -- results (arrays or floats) from averaged
      samples; called on the overall mean and on every block's mean (errors);
    * ``_conclude(self)`` -- optional, once the derived results and their errors are in
      ``self._results``: results that are not averages (a fit weighted by the errors, a
      regression over collected samples), set with ``self._set(name, value, err)``.

    After ``run``: ``results`` (an ``MDAnalysis.analysis.results.Results``: ``results.name``
    or ``results["name"]``, ``results.name_err`` its block error, ``results.series.name``
    the per-frame values of recorded series); ``frames`` (n_frames,) the analysed frame
    indices, ``times`` (n_frames,) their times [s], ``n_frames``; ``blocks``
    (:class:`Blocks`, how the errors were made).
    """

    units: dict[str, str] = {}
    needs_contacts = False
    _unbound_ok = False          # may be made without a run (RDF2D.compute_positions)
    _how = ".run()"

    def __init__(self, run, *, blocks: int = DEFAULT_BLOCKS, verbose: bool = False):
        super().__init__()
        self._run = None if (run is None and self._unbound_ok) else as_run(run)
        self._acc = BlockAccumulator(blocks)
        self._blocks_target = blocks
        self._verbose = bool(verbose)

    # -- the public loop
    def run(self, start=None, stop=None, step=None, frames=None, verbose=None, *,
            t_start=None, t_stop=None):
        """Analyse frames ``start:stop:step`` (indices as MDAnalysis takes them: negative
        counts from the end, ``stop`` excluded) or ``frames`` (indices or a boolean mask),
        narrowed to the time window ``[t_start, t_stop]`` [s]; ``verbose``: a progress bar
        (default the constructor's).  Returns ``self``."""
        run_analyses([self], start, stop, step, frames,
                     self._verbose if verbose is None else verbose,
                     t_start=t_start, t_stop=t_stop)
        return self

    # -- driven by run_windows
    def _begin(self) -> None:
        from MDAnalysis.analysis.results import Results
        self._acc = BlockAccumulator(self._blocks_target)
        self._computed = False
        self._results = Results()
        self.scene = self._run.scene
        self.manifest = self._run.manifest
        self._series: dict[str, list] = {}
        self._prepare()

    def _frame(self, snap: Snapshot) -> None:
        self._snap = snap
        samples = self._single_frame(snap)
        if samples:
            self._acc.add(samples)

    def _end(self, frames: np.ndarray, times: np.ndarray) -> None:
        from MDAnalysis.analysis.results import Results
        self.frames, self.times, self.n_frames = frames, times, int(frames.size)
        acc = self._acc
        interval = float(np.mean(np.diff(times))) if times.size > 1 else 0.0
        self.blocks = Blocks(n_frames=int(times.size), n_blocks=len(acc.done),
                             block_frames=acc.size, block_time=acc.size * interval,
                             t_start=float(times[0]), t_end=float(times[-1]))
        res = self._results = Results()
        if acc.n:
            derived = dict(self._derive(acc.mean))
            per_block = [self._derive(b) for b in acc.block_means]
            for k, v in derived.items():
                res[k] = v
            for k, v in derived.items():
                if isinstance(v, (float, int, np.floating, np.ndarray)) and not isinstance(
                        v, bool):
                    res[f"{k}_err"] = block_error([pb[k] for pb in per_block])
        res["series"] = Results({k: np.asarray(v) for k, v in self._series.items()})
        self._conclude()
        self._computed = True

    def _record(self, name: str, value) -> None:
        """Append one frame's value of the time series ``name`` (``results.series.name``)."""
        self._series.setdefault(name, []).append(value)

    # -- hooks
    def _prepare(self) -> None:
        pass

    def _single_frame(self, snap: Snapshot) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def _derive(self, mean: dict) -> dict:
        return mean

    def _conclude(self) -> None:
        pass

    # -- results
    def _set(self, name: str, value, err=None) -> None:
        """Set a result (and its error) outside ``_derive`` (in ``_conclude``)."""
        self._results[name] = value
        if err is not None:
            self._results[f"{name}_err"] = err

    @property
    def results(self):
        """The results of the last ``run`` (``MDAnalysis.analysis.results.Results``, the
        object itself, not a copy): ``name`` and ``name_err`` for every result, ``series``
        the recorded time series."""
        if not self._computed:
            name = type(self).__name__
            raise NotComputedError(f"{name}.results: call .run() first (e.g. {name}("
                                   "'runs/couette').run(t_start=1.0))")
        return self._results

    def plot(self, path_or_ax=None):  # pragma: no cover - per subclass
        raise NotImplementedError(f"{type(self).__name__} has no plot")


# ------------------------------------------------------------------------------ plotting
def plt_module():
    """``matplotlib.pyplot`` (:func:`lammpsgran.plotting.pyplot`: a notebook keeps its
    backend)."""
    from lammpsgran.plotting import pyplot
    return pyplot()


def axes_for(path_or_ax, figsize=(6.4, 4.0)):
    """(fig, ax, path): a new figure when given a path or None, else the given Axes."""
    plt = plt_module()
    if path_or_ax is None or isinstance(path_or_ax, (str, Path)):
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax, path_or_ax
    return path_or_ax.figure, path_or_ax, None


def finish_figure(fig, path):
    if path is not None:
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt_module().close(fig)
        return Path(path)
    return fig
