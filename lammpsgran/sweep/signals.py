"""Ctrl-C and SIGTERM while a sweep runs: ``_stop_on_signals`` sets ``_STOP`` (and records
which signal in ``_SIGNAL``) for the executor's wait loop to see at its next poll; a second
signal interrupts at once."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


_STOP = threading.Event()   # set by Ctrl-C / SIGTERM while sweep() runs
_SIGNAL = {"name": "SIGINT"}  # which of them it was


@contextmanager
def _stop_on_signals():
    """Ctrl-C and SIGTERM set :data:`_STOP`; the sweep's wait loop sees it at its next poll
    and stops there, never inside an import, a Dask call or a table write.  A second signal
    interrupts at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if _STOP.is_set():
            raise KeyboardInterrupt
        _SIGNAL["name"] = signal.Signals(signum).name
        _STOP.set()

    _STOP.clear()
    _SIGNAL["name"] = "SIGINT"     # a KeyboardInterrupt raised without our handler
    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        _STOP.clear()
