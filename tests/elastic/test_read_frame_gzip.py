"""``elastic.run_stress.read_frame`` (behind ``lammpsgran photoelastic`` and ``stress``) reads
gzipped dumps as it reads plain ones, parsing only the frame asked for."""

from __future__ import annotations

import numpy as np
import pytest

import lammpsgran
from lammpsgran.elastic.errors import ElasticInputError
from lammpsgran.elastic.run_stress import read_frame


def test_gzip_and_plain_runs_give_the_same_frames(tmp_path):
    over = ["run.steps=300", "run.dump_every=100", "particles.speed=0.3"]
    for name, extra in (("plain", []), ("gz", ["run.dump.compress=gzip"])):
        m = lammpsgran.run("box", tmp_path / name, engine="numpy", progress=False,
                           overrides=over + extra)
        assert m.status == "ok"
    assert (tmp_path / "gz" / "traj.dump.gz").exists()
    for k in (0, 2, -1, -4):
        a, b = read_frame(tmp_path / "plain", k), read_frame(tmp_path / "gz", k)
        assert a.step == b.step == (k % 4) * 100
        np.testing.assert_array_equal(a.x, b.x)
        np.testing.assert_array_equal(a.contacts["fn"], b.contacts["fn"])
    with pytest.raises(ElasticInputError, match=r"\[-4, 3\]"):
        read_frame(tmp_path / "gz", 4)
