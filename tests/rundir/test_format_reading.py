"""Reading dumps: frames skipped unparsed, reads stopping after the last wanted frame, steps
remembered from a full read, frames cut short (plain and gzip)."""

import gzip

import numpy as np
import pytest

from lammpsgran.rundir import format as F


def _write(tmp_path, compress: str, n_frames: int = 4, n: int = 3000):
    spec = F.DumpSpec(compress=compress)
    w = F.DumpWriter(tmp_path, spec)
    rng = np.random.default_rng(0)
    box = (0.0, 1.0, 0.0, 1.0)
    for k in range(n_frames):
        ids = np.arange(1, n + 1)
        x = rng.random((n, 2))
        w.frame(100 * k, box, ids, np.ones(n, int), x, x * 0 + k, np.full(n, float(k)),
                np.full(n, 0.01), np.full(n, 1e-3), x * 0)
        w.contact_frame(100 * k, box, ids[:5], ids[1:6], np.full(5, 0.02), np.ones(5),
                        np.ones((5, 2)), np.zeros((5, 2)))
    w.close()
    return tmp_path


@pytest.mark.parametrize("compress", ["none", "gzip"])
def test_skipped_frames_and_cut_short_dumps(tmp_path, compress):
    d = _write(tmp_path, compress)
    assert F.frame_steps(d) == [0, 100, 200, 300]
    got = list(F.iter_frames(d, frames={2}))
    assert [f.step for f in got] == [200] and np.all(got[0].omega == 2.0)
    assert got[0].x.shape == (3000, 2)
    assert [f.step for f in F.iter_frames(d, frames={0, 3})] == [0, 300]
    # cut the last frame short: every reader keeps the three complete ones
    path = F.dump_file(d, F.TRAJ)
    if compress == "gzip":
        raw = gzip.decompress(path.read_bytes())
        path.write_bytes(gzip.compress(raw[: len(raw) - 5000]))
    else:
        raw = path.read_bytes()
        path.write_bytes(raw[: len(raw) - 5000])
    assert F.frame_steps(d) == [0, 100, 200]          # the file changed: read again
    assert [f.step for f in F.iter_frames(d, frames={1, 3})] == [100]
    assert F.count_frames(d) == 3


def test_a_full_read_leaves_the_steps_behind(tmp_path):
    d = _write(tmp_path, "gzip")
    F._STEPS_CACHE.clear()
    assert [f.step for f in F.iter_frames(d)] == [0, 100, 200, 300]
    assert F._STEPS_CACHE and list(F._STEPS_CACHE.values())[0] == [0, 100, 200, 300]
    F._STEPS_CACHE.clear()
    next(F.iter_frames(d))                             # stopped early: nothing remembered
    assert not F._STEPS_CACHE
