"""Several disks: run-directory contacts, the three-disk system, photoelastic images, CLI."""

import argparse

import numpy as np
import pytest

from lammpsgran.elastic import (ElasticInputError, Load, contact_loads, read_frame,
                                solve_assembly, solve_disk, solve_packing, three_disks)
from lammpsgran.testing import assert_airy
from lammpsgran.rundir.synthetic import write_rundir
from lammpsgran.elastic.photoelastic import intensity, render, render_rundir

R, T, F = 5e-3, 4e-3, 0.8          # disk radius [m], thickness [m], chain force [N]
E, NU = 4e6, 0.5


def _chain(tmp_path, *, extra=""):
    """wall(1) - disk(2) - disk(3) - disk(4) - wall(5) along x, compressed by F; plus a
    neighbour pair (2, 6) inside the cutoff that does not touch (fn = ft = 0)."""
    x = np.array([[0, 0], [2 * R, 0], [4 * R, 0], [6 * R, 0], [8 * R, 0], [2 * R, 2.05 * R]])
    rows = []
    for a in range(1, 5):            # id a pushes id a+1 apart: force on id1 is -x
        rows.append([a, a + 1, 2 * R, F, -F, 0.0, 0.0, 0.0])
    rows.append([2, 6, 2.05 * R, 0.0, 0.0, 0.0, 0.0, 0.0])
    return write_rundir(tmp_path / f"run{extra}", x, np.full(6, R), rows, thickness=T)


def test_reader_drops_untouching_pairs_and_divides_by_thickness(tmp_path):
    fr = read_frame(_chain(tmp_path))
    assert fr.thickness == T and fr.contacts["id1"].size == 4
    loads = contact_loads(fr)
    mid = loads[2]                    # atom id 3
    np.testing.assert_allclose(sorted(np.cos(ld.angle) for ld in mid), [-1.0, 1.0])
    assert all(ld.force == pytest.approx(F / T) and abs(ld.tangential) < 1e-12 for ld in mid)
    assert loads[5] == []            # the untouching neighbour


def test_middle_disk_of_a_wall_chain_is_in_diametral_compression(tmp_path):
    run_dir = _chain(tmp_path)
    fr = read_frame(run_dir)
    sols = solve_packing(fr)
    sol = sols[2]
    assert abs(sol.body_force) < 1e-9 * F / T / R ** 2     # balanced: no inertial term
    # Frocht's closed form, against the packing's own (vectorised) solution of every disk
    # of the frame in diametral compression: the three chain disks, equal opposite forces
    assert assert_airy(run_dir, rtol=1e-8) == 3
    assert assert_airy(run_dir, atom=3, rtol=1e-8) == 1
    # the end disks touch a wall on one side and a disk on the other: also balanced
    assert abs(sols[1].net_force) < 1e-9 * F / T


def test_unbalanced_disk_in_a_frame_is_balanced_by_inertia(tmp_path):
    x = np.array([[0.0, 0.0], [2 * R, 0.0]])
    run = write_rundir(tmp_path / "pair", x, np.full(2, R),
                       [[1, 2, 2 * R, F, -F, 0.0, 0.0, 0.3 * F]], thickness=T)
    fr = read_frame(run)
    sols = solve_packing(fr)
    # force on disk 1 (atom id 1) is (-F, 0.3F)/T: d'Alembert body force opposes it
    assert sols[0].body_force == pytest.approx(-(-F + 0.3j * F) / T / (np.pi * R ** 2))
    assert sols[1].body_force == pytest.approx((-F + 0.3j * F) / T / (np.pi * R ** 2))
    assert sols[0].net_torque == pytest.approx(0.3 * F / T * R)


def test_contacts_without_tangential_columns_parse_by_name(tmp_path):
    run = _chain(tmp_path)
    text = (run / "contacts.dump").read_text().splitlines()
    hdr = text.index("ITEM: ENTRIES id1 id2 dist fn fnx fny ftx fty")
    text[hdr] = "ITEM: ENTRIES fnx id2 id1 fny fn dist"
    for k in range(hdr + 1, len(text)):
        v = text[k].split()
        if v:
            text[k] = " ".join([v[4], v[1], v[0], v[5], v[3], v[2]])
    (run / "contacts.dump").write_text("\n".join(text) + "\n")
    fr = read_frame(run)
    assert fr.contacts["id1"].tolist() == [1, 2, 3, 4]
    np.testing.assert_allclose(fr.contacts["fnx"], -F)
    np.testing.assert_allclose(fr.contacts["ftx"], 0.0)


