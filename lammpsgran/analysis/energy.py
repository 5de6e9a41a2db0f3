"""Energy against time from ``thermo.csv``."""

from __future__ import annotations

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .base import Analysis
from .frames import check_time_window


class EnergySeries(Analysis):
    """Translational and rotational kinetic energy and potential energy [J] of the free disks
    against time [s].  ``pe`` is the pair energy (Lennard-Jones) plus gravity; the Hooke
    family's springs store energy LAMMPS does not tally, so it is not in ``pe``.

    ``EnergySeries(run).run(t_start=, t_stop=)`` as every analysis; its rows are those of
    ``thermo.csv`` (one per dumped frame and more), read in one go rather than frame by
    frame.  ``results``: ``time`` [s], ``ke_trans``, ``ke_rot``, ``pe``, ``kinetic`` and
    ``total`` [J], each an array over the rows in the window."""

    units = {"time": "s", "ke_trans": "J", "ke_rot": "J", "pe": "J", "kinetic": "J",
             "total": "J"}

    def run(self, t_start=None, t_stop=None, verbose=None) -> "EnergySeries":
        """Read the rows of ``thermo.csv`` with ``t_start <= time <= t_stop`` [s] (None:
        from the first, to the last).  Returns ``self``."""
        from MDAnalysis.analysis.results import Results
        check_time_window(t_start, t_stop)
        t = self._run.thermo
        time = np.asarray(t["time"], dtype=float)
        keep = np.ones(time.size, bool)
        if t_start is not None:
            keep &= time >= t_start
        if t_stop is not None:
            keep &= time <= t_stop
        res = self._results = Results(time=time[keep])
        for k in ("ke_trans", "ke_rot", "pe"):
            res[k] = np.asarray(t[k], dtype=float)[keep]
        res["kinetic"] = res.ke_trans + res.ke_rot
        res["total"] = res.kinetic + res.pe
        self.n_frames = int(keep.sum())
        self._computed = True
        return self

    def relative_drift(self) -> float:
        """max |E(t) - E(0)| / max(|E(0)|, max KE): energy conservation error."""
        r = self.results
        e = r.total
        scale = max(abs(e[0]), float(np.max(np.abs(r.kinetic))), 1e-300)
        return float(np.max(np.abs(e - e[0])) / scale)

    def plot(self, path_or_ax=None):
        """Each part of the energy against time."""
        r = self.results
        fig, ax, path = axes_for(path_or_ax, figsize=(7, 3.6))
        for label, y in (("kinetic (translation)", r.ke_trans), ("kinetic (rotation)", r.ke_rot),
                         ("potential", r.pe), ("total", r.total)):
            ax.plot(r.time, y, label=label, lw=1.4 if label == "total" else 1.0)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("energy of the free disks [J]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        return finish_figure(fig, path)
