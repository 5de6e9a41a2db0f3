"""gran/ciamarra, lammpsgran's own LAMMPS pair style: the seed's Ciamarra law exactly, in the
real LAMMPS of the ``lammps`` wheel (in-process and under ``mpiexec -n 2``).

Head-on collisions against the analytic loading-only law
(:func:`lammpsgran.laws.collision.ciamarra_collision`): at dt = 1e-6 s within 0.5%, at the
automatic dt within the stated ``run.accuracy``; an overdamped pair (gamma_n = 3e4 1/s,
gamma_n / 2 w0 ~ 1.9, where a dashpot in both phases would never let the disks part) still
rebounds.  The restitution is the ratio of the free-flight relative speeds; the contact time
the time between the crossings of zero gap of the incoming and outgoing free-flight lines
(the definition :mod:`lammpsgran.timestep` bounds).  The build: cached, rebuilt by source,
and without a compiler the gran/hooke fallback with its warning in the manifest.  (The
equivalence with the NumPy engine to 1e-9 of a diameter on two-disk, three-disk, bounce, box
and annulus scenes is :mod:`tests.verify.test_crosscheck`, whose ciamarra cases run this
plugin; a short couette is here.)
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import lammpsgran

from lammpsgran.engines.lammps import plugins
from lammpsgran.engines.orchestrator import run_scene
from lammpsgran.laws import make_law
from lammpsgran.laws.collision import ciamarra_collision
from lammpsgran.rundir.format import iter_frames
from lammpsgran.scene.model import load_scene

pytestmark = pytest.mark.lammps

KN, GAMMA_T, MU = 3200.0, 8000.0, 0.28
D, V0 = 0.01, 0.2            # disk diameter [m], speed of each disk [m/s]
GAP = 2e-4                   # initial gap [m]: contact after GAP / (2 V0) = 0.5 ms


def head_on(gamma_n, dt, *, duration=3e-3):
    """Two equal disks meeting head-on: the scene and its m_eff."""
    x1 = 0.05 - 0.5 * (D + GAP)
    data = {"name": "head-on", "domain": {"shape": "open", "width": 0.1, "height": 0.1},
            "walls": {"kind": "none"},
            "particles": {"diameters": [D], "density": 1000.0, "thickness": 0.001,
                          "list": [{"x": x1, "y": 0.05, "vx": V0},
                                   {"x": 0.1 - x1, "y": 0.05, "vx": -V0}]},
            "contact": {"model": "ciamarra", "kn": KN, "gamma_n": gamma_n,
                        "gamma_t": GAMMA_T, "mu": MU},
            "run": {"dt": dt, "duration": duration, "dump_every": 0}}
    m = 1000.0 * math.pi * (D / 2) ** 2 * 0.001
    return data, m / 2


def measured(rundir, dt):
    """(e, t_c) from the first and last frames (both in free flight)."""
    frames = list(iter_frames(rundir))
    first, last = frames[0], frames[-1]
    gap0 = first.x[1, 0] - first.x[0, 0] - D
    vin = first.v[0, 0] - first.v[1, 0]             # closing speed
    gap1 = last.x[1, 0] - last.x[0, 0] - D
    vout = last.v[1, 0] - last.v[0, 0]              # opening speed
    assert gap1 > 0 and vout > 0, "the disks did not part"
    t_in = first.step * dt + gap0 / vin
    t_out = last.step * dt - gap1 / vout
    return vout / vin, t_out - t_in


def run_head_on(tmp_path, gamma_n, dt, nprocs=1):
    data, m_eff = head_on(gamma_n, dt)
    m = run_scene(load_scene(data), tmp_path / f"g{gamma_n:g}-{dt}-{nprocs}", nprocs=nprocs,
                  progress=False)
    assert m.status == "ok", m.message
    assert m.notes["lammps_plugin"]["available"], m.notes["lammps_plugin"]["reason"]
    assert "gran/ciamarra" in (tmp_path / f"g{gamma_n:g}-{dt}-{nprocs}" / "in.lammps").read_text()
    return m, m_eff


@pytest.mark.parametrize("gamma_n", [1e4, 3e4])
def test_head_on_collision_is_the_loading_only_law_at_dt_1e_6(tmp_path, gamma_n):
    m, m_eff = run_head_on(tmp_path, gamma_n, 1e-6)
    e_th, tc_th = ciamarra_collision(KN, gamma_n, m_eff)
    e, tc = measured(tmp_path / f"g{gamma_n:g}-1e-06-1", 1e-6)
    print(f"gamma_n {gamma_n:g}: e {e:.6f} vs {e_th:.6f} ({e / e_th - 1:+.2e}), "
          f"t_c {tc:.6e} vs {tc_th:.6e} s ({tc / tc_th - 1:+.2e})")
    assert e == pytest.approx(e_th, rel=5e-3)
    assert tc == pytest.approx(tc_th, rel=5e-3)
    if gamma_n == 3e4:    # overdamped: damping in both phases would never let them part
        assert gamma_n / 2 > math.sqrt(KN / m_eff)
        assert make_law("hooke", kn=KN, gamma_n=gamma_n).collision(m_eff) == (0.0, math.inf)


@pytest.mark.parametrize("gamma_n", [1e4, 3e4])
def test_head_on_collision_meets_the_stated_accuracy_at_the_auto_dt(tmp_path, gamma_n):
    m, m_eff = run_head_on(tmp_path, gamma_n, "auto")
    acc = m.notes["dt_auto"]["accuracy"]
    e_th, tc_th = ciamarra_collision(KN, gamma_n, m_eff)
    e, tc = measured(tmp_path / f"g{gamma_n:g}-auto-1", m.dt)
    print(f"gamma_n {gamma_n:g} at dt {m.dt:.3g} s: e {e / e_th - 1:+.2e}, "
          f"t_c {tc / tc_th - 1:+.2e} (accuracy {acc})")
    assert abs(e / e_th - 1) <= acc and abs(tc / tc_th - 1) <= acc
    # the rule timed the exact law, not the gran/hooke mapping
    assert m.notes["dt_auto"]["time_unit"] == pytest.approx(tc_th, rel=1e-12)


def test_head_on_collision_under_mpiexec_2_ranks(tmp_path):
    m1, m_eff = run_head_on(tmp_path, 1e4, 1e-6)
    m2, _ = run_head_on(tmp_path, 1e4, 1e-6, nprocs=2)
    assert m2.nprocs == 2
    a = measured(tmp_path / "g10000-1e-06-1", 1e-6)
    b = measured(tmp_path / "g10000-1e-06-2", 1e-6)
    # one pair: the same operations on the same numbers whatever rank owns which disk
    assert b == pytest.approx(a, rel=1e-12)
    e_th, tc_th = ciamarra_collision(KN, 1e4, m_eff)
    assert b[0] == pytest.approx(e_th, rel=5e-3) and b[1] == pytest.approx(tc_th, rel=5e-3)


def test_short_couette_agrees_with_the_numpy_engine(tmp_path):
    """The couette scene itself (1150 disks, frozen walls, the turning wheel), 1000 steps
    from its packing (no settling, to keep it cheap): LAMMPS with the plugin and the NumPy
    engine's exact law within 1e-9 of a diameter, the contact forces of single() too."""
    from tests.verify.test_crosscheck import check_agreement, run_both
    data = load_scene("couette", ["run.steps=1000", "run.dump_every=250", "run.settle=0"])
    from lammpsgran.scene.model import scene_data
    plan, ldir, ndir, d = run_both(scene_data(data), tmp_path)
    from lammpsgran.engines.lammps.runner import LammpsEngine
    # the exact law in LAMMPS, and the manifest says so
    assert LammpsEngine.laws_run(plan)[0] is plan.law
    assert lammpsgran.open_run(ldir).law == plan.law
    div = check_agreement(plan, ldir, ndir, d, min_contacts=500)
    print(f"couette: max position difference {div.position.max():.2e} d over {plan.steps} "
          "steps")


