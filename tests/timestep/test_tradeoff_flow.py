"""The flow trade-off with the statistical floor (``tradeoff SCENE --from-converge``): on
hand-made evidence whose answer is known (where the systematic error sinks below the floor,
which dt is cheapest there), the command line's refusals, and the shipped couette evidence
rendered as docs/explanation/choosing-dt.md quotes it.  No simulation runs."""

from __future__ import annotations

import csv
import json
from importlib.resources import files

import pytest

from lammpsgran.timestep.evidence.tradeoff_flow import (EvidenceError, all_methods, from_converge,
                                              gather, points, winners, winners_markdown)

SHIPPED = files("lammpsgran") / "data" / "flow-dt.json"
DTS = [1e-6, 2e-6, 4e-6, 8e-6]


def evidence(systematic, statistical=(0.3, 0.2, 0.15, 0.1), per_step=(1e-4,) * 4,
             sigma=0.1, scene="flow", integrator=None, n=4):
    """A converge.json of one observable ``p`` (dt -> 0 value 1.0, so errors are relative
    already) with the given systematic and budget-statistical errors per dt."""
    per = [{"dt": d, "n": n, "mean": 1.0, "diff": 0.0 if k == 0 else 0.01, "diff_err": 0.07,
            "systematic": s, "statistical": st}
           for k, (d, s, st) in enumerate(zip(DTS, systematic, statistical))]
    ev = {"scene": scene, "engine": "numpy" if integrator else "lammps", "budget": 100.0,
          "stability_bound": 1.6e-5, "collision_dt": 1e-6, "replicas": n, "duration": 1.0,
          "time_per_step": 1e-4,
          "time_per_step_by_dt": {repr(d): t for d, t in zip(DTS, per_step)},
          "observables": {"p": {"per_dt": per, "sigma": sigma,
                                "fit": {"dt0_value": 1.0, "slope": 0.0, "slope_err": 1.0}},
                          "q": {"per_dt": per, "skipped": "constant"}},
          "identity": {"domain": {"shape": "box"},
                       "run": {"integrator": integrator or "velocity-verlet"}}}
    return ev


def test_the_cheapest_dt_below_the_floor_wins():
    # sys crosses the floor 0.1 between 4e-6 (0.08) and 8e-6 (0.3): 4e-6 is cheapest below it
    pts = points(evidence([0.01, 0.03, 0.08, 0.3]))
    assert {p.observable for p in pts} == {"p"}            # the skipped one is not drawn
    assert [p.below_floor for p in pts] == [True, True, True, False]
    cost = {p.dt: p.cost for p in pts}
    assert cost[4e-6] == pytest.approx(1e-4 / 4e-6)        # time per step / dt
    (row,) = winners(pts)
    assert row["dt"] == 4e-6 and row["method"] == "lammps/velocity-verlet"
    assert row["fraction_of_bound"] == pytest.approx(0.25)
    assert row["systematic_over_floor"] == pytest.approx(0.8)
    assert row["cheaper_than_smallest_dt"] == pytest.approx(4.0)
    # the budget's floor (0.3, 0.2, 0.15, 0.1): sys below it up to 4e-6 as well
    assert row["budget_dt"] == 4e-6


def test_cheapest_means_measured_cost_not_largest_dt():
    # every dt is below the floor, but a step at 8e-6 costs 3x (e.g. neighbour rebuilds):
    # 8e-6 costs 37.5 s/s against 25 at 4e-6
    pts = points(evidence([0.01, 0.02, 0.04, 0.08], per_step=(1e-4, 1e-4, 1e-4, 3e-4)))
    assert winners(pts)[0]["dt"] == 4e-6
    # a budget's floor below every systematic error: no winner there
    (row,) = winners(points(evidence([0.01, 0.02, 0.04, 0.08],
                                     statistical=(0.001,) * 4)))
    assert row["dt"] == 8e-6 and row["budget_dt"] is None


def test_no_dt_below_the_floor_says_so():
    rows = winners(points(evidence([0.2, 0.3, 0.4, 0.5])))
    assert rows[0]["dt"] is None
    md = winners_markdown(rows, ["lammps/velocity-verlet"])
    assert "none on the ladder" in md
    # the methods without evidence are named as not measured
    assert "Not measured on this flow: " + ", ".join(
        m for m in all_methods() if m != "lammps/velocity-verlet") in md


def test_one_series_per_engine_and_integrator():
    a = evidence([0.01, 0.03, 0.08, 0.3])
    b = evidence([0.2, 0.3, 0.4, 0.5], integrator="leapfrog")
    pts = gather([("a.json", a), ("b.json", b)], "flow")
    rows = {r["method"]: r for r in winners(pts)}
    assert rows["lammps/velocity-verlet"]["dt"] == 4e-6
    assert rows["numpy/leapfrog"]["dt"] is None
    with pytest.raises(EvidenceError, match="one evidence per engine/integrator"):
        gather([("a.json", a), ("c.json", a)])
    with pytest.raises(EvidenceError, match="must be converge evidence of 'box'"):
        gather([("a.json", a)], "box")
    other = dict(b, identity={"domain": {"shape": "annulus"}, "run": {}})
    with pytest.raises(EvidenceError, match="different flow"):
        gather([("a.json", a), ("b.json", other)])


