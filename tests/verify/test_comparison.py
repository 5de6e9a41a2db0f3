"""The comparison view: one page with both engines, analytic numbers, stability and trade-off;
and the engine comparison's window, chosen from the scene so that it exercises the physics."""

from __future__ import annotations

import json
import re

import pytest

from lammpsgran.scene.kind import FLOW_MIN_DISKS, is_flow, scene_kind
from lammpsgran.scene.model import builtin_names
from lammpsgran.verify.crosscheck import compare


def test_scene_kind_is_a_rule_on_the_free_disks():
    """Few free disks: a collision scene; FLOW_MIN_DISKS or more: a flow."""
    assert [scene_kind(n) for n in (1, 2, FLOW_MIN_DISKS - 1)] == ["collision"] * 3
    assert [is_flow(n) for n in (FLOW_MIN_DISKS, 120, 992)] == [True] * 3


def test_touch_time_solves_the_free_flight():
    """The moment two disks touch, from a frame on either side of the contact: straight
    flight (gap 1 cm closing at 0.1 m/s: 0.1 s), and a fall onto a fixed disk under gravity
    (|0.02 m - g t^2 / 2| = 0.01 m)."""
    import numpy as np
    from lammpsgran.analysis.collision import _touch_time
    z = np.zeros(2)
    assert _touch_time(np.array([0.02, 0.0]), np.array([-0.1, 0.0]), z, 0.01, True) == \
        pytest.approx(0.1, rel=1e-12)
    # backwards from after the contact: separating at 0.1 m/s, 1 cm past touching
    assert _touch_time(np.array([0.02, 0.0]), np.array([0.1, 0.0]), z, 0.01, False) == \
        pytest.approx(-0.1, rel=1e-12)
    g = np.array([0.0, -9.81])
    t = _touch_time(np.array([0.0, 0.02]), z, g, 0.01, True)
    assert t == pytest.approx(np.sqrt(0.01 / 4.905), rel=1e-10)


def _numpy_plan(name, overrides=()):
    import dataclasses
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    from lammpsgran.verify.crosscheck import like_for_like
    plan = make_plan(load_scene(name, list(overrides)))
    law, wall_law = like_for_like(plan)
    return dataclasses.replace(plan, law=law, wall_law=wall_law)