def test_built_once_per_version_and_sources(tmp_path, monkeypatch):
    monkeypatch.setenv("LAMMPSGRAN_PLUGINS", str(tmp_path / "cache"))
    first = plugins.ensure("gran/ciamarra")
    assert first.available and first.built, first.reason
    lib = first.library
    assert lib.startswith(str(tmp_path / "cache")) and lib.endswith("gran_ciamarra.so")
    assert f"{plugins.lammps_version()}-{plugins.source_hash()}" in lib
    plugins._STATUS.clear()
    again = plugins.ensure("gran/ciamarra")
    assert again.available and not again.built and again.library == lib
    # --out DIR: the same sources, a directory of the user's choice
    out = plugins.build("gran/ciamarra", out=tmp_path / "mine")
    assert out == tmp_path / "mine" / "gran_ciamarra.so" and out.is_file()


def test_a_failed_build_says_what_the_compiler_said(tmp_path, monkeypatch):
    monkeypatch.setenv("LAMMPSGRAN_PLUGINS", str(tmp_path / "cache"))
    monkeypatch.setenv("CXX", "g++ -DLAMMPSGRAN_NO_SUCH_HEADER -include no_such_header.h")
    st = plugins.ensure("gran/ciamarra")
    assert not st.available and "g++ failed" in st.reason and "no_such_header" in st.reason
    assert not list((tmp_path / "cache").rglob("*.so"))   # nothing half-written is left


