"""The Couette study (:mod:`lammpsgran.studies.couette`).

End to end (``lammps``): a --quick study (11 runs of ~270 disks: 2 packing fractions x 2
replicas at 2 rad/s, one at 20 rad/s and one slow wheel at 0.5 rad/s, one friction more, one
run of the experiment's cell) on a real LocalCluster of 2 worker processes through the sweep
machinery; its results (``study.json``) computed apart from the page, the page and its CSVs
written from them.

The rest is pure NumPy on synthetic numbers: the declared options and their errors, the
design (the walls' grip fixed in every group), the transition criterion with its bracket and
interval from the replicas, the hinge's chi^2, the rate exponent's t-interval, the regimes,
the flagged slipping runs, the drift test of the steadiness, what is not done and the wall
time of a resumed study."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from lammpsgran.analysis.regime import (classify, layer_inertial_number, rate_exponent,
                                        t_quantile)
from lammpsgran.analysis.stationarity import window_drift
from lammpsgran.analysis.transition import (crossing, fluidity_length, level_crossing,
                                            locate_transition)
from lammpsgran.report import couette_study_report as rep
from lammpsgran.studies.couette import design, results, runs
from lammpsgran.studies.couette.design import StudyOptionError, define

FIGURES = {"transition", "friction", "rate-exponents", "regimes", "velocity-profiles",
           "experiment-cell", "decay-length", "force-distribution", "gsquared-pressure",
           "mu-fluidity", "steady-state"}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    pytest.importorskip("distributed")
    out = tmp_path_factory.mktemp("study")
    res = runs.run_study(out, define(quick=True), workers=2, write_page=rep.write_report)
    return out, res


@pytest.mark.lammps
def test_quick_study_results_page_and_tables(quick):
    out, res = quick
    saved = json.loads((out / "study.json").read_text())
    assert len(saved["runs"]) == 11 == saved["expected"] and saved["missing"] == []
    assert sorted({p["role"] for p in saved["runs"]}) == ["experiment", "friction", "rate"]
    # the walls' grip is the same in every run, whatever the grains' friction
    assert {p["wall_mu"] for p in saved["runs"]} == {1.0}
    assert {p["mu"] for p in saved["runs"]} == {0.28, 1.0}
    for p in saved["runs"]:
        assert math.isfinite(p["wheel_slip"]) and "inertial_number" in p
        assert set(p["steadiness"]) >= {"kinetic_energy", "pressure", "coordination"}
    # the numbers come without the page: recomputed from the stored analyses, the same
    again = results.recompute(out)
    assert [r["group"] for r in again["phi_c_vs_mu"]] == \
        [r["group"] for r in saved["phi_c_vs_mu"]]
    assert [r["phi_c"] for r in again["phi_c_vs_mu"]] == pytest.approx(
        [r["phi_c"] for r in saved["phi_c_vs_mu"]], nan_ok=True)
    assert [e["n"] for e in again["rate_exponents"]] == pytest.approx(
        [e["n"] for e in saved["rate_exponents"]], nan_ok=True)
    # the page: every figure drawn has its data; the design's fixed wall friction is said
    import re
    page = (out / "report.html").read_text()
    drawn = set(re.findall(r'src="figures/([a-z-]+)\.png"', page))
    assert "steady-state" in drawn and drawn <= FIGURES
    for name in drawn:
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000, name
        rows = list(csv.reader((out / "figures" / f"{name}.csv").open()))
        assert rows and rows[0], name
    assert "mu = 1 in every group" in page and "Not done" in page and "regime" in page
    # table.csv: one row per run, written from the results (wall mu, slip, I, steadiness)
    table = list(csv.DictReader((out / "figures" / "table.csv").open()))
    assert len(table) == 11
    assert {"wall_mu", "wheel_slip", "inertial_number", "used", "left_out_because",
            "pressure_window_drifts", "coordination_t_steady", "point_n", "point_regime"} \
        <= set(table[0])
    by_run = {(p["group"], p["name"], str(p["seed"])): p for p in saved["runs"]}
    assert len(by_run) == 11
    for row in table:
        p = by_run[(row["group"], row["run"], row["seed"])]
        assert float(row["mean_pressure"]) == pytest.approx(p["mean_pressure"], rel=1e-6)
        assert float(row["wall_mu"]) == 1.0
    phic = list(csv.reader((out / "figures" / "phi-c-vs-mu.csv").open()))
    assert phic[0][:6] == ["mu", "wall_mu", "omega_rad_s", "phi_c", "phi_c_lo", "phi_c_hi"]
    ex = list(csv.DictReader((out / "figures" / "rate-exponents.csv").open()))
    # neighbouring speeds among those with used replicas at the fraction (0.2 s runs are
    # often not steady, so 2 rad/s may drop out and 0.5 pair with 20)
    for r in ex:
        lo, hi = float(r["omega_slow"]), float(r["omega_fast"])
        assert lo < hi and {lo, hi} <= {0.5, 2.0, 20.0}
    sessions = json.loads((out / "sessions.json").read_text())
    assert sessions[-1]["finished_after"] == 11 and sessions[-1]["runs_s"] > 0


@pytest.mark.lammps
def test_a_moved_study_reads_its_runs_where_they_are(quick, tmp_path):
    """A cached analysis names the run where it is now: a study copied elsewhere (or resumed
    from another working directory) renders G^2 from its own runs, not from a stale path."""
    import shutil
    from lammpsgran.studies.couette import analysis
    out, res = quick
    src = Path(res["runs"][0]["rundir"])
    cache = out / "analysis" / src.parent.parent.name / src.parent.name / f"{src.name}.json"
    assert cache.is_file()
    moved = tmp_path / "elsewhere" / src.name
    shutil.copytree(src, moved)           # copy2 keeps the manifest's mtime: the cache holds
    written = cache.stat().st_mtime_ns
    point = analysis.analyze_cached(moved, cache)
    assert cache.stat().st_mtime_ns == written     # read from the cache, not analysed again
    assert point["rundir"] == str(moved)


@pytest.mark.lammps
def test_quick_study_physics(quick):
    """The denser cell carries the stress; the layer's own rate and inertial number are
    finite where it does; the experiment's cell is the bigger one."""
    _, res = quick
    rate = [p for p in res["runs"] if p["role"] == "rate" and p["omega"] == 2.0]
    for seed in (3, 4):
        pts = {p["phi_nominal"]: p for p in rate if p["seed"] == seed}
        loose, dense = pts[0.76], pts[0.80]
        assert dense["mean_pressure"] > 10 * max(loose["mean_pressure"], 1e-9)
        assert dense["coordination"] > 2.0 and dense["n_free"] > 200
        assert dense["mean_packing_fraction"] == pytest.approx(0.80, abs=0.005)
        assert 0 < dense["inertial_number"] < 10 and dense["gamma_dot_layer"] > 0
        assert 0 <= dense["wheel_slip"] < 1
    exp = next(p for p in res["runs"] if p["role"] == "experiment")
    assert exp["n_free"] > 2 * max(p["n_free"] for p in rate)
    assert exp["inner_radius"] == pytest.approx(0.103)


