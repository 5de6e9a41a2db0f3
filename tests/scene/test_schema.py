"""The scene schema declared once: the field table drives the dataclasses, validation, defaults,
``scene.toml`` write-back, error messages, typed replace() and the schema page's block (docs/reference/scene-schema.md)."""

from __future__ import annotations

import dataclasses
import math
import pickle
import tomllib
from pathlib import Path

import pytest

from lammpsgran.scene import (Scene, SceneError, builtin_names, load_scene, replace,
                              scene_warnings)
from lammpsgran.scene.model import Particle
from lammpsgran.scene import model as M
from lammpsgran import converters as C
from lammpsgran.scene import schema as S
from lammpsgran.scene.schema import cli as schema_cli
from lammpsgran.scene.schema import readme as R

PAGE = Path(__file__).resolve().parents[2] / "docs" / "reference" / "scene-schema.md"


# -------------------------------------------------------------- the schema page
def test_schema_page_holds_exactly_the_rendered_schema():
    """Regenerate with `python -m lammpsgran.scene --write docs/reference/scene-schema.md`."""
    block = R.readme_block(PAGE.read_text())
    assert block is not None, f"{PAGE.name} lacks {R.BEGIN} ... {R.END}"
    assert block == R.markdown()


def test_rendering_has_one_row_per_key_and_every_section():
    md = R.markdown()
    for f in S.FIELDS:
        assert f"| `{f.name}` |" in md, f.key
    for sec in S.SECTIONS:
        if sec.name:
            assert f"[{sec.name}]" in md
    assert md.count("| key | type | default | unit | allowed | meaning |") == len(S.SECTIONS)


def test_check_command_reports_a_stale_block(tmp_path, capsys):
    good = tmp_path / "README.md"
    good.write_text("intro\n" + R.markdown() + "outro\n")
    assert schema_cli.main(["--check", str(good)]) == 0
    stale = tmp_path / "stale.md"
    stale.write_text(f"intro\n{R.BEGIN}\nold\n{R.END}\n")
    assert schema_cli.main(["--check", str(stale)]) == 1
    schema_cli.main(["--write", str(stale)])
    assert R.readme_block(stale.read_text()) == R.markdown()
    assert stale.read_text().startswith("intro\n")


# ------------------------------------------------------------------------- the table
def _reals(conv):
    """Every Real converter inside ``conv`` (lists, vectors, either-or)."""
    if isinstance(conv, C.Real):
        yield conv
    for attr in ("item", "component", "number"):
        if hasattr(conv, attr):
            yield from _reals(getattr(conv, attr))


def test_every_number_has_a_finite_range():
    """Issue 9: no value that passes may overflow what is derived from it."""
    seen = 0
    for f in S.FIELDS:
        for r in _reals(f.check):
            lo = r.floor if r.floor is not None else r.lo
            assert lo is not None and r.hi is not None, f.key
            assert math.isfinite(lo) and math.isfinite(r.hi) and lo < r.hi, f.key
            seen += 1
        if isinstance(f.check, (C.Integer, C.ListOf, S.TableList)):
            assert getattr(f.check, "hi", None) is not None or getattr(f.check, "max_len", None)
    assert seen >= 30


def test_dataclasses_are_the_table():
    for sec in S.SECTIONS:
        if sec.kind in ("dict", "sparse"):
            continue
        cls = M._CLASSES.get(sec.name, Scene)
        names = [f.name for f in dataclasses.fields(cls)]
        want = [f.name for f in S.fields_of(sec.name)]
        assert [n for n in names if n in want] == [n for n in want if n in names]
        assert set(want) <= set(names), sec.name
    # the attribute names and types the package reads stay as they were
    s = load_scene("couette")
    assert isinstance(s.contact.kn, float) and isinstance(s.run.gravity, tuple)
    assert isinstance(s.particles.list, list) and s.domain.area == pytest.approx(
        math.pi * (0.15**2 - 0.05**2))
    assert s.walls.spacing_ratio == 1.0 and s.particles.mass_of(0.01) == pytest.approx(
        1200 * math.pi * 0.005**2 * 0.003)
    assert [f.name for f in dataclasses.fields(Scene)] == [
        "name", "description", "domain", "walls", "particles", "contact", "run"]


