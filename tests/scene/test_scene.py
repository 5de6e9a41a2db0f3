"""Validation: every bad value of the scene schema is refused before any simulation starts,
with exit status 2 and a message naming the key, the value and what is allowed."""

from __future__ import annotations

import math

import pytest

from lammpsgran.setup.packing import build_system
from lammpsgran.scene.model import SceneError, load_scene

# (scene, overrides, key the message must name, words the message must contain)
INVALID = [
    ("box", ["domain.width=-0.1"], "domain.width", "must be > 0"),
    ("box", ["domain.height=0"], "domain.height", "must be > 0"),
    ("box", ["domain.shape='hexagon'"], "domain.shape", "'box', 'annulus', 'open'"),
    ("couette", ["domain.outer_radius=0.04"], "domain.outer_radius", "must be > domain.inner_radius"),
    ("couette", ["domain.inner_radius=-1"], "domain.inner_radius", "must be > 0"),
    ("box", ["domain.inner_radius=0.1"], "domain.inner_radius", "not used by shape"),
    ("couette", ["domain.width=0.1"], "domain.width", "not used by shape"),
    ("box", ["domain.depth=1"], "domain.depth", "unknown key"),
    ("box", ["colour='red'"], "colour", "unknown key"),
    ("box", ["walls.kind='glass'"], "walls.kind", "'ghost', 'none'"),
    ("box", ["walls.spacing='loose'"], "walls.spacing", "'gap', 'tangent', 'overlap'"),
    ("box", ["walls.spacing=0"], "walls.spacing", "must be in [0.05, 10.0]"),
    ("box", ["walls.diameter=-0.01"], "walls.diameter", "must be >= 0"),
    ("box", ["walls.inner_omega=1.0"], "walls.inner_omega", "only an annulus"),
    ("two-disk", ["walls.kind='ghost'"], "walls.kind", "'open' has no walls"),
    ("couette", ["walls.kind='none'"], "walls.kind", "needs its ghost-disk rings"),
    ("box", ["particles.packing_fraction=0.95"], "particles.packing_fraction", "must be in (0, 0.9"),
    ("box", ["particles.packing_fraction=-0.2"], "particles.packing_fraction", "must be in (0, 0.9"),
    ("box", ["particles.fractions=[0.5, 0.6]"], "particles.fractions", "must sum to 1"),
    ("box", ["particles.fractions=[1.0]"], "particles.fractions", "one fraction per diameter"),
    ("box", ["particles.diameters=[0.01, -0.01]"], "particles.diameters[1]", "must be > 0"),
    ("box", ["particles.diameters=[]"], "particles.diameters", "non-empty list"),
    ("box", ["particles.density=0"], "particles.density", "must be > 0"),
    ("box", ["particles.thickness=-1"], "particles.thickness", "must be > 0"),
    ("box", ["particles.speed=-1"], "particles.speed", "must be >= 0"),
    ("box", ["particles.seed=1.5"], "particles.seed", "whole number"),
    ("lj-gas", ["particles.count=-3"], "particles.count", "whole number >= 0"),
    ("lj-gas", ["particles.count=5000"], "particles.count", "no packing exceeds"),
    ("bounce", ["particles.list=[{x=0.5, y=0.05}]"], "particles.list[0]", "outside the domain"),
    ("bounce", ["particles.list=[{x=0.04}]"], "particles.list[0].y", "is required"),
    ("bounce", ["particles.list=[{x=0.04, y=0.04, spin=1}]"], "particles.list[0].spin", "unknown key"),
    ("bounce", ["particles.list=[{x=0.04, y=0.04, fixed=1}]"], "particles.list[0].fixed", "true or false"),
    ("bounce", ["particles.list=[{x='a', y=0.04}]"], "particles.list[0].x", "must be a number"),
    ("box", ["contact.model='hertz'"], "contact.model", "'lennard-jones', 'hooke', 'ciamarra', 'cundall-strack'"),
    ("box", ["contact.kn=0"], "contact.kn", "must be > 0"),
    ("box", ["contact.mu=-0.1"], "contact.mu", "must be >= 0"),
    ("box", ["contact.gamma_n='fast'"], "contact.gamma_n", "must be a number"),
    ("box", ["contact.epsilon=1e-4"], "contact.epsilon", "not used by model = 'cundall-strack'"),
    ("lj-gas", ["contact.kn=100"], "contact.kn", "not used by model = 'lennard-jones'"),
    ("lj-gas", ["contact.sigma=0"], "contact.sigma", "must be > 0"),
    ("lj-gas", ["contact.cutoff=0.001"], "contact.cutoff", "must exceed"),
    ("box", ["contact.material={youngs_modulus=4e6, poisson_ratio=0.6, restitution=0.5}"],
     "contact.material.poisson_ratio", "must be in (-1, 0.5]"),
    ("box", ["contact.material={youngs_modulus=4e6, poisson_ratio=0.4}"],
     "contact.material.restitution", "is required"),
    ("box", ["run.dt=0"], "run.dt", "must be > 0"),
    ("box", ["run.dt=-1e-5"], "run.dt", "must be > 0"),
    ("box", ["run.dt='fast'"], "run.dt", "or \"auto\""),
    ("box", ["run.steps=0"], "run.steps", "whole number >= 1"),
    ("box", ["run.duration=-1"], "run.duration", "must be > 0"),
    ("box", ["run.dump_every=-5"], "run.dump_every", "whole number >= 0"),
    ("box", ["run.gravity=[0, -9.81, 0]"], "run.gravity", "two numbers"),
    ("box", ["run.accuracy=2"], "run.accuracy", "must be in [1e-4, 1]"),
    ("box", ["run.speed=2"], "run.speed", "unknown key"),
    ("nonexistent-scene", [], "SCENE", "built-in scenes: bounce"),
    ("box", ["noequals"], "--set", "KEY=VALUE"),
]