def test_without_a_compiler_the_run_falls_back_and_says_so(tmp_path, monkeypatch, capsys):
    """No compiler: LAMMPS runs the gran/hooke mapping, and the warning with the contact
    time error is in the run's output, manifest.json and its report's facts."""
    from lammpsgran.cli.main import main
    from lammpsgran.report.run_report import write_report
    monkeypatch.setenv("LAMMPSGRAN_PLUGINS", str(tmp_path / "cache"))
    monkeypatch.setenv("PATH", str(tmp_path / "nothing"))
    monkeypatch.delenv("CXX", raising=False)
    plugins._STATUS.clear()
    data, m_eff = head_on(1e4, 1e-6)
    scene = tmp_path / "head-on.toml"
    scene.write_text(load_scene(data).to_toml())
    assert main(["check", str(scene)]) == 0
    said = capsys.readouterr()
    assert "in LAMMPS    FALLBACK" in said.out and "no C++ compiler" in said.err
    out = tmp_path / "run"
    assert main(["run", str(scene), "--np", "1", "--quiet", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "gran/ciamarra plugin is unavailable (no C++ compiler" in err
    assert "contact time" in err and "%" in err
    m = json.loads((out / "manifest.json").read_text())
    status = m["notes"]["lammps_plugin"]
    assert not status["available"] and "contact time" in status["warning"]
    assert "gran/hooke " in (out / "in.lammps").read_text()
    # the law that ran, as the run directory says: the mapping, not the scene's law
    run = lammpsgran.open_run(out)
    assert run.law.name == "hooke" and run.law.gamma_n < run.scene.contact.gamma_n
    # and it is the mapping that ran: the restitution is the law's, the contact longer
    e, tc = measured(out, 1e-6)
    e_th, tc_th = ciamarra_collision(KN, 1e4, m_eff)
    assert e == pytest.approx(e_th, rel=5e-3) and tc > 1.1 * tc_th
    page = write_report([out]).read_text()
    assert "LAMMPS runs a fallback" in page and "no C++ compiler" in page


def test_plugin_command_line(tmp_path, capsys):
    from lammpsgran.cli.main import main
    assert main(["plugin", "build", "--lammps-include", str(tmp_path)]) == 2
    assert "--lammps-include" in capsys.readouterr().err
    assert main(["plugin", "build", "--out", str(tmp_path / "lib"), "--quiet"]) == 0
    assert (tmp_path / "lib" / "gran_ciamarra.so").is_file()
    assert main(["plugin", "path", "--sources"]) == 0
    files = capsys.readouterr().out.split()
    assert [f.rsplit("/", 1)[1] for f in files] == ["pair_gran_ciamarra.h",
                                                    "pair_gran_ciamarra.cpp",
                                                    "plugin_gran_ciamarra.cpp"]