@pytest.mark.lammps
def test_finished_only_reports_without_running(tmp_path):
    """--finished-only runs nothing: on an empty directory every run is 'new'; after one run
    of two finished (a study stopped at a deadline) the results have that run and list the
    other."""
    pytest.importorskip("distributed")
    one = dict(quick=True, omegas="2", experiment="none", mus="none", seeds=1,
               duration=0.05, slow_omegas="none")
    res = runs.run_study(tmp_path, define(fractions="0.8", **one), workers=1,
                         write_page=rep.write_report, finished_only=True)
    assert res["runs"] == [] and len(res["missing"]) == 1
    assert res["missing"][0]["state"] == "new"
    assert "Not done" in (tmp_path / "report.html").read_text()
    assert not any(tmp_path.rglob("traj.dump"))
    runs.run_study(tmp_path, define(fractions="0.8", **one), workers=1)    # one real run
    res = runs.run_study(tmp_path, define(fractions="0.8,0.76", **one), workers=1,
                         write_page=rep.write_report, finished_only=True)
    assert [p["phi_nominal"] for p in res["runs"]] == [0.8]
    assert [(m["phi"], m["state"]) for m in res["missing"]] == [(0.76, "new")]
    assert "1 of 2 runs the study asks for are not in" in (tmp_path / "report.html").read_text()
    sessions = json.loads((tmp_path / runs.SESSIONS).read_text())
    assert [s["finished_only"] for s in sessions] == [True, False, True]
    assert sessions[-1]["finished_before"] == 1
    # a run the design no longer asks for is not counted as one of its finished runs
    runs.run_study(tmp_path, define(fractions="0.76", **one), workers=1, finished_only=True)
    last = json.loads((tmp_path / runs.SESSIONS).read_text())[-1]
    assert last["finished_before"] == 0 == last["finished_after"]


