"""The Couette study.

End to end (``lammps``): a --quick study (9 runs of ~270 disks: 2 packing fractions x 2
replicas at 2 rad/s, one at 20 rad/s, one friction more, one run of the experiment's cell) on
a real LocalCluster of 2 worker processes through the sweep machinery, then the report.

The rest is pure NumPy on synthetic numbers: the inertial number, the replica means and the
steadiness exclusion, the transition's interval, the submission order, what is not done and
the wall time of a resumed study."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from lammpsgran.analysis import AnalysisInputError
from lammpsgran.analysis.transition import crossing, fluidity_length, locate_transition
from lammpsgran.studies import couette_study as cs
from lammpsgran.report import couette_study_report as rep
from lammpsgran.studies.couette_study import define, parse_fractions, parse_omegas


FIGURES = ("transition", "decay-length", "rate-independence", "force-distribution",
           "gsquared-pressure", "mu-fluidity", "steady-state", "friction", "inertial-number",
           "experiment-cell")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    pytest.importorskip("distributed")
    out = tmp_path_factory.mktemp("study")
    study = cs.run_study(out, define(quick=True), workers=2, write_page=rep.write_report)
    return out, study


@pytest.mark.lammps
def test_quick_study_writes_the_report(quick):
    out, study = quick
    page = (out / "report.html").read_text()
    # a figure is drawn when its kind has a steady point (0.2 s runs often have none): every
    # figure on the page exists with its data; the steady-state one (every run) always does
    import re
    drawn = set(re.findall(r'src="figures/([a-z-]+)\.png"', page))
    assert "steady-state" in drawn and drawn <= set(FIGURES)
    for name in drawn:
        png, data = out / "figures" / f"{name}.png", out / "figures" / f"{name}.csv"
        assert png.stat().st_size > 10_000, name
        rows = list(csv.reader(data.open()))
        assert rows and rows[0], name
        assert f"figures/{name}.csv" in page
    assert "Reading:" in page and "Not done" in page
    saved = json.loads((out / "study.json").read_text())
    assert len(saved["points"]) == 9 == saved["expected"] and saved["missing"] == []
    roles = sorted({p["role"] for p in saved["points"]})
    assert roles == ["experiment", "friction", "rate"]
    # one row per run with its friction and seed; two replicas of the rate points
    table = list(csv.DictReader((out / "figures" / "table.csv").open()))
    assert len(table) == 9 and {"mu", "seed", "steady_reached", "t_start", "t_end",
                                "mean_pressure", "mean_pressure_err"} <= set(table[0])
    assert {r["seed"] for r in table if r["role"] == "rate"} == {"3", "4"}
    phic = list(csv.reader((out / "figures" / "phi-c-vs-mu.csv").open()))
    assert phic[0][:4] == ["mu", "phi_c", "phi_c_lo", "phi_c_hi"]
    # every run through a sweep of its group and replica; the session was logged
    assert (out / "runs" / "rate_mu0.28_omega2" / "seed4" / "results.csv").is_file()
    sessions = json.loads((out / "sessions.json").read_text())
    assert sessions[-1]["finished_after"] == 9 and sessions[-1]["runs_s"] > 0


@pytest.mark.lammps
def test_quick_study_physics(quick):
    """The denser cell carries the stress; the inertial number is finite where it does."""
    _, study = quick
    rate = [p for p in study["points"] if p["role"] == "rate" and p["omega"] == 2.0]
    for seed in (3, 4):
        pts = {p["phi_nominal"]: p for p in rate if p["seed"] == seed}
        loose, dense = pts[0.76], pts[0.80]
        assert dense["mean_pressure"] > 100 * max(loose["mean_pressure"], 1e-9)
        # contacts carry it (replicas of 0.2 s differ: Z = 2.4 and 3.0 measured at 0.80)
        assert dense["coordination"] > 2.2 and dense["n_free"] > 200
        assert dense["mean_packing_fraction"] == pytest.approx(0.80, abs=0.005)
        assert 0 < dense["inertial_number"] < 10
    # the experiment's own cell is the bigger one
    exp = next(p for p in study["points"] if p["role"] == "experiment")
    assert exp["n_free"] > 2 * max(p["n_free"] for p in rate)
    assert exp["inner_radius"] == pytest.approx(0.103)


@pytest.mark.lammps
def test_finished_only_reports_without_running(tmp_path):
    """--finished-only runs nothing: on an empty directory every run is 'new'; after one run
    of two finished (a study stopped at a deadline) the page has that run and lists the
    other, even when no point of it is steady yet."""
    pytest.importorskip("distributed")
    one = dict(quick=True, omegas="2", experiment="none", mus="none", seeds=1, duration=0.05)
    study = cs.run_study(tmp_path, define(fractions="0.8", **one), workers=1, write_page=rep.write_report,
                         finished_only=True)
    assert study["points"] == [] and len(study["missing"]) == 1
    assert study["missing"][0]["state"] == "new"
    assert "Not done" in (tmp_path / "report.html").read_text()
    assert not any(tmp_path.rglob("traj.dump"))
    cs.run_study(tmp_path, define(fractions="0.8", **one), workers=1, write_page=rep.write_report)      # one real run
    study = cs.run_study(tmp_path, define(fractions="0.8,0.76", **one), workers=1, write_page=rep.write_report,
                         finished_only=True)
    assert [p["phi_nominal"] for p in study["missing"] and study["points"]] == [0.8]
    assert [(m["phi"], m["state"]) for m in study["missing"]] == [(0.76, "new")]
    page = (tmp_path / "report.html").read_text()
    assert "1 of 2 runs the study asks for are not in" in page
    sessions = json.loads((tmp_path / cs.SESSIONS).read_text())
    assert [s["finished_only"] for s in sessions] == [True, False, True]


@pytest.mark.lammps
def test_a_run_not_steady_is_continued_and_kept(tmp_path):
    """A run not steady at its length is continued from its checkpoint by that length (one
    more segment, the trajectory appended), judged again over the whole run, and a re-run of
    the study keeps it: its sweep takes the extended run as its point's, nothing runs
    again.  Two 0.05 s runs at 2 rad/s: too short for the steadiness criterion."""
    pytest.importorskip("distributed")
    from lammpsgran import open_run
    from lammpsgran.rundir import lifecycle
    from lammpsgran.sweep.directory import run_state as point_state
    spec = define(fractions="0.8", quick=True, omegas="2", experiment="none", mus="none",
                  seeds=2, duration=0.05, extend=1)
    study = cs.run_study(tmp_path, spec, workers=2, write_page=rep.write_report)
    longer = [p for p in study["points"] if p["duration"] > 0.06]
    assert longer, "no run was continued: both 0.05 s runs were steady"
    for p in longer:
        assert p["duration"] == pytest.approx(0.10, rel=1e-3)
        m = lifecycle.read_manifest(p["rundir"])
        assert [s.status for s in m.segments] == ["ok", "ok"]
        run = open_run(p["rundir"])
        steps = np.array(run.frame_steps())
        assert np.all(np.diff(steps) > 0)                 # appended, no frame twice
        # frames run on past the first length, to within one dump interval of the new end
        assert m.steps - m.dump_every < steps[-1] <= m.steps
        assert steps[-1] > 1.5 * m.segments[0].to_step
    ext = study["timing"]["extended"]
    assert len(ext) == len(longer) and all(e["status"] == "ok" for e in ext.values())
    page = (tmp_path / "report.html").read_text()
    assert f"{len(longer)} run{'s' if len(longer) != 1 else ''} continued" in page
    stamps = {p["rundir"]: (Path(p["rundir"]) / "manifest.json").stat().st_mtime_ns
              for p in study["points"]}
    again = cs.run_study(tmp_path, spec, workers=1, write_page=rep.write_report)
    assert {p["rundir"]: (Path(p["rundir"]) / "manifest.json").stat().st_mtime_ns
            for p in again["points"]} == stamps          # nothing ran or was extended again
    # the page quotes the whole study: both sessions, not only the last one
    assert "(2 sessions" in (tmp_path / "report.html").read_text()
    group = spec.groups()[0]
    import tomllib
    for p in longer:
        resolved = tomllib.loads((Path(p["rundir"]) / "scene.toml").read_text())
        resolved["run"]["duration"] = group.duration
        assert point_state(Path(p["rundir"]), resolved).state == lifecycle.FINISHED


def test_extends_scene_is_a_longer_run_of_the_same_physics(tmp_path):
    """The sweep's judge of a run extended by ``resume``: only a longer run.duration (or
    run.steps) of an otherwise equal scene; a shorter one, or any other change, is not."""
    import tomli_w
    from lammpsgran.rundir import lifecycle
    scene = {"name": "x", "contact": {"mu": 0.28},
             "run": {"duration": 1.0, "dump_every": 0, "dt": "auto"}}
    (tmp_path / "manifest.json").write_text(json.dumps({"dump_every": 50}))

    def stored(**run):
        (tmp_path / "scene.toml").write_text(tomli_w.dumps(
            {**scene, "run": {**scene["run"], "dump_every": 50, **run}}))

    stored(duration=2.0)
    assert lifecycle.extends_scene(tmp_path, scene) and not lifecycle.same_scene(tmp_path, scene)
    stored(duration=1.0)
    assert lifecycle.same_scene(tmp_path, scene) and not lifecycle.extends_scene(tmp_path, scene)
    stored(duration=0.5)
    assert not lifecycle.extends_scene(tmp_path, scene)
    stored(duration=2.0, dt=1e-5)
    assert not lifecycle.extends_scene(tmp_path, scene)
    (tmp_path / "scene.toml").write_text(tomli_w.dumps(
        {**scene, "contact": {"mu": 0.5}, "run": {**scene["run"], "duration": 2.0}}))
    assert not lifecycle.extends_scene(tmp_path, scene)


def test_extension_due_adds_one_length_at_a_time():
    g = define(fractions="0.8", omegas="3", mus="none", experiment="none",
               seeds=1).groups()[0]
    base = g.duration
    assert cs.extension_due(g, {"steady_reached": True, "duration": base}, 2) is None
    assert cs.extension_due(g, {"steady_reached": False, "duration": base}, 2) \
        == pytest.approx(2 * base)
    assert cs.extension_due(g, {"steady_reached": False, "duration": 2 * base * (1 - 1e-6)},
                            2) == pytest.approx(3 * base)
    assert cs.extension_due(g, {"steady_reached": False, "duration": 3 * base}, 2) is None
    assert cs.extension_due(g, {"steady_reached": False, "duration": base}, 0) is None
    with pytest.raises(AnalysisInputError, match="--extend"):
        define(extend=-1)
    assert define().extend == cs.DEFAULT_EXTEND == 3 and define(quick=True).extend == 0


# --------------------------------------------------------------------------- pure NumPy
def test_grid_options_name_the_flag():
    assert parse_fractions("0.74:0.82:7") == pytest.approx(np.linspace(0.74, 0.82, 7))
    assert parse_fractions("0.76,0.8") == [0.76, 0.8]
    assert parse_omegas("1,2") == [1.0, 2.0]
    for bad, flag in ((lambda: parse_fractions("0.74:0.82"), "--fractions"),
                      (lambda: parse_fractions("0.95"), "--fractions"),
                      (lambda: parse_omegas("1,0"), "--omegas"),
                      (lambda: define(duration=-1.0), "--duration"),
                      (lambda: define(seeds=0), "--seeds"),
                      (lambda: define(experiment_seeds=0), "--experiment-seeds"),
                      (lambda: define(rate_fractions="0.99"), "--rate-fractions"),
                      (lambda: define(mus="x"), "--mus")):
        with pytest.raises(AnalysisInputError, match=flag):
            bad()


def test_default_design():
    """The published design: 3 turns a run, 3 replicas, a decade of wheel speed, five
    frictions, the experiment's cell; each group's run length is 3 turns of its wheel."""
    spec = define()
    groups = {g.name: g for g in spec.groups()}
    assert spec.omegas == [1.0, 3.0, 10.0] and spec.scan_omega == 3.0
    assert max(spec.omegas) / min(spec.omegas) >= 10
    for g in groups.values():
        assert abs(g.omega) * g.duration == pytest.approx(6 * math.pi)    # Omega t_end = 6 pi
        assert g.seeds == (cs.DEFAULT_EXPERIMENT_SEEDS if g.role == "experiment" else 3)
    assert groups["rate_mu0.28_omega3"].fractions == (0.79, 0.8, 0.81, 0.82, 0.825)
    assert sorted(groups["rate_mu0.28_omega1"].fractions) == [0.79, 0.8, 0.81, 0.82, 0.825]
    mus = sorted({g.mu for g in groups.values() if g.role != "experiment"})
    assert mus == [0.1, 0.28, 0.5, 0.8, 1.0]
    assert all(max(g.fractions) <= 0.825 for g in groups.values())     # packable
    exp = next(g for g in groups.values() if g.role == "experiment")
    assert exp.scene == "couette-howell"
    # the experiment's wheel turns at the scaled cell's rim speed
    assert exp.omega * 0.103 == pytest.approx(3.0 * 0.05)


def test_replicas_are_submitted_replica_by_replica():
    spec = define(fractions="0.8", omegas="1,3", rate_fractions="0.8", mus="1=0.8",
                  experiment="0.8", seeds=2, experiment_seeds=1, duration=0.1)
    plan = [(g.role, g.omega, s) for g, s in cs.replica_plan(spec.groups())]
    first = [p for p in plan if p[2] == 3]
    second = [p for p in plan if p[2] == 4]
    assert plan == first + second                        # every group's first packing first
    assert plan[0] == ("rate", 3.0, 3)                   # the seed friction at scan_omega
    assert ("experiment", pytest.approx(3 * 0.05 / 0.103), 3) in first
    assert all(r != "experiment" for r, _, _ in second)  # one experiment replica asked for
    assert len(cs.expected_points(spec.groups())) == len(plan)


def test_inertial_number_of_known_numbers():
    """I = gamma_dot d / sqrt(P / rho_2D) over the band 0.5-2 d from the wheel."""
    x = np.array([0.25, 0.75, 1.25, 1.75, 3.0])
    gd = np.array([99.0, -4.0, -6.0, -5.0, 99.0])        # sign of the shear is dropped
    P = np.array([9.0, 0.02, 0.03, 0.04, 9.0])           # N/m
    out = cs.inertial_number(x, gd, P, d_mean=0.008, rho_2d=2.0)
    assert out["gamma_dot"] == pytest.approx(5.0) and out["pressure"] == pytest.approx(0.03)
    assert out["I"] == pytest.approx(5.0 * 0.008 / math.sqrt(0.03 / 2.0))
    assert math.isnan(cs.inertial_number(x, gd, np.zeros(5), 0.008, 2.0)["I"])


def _point(group, phi, seed, pressure, *, steady=True, role="rate", mu=0.28, omega=3.0):
    """A synthetic analysed run with what the report reads."""
    prof = {k: [1.0, 0.5] for k in ("distance_d", "r", *rep.PROFILE_KEYS)}
    prof.update({f"{k}_err": [0.1, 0.1] for k in rep.PROFILE_KEYS})
    p = {"group": group, "role": role, "phi_nominal": phi, "seed": seed, "mu": mu,
         "omega": omega, "name": f"{group}-{phi}-{seed}", "steady_reached": steady,
         "steady": "" if steady else "the last half drifts", "profile": prof,
         "forces": {"force_centers": [1.0], "pdf": [0.3], "pdf_err": [0.01]},
         "fluidity": {"xi_d": 2.0, "xi_d_err": 0.1}, "t_start": 1.0, "t_end": 6.0,
         "n_forces": 10, "mean_packing_fraction": phi, "mean_pressure": pressure,
         "mean_pressure_err": 0.01 * pressure}
    for k in rep.SCALARS + ("inertial_number", "gamma_dot_wheel", "pressure_wheel", "turns"):
        p.setdefault(k, 1.0)
        p.setdefault(f"{k}_err", 0.1)
    return p


def test_replica_means_exclude_unsteady_runs_and_use_their_spread():
    pts = [_point("g", 0.8, 3, 1.0), _point("g", 0.8, 4, 2.0), _point("g", 0.8, 5, 3.0),
           _point("g", 0.8, 6, 100.0, steady=False)]
    means, excluded = rep.replica_means(pts)
    assert [e["seed"] for e in excluded] == [6]           # not steady: in no mean
    (m,) = means
    assert m["n_replicas"] == 3 and m["seeds"] == [3, 4, 5]
    assert m["mean_pressure"] == pytest.approx(2.0)
    assert m["mean_pressure_err"] == pytest.approx(1.0 / math.sqrt(3))   # std(ddof=1)/sqrt n
    # the block errors combined: sqrt(sum e_i^2) / n
    assert m["mean_pressure_block_err"] == pytest.approx(math.sqrt(0.01**2 + 0.02**2 + 0.03**2) / 3)
    # one steady replica: its block error stands in for the spread
    (one,), _ = rep.replica_means([_point("g", 0.8, 3, 5.0)])
    assert one["mean_pressure_err"] == pytest.approx(0.05)


def test_phi_c_interval_from_the_replica_means():
    """A hinge at 0.805 sampled at five fractions x 3 replicas: the fit's interval holds it,
    phi-c-vs-mu gets the row, and a grid starting above phi_c is only an upper bound."""
    rng = np.random.default_rng(2)
    phis = [0.78, 0.79, 0.80, 0.81, 0.82]
    pts = [_point("rate_mu0.28_omega3", phi, seed,
                  40 * max(0.0, phi - 0.805) + 1e-3 + rng.normal(0, 0.004))
           for phi in phis for seed in (3, 4, 5)]
    means, _ = rep.replica_means(pts)
    tr = rep.fits(means)
    t = tr["rate_mu0.28_omega3"]
    assert t["phi_c_lo"] <= 0.805 <= t["phi_c_hi"] and t["phi_c_hi"] - t["phi_c_lo"] < 0.01
    assert not t["at_edge"]
    (row,) = rep.phi_c_vs_mu(means, tr, 3.0)
    assert row["mu"] == 0.28 and row["phi_c"] == pytest.approx(t["phi_c"])
    # every fraction run is above this friction's transition (0.77): only an upper bound
    dense, _ = rep.replica_means([_point("friction_mu1_omega3", phi, 3, 40 * (phi - 0.77),
                                         role="friction", mu=1.0) for phi in phis[2:]])
    assert rep.fit_group(dense)["at_edge"]


def test_not_done_and_the_wall_time_of_a_resumed_study(tmp_path):
    spec = define(fractions="0.8", omegas="3", mus="none", experiment="none", seeds=2,
                  duration=0.1)
    done, missing = cs.finished_runs(tmp_path, spec.groups())
    assert done == [] and [(m["seed"], m["state"]) for m in missing] == [(3, "new"), (4, "new")]
    rows = rep.not_done_rows(missing)
    assert rows[0][:6] == ["rate_mu0.28_omega3", "0.28", "3", "0.8", "3", "new"]
    sessions = [{"runs_s": 600.0, "total_s": 600.0, "cluster": "2 local worker processes",
                 "interrupted": True},
                {"runs_s": 1200.0, "analysis_s": 60.0, "g2_s": 30.0, "report_s": 10.0,
                 "total_s": 1300.0}]
    w = rep.wall_time(sessions, {})
    assert w["total_s"] == 1900.0 and w["runs_s"] == 1800.0 and w["sessions"] == 2
    assert "31.7 min" in w["sentence"] and "2 sessions" in w["sentence"]
    cs.record_session(tmp_path, {"runs_s": 5.0, "total_s": 6.0, "cluster": "x"}, 0, 1)
    cs.record_session(tmp_path, {"runs_s": 7.0, "total_s": 8.0, "cluster": "x"}, 1, 2)
    logged = json.loads((tmp_path / cs.SESSIONS).read_text())
    assert [s["finished_after"] for s in logged] == [1, 2]
    assert rep.wall_time(logged, {})["total_s"] == 14.0


def test_cli_rejects_bad_options(cli):
    code, _, err = cli("study", "couette", "--fractions", "0.7:x:3")
    assert code == 2 and "--fractions" in err
    code, _, err = cli("study", "couette", "--workers", "0")
    assert code == 2 and "--workers" in err
    code, _, err = cli("study", "couette", "--seeds", "0")
    assert code == 2 and "--seeds" in err


def test_cli_plan_names_every_group(cli):
    code, out, _ = cli("study", "couette", "--plan")
    assert code == 0 and "115 runs in 8 groups" in out
    assert "friction_mu1_omega3" in out and "couette-howell" in out and "(3 turns)" in out


def test_hinge_fit_finds_a_known_transition():
    phi = np.linspace(0.74, 0.82, 9)
    p = 40.0 * np.maximum(0, phi - 0.786) + np.random.default_rng(1).normal(0, 0.01, 9)
    tr = locate_transition(phi, p, np.full(9, 0.01))
    assert tr["phi_c"] == pytest.approx(0.786, abs=0.003)
    assert tr["phi_c_lo"] <= 0.786 <= tr["phi_c_hi"]
    assert tr["slope"] == pytest.approx(40.0, rel=0.1)
    assert tr["bracket"] == pytest.approx((0.78, 0.79))   # 0.79: 0.16 > 5% of 1.36
    flat = locate_transition(phi, np.zeros(9), np.full(9, 0.01))
    assert math.isnan(flat["phi_c"])
    assert crossing([0.76, 0.78, 0.80], [2.0, 2.8, 3.4], 3.0) == pytest.approx(0.78 + 0.02 / 3)
    assert math.isnan(crossing([0.76, 0.78], [3.5, 3.6], 3.0))


def test_fluidity_length_of_an_exponential():
    x = np.linspace(0, 6, 25)
    mu = 0.3 * (1 / (1 + 0.1 * x)) ** 2
    g = 5.0 * np.exp(-x / 1.7)
    fl = fluidity_length(x, g * mu, mu, 0.05 * g * mu, window=(0.5, 5.0))
    assert fl["xi_d"] == pytest.approx(1.7, rel=1e-6) and fl["points"] >= 10


def test_rate_agreement_within_large_errors_is_not_resolved():
    """A pressure 5x the slowest wheel's with a 50% error 'agrees' within 2 standard
    errors, but is not shown equal: the range says so and gives the ratios."""
    v = [{"phi": 0.8, "I_slow": 0.2, "I": 0.3, "pressure_ratio": 5.0,
          "pressure_ratio_err": 2.5, "agree": True, "unresolved": True},
         {"phi": 0.82, "I_slow": 0.1, "I": 0.1, "pressure_ratio": 1.05,
          "pressure_ratio_err": 0.02, "agree": True, "unresolved": False},
         {"phi": 0.825, "I_slow": 0.03, "I": 0.04, "pressure_ratio": 3.5,
          "pressure_ratio_err": 0.3, "agree": False, "unresolved": False}]
    rr = rep.rate_range(v)
    assert (rr["n_agree"], rr["n_unresolved"], rr["n_pairs"]) == (2, 1, 3)
    assert (rr["ratio_lo"], rr["ratio_hi"]) == (1.05, 5.0)
    assert rr["first_fail_I"] == 0.04
