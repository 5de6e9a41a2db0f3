"""Decks: golden files for the built-in scenes, and "model no more than a scene needs"."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from lammpsgran.engines.lammps.deck import render
from lammpsgran.plan import make_plan
from lammpsgran.scene.model import builtin_names, load_scene

GOLDEN = Path(__file__).resolve().parents[3] / "reference" / "decks"


def deck(name, *over):
    return render(make_plan(load_scene(name, list(over))))


def _golden():
    import importlib.util
    spec = importlib.util.spec_from_file_location("regenerate", GOLDEN / "regenerate.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", builtin_names())
def test_deck_and_data_match_golden(name, monkeypatch):
    """A change to any deck is deliberate: rerun reference/decks/regenerate.py and commit.
    Compared structurally, numbers to a relative 1e-6 (regenerate.REL_TOL): the packing's
    last digits depend on the installed NumPy, the deck's words and lines do not."""
    monkeypatch.setenv("LAMMPSGRAN_CACHE", "off")   # a fresh packing, not a cached one
    gold = _golden()
    text, data = gold.render_all(name)
    assert gold.compare(text, (GOLDEN / f"{name}.lammps").read_text()) == []
    assert gold.compare(data, (GOLDEN / f"{name}.data").read_text()) == []


def test_golden_comparison_catches_real_differences():
    gold = _golden()
    assert gold.compare("a 1.0 b\n", "a 1.0000001 b\n") == []
    assert gold.compare("a 1.0 b\n", "a 1.001 b\n") != []
    assert gold.compare("a 1.0 b\n", "a 1.0 c\n") != []
    assert gold.compare("a\nb\n", "a\n") != []


def commands(text):
    return [l.split()[0] for l in text.splitlines() if l.strip() and not l.startswith("#")]


def test_lennard_jones_deck_has_no_sphere_or_rotation_or_gravity():
    d = deck("lj-gas")
    code = "\n".join(l for l in d.splitlines() if not l.startswith("#"))
    assert "atom_style      atomic" in d and "sphere" not in code
    assert "nve/sphere" not in d and "fix             integrate free nve" in d
    assert "gravity" not in " ".join(l for l in d.splitlines() if not l.startswith("#"))
    assert "comm_modify" not in d and "freeze" not in d


def test_hooke_has_no_history_and_cundall_strack_has():
    assert "gran/hooke/history" not in deck("bounce")
    assert "pair_style      gran/hooke/history" in deck("box")
    couette = deck("couette")                                   # ciamarra: our plugin
    assert "pair_style      gran/ciamarra " in couette and "history" not in couette
    assert re.search(r"^plugin\s+load\s+\S+/gran_ciamarra\.so$", couette, re.M)


def test_gravity_fix_only_with_gravity():
    assert "fix             gravity free gravity 9.81 vector 0.0 -1.0 0.0" in deck("bounce")
    assert not re.search(r"^fix\s+gravity", deck("bounce", "run.gravity=[0,0]"), re.M)


def test_wheel_only_when_it_turns_and_freeze_only_with_walls():
    assert "move rotate" in deck("couette")
    still = deck("couette", "walls.inner_omega=0")
    assert "move rotate" not in still and "wheel" not in commands(still)
    assert "freeze" not in deck("two-disk")


def test_neighbour_skin_from_the_real_cutoff():
    lj = deck("lj-gas", "contact.cutoff=0.03")
    assert "pair_style      lj/cut 0.03" in lj and "neighbor        0.003 bin" in lj
    gran = deck("box")
    assert "neighbor        0.00185 bin" in gran        # a quarter of the smallest diameter


def test_masses_are_areal_not_spherical():
    """LAMMPS's `set density` would give 4/3 pi r^3 rho; the deck sets m = rho pi r^2 t."""
    s = load_scene("bounce")
    m = s.particles.density * 3.141592653589793 * 0.005**2 * s.particles.thickness
    assert f"set             type 1 mass {m!r}" in deck("bounce")


def hide_compiler(monkeypatch, tmp_path):
    """A machine without a C++ compiler and with an empty plugin cache."""
    monkeypatch.setenv("LAMMPSGRAN_PLUGINS", str(tmp_path / "plugins"))
    monkeypatch.setenv("PATH", str(tmp_path / "no-compiler-here"))
    monkeypatch.delenv("CXX", raising=False)


