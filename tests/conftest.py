"""Shared helpers.  Every test that simulates uses the real LAMMPS of the ``lammps`` wheel."""

from __future__ import annotations

import numpy as np
import pytest

from lammpsgran.cli.main import main


@pytest.fixture
def cli(capsys):
    """Run the command line in-process: returns (exit status, stdout, stderr)."""
    def run(*args):
        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return code, out.out, out.err
    return run


def free_mask(frame, run):
    roles = run.roles()
    return np.array([roles[int(t)] == "free" for t in frame.type])