def test_collision_window_ends_after_the_contact():
    """two-disk (NumPy scout only): the 1 cm gap closes at 0.2 m/s, i.e. at t = 0.05 s, step
    7403 of 6.754 us; the contact lasts ~t_c = 0.675 ms (100 steps); the window adds its
    margin and resolves the contact with FRAMES_PER_CONTACT frames."""
    from lammpsgran.verify import window as win
    plan = _numpy_plan("two-disk")
    w = win.choose_window(plan, 0.01, 1e-9)
    assert w.kind == "collision" and w.scene_steps == plan.steps
    assert abs(w.first_contact * plan.dt - 0.05) < 2 * plan.dt
    assert abs((w.contact_end - w.first_contact) * plan.dt - 0.675e-3) < 0.05e-3
    episode = w.contact_end - w.first_contact
    assert w.steps == w.contact_end + max(2 * episode, -(-w.contact_end // 4))
    assert episode // w.dump_every >= win.FRAMES_PER_CONTACT - 1
    # the same scene cut short before the disks meet: the whole (short) scene, no contact
    short = win.choose_window(_numpy_plan("two-disk", ["run.duration=0.01"]), 0.01, 1e-9)
    assert short.first_contact is None and short.steps == short.scene_steps


def test_flow_window_runs_until_the_chaos_baseline_separates():
    """lj-gas (NumPy only): the baseline loses 1e-9 of a diameter at some step h; the
    window is 25% longer, and the baseline it recorded agrees until just before h."""
    from lammpsgran.verify import window as win
    plan = _numpy_plan("lj-gas")
    w = win.choose_window(plan, 0.008, 1e-9)
    assert w.kind == "flow" and w.horizon is not None
    assert w.steps == -(-w.horizon * 5 // 4) < plan.steps
    base = w.baseline
    assert base.steps[-1] == w.steps and base.agree_until() == w.horizon - win.CHECK_EVERY
    assert base.position[-1] > 1e-9 and 0 < base.position[1] < 1e-12


def _two_disk_law():
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    return make_plan(load_scene("two-disk")).law


@pytest.mark.lammps
def test_two_disk_window_holds_the_collision(tmp_path):
    """The window runs past the end of the collision, not a fixed step count; it held one
    contact with a force; the restitution and contact time measured from each engine's run
    are the exact law's within the 1% dt = "auto" keeps (run.accuracy)."""
    res = compare("two-disk", None, tmp_path)
    w = res.window
    assert w.kind == "collision"
    assert w.first_contact is not None and w.contact_end is not None
    assert w.first_contact < w.contact_end < res.steps <= w.scene_steps
    assert res.exercised
    act = res.activity
    assert act.distinct_contacts == 1 and act.peak_force > 0.01
    # the contact lasts ~100 steps of 6.75 us (t_c = 0.675 ms)
    assert 50 <= act.contact_steps <= 200
    e_x, t_x = _two_disk_law().collision(res.collision["lammps"]["m_eff"])
    for eng in ("lammps", "numpy"):
        c = res.collision[eng]
        assert abs(c["restitution"] / e_x - 1) < 0.01, c
        assert abs(c["contact_time"] / t_x - 1) < 0.01, c
        assert abs(c["t_touch"] - 0.05) < 1e-9      # the gap of 1 cm closes at 0.2 m/s
    # positions agree to the bit through the collision; any difference is a rounding one
    assert res.max_position_difference == 0.0
    assert res.first_difference_step is None or res.first_difference_step >= w.first_contact
    data = json.loads((tmp_path / "compare.json").read_text())
    assert data["exercised"] is True and data["activity"]["contact_steps"] == act.contact_steps
    assert data["window"]["contact_end_step"] == w.contact_end


@pytest.mark.lammps
def test_a_window_without_contact_is_flagged_and_fails_the_command(cli, tmp_path):
    """500 steps of two-disk are free flight: compare.json says "exercised": false and
    `lammpsgran compare` exits 4 unless --allow-unexercised."""
    out = tmp_path / "short"
    code, stdout, err = cli("compare", "two-disk", "--steps", 500, "--out", out, "--quiet")
    assert code == 4, err
    assert "NOT EXERCISED" in stdout and "--allow-unexercised" in err
    data = json.loads((out / "compare.json").read_text())
    assert data["exercised"] is False and data["activity"]["contact_steps"] == 0
    assert data["window"]["rule"].endswith("as asked (--steps)")
    code, _, err = cli("compare", "two-disk", "--steps", 500, "--out", tmp_path / "ok",
                       "--quiet", "--allow-unexercised")
    assert code == 0, err


# The couette's own window (until chaos separates a 992-disk flow from itself) costs minutes of
# the NumPy engine; it is compared over a reduced window (steps, dump interval), the others
# over their own.
REDUCED = {"couette": (300, 100), "couette-howell": (200, 100)}   # the experiment's cell: ~2,950 atoms


@pytest.mark.lammps
@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_scene_comparison_is_exercised(name, tmp_path):
    steps, every = REDUCED.get(name, (None, None))
    res = compare(name, steps, tmp_path, dump_every=every)
    assert res.lammps_status == "ok" and res.numpy_status == "ok"
    assert res.exercised, res.activity.describe()
    assert res.activity.contact_steps > 0 and res.activity.peak_force > 0
    c = res.collision.get("lammps")
    if c is not None and "reason" not in c:
        # a measured collision (two-disk, bounce) is the law's within run.accuracy, plus
        # what gravity adds during the contact (bounce: 1.1% of the impact speed)
        from lammpsgran.plan import make_plan
        from lammpsgran.scene.model import load_scene
        plan = make_plan(load_scene(name))
        e_x, t_x = plan.law.collision(c["m_eff"])
        tol = plan.scene.run.accuracy + c["gravity_share"]
        assert abs(c["restitution"] / e_x - 1) < tol and abs(c["contact_time"] / t_x - 1) < tol
    else:
        assert res.window.kind == "flow" or name in ("rest", "lj-pair"), c
    if res.window.kind == "flow" and name not in REDUCED:
        # a flow runs until the chaos baseline has lost 1e-9 of a diameter (or to its end)
        assert res.perturbed is not None
        h = res.window.horizon
        assert h is None or res.perturbed.agree_until() < h <= res.steps


@pytest.mark.lammps
def test_report_compare_writes_one_page_with_every_section(cli, tmp_path):
    out = tmp_path / "cmp" / "report.html"
    code, stdout, err = cli("report", "--compare", "two-disk", "--out", out, "--cases", "4",
                            "--points", "2", "--set", "run.duration=0.07")
    assert code == 0, err
    page = out.read_text()
    for heading in ("LAMMPS against NumPy", "Agreement", "The collision", "Analytic",
                    "Stability", "Speed against accuracy"):
        assert f"<h2>{heading}</h2>" in page
    assert "restitution e (exact law)" in page and "seed report" in page
    # the collision: contact-steps, and the measured restitution beside the exact law's
    assert re.search(r"[1-9]\d* contact-steps", page)
    assert "<th>measured, LAMMPS</th>" in page and "<th>exact law</th>" in page
    assert re.search(r"<td>restitution e</td><td>0\.50\d+ \([+-]0\.\d+%\)</td>", page)
    # a two-disk collision is no flow: no steady-state verdict, no block analysis
    assert "steady" not in page.lower()
    assert "NOT EXERCISED" not in page
    # run figures are named RUN-<hash of the run's path>-KIND.png (never shared by two runs)
    runs = {k: re.search(rf'figures/({k}-[0-9a-f]{{8}}-{kind}\.png)', page).group(1)
            for k, kind in (("lammps", "snapshots"), ("numpy", "energy"))}
    for fig in ("report-compare.png", "report-contacts.png", "report-stability.png",
                "report-tradeoff.png", *runs.values()):
        assert (out.parent / "figures" / fig).stat().st_size > 5000, fig
        assert f"figures/{fig}" in page


@pytest.mark.lammps
def test_report_compare_flags_a_window_without_contact(cli, tmp_path):
    out = tmp_path / "cmp" / "report.html"
    code, _, err = cli("report", "--compare", "two-disk", "--out", out, "--cases", "2",
                       "--points", "2", "--steps", "300", "--set", "run.duration=0.01")
    assert code == 4 and "--allow-unexercised" in err
    page = out.read_text()
    assert '<p class="warning">NOT EXERCISED' in page
    assert "The collision" in page and "No binary collision to measure" in page


def test_report_needs_rundirs_or_compare(cli, tmp_path):
    code, _, err = cli("report")
    assert code == 2 and "--compare SCENE" in err
