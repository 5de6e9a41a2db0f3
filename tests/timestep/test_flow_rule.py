"""``run.dt = "auto"`` models no more than the scene needs: collision scenes keep the
per-collision rule exactly, sustained flows get the flow rule (a fraction of the stiffest
pair's stability bound), and ``run.dt_rule`` lets a user choose."""

from __future__ import annotations

import json

import pytest

from lammpsgran.plan import (FLOW_MIN_CONTACT_TIMES, FLOW_MIN_FREE, auto_dt, judge_flow,
                             make_plan)
from lammpsgran.scene import SceneError, load_scene
from lammpsgran.timestep import FLOW_FRACTION, FLOW_MARGIN, flow_dt, law_bound

COLLISION_SCENES = ("two-disk", "bounce", "rest", "lj-pair", "lj-gas")


def plan(name, *sets):
    return make_plan(load_scene(name, list(sets)))


@pytest.mark.parametrize("name", COLLISION_SCENES)
def test_collision_scenes_keep_the_per_collision_dt(name):
    p = plan(name, 'run.dt="auto"')      # rest gives its dt: ask for the automatic one
    today = auto_dt(p.law, p.stiffest, p.scene.run.accuracy)[0]   # the per-collision search
    assert p.dt == today
    assert p.notes["dt_choice"]["rule"] == "collision"
    assert "collision rule" in p.notes["dt_rule"]
    assert plan(name, 'run.dt="auto"', 'run.dt_rule="collision"').dt == today


@pytest.mark.parametrize("name", ("couette", "box"))
def test_flows_get_the_flow_rule(name):
    p = plan(name)
    choice = p.notes["dt_choice"]
    assert choice["rule"] == "flow", choice
    bound = law_bound(p.law, p.stiffest)
    # a fraction of the law's own bound (every engine runs the law exactly)
    assert p.dt == pytest.approx(max(FLOW_FRACTION * bound, choice["collision_dt"]))
    assert p.dt <= 0.5 * bound
    assert plan(name, 'run.dt_rule="collision"').dt == choice["collision_dt"]
    assert "flow rule" in p.notes["dt_rule"] and "sustained flow" in p.notes["dt_rule"]


def test_default_couette_is_at_least_4x_cheaper():
    p = plan("couette")
    assert p.dt / p.notes["dt_choice"]["collision_dt"] >= 4.0


def test_flow_dt_keeps_its_margin_to_the_measured_threshold():
    """The stability study on the couette (``lammpsgran/data/flow-dt.json``, ``stability``):
    the flow dt stays below FLOW_MARGIN of the largest dt measured stable."""
    from importlib.resources import files
    ev = json.loads((files("lammpsgran") / "data" / "flow-dt.json").read_text())
    p = plan("couette")
    st = ev["stability"]
    assert st["scene"] == "couette"
    # the threshold lies between the largest dt measured stable and the smallest unstable
    assert st["stable_dt_max"] < st["unstable_dt_min"]
    assert p.dt <= FLOW_MARGIN * st["stable_dt_max"]
    # and at the flow rule's fraction every observable's total error at the budget is within
    # 5% of its least over the ladder (7 of 8 least there; the rattler fraction's 1.61% at
    # 1/8 against 1.56% at 1/16, which makes the ladder's recommendation 1/16)
    at = min(ev["usable_dts"], key=lambda d: abs(d - FLOW_FRACTION * ev["stability_bound"]))
    assert at == pytest.approx(p.dt, rel=1e-3)
    for name, o in ev["observables"].items():
        if "best_total_rel" not in o:       # skipped: a constant (the packing fraction)
            continue
        here = next(q["total_rel"] for q in o["per_dt"] if q["dt"] == at)
        assert here <= 1.05 * o["best_total_rel"], name


def test_the_judgement_is_a_rule_not_a_name():
    base = load_scene("couette", [])
    import tomllib
    data = tomllib.loads(base.to_toml())
    data["name"] = "my-cell"
    sc = load_scene(data, [])
    assert sc.name == "my-cell"
    assert make_plan(sc).notes["dt_choice"]["rule"] == "flow"
    # each criterion on its own turns the couette into a collision scene
    for sets, word in ((["walls.inner_omega=0.0"], "no drive"),
                       (["run.duration=0.05"], f">= {FLOW_MIN_CONTACT_TIMES}")):
        p = plan("couette", *sets)
        assert p.notes["dt_choice"]["rule"] == "collision", sets
        assert word in p.notes["dt_choice"]["why"]
    few = plan("box", "particles.packing_fraction=0.02")
    assert few.system.free.sum() < FLOW_MIN_FREE
    assert few.notes["dt_choice"]["rule"] == "collision"
    # gravity alone is a drive: two-disk with gravity still has two disks
    p = plan("two-disk", "run.gravity=[0.0,-9.81]")
    assert p.notes["dt_choice"]["rule"] == "collision"
    ok, why = judge_flow(p.scene, p.system, p.law, p.dt)
    assert not ok and "2 free disks" in why


def test_a_user_can_ask_for_either_rule():
    p = plan("two-disk", 'run.dt_rule="flow"')
    assert p.notes["dt_choice"]["rule"] == "flow"
    assert "run.dt_rule" in p.notes["dt_rule"]
    fl = flow_dt(p.law, p.stiffest)
    assert p.dt == max(fl["dt"], p.notes["dt_choice"]["collision_dt"])
    with pytest.raises(SceneError, match="run.dt_rule"):
        load_scene("couette", ['run.dt_rule="fast"'])
    given = plan("couette", "run.dt=1e-5")
    assert given.dt == 1e-5 and given.notes["dt_rule"] == "given"


def test_flow_dt_expressed_through_the_law_bound():
    p = plan("couette")
    m = p.stiffest
    fl = flow_dt(p.law, m)
    assert fl["dt"] == pytest.approx(FLOW_FRACTION * law_bound(p.law, m))
    assert fl["stability_bound"] == pytest.approx(fl["dt"] / FLOW_FRACTION)
    with pytest.raises(ValueError, match="fraction"):
        flow_dt(p.law, m, fraction=1.5)


def test_check_says_which_rule_and_why(capsys):
    from lammpsgran.cli.main import main
    assert main(["check", "couette", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert "flow rule" in d["dt_rule"] and "driven by a turning wheel" in d["dt_rule"]
    assert main(["check", "two-disk"]) == 0
    out = capsys.readouterr().out
    assert "collision rule" in out and "2 free disks" in out
