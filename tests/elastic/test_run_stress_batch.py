"""The vectorised packing solution (every disk at once) against the disk-by-disk one.

``solve_packing`` with point loads solves all disks in one pass and ``render`` paints every
pixel of every disk at once; these must give the fields and images that ``solve_disk`` per
disk and a per-disk paint loop give, to rounding, for balanced and unbalanced disks, with
tangential loads, overlapping disks and disks that cross the image's edge.
"""

import numpy as np
import pytest

from lammpsgran.elastic import read_frame, solve_disk, solve_packing
from lammpsgran.elastic.run_stress import PackingSolutions, contact_loads, synthetic_packing
from lammpsgran.elastic.photoelastic import intensity, render
from lammpsgran.rundir.synthetic import write_rundir

T = 3e-3


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    x, r, con = synthetic_packing(400, seed=3)
    # a few lone unbalanced contacts (one load on a disk) and overlapping disks
    return read_frame(write_rundir(tmp_path_factory.mktemp("p") / "run", x, r, con,
                                   thickness=T))


def _per_disk(fr):
    return [solve_disk(R, lds, balance="inertial") if lds else None
            for R, lds in zip(fr.radius, contact_loads(fr))]


def test_batched_fields_equal_the_disk_by_disk_solutions(frame):
    batch = solve_packing(frame)
    ref = _per_disk(frame)
    assert isinstance(batch, PackingSolutions) and len(batch) == len(ref)
    assert np.array_equal(batch.loaded, [s is not None for s in ref])
    rng = np.random.default_rng(1)
    disks = np.flatnonzero(batch.loaded)
    assert disks.size > 300
    # 30 points in each loaded disk, away from the load points (the fields are singular
    # there; rounding of the load position makes a relative error of ~eps R / distance)
    k = np.repeat(disks, 30)
    rad = frame.radius[k] * 0.9 * np.sqrt(rng.random(k.size))
    th = 2 * np.pi * rng.random(k.size)
    px, py = rad * np.cos(th), rad * np.sin(th)
    got = batch.principal_difference(k, px, py)
    want = np.concatenate([ref[d].principal_difference(px[k == d], py[k == d]) for d in disks])
    scale = np.median(np.abs(want))
    assert scale > 0
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-10 * scale)
    # the items are DiskSolutions with the same net loads and body forces
    unbalanced = 0
    for d in disks[:80]:
        b, r = batch[d], ref[d]
        assert b.net_force == pytest.approx(r.net_force, rel=1e-12, abs=1e-12 * abs(r.net_force) + 1e-12)
        assert b.body_force == pytest.approx(r.body_force, rel=1e-9, abs=1e-6)
        unbalanced += r.body_force != 0
        sb, sr = b.stress(px[k == d], py[k == d]), r.stress(px[k == d], py[k == d])
        for u, v in zip(sb, sr):
            np.testing.assert_allclose(u, v, rtol=1e-9, atol=1e-10 * scale)
    assert unbalanced > 10           # the synthetic forces are not in equilibrium


def test_take_keeps_each_disks_own_loads(frame):
    batch = solve_packing(frame)
    rows = np.array([5, 2, 300, 2])
    sub = batch.take(rows)
    assert len(sub) == 4 and list(sub.loaded) == list(batch.loaded[rows])
    for a, k in enumerate(rows):
        if batch[k] is None:
            assert sub[a] is None
            continue
        np.testing.assert_array_equal(sub[a]._zk, batch[k]._zk)
        x = np.array([0.1, -0.3]) * frame.radius[k]
        np.testing.assert_allclose(sub.principal_difference(np.full(2, a), x, x[::-1]),
                                   batch[k].principal_difference(x, x[::-1]), rtol=1e-12)
    mask = np.zeros(len(batch), bool)
    mask[[7, 9]] = True
    assert len(batch.take(mask)) == 2


def _render_loop(centres, radii, sols, pixels, extent, thickness, C):
    """The per-disk paint loop the vectorised render replaced (reference)."""
    xlo, xhi, ylo, yhi = extent
    h = max(xhi - xlo, yhi - ylo) / pixels
    W = max(1, int(np.ceil((xhi - xlo) / h - 1e-9)))
    H = max(1, int(np.ceil((yhi - ylo) / h - 1e-9)))
    img = np.zeros((H, W))
    for (cx, cy), R, sol in zip(centres, radii, sols):
        i0, i1 = max(0, int((cx - R - xlo) / h)), min(W, int((cx + R - xlo) / h) + 2)
        j0, j1 = max(0, int((cy - R - ylo) / h)), min(H, int((cy + R - ylo) / h) + 2)
        if i0 >= i1 or j0 >= j1:
            continue
        X, Y = np.meshgrid(xlo + (np.arange(i0, i1) + 0.5) * h - cx,
                           ylo + (np.arange(j0, j1) + 0.5) * h - cy)
        inside = X * X + Y * Y < R * R
        ds = np.zeros(int(inside.sum())) if sol is None else \
            sol.principal_difference(X[inside], Y[inside])
        img[j0:j1, i0:i1][inside] = intensity(ds, thickness, C)
    return img


@pytest.mark.parametrize("crop", [False, True])
def test_vectorised_render_paints_what_the_loop_painted(frame, crop):
    batch = solve_packing(frame)
    ref = _per_disk(frame)
    x, r = frame.x, frame.radius
    lo, hi = (x - r[:, None]).min(0), (x + r[:, None]).max(0)
    # crop: an extent cutting through disks on every side (disks half outside the image)
    extent = (lo[0] + 0.3 * (hi[0] - lo[0]), hi[0] - 0.2 * (hi[0] - lo[0]),
              lo[1] + 0.25 * (hi[1] - lo[1]), hi[1] - 0.3 * (hi[1] - lo[1])) if crop \
        else (lo[0], hi[0], lo[1], hi[1])
    C = 2e-7
    got, _ = render(x, r, batch, pixels=300, extent=extent, thickness=T, stress_optic=C)
    want = _render_loop(x, r, ref, 300, extent, T, C)
    assert got.shape == want.shape
    assert np.mean(want > 0.05) > 0.2                  # a picture, not a black frame
    np.testing.assert_allclose(got, want, atol=1e-7)
    # a plain list of DiskSolution renders the same picture
    listed, _ = render(x, r, ref, pixels=300, extent=extent, thickness=T, stress_optic=C)
    np.testing.assert_allclose(listed, want, atol=1e-12)


def test_render_refuses_a_solution_count_that_is_not_one_per_disk(frame):
    from lammpsgran.elastic import ElasticInputError
    with pytest.raises(ElasticInputError, match="one per disk"):
        render(frame.x, frame.radius, solve_packing(frame).take([0, 1]), pixels=50,
               thickness=T, stress_optic=1e-7)
