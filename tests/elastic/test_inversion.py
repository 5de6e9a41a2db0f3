"""Photoelastic force inversion: the forward model, the fits, the scores, the command.

Frames here are small synthetic packings written as run directories (no LAMMPS), except the
module at the end, which inverts a real LAMMPS run."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lammpsgran.cli.main import main
from lammpsgran.elastic import Load, solve_disk
from lammpsgran.elastic.inversion import find_candidates, invert
from lammpsgran.elastic.inversion.degrade import Degradation, degrade_image
from lammpsgran.elastic.inversion.frames import image_frame
from lammpsgran.elastic.inversion.model import intensity_of, unit_fields
from lammpsgran.elastic.inversion.score import match, score
from lammpsgran.elastic.run_stress import read_frame, synthetic_packing
from lammpsgran.rundir.synthetic import write_rundir

T = 4e-3


def test_unit_fields_are_the_disk_solution_of_unbalanced_loads():
    """D = T_yy - T_xx + 2i T_xy of the linear model against solve_disk, three loads that do
    not balance (the inertial body force and torque are part of both)."""
    rng = np.random.default_rng(1)
    R = 7.3
    ang = np.array([0.3, 2.0, -1.9])
    fn, ft = np.array([1.0, 0.7, 0.4]), np.array([0.1, -0.2, 0.05])
    sol = solve_disk(R, [Load(a, f, None, t) for a, f, t in zip(ang, fn, ft)],
                     balance="inertial")
    rr, th = R * np.sqrt(rng.uniform(0, 0.95, 500)), rng.uniform(0, 2 * np.pi, 500)
    x, y = rr * np.cos(th), rr * np.sin(th)
    sxx, syy, sxy = sol.stress(x, y)
    c = np.empty(6)
    c[0::2], c[1::2] = fn, ft
    D = unit_fields(x, y, R, ang) @ c
    ref = syy - sxx + 2j * sxy
    assert np.max(np.abs(D - ref)) < 1e-12 * np.max(np.abs(ref))


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    """A 12-disk synthetic packing (equal disks) (exponential normal forces, tangential up to 0.3 f_n) as a
    run directory (every fourth touching pair dropped from the contacts: a spurious
    candidate), imaged at R = 16 px, 1 fringe at R/2 from a median contact."""
    x, r, con = synthetic_packing(12, seed=3, radius=(5e-3, 5e-3), friction=0.3)
    con = con[np.arange(len(con)) % 4 != 0]    # a neighbour in every four carries no force
    d = write_rundir(tmp_path_factory.mktemp("inv") / "run", x, r, con, thickness=T)
    fr = read_frame(d)
    return d, image_frame(fr, radius_px=16, fringes=1.0)


def _inv(im, img=None, gap=0.05, method="global"):
    cand = find_candidates(im.x, im.y, im.r, gap=gap, keep=im.fit)
    return invert(im.image if img is None else img, im.x, im.y, im.r, candidates=cand,
                  fit=im.fit, friction=0.3, method=method, newton_per_q=im.newton_per_q)


@pytest.mark.parametrize("method", ["per-disk", "global"])
def test_noiseless_image_gives_the_true_forces(frame, method):
    _d, im = frame
    inv = _inv(im, method=method)
    t = match(inv, im.truth, im.fit)["true"]
    F = np.hypot(t["fn"], t["ft"])
    ok = F > 0.05 * np.median(F)
    assert ok.sum() >= 12 and t["candidate"].all()
    # the per-disk fits converge to rounding; the global one polishes them with inexact
    # (20-iteration LSMR) steps and stops within ~1e-6 N of them
    tol = 1e-6 if method == "per-disk" else 1e-3
    assert np.max(np.abs(t["fn_fit"][ok] - t["fn"][ok]) / t["fn"][ok]) < tol
    assert np.max(np.abs(t["ft_fit"][ok] - t["ft"][ok]) / F[ok]) < tol


def test_global_fit_obeys_newtons_third_law_where_the_per_disk_fit_does_not(frame):
    """With noise, the two disks of a contact disagree in the per-disk fit; the global fit
    has one force per contact, so the forces on its two disks cancel exactly."""
    _d, im = frame
    img = degrade_image(im.image, Degradation(noise=0.05), np.random.default_rng(0))
    per = _inv(im, img, method="per-disk")
    both = np.all(np.isfinite(per.sides[:, :, 0]), axis=1) & (per.qn > 0.1 * per.qn.max())
    assert np.median(per.newton_residual()[both]) > 1e-4
    glob = _inv(im, img, method="global")
    n = np.exp(1j * glob.candidates.angle_i)
    on_i = (-glob.fn + 1j * glob.ft) * n            # the loads the two disks' models carry
    on_j = (-glob.fn + 1j * glob.ft) * (-n)
    assert np.all(on_i + on_j == 0)
    # and the global fit is no worse than the per-disk one at this noise
    assert score(glob, im.truth, im.fit)["normal_median"] <= \
        1.5 * score(per, im.truth, im.fit)["normal_median"]


def test_spurious_candidates_are_set_to_zero(frame):
    _d, im = frame
    inv = _inv(im)
    mt = match(inv, im.truth, im.fit)
    sp = mt["cand"]["spurious"]
    assert sp.sum() >= 4
    assert np.all(inv.fn[sp] < 1e-3 * np.median(np.abs(im.truth["fn"])))   # score: < 5%


def test_degradations_are_seeded_and_quantise_to_levels(frame):
    _d, im = frame
    d = Degradation(noise=0.02, quantise=8, blur=1.0, seed=4)
    a = degrade_image(im.image, d, np.random.default_rng(d.seed))
    b = degrade_image(im.image, d, np.random.default_rng(d.seed))
    assert np.array_equal(a, b) and not np.array_equal(a, im.image)
    assert np.allclose(a * 255, np.round(a * 255)) and a.min() >= 0 and a.max() <= 1


def test_invert_rundir_writes_forces_scores_and_page(frame, tmp_path):
    d, _im = frame
    out = tmp_path / "inv"
    assert main(["invert", str(d), "--radius-px", "16", "--fringes", "1", "--quiet",
                 "--out", str(out)]) == 0
    info = json.loads((out / "inversion.json").read_text())
    assert info["scores"]["normal_p90"] < 1e-3 and info["scores"]["lost"] == 0
    with open(out / "forces.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"id1", "id2", "fn_true", "ft_true", "fn_fit", "ft_fit"} <= set(rows[0])
    html = (out / "inversion.html").read_text()
    for png in ("images.png", "true_vs_fitted.png", "error_map.png", "network.png"):
        assert png in html and (out / png).stat().st_size > 1000
    # the image and disk table it wrote, inverted as an experimenter's (the command it
    # printed), give the run's forces again: the two forms agree to the 16-bit image
    argv = info["image_command"].split()[1:] + ["--quiet", "--out", str(tmp_path / "img")]
    assert main(argv) == 0
    again = sorted(float(r["fn"]) for r in csv.DictReader(open(tmp_path / "img" / "forces.csv")))
    true = sorted(float(r["fn_true"]) for r in rows if r["true"] == "1")
    np.testing.assert_allclose(again[-len(true):], true, rtol=1e-3)


def test_invert_an_image_in_its_own_axes(frame, tmp_path):
    """An experimenter's PNG (16-bit, y down) and DISKS.csv: the fitted forces are the true
    ones, tangential signs included, and fx, fy are in the image's axes."""
    from PIL import Image
    _d, im = frame
    H = im.image.shape[0]
    png = tmp_path / "disks.png"
    Image.fromarray(np.round(im.image[::-1] * 65535).astype(np.uint16)).save(png)
    keep = im.fit
    with open(tmp_path / "disks.csv", "w") as fh:
        fh.write("x,y,r\n")
        for x, y, r in zip(im.x[keep], (H - 1) - im.y[keep], im.r[keep]):
            fh.write(f"{x:.9f},{y:.9f},{r:.9f}\n")
    out = tmp_path / "out"
    assert main(["invert", "--image", str(png), "--disks", str(tmp_path / "disks.csv"),
                 "--fringe-constant", repr(float(im.fringe_value)), "--px-per-m",
                 repr(float(im.px_per_m)),
                 "--friction", "0.3", "--quiet", "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "forces.csv")))
    rows_of = np.flatnonzero(keep)
    truth = {(int(a), int(b)): (fn, ft) for a, b, fn, ft in
             zip(im.truth["i"], im.truth["j"], im.truth["fn"], im.truth["ft"])}
    med = np.median(np.abs(im.truth["fn"]))
    checked = 0
    for row in rows:
        a, b = rows_of[int(row["i"])], rows_of[int(row["j"])]
        fn, ft = truth.get((a, b), (0.0, 0.0))
        if fn > 0.05 * med:
            assert float(row["fn"]) == pytest.approx(fn, rel=2e-3)
            assert float(row["ft"]) == pytest.approx(ft, abs=2e-3 * fn)
            n = np.array([im.x[b] - im.x[a], -(im.y[b] - im.y[a])])   # i -> j, y down
            n /= np.hypot(*n)
            t_down = np.array([n[1], -n[0]])          # +theta as seen, in y-down axes
            f = -fn * n + ft * t_down
            assert float(row["fx"]) == pytest.approx(f[0], abs=2e-3 * fn)
            assert float(row["fy"]) == pytest.approx(f[1], abs=2e-3 * fn)
            checked += 1
    assert checked >= 8


@pytest.mark.parametrize("case, key", [
    ("not-an-image", "--image"), ("outside", "--disks row 1"), ("negative", "--disks row 0 r"),
    ("no-fringe", "--fringe-constant"), ("columns", "--disks"), ("zero-scale", "--px-per-m"),
    ("bad-fit", "--disks row 0 fit"), ("all-boundary", "--disks"),
])
def test_bad_image_input_is_refused_before_fitting(tmp_path, capsys, case, key):
    from PIL import Image
    png = tmp_path / "a.png"
    Image.fromarray(np.zeros((40, 50), np.uint8)).save(png)
    disks = tmp_path / "d.csv"
    disks.write_text({"outside": "x,y,r\n20,20,10\n60,20,10\n", "negative": "x,y,r\n20,20,-3\n",
                      "columns": "a,b\n1,2\n", "bad-fit": "x,y,r,fit\n20,20,10,yes\n",
                      "all-boundary": "x,y,r,fit\n20,20,10,0\n"}.get(case, "x,y,r\n20,20,10\n"))
    if case == "not-an-image":
        png.write_text("this is text")
    args = ["invert", "--image", str(png), "--disks", str(disks), "--px-per-m", "1000",
            "--quiet", "--out", str(tmp_path / "o")]
    if case != "no-fringe":
        args += ["--fringe-constant", "100"]
    if case == "zero-scale":
        args[args.index("--px-per-m") + 1] = "0"
    assert main(args) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not (tmp_path / "o" / "forces.csv").exists()


def test_bad_rundir_input_is_refused(tmp_path, capsys):
    assert main(["invert", str(tmp_path / "nowhere")]) == 2
    assert "RUNDIR" in capsys.readouterr().err
    assert main(["invert", str(tmp_path), "--noise", "2"]) == 2
    assert "--noise" in capsys.readouterr().err


# ----------------------------------------------------------------------------- a real run
@pytest.fixture(scope="module")
def lammps_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("inv-lmp") / "box"
    assert main(["run", "box", "--set", "domain.width=0.05", "--set", "domain.height=0.05",
                 "--set", "run.duration=0.4", "--set", "run.dump_every=2000", "--quiet",
                 "--out", str(out)]) == 0
    return out


@pytest.mark.lammps
def test_a_real_lammps_frame_is_recovered(lammps_run, tmp_path):
    out = tmp_path / "inv"
    assert main(["invert", str(lammps_run), "--radius-px", "16", "--fringes", "1", "--quiet",
                 "--out", str(out)]) == 0
    info = json.loads((out / "inversion.json").read_text())
    s = info["scores"]
    assert s["resolved"] >= 20
    # the friction bound is that of the law the run integrated
    from lammpsgran.rundir.reader import Run
    law = Run(lammps_run).law
    assert law.mu > 0 and info["settings"]["friction_bound"] == law.mu
    assert s["normal_median"] < 1e-3 and s["spurious_rejected_fraction"] >= 0.95


@pytest.mark.lammps
def test_ctrl_c_stops_a_long_inversion_cleanly(lammps_run, tmp_path):
    import threading
    exe = Path(sys.executable).with_name("lammpsgran")
    # SIGINT as a terminal gives it, whatever this suite inherited (a suite started in the
    # background, e.g. under nohup, has SIGINT ignored, and its children would inherit that)
    p = subprocess.Popen([str(exe), "invert", str(lammps_run), "--radius-px", "60", "--out",
                          str(tmp_path / "o")], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONUNBUFFERED": "1"},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    chunks = []
    reader = threading.Thread(target=lambda: chunks.extend(iter(lambda: p.stderr.read(1), "")))
    reader.start()
    deadline = time.monotonic() + 120
    # the progress bar counts a first fitted disk (it may skip counts: 2/24 first)
    while not re.search(r"\|\s*[1-9]\d*/\d+ \[", "".join(chunks)):
        assert p.poll() is None, "".join(chunks)
        assert time.monotonic() < deadline, "no disk fitted in 120 s"
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    p.wait(timeout=60)
    reader.join(timeout=10)
    err = "".join(chunks)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