@pytest.mark.lammps
def test_a_run_not_steady_is_continued_and_kept(tmp_path):
    """A run not steady at its length is continued from its checkpoint by that length, judged
    again, and a re-run of the study keeps it (nothing runs again).  Two 0.05 s runs at
    2 rad/s: too short for the steadiness criterion."""
    pytest.importorskip("distributed")
    from lammpsgran.rundir import lifecycle
    spec = define(fractions="0.8", quick=True, omegas="2", experiment="none", mus="none",
                  seeds=2, duration=0.05, extend=1, slow_omegas="none")
    res = runs.run_study(tmp_path, spec, workers=2)
    longer = [p for p in res["runs"] if p["duration"] > 0.06]
    assert longer, "no run was continued: both 0.05 s runs were steady"
    for p in longer:
        assert p["duration"] == pytest.approx(0.10, rel=1e-3)
        m = lifecycle.read_manifest(p["rundir"])
        assert [s.status for s in m.segments] == ["ok", "ok"]
    assert res["steadiness"]["continued"] == len(longer)
    stamps = {p["rundir"]: (Path(p["rundir"]) / "manifest.json").stat().st_mtime_ns
              for p in res["runs"]}
    again = runs.run_study(tmp_path, spec, workers=1)
    assert {p["rundir"]: (Path(p["rundir"]) / "manifest.json").stat().st_mtime_ns
            for p in again["runs"]} == stamps
    assert again["wall_time"]["sessions"] == 2


# ------------------------------------------------------------------ options and the design
def test_options_are_declared_and_name_the_flag():
    """Every option's errors name its flag, the value and what is allowed, before anything
    runs; text from the command line and Python values pass the same converter."""
    assert define(fractions="0.74:0.82:5").fractions == pytest.approx(
        np.linspace(0.74, 0.82, 5))
    assert define(fractions=[0.76, 0.8]).fractions == [0.76, 0.8]
    assert define(mus="0.1=0.8:0.82:3;0.5=0.79").mus == {0.1: [0.8, 0.81, 0.82], 0.5: [0.79]}
    assert define(mus="none").mus == {} and define(slow_omegas="none").slow_omegas == []
    for given, flag, allowed in (
            (dict(fractions="0.74:0.82"), "--fractions", "START:STOP:COUNT"),
            (dict(fractions="0.95"), "--fractions[0]", "[0.05, 0.88]"),
            (dict(omegas="1,0"), "--omegas[1]", ""),
            (dict(duration=-1.0), "--duration", ""),
            (dict(seeds=0), "--seeds", ""),
            (dict(seeds="x"), "--seeds", ""),
            (dict(wall_mu="11"), "--wall-mu", "must be in [0, 10"),
            (dict(experiment="0.99"), "--experiment-fractions", "[0.05, 0.88] or \"none\""),
            (dict(rate_fractions="0.99"), "--rate-fractions", ""),
            (dict(mus="x"), "--mus", "MU=FRACTIONS"),
            (dict(set=["walls.contact.mu=0.1"]), "--set[0]", "--wall-mu")):
        with pytest.raises(StudyOptionError) as err:
            define(**given)
        assert err.value.key.startswith(flag), (given, err.value.key)
        assert allowed in str(err.value), (given, str(err.value))
    with pytest.raises(StudyOptionError, match="an option of the study"):
        define(fraction="0.8")
    # the command line's flags are the declaration's
    assert {o.option for o in design.OPTIONS if o.cli} >= {
        "--fractions", "--wall-mu", "--slow-omegas", "--experiment-fractions", "--mus"}


