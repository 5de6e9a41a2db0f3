"""Dask worker plugins of the sweep (imports distributed: load only when a sweep starts)."""

from __future__ import annotations

import os
import signal
import sys

from distributed.diagnostics.plugin import WorkerPlugin


class DieWithDriver(WorkerPlugin):
    """For the sweep's own LocalCluster: the worker ignores Ctrl-C (the driver stops it)
    and gets SIGKILL when its parent dies (Linux ``PR_SET_PDEATHSIG``).  The nannies live in
    the driver process, so a driver killed by SIGKILL takes its workers and their half-done
    runs with it, instead of leaving them writing into run directories that the next sweep
    is about to clear and run again."""

    name = "lammpsgran-die-with-driver"

    def setup(self, worker):
        import threading
        if threading.current_thread() is threading.main_thread():
            # Ctrl-C reaches the whole process group: the driver stops the workers itself,
            # so they need not die each with a KeyboardInterrupt traceback
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        if not sys.platform.startswith("linux"):
            return
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
        if os.getppid() == 1:   # the driver died before the plugin arrived
            os.kill(os.getpid(), signal.SIGKILL)
