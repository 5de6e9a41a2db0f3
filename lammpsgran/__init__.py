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

    ``exist``: what to do when ``out`` already holds files -- "replace" (default: a run there
    is cleared and replaced; other files are left and written beside), "refuse" (the command
    line's default), "force" (clear the run there; refuse a directory holding no run) or
    "resume" (continue or extend the run there).  See
    :func:`lammpsgran.rundir.lifecycle.claim`."""
    from lammpsgran.engines.orchestrator import run_scene
    return run_scene(scene, out, engine=engine, overrides=overrides, nprocs=np, progress=progress,
                     exist=exist)


def resume(rundir, *, overrides=None, np=None, progress=True):
    """Continue an interrupted or killed run from its last checkpoint, or extend a finished
    one (``overrides=["run.steps=N"]``); returns the manifest."""
    from lammpsgran.engines.orchestrator import resume_run
    return resume_run(rundir, overrides=overrides, nprocs=np, progress=progress)


def open_run(path):
    """A finished (or failed) run directory as a :class:`lammpsgran.rundir.reader.Run`."""
    from lammpsgran.rundir.reader import Run
    return Run(path)


__all__ = ["Scene", "SceneError", "load_scene", "run", "resume", "open_run", "__version__"]
