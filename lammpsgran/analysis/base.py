"""The one analysis base, :class:`Analysis`, with MDAnalysis's contract.

As ``MDAnalysis.analysis.base.AnalysisBase``: the run is bound at construction,
``CouetteProfiles(run, width=...)`` with a Run or a path; ``.run(start=, stop=, step=,
frames=, verbose=)`` (plus ``t_start=``/``t_stop=`` in seconds) owns the loop over the
trajectory frames and their contact frames and returns ``self``; afterwards ``results`` is an
``MDAnalysis.analysis.results.Results`` (``a.results.pressure``, with ``a.results.pressure_err``;
``a.units["pressure"]``), and ``frames``, ``times`` [s], ``n_frames`` say which frames were
analysed; ``a.plot(path_or_ax)`` draws them.  Subclasses implement ``_prepare`` (once),
``_single_frame(snap)`` (one frame, returns the frame's *samples*) and ``_derive(mean)``
(results from averaged samples).

What differs from ``AnalysisBase``, said once: ``_single_frame`` takes the frame
(:class:`~.contacts.Snapshot`: the trajectory frame, its contact frame and their geometry) and
returns its samples, which the base averages in time blocks for the errors
(:mod:`.blocks`); windows may be given in time (``t_start``/``t_stop``); steps go forward only
(one pass reads the dumps forward); an empty window is an error, not an empty result; and
several analyses of one run share one pass (:func:`~.frames.run_analyses`,
:func:`~.frames.run_windows`: each frame parsed once, the contact geometry computed once),
which ``AnalysisBase``'s one-reader loop could not do without reading the dumps once per
analysis.  An analysis of ``thermo.csv`` (:class:`~.energy.EnergySeries`) has rows, not
frames: its ``run(t_start=, t_stop=)`` reads them in one go, with the same results.

The parts: :mod:`.errors` (the two errors), :mod:`.blocks` (block statistics),
:mod:`.contacts` (one analysed frame and its contact geometry), :mod:`.frames` (which frames
a window holds, the one pass), this module (the base).
"""

from __future__ import annotations

import numpy as np

from .blocks import DEFAULT_BLOCKS, BlockAccumulator, Blocks, block_error
from .contacts import Snapshot
from .errors import AnalysisInputError, NotComputedError  # noqa: F401  (the package's names)
from .frames import as_run, frame_times, run_analyses  # noqa: F401  (frame_times for studies)


class Analysis:
    """The one analysis base (``MDAnalysis.analysis.base.AnalysisBase``'s contract): the
    data is bound at construction, ``Analysis(run, ..., verbose=False)`` with ``run`` a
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

    def __init__(self, run, *, blocks: int = DEFAULT_BLOCKS, verbose: bool = False):
        self._computed = False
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

    def _require(self) -> None:
        """A clear error when the results are read before :meth:`run`."""
        self.results  # noqa: B018 - raises NotComputedError, saying what to call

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
