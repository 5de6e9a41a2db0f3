"""Timestep stability (lammpsgran.analysis.stability) with real LAMMPS and the NumPy engine.

Tests check sides, not exact thresholds: well inside the bound a run stays stable, well past
it the instability is detected; the seed report's bound (1/w) is a factor 2 too strict."""

from __future__ import annotations

import json
import math

import pytest

from lammpsgran.laws.lennard_jones import lj_force, lj_stiffness
from lammpsgran.analysis import stability as A
from lammpsgran.timestep.evidence import stability as S
from lammpsgran.analysis import NotComputedError
from lammpsgran.plan import make_plan
from lammpsgran.scene.model import load_scene


ENGINES = [pytest.param("lammps", marks=pytest.mark.lammps), "numpy"]   # the NumPy cases run in make test-fast


def bound(name, engine="lammps"):
    return S.bound_for(make_plan(load_scene(name, ["run.dt=1.0"])), engine)


def case(name, factor, tmp_path, engine, b=None):
    b = b or bound(name, engine).dt
    c, _ = S.run_case(load_scene(name), factor * b, tmp_path / f"{engine}-{factor}",
                      engine=engine)
    return c


# ------------------------------------------------------------------------- the bounds
@pytest.mark.parametrize("gamma", [0.0, 300.0, 1000.0, 5000.0])
def test_verlet_bound_is_where_the_map_turns_unstable(gamma):
    """Jury: w^2 h^2 + 2 gamma h < 4.  Just below h_max the map's spectral radius is <= 1,
    just above > 1; damping lowers the bound below 2/w."""
    w = 3364.0
    h = S.verlet_bound(w, gamma)
    assert w * w * h * h + 2 * gamma * h == pytest.approx(4.0)
    assert S.verlet_amplification(w, gamma, 0.999 * h) <= 1.0 + 1e-12
    assert S.verlet_amplification(w, gamma, 1.001 * h) > 1.0
    assert h <= 2.0 / w + 1e-15 and (gamma == 0.0 or h < 2.0 / w)


def test_seed_linearisation_and_its_slips():
    """C |Phi'(d)| = U''(d)/m (the report's Phi' is right), so its bound is 1/w -- half of
    velocity Verlet's 2/w.  Its printed Phi is not x''/C; the correct Phi is; its expansion
    constant should be 14 s^6/d^13 - 4/d^7."""
    eps, s, m = 1e-4, 0.008, 1.8095573684677208e-4
    c = 48 * eps * s**6 / m
    for d in (0.9 * s, 2 ** (1 / 6) * s, 1.1 * s):
        assert c * abs(S.seed_phi_prime(d, s)) == pytest.approx(lj_stiffness(d, eps, s) / m,
                                                                rel=1e-12)
        assert c * S.correct_phi(d, s) == pytest.approx(lj_force(d, eps, s) / m, rel=1e-12)
        assert c * S.seed_phi(d, s) != pytest.approx(lj_force(d, eps, s) / m, rel=1e-3)
        const = S.correct_phi(d, s) - d * S.seed_phi_prime(d, s)
        assert const == pytest.approx(14 * s**6 / d**13 - 4 / d**7, rel=1e-12)
        assert const != pytest.approx(14 * s**6 / d**14 - 4 / d**7, rel=1e-3)
    r_min = 2 ** (1 / 6) * s
    assert lj_stiffness(r_min, eps, s) == pytest.approx(72 * eps / r_min**2)
    assert lj_stiffness(r_min, eps, s) == pytest.approx(57.146 * eps / s**2, rel=1e-5)
    b = bound("lj-pair")
    assert b.seed_dt == pytest.approx(1 / b.w) and b.dt == pytest.approx(2 / b.w)
    assert b.w == pytest.approx(math.sqrt(57.14643787 * eps / (s * s * m)), rel=1e-9)


# ------------------------------------------------------------------- sides of the bound
@pytest.mark.parametrize("engine", ENGINES)
def test_lj_pair_sides(tmp_path, engine):
    """lj-pair: 0.05 x bound is stable (energy error (w h)^2/4 = 0.25%), 0.5 x is not unstable
    (though inaccurate), 1.5 x is detected as unstable; and 1.2 x the *seed's* bound (0.6 x
    ours), where the report would have us expect trouble, is not unstable."""
    assert case("lj-pair", 0.05, tmp_path, engine).cls == "stable"
    half = case("lj-pair", 0.5, tmp_path, engine)
    assert half.cls == "inaccurate" and half.energy_error < 0.5
    assert case("lj-pair", 0.6, tmp_path, engine).cls != "unstable"
    assert case("lj-pair", 1.5, tmp_path, engine).cls == "unstable"


@pytest.mark.parametrize("engine", ENGINES)
def test_resting_disk_sides_and_damping(tmp_path, engine):
    """rest (a lasting Hooke contact on a frozen floor disk, m_eff = m): 0.9 x the damped bound
    is not unstable; 1.1 x is, although it is still below the undamped 2/w (the damping at
    the half-step velocity lowers the bound) and 1.9 x the seed's 1/w."""
    b = bound("rest", engine)
    assert b.m_eff == pytest.approx(load_scene("rest").particles.mass_of(0.01))
    assert 1.1 * b.dt < 2 / b.w
    assert case("rest", 0.2, tmp_path, engine).cls == "stable"
    assert case("rest", 0.9, tmp_path, engine).cls != "unstable"
    assert case("rest", 1.1, tmp_path, engine).cls == "unstable"