def test_the_walls_grip_is_fixed_across_the_friction_scan():
    """Every group's walls meet the grains with --wall-mu (default 1.0: rough wheels), while
    the grains' friction varies; the experiment's wheel turns at the scaled rim speed."""
    spec = define()
    groups = spec.groups()
    assert spec.wall_mu == 1.0
    for g in groups:
        assert "walls.contact.mu=1.0" in g.overrides
        assert f"contact.mu={g.mu!r}" in g.overrides
        assert abs(g.omega) * g.duration == pytest.approx(6 * math.pi)     # 3 turns each
    assert sorted({g.mu for g in groups}) == [0.1, 0.28, 0.5, 0.8, 1.0]
    assert max(max(g.fractions) for g in groups) > 0.825     # beyond the packing's jamming
    exp = next(g for g in groups if g.role == "experiment")
    assert exp.scene == "couette-howell" and exp.omega * 0.103 == pytest.approx(3.0 * 0.05)
    assert {g.wall_mu for g in define(wall_mu=0.5).groups()} == {0.5}


def test_slow_wheels_are_submitted_last_and_replica_by_replica():
    spec = define(fractions="0.8", omegas="1,3", rate_fractions="0.8", mus="1=0.8",
                  experiment="0.8", seeds=2, experiment_seeds=1, duration=0.1,
                  slow_omegas="0.1,0.3", slow_fractions="0.8")
    plan = [(g.role, g.omega, s) for g, s in design.replica_plan(spec.groups())]
    assert plan[0] == ("rate", 3.0, 3)                   # the seed friction at scan_omega
    assert [w for _, w, _ in plan[-4:]] == [0.3, 0.3, 0.1, 0.1]     # the slowest last
    fast = plan[:-4]
    assert [s for *_, s in fast] == sorted(s for *_, s in fast)    # first replicas first
    assert len(design.expected_points(spec.groups())) == len(plan)


def test_each_slow_wheel_can_have_its_own_fractions():
    """--slow-fractions: one list for every slow wheel, or OMEGA=FRACTIONS items (the slowest,
    dearest wheel at the densest fraction only); a table must name exactly --slow-omegas."""
    few = dict(fractions="0.8", omegas="1,3", rate_fractions="0.8", mus="none",
               experiment="none", seeds=1, slow_omegas="0.3,0.1")
    slow = {g.omega: g.fractions for g in define(**few, slow_fractions="0.825,0.8275").groups()
            if g.slow}
    assert slow == {0.3: (0.825, 0.8275), 0.1: (0.825, 0.8275)}
    spec = define(**few, slow_fractions="0.3=0.825,0.8275;0.1=0.8275")
    assert {g.omega: g.fractions for g in spec.groups() if g.slow} == {
        0.3: (0.825, 0.8275), 0.1: (0.8275,)}
    assert define(**few, slow_fractions={0.3: [0.82], 0.1: [0.83]}).slow_fractions_at(0.1) \
        == [0.83]
    with pytest.raises(StudyOptionError) as exc:
        define(**few, slow_fractions="0.3=0.825;0.2=0.8")
    assert exc.value.key == "--slow-fractions" and "0.2" in str(exc.value)
    with pytest.raises(StudyOptionError) as exc:
        define(**few, slow_fractions="0.3=0.825")
    assert "no fractions for a wheel of --slow-omegas, 0.1" in str(exc.value)
    with pytest.raises(StudyOptionError) as exc:
        define(**few, slow_fractions="0.3=0.95")
    assert exc.value.key.startswith("--slow-fractions")