def test_scenes_pickle_and_equal_scenes_are_equal():
    s = load_scene("lj-pair")
    again = pickle.loads(pickle.dumps(s))
    assert again == s and type(again.particles.list[0]) is Particle
    err = SceneError("run.dt", -1.0, "must be > 0")
    assert str(pickle.loads(pickle.dumps(err))) == str(err)


# ------------------------------------------------------------------------- round trip
VARIANTS = [[], ["contact.mu=0.5"], ["walls.spacing=1.3"], ["run.steps=50"],
            ["particles.count=7"], ["contact.model='lennard-jones'"], ["run.dt=1e-5"],
            ["contact.material={youngs_modulus=4e6, poisson_ratio=0.45, restitution=0.8}"],
            ["particles.count=0"]]


@pytest.mark.parametrize("name", builtin_names())
def test_resolved_scene_loads_back_equal(name, tmp_path):
    for v in VARIANTS:
        try:
            s = load_scene(name, v)
        except SceneError:
            continue   # e.g. lennard-jones keys on a Hooke scene: refused, fine
        again = load_scene(s.to_dict())
        assert again == s, v
        path = tmp_path / "scene.toml"
        path.write_text(s.to_toml())
        assert load_scene(path) == s
        d = tomllib.loads(s.to_toml())
        assert ("width" in d["domain"]) == (s.domain.shape != "annulus")
        assert ("epsilon" in d["contact"]) == (s.contact.model == "lennard-jones")
        assert not ("steps" in d["run"] and "duration" in d["run"])


def test_keys_that_do_not_apply_are_left_out_and_derived_ones_filled_in():
    lj = load_scene("lj-gas").to_dict()
    assert set(lj["contact"]) == {"model", "epsilon", "sigma", "cutoff"}
    assert lj["contact"]["sigma"] == 0.008 and lj["contact"]["cutoff"] == 0.02
    mat = load_scene("box", ["contact.material={youngs_modulus=4e6, poisson_ratio=0.45, "
                             "restitution=0.8}"]).to_dict()["contact"]
    assert "kn" not in mat and "gamma_t" in mat and mat["material"]["restitution"] == 0.8
    box = load_scene("box")
    assert box.contact.kt == pytest.approx(2 / 7 * box.contact.kn)   # kt 0 -> 2/7 kn
    assert load_scene("bounce").walls.diameter == 0.01                # 0 -> mean diameter
    assert load_scene("two-disk").to_dict()["walls"] == {"kind": "none"}


# ------------------------------------------------------------------------- errors
def _base_for(f: S.Field) -> tuple[str, list[str]]:
    """A built-in scene where ``f`` applies."""
    sec = f.section
    if sec == "particles.list":
        return "bounce", []
    if sec == "contact.material":
        return "box", []
    if f.name in ("epsilon", "sigma", "cutoff"):
        return "lj-gas", []
    if f.name in ("inner_radius", "outer_radius", "inner_omega"):
        return "couette", []
    return "box", []


def _set(f: S.Field, raw: str) -> list[str]:
    if f.section == "particles.list":
        return [f"particles.list=[{{x=0.045, y=0.045, {f.name}={raw}}}]"]
    if f.section == "contact.material":
        mat = {"youngs_modulus": "4e6", "poisson_ratio": "0.4", "restitution": "0.8", f.name: raw}
        return ["contact.material={" + ", ".join(f"{k}={v}" for k, v in mat.items()) + "}"]
    return [f"{f.key}={raw}"]


NUMERIC = [f for f in S.FIELDS if any(True for _ in _reals(f.check))
           and not isinstance(f.check, C.ListOf)]


