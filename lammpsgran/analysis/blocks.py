"""Block averages over time: the errors of every analysis.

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
block is.  With fewer than 2 blocks every error is NaN.  Block errors of a chaotic flow
understate the run-to-run spread: replicas (other packing seeds) measure that
(:mod:`lammpsgran.verify.budget`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import AnalysisInputError

DEFAULT_BLOCKS = 8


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
        """One line for reports: "400 frames, t = 0.1-2 s; errors from 12 blocks of 32
        frames (0.16 s)"."""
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
        """Add one frame's ``samples`` (arrays by name, the same keys and shapes every
        frame; copied, not kept); when ``2 * blocks`` blocks are complete, neighbours merge
        pairwise and the block length doubles."""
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
        """The average of each sample over every frame added, the incomplete last block's
        included ({} before the first)."""
        return {k: v / self.n for k, v in (self.total or {}).items()}

    @property
    def block_means(self) -> list[dict]:
        """The averages of each complete block, in time order (the frames of an incomplete
        last block are left out), from which each block's results are derived for
        :func:`block_error`."""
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