def test_bad_run_directory_and_frame_are_named(tmp_path):
    with pytest.raises(ElasticInputError, match="RUNDIR"):
        read_frame(tmp_path)
    with pytest.raises(ElasticInputError, match=r"frame = 3 .*\[-1, 0\]"):
        read_frame(_chain(tmp_path), 3)


# ------------------------------------------------------------------ three disks
def test_three_disks_equilibrium_symmetry_and_continuity():
    P = 100.0
    a = three_disks(R, P, width=0.05, youngs_modulus=E, poisson_ratio=NU)
    np.testing.assert_allclose(a.normal, P / np.sqrt(3), rtol=1e-9)
    assert np.max(np.abs(a.tangential)) < 1e-8 * P
    gap = a.continuity_gap()
    assert np.max(gap) < 1e-9 * np.max(np.abs(a.rigid[:, :2]))
    assert np.max(np.abs(a.rigid[:, :2])) > 0                    # the disks do approach
    # 120-degree symmetry: disk 1 is disk 0 rotated by +120 degrees
    rng = np.random.default_rng(1)
    r, t = 0.9 * R * np.sqrt(rng.random(200)), 2 * np.pi * rng.random(200)
    x, y = r * np.cos(t), r * np.sin(t)
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    s0 = a.solutions[0].stress(x, y)
    s1 = a.solutions[1].stress(c * x - s * y, s * x + c * y)
    S0 = np.array([[s0[0], s0[2]], [s0[2], s0[1]]]).transpose(2, 0, 1)
    Q = np.array([[c, -s], [s, c]])
    rot = Q @ S0 @ Q.T
    scale = P / (np.pi * R)
    assert np.max(np.abs(rot[:, 0, 0] - s1[0])) < 1e-8 * scale
    assert np.max(np.abs(rot[:, 0, 1] - s1[2])) < 1e-8 * scale


def test_two_disk_chain_approach_is_twice_the_diametral_compression():
    """Independent check of the continuity solve: the rigid approach of two stacked disks
    under end loads equals twice the pole displacement of one disk in diametral compression."""
    P, w = 50.0, 0.04
    a = solve_assembly([(0, 0), (0, 2 * R)], [R, R], [(0, 1)],
                       [(0, Load(-np.pi / 2, P, w)), (1, Load(np.pi / 2, P, w))],
                       contact_width=w, youngs_modulus=E, poisson_ratio=NU)
    one = solve_disk(R, [Load(np.pi / 2, P, w), Load(-np.pi / 2, P, w)], youngs_modulus=E,
                     poisson_ratio=NU)
    ur, _ = one.boundary_displacement(np.array([np.pi / 2]))
    assert a.normal[0] == pytest.approx(P)
    assert a.rigid[1, 1] == pytest.approx(2 * ur[0], rel=1e-9)
    assert abs(a.rigid[1, 0]) < 1e-9 * abs(ur[0])


def test_unbalanced_external_loads_are_refused():
    with pytest.raises(ElasticInputError, match="balanced over the whole assembly"):
        solve_assembly([(0, 0), (0, 2 * R)], [R, R], [(0, 1)], [(0, Load(-np.pi / 2, 5.0, 0.1))],
                       youngs_modulus=E, poisson_ratio=NU)


# ------------------------------------------------------------------ photoelastic
def test_intensity_dark_plus_bright_is_one_and_has_the_fringe_period():
    ds = np.linspace(0, 1e4, 101)
    C, t, lam = 1e-9, 5e-3, 550e-9
    np.testing.assert_allclose(intensity(ds, t, C, lam) + intensity(ds, t, C, lam, True), 1.0)
    period = lam / (C * t)           # one fringe per lambda / (C t) of stress difference
    np.testing.assert_allclose(intensity(np.array([0.5 * period, period]), t, C, lam), [1, 0],
                               atol=1e-12)


