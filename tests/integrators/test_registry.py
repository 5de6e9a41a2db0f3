"""The integrator registry: one file and one registry line make an integrator.  The how-to
page's (docs/howto/add-integrator.md) worked example (forward Euler) is executed here, registered at run time, and then has to show
up everywhere an integrator matters -- the scene schema, the engines' capabilities, the
stability bound, the collision model of ``dt = "auto"`` and the NumPy engine -- with no other
module touched."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from lammpsgran import integrators
from lammpsgran import timestep as T
from lammpsgran.laws import Pair
from lammpsgran.engines import check_integrator, engine_class
from lammpsgran.scene import SceneError, load_scene
from lammpsgran.scene import schema as S
from lammpsgran.scene.schema.readme import markdown
from tests.engines.numpy.test_integrators import M_EFF, V_REL, engine_velocities, law

PAGE = Path(__file__).resolve().parents[2] / "docs" / "howto" / "add-integrator.md"
NAME = "forward-euler"


def readme_example() -> str:
    """The how-to page's ``# adding an integrator`` code block."""
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)
    found = [b for b in blocks if b.startswith("# adding an integrator")]
    assert len(found) == 1, f"{PAGE.name} lacks its '# adding an integrator' example"
    return found[0]


@pytest.fixture
def forward_euler():
    """The page's example, registered for one test, then removed."""
    assert NAME not in integrators.names()
    space: dict = {}
    exec(compile(readme_example(), str(PAGE), "exec"), space)
    try:
        yield space["ForwardEuler"]
    finally:
        integrators.unregister(NAME)
    assert NAME not in integrators.names()


def test_the_registry_holds_the_four_schemes_with_one_default():
    assert integrators.names() == ("velocity-verlet", "leapfrog", "midpoint",
                                   "predictor-corrector")
    assert integrators.DEFAULT == "velocity-verlet" == integrators.names()[0]
    assert S.field_of("run.integrator").default == integrators.DEFAULT
    assert load_scene("two-disk").run.integrator == integrators.DEFAULT
    from lammpsgran.engines.lammps.deck import NATIVE_INTEGRATORS
    assert [c.name for c in NATIVE_INTEGRATORS] == ["velocity-verlet"]
    with pytest.raises(SceneError, match=r"run\.integrator = 'rk4': must be one of "
                                         r"'velocity-verlet', 'leapfrog'"):
        load_scene("two-disk", ["run.integrator=rk4"])


def test_engines_report_the_integrators_they_run():
    lammps, numpy = engine_class("lammps"), engine_class("numpy")
    assert [lammps.runs(n) for n in integrators.names()] == [True, False, False, False]
    assert all(numpy.runs(n) for n in integrators.names())
    assert (lammps.mpi, numpy.mpi) == (True, False)
    assert (lammps.checkpoint_parts, numpy.checkpoint_parts) == (("restart", "forces"),
                                                                 ("state",))
    with pytest.raises(SceneError, match="LAMMPS runs only 'velocity-verlet'; 'leapfrog' "
                                         "runs on --engine numpy"):
        check_integrator("lammps", "leapfrog")


def test_an_integrator_registered_in_a_test_is_known_everywhere(forward_euler, tmp_path):
    # the scene schema: allowed, and listed where the allowed values are listed
    assert load_scene("two-disk", [f"run.integrator={NAME}"]).run.integrator == NAME
    assert f'"{NAME}"' in markdown()
    # the engines' capabilities: the NumPy engine runs it, LAMMPS has no fix for it
    assert engine_class("numpy").runs(NAME) and not engine_class("lammps").runs(NAME)
    with pytest.raises(SceneError, match=f"'{NAME}' runs on --engine numpy"):
        check_integrator("lammps", NAME)
    # the stability bound, checked against the one-step map it declares
    w, gamma = 6430.0, 2000.0
    h = T.integrator_bound(NAME, w, gamma)
    assert h == pytest.approx(gamma / w**2)
    assert T.amplification(NAME, w, gamma, 0.99 * h) <= 1.0
    assert T.amplification(NAME, w, gamma, 1.01 * h) > 1.0
    assert T.amplification(NAME, w, 0.0, 1e-6) > 1.0         # undamped: never stable
    # the collision model dt = "auto" integrates, and the NumPy engine: the same scheme,
    # step for step (forward Euler gains energy: e above the law's)
    lw, dt = law("hooke", 2000.0), 5e-6
    e_law = lw.collision(M_EFF)[0]
    for gap in (1.3e-6, 2.9e-6):
        phi = gap / (V_REL * dt) % 1.0 or 1.0
        model = T._collide_touching(lw, Pair(M_EFF), V_REL, dt, np.array([phi]), NAME)["e"][0]
        engine = engine_velocities(lw, NAME, dt, gap)
        assert engine == pytest.approx([model, model], rel=1e-9)
        assert model > e_law
    # dt = "auto" with it: its own bound caps the step
    pick = T.accurate_dt(lw, M_EFF, 0.05, integrator=NAME)
    assert pick["integrator"] == NAME and pick["stability_bound"] == pytest.approx(
        integrators.integrator(NAME).law_bound(lw, M_EFF)[0])
    assert pick["dt"] <= 0.5 * pick["stability_bound"] and pick["error_at_dt"] <= 0.05


def test_an_integrator_without_a_name_is_refused():
    class Nameless(integrators.Integrator):
        pass
    with pytest.raises(ValueError, match="name"):
        integrators.register(Nameless)


def test_every_registered_bound_is_where_its_map_turns_unstable():
    w = 6430.0
    for name in integrators.names():
        for gamma in (0.0, 3000.0):
            h = T.integrator_bound(name, w, gamma)
            if h == 0.0 or math.isinf(h):
                continue
            assert T.amplification(name, w, gamma, 0.99 * h) <= 1.0 + 1e-9, name
            assert T.amplification(name, w, gamma, 1.01 * h) > 1.0, name
