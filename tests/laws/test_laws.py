"""The contact laws as objects: each one's parameters declared once, its collision and
inversions, its 1-D model against its own force, its LAMMPS rendering, and that adding a law
needs no change outside its own file."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from lammpsgran.engines.lammps import styles
from lammpsgran.engines.lammps.plugins import PluginStatus
from lammpsgran.laws import REGISTRY, Pair, SpringDashpot, law_of, make_law, models
from lammpsgran.laws.base import ContactLaw
from lammpsgran.laws.collision import ciamarra_collision, hooke_collision
from lammpsgran.laws.hooke import Hooke

M_EFF = 9.0e-5      # kg, about two couette disks
KN = 3200.0
#: the spring-dashpot laws (they take kn and gamma_n)
LINEAR = tuple(n for n, c in REGISTRY.items() if issubclass(c, SpringDashpot))


def test_every_law_is_registered_and_round_trips():
    assert models() == ("lennard-jones", "hooke", "ciamarra", "cundall-strack",
                        "hertz-mindlin")
    for name in models():
        law = REGISTRY[name](**{k: v for k, v in REGISTRY[name].example.items()
                                if k != "material"},
                             **REGISTRY[name].example.get("material", {}))
        assert law.model == name == law.name
        back = make_law(**law.to_dict())
        assert back == law and type(back) is type(law)
        # the record holds the law's own parameters only
        assert set(law.to_dict()) == {"model", *law.recorded()}
    with pytest.raises(ValueError, match="contact.model = 'hertz'.*'hooke'"):
        make_law("hertz")
    with pytest.raises(ValueError, match="contact.epsilon.*not a parameter of 'hooke'"):
        make_law("hooke", epsilon=1.0)


def test_an_old_manifest_record_of_every_laws_parameters_still_rebuilds_the_law():
    """Manifests before 0.2.0 recorded every law's parameters in one flat record."""
    old = {"model": "hooke", "kn": 3200.0, "kt": 0.0, "gamma_n": 2000.0, "gamma_t": 8000.0,
           "mu": 0.28, "epsilon": 0.0, "sigma": 0.0, "cutoff": 0.0, "lammps_gamma_n": 0.0}
    assert law_of(old) == Hooke(kn=3200.0, gamma_n=2000.0, gamma_t=8000.0, mu=0.28)
    assert law_of({"model": "no-such"}) is None


def test_a_parameter_is_declared_once_and_the_schema_follows():
    """The laws' Param objects are the scene's keys: their checks, defaults, units and help
    (no second table of contact keys)."""
    from lammpsgran.scene import schema as S
    from lammpsgran.laws import params as P
    kn = S.field_of("contact.kn")
    assert kn.check == P.KN.check and kn.default == P.KN.default and kn.unit == "N/m"
    assert kn.doc == P.KN.help
    takes = set(kn.when[0].values)
    assert takes == {n for n, c in REGISTRY.items() if c.parameter("kn") is not None}
    assert "hertz-mindlin" not in takes and "hooke" in takes
    e = S.field_of("contact.material.youngs_modulus")
    assert e.check == P.YOUNGS_MODULUS.check
    # [walls.contact] allows the parameters a wall may override, nothing else
    assert {f.name for f in S.fields_of("walls.contact")} == {
        p.name for c in REGISTRY.values() for p in c.parameters if p.wall and p.record
        and not p.table}


def _integrate(kn, gamma, m, *, loading_only=False, literal_seed=False, steps=200_000):
    """RK4 of a head-on collision from contact at 1 m/s; returns (e, t_c).  ``literal_seed``:
    the report's Heaviside read literally -- damping on while the disks separate, pushing them
    apart (the sign the report's eq. 11 gives along n_ij)."""
    w0 = math.sqrt(kn / m)
    dt = 3 * math.pi / w0 / steps
    x, v, t = 0.0, 1.0, 0.0

    def acc(x, v):
        if literal_seed:
            damp = gamma * abs(v) if v < 0 else 0.0    # on while separating, speeds them apart
        elif loading_only:
            damp = gamma * v if v > 0 else 0.0
        else:
            damp = gamma * v
        return -kn / m * x - damp

    while True:
        k1 = (v, acc(x, v))
        k2 = (v + 0.5 * dt * k1[1], acc(x + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1]))
        k3 = (v + 0.5 * dt * k2[1], acc(x + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1]))
        k4 = (v + dt * k3[1], acc(x + dt * k3[0], v + dt * k3[1]))
        xn = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        vn = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if xn <= 0 and t > 0:
            f = x / (x - xn)
            return -(v + f * (vn - v)), t + f * dt
        x, v, t = xn, vn, t + dt


