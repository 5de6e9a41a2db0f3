"""A dump cut anywhere -- inside a frame's header (its box lines included) or its rows, plain
or gzipped -- reads as its complete frames: every reader stops at the last whole frame and
never raises (issue 9: a run killed mid-write, a full disk)."""

from __future__ import annotations

import gzip
import sys

import numpy as np
import pytest

from lammpsgran.rundir.format import frame_steps, iter_frames
from lammpsgran.rundir.synthetic import write_rundir


def _two_frames(path):
    x = np.array([[0.0, 0.0], [0.02, 0.0], [0.0, 0.02]])
    write_rundir(path, x, np.full(3, 0.005), np.zeros((0, 8)), thickness=0.003)
    one = (path / "traj.dump").read_text()
    second = one.replace("ITEM: TIMESTEP\n0\n", "ITEM: TIMESTEP\n100\n", 1)
    (path / "traj.dump").write_text(one + second)
    return one, second


@pytest.mark.parametrize("gz, isal", [(False, True), (True, True), (True, False)])
def test_a_dump_cut_at_every_byte_of_its_last_frame_reads_as_the_whole_frames(
        tmp_path, monkeypatch, gz, isal):
    """Gzip both with the optional ISA-L reader (when installed: it drops the chunk it was
    inflating at a cut, and the reader falls back) and with the standard library's."""
    if not isal:
        monkeypatch.setitem(sys.modules, "isal", None)
        monkeypatch.setitem(sys.modules, "isal.igzip", None)
    one, second = _two_frames(tmp_path / "r")
    whole = (one + second).encode()
    cuts = range(len(one), len(whole))
    assert len(cuts) > 100
    for cut in cuts:
        d = tmp_path / f"c{cut}"
        d.mkdir()
        for name in ("scene.toml", "manifest.json"):
            (d / name).write_bytes((tmp_path / "r" / name).read_bytes())
        if gz:
            (d / "traj.dump.gz").write_bytes(gzip.compress(whole[:cut]))
        else:
            (d / "traj.dump").write_bytes(whole[:cut])
        steps = [f.step for f in iter_frames(d)]
        assert steps == [0], (cut, steps)
        assert frame_steps(d) == [0], cut
    d = tmp_path / "r"
    assert [f.step for f in iter_frames(d)] == [0, 100]
