"""The frame-loop base (lammpsgran.analysis.base): MDAnalysis's contract (the run bound at
construction, ``run(start, stop, step, frames, verbose)`` with negative indices, ``results``
an MDAnalysis ``Results``, ``frames``/``n_frames``/``times``), time windows, block averages
and errors, the one-pass driver, clear errors."""

import numpy as np
import pytest

from MDAnalysis.analysis.results import Results

from lammpsgran.analysis import (AnalysisInputError, Analysis, AzimuthalProfile,
                                 ContactNetwork, CouetteProfiles, EnergySeries,
                                 NotComputedError, run_analyses, run_windows)
from lammpsgran.analysis.blocks import BlockAccumulator, block_error
from lammpsgran.analysis.profiles import second_half
from lammpsgran.rundir.reader import Run

from ._runs import COUETTE_START, couette_run


def _rundir(tmp_path, frames=20, dt=1e-3, every=10):
    """A hand-made run directory of ``frames`` frames: 3 free disks whose speed at frame k
    is k m/s, written with the package's own writers."""
    import json
    from lammpsgran.rundir import DumpWriter, ThermoWriter
    d = tmp_path / "hand"
    d.mkdir()
    (d / "scene.toml").write_text("[particles]\nthickness = 0.003\n")
    (d / "manifest.json").write_text(json.dumps({"dt": dt, "types": [{"type": 1,
                                                                       "role": "free"}]}))
    w, t = DumpWriter(d), ThermoWriter(d)
    x = np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.0]])
    for k in range(frames):
        v = np.tile([float(k), 0.0], (3, 1))
        w.frame(k * every, (-0.01, 0.03, -0.01, 0.01), np.arange(1, 4), np.ones(3), x, v,
                np.zeros(3), np.full(3, 0.004), np.full(3, 1e-4), np.zeros((3, 2)))
        w.contact_frame(k * every, (-0.01, 0.03, -0.01, 0.01), [], [], [], [], np.zeros((0, 2)),
                        np.zeros((0, 2)))
        t.row(k * every, k * every * dt, 1.5e-4 * k * k, 0.0, 0.0)
    w.close()
    t.close()
    return d


class Speed(Analysis):
    """Mean speed of the free disks [m/s] and the frames seen."""
    units = {"speed": "m/s", "seen": "1"}

    def _single_frame(self, snap):
        self._record("index", snap.index)
        return {"v": np.array([np.mean(np.hypot(*snap.frame.v[snap.free].T))]),
                "one": np.array([1.0])}

    def _derive(self, m):
        return {"speed": float(m["v"][0]), "seen": float(m["one"][0])}


def test_block_accumulator_merges_pairs_and_keeps_the_mean():
    acc = BlockAccumulator(4)
    data = np.arange(37, dtype=float)
    for v in data:
        acc.add({"x": np.array([v])})
    assert acc.mean["x"][0] == pytest.approx(data.mean())
    nb, b = len(acc.done), acc.size
    assert 4 <= nb <= 7 and b & (b - 1) == 0 and nb * b <= 37 < (nb + 1) * b + b
    means = [m["x"][0] for m in acc.block_means]
    assert means == pytest.approx([data[k * b:(k + 1) * b].mean() for k in range(nb)])
    assert block_error(means) == pytest.approx(np.std(means, ddof=1) / np.sqrt(nb))
    assert np.isnan(block_error(means[:1]))
    with pytest.raises(AnalysisInputError, match="blocks"):
        BlockAccumulator(1)


def test_run_owns_the_window_and_errors_come_from_blocks(tmp_path):
    d = _rundir(tmp_path)
    s = Speed(d, blocks=2).run()
    r = s.results
    assert r.seen == 1.0 and s.blocks.n_frames == 20
    assert r.speed == pytest.approx(np.mean(np.arange(20)))
    # 20 frames, blocks=2 -> blocks of 8 frames, 2 of them (frames 16-19 only in the mean)
    assert (s.blocks.n_blocks, s.blocks.block_frames) == (2, 8)
    assert r.speed_err == pytest.approx(np.std([3.5, 11.5], ddof=1) / np.sqrt(2))
    assert s.blocks.block_time == pytest.approx(8 * 10 * 1e-3)
    assert list(Speed(d).run(start=3, stop=11, step=4).results.series.index) == [3, 7]
    assert list(Speed(d).run(t_start=0.05, t_stop=0.08).frames) == [5, 6, 7, 8]
    assert s.units["speed"] == "m/s" and r["speed_err"] == r.speed_err