@pytest.mark.parametrize("name", LINEAR)
@pytest.mark.parametrize("gamma", [0.0, 2000.0, 6000.0])
def test_collision_matches_an_independent_integration(name, gamma):
    law = make_law(name, kn=KN, gamma_n=gamma)
    e, tc = law.collision(M_EFF)
    e_num, tc_num = _integrate(KN, gamma, M_EFF, loading_only=law.loading_only)
    assert e == pytest.approx(e_num, rel=1e-6, abs=1e-9)
    assert tc == pytest.approx(tc_num, rel=1e-6)


@pytest.mark.parametrize("name", LINEAR)
@pytest.mark.parametrize("e", [0.95, 0.5, 0.1])
def test_damping_for_restitution_inverts_the_collision(name, e):
    law = make_law(name, kn=KN)
    gamma = law.damping_for_restitution(e, M_EFF)
    assert law.replace(gamma_n=gamma).restitution(M_EFF) == pytest.approx(e, rel=1e-10)


def test_ciamarra_as_we_read_it_dissipates_and_the_literal_seed_sign_would_not():
    """Seed eq. 11 writes the damping as + m gamma |v.n| H(v.n) along n_ij: on while the disks
    separate, pushing them apart.  Integrated, that returns more energy than came in (e > 1);
    our reading (damping the approach only) dissipates and matches ciamarra_collision."""
    e_lit, _ = _integrate(KN, 1e4, M_EFF, literal_seed=True)
    assert e_lit > 1.0
    e_ours, _ = _integrate(KN, 1e4, M_EFF, loading_only=True)
    assert e_ours < 1.0
    assert e_ours == pytest.approx(ciamarra_collision(KN, 1e4, M_EFF)[0], rel=1e-6)


TYPES = styles.Types("1*2", "3*4")


def test_ciamarra_runs_in_lammps_as_the_plugin_and_falls_back_to_its_mapping():
    law = make_law("ciamarra", kn=KN, gamma_n=1e4, gamma_t=8e3, mu=0.28)
    notes = styles.style_of(law).notes(law, Pair(M_EFF))
    built = PluginStatus("gran/ciamarra", True, "/x/gran_ciamarra.so")
    lines, ran, warning = styles.render(law, None, TYPES, built, Pair(M_EFF))
    assert ran == (law, None) and not warning
    assert lines.style.split() == ["gran/ciamarra", "3200.0", "10000.0", "8000.0", "0.28"]
    assert lines.coeffs == ["* *"] and lines.plugin == "gran/ciamarra"
    failed = PluginStatus("gran/ciamarra", False, reason="no C++ compiler")
    lines, (mapped, _), warning = styles.render(law, None, TYPES, failed, Pair(M_EFF))
    assert type(mapped) is Hooke and mapped.gamma_n < law.gamma_n
    assert mapped.restitution(M_EFF) == pytest.approx(law.restitution(M_EFF), rel=1e-12)
    assert notes["ciamarra_mapping"]["restitution"] == pytest.approx(law.restitution(M_EFF))
    # the mapped contact is longer: LAMMPS's dashpot also acts while the disks part
    assert mapped.contact_time(M_EFF) > law.contact_time(M_EFF)
    assert lines.style.startswith("gran/hooke ") and "FALLBACK" in lines.comment
    assert "no C++ compiler" in warning and "+24%" in warning and "contact time" in warning
    # flat walls (fix wall/gran) know only stock styles: the mapping
    assert styles.style_of(mapped).wall_fix(mapped).startswith("hooke ")


