"""Scale (issue 13): O(N) packing with a memory check and a cache, O(1) setup commands through
atoms.data, dumps with chosen columns, digits and gzip, and readers that take them.

No timing assertions (the machine is shared): the packing's cost is checked through its
work counters and its memory through tracemalloc; speed is measured by bench/bench_scale.py.
"""

from __future__ import annotations

import math
import re
import tracemalloc

import numpy as np
import pytest

import lammpsgran
from lammpsgran.rundir import format as rd
from lammpsgran.scene.model import SceneError, load_scene
from lammpsgran.setup import cache as packing_cache
from lammpsgran.setup.packing import cache_fields
from lammpsgran.setup import packing as P


REDUCED = 'run.dump.columns=["id","type","x","y","z","vx","vy","omegaz"]'


def _pack(scene, **kw):
    work = {}
    x, r = P.generate_packing(scene, work=work, cache=False, progress=False, **kw)
    return x, r, work


def _largest_overlap(x, r, scene) -> float:
    """Over all pairs (scipy's tree, independent of the packing's own cell list), in
    smallest diameters; disks must also lie inside the domain."""
    from scipy.spatial import cKDTree
    i, j = cKDTree(x).query_pairs(2 * r.max(), output_type="ndarray").T
    ov = r[i] + r[j] - np.hypot(*(x[i] - x[j]).T)
    dom = scene.domain
    if dom.shape == "annulus":
        rho = np.hypot(*x.T)
        assert np.all(rho >= dom.inner_radius + r - 1e-12) and np.all(rho <= dom.outer_radius - r + 1e-12)
    return float(ov.max(initial=0.0)) / (2 * r.min())


def test_packing_work_per_disk_does_not_grow_with_n():
    """O(N): FIRE steps do not depend on N, and each step and each list rebuild touch a
    bounded number of pairs per disk (2k against 20k disks, the same packing fraction)."""
    small = load_scene("couette", ["domain.outer_radius=0.25"])
    big = load_scene("couette", ["domain.outer_radius=0.62"])
    (xs, rs, ws), (xb, rb, wb) = _pack(small), _pack(big)
    ns, nb = len(xs), len(xb)
    assert 1500 < ns < 3000 and 15000 < nb < 25000
    assert wb["steps"] < 2.0 * ws["steps"]
    per_step = lambda w, n: w["pair_terms"] / (w["steps"] * n)          # noqa: E731
    per_build = lambda w, n: w["candidates"] / (w["rebuilds"] * n)      # noqa: E731
    assert per_step(wb, nb) < 1.3 * per_step(ws, ns) and per_step(wb, nb) < 5
    assert per_build(wb, nb) < 1.3 * per_build(ws, ns) and per_build(wb, nb) < 12
    for x, r, s in ((xs, rs, small), (xb, rb, big)):
        phi = float(np.sum(math.pi * r**2) / s.domain.area)
        assert phi == pytest.approx(0.8, abs=0.002)
        assert _largest_overlap(x, r, s) < P.MAX_OVERLAP


def test_packing_memory_is_linear_and_within_its_estimate():
    s = load_scene("box", ["domain.width=0.5", "domain.height=0.5",
                           "particles.packing_fraction=0.8"])
    tracemalloc.start()
    try:
        x, r, _ = _pack(s)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(x) > 3500
    assert peak < P.memory_estimate(len(x)) and peak / len(x) < P.BYTES_PER_DISK


def test_same_seed_same_packing_and_another_seed_another():
    a = _pack(load_scene("box"))[0]
    b = _pack(load_scene("box"))[0]
    c = _pack(load_scene("box", ["particles.seed=8"]))[0]
    assert np.array_equal(a, b) and a.shape == c.shape and not np.allclose(a, c)


def test_a_packing_too_big_for_memory_is_refused_before_it_starts(monkeypatch):
    """The memory estimate is checked against MemAvailable before anything is allocated.
    The schema already refuses more than 5e6 disks, which fit in this machine's memory, so
    the machine here is made small (MemAvailable of 1 GB) to see the check fire."""
    monkeypatch.setattr(P, "available_memory", lambda: 1.0e9)
    s = load_scene("box", ["domain.width=10", "domain.height=10",
                           "particles.packing_fraction=0.5"])
    n = P.packing_size(s)
    assert P.memory_estimate(n) > 1.0e9           # ~1.2e6 disks: a few GB
    with pytest.raises(SceneError) as exc:
        P.generate_packing(s, cache=False)
    assert exc.value.key == "particles.packing_fraction"
    assert "GB" in str(exc.value) and "MemAvailable" in str(exc.value)
    s = load_scene("lj-gas", ["particles.count=2000000", "domain.width=100",
                              "domain.height=100"])
    with pytest.raises(SceneError) as exc:
        P.generate_packing(s, cache=False)
    assert exc.value.key == "particles.count"
    # and more disks than any packing may hold are refused when the scene loads
    with pytest.raises(SceneError, match="at most 5000000"):
        load_scene("box", ["domain.width=1000", "domain.height=1000",
                           "particles.packing_fraction=0.5"])


