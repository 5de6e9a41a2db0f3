"""The analyses read runs of either engine the same way: a short Couette run of LAMMPS and of
the NumPy reference engine (same deck, same law) gives the same fields and network."""

import numpy as np
import pytest

import lammpsgran
from lammpsgran.analysis import ContactNetwork, CouetteProfiles, run_analyses
from lammpsgran.analysis.summary import summarize

pytestmark = pytest.mark.lammps   # runs real LAMMPS

SCENE = ["contact.model=hooke", "contact.gamma_n=2000.0", "domain.outer_radius=0.09",
         "particles.packing_fraction=0.76",
         "run.steps=300", "run.dump_every=30",
         # unsettled: 300 steps after a settled start (the default) the unjammed packing at
         # 0.76 has hardly a contact left to compare (tests/verify/test_settle.py compares
         # the engines on a settled start)
         "run.settle=0"]


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    root = tmp_path_factory.mktemp("engines")
    out = {}
    for engine in ("lammps", "numpy"):
        m = lammpsgran.run("couette", root / engine, engine=engine, overrides=SCENE,
                           progress=False)
        assert m.status == "ok"
        out[engine] = root / engine
    return out


def test_both_engines_give_the_same_fields_and_network(pair):
    res = {}
    for engine, path in pair.items():
        c, n = CouetteProfiles(path), ContactNetwork(path)
        run_analyses([c, n])
        res[engine] = (c, n)
    (cl, nl), (cn, nn) = res["lammps"], res["numpy"]
    assert cl.blocks.n_frames == cn.blocks.n_frames == 11
    scale = np.nanmax(np.abs(cl.results.pressure))
    assert scale > 0
    np.testing.assert_allclose(cn.results.pressure, cl.results.pressure, atol=1e-6 * scale)
    np.testing.assert_allclose(cn.results.packing_fraction, cl.results.packing_fraction, atol=1e-9)
    np.testing.assert_allclose(cn.results.v_theta, cl.results.v_theta,
                               atol=1e-6 * np.nanmax(np.abs(cl.results.v_theta)), equal_nan=True)
    assert nn.results.coordination == pytest.approx(nl.results.coordination, rel=1e-12)
    assert nn.results.rattler_fraction == pytest.approx(nl.results.rattler_fraction, rel=1e-12)
    assert cn.results.wheel_torque == pytest.approx(cl.results.wheel_torque, rel=1e-5)


def test_the_summary_of_both_engines_agrees(pair):
    a, b = (summarize(pair[e]) for e in ("lammps", "numpy"))
    assert a.keys() == b.keys()
    for k in ("packing_fraction", "coordination", "rattler_fraction", "pressure"):
        assert b[k] == pytest.approx(a[k], rel=1e-5), k
