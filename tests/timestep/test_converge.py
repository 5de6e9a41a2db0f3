"""``lammpsgran converge``: the dt ladder's statistics (on rows of known truth), its input
checks, and a real ladder on a small sheared cell that also checks the flow rule against the
collision rule from the same seeds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lammpsgran.timestep.evidence.converge import (DT_KEY, converge, evaluate, load_evidence,
                                         timestep_error)
from lammpsgran.sweep import SweepError

DTS = [1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5]


def rows_of(a=1.0, slope=0.0, spread=0.05, block=0.01, n=6, seed=2, wall=lambda d: 1e-4 / d,
            unstable=()):
    rng = np.random.default_rng(seed)
    rows = []
    for d in DTS:
        for k in range(n):
            status = "unstable" if d in unstable else "ok"
            rows.append({DT_KEY: d, "particles.seed": k, "status": status, "wall_time": wall(d),
                         "p": a + slope * d + spread * rng.standard_normal(), "p_err": block})
    return rows


def test_slope_spread_and_understatement_are_recovered():
    slope = 2e4            # 32% at the largest dt: well resolved by 6 replicas
    res = evaluate(rows_of(slope=slope, n=8), ["p"], budget=100.0)
    o = res["observables"]["p"]
    assert abs(o["fit"]["slope"] - slope) < 3 * o["fit"]["slope_err"]
    assert abs(o["fit"]["dt0_value"] - 1.0) < 0.05
    assert o["sigma"] == pytest.approx(0.05, rel=0.3)
    # block errors of 0.01 against a run-to-run spread of 0.05
    assert o["understatement_median"] == pytest.approx(5.0, rel=0.4)
    per = {p["dt"]: p for p in o["per_dt"]}
    # stat(dt) = sigma sqrt(W / budget): W = 1e-4/dt
    assert per[1e-6]["statistical"] == pytest.approx(o["sigma"] * math.sqrt(100 / 100.0))
    assert per[1.6e-5]["statistical"] < per[1e-6]["statistical"]
    assert per[1.6e-5]["systematic"] > per[1e-6]["systematic"]


def test_the_recommended_dt_minimises_the_total_at_the_budget():
    # no timestep effect: the largest dt is cheapest and the noise-limited systematic bound
    # grows with dt; a small budget favours the large dt, a huge budget the small one
    small = evaluate(rows_of(n=8), ["p"], budget=1e-3)
    big = evaluate(rows_of(n=8), ["p"], budget=1e9)
    assert small["recommended_dt"] == max(DTS)
    assert big["recommended_dt"] < small["recommended_dt"]
    for res in (small, big):
        per = [p for p in res["observables"]["p"]["per_dt"] if "total" in p]
        assert res["recommended_dt"] == min(per, key=lambda p: p["total"])["dt"]


def test_unstable_timesteps_and_those_near_them_are_excluded():
    res = evaluate(rows_of(unstable=(1.6e-5,)), ["p"], budget=1.0)
    assert res["unstable_dts"] == [1.6e-5]
    assert max(res["usable_dts"]) <= 0.8 * 1.6e-5
    assert res["recommended_dt"] in res["usable_dts"]


def test_evidence_gives_the_timestep_contribution():
    res = evaluate(rows_of(slope=2e4, n=8), ["p"], budget=10.0)
    ts = timestep_error(res, "p", 8e-6)
    fit = res["observables"]["p"]["fit"]
    assert ts["systematic"] == pytest.approx(math.hypot(fit["slope"], fit["slope_err"]) * 8e-6)
    assert timestep_error(res, "p", 1.0) is None        # outside the ladder
    assert timestep_error(res, "nothing", 8e-6) is None


def test_bad_input_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(SweepError, match="--replicas"):
        converge("couette", replicas=1, out=tmp_path / "a")
    with pytest.raises(SweepError, match="--observables"):
        converge("couette", ["pressure", "bogus"], out=tmp_path / "b")
    with pytest.raises(SweepError, match="--budget"):
        converge("couette", budget=-1.0, out=tmp_path / "c")
    with pytest.raises(SweepError, match="--dts"):
        converge("couette", dts=[1e-5], out=tmp_path / "d")
    assert not any(tmp_path.iterdir())
    from lammpsgran.cli.main import main
    assert main(["converge", "couette", "--replicas", "1", "--out", str(tmp_path / "e")]) == 2
    assert main(["converge", "couette", "--observables", "bogus",
                 "--out", str(tmp_path / "e")]) == 2
    assert main(["converge", "couette", "--set", "run.dt_rule=fast",
                 "--out", str(tmp_path / "e")]) == 2


# a small sheared cell: 131 disks between a turning wheel and a ring, 0.4 s runs
SMALL = ["domain.inner_radius=0.03", "domain.outer_radius=0.06",
         "particles.packing_fraction=0.78", "run.duration=0.4"]


@pytest.mark.lammps
@pytest.mark.slow
def test_flow_rule_keeps_every_observable_of_a_small_cell(tmp_path):
    """Item 3 on small replicas: 3 packings at the collision rule's dt and the flow rule's,
    every ``analyze`` observable within 3 combined standard errors (replica spread)."""
    from lammpsgran.plan import make_plan
    from lammpsgran.scene import load_scene
    flow = make_plan(load_scene("couette", SMALL))
    assert flow.notes["dt_choice"]["rule"] == "flow"
    col = flow.notes["dt_choice"]["collision_dt"]
    assert flow.dt / col >= 4
    res = converge("couette", None, 60.0, tmp_path / "conv", set=SMALL, replicas=3,
                   dts=[col, flow.dt], workers=1)
    assert (tmp_path / "conv" / "converge.png").stat().st_size > 10_000
    ev = load_evidence(tmp_path / "conv")
    assert ev["recommended_dt"] in (col, flow.dt) and ev["seeds"] == [3, 4, 5]
    judged = 0
    for name, o in res["observables"].items():
        if "skipped" in o:
            continue
        a, b = sorted((p for p in o["per_dt"] if p["n"] > 1), key=lambda p: p["dt"])
        combined = math.hypot(a["replica_se"], b["replica_se"])
        print(f"{name}: collision {a['mean']:.4g} flow {b['mean']:.4g} +- {combined:.2g}")
        assert abs(a["mean"] - b["mean"]) <= 3 * combined, name
        judged += 1
    assert judged >= 5
    # the flow dt costs less per run than the collision dt
    wall = {float(k): v for k, v in ev["wall_time"].items()}
    assert wall[col] / wall[flow.dt] > 2
    # resumable: the same command runs nothing again
    ladder = tmp_path / "conv" / "ladder"
    stamps = {p: p.stat().st_mtime for p in ladder.glob("*/manifest.json")}
    converge("couette", None, 60.0, tmp_path / "conv", set=SMALL, replicas=3,
             dts=[col, flow.dt], workers=1)
    assert {p: p.stat().st_mtime for p in ladder.glob("*/manifest.json")} == stamps
    # analyze --json on one of its runs: replica errors and the timestep's contribution
    from lammpsgran.cli.main import main
    import contextlib
    import io
    run = sorted(ladder.glob("p001_*"))[0]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["analyze", str(run), "--json"]) == 0
    errs = json.loads(buf.getvalue())["errors"]
    assert errs["pressure"]["replicas"] == 3
    assert "replicas" in errs["pressure"]["statistical_source"]
    assert errs["pressure"]["timestep"] >= 0
    assert errs["pressure"]["timestep_source"].endswith("converge.json")
