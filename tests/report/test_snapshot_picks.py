"""The run report's snapshots show what the scene is about: a collision scene's panels catch
its first contact (issue 25: evenly spaced frames of two-disk showed the disks apart in every
panel); a run with no contact dumped keeps evenly spaced frames."""

from __future__ import annotations

import numpy as np
import pytest

from lammpsgran.report.run_report import SnapshotFrames, _picks, collision_picks, frame_count
from lammpsgran.rundir.reader import Run

pytestmark = pytest.mark.lammps   # every test here runs real LAMMPS


def test_a_collision_scene_is_shown_before_and_in_its_contact(cli, tmp_path):
    out = tmp_path / "pair"
    assert cli("run", "two-disk", "--out", out, "--quiet")[0] == 0
    run = Run(out)
    n = frame_count(run)
    picks = collision_picks(run, n)
    assert picks is not None and picks[0] == 0 and picks[-1] == n - 1 and len(picks) == 4
    assert SnapshotFrames(run).picks == picks
    assert picks != _picks(n, 4)           # even spacing would have missed the contact
    loaded = {c.step: c for c in run.contacts()}
    every = run.manifest.dump_every
    before, during = picks[1], picks[2]
    assert during == before + 1
    assert not np.any(loaded[before * every].fn != 0)      # apart, just before
    assert np.any(loaded[during * every].fn != 0)          # touching, with a force


def test_a_run_without_a_contact_keeps_even_spacing(cli, tmp_path):
    out = tmp_path / "apart"
    assert cli("run", "two-disk", "--out", out, "--quiet", "--set", "run.steps=300")[0] == 0
    run = Run(out)
    assert collision_picks(run, frame_count(run)) is None
    assert SnapshotFrames(run).picks == _picks(frame_count(run), 4)
