"""The settled start (``run.settle``): a sheared run begins from a relaxed, quenched packing.

Measured on the built-in couette cell (992 disks, phi = 0.80, real LAMMPS): without the
settled start the first frame holds overlaps up to 0.49% of the smallest diameter and the
kinetic energy of the first 0.1 s peaks at 6x the mean of the run's second half (the
packing's springs released into the flow); settled, the largest overlap of the first frame
is 5e-6 d and the first 0.1 s stay below 0.2x that mean (the flow starts from rest and
builds up).  The bounds below sit between the two.
"""

from __future__ import annotations

import numpy as np
import pytest

import lammpsgran
from lammpsgran.plan import SETTLE_AUTO_CHUNKS, make_plan
from lammpsgran.scene.model import load_scene
from lammpsgran.verify import crosscheck

from tests.verify.test_crosscheck import LAWS, check_agreement, fixed_dt, lj_quarter_dt


OVERLAP_BOUND = 1e-3      # largest overlap of the first frame, of the smallest diameter
SPIKE_FACTOR = 1.0        # max KE over the first 0.1 s / mean KE of the second half


def first_frame_overlap(run) -> float:
    """Largest overlap of the first frame's touching pairs, in smallest free diameters."""
    fr = next(run.frames())
    cf = next(run.contacts())
    a, b = np.searchsorted(fr.id, cf.id1), np.searchsorted(fr.id, cf.id2)
    ov = fr.radius[a] + fr.radius[b] - cf.dist
    free = np.array([run.roles().get(int(t), "free") == "free" for t in fr.type])
    return float(ov.max(initial=0.0) / (2 * fr.radius[free].min()))


def spike(run) -> float:
    th = run.thermo
    e = th["ke_trans"] + th["ke_rot"]
    t = th["time"]
    late = e[t >= 0.5 * t[-1]].mean()
    return float(e[t <= 0.1].max() / late)


@pytest.fixture(scope="module")
def couette_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("settle")
    common = ["run.duration=0.6", "run.dump_every=300"]
    runs = {}
    for name, settle in (("settled", "auto"), ("unsettled", "0")):
        m = lammpsgran.run("couette", out / name, overrides=common + [f"run.settle={settle}"],
                           progress=False)
        assert m.status == "ok", m.message
        runs[name] = lammpsgran.open_run(out / name)
    return runs


@pytest.mark.lammps
def test_settled_couette_starts_without_an_overlap_burst(couette_runs):
    settled, unsettled = couette_runs["settled"], couette_runs["unsettled"]
    note = settled.manifest.notes["settle"]
    assert note["chunks"] == SETTLE_AUTO_CHUNKS and note["steps"] == note["chunks"] * note["every"]
    assert "settle" not in unsettled.manifest.notes
    ov_s, ov_u = first_frame_overlap(settled), first_frame_overlap(unsettled)
    sp_s, sp_u = spike(settled), spike(unsettled)
    print(f"first-frame overlap {ov_s:.2e} d settled, {ov_u:.2e} d not; KE spike "
          f"{sp_s:.2f}x settled, {sp_u:.2f}x not")
    assert ov_s < OVERLAP_BOUND < ov_u
    assert sp_s < SPIKE_FACTOR < sp_u
    # the measured run still starts at step 0 with the wheel turning from there
    assert settled.thermo["step"][0] == 0
    assert settled.manifest.steps_done == settled.manifest.steps
    # the stage's cost is its own timing (the wall time the deck prints after it), not
    # LAMMPS setup: the parts add up to LAMMPS's wall time
    t, tu = settled.manifest.timings, unsettled.manifest.timings
    assert t["settle_time"] > 0 and "settle_time" not in tu
    assert t["setup_time"] + t["settle_time"] + t["loop_time"] == pytest.approx(
        t["lammps_wall_time"], rel=1e-9)