@pytest.mark.parametrize("f", NUMERIC, ids=[f.key for f in NUMERIC])
@pytest.mark.parametrize("raw", ["1e308", "-1e308", "nan", "inf", "'text'", "[1, 2, 3]"])
def test_every_number_refuses_extremes_naming_the_key(f, raw):
    base, over = _base_for(f)
    if f.name == "gravity":
        raw = f"[0, {raw}]" if raw not in ("'text'", "[1, 2, 3]") else raw
    with pytest.raises(SceneError) as exc:
        load_scene(base, over + _set(f, raw))
    assert exc.value.key.startswith(f.key.replace("particles.list", "particles.list[0]")
                                    .split("[0]")[0]), (exc.value.key, f.key)
    assert "must be" in exc.value.allowed or "not used" in exc.value.allowed


ISSUE_9 = [  # the commands of issue 9, defect 5: each is now a SceneError naming the key
    ("box", ["contact.kn=1e308"], "contact.kn"),
    ("box", ["run.duration=1e308"], "run.duration"),
    ("box", ["domain.width=1e308"], "domain.width"),
    ("box", ["particles.density=1e308"], "particles.density"),
    ("box", ["run.dt=1e308"], "run.dt"),
    ("box", ["run.gravity=[0,-1e308]"], "run.gravity[1]"),
    ("box", ["particles.speed=1e308"], "particles.speed"),
    ("box", ["particles.count=10000000", "domain.width=100.0", "domain.height=100.0"],
     "particles.count"),
    # derived quantities that would overflow
    ("box", ["domain.width=1e4", "domain.height=1e4", "particles.count=10",
             "walls.diameter=1e-5"], "walls.diameter"),
    ("box", ["domain.width=1e3", "domain.height=1e3", "walls.diameter=1.0",
             "particles.diameters=[1e-4]", "particles.fractions=[1.0]"],
     "particles.packing_fraction"),
    ("box", ["run.dt=1e-12", "run.duration=1.0"], "run.duration"),
    ("couette", ["walls.inner_omega=1e4", "domain.inner_radius=5.0", "domain.outer_radius=6.0"],
     "walls.inner_omega"),
    ("lj-gas", ["contact.cutoff=0.5"], "contact.cutoff"),
    ("box", ["run.gravity=[9000, 9000]"], "run.gravity"),
    ("box", ["name='two\nlines'"], "name"),
    ("box", ["description='ends in &'"], "description"),
    ("box", [f"particles.seed={2**64}"], "particles.seed"),
    ("box", ["contact.kn=1" + "0" * 5000], "contact.kn"),
]


@pytest.mark.parametrize("scene,over,key", ISSUE_9,
                         ids=[c[2] + ":" + c[1][0][:30] for c in ISSUE_9])
def test_extreme_and_overflowing_values_are_scene_errors(scene, over, key):
    with pytest.raises(SceneError) as exc:
        load_scene(scene, over)
    assert exc.value.key == key, str(exc.value)
    assert len(str(exc.value)) < 600     # a one-line message, even for a 5000-digit value


def test_messages_name_key_value_and_range():
    with pytest.raises(SceneError) as exc:
        load_scene("box", ["contact.kn=2e12"])
    assert str(exc.value) == "contact.kn = 2000000000000.0: must be > 0 (from 0.001 to 1e12 N/m)"
    with pytest.raises(SceneError) as exc:
        load_scene("box", ["particles.densty=1"])
    assert "did you mean 'density'?" in str(exc.value)
    with pytest.raises(SceneError) as exc:
        load_scene("box", ["run.dt=2.0"])
    assert 'must be > 0 (from 1e-12 to 1.0 s) or "auto"' in str(exc.value)
    with pytest.raises(SceneError) as exc:
        load_scene("lj-gas", ["contact.mu=0.1"])
    assert exc.value.allowed == ("not used by model = 'lennard-jones' (it takes epsilon, sigma, "
                                 "cutoff)")


