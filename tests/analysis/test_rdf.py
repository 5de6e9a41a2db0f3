"""2D g(r) of disk centres with open, edge-corrected boundaries (lammpsgran.analysis.rdf).

Checks against known answers: a Poisson pattern (ideal gas) has g = 1 at every r, right up
to the walls' reach, in a rectangle and in an annulus; a triangular lattice of spacing a has
its peaks at a, sqrt(3) a and 2 a with 6, 6 and 6 neighbours; the normalisation is the 2D one
(ring area, N/A), which MDAnalysis's InterRDF on the same frame does not give (it comes out
as ~ (1 m) / (2 r): 3D shells in a 1 m-thick box).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lammpsgran.analysis.rdf import RDF2D, Window


def _poisson(rng, window: Window, n: int) -> np.ndarray:
    if window.kind == "rectangle":
        xlo, xhi, ylo, yhi = window.params
        return np.column_stack([rng.uniform(xlo, xhi, n), rng.uniform(ylo, yhi, n)])
    a, b = window.params
    rho = np.sqrt(rng.uniform(a * a, b * b, n))
    t = rng.uniform(0, 2 * math.pi, n)
    return np.column_stack([rho * np.cos(t), rho * np.sin(t)])


@pytest.mark.parametrize("window, r_max", [
    (Window.rectangle(0.0, 0.2, 0.0, 0.1), 0.08),         # r_max close to the short side
    (Window.annulus(0.05, 0.15), 0.09),                    # Couette-like ring
])
def test_ideal_gas_is_one_everywhere_including_near_walls(window, r_max):
    rng = np.random.default_rng(3)
    rdf = RDF2D(r_max=r_max, bins=16)
    for _ in range(60):
        rdf.compute_positions(_poisson(rng, window, 600), window)
    res = rdf.results
    g = res.g
    # 60 frames x 600 points: the noise per bin is a few percent at small r, less further out
    assert np.all(np.abs(g[2:] - 1) < 0.04), g
    assert abs(np.average(g, weights=res.counts) - 1) < 0.01
    assert res.density == pytest.approx(600 / window.area)
    # without the correction the pairs the walls cut off make g fall with r: it matters
    ring = math.pi * (rdf.edges[1:] ** 2 - rdf.edges[:-1] ** 2)
    naive = window.area * 2 * res.counts / (60 * 600 * 599 * ring)
    assert naive[-1] < 0.75


def test_triangular_lattice_peaks_and_coordination():
    a = 0.01
    rows, cols = 24, 24
    x = np.array([[(c + 0.5 * (r % 2)) * a, r * a * math.sqrt(3) / 2]
                  for r in range(rows) for c in range(cols)])
    w = Window.rectangle(x[:, 0].min() - a / 4, x[:, 0].max() + a / 4,
                         x[:, 1].min() - a / 4, x[:, 1].max() + a / 4)
    rdf = RDF2D(r_max=2.3 * a, bins=230).compute_positions(x, w)
    r, g = rdf.results.r, rdf.results.g
    # a perfect lattice: g is non-zero only in the bins of its shells
    nz = np.flatnonzero(g > 0)
    groups = np.split(nz, np.flatnonzero(np.diff(nz) > 1) + 1)
    peaks = [np.average(r[k], weights=g[k]) for k in groups]
    assert len(peaks) == 3
    np.testing.assert_allclose(peaks, [a, math.sqrt(3) * a, 2 * a], rtol=0.01)
    # nothing between the shells (a perfect lattice)
    between = (r > 1.05 * a) & (r < 0.95 * math.sqrt(3) * a)
    assert np.all(g[between] == 0)
    # coordination: integral of rho g(r) 2 pi r dr over the first shell = 6 neighbours
    ring = math.pi * (rdf.edges[1:] ** 2 - rdf.edges[:-1] ** 2)
    first = (r > 0.9 * a) & (r < 1.1 * a)
    assert np.sum(rdf.results.density * g[first] * ring[first]) == pytest.approx(6.0, rel=0.03)


def test_window_circle_fraction_closed_form_matches_sampling():
    w = Window.annulus(0.05, 0.15)
    rng = np.random.default_rng(0)
    c = _poisson(rng, w, 50)
    r = rng.uniform(0.001, 0.2, 50)
    t = np.linspace(0, 2 * math.pi, 20001)[:-1]
    for ci, ri in zip(c, r):
        pts = ci + ri * np.column_stack([np.cos(t), np.sin(t)])
        exact = w.circle_fraction(ci[None, :], np.array([ri]))[0]
        assert exact == pytest.approx(w.contains(pts).mean(), abs=2e-4)


def test_rejects_r_max_beyond_the_window():
    w = Window.rectangle(0, 0.1, 0, 0.05)
    with pytest.raises(ValueError, match="r_max"):
        RDF2D(r_max=0.06).compute_positions(np.random.default_rng(1).uniform(0, 0.05, (50, 2)), w)


def test_run_frames_and_mdanalysis_misnormalise(tmp_path):
    """On a real (NumPy-engine) box run: RDF2D sees contact at one diameter and g -> 1 far
    off; MDAnalysis's InterRDF on the same universe is off by the 3D normalisation.  The
    run goes in as a Run or as a path; a length where the run goes says so."""
    import lammpsgran
    m = lammpsgran.run("box", tmp_path / "box", engine="numpy", progress=False,
                       overrides=["run.steps=400", "run.dump_every=200",
                                  "run.gravity=[0.0, 0.0]", "particles.speed=0.0"])
    assert m.status == "ok"
    run = lammpsgran.open_run(tmp_path / "box")
    rdf = RDF2D(run, r_max=0.05, bins=50).run()
    res = rdf.results
    assert list(rdf.frames) == [0, 1, 2] and rdf.n_frames == 3
    d_small = 0.0074
    peak_r = res.r[np.argmax(res.g)]
    assert d_small * 0.95 < peak_r < 0.0089 * 1.1          # first neighbours at contact
    assert np.mean(res.g[res.r > 0.035]) == pytest.approx(1.0, abs=0.15)
    assert res.g_err.shape == res.g.shape
    by_path = RDF2D(tmp_path / "box", r_max=0.05, bins=50).run(start=-2)
    # a str path as well (issue 18: a path raised ImportError)
    assert list(RDF2D(str(tmp_path / "box"), r_max=0.05, bins=50).run(start=-2).frames) == [1, 2]
    assert list(by_path.frames) == [1, 2]
    with pytest.raises(TypeError, match="the run comes first"):
        RDF2D(0.05, bins=50)
    from MDAnalysis.analysis.rdf import InterRDF
    u = run.universe()
    mda = InterRDF(u.atoms, u.atoms, nbins=50, range=(0.0, 0.05), exclusion_block=(1, 1)).run()
    far = mda.results.bins > 0.035
    # shells 4 pi r^2 dr of a 1 m-thick box instead of rings 2 pi r dr: g ~ (1 m) / (2 r)
    ratio = mda.results.rdf[far] / (1.0 / (2 * mda.results.bins[far]))
    assert 0.5 < np.mean(ratio) < 1.5 and np.mean(mda.results.rdf[far]) > 5
