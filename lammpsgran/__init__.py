"""lammpsgran: 2D granular simulations of elastic disks in LAMMPS, checked against a NumPy
reference engine and analytic elasticity.

Quick use::

    import lammpsgran
    scene = lammpsgran.load_scene("couette", ["walls.inner_omega=1.0"])
    run = lammpsgran.run(scene, "out/couette")            # real LAMMPS
    u = lammpsgran.open_run("out/couette").universe()     # MDAnalysis Universe

    from lammpsgran.sweep import sweep                    # grids of runs on Dask
    table = sweep("box", {"contact.mu": [0.1, 0.3]}, "sweeps/mu", seeds=3)

Heavy modules (lammps, MDAnalysis, matplotlib) load only when a function needs them.
"""

from lammpsgran._version import __version__  # noqa: E402,F401

from lammpsgran.scene.model import Scene, SceneError, load_scene  # noqa: E402
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402


def run(scene, out, *, engine: str = DEFAULT_ENGINE, overrides=None, np=1, progress=True,
        exist: str = "replace"):
    """Run a scene (name, path, dict or Scene) into run directory ``out``; returns the manifest.

    Parameters
    ----------
    scene : str, pathlib.Path, dict or Scene
        A built-in scene's name (``lammpsgran scenes`` lists them), a ``scene.toml`` path, a
        dict of the TOML's tables, or a :class:`~lammpsgran.scene.model.Scene`.
    out : str or pathlib.Path
        The run directory to write (see the run-directory reference for its files).
    engine : str
        ``"lammps"`` (default) or ``"numpy"``, the reference engine.
    overrides : list of str, optional
        ``"KEY=VALUE"`` strings, as ``--set`` takes them (``"contact.mu=0.5"``).
    np : int or "auto"
        MPI ranks (1: LAMMPS in this process).
    progress : bool
        Show the progress bar.
    exist : str
        What to do when ``out`` already holds files -- "replace" (default: a run there is
        cleared and replaced; other files are left and written beside), "refuse" (the
        command line's default), "force" (clear the run there; refuse a directory holding no
        run) or "resume" (continue or extend the run there).  See
        :func:`lammpsgran.rundir.lifecycle.claim`.

    Returns
    -------
    lammpsgran.rundir.manifest.Manifest
        What ran: status, steps, dt and its rule, wall time.  Open the directory with
        :func:`open_run` for the frames.

    Raises
    ------
    lammpsgran.scene.SceneError
        An invalid scene or override (naming the key), before anything runs.

    Examples
    --------
    >>> import lammpsgran
    >>> m = lammpsgran.run("box", "runs/box", overrides=["run.duration=0.1"])  # doctest: +SKIP
    >>> m.status                                                             # doctest: +SKIP
    'ok'
    """
    from lammpsgran.engines.orchestrator import run_scene
    return run_scene(scene, out, engine=engine, overrides=overrides, nprocs=np, progress=progress,
                     exist=exist)


def resume(rundir, *, overrides=None, np=None, progress=True):
    """Continue an interrupted or killed run from its last checkpoint, or extend a finished
    one (``overrides=["run.steps=N"]``); returns the manifest.

    Parameters
    ----------
    rundir : str or pathlib.Path
        A run directory with checkpoints (``run.checkpoint_every`` not 0).
    overrides : list of str, optional
        What a resume may change: the run's length (``run.steps=N`` or
        ``run.duration=S``) and its checkpoint interval
        (:data:`lammpsgran.engines.orchestrator.RESUMABLE_KEYS`).
    np : int, optional
        MPI ranks; default the ranks the run had.
    progress : bool
        Show the progress bar.

    Returns
    -------
    lammpsgran.rundir.manifest.Manifest
        The manifest after the resumed segment (its ``segments`` list every part).

    Examples
    --------
    >>> lammpsgran.resume("demo-out", overrides=["run.duration=9.42"])  # doctest: +SKIP
    """
    from lammpsgran.engines.orchestrator import resume_run
    return resume_run(rundir, overrides=overrides, nprocs=np, progress=progress)


def open_run(path):
    """A run directory (finished, failed, interrupted or running) as a
    :class:`lammpsgran.rundir.reader.Run`.

    Parameters
    ----------
    path : str or pathlib.Path
        The run directory.

    Returns
    -------
    lammpsgran.rundir.reader.Run
        Its manifest, scene, law, frames, contacts, thermo and an MDAnalysis universe.

    Examples
    --------
    >>> run = lammpsgran.open_run("runs/couette")                  # doctest: +SKIP
    >>> run.scene.walls.inner_omega, run.law.name                  # doctest: +SKIP
    (2.0, 'ciamarra')
    """
    from lammpsgran.rundir.reader import Run
    return Run(path)


__all__ = ["Scene", "SceneError", "load_scene", "run", "resume", "open_run", "__version__"]
