"""Energy against time from ``thermo.csv``."""

from __future__ import annotations

import numpy as np

from .base import Analysis, as_run, axes_for, finish_figure


class EnergySeries(Analysis):
    """Translational and rotational kinetic energy and potential energy [J] of the free disks
    against time [s].  ``pe`` is the pair energy (Lennard-Jones) plus gravity; the Hooke
    family's springs store energy LAMMPS does not tally, so it is not in ``pe``.

    A time series of ``thermo.csv``, not a loop over frames: ``compute(run)`` (or ``run(run)``,
    the frame analyses' name) returns ``self``."""

    def compute(self, run) -> "EnergySeries":
        t = as_run(run).thermo
        self._time, self._ke_t, self._ke_r, self._pe = (np.asarray(t[k]) for k in
                                                        ("time", "ke_trans", "ke_rot", "pe"))
        self._computed = True
        return self

    run = compute

    @property
    def time(self):
        self._require()
        return self._time

    @property
    def kinetic(self):
        self._require()
        return self._ke_t + self._ke_r

    @property
    def total(self):
        self._require()
        return self._ke_t + self._ke_r + self._pe

    @property
    def parts(self) -> dict:
        self._require()
        return {"kinetic (translation)": self._ke_t, "kinetic (rotation)": self._ke_r,
                "potential": self._pe, "total": self.total}

    def relative_drift(self) -> float:
        """max |E(t) - E(0)| / max(|E(0)|, max KE): energy conservation error."""
        e = self.total
        scale = max(abs(e[0]), float(np.max(np.abs(self.kinetic))), 1e-300)
        return float(np.max(np.abs(e - e[0])) / scale)

    def plot(self, path_or_ax=None):
        """Each part of the energy against time."""
        fig, ax, path = axes_for(path_or_ax, figsize=(7, 3.6))
        for label, y in self.parts.items():
            ax.plot(self.time, y, label=label, lw=1.4 if label == "total" else 1.0)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("energy of the free disks [J]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        return finish_figure(fig, path)
