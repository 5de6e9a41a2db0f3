"""The docstrings' examples that can run here, run (``>>>`` lines without ``+SKIP``: those
need a finished run directory or real LAMMPS runs, and the tutorials' tests cover them).
The API reference shows these examples, so they must stay true."""
from __future__ import annotations

import doctest
import importlib

import pytest

# (lammpsgran.sweep.executor's example runs a sweep of real LAMMPS runs on a LocalCluster:
# read, not run here; tests/sweep runs the same calls)
MODULES = ["lammpsgran", "lammpsgran.plan", "lammpsgran.scene.model", "lammpsgran.rundir.reader"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module, name) if t.examples]
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