def test_dt_given_bounds_the_steps_and_check_run_length_bounds_auto():
    s = load_scene("box", ["run.dt=1e-6", "run.duration=2000.0"])
    assert S.check_run_length(s, 1e-6) == 2_000_000_000
    with pytest.raises(SceneError) as exc:
        S.check_run_length(load_scene("box", ["run.duration=1e4"]), 1e-6)
    assert exc.value.key == "run.duration" and "2147483647" in exc.value.allowed


def test_minus_zero_is_zero_so_equal_scenes_give_equal_decks():
    a = load_scene("bounce", ["run.gravity=[-0.0, -9.81]"])
    assert math.copysign(1, a.run.gravity[0]) == 1.0 and a == load_scene("bounce")


# ------------------------------------------------------------------------- replace
def test_replace_is_typed_validated_and_leaves_the_original():
    s = load_scene("box")
    t = replace(s, {"contact.mu": 0.5, "run.dt": 1e-5})
    assert (t.contact.mu, t.run.dt) == (0.5, 1e-5) and (s.contact.mu, s.run.dt) == (0.28, "auto")
    assert t == load_scene("box", ["contact.mu=0.5", "run.dt=1e-5"])
    assert s.replace(**{"run.steps": 100}).run.duration == 0        # steps replaces duration
    with pytest.raises(SceneError) as exc:
        replace(s, {"run.steps": 1.5})
    assert exc.value.key == "run.steps" and "whole number" in exc.value.allowed
    with pytest.raises(SceneError) as exc:
        replace(s, {"contact.friction": 0.5})
    assert exc.value.key == "contact.friction" and "unknown key" in exc.value.allowed
    with pytest.raises(SceneError):
        replace(s, {"run.dt": float("nan")})


def test_replace_keeps_derived_defaults_derived():
    """kt was 2/7 kn because it was not given: it follows kn, as --set on the file would."""
    s = load_scene("box")
    t = replace(s, {"contact.kn": 7000.0})
    assert t.contact.kt == pytest.approx(2 / 7 * 7000.0)
    explicit = replace(load_scene("box", ["contact.kt=500"]), {"contact.kn": 7000.0})
    assert explicit.contact.kt == 500.0
    lj = replace(load_scene("lj-gas"), {"particles.diameters": [0.01]})
    assert lj.contact.sigma == 0.01 and lj.contact.cutoff == 0.02   # cutoff was given


def test_replace_sections_lists_and_hand_edited_scenes():
    s = load_scene("two-disk")
    t = replace(s, contact={"model": "lennard-jones", "epsilon": 1e-4})
    assert t.contact.model == "lennard-jones" and t.contact.kn == 0.0
    moved = replace(s, {"particles.list": [Particle(x=0.03, y=0.05, vx=0.2),
                                           {"x": 0.07, "y": 0.05}]})
    assert [q.x for q in moved.particles.list] == [0.03, 0.07]
    assert moved.particles.list[1].diameter == 0.01
    s.run.gravity = (0.0, -1.0)          # edited by hand: replace starts from the edit
    assert replace(s, {"contact.mu": 0.1}).run.gravity == (0.0, -1.0)


# ------------------------------------------------------------------------- warnings
def test_builtin_scenes_have_no_warnings():
    for name in builtin_names():
        assert scene_warnings(load_scene(name)) == [], name


@pytest.mark.parametrize("over,words", [
    (["particles.count=0"], "no free disks"),
    (["particles.packing_fraction=1e-9"], "no free disks"),
    (["particles.list=[{x=0.045, y=0.045, fixed=true}]"], "no free disks"),
    (["particles.list=[{x=0.045, y=0.045}, {x=0.052, y=0.045}]"], "start overlapping"),
    (["domain.shape='open'", "walls.kind='none'"], "fall out"),
    (["particles.count=200000", "domain.width=10.0", "domain.height=10.0",
      "particles.diameters=[0.01]"], "min before the run starts"),
])
def test_warnings_say_what_is_probably_unintended(over, words):
    ws = scene_warnings(load_scene("bounce", over))
    assert any(words in w for w in ws), ws