def test_the_floor_band_is_sigma_over_sqrt_2_dof():
    (p, *_) = points(evidence([0.01, 0.03, 0.08, 0.3], n=5))
    assert p.floor_rel == pytest.approx(0.1)
    assert p.floor_err_rel == pytest.approx(0.1 / (2 * 4 * 4) ** 0.5)     # 4 dts x 4 dof


def test_cli_bad_input_exits_2_naming_the_option(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"scene": "couette"}))
    code, _, err = cli("tradeoff", "couette", "--from-converge", bad, "--out", tmp_path / "o")
    assert code == 2 and "--from-converge" in err and "bad.json" in err \
        and "converge.json" in err
    code, _, err = cli("tradeoff", "couette", "--from-converge", tmp_path / "missing",
                       "--out", tmp_path / "o")
    assert code == 2 and "--from-converge" in err and "missing" in err
    code, _, err = cli("tradeoff", "box", "--from-converge", str(SHIPPED), "--out", tmp_path)
    assert code == 2 and "'couette'" in err and "'box'" in err
    code, _, err = cli("tradeoff", "couette", "--from-converge", str(SHIPPED), "--laws", "hooke",
                       "--out", tmp_path)
    assert code == 2 and "--laws" in err and "'hooke'" in err and "--out, --json, --quiet" in err
    code, _, err = cli("tradeoff", "two-disk", "--json", "--out", tmp_path)
    assert code == 2 and "--json" in err and "--from-converge" in err
    assert not (tmp_path / "o").exists()


def test_the_shipped_couette_evidence_renders(cli, tmp_path):
    code, out, err = cli("tradeoff", "couette", "--from-converge", str(SHIPPED), "--out",
                         tmp_path, "--json")
    assert code == 0, err
    res = json.loads(out)
    assert (tmp_path / "tradeoff.png").stat().st_size > 50_000
    win = {r["observable"]: r for r in res["winners"]}
    # the choosing-dt page's reading (the exact law): one run's noise hides the timestep error of
    # every observable up to 1/2 of the stability bound; at the 200 s budget 1/8 for five of
    # them, 1/16 for coordination and rattlers, 1/32 for the force tail
    assert {r["dt"] for r in win.values()} == {7.608e-5}
    budget = {name: r["budget_dt"] for name, r in win.items()}
    assert budget.pop("force_tail") == 4.755e-6
    assert budget.pop("coordination") == budget.pop("rattler_fraction") == 9.51e-6
    assert set(budget.values()) == {1.902e-5}
    assert "packing_fraction" not in win                    # constant: skipped
    assert res["measured"] == ["lammps/velocity-verlet"]
    assert "numpy/predictor-corrector" in res["not_measured"]
    with open(tmp_path / "winners.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(res["winners"])
    assert "gran/ciamarra" in json.loads(SHIPPED.read_text())["law_as_run"]
    assert (tmp_path / "winners.md").read_text().count("| lammps/velocity-verlet |") == 8


def test_converge_records_the_law_its_runs_integrated(tmp_path):
    """New evidence says which law the engine ran, so the chart's caption need not guess:
    the plugin, its fallback (the warning the deck wrote) or a law stock LAMMPS has."""
    from lammpsgran.timestep.evidence.converge import law_as_run
    law = {"model": "ciamarra", "kn": 3200.0}

    def run(name, engine="lammps", **notes):
        d = tmp_path / name
        d.mkdir()
        (d / "manifest.json").write_text(json.dumps({"engine": engine, "law": law,
                                                     "notes": notes}))
        return d
    exact = run("a", lammps_plugin={"style": "gran/ciamarra", "available": True})
    mapped = run("b", lammps_plugin={
        "style": "gran/ciamarra", "available": False,
        "warning": "the gran/ciamarra plugin is unavailable (no compiler): LAMMPS runs the "
                   "gran/hooke mapping instead, with the same restitution; install a C++ "
                   "compiler"})
    assert "exactly" in law_as_run(exact) and "gran/ciamarra" in law_as_run(exact)
    assert "gran/hooke mapping" in law_as_run(mapped) and "install" not in law_as_run(mapped)
    assert law_as_run(tmp_path / "none") is None
    assert "as the lammps engine runs it" in law_as_run(run("c"))
    # the NumPy engine integrates the law itself, whatever the plan noted for LAMMPS
    assert "as the numpy engine runs it" in law_as_run(
        run("d", engine="numpy", lammps_plugin={"style": "gran/ciamarra", "available": True}))
