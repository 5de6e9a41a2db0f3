"""The pytest plugin of lammpsgran (entry point ``pytest11``: installing lammpsgran enables
it in every pytest session).

* fixture ``lammpsgran_run``: ``lammpsgran_run(scene, engine="lammps", overrides=None,
  np=None, expect="ok")`` runs a scene once per session and returns its Run
  (:func:`lammpsgran.testing.runs.run_scene`);
* marker ``lammps``: the test runs real LAMMPS (``-m "not lammps"`` leaves it out);
* ``--lammpsgran-np N``: MPI ranks of the fixture's LAMMPS runs (default 1; ``auto``);
* ``--lammpsgran-keep DIR``: keep run directories in DIR (default: pytest's temporary
  directory);
* ``--lammpsgran-update-baselines``: :func:`~lammpsgran.testing.assert_matches_baseline`
  rewrites baselines instead of comparing;
* ini option ``lammpsgran_baselines``: the baseline directory, relative to the rootdir
  (default: ``baselines/`` beside each test file).

Nothing of lammpsgran beyond this module is imported until a test asks for it, so the
plugin costs a session nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

LAMMPS_MARKER = "lammps: runs real LAMMPS (`-m \"not lammps\"` leaves it out)"

#: what the checks ask of the running session (read by :mod:`lammpsgran.testing.runs`
#: without importing pytest): its config (temporary directories) and the test item running
STATE: dict = {"config": None, "item": None}


def _ranks(text: str):
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise pytest.UsageError(f"--lammpsgran-np = {text!r}: must be a whole number >= 1 or "
                                "'auto'")
    return n


def pytest_addoption(parser):
    """The options ``--lammpsgran-np``, ``--lammpsgran-keep DIR`` and
    ``--lammpsgran-update-baselines``."""
    g = parser.getgroup("lammpsgran", "lammpsgran scene runs and checks")
    g.addoption("--lammpsgran-np", default="1", metavar="N",
                help="MPI ranks of the LAMMPS runs of the lammpsgran_run fixture (default 1; "
                     "'auto')")
    g.addoption("--lammpsgran-keep", default=None, metavar="DIR",
                help="keep the run directories of lammpsgran_run in DIR (one per scene, "
                     "engine and hash)")
    g.addoption("--lammpsgran-update-baselines", action="store_true", default=False,
                help="assert_matches_baseline rewrites each baseline from the test's run")
    parser.addini("lammpsgran_baselines", "directory of lammpsgran baselines, relative to "
                  "the rootdir (default: baselines/ beside each test file)", default="")


def pytest_configure(config):
    """Register the ``lammps`` marker and remember the session's options."""
    STATE["config"] = config
    config.addinivalue_line("markers", LAMMPS_MARKER)
    np = _ranks(str(config.getoption("lammpsgran_np")))
    keep = config.getoption("lammpsgran_keep")
    update = bool(config.getoption("lammpsgran_update_baselines"))
    ini = config.getini("lammpsgran_baselines")
    if np == 1 and keep is None and not update and not ini:
        return        # nothing to set: leave lammpsgran unimported
    from lammpsgran.testing.runs import SETTINGS
    SETTINGS.np, SETTINGS.update_baselines = np, update
    SETTINGS.keep = Path(keep).resolve() if keep else None
    SETTINGS.baseline_dir = Path(config.rootpath, ini) if ini else None
    run_id = getattr(config, "workerinput", {}).get("testrunuid")
    if run_id:                                 # xdist: one id shared by every worker
        SETTINGS.session = run_id


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Remember the running test, whose file's directory holds its baselines."""
    # assert_matches_baseline looks for baselines beside the test file that asks
    STATE["item"] = item


def pytest_unconfigure(config):
    """Forget the session."""
    STATE["config"] = STATE["item"] = None


@pytest.fixture(scope="session")
def lammpsgran_run(tmp_path_factory):
    """``lammpsgran_run(scene, engine="lammps", overrides=None, np=None, expect="ok")``: the
    scene (a built-in name, a TOML path, a dict or a Scene) run on the engine once per
    session, cached by the resolved scene's hash; returns a
    :class:`lammpsgran.rundir.reader.Run`.  An invalid scene, an engine that does not exist
    or cannot run it, or a run that ends otherwise than ``expect`` fails the test saying
    why."""
    from lammpsgran.testing.runs import SETTINGS, run_scene
    SETTINGS.tmp_factory = tmp_path_factory
    return run_scene
