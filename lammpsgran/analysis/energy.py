"""Energy against time from ``thermo.csv``."""

from __future__ import annotations

import numpy as np

from lammpsgran.analysis.base import Analysis


class EnergySeries(Analysis):
    """Translational and rotational kinetic energy and potential energy [J] of the free disks
    against time [s].  ``pe`` is the pair energy (Lennard-Jones) plus gravity; the Hooke
    family's springs store energy LAMMPS does not tally, so it is not in ``pe``."""

    def compute(self, run) -> "EnergySeries":
        t = run.thermo
        self._time, self._ke_t, self._ke_r, self._pe = (np.asarray(t[k]) for k in
                                                        ("time", "ke_trans", "ke_rot", "pe"))
        self._computed = True
        return self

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