def test_results_frames_and_times_as_mdanalysis_sets_them(tmp_path):
    d = _rundir(tmp_path)
    s = Speed(d).run(start=4, step=5)
    assert isinstance(s.results, Results) and s.results is s.results      # no copy
    assert isinstance(s.results.series, Results)
    assert s.frames.dtype.kind == "i" and list(s.frames) == [4, 9, 14, 19]
    assert s.n_frames == 4 and s.blocks.n_frames == 4
    np.testing.assert_allclose(s.times, s.frames * 10 * 1e-3)             # step * dt [s]
    np.testing.assert_array_equal(s.results.series.index, s.frames)
    # the analysis has no attribute magic: a result is read from results only
    assert not hasattr(type(s), "__getattr__")
    with pytest.raises(AttributeError):
        s.speed
    # a second run starts afresh
    s.run(stop=2)
    assert list(s.frames) == [0, 1] and s.results.speed == pytest.approx(0.5)


@pytest.mark.parametrize("window", [dict(start=-5), dict(start=-8, stop=-2, step=3),
                                    dict(stop=-18), dict(start=-100, stop=3),
                                    dict(start=2, stop=100, step=7)])
def test_negative_and_out_of_range_indices_slice_as_python_and_mdanalysis_do(tmp_path,
                                                                              window):
    d = _rundir(tmp_path)
    want = list(range(20))[slice(window.get("start"), window.get("stop"), window.get("step"))]
    assert list(Speed(d).run(**window).frames) == want


def test_frames_takes_indices_or_a_mask_but_not_with_a_slice(tmp_path):
    d = _rundir(tmp_path)
    assert list(Speed(d).run(frames=[-1, 3, 0, 3]).frames) == [0, 3, 19]
    mask = np.zeros(20, bool)
    mask[[2, 5]] = True
    assert list(Speed(d).run(frames=mask).frames) == [2, 5]
    # frames and a time window narrow each other
    assert list(Speed(d).run(frames=[1, 6, 9], t_start=0.05).frames) == [6, 9]
    with pytest.raises(AnalysisInputError, match="not both"):
        Speed(d).run(start=1, frames=[2])
    with pytest.raises(AnalysisInputError, match=r"frames = 20: a frame index in \[-20, 19\]"):
        Speed(d).run(frames=[20])
    with pytest.raises(AnalysisInputError, match="mask of the 20 frames"):
        Speed(d).run(frames=mask[:5])


def test_the_run_is_bound_at_construction_as_a_path_or_a_run(tmp_path):
    d = _rundir(tmp_path)
    by_path, by_run = Speed(d).run(start=2), Speed(Run(d)).run(start=2)
    assert by_path.results.speed == by_run.results.speed
    assert list(by_path.frames) == list(by_run.frames)
    assert Speed(str(d)).run(frames=[0]).results.speed == 0.0
    # the earlier form, run(run, ...), says where the run goes now
    with pytest.raises(TypeError, match="bound when the analysis is made"):
        Speed(d).run(d)
    with pytest.raises(TypeError, match="a Run .* or a run-directory path"):
        Speed(0.5)
    with pytest.raises(FileNotFoundError, match="not a run directory"):
        Speed(tmp_path / "nowhere")


def test_reading_before_running_says_what_to_call_and_bad_windows_name_the_parameter(tmp_path):
    d = _rundir(tmp_path)
    s = Speed(d)
    with pytest.raises(NotComputedError, match=r"Speed.results: call \.run\(\) first"):
        s.results
    with pytest.raises(AnalysisInputError, match="step = 0"):
        s.run(step=0)
    with pytest.raises(AnalysisInputError, match="no negative step"):
        s.run(step=-1)
    with pytest.raises(AnalysisInputError, match="start = 1.5"):
        s.run(start=1.5)
    with pytest.raises(AnalysisInputError, match="t_start"):
        s.run(t_start=-1.0)
    with pytest.raises(AnalysisInputError, match="at least one of the 20 frames"):
        s.run(t_start=5.0)
    with pytest.raises(AnalysisInputError, match="at least one of the 20 frames"):
        s.run(start=-3, stop=-3)


def test_one_pass_gives_what_separate_runs_give_and_takes_one_run(tmp_path):
    d = _rundir(tmp_path)
    a, b = Speed(d), Speed(Run(d), blocks=4)
    run_analyses([a, b], start=10)
    assert a.results.speed == b.results.speed == pytest.approx(np.mean(np.arange(10, 20)))
    alone = Speed(d, blocks=4).run(start=10)
    assert b.results.speed_err == alone.results.speed_err
    # windows of their own in one pass: each as its own run would finish it
    early, late = Speed(d), Speed(d)
    run_windows([([early], {"stop": 5}), ([late], {"t_start": 0.15})])
    assert list(early.frames) == [0, 1, 2, 3, 4] and list(late.frames) == [15, 16, 17, 18, 19]
    assert late.results.speed == Speed(d).run(start=15).results.speed
    (tmp_path / "other").mkdir()
    other = _rundir(tmp_path / "other")
    with pytest.raises(AnalysisInputError, match="one run directory"):
        run_analyses([Speed(d), Speed(other)])