def test_sweep_brackets_the_bound_not_the_seeds(tmp_path):
    """The bisected threshold of the resting disk is close to our bound and well above the
    report's; a result read before compute says what to call."""
    sweep = S.StabilitySweep()
    with pytest.raises(NotComputedError, match="compute"):
        sweep.measured_dt_max
    sweep.compute("rest", engine="numpy", n=5, duration=0.05, out=tmp_path)
    b = sweep.bound
    assert 1.5 * b.seed_dt < sweep.measured_dt_max < 1.05 * b.dt
    classes = [c.cls for c in sweep.cases]
    assert classes[0] == "stable" and classes[-1] == "unstable"
    assert (tmp_path / "case-000" / "manifest.json").exists()


# ------------------------------------------------------------------------------ CLI
def test_cli_json_shape(cli):
    code, out, _ = cli("stability", "lj-pair", "--engine", "numpy", "--cases", "4", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("measured_dt_max", "bound_dt", "seed_bound_dt", "cases"):
        assert key in d
    assert d["bound_dt"] == pytest.approx(2 * d["seed_bound_dt"])
    assert len(d["cases"]) >= 4
    for c in d["cases"]:
        assert {"dt", "class", "reason", "energy_error"} <= set(c)
        assert c["class"] in A.CLASSES
    assert d["cases"] == sorted(d["cases"], key=lambda c: c["dt"])


@pytest.mark.lammps
def test_cli_table(cli):
    code, out, _ = cli("stability", "rest", "--cases", "3", "--duration", "0.02")
    assert code == 0
    assert "seed report's bound" in out and "measured dt_max" in out


@pytest.mark.parametrize("args, flag", [
    (["--dt-min", "0"], "--dt-min"),
    (["--dt-max=-1e-4"], "--dt-max"),
    (["--dt-min", "1e-3", "--dt-max", "1e-4"], "--dt-min"),
    (["--cases", "1"], "--cases"),
    (["--duration", "0"], "--duration"),
    (["--set", "run.accuracy=2"], "run.accuracy"),
])
def test_cli_bad_input_exits_2(cli, args, flag):
    code, _, err = cli("stability", "lj-pair", *args)
    assert code == 2
    assert flag in err and ("must" in err)


# ---------------------------------------------------------------- failure demonstrations
@pytest.mark.parametrize("engine", ENGINES)
def test_lj_disks_pass_through_each_other_at_large_dt(tmp_path, engine):
    """Seed 2.4: at 10 m/s with a small dt the disks turn round 0.72 sigma apart; with a dt
    whose relative step (3.75 sigma) is larger than the gap, they jump past each other."""
    ok = S.lj_head_on(10.0, 1e-5, tmp_path / "small", engine=engine)
    assert ok["status"] == "ok" and not ok["swapped"] and ok["min_separation"] > 0.7
    big = S.lj_head_on(10.0, 1.5e-3, tmp_path / "big", engine=engine)
    assert big["swapped"]


@pytest.mark.lammps
def test_forces_go_to_infinity_after_deep_overlap(tmp_path):
    """Seed 2.1: the same collision with growing dt lands the disks ever deeper inside each
    other: the peak force grows by orders of magnitude, then the run blows up."""
    peaks = {dt: S.lj_head_on(10.0, dt, tmp_path / f"{dt}") for dt in (1e-5, 3e-4, 1e-3)}
    assert peaks[1e-5]["status"] == "ok" and peaks[1e-5]["peak_force"] < 50
    assert peaks[3e-4]["peak_force"] > 1e3 * peaks[1e-5]["peak_force"]
    assert peaks[1e-3]["peak_force"] > 1e10 * peaks[1e-5]["peak_force"]
    assert peaks[1e-3]["status"] == "unstable"
    np_run = S.lj_head_on(10.0, 1e-3, tmp_path / "numpy", engine="numpy")
    assert np_run["status"] == "unstable"


SHAKE = ["particles.speed=10", "run.gravity=[0,0]", "contact.model='hooke'",
         "particles.packing_fraction=0.3", "run.dump_every=20", "domain.width=0.08",
         "domain.height=0.08", "run.duration=0.05"]


@pytest.mark.parametrize("engine", ENGINES)
def test_gap_walls_let_disks_escape(tmp_path, engine):
    """Seed 2.3.2: 36 disks shaken; at 15 m/s `gap` walls let one out (seen beyond the wall
    line before LAMMPS or the NumPy engine loses it; measured for seeds 1-5, every one
    leaks), at 10 m/s `tangent` walls hold them all.  (At 10 m/s a gap-walled box leaks for
    some random packings only: the holes are 0.75 wall diameters, so a disk must hit one
    nearly square on.)"""
    import lammpsgran
    gap = lammpsgran.run("box", tmp_path / "gap", engine=engine, progress=False,
                         overrides=SHAKE + ["walls.spacing='gap'", "particles.speed=15"])
    esc = A.escapes(tmp_path / "gap")
    assert gap.status == "unstable" and esc["escaped"].max() >= 1
    assert esc["first_step"] <= gap.steps_done
    closed = lammpsgran.run("box", tmp_path / "tangent", engine=engine, progress=False,
                            overrides=SHAKE + ["walls.spacing='tangent'"])
    assert closed.status == "ok" and A.escapes(tmp_path / "tangent")["escaped"].max() == 0