def test_a_group_can_take_its_own_replica_count():
    """--group-seeds friction_mu0.1_omega3=5;rate_mu0.28_omega0.3=2: those sweeps run 5 and 2
    packings (seeds base, base+1, ...), every other group --seeds; a name that is not a group
    of the design is refused, naming the flag and the groups."""
    few = dict(fractions="0.8", omegas="3", mus="0.1=0.8,0.82;1=0.8", experiment="none",
               seeds=3, slow_omegas="0.3", slow_fractions="0.8")
    spec = define(**few, group_seeds="friction_mu0.1_omega3=5;rate_mu0.28_omega0.3=2")
    seeds = {g.name: g.seeds for g in spec.groups()}
    assert seeds == {"rate_mu0.28_omega3": 3, "friction_mu0.1_omega3": 5,
                     "friction_mu1_omega3": 3, "rate_mu0.28_omega0.3": 2}
    plan = design.replica_plan(spec.groups())
    base = plan[0][1]
    assert sorted(s for g, s in plan if g.mu == 0.1) == list(range(base, base + 5))
    assert len(design.expected_points(spec.groups())) == 3 + 2 * 5 + 3 + 2
    with pytest.raises(StudyOptionError) as exc:
        define(**few, group_seeds="friction_mu0.5_omega3=4")
    assert exc.value.key == "--group-seeds" and "'friction_mu0.5_omega3' is not one" in \
        str(exc.value) and "friction_mu0.1_omega3" in str(exc.value)
    with pytest.raises(StudyOptionError) as exc:
        define(**few, group_seeds="friction_mu0.1_omega3=0")
    assert exc.value.key.startswith("--group-seeds")


def test_cli_rejects_bad_options(cli):
    code, _, err = cli("study", "couette", "--fractions", "0.7:x:3")
    assert code == 2 and "--fractions" in err and "START:STOP:COUNT" in err
    code, _, err = cli("study", "couette", "--workers", "0")
    assert code == 2 and "--workers" in err
    code, _, err = cli("study", "couette", "--wall-mu", "-1", "--plan")
    assert code == 2 and "--wall-mu" in err and "-1" in err


def test_cli_plan_names_every_group(cli):
    code, out, _ = cli("study", "couette", "--plan")
    assert code == 0 and "the walls' friction 1 in every group" in out
    assert "friction_mu1_omega3" in out and "couette-howell" in out
    assert "rate_mu0.28_omega0.03" in out and "(3 turns)" in out


# --------------------------------------------------------------------------- the analyses
def test_inertial_number_of_the_layer():
    """I = gamma_dot d / sqrt(P / rho_2D) over the band 0.5-2 d from the wheel."""
    x = np.array([0.25, 0.75, 1.25, 1.75, 3.0])
    gd = np.array([99.0, -4.0, -6.0, -5.0, 99.0])        # sign of the shear is dropped
    P = np.array([9.0, 0.02, 0.03, 0.04, 9.0])           # N/m
    out = layer_inertial_number(x, gd, P, d_mean=0.008, rho_2d=2.0)
    assert out["gamma_dot"] == pytest.approx(5.0) and out["pressure"] == pytest.approx(0.03)
    assert out["I"] == pytest.approx(5.0 * 0.008 / math.sqrt(0.03 / 2.0))
    assert math.isnan(layer_inertial_number(x, gd, np.zeros(5), 0.008, 2.0)["I"])


def test_rate_exponent_in_log_space_with_t_quantiles():
    """P ~ Omega^2 with 3 replicas a side: n = 2 and a 95% interval from Student's t (4.30
    for 2 degrees of freedom), not the normal 1.96."""
    assert t_quantile(2) == pytest.approx(4.303, abs=1e-3)
    assert t_quantile(1e6) == pytest.approx(1.960, abs=1e-3)
    spread = np.exp([-0.1, 0.0, 0.1])
    e = rate_exponent(1.0 * spread, 9.0 * spread, 1.0, 3.0)
    assert e["n"] == pytest.approx(2.0)
    se = math.sqrt(2 * 0.1 ** 2 / 3) / math.log(3)
    assert e["n_err"] == pytest.approx(se) and e["dof"] == pytest.approx(4.0)
    assert e["n_hi"] - e["n"] == pytest.approx(t_quantile(4.0) * se)
    one = rate_exponent([1.0], [9.0, 9.1], 1.0, 3.0)
    assert one["n"] == pytest.approx(2.0, abs=0.01) and math.isnan(one["n_lo"])


