"""The sweep's errors: :class:`SweepError` (an invalid grid or option, or a sweep directory
that holds another sweep; the CLI exits 2), :class:`PointError` (one point of the grid is not
a valid scene) and :class:`SweepInterrupted` (Ctrl-C or SIGTERM stopped the sweep; the CLI
exits 130 or 143)."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.errors import InputError
from lammpsgran.scene import SceneError


class SweepError(InputError):
    """An invalid sweep (grid, options) or a sweep directory that holds another sweep.
    ``key`` names the option, ``value`` the offending value; the CLI exits 2."""


class PointError(SceneError):
    """One point of the grid is not a valid scene: ``point`` is its run name, ``keys`` its
    values, ``key``/``value``/``allowed`` as in :class:`SceneError`."""

    def __init__(self, point: str, keys: dict, err: SceneError):
        super().__init__(err.key, err.value, err.allowed)
        self.point, self.keys = point, dict(keys)
        where = ", ".join(f"{k}={v!r}" for k, v in keys.items())
        self.args = (f"point {point}" + (f" ({where})" if where else "") + f": {err}",)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped the sweep: ``finished`` of ``total`` runs are in the table;
    ``signal`` is "SIGINT" or "SIGTERM" (the CLI exits 130 or 143, as ``run`` does)."""

    def __init__(self, finished: int, total: int, out: Path, signal: str = "SIGINT"):
        super().__init__(f"interrupted by {signal}: {finished} of {total} runs finished and "
                         f"kept in {out}; run the same command again to complete the sweep "
                         "(killed runs resume from their checkpoints)")
        self.finished, self.total, self.out, self.signal = finished, total, out, signal