def test_cache_hit_miss_corruption_and_off(tmp_path, monkeypatch):
    monkeypatch.setenv("LAMMPSGRAN_CACHE", str(tmp_path))
    s = load_scene("couette")
    w1, w2 = {}, {}
    x1, r1 = P.generate_packing(s, work=w1)
    path = packing_cache.path_for(cache_fields(s))
    assert w1["cached"] is False and path.exists() and path.parent == tmp_path
    x2, r2 = P.generate_packing(s, work=w2)
    assert w2["cached"] is True and np.array_equal(x1, x2) and np.array_equal(r1, r2)
    # what the packing does not depend on shares the entry; what it does, does not
    assert packing_cache.key(cache_fields(load_scene("couette", ["contact.mu=0.1",
                                                                 "particles.density=900"]))) \
        == packing_cache.key(cache_fields(s))
    assert packing_cache.key(cache_fields(load_scene("couette", ["particles.seed=4"]))) \
        != packing_cache.key(cache_fields(s))
    # a torn file and a tampered one (a disk moved onto another) are ignored and rebuilt
    path.write_bytes(path.read_bytes()[:100])
    w3 = {}
    x3, _ = P.generate_packing(s, work=w3)
    assert w3["cached"] is False and np.array_equal(x3, x1)
    bad = x1.copy()
    bad[0] = bad[1]
    np.savez(path, key=np.array(packing_cache.key(cache_fields(s))), x=bad, radii=r1)
    assert packing_cache.load(cache_fields(s), lambda x, r: P._cached_packing_is_valid(s, x, r)) is None
    w4 = {}
    P.generate_packing(s, work=w4)
    assert w4["cached"] is False and packing_cache.load(cache_fields(s), lambda x, r: P._cached_packing_is_valid(s, x, r)) is not None
    assert not list(tmp_path.glob(".tmp-*"))          # atomic writes leave no temporaries
    monkeypatch.setenv("LAMMPSGRAN_CACHE", "off")
    assert packing_cache.path_for(cache_fields(s)) is None
    w5 = {}
    P.generate_packing(load_scene("couette", ["particles.seed=11"]), work=w5)
    assert w5["cached"] is False and len(list(tmp_path.glob("*.npz"))) == 1


@pytest.mark.lammps
def test_read_data_deck_runs_like_the_inline_deck_in_process_and_under_plain_lmp(tmp_path):
    """The same trajectory, bit for bit, from one read_data as from one create_atoms per
    disk; and `lmp -in in.lammps` in the run directory gives it again."""
    from lammpsgran.engines.lammps.deck import render, write_atoms_data
    from lammpsgran.engines.lammps.runner import run_inprocess, run_subprocess
    from lammpsgran.plan import make_plan
    plan = make_plan(load_scene("couette", ["run.steps=200", "run.dump_every=100"]))
    inline, data, plain = (tmp_path / k for k in ("inline", "data", "plain"))
    for d in (inline, data, plain):
        d.mkdir()
    run_inprocess(render(plan, inline_atoms=True), inline, plan.steps)
    for d in (data, plain):
        write_atoms_data(plan, d / "atoms.data")
        (d / "in.lammps").write_text(render(plan))
    t = run_inprocess(render(plan), data, plan.steps)
    run_subprocess(plain / "in.lammps", plain, plan.steps, nprocs=0)
    ref = (inline / rd.TRAJ).read_text()
    assert ref == (data / rd.TRAJ).read_text() == (plain / rd.TRAJ).read_text()
    assert (inline / rd.CONTACTS).read_text() == (data / rd.CONTACTS).read_text()
    # log.lammps no longer echoes a command per atom, and LAMMPS's own times are kept
    log = (data / "log.lammps").read_text()
    assert not re.search(r"^create_atoms", log, re.M) and log.count("\n") < plan.system.n / 2
    assert t["loop_time"] > 0 and t["setup_time"] > 0 and t["loop_steps"] == plan.steps


