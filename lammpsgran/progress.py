"""The one progress bar: :func:`bar`, a tqdm bar on stderr, or a bar that does nothing.

Every long loop (a run's steps, a packing's relaxation, an analysis's frames, a sweep's
runs) shows the same kind of bar, and ``--quiet`` turns every one off the same way
(``enabled=False``).  tqdm is imported only when a bar is shown.
"""

from __future__ import annotations

import sys


class _Silent:
    """What :func:`bar` returns when disabled: the calls a caller makes, doing nothing."""

    n = 0

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


def bar(total: int | None, desc: str, unit: str, *, enabled: bool = True, initial: int = 0,
        leave: bool = True, delay: float = 0.0, unit_scale: bool = False,
        mininterval: float = 0.5, smoothing: float = 0.3):
    """A progress bar over ``total`` ``unit``\\ s, labelled ``desc``, on stderr, at most
    every ``mininterval`` seconds; ``delay``: shown only once the loop has taken that long;
    ``leave``: kept on screen at the end.  ``enabled=False``: a bar that does nothing."""
    if not enabled:
        return _Silent()
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, unit_scale=unit_scale,
                dynamic_ncols=True, file=sys.stderr, mininterval=mininterval, leave=leave,
                delay=delay, smoothing=smoothing)