def test_a_wall_law_renders_as_per_type_pair_coefficients():
    """[walls.contact]: the free/ghost type pairs get the walls' law, the rest the grains'."""
    law = make_law("ciamarra", kn=KN, gamma_n=1e4, gamma_t=8e3, mu=0.1)
    wall = law.replace(mu=1.0)
    ok = PluginStatus("gran/ciamarra", True)
    lines, _, _ = styles.render(law, wall, TYPES, ok)
    assert lines.coeffs == ["* *", "1*2 3*4 3200.0 10000.0 8000.0 1.0"]
    hooke = make_law("hooke", kn=KN, gamma_n=1e3, gamma_t=500.0, mu=0.1)
    plain, _, _ = styles.render(hooke, None, TYPES)
    assert plain.style.startswith("gran/hooke ") and not plain.plugin   # as before
    typed, _, _ = styles.render(hooke, hooke.replace(mu=1.0), TYPES, ok)
    assert typed.style.startswith("gran/hooke/typed ") and typed.plugin == "gran/hooke/typed"
    assert typed.coeffs[1] == "1*2 3*4 3200.0 1000.0 500.0 1.0"
    hm = make_law("hertz-mindlin", youngs_modulus=4e6, poisson_ratio=0.5, restitution=0.9,
                  mu=0.3)
    g, _, _ = styles.render(hm, hm.replace(mu=1.0), TYPES)
    assert g.style == "granular" and len(g.coeffs) == 2
    assert g.coeffs[0].startswith("* * hertz/material 4000000.0 0.9 0.5 damping "
                                  "coeff_restitution tangential mindlin NULL 1.0 0.3")
    assert g.coeffs[1].startswith("1*2 3*4 hertz/material") and " 1.0 rolling" in g.coeffs[1]
    # a resumed run's setup has no tangential stiffness nor dashpot, the friction kept
    assert all("mindlin 0.0 0.0" in c for c in g.resume_setup) and len(g.resume_setup) == 2


def test_the_collision_model_is_the_laws_own():
    """dt = "auto" integrates the law's own 1-D model: ciamarra's dashpot is off while the
    disks part, Hooke's is on in both phases."""
    x, u = np.array([1e-4, 1e-4, -1e-4]), np.array([0.1, -0.1, 0.1])
    cia = make_law("ciamarra", kn=KN, gamma_n=1e4).collision_accel(M_EFF)(x, u)
    hoo = make_law("hooke", kn=KN, gamma_n=1e4).collision_accel(M_EFF)(x, u)
    spring = -KN / M_EFF * 1e-4
    assert cia.tolist() == [spring - 1e4 * 0.1, spring, 0.0]
    assert hoo.tolist() == [spring - 1e4 * 0.1, spring + 1e4 * 0.1, 0.0]


@pytest.mark.parametrize("name", [n for n, c in REGISTRY.items() if c.touching])
def test_every_laws_1d_model_is_its_own_force(name):
    """A law's closed-form 1-D model (what dt = "auto" integrates) equals the model derived
    from its NumPy force on a head-on pair (ContactLaw.collision_accel), for every
    registered touching law: the timestep cannot be computed for one force while the
    engines integrate another."""
    cls = REGISTRY[name]
    ex = cls.example
    law = cls(**{k: v for k, v in ex.items() if k != "material"}, **ex.get("material", {}))
    pair = Pair(M_EFF, 0.002, 0.3)
    x = np.linspace(-1e-5, 3e-4, 40)
    for u in (np.full_like(x, 0.2), np.full_like(x, -0.2), np.zeros_like(x)):
        closed = law.collision_accel(pair)(x, u)
        derived = ContactLaw.collision_accel(law, pair)(x, u)
        np.testing.assert_allclose(closed, derived, rtol=1e-12, atol=1e-9)
        assert np.any(closed != 0)


def test_heavy_damping_still_rebounds_without_cancellation():
    """gamma/2 >> w0: the overdamped branch used to cancel r+ = -gamma/2 + s to zero."""
    w0 = math.sqrt(KN / M_EFF)
    for ratio in (2.0, 1e3, 1e8):
        e, tc = ciamarra_collision(KN, 2 * ratio * w0, M_EFF)
        assert 0 < e < 1 and math.isfinite(tc)
    assert hooke_collision(KN, 4 * w0, M_EFF) == (0.0, math.inf)     # both phases: sticks


def test_cundall_strack_without_friction_drops_the_history():
    law = make_law("cundall-strack", kn=KN, kt=900.0, gamma_n=100.0, gamma_t=50.0, mu=0.0)
    style = styles.style_of(law)
    lines = style.lines(law, None, TYPES)
    assert lines.style.startswith("gran/hooke ") and "history" not in lines.style
    assert not law.history and not lines.resume_setup
    keys = [c["key"] for c in style.choices(law, None)]
    assert keys == ["history", "rotation"]
    rough = law.replace(mu=0.3)
    assert style.lines(rough, None, TYPES).style.startswith("gran/hooke/history")
    assert style.choices(rough, None) == []


