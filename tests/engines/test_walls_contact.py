"""A wall's own contact (``[walls.contact]``): its parameters act on the pairs of a free disk
and a wall or wheel disk only, on both engines, for every contact law; a scene without it
runs exactly as before.  (That the engines agree with it on a 30-disk box and a 100-disk
couette: ``tests/verify/test_crosscheck.py::test_walls_with_their_own_contact_agree``.)"""

from __future__ import annotations

import numpy as np
import pytest

from lammpsgran.scene import SceneError, load_scene
from tests.verify.test_crosscheck import LAWS, TOUCHING

OMEGA0 = 60.0       # rad/s: the disk's spin on the floor


def spinning_disk(contact, wall_mu=None, steps=20000):
    """One disk resting on the floor of a ghost-disk box under gravity, spinning (no
    translation): only the floor's friction can change its spin."""
    data = {"name": "spin", "domain": {"shape": "box", "width": 0.05, "height": 0.05},
            "walls": {"kind": "ghost", "spacing": "overlap"},
            "particles": {"diameters": [0.01], "list": [
                {"x": 0.025, "y": 0.005, "omega": OMEGA0}]},
            "contact": {**contact, "mu": 0.5},
            "run": {"dt": "auto", "steps": steps, "dump_every": 2000,
                    "gravity": [0.0, -9.81]}}
    if wall_mu is not None:
        data["walls"]["contact"] = {"mu": wall_mu}
    return data


def test_walls_contact_names_what_it_allows():
    with pytest.raises(SceneError, match=r"walls.contact.kt = 900: not used by model = "
                                         r"'ciamarra' \(it takes kn, gamma_n, gamma_t, mu\)"):
        load_scene("couette", ["walls.contact.kt=900"])
    with pytest.raises(SceneError, match=r"walls.contact.grip = 1: unknown key"):
        load_scene("couette", ["walls.contact.grip=1"])
    with pytest.raises(SceneError, match=r"walls.contact.mu = -1: must be >= 0"):
        load_scene("couette", ["walls.contact.mu=-1"])
    sc = load_scene("couette", ["walls.contact.mu=1.0"])
    assert sc.walls.contact == {"mu": 1.0} and sc.contact.mu == 0.28
    assert "[walls.contact]\nmu = 1.0" in sc.to_toml()
    assert load_scene(sc.to_dict()) == sc        # scene.toml round-trips
    assert load_scene("couette").walls.contact == {}
    assert "contact" not in load_scene("couette").to_dict()["walls"]


def test_a_scene_without_it_renders_exactly_as_before():
    """No [walls.contact]: the stock styles and one pair_coeff, as before 0.2.0."""
    from lammpsgran.engines.lammps.deck import render
    from lammpsgran.plan import make_plan
    for name, style in (("box", "gran/hooke/history"), ("two-disk", "gran/hooke"),
                        ("couette", "gran/ciamarra")):
        plan = make_plan(load_scene(name))
        assert plan.wall_law is None
        deck = render(plan)
        assert f"pair_style      {style} " in deck and deck.count("pair_coeff") == 1


@pytest.mark.lammps
@pytest.mark.parametrize("law", TOUCHING)
def test_a_disk_spinning_on_the_floor_keeps_its_spin_on_a_frictionless_floor(law, tmp_path):
    """The grains' mu = 0.5 everywhere, the floor's 0 or 0.5: on a frictionless floor the
    disk keeps its spin exactly (no tangential force exists), on a rough one friction turns
    spin into rolling.  Both engines, the same numbers."""
    from lammpsgran.engines.orchestrator import run_scene
    from lammpsgran.rundir import iter_frames
    out = {}
    for wall_mu in (0.0, 0.5):
        for engine in ("lammps", "numpy"):
            d = tmp_path / f"{engine}-{wall_mu}"
            m = run_scene(spinning_disk(LAWS[law], wall_mu), d, engine=engine,
                          progress=False)
            assert m.status == "ok", m.message
            last = list(iter_frames(d))[-1]
            free = last.id == 1
            out[engine, wall_mu] = (float(last.omega[free][0]), float(last.v[free][0, 0]))
    for engine in ("lammps", "numpy"):
        spin, vx = out[engine, 0.0]
        assert spin == pytest.approx(OMEGA0, rel=1e-12)    # no torque at all
        assert abs(vx) < 1e-3          # it only settles onto the bumps of the floor
        spin, vx = out[engine, 0.5]
        # friction turned spin into rolling to the left: on a flat floor omega0/3, here
        # less (the ghost disks are bumps the rolling disk rides over, losing energy)
        assert 0 < spin < 0.5 * OMEGA0 and vx < -0.005
    for wall_mu in (0.0, 0.5):
        a, b = np.array(out["lammps", wall_mu]), np.array(out["numpy", wall_mu])
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(a).max())


@pytest.mark.lammps
def test_a_rough_wheel_shears_grains_that_slide_past_a_smooth_one(tmp_path):
    """The couette at the grains' mu = 0.1 for 3 s: with the wheel's disks at the grains'
    friction the wheel slips past the first layer almost completely; with walls.contact.mu =
    1.0 (a rough wheel, the experiments') it drags that layer along, >10x faster."""
    from lammpsgran.analysis.couette import CouetteProfiles
    from lammpsgran.engines.orchestrator import run_scene
    slips = {}
    for name, extra in (("smooth", []), ("rough", ["walls.contact.mu=1.0"])):
        over = ["contact.mu=0.1", "run.duration=3.0", "run.dump_every=4000",
                "particles.packing_fraction=0.80", *extra]
        m = run_scene("couette", tmp_path / name, overrides=over, progress=False)
        assert m.status == "ok", m.message
        prof = CouetteProfiles(str(tmp_path / name)).run(start=-8)   # the last 8 frames
        slips[name] = prof.results["wheel_slip"]
    # measured: 0.996 and 0.834 (the first layer at 0.4% and 17% of the wheel's speed); the
    # grains at mu = 0.1 flow past each other, so even a rough wheel drags only its first
    # layer (the study's mu = 1 everywhere gives 0.79 at this packing)
    assert slips["smooth"] > 0.98, slips
    assert slips["rough"] < 0.9, slips
    assert (1 - slips["rough"]) > 10 * (1 - slips["smooth"]), slips
