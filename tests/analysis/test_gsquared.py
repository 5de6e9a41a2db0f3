"""G^2 of the synthetic photoelastic images (lammpsgran.analysis.gsquared)."""

import numpy as np
import pytest

from lammpsgran.analysis import AnalysisInputError, GSquared
from lammpsgran.analysis.contacts import Snapshot
from lammpsgran.analysis.gsquared import gsquare_m, gsquared_image, render_snapshot

from ._runs import COUETTE_START, box_run, couette_run



def test_gsquared_of_a_ramp_and_a_plane_follows_gsquare_m():
    y, x = np.mgrid[0:20, 0:30].astype(float)
    a, b = 0.01, 0.003
    g = gsquared_image(a * x + b * y)
    # g1 = -2a, g2 = -2b, g3 = 2(a - b), g4 = 2(a + b)
    expect = a * a + b * b + (a - b) ** 2 / 2 + (a + b) ** 2 / 2
    assert np.all(np.isnan(g[0])) and np.all(np.isnan(g[:, -1]))
    np.testing.assert_allclose(g[1:-1, 1:-1], expect, rtol=1e-12)
    assert gsquare_m(a * x) == pytest.approx(np.sum(np.full((18, 28), 2 * a * a) / 4)
                                            / (27 * 17), rel=1e-12)


def test_the_module_docstring_gives_gsquare_m_s_divisor():
    """The module's account of ``gsquare.m``'s scalar names the divisor the function uses
    (issue 18: it said ``(nx - 1)(ny - 1)``, the function divides by ``(nx - 3)(ny - 3)``)."""
    import re
    from lammpsgran.analysis import gsquared
    pattern = re.compile(r"\(nx\s*-\s*(\d)\)\s*\(ny\s*-\s*(\d)\)")
    in_module = set(pattern.findall(" ".join(gsquared.__doc__.split())))
    in_function = set(pattern.findall(" ".join(gsquare_m.__doc__.split())))
    assert in_function == {("3", "3")} and in_module == in_function, (in_module, in_function)


def test_frames_render_as_render_rundir_draws_them():
    import lammpsgran
    from lammpsgran.elastic.photoelastic import render_rundir
    run = lammpsgran.open_run(box_run())
    frames = list(run.frames())
    k = len(frames) - 1
    cf = list(run.contacts())[k]
    snap = Snapshot(frames[k], cf, k, 0.0, run.roles())
    a, ext_a = render_snapshot(snap, 3e-3, pixels=200, stress_optic=1e-7)
    b, ext_b, _ = render_rundir(run.path, k, pixels=200, stress_optic=1e-7)
    np.testing.assert_allclose(ext_a, ext_b)
    np.testing.assert_array_equal(a, b)


@pytest.mark.lammps
def test_the_calibration_line_of_a_sheared_couette():
    g = GSquared(couette_run(), pixels_per_radius=8).run(t_start=COUETTE_START, step=60)
    assert len(g.times) >= 3
    assert g.results.slope > 10 * g.results.slope_err > 0
    assert g.results.r > 0.8                       # per disk, over the linear range
    assert g.results.image_r > 0.9                 # per image, against the pressure
    assert g.results.disks > 100 and np.isfinite(g.results.stress_optic)
    # unloaded disks are dark: no gradient
    assert np.nanmax(g.results.disk_g2[g.results.disk_force == 0], initial=0.0) < 1e-12
    with pytest.raises(AnalysisInputError, match="stress_optic"):
        GSquared(couette_run(), stress_optic=-1)


@pytest.mark.lammps
def test_tile_by_tile_g2_equals_the_whole_image():
    """Large images are analysed tile by tile (memory); the per-disk means must be those of
    the whole image, disks on tile borders included."""
    import lammpsgran
    from lammpsgran.analysis.gsquared import disk_means, tiled_disk_g2
    run = lammpsgran.open_run(couette_run())
    k = 8
    fr = next(run.frames(frames={k}))
    cf = next(run.contacts(frames={k}))
    snap = Snapshot(fr, cf, k, 0.0, run.roles())
    kw = dict(pixels=600, stress_optic=2e-7, brightfield=False, interior=0.8)
    whole, tot, npx, ext, h, img, g2 = tiled_disk_g2(snap, 3e-3, **kw)
    assert img is not None and img.shape[1] == 600
    tiled, tot_t, npx_t, _, h_t, none, _ = tiled_disk_g2(snap, 3e-3, tile=128, **kw)
    assert none is None and h_t == h
    assert np.isfinite(whole).sum() > 100 and np.nanmax(whole) > 0
    np.testing.assert_allclose(tiled, whole, rtol=1e-9, atol=1e-15)
    assert npx_t == npx and tot_t == pytest.approx(tot, rel=1e-9)
    rows = np.flatnonzero(snap.free)
    ref, _, _ = disk_means(g2, fr.x[rows], 0.8 * fr.radius[rows], ext[0], ext[2], h)
    np.testing.assert_array_equal(ref, whole)
