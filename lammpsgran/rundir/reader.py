"""A run directory given back to Python: ``lammpsgran.open_run(DIR)``.

``Run.universe()`` reads ``traj.dump`` with MDAnalysis, so its own analyses (RDF, MSD,
``AnalysisBase`` subclasses) work on a granular run.  Two things MDAnalysis does that we undo:

* its ``LAMMPSDUMP`` reader shifts every position by the box's lower corner (it assumes a box
  starting at the origin): a translation transformation puts the positions back in the
  scene's frame, so ``u.atoms.positions[:, :2]`` equals ``traj.dump``'s ``x y``;
* it guesses masses from the atom types: the real per-atom masses (and radii) from the dump
  replace them.
"""

from __future__ import annotations

import tomllib
from functools import cached_property
from pathlib import Path

import numpy as np

from lammpsgran.rundir import format as R


class Run:
    def __init__(self, path):
        self.path = Path(path)
        if not (self.path / R.MANIFEST).exists():
            raise FileNotFoundError(f"{self.path} is not a run directory (no {R.MANIFEST})")

    def __repr__(self) -> str:
        m = self.manifest
        return (f"Run({str(self.path)!r}, scene={m.get('scene')!r}, engine={m.get('engine')!r}, "
                f"status={m.get('status')!r})")

    @cached_property
    def manifest(self) -> dict:
        return R.read_manifest(self.path)

    @cached_property
    def scene(self) -> dict:
        """The resolved scene as a dict (``scene.toml``)."""
        return tomllib.loads((self.path / R.SCENE).read_text())

    @property
    def status(self) -> str:
        return self.manifest.get("status", "unknown")

    def frames(self, frames=None):
        """Iterator over :class:`lammpsgran.rundir.Frame` (sorted by atom id), one in memory
        at a time; ``frames``: a set of 0-based indices to parse (the others are skipped
        unparsed and not yielded)."""
        return R.iter_frames(self.path, frames)

    def frame_steps(self) -> list[int]:
        """The step of every complete frame of ``traj.dump`` (no frame parsed)."""
        return R.frame_steps(self.path)

    def contacts(self, frames=None):
        """Iterator over :class:`lammpsgran.rundir.ContactFrame` (touching pairs only);
        ``frames`` as for :meth:`frames`."""
        return R.iter_contacts(self.path, frames=frames)

    @cached_property
    def thermo(self) -> dict:
        return R.read_thermo(self.path)

    @property
    def dt(self) -> float:
        return float(self.manifest["dt"])

    def roles(self) -> dict[int, str]:
        """Atom type -> role ("free", "wall", "wheel")."""
        return {int(t["type"]): t["role"] for t in self.manifest.get("types", [])}

    def universe(self):
        """An MDAnalysis ``Universe`` of ``traj.dump`` in the scene's frame, real masses.

        A gzipped dump (``run.dump.compress = "gzip"``: ``traj.dump.gz``) is read as it is:
        MDAnalysis opens ``.gz`` files itself.  Radii and masses come from the dump, or from
        the manifest's per-type table when ``run.dump.columns`` left them out."""
        import MDAnalysis as mda
        from MDAnalysis.transformations import translate

        path = R.dump_file(self.path, R.TRAJ)
        first = next(R.iter_frames(self.path), None)
        if first is None:
            raise FileNotFoundError(f"{path} holds no complete frame")
        u = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                         dt=self.dt * self.manifest.get("dump_every", 1))
        xlo, _, ylo, _ = first.box
        zlo = -0.5
        u.trajectory.add_transformations(translate(np.array([xlo, ylo, zlo])))
        order = np.argsort(u.atoms.ids)
        masses = np.empty(len(order))
        radii = np.empty(len(order))
        masses[order] = first.mass
        radii[order] = first.radius
        u.atoms.masses = masses
        u.add_TopologyAttr("radii", radii)
        return u
