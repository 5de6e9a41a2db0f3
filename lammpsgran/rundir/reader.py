"""A run directory given back to Python: ``lammpsgran.open_run(DIR)``.

``Run.universe()`` reads ``traj.dump`` with MDAnalysis, so its own analyses (RDF, MSD,
``AnalysisBase`` subclasses) work on a granular run.  Two things MDAnalysis does that we undo:

* its ``LAMMPSDUMP`` reader shifts every position by the box's lower corner (it assumes a box
  starting at the origin): a translation transformation puts the positions back in the
  scene's frame, so ``u.atoms.positions[:, :2]`` equals ``traj.dump``'s ``x y``;
* it guesses masses from the atom types: the real per-atom masses (and radii) from the dump
  replace them;
* it computes a frame's time as ``step * dt`` with the ``dt`` it is given, and reports that
  same ``dt`` as the time between frames.  We give it the time between frames
  (``dt * dump_every``) and a transformation sets each frame's time to ``step * dt``, so both
  ``u.trajectory[k].time`` and ``u.trajectory.dt`` are right.

Units are the scene's, SI: lengths in metres, times in **seconds**.  MDAnalysis labels them
Angstrom and ps and converts nothing for this reader, so numbers pass through unchanged
(``u.trajectory[k].time == step_k * dt`` seconds).  Its ``InterRDF`` assumes a periodic 3D box;
for disks in a walled 2D domain use :class:`lammpsgran.analysis.rdf.RDF2D`.
"""

from __future__ import annotations

import tomllib
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lammpsgran.rundir import format as R
from lammpsgran.rundir.manifest import MANIFEST, Manifest

if TYPE_CHECKING:
    from lammpsgran.laws.base import ContactLaw
    from lammpsgran.scene.model import Scene


__all__ = ["Run"]