@pytest.mark.lammps
def test_energy_series_is_thermo_csv_and_the_dumped_frames_kinetic_energy():
    import lammpsgran
    run = couette_run()
    e = EnergySeries(run).run().results
    assert e.time.size == e.total.size > 10
    # the series is thermo.csv's, and its energies are the free disks' of the dumped frames
    # (a disc's moment of inertia m r^2 / 2)
    r = lammpsgran.open_run(run)
    th = r.thermo
    np.testing.assert_array_equal(e.time, th["time"])
    np.testing.assert_allclose(e.time, th["step"] * r.dt, rtol=1e-12)
    np.testing.assert_array_equal(e.kinetic, th["ke_trans"] + th["ke_rot"])
    np.testing.assert_array_equal(e.total, e.kinetic + th["pe"])
    roles, row = r.roles(), {int(s): k for k, s in enumerate(th["step"])}
    checked = 0
    for fr in r.frames(frames={1, 5, 10}):
        free = np.array([roles[int(t)] == "free" for t in fr.type])
        m, v, w, rad = fr.mass[free], fr.v[free], fr.omega[free], fr.radius[free]
        k = row[fr.step]
        assert th["ke_trans"][k] == pytest.approx(0.5 * np.sum(m * (v * v).sum(1)), rel=1e-9)
        assert th["ke_rot"][k] == pytest.approx(0.25 * np.sum(m * rad ** 2 * w ** 2), rel=1e-9)
        assert th["ke_trans"][k] > 0 and th["ke_rot"][k] > 0
        checked += 1
    assert checked == 3


def test_a_dump_cut_short_ends_the_pass_at_its_last_complete_frame(tmp_path):
    d = _rundir(tmp_path)
    traj = d / "traj.dump"
    text = traj.read_bytes()
    cut = text.rindex(b"ITEM: TIMESTEP")
    traj.write_bytes(text[:cut + len(b"ITEM: TIMESTEP\n19")] + b"0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX")
    s = Speed(d).run(start=-3)
    assert list(s.frames) == [16, 17, 18]
    assert s.results.speed == pytest.approx(17.0)


def test_energy_series_reads_thermo_csv(tmp_path):
    d = _rundir(tmp_path)
    series = EnergySeries(d).run()
    e = series.results
    k = np.arange(20)
    np.testing.assert_allclose(e.time, k * 10 * 1e-3)
    np.testing.assert_allclose(e.kinetic, 1.5e-4 * k * k)
    np.testing.assert_allclose(EnergySeries(Run(d)).run().results.total, e.total)
    assert series.relative_drift() == pytest.approx(1.0)     # all of it kinetic, from 0
    late = EnergySeries(d).run(t_start=0.1).results          # the same window as the frames'
    np.testing.assert_allclose(late.time, k[10:] * 10 * 1e-3)
    with pytest.raises(AnalysisInputError, match="t_stop"):
        EnergySeries(d).run(t_start=0.1, t_stop=0.05)
    with pytest.raises(NotComputedError, match=r"\.run\(\)"):
        EnergySeries(d).results


@pytest.mark.lammps
def test_azimuthal_profile_sees_the_wheel_drag_decay_outward():
    run = couette_run()
    p = AzimuthalProfile(run, bins=6).run(**second_half(run))
    r = p.results
    assert r.distance.shape == r.distance_d.shape == r.v_theta.shape == (6,)
    assert np.all(np.isfinite(r.v_theta_err))
    # the wheel drags the first layer counter-clockwise, and the drag decays outward
    assert r.normalised[0] > 0.1 and r.normalised[0] > 3 * abs(r.normalised[-1])
    assert p.times[0] >= 0.5 * p.times[-1] - 1e-9
    q = AzimuthalProfile(run, bins=6).run(t_start=COUETTE_START)
    assert q.n_frames > p.n_frames


@pytest.mark.lammps
def test_one_pass_over_a_couette_run_matches_separate_runs_exactly():
    """The one-pass driver (shared frames, contact frames and contact geometry) gives the
    same numbers as each analysis run alone over the same frames."""
    run = couette_run()
    window = {"t_start": COUETTE_START, "step": 7}
    c, n, p = CouetteProfiles(run), ContactNetwork(run), AzimuthalProfile(run, bins=6)
    run_analyses([c, n, p], **window)
    for together, alone in ((c, CouetteProfiles(run).run(**window)),
                            (n, ContactNetwork(run).run(**window)),
                            (p, AzimuthalProfile(run, bins=6).run(**window))):
        assert list(together.frames) == list(alone.frames)
        assert set(together.results) == set(alone.results)
        for k, v in alone.results.items():
            if k != "series":
                np.testing.assert_array_equal(np.asarray(together.results[k]), np.asarray(v),
                                              err_msg=k)
    assert np.isfinite(c.results.decay_length_d) and c.n_frames > 20