@pytest.mark.parametrize("engine", [pytest.param("lammps", marks=pytest.mark.lammps), "numpy"])
def test_gzip_and_reduced_dumps_read_back_equal_to_full_text_dumps(tmp_path, engine):
    over = ["run.steps=60", "run.dump_every=30"]
    full = lammpsgran.run("box", tmp_path / "full", engine=engine, overrides=over,
                          progress=False)
    small = lammpsgran.run("box", tmp_path / "small", engine=engine, progress=False,
                           overrides=over + ["run.dump.compress=gzip", REDUCED])
    assert full.status == small.status == "ok"
    assert (tmp_path / "small" / "traj.dump.gz").exists()
    assert not (tmp_path / "small" / "traj.dump").exists()
    a, b = list(rd.iter_frames(tmp_path / "full")), list(rd.iter_frames(tmp_path / "small"))
    assert len(a) == len(b) == 3
    for fa, fb in zip(a, b):
        assert np.array_equal(fa.x, fb.x) and np.array_equal(fa.v, fb.v)
        assert np.array_equal(fa.omega, fb.omega)
        assert np.array_equal(fa.radius, fb.radius) and np.array_equal(fa.mass, fb.mass)
        assert fb.f is None                       # left out: None, never zeros
    for ca, cb in zip(rd.iter_contacts(tmp_path / "full"), rd.iter_contacts(tmp_path / "small")):
        assert np.array_equal(ca.fn_vec, cb.fn_vec) and np.array_equal(ca.ft_vec, cb.ft_vec)
    fb, sb = full.dump, small.dump
    assert fb["traj_bytes_per_atom_frame"] > 250             # 13 columns at %.16e
    assert sb["traj_bytes_per_atom_frame"] < 0.3 * fb["traj_bytes_per_atom_frame"]
    assert sb["compress"] == "gzip" and sb["columns"][-1] == "omegaz"


@pytest.mark.lammps
def test_fewer_digits_and_mdanalysis_reads_the_gzipped_dump(tmp_path):
    lammpsgran.run("box", tmp_path / "gz", progress=False,
                   overrides=["run.steps=60", "run.dump_every=30", "run.dump.compress=gzip",
                              "run.dump.precision=8"])
    run = lammpsgran.open_run(tmp_path / "gz")
    frames = list(run.frames())
    u = run.universe()
    assert u.trajectory.n_frames == len(frames) == 3
    u.trajectory[2]
    np.testing.assert_allclose(u.atoms.positions[:, :2], frames[2].x, atol=1e-6)
    np.testing.assert_allclose(u.atoms.radii, frames[0].radius)
    import gzip
    with gzip.open(tmp_path / "gz" / "traj.dump.gz", "rt") as fh:
        row = [next(fh) for _ in range(10)][-1].split()
    assert len(row[2].split("e")[0]) == len("1.2345678")    # 8 significant digits


@pytest.mark.lammps
def test_frames_can_be_skipped_unparsed_and_a_cut_gzip_keeps_complete_frames(tmp_path):
    import gzip
    lammpsgran.run("box", tmp_path / "r", progress=False,
                   overrides=["run.steps=90", "run.dump_every=30", "run.dump.compress=gzip"])
    every = [f.step for f in rd.iter_frames(tmp_path / "r")]
    assert every == [0, 30, 60, 90] and rd.count_frames(tmp_path / "r") == 4
    assert [f.step for f in rd.iter_frames(tmp_path / "r", frames={1, 3})] == [30, 90]
    assert [c.step for c in rd.iter_contacts(tmp_path / "r", frames={2})] == [60]
    path = tmp_path / "r" / "traj.dump.gz"
    text = gzip.decompress(path.read_bytes())
    path.write_bytes(gzip.compress(text)[: len(gzip.compress(text)) * 3 // 4])
    got = [f.step for f in rd.iter_frames(tmp_path / "r")]
    assert got == every[: len(got)] and 1 <= len(got) < 4


@pytest.mark.lammps
def test_report_of_a_gzipped_reduced_run(tmp_path):
    from lammpsgran.report.run_report import write_report
    lammpsgran.run("couette", tmp_path / "c", progress=False,
                   overrides=["run.steps=60", "run.dump_every=20", "run.dump.compress=gzip",
                              REDUCED])
    out = write_report([tmp_path / "c"])
    html = out.read_text()
    snap = re.search(r"c-[0-9a-f]{8}-snapshots.png", html)   # names: RUN-HASH-KIND.png
    assert snap and re.search(r"c-[0-9a-f]{8}-profile.png", html)
    assert (tmp_path / "c" / "figures" / snap.group(0)).stat().st_size > 10_000