@pytest.mark.parametrize("scene,overrides,key,words", INVALID,
                         ids=[f"{c[2]}:{c[1][0] if c[1] else ''}" for c in INVALID])
def test_invalid_input_exits_2_naming_key_and_value(cli, tmp_path, scene, overrides, key, words):
    args = ["run", scene, "--out", tmp_path / "r", "--quiet"]
    for o in overrides:
        args += ["--set", o]
    code, out, err = cli(*args)
    assert code == 2, err
    assert key in err and words in err, err
    assert not (tmp_path / "r" / "traj.dump").exists()   # refused before any simulation


@pytest.mark.parametrize("section,extra,key,words", [
    ("run", {"steps": 100, "duration": 0.1}, "run.duration", "not both"),
    ("particles", {"count": 10, "packing_fraction": 0.5}, "particles.packing_fraction",
     "give only one of count, packing_fraction, list (also got count)"),
])
def test_exclusive_keys_in_one_file(cli, tmp_path, section, extra, key, words):
    import tomli_w
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps({"name": "s", section: extra}))
    code, _, err = cli("deck", path)
    assert code == 2 and key in err and words in err, err


def test_override_replaces_the_alternative_key():
    s = load_scene("box", ["run.steps=123", "particles.count=7"])
    assert s.run.steps == 123 and s.run.duration == 0
    assert s.particles.count == 7 and s.particles.packing_fraction == 0


def test_scene_error_carries_key_value_allowed():
    with pytest.raises(SceneError) as exc:
        load_scene("box", ["particles.density=-3"])
    assert exc.value.key == "particles.density" and exc.value.value == -3
    assert "must be > 0" in exc.value.allowed


def test_unreachable_packing_fraction_is_a_clear_error():
    with pytest.raises(SceneError) as exc:
        build_system(load_scene("couette", ["particles.packing_fraction=0.88"]))
    assert exc.value.key == "particles.packing_fraction"
    assert "out of reach" in str(exc.value)


def test_toml_file_and_bad_toml(cli, tmp_path):
    good = tmp_path / "mine.toml"
    good.write_text('name = "mine"\n[domain]\nshape = "box"\nwidth = 0.05\nheight = 0.05\n'
                    '[particles]\ncount = 3\ndiameters = [0.01]\n[run]\nsteps = 10\n')
    scene = load_scene(good)
    assert scene.name == "mine" and scene.particles.count == 3
    bad = tmp_path / "bad.toml"
    bad.write_text("[domain\nshape=")
    code, _, err = cli("deck", bad)
    assert code == 2 and "is not valid TOML" in err
    code, _, err = cli("deck", tmp_path / "missing.toml")
    assert code == 2 and "file not found" in err


def test_resolved_scene_round_trips(tmp_path):
    """scene.toml holds every default filled in and loads back to the same scene."""
    s = load_scene("couette", ["contact.mu=0.5", "walls.spacing=overlap"])
    again = load_scene(s.to_dict())
    assert again == s
    assert again.contact.mu == 0.5 and again.walls.spacing == "overlap"
    # kt is cundall-strack's alone (ciamarra has no tangential spring): not in scene.toml
    assert again.contact.kt == 0.0 and "kt" not in s.to_dict()["contact"]
    box = load_scene("box", ["contact.mu=0.5"])        # cundall-strack: kt = 0 means 2/7 kn
    assert load_scene(box.to_dict()).contact.kt == pytest.approx(2 / 7 * box.contact.kn)


@pytest.mark.parametrize("shape,extra", [("box", []), ("annulus", [])])
@pytest.mark.parametrize("diameters,fractions", [([0.008], [1.0]), ([0.0074, 0.0089], [0.5, 0.5])])
def test_packing_reaches_082_with_small_overlaps(shape, extra, diameters, fractions):
    base = "couette" if shape == "annulus" else "box"
    s = load_scene(base, ["particles.packing_fraction=0.82", f"particles.diameters={diameters}",
                          f"particles.fractions={fractions}"])
    sysm = build_system(s)
    free = sysm.free
    x, r = sysm.x[free], sysm.radius[free]
    phi = float((math.pi * r**2).sum() / s.domain.area)
    assert phi == pytest.approx(0.82, abs=0.005)
    from scipy.spatial import cKDTree
    pairs = cKDTree(sysm.x).query_pairs(2 * sysm.radius.max(), output_type="ndarray")
    i, j = pairs.T
    keep = free[i] | free[j]
    ov = sysm.radius[i] + sysm.radius[j] - np_dist(sysm.x[i], sysm.x[j])
    assert ov[keep].max() < 0.01 * 2 * r.min()


def np_dist(a, b):
    import numpy as np
    return np.hypot(*(a - b).T)