class Run:
    """A run directory: its :class:`~lammpsgran.rundir.manifest.Manifest`, its
    :class:`~lammpsgran.scene.Scene`, the contact law that ran, and its frames, contacts and
    thermo; ``universe()`` for MDAnalysis.  Directories lammpsgran 0.1 wrote (manifest
    version 0) open too.

    Parameters
    ----------
    path : str or pathlib.Path
        A run directory (one holding ``manifest.json``), finished, failed, interrupted or
        still running.

    Raises
    ------
    FileNotFoundError
        ``path`` holds no ``manifest.json``.

    Examples
    --------
    >>> import lammpsgran
    >>> run = lammpsgran.open_run("runs/couette")          # doctest: +SKIP
    >>> run.status, run.steps_done, run.dt                   # doctest: +SKIP
    ('ok', 41876, 7.16e-06)
    >>> for frame in run.frames():                           # doctest: +SKIP
    ...     frame.x.shape                                    # (N, 2) [m]

    Every property reads its file once (``manifest``, ``scene``, ``law`` and ``thermo`` are
    cached on the object); the frame and contact iterators parse one frame at a time.
    """

    def __init__(self, path):
        self.path = Path(path)
        if not (self.path / MANIFEST).exists():
            raise FileNotFoundError(f"{self.path} is not a run directory (no {MANIFEST})")

    def __repr__(self) -> str:
        m = self.manifest
        return (f"Run({str(self.path)!r}, scene={m.scene!r}, engine={m.engine!r}, "
                f"status={m.status!r}: {m.completion})")

    @cached_property
    def manifest(self) -> Manifest:
        """What ran and how it went (a killed run reads ``incomplete``:
        :func:`lammpsgran.rundir.lifecycle.read_manifest`)."""
        from lammpsgran.rundir.lifecycle import read_manifest
        return read_manifest(self.path)

    @cached_property
    def scene_data(self) -> dict:
        """``scene.toml`` as written: the resolved scene as nested dicts."""
        return tomllib.loads((self.path / R.SCENE).read_text())

    @cached_property
    def scene(self) -> "Scene":
        """The resolved scene the run ran, as a :class:`~lammpsgran.scene.Scene`."""
        from lammpsgran.scene.model import scene_from_dict, upgrade_scene_data
        return scene_from_dict(upgrade_scene_data(self.scene_data, self.manifest.version))

    @cached_property
    def law(self) -> "ContactLaw":
        """The contact law the engine integrated (:attr:`Manifest.law_run`): the scene's,
        except where an engine had to run a stand-in (LAMMPS without lammpsgran's plugin:
        ciamarra as its gran/hooke mapping, which the manifest's ``notes`` derive)."""
        from lammpsgran.laws import law_of
        m = self.manifest
        law = law_of(m.law_run or m.law)
        if law is None:
            raise ValueError(f"{self.path}: manifest.json records a law lammpsgran does not "
                             f"know ({(m.law_run or m.law).get('model')!r})")
        return law

    @cached_property
    def wall_law(self) -> "ContactLaw | None":
        """The walls' own contact law as the engine integrated it (None: the grains')."""
        from lammpsgran.laws import law_of
        m = self.manifest
        return law_of(m.wall_law_run or m.wall_law)

    @property
    def status(self) -> str:
        """"ok", "unstable", "error", "interrupted", "running", or "incomplete" (the process
        was killed: see :mod:`lammpsgran.rundir.lifecycle`)."""
        return self.manifest.status

    @property
    def completion(self) -> str:
        """How far the run got, e.g. "incomplete (stopped at step 1200 of 7651)"."""
        return self.manifest.completion

    @property
    def steps_done(self) -> int | None:
        """The steps integrated so far (the manifest's; for a killed run, the last step its
        heartbeat reached); None before the first step."""
        return self.manifest.steps_done

    @property
    def simulated_time(self) -> float | None:
        """Simulated time [s] the run covered (steps done x dt)."""
        return self.manifest.simulated_time

    def frames(self, frames=None):
        """The frames of ``traj.dump`` (or ``traj.dump.gz``), one in memory at a time.

        Parameters
        ----------
        frames : set of int, optional
            0-based indices of the frames to parse; the others are skipped unparsed and not
            yielded.  Default: every complete frame (a torn last frame is skipped).

        Returns
        -------
        iterator of lammpsgran.rundir.format.Frame
            Each sorted by atom id: ``x`` (N, 2) [m], ``v`` (N, 2) [m/s], ``omega`` (N,)
            [rad/s], ``radius`` [m], ``mass`` [kg], ``f`` (N, 2) [N] where dumped, and the
            frame's ``step`` and ``box``.
        """
        return R.iter_frames(self.path, frames)

    def frame_steps(self) -> list[int]:
        """The step of every complete frame of ``traj.dump`` (no frame parsed)."""
        return R.frame_steps(self.path)

    def contacts(self, frames=None):
        """The frames of ``contacts.dump``, touching pairs only (wall contacts included).

        Parameters
        ----------
        frames : set of int, optional
            As for :meth:`frames`.

        Returns
        -------
        iterator of lammpsgran.rundir.format.ContactFrame
            Each with ``id1``, ``id2``, the centre distance ``dist`` [m], the signed normal
            force ``fn`` [N] (positive repulsive), ``fn_vec`` and ``ft_vec`` (M, 2) [N], the
            forces on ``id1``.
        """
        return R.iter_contacts(self.path, frames=frames)

    @cached_property
    def thermo(self) -> dict:
        """``thermo.csv`` as columns: ``step``, ``time`` [s], ``ke_trans``, ``ke_rot`` and
        ``pe`` [J] of the free disks, each a NumPy array."""
        return R.read_thermo(self.path)

    @property
    def dt(self) -> float:
        """The timestep the run used [s] (``run.dt``, or what ``"auto"`` chose)."""
        return float(self.manifest.dt)

    def roles(self) -> dict[int, str]:
        """Atom type -> role ("free", "wall", "wheel")."""
        return self.manifest.roles()

    def universe(self):
        """An MDAnalysis ``Universe`` of ``traj.dump`` in the scene's frame, real masses.

        A gzipped dump (``run.dump.compress = "gzip"``: ``traj.dump.gz``) is read as it is:
        MDAnalysis opens ``.gz`` files itself.  Radii and masses come from the dump, or from
        the manifest's per-type table when ``run.dump.columns`` left them out.

        Returns
        -------
        MDAnalysis.Universe
            Positions in metres (labelled Å by MDAnalysis, unconverted), frame times
            ``u.trajectory[k].time`` in seconds, ``u.atoms.masses`` [kg] and
            ``u.atoms.radii`` [m] the real ones.
        """
        import MDAnalysis as mda
        from MDAnalysis.transformations import translate

        path = R.dump_file(self.path, R.TRAJ)
        first = next(R.iter_frames(self.path), None)
        if first is None:
            raise FileNotFoundError(f"{path} holds no complete frame")
        u = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                         dt=self.dt * self.manifest.dump_every)
        xlo, _, ylo, _ = first.box
        zlo = -0.5
        u.trajectory.add_transformations(translate(np.array([xlo, ylo, zlo])),
                                         _step_time(self.dt))
        order = np.argsort(u.atoms.ids)
        masses = np.empty(len(order))
        radii = np.empty(len(order))
        masses[order] = first.mass
        radii[order] = first.radius
        u.atoms.masses = masses
        u.add_TopologyAttr("radii", radii)
        return u



def _step_time(dt: float):
    """A transformation setting each frame's time to ``step * dt`` [s] (MDAnalysis's reader
    multiplies the step by the ``dt`` it was given, which is the time between frames)."""
    import sys
    return getattr(sys.modules[__name__], "StepTime")(dt)   # built by __getattr__ below


def __getattr__(name):
    # StepTime subclasses MDAnalysis's TransformationBase, built on first use so that importing
    # this module does not import MDAnalysis; a module attribute, so the universe pickles
    if name != "StepTime":
        raise AttributeError(name)
    from MDAnalysis.transformations.base import TransformationBase

    class StepTime(TransformationBase):
        """``ts.time = ts.data["step"] * step_dt`` for every frame read."""

        def __init__(self, step_dt):
            super().__init__(max_threads=1, parallelizable=True)
            self.step_dt = float(step_dt)

        def _transform(self, ts):
            ts.time = ts.data["step"] * self.step_dt
            return ts

    StepTime.__module__ = __name__
    StepTime.__qualname__ = "StepTime"
    globals()["StepTime"] = StepTime
    return StepTime