def test_regimes():
    assert classify(0.2) == "collisional"
    assert classify(0.01) == "dense inertial"
    assert classify(1e-4, -0.1, 0.2) == "quasi-static"
    assert classify(1e-4, 0.5, 1.5) == "slow, rate-dependent"
    assert classify(1e-4) == "slow, rate dependence not measured"
    assert classify(math.nan) == "no stress"


def test_level_crossing_bracket_and_interval_from_the_replicas():
    """log10(P / k_n) rising through -4 between 0.81 and 0.82: phi_c by interpolation, the
    bracket the significant ends around it, the interval from the replicas' spread (no
    floor: tighter replicas, a tighter interval)."""
    phi = [0.79, 0.80, 0.81, 0.82, 0.83]
    centre = [-6.0, -5.2, -4.4, -3.6, -2.8]

    def samples(sd):
        return [[c - sd, c, c + sd] for c in centre]

    wide, tight = level_crossing(phi, samples(0.3), -4.0), level_crossing(phi, samples(0.03),
                                                                           -4.0)
    for lc in (wide, tight):
        assert lc["side"] == "crossed" and lc["phi_c"] == pytest.approx(0.815)
        assert lc["interval"][0] <= 0.815 <= lc["interval"][1]
    assert tight["bracket"] == pytest.approx((0.81, 0.82))
    assert wide["bracket"][0] <= 0.80 and wide["bracket"][1] >= 0.82
    assert (tight["interval"][1] - tight["interval"][0]) < \
        0.2 * (wide["interval"][1] - wide["interval"][0])
    assert level_crossing(phi, [[c + 3] * 2 for c in centre], -4.0)["side"] == "above"
    assert level_crossing(phi, [[c - 3] * 2 for c in centre], -4.0)["side"] == "below"
    # one replica at a fraction the interval needs: phi_c, but no interval claimed
    single = samples(0.1)
    single[2] = [single[2][1]]
    lc = level_crossing(phi, single, -4.0)
    assert math.isfinite(lc["phi_c"]) and math.isnan(lc["interval"][0])


def test_hinge_is_reported_with_its_chi2_and_dropped_when_rejected():
    phi = np.linspace(0.74, 0.82, 9)
    rng = np.random.default_rng(1)
    p = 40.0 * np.maximum(0, phi - 0.786) + rng.normal(0, 0.01, 9)
    tr = locate_transition(phi, p, np.full(9, 0.01))
    assert tr["phi_c"] == pytest.approx(0.786, abs=0.003) and not tr["rejected"]
    assert tr["phi_c_lo"] <= 0.786 <= tr["phi_c_hi"] and tr["dof"] == 7
    # an exponential rise with small errors is no hinge: rejected, its phi_c no result
    expo = np.exp((phi - 0.82) / 0.01)
    bad = locate_transition(phi, expo, 0.01 * expo)
    assert bad["rejected"] and bad["p"] < 0.01 and bad["chi2"] > 30
    assert crossing([0.76, 0.78, 0.80], [2.0, 2.8, 3.4], 3.0) == pytest.approx(0.78 + 0.02 / 3)


def test_fluidity_length_of_an_exponential():
    x = np.linspace(0, 6, 25)
    mu = 0.3 * (1 / (1 + 0.1 * x)) ** 2
    g = 5.0 * np.exp(-x / 1.7)
    fl = fluidity_length(x, g * mu, mu, 0.05 * g * mu, window=(0.5, 5.0))
    assert fl["xi_d"] == pytest.approx(1.7, rel=1e-6) and fl["points"] >= 10


def test_drift_over_the_window():
    """A series that drifts by 20% over the window is caught; noise about a level is not."""
    rng = np.random.default_rng(3)
    t = np.linspace(0, 10, 400)
    flat = 1.0 + 0.05 * rng.normal(size=t.size)
    assert not window_drift(t, flat, 5.0).drifts
    d = window_drift(t, flat + 0.04 * t, 5.0)
    assert d.drifts and d.tested and d.change == pytest.approx(0.2 / 1.3, rel=0.3)
    assert not window_drift(t[:10], flat[:10], 0.0).tested


