"""The contact network: coordination with rattlers, the force tail, fabric, force chains
(lammpsgran.analysis.network), on hand-made packings with known answers and a real run."""

import math

import numpy as np
import pytest

from lammpsgran.analysis import AnalysisInputError, ContactNetwork
from lammpsgran.analysis.network import rattlers
from lammpsgran.elastic.run_stress import synthetic_packing
from lammpsgran.rundir.synthetic import write_rundir

from ._runs import couette_analyses, couette_run


R, F = 4e-3, 0.1


def _pair(a, b, x, f=F):
    """contacts.dump row for touching disks a, b (1-based ids): repulsive force on a."""
    d = x[b - 1] - x[a - 1]
    n = d / np.hypot(*d)
    return [a, b, np.hypot(*d), f, *(-f * n), 0.0, 0.0]


def _hexagon(tmp_path):
    """A centre disk and its 6 touching neighbours (a closed ring), a rattler touching one
    outer disk only, and a lone disk: Z = (6 + 6 x 3) / 7 non-rattlers, 2 rattlers of 9."""
    ang = np.radians(60 * np.arange(6))
    x = np.vstack([[0, 0], 2 * R * np.c_[np.cos(ang), np.sin(ang)], [4 * R, 0], [0, 10 * R]])
    rows = [_pair(1, k, x) for k in range(2, 8)]
    rows += [_pair(k, k % 6 + 2, x) for k in range(2, 8)]
    rows += [_pair(2, 8, x)]
    return write_rundir(tmp_path / "hex", x, np.full(9, R), rows, thickness=3e-3)


def test_coordination_excludes_and_counts_rattlers(tmp_path):
    n = ContactNetwork(_hexagon(tmp_path)).run()
    assert n.results.coordination == pytest.approx(24 / 7, rel=1e-12)
    assert n.results.rattler_fraction == pytest.approx(2 / 9, rel=1e-12)
    assert n.results.coordination_all == pytest.approx(2 * 13 / 9, rel=1e-12)
    assert n.results.z_distribution[3] == pytest.approx(6 / 7)
    assert n.results.z_distribution[6] == pytest.approx(1 / 7)
    # six-fold contacts: an isotropic fabric
    np.testing.assert_allclose(n.results.fabric, 0.5 * np.eye(2), atol=1e-12)
    assert n.results.anisotropy == pytest.approx(0.0, abs=1e-12)


def test_rattler_removal_is_iterative():
    # a chain 0-1-2 hanging on a wall by disk 0: 2 has one contact, then 1, then 0
    i, j, jf = np.array([0, 1, 0]), np.array([1, 2, 0]), np.array([True, True, False])
    assert rattlers(i, j, jf, 3).tolist() == [True, True, True]
    # a triangle is not
    i, j, jf = np.array([0, 1, 2]), np.array([1, 2, 0]), np.array([True, True, True])
    assert not rattlers(i, j, jf, 3).any()


def test_a_straight_loaded_line_is_one_force_chain_along_x(tmp_path):
    """wall - 5 disks - wall along x, heavily loaded, beside a loose row of lightly touching
    disks: one chain of 5, orientation 0 deg, fabric anisotropy 2 along x for the line."""
    line = np.c_[2 * R * np.arange(7), np.zeros(7)]
    loose = np.c_[2 * R * np.arange(1, 6), np.full(5, 3 * R)]
    x = np.vstack([line, loose])
    types = [2, 1, 1, 1, 1, 1, 2] + [1] * 5
    rows = [_pair(a, a + 1, x, 10 * F) for a in range(1, 7)]
    d = write_rundir(tmp_path / "line", x, np.full(12, R), rows, thickness=3e-3, types=types,
                     roles={1: "free", 2: "wall"})
    n = ContactNetwork(d).run()
    assert n.results.chains_per_frame == 1.0
    assert [len(c) for c in n.last_chains] == [5]
    assert n.results.chain_length_pdf[5] == 1.0
    k = int(np.argmax(n.results.chain_angle_pdf))
    assert n.results.chain_angles[k] == pytest.approx(5.0)              # the [0, 10) deg bin
    assert n.results.anisotropy == pytest.approx(2.0)
    assert n.results.fabric_angle == pytest.approx(0.0, abs=1e-9)
    assert n.results.rattler_fraction == pytest.approx(5 / 10)


def test_exponential_forces_give_a_unit_tail():
    """synthetic_packing draws every normal force from an exponential: P(f/<f>) = exp(-x)."""
    x, r, contacts = synthetic_packing(6000, seed=2)
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        d = write_rundir(Path(tmp) / "syn", x, r, contacts, thickness=3e-3)
        n = ContactNetwork(d).run()
    assert n.results.force_tail == pytest.approx(1.0, abs=0.06)
    assert n.results.tail_fraction == pytest.approx(math.exp(-1), abs=0.02)
    area = np.sum(n.results.pdf * np.diff(n.edges))
    assert area == pytest.approx(1 - math.exp(-6), abs=0.01)


@pytest.mark.lammps
def test_a_sheared_couette_has_a_network_with_error_bars():
    _, n = couette_analyses()
    assert 2 < n.results.coordination < 6 and 0 <= n.results.rattler_fraction < 1
    assert n.results.coordination_err > 0 and n.results.force_tail_err > 0
    assert 0.3 < n.results.force_tail < 3
    assert n.blocks.n_blocks >= 8
    assert n.results.chains_per_frame > 1
    assert np.nansum(n.results.chain_angle_pdf * np.diff(n.orient_edges)) == pytest.approx(1.0)
    with pytest.raises(AnalysisInputError, match="chain_angle"):
        ContactNetwork(couette_run(), chain_angle=95)
