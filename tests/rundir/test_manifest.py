"""The typed manifest: ``lammpsgran.rundir.read_manifest`` (the name the package exports)
reports a killed run as ``incomplete`` as ``open_run`` does (issue 18), a manifest goes to
its file and back unchanged, and the run directories lammpsgran 0.1.0 wrote (manifest version
0, ``tests/data/runs-0.1``) still open: their scene, their law, their frames, their report,
and ``resume`` refuses them only for what has really changed (issue 33)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lammpsgran
import lammpsgran.rundir as rundir
from lammpsgran.laws.ciamarra import Ciamarra
from lammpsgran.laws.cundall_strack import CundallStrack
from lammpsgran.rundir import manifest as M
from lammpsgran.rundir.synthetic import write_rundir

OLD = Path(__file__).resolve().parents[1] / "data" / "runs-0.1"


def test_the_exported_read_manifest_sees_a_killed_run(tmp_path):
    d = write_rundir(tmp_path / "r", np.array([[0.0, 0.0], [0.02, 0.0]]), np.full(2, 0.005),
                     np.zeros((0, 8)), thickness=0.003, step=300)
    m = json.loads((d / "manifest.json").read_text())
    m.update(status="running", steps=1000, steps_done=0)
    (d / "manifest.json").write_text(json.dumps(m))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (d / "run.lock").write_text(json.dumps({"pid": dead.pid, "host": os.uname().nodename,
                                            "started": time.time() - 5,
                                            "heartbeat": time.time() - 1, "step": 300}))
    assert M.read_manifest(d).status == "running"           # the file as written
    seen = rundir.read_manifest(d)
    assert seen.status == "incomplete" and seen.steps_done == 300
    assert "was killed" in seen.message and seen.last_heartbeat
    assert lammpsgran.open_run(d).status == seen.status


def test_a_manifest_goes_to_its_file_and_back(tmp_path):
    m = M.Manifest(engine="numpy", status="ok", scene="s", dt=1e-5, steps=10, steps_done=10,
                   types=(M.AtomType(1, "free", 0.004, 1e-4, 3),),
                   segments=[M.Segment("2026-12-25T00:00:00+0000", 0, "numpy", 1, 10, 0.5,
                                       "ok")],
                   law={"model": "hooke", "kn": 1.0}, notes={"dt_rule": "x"})
    M.write_manifest(tmp_path, m)
    raw = json.loads((tmp_path / M.MANIFEST).read_text())
    assert raw["version"] == M.VERSION and "signal" not in raw      # None fields left out
    back = M.read_manifest(tmp_path)
    assert back == m
    assert back.completion == "complete (10 steps)" and back.simulated_time == pytest.approx(1e-4)


def test_unknown_keys_are_kept_and_a_newer_version_is_refused(tmp_path):
    (tmp_path / M.MANIFEST).write_text(json.dumps({"engine": "lammps", "status": "ok",
                                                   "version": 1, "from_the_future": [1, 2]}))
    m = M.read_manifest(tmp_path)
    assert m.extra == {"from_the_future": [1, 2]}
    assert m.to_dict()["from_the_future"] == [1, 2]
    (tmp_path / M.MANIFEST).write_text(json.dumps({"engine": "lammps", "version": 99}))
    with pytest.raises(ValueError, match="version 99 is newer"):
        M.read_manifest(tmp_path)


@pytest.mark.parametrize("name, law", [("box", CundallStrack), ("couette", Ciamarra)])
def test_a_run_directory_of_lammpsgran_0_1_opens(name, law, tmp_path):
    """Version 0: no ``version`` key, a flat record of every law's parameters, a scene.toml
    with keys the law does not take (a ciamarra scene's ``kt``)."""
    d = tmp_path / name
    shutil.copytree(OLD / name, d)
    run = lammpsgran.open_run(d)
    m = run.manifest
    assert m.version == 0 and m.status == "ok" and m.steps_done == m.steps
    assert m.law_run is None and m.wall_law is None
    assert isinstance(run.law, law) and run.law.kn == 3200.0
    assert run.scene.contact.model == run.law.name
    assert sum(t.count for t in m.types) == m.n_atoms
    frames = list(run.frames())
    assert len(frames) == m.steps // m.dump_every + 1 and frames[-1].step == m.steps
    from lammpsgran.analysis.summary import summarize
    assert np.isfinite(summarize(d)["packing_fraction"])
    from lammpsgran.report.run_report import write_report
    page = write_report([d]).read_text()
    assert run.law.summary() in page


def test_a_0_1_run_is_extended_by_resume_from_its_start(tmp_path):
    """Its checkpoints were left out of the test data (LAMMPS restart files belong to the
    build that wrote them): ``resume`` with a longer run runs it again from step 0 in today's
    format, and the manifest says version 1 from then on."""
    d = tmp_path / "box"
    shutil.copytree(OLD / "box", d)
    m = lammpsgran.resume(d, overrides=["run.steps=500"], progress=False)
    assert m.status == "ok" and m.steps_done == 500 and m.version == M.VERSION
    assert lammpsgran.open_run(d).law == lammpsgran.open_run(OLD / "box").law