# ----------------------------------------------------------------------------- the results
def _point(group, phi, seed, pressure, *, steady=True, role="rate", mu=0.28, omega=3.0,
           slip=0.3):
    """A synthetic analysed run with what the results read."""
    prof = {k: [1.0, 0.5] for k in ("distance_d", "r", *results.PROFILE_KEYS)}
    prof.update({f"{k}_err": [0.1, 0.1] for k in results.PROFILE_KEYS})
    p = {"group": group, "role": role, "scene": "couette", "phi_nominal": phi, "seed": seed,
         "mu": mu, "wall_mu": 1.0, "omega": omega, "name": f"{group}-{phi}-{seed}",
         "steady_reached": steady, "steady": "" if steady else "the last half drifts",
         "profile": prof, "forces": {"force_centers": [1.0], "pdf": [0.3], "pdf_err": [0.01]},
         "fluidity": {"xi_d": 2.0, "xi_d_err": 0.1}, "t_start": 1.0, "t_end": 6.0,
         "n_forces": 10, "mean_packing_fraction": phi, "mean_pressure": pressure,
         "mean_pressure_err": 0.01 * pressure, "kn": 3200.0,
         "pressure_over_kn": pressure / 3200.0, "wheel_slip": slip}
    for k in results.SCALARS:
        p.setdefault(k, 1.0)
        p.setdefault(f"{k}_err", 0.1)
    return p


def test_replica_means_leave_out_unsteady_and_slipping_runs():
    pts = [_point("g", 0.8, 3, 1.0), _point("g", 0.8, 4, 2.0), _point("g", 0.8, 5, 3.0),
           _point("g", 0.8, 6, 100.0, steady=False), _point("g", 0.8, 7, 50.0, slip=0.99)]
    means, left = results.replica_means(pts)
    assert [(e["seed"], e["flag"]) for e in left] == [(6, "not steady"), (7, "wheel slips")]
    assert "slips completely" in left[1]["why"]
    (m,) = means
    assert m["n_replicas"] == 3 and m["seeds"] == [3, 4, 5]
    assert m["mean_pressure"] == pytest.approx(2.0)
    assert m["mean_pressure_err"] == pytest.approx(1.0 / math.sqrt(3))   # std(ddof=1)/sqrt n
    assert m["mean_pressure_block_err"] == pytest.approx(
        math.sqrt(0.01 ** 2 + 0.02 ** 2 + 0.03 ** 2) / 3)


def test_the_transition_of_every_group_by_one_criterion():
    """Replicas around P / k_n = 1e-4: each group's crossing, its bracket from both sides,
    phi-c-vs-mu by friction at the scan's wheel speed, the hinge with its chi^2."""
    rng = np.random.default_rng(2)
    phis = [0.79, 0.80, 0.81, 0.82, 0.83]
    pts = []
    for mu, phi_c, role in ((0.28, 0.815, "rate"), (1.0, 0.805, "friction")):
        group = f"{role}_mu{mu:g}_omega3"
        for phi in phis:
            for seed in (3, 4, 5):
                pkn = 1e-4 * 10 ** ((phi - phi_c) / 0.0125 + rng.normal(0, 0.05))
                pts.append(_point(group, phi, seed, 3200.0 * pkn, role=role, mu=mu))
    means, _ = results.replica_means(pts)
    tr = results.transitions(means)
    rows = results.phi_c_vs_mu(tr, 3.0)
    assert [r["mu"] for r in rows] == [0.28, 1.0]
    for r, phi_c in zip(rows, (0.815, 0.805)):
        assert r["phi_c"] == pytest.approx(phi_c, abs=0.002)
        assert r["bracketed"] and r["bracket_lo"] < phi_c < r["bracket_hi"]
        assert r["phi_c_lo"] <= r["phi_c"] <= r["phi_c_hi"]
        assert r["wall_mu"] == 1.0 and math.isfinite(r["hinge_chi2"])