@pytest.mark.lammps
def test_default_start_comes_from_the_steady_state_criterion(couette_runs):
    from lammpsgran.analysis.steady import steady_state
    from lammpsgran.analysis.summary import default_start
    run = couette_runs["settled"]
    st = steady_state(run)
    assert st.block_frames >= 1 and st.criterion.startswith("the kinetic energy")
    start = default_start(run)
    half = 0.5 * run.thermo["time"][-1]
    assert start == pytest.approx(min(st.t_steady, half) if st.reached else half, rel=1e-12)


@pytest.mark.lammps
@pytest.mark.parametrize("law", list(LAWS))
def test_settled_annulus_agrees_between_engines(law, tmp_path):
    """Both engines run the same settling stage (chunks, quench, wheel still, then step 0
    with the wheel's velocities back): a dense annulus, settled, then sheared."""
    data = {"name": "t", "domain": {"shape": "annulus", "inner_radius": 0.04,
                                    "outer_radius": 0.07},
            "walls": {"kind": "ghost", "spacing": "tangent", "diameter": 0.008,
                      "inner_omega": 3.0},
            "particles": {"packing_fraction": 0.78, "diameters": [0.0074, 0.0089],
                          "fractions": [0.6, 0.4], "seed": 4},
            "contact": dict(LAWS[law]),
            "run": {"dt": "auto", "steps": 2000, "dump_every": 50, "settle": "auto"}}
    data = lj_quarter_dt(fixed_dt(data))
    both = crosscheck.run_both(load_scene(data), tmp_path)
    assert both.lammps_manifest.status == "ok", both.lammps_manifest.message
    assert both.numpy_manifest.status == "ok", both.numpy_manifest.message
    assert both.plan.settle_steps == SETTLE_AUTO_CHUNKS * both.plan.settle_every > 0
    div = check_agreement(both.plan, both.lammps_dir, both.numpy_dir, both.diameter,
                          min_contacts=50)
    print(f"settled annulus {law}: max position difference {div.position.max():.2e} d")


def test_settle_rules():
    couette = make_plan(load_scene("couette"))
    assert couette.settle_steps == SETTLE_AUTO_CHUNKS * couette.settle_every
    assert couette.notes["settle"]["packing_target_overlap"] == 1e-5
    assert make_plan(load_scene("box", ["run.steps=100"])).settle_steps == 0
    moving = make_plan(load_scene("couette", ["particles.speed=0.1"]))
    assert moving.settle_steps == 0          # an initial speed asks for moving disks
    still = make_plan(load_scene("couette", ["walls.inner_omega=0.0"]))
    assert still.settle_steps == 0           # nothing shears
    off = make_plan(load_scene("couette", ["run.settle=0"]))
    assert off.settle_steps == 0 and "settle" not in off.notes
    given = make_plan(load_scene("box", ["run.steps=100", "run.settle=0.01"]))
    chunk = given.settle_every * given.dt
    assert given.settle_steps % given.settle_every == 0
    assert abs(given.settle_steps * given.dt - 0.01) <= 0.5 * chunk


def test_settle_deck_lines():
    from lammpsgran.engines.lammps.deck import render
    deck = render(make_plan(load_scene("couette")))
    head = deck.split("# --- run ---")[0]
    # the quench runs before the dumps exist and before the wheel's fix move is defined
    assert head.index("post no every") < head.index("reset_timestep  0") < \
        head.index("fix             wheel wheel move") < head.index("dump            traj")
    assert '"velocity free set 0.0 0.0 0.0" "set group free omega 0.0 0.0 0.0"' in head
    plain = render(make_plan(load_scene("couette", ["run.settle=0"])))
    assert "reset_timestep" not in plain and "post no every" not in plain


def test_bad_settle_names_the_key():
    from lammpsgran.scene.model import SceneError
    with pytest.raises(SceneError, match="run.settle"):
        load_scene("couette", ["run.settle=-1"])
    with pytest.raises(SceneError, match="run.settle"):
        load_scene("couette", ["run.settle=soon"])
