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


@pytest.mark.parametrize("name", builtin_names())
def test_deck_matches_golden(name):
    """A change to any deck is deliberate: rerun reference/decks/regenerate.py and commit."""
    assert deck(name) == (GOLDEN / f"{name}.lammps").read_text()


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
    assert "pair_style      gran/hooke " in deck("couette")      # ciamarra, mapped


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


def test_ciamarra_mapping_is_written_in_the_deck_and_manifest_notes():
    plan = make_plan(load_scene("couette"))
    mapping = plan.notes["ciamarra_mapping"]
    assert mapping["hooke_gamma_n"] < 2 * (3200 / mapping["reference_m_eff"]) ** 0.5
    d = render(plan)
    assert f"{plan.law.lammps_gamma_n!r}" in d and "same restitution" in d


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
    assert d.count("create_atoms") == n_free