def test_rate_exponents_and_regimes_from_the_runs():
    pts = []
    for w in (1.0, 3.0):
        for seed, s in zip((3, 4, 5), (0.9, 1.0, 1.1)):
            # phi 0.8: Bagnold, P ~ Omega^2; 0.83: rate-independent, I small
            p = _point(f"rate_mu0.28_omega{w:g}", 0.80, seed, 0.01 * s * w ** 2, omega=w)
            p["inertial_number"] = 0.05
            q = _point(f"rate_mu0.28_omega{w:g}", 0.83, seed, 2.0 * s, omega=w)
            q["inertial_number"] = 2e-4
            pts += [p, q]
    res_runs = [dict(p) for p in pts]
    means, _ = results.replica_means(res_runs)
    ex = results.rate_exponents(res_runs, means)
    n = {e["phi_scene"]: e for e in ex}
    assert n[0.80]["n"] == pytest.approx(2.0) and n[0.83]["n"] == pytest.approx(0.0, abs=1e-9)
    reg = {(r["phi_scene"], r["omega"]): r["regime"] for r in results.regimes(means, ex)}
    assert reg[(0.80, 1.0)] == "dense inertial" and reg[(0.83, 1.0)] == "quasi-static"


def test_not_done_and_the_wall_time_of_a_resumed_study(tmp_path):
    spec = define(fractions="0.8", omegas="3", mus="none", experiment="none", seeds=2,
                  duration=0.1, slow_omegas="none")
    done, missing = runs.finished_runs(tmp_path, spec.groups())
    assert done == [] and [(m["seed"], m["state"]) for m in missing] == [(3, "new"), (4, "new")]
    rows = rep.not_done_rows(missing)
    assert rows[0][:6] == ["rate_mu0.28_omega3", "0.28", "3", "0.8", "3", "new"]
    sessions = [{"runs_s": 600.0, "total_s": 600.0, "cluster": "2 local worker processes",
                 "interrupted": True},
                {"runs_s": 1200.0, "analysis_s": 60.0, "g2_s": 30.0, "report_s": 10.0,
                 "total_s": 1300.0}]
    w = results.wall_time(sessions)
    assert w["total_s"] == 1900.0 and w["runs_s"] == 1800.0 and w["sessions"] == 2
    assert "31.7 min" in rep._sentence_wall(w) and "2 sessions" in rep._sentence_wall(w)
    runs.record_session(tmp_path, {"runs_s": 5.0, "total_s": 6.0, "cluster": "x"}, 0, 1)
    runs.record_session(tmp_path, {"runs_s": 7.0, "total_s": 8.0, "cluster": "x"}, 1, 2)
    logged = json.loads((tmp_path / runs.SESSIONS).read_text())
    assert [s["finished_after"] for s in logged] == [1, 2]
    assert results.wall_time(logged)["total_s"] == 14.0


def test_extension_due_adds_one_length_at_a_time():
    g = define(fractions="0.8", omegas="3", mus="none", experiment="none", seeds=1,
               slow_omegas="none").groups()[0]
    base = g.duration
    assert runs.extension_due(g, {"steady_reached": True, "duration": base}, 2) is None
    assert runs.extension_due(g, {"steady_reached": False, "duration": base}, 2) \
        == pytest.approx(2 * base)
    assert runs.extension_due(g, {"steady_reached": False, "duration": 3 * base}, 2) is None
    assert runs.extension_due(g, {"steady_reached": False, "duration": base}, 0) is None
    assert define().extend == 3 and define(quick=True).extend == 0


def test_a_runs_wall_time_counts_its_segments():
    """A run stopped in its continuation: its finished segment's time plus the stopped one's
    (the manifest's own wall_time is the stopped segment's alone); a finished run: the sum of
    its segments."""
    from lammpsgran.rundir.manifest import Manifest, Segment
    from lammpsgran.studies.couette.analysis import run_wall_time
    first = Segment(started="t0", from_step=0, engine="lammps", to_step=100, wall_time=1942.8,
                    status="ok")
    stopped = Manifest(engine="lammps", status="interrupted", wall_time=40.7,
                       segments=[first, Segment(started="t1", from_step=100,
                                                engine="lammps")])
    assert run_wall_time(stopped) == pytest.approx(1983.5)
    second = Segment(started="t1", from_step=100, engine="lammps", to_step=200,
                     wall_time=692.0, status="ok")
    done = Manifest(engine="lammps", status="ok", wall_time=2634.8, segments=[first, second])
    assert run_wall_time(done) == pytest.approx(2634.8)