def test_rendered_diametral_disk_matches_closed_form_and_is_dark_outside():
    P = 100.0
    sol = solve_disk(R, [Load(np.pi / 2, P), Load(-np.pi / 2, P)])
    C, t, lam = 2e-8, 5e-3, 550e-9
    img, ext = render([(0.0, 0.0)], [R], [sol], pixels=101, thickness=t, stress_optic=C,
                      wavelength=lam, extent=(-R, R, -R, R))
    h = 2 * R / 101
    centre = img[50, 50]                                # the pixel centred on the origin
    ds_centre = 8 * P / (np.pi * 2 * R)                 # 2P/(pi D) + 6P/(pi D)
    assert centre == pytest.approx(np.sin(np.pi * C * t * ds_centre / lam) ** 2, abs=1e-9)
    assert img[0, 0] == 0.0 and img[-1, -1] == 0.0      # corners are outside the disk
    # fringe order is highest next to the loads: many more fringes there than at the centre
    ds, _ = render([(0.0, 0.0)], [R], [sol], pixels=101, thickness=t, stress_optic=C,
                   wavelength=lam, extent=(-R, R, -R, R), quantity="dsigma")
    near = ds[int((0.95 * R + R) / h), 50]             # ~0.05 R from the load
    assert near > 5 * ds_centre
    assert np.allclose(img, img[::-1, :], atol=1e-9)      # mirror symmetry of the pattern


def test_wall_disks_load_their_neighbours_but_are_not_drawn(tmp_path):
    x = np.array([[0, 0], [2 * R, 0], [4 * R, 0], [6 * R, 0], [8 * R, 0], [2 * R, 2.05 * R]])
    rows = [[a, a + 1, 2 * R, F, -F, 0.0, 0.0, 0.0] for a in range(1, 5)]
    run = write_rundir(tmp_path / "walls", x, np.full(6, R), rows, thickness=T,
                       types=[2, 1, 1, 1, 2, 1], roles={1: "free", 2: "wall"})
    fr = read_frame(run)
    assert fr.wall.tolist() == [True, False, False, False, True, False]
    img, ext, info = render_rundir(run, pixels=180, stress_optic=1e-8)
    assert info["disks"] == 4 and info["walls"] == 2
    h = (ext[1] - ext[0]) / img.shape[1]
    col = lambda xc: int((xc - ext[0]) / h)  # noqa: E731
    row = int((0.0 - ext[2]) / h)
    assert img[row, col(0.0)] == 0.0                      # wall disk left dark
    assert img[row, col(8 * R)] == 0.0
    assert img[row, col(2 * R + 0.5 * R)] > 0.0           # its neighbour is lit
    with_walls = render_rundir(run, pixels=180, stress_optic=1e-8, walls=True)[0]
    assert with_walls[row, col(0.0)] > 0.0


def test_rendering_a_run_frame(tmp_path):
    img, ext, info = render_rundir(_chain(tmp_path), pixels=200, stress_optic=1e-8)
    assert img.shape[1] == 200 and 0 <= img.min() and img.max() <= 1
    assert info["disks"] == 6 and info["contacts"] == 4 and info["thickness"] == T
    bright = render_rundir(_chain(tmp_path, extra="b"), pixels=200, stress_optic=1e-8,
                           brightfield=True)[0]
    np.testing.assert_allclose(img + bright, 1.0, atol=1e-12)


# ------------------------------------------------------------------ CLI
def _cli(argv):
    from lammpsgran.cli.main import main
    return main(argv)


def test_cli_photoelastic_writes_a_small_png(tmp_path, capsys):
    run = _chain(tmp_path)
    out = tmp_path / "frame.png"
    assert _cli(["photoelastic", str(run), "--out", str(out), "--pixels", "300",
                 "--fringe-constant", "auto"]) == 0
    assert out.stat().st_size < 200_000 and out.read_bytes()[:4] == b"\x89PNG"
    assert _cli(["photoelastic", str(run), "--frame", "7"]) == 2
    assert "frame = 7" in capsys.readouterr().err


def test_cli_stress_cases_and_bad_flags(tmp_path, capsys):
    out = tmp_path / "s.png"
    pe = tmp_path / "pe.png"
    assert _cli(["stress", "--case", "three-disk", "--out", str(out), "--pixels", "120",
                 "--photoelastic", str(pe)]) == 0
    assert out.exists() and pe.exists() and out.stat().st_size < 200_000
    assert _cli(["stress", "--load", "0:1", "--load", "3.141592653589793:1", "--out", str(out),
                 "--pixels", "60"]) == 0
    assert _cli(["stress", "--load", "0:1", "--out", str(out)]) == 2
    assert "net force" in capsys.readouterr().err
    assert _cli(["stress", "--case", "square"]) == 2
    assert "case = 'square'" in capsys.readouterr().err
    assert _cli(["stress", "--load", "0:1:5"]) == 2
    assert "--load = '0:1:5'" in capsys.readouterr().err