def test_lennard_jones_frequency_is_the_curvature_at_the_minimum():
    eps, sigma, m = 1e-6, 0.008, 1e-4
    law = make_law("lennard-jones", epsilon=eps, sigma=sigma, cutoff=2.5 * sigma)
    w, gamma = law.stability_mode(m)
    assert gamma == 0.0
    assert w**2 == pytest.approx(57.146 * eps / (sigma**2 * m), rel=1e-5)
    assert law.time_unit(m) == pytest.approx(2 * math.pi / w)
    fpair, energy = law.central_force(np.array([law.r_min**2]), energy=True)
    assert abs(fpair[0]) < 1e-9 * eps / sigma**2 and energy[0] == pytest.approx(-eps)


def readme_law_example() -> str:
    """The how-to page's (docs/howto/add-contact-law.md) ``# adding a contact law`` code
    block."""
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[2] / "docs" / "howto" / "add-contact-law.md").read_text()
    found = [b for b in re.findall(r"```python\n(.*?)```", text, re.S)
             if b.startswith("# adding a contact law")]
    assert len(found) == 1, "add-contact-law.md lacks its '# adding a contact law' example"
    return found[0]


@pytest.mark.lammps
def test_a_new_law_needs_only_its_own_file(tmp_path, cli):
    """A law added in one file -- the how-to page's worked example, run here as written: a spring
    whose dashpot gives every pair the same restitution, with a parameter no other law has
    (``contact.restitution``), and its LAMMPS rendering (pair granular) -- is a scene's
    ``contact.model`` like the others: the schema has its key (checked, in the schema page's
    rendering), ``check`` shows it and its dt, ``tradeoff`` sweeps it, both engines run it
    and agree, and the report reads it.  Nothing else changes."""
    from lammpsgran.engines.orchestrator import run_scene
    from lammpsgran.rundir import iter_frames
    from lammpsgran.scene import SceneError, load_scene, schema
    from lammpsgran.scene.schema import readme as schema_readme
    from lammpsgran.timestep.evidence.tradeoff import LAWS

    assert "restitution-spring" not in REGISTRY
    exec(compile(readme_law_example(), "add-contact-law.md", "exec"), {"__name__": "restitution_spring"})
    try:
        cls = REGISTRY["restitution-spring"]
        assert cls.__mro__[1] is ContactLaw and "restitution-spring" in tuple(LAWS)
        field = schema.field_of("contact.restitution")
        assert field is not None and field.unit == "" and "restitution-spring" in field.when[0].values
        assert "`restitution`" in schema_readme.markdown()
        with pytest.raises(SceneError, match="contact.restitution = 1.5: must be in"):
            load_scene("two-disk", ["contact.model=restitution-spring",
                                    "contact.restitution=1.5"])
        with pytest.raises(SceneError, match="'restitution-spring'"):
            load_scene("two-disk", ["contact.model=no-such-law"])
        over = ["contact.model=restitution-spring", "contact.restitution=0.6",
                "run.dump_every=200"]
        code, out, err = cli("check", "two-disk", *[a for o in over for a in ("--set", o)])
        assert code == 0, err
        assert "restitution-spring kn = 3200 N/m, restitution = 0.6" in out
        runs = {eng: run_scene("two-disk", tmp_path / eng, engine=eng, overrides=over,
                               progress=False) for eng in ("lammps", "numpy")}
        for m in runs.values():
            assert m.status == "ok", m.message
            assert m.law == {"model": "restitution-spring", "kn": 3200.0,
                                "restitution": 0.6}      # only the law's own parameters
        frames = {eng: list(iter_frames(tmp_path / eng)) for eng in runs}
        assert len(frames["lammps"]) == len(frames["numpy"]) > 3
        for a, b in zip(frames["lammps"], frames["numpy"]):
            assert np.max(np.abs(a.x - b.x)) < 1e-12
        # the disks met head-on and parted with 0.6 of the speed they came with
        first, last = frames["numpy"][0], frames["numpy"][-1]
        assert first.v[0, 0] - first.v[1, 0] == pytest.approx(0.2)        # approaching
        assert last.v[0, 0] - last.v[1, 0] == pytest.approx(-0.2 * 0.6, rel=1e-2)
        code, _, err = cli("report", str(tmp_path / "lammps"))
        assert code == 0, err
        assert "restitution-spring" in (tmp_path / "lammps" / "report.html").read_text()
    finally:
        REGISTRY.pop("restitution-spring", None)
        styles.STYLES.pop(cls, None)
        from lammpsgran.scene.schema.table import _INDEX
        _INDEX.build()