def test_ciamarra_falls_back_to_its_mapping_without_a_compiler(monkeypatch, tmp_path):
    hide_compiler(monkeypatch, tmp_path)
    plan = make_plan(load_scene("couette"))
    d = render(plan)
    # the mapping the fallback runs is the manifest's (the deck's rendering records it)
    mapping = plan.notes["ciamarra_mapping"]
    assert mapping["hooke_gamma_n"] < 2 * (3200 / mapping["reference_m_eff"]) ** 0.5
    assert mapping["reference_m_eff"] == plan.reference.m_eff
    assert "pair_style      gran/hooke " in d and "plugin" not in commands(d)
    assert f"{mapping['hooke_gamma_n']!r}" in d and "same restitution" in d
    assert "FALLBACK" in d and "no C++ compiler" in d
    status = plan.notes["lammps_plugin"]
    assert status["available"] is False and "no C++ compiler" in status["reason"]
    assert "contact time 0.5514 ms instead of 0.4435 ms (+24%)" in status["warning"]
    # the dt does not depend on the machine: the exact law's, finer than the mapping needs
    assert plan.dt == make_plan(load_scene("couette")).dt


def test_cheaper_form_where_the_physics_is_the_same():
    """Cundall-Strack with mu = 0 has no tangential force: gran/hooke and no rotation."""
    d = deck("box", "contact.mu=0")
    assert "gran/hooke/history" not in d and "pair_style      gran/hooke " in d
    assert "fix             integrate free nve\n" in d and "nve/sphere disc" not in d
    plan = make_plan(load_scene("box", ["contact.mu=0"]))
    from lammpsgran.engines.lammps.deck import choices
    assert {c["key"] for c in choices(plan)} == {"history", "rotation"}
    # with friction both stay: the physics needs them
    assert choices(make_plan(load_scene("box"))) == []
    assert "nve/sphere disc" in deck("box")


def test_flat_wall_variant_replaces_ghost_disks():
    plan = make_plan(load_scene("box"))
    d = render(plan, flat_walls=True)
    assert "wall/gran hooke/history" in d and "xplane 0.0 0.2" in d and "freeze" not in d
    n_free = int(plan.system.free.sum())
    assert d.count("create_atoms") == n_free     # self-contained: no atoms.data describes it


def test_atoms_come_from_one_read_data_command():
    """O(1) setup commands: the default deck reads atoms.data, --inline writes one
    create_atoms per disk; both carry the same atoms and velocities."""
    from lammpsgran.engines.lammps.deck import atoms_data
    plan = make_plan(load_scene("box"))
    d = render(plan)
    assert "read_data       atoms.data" in d
    assert "create_atoms" not in commands(d) and "set             atom" not in d
    inline = render(plan, inline_atoms=True)
    assert inline.count("create_atoms    ") == plan.system.n and "read_data" not in inline
    data = atoms_data(plan).splitlines()
    assert f"{plan.system.n} atoms" in data and "Atoms # sphere" in data
    atoms = data[data.index("Atoms # sphere") + 2:data.index("Velocities") - 1]
    assert len(atoms) == plan.system.n
    first = atoms[0].split()
    assert float(first[4]) == plan.system.x[0, 0] and float(first[5]) == plan.system.x[0, 1]
    vel = data[data.index("Velocities") + 2:]
    assert len(vel) == plan.system.n and float(vel[0].split()[1]) == plan.system.v[0, 0]


def test_dump_lines_follow_run_dump():
    d = deck("couette", "run.dump.compress=gzip", "run.dump.precision=8",
             'run.dump.columns=["id","type","x","y","z","vx","vy","omegaz"]')
    assert "dump            traj all custom/gz 30 traj.dump.gz id type x y z vx vy omegaz\n" in d \
        or re.search(r"dump\s+traj all custom/gz \d+ traj\.dump\.gz id type x y z vx vy omegaz$", d, re.M)
    assert "format float %.7e" in d and "local/gz" in d and "contacts.dump.gz" in d
    lj = deck("lj-gas", 'run.dump.columns=["id","type","x","y","z","radius"]')
    assert "v_radius" in lj and "v_omegaz" not in lj and "variable        omegaz" not in lj
