"""``lammpsgran run``'s defaults that decide speed: ``--np auto`` (1 rank where 2 do not pay)
and the in-process progress hook (called back ~1% of the run, the trajectory unchanged)."""

from __future__ import annotations

import json

from lammpsgran.engines.orchestrator import auto_ranks, prepare, run_plan
from lammpsgran.plan import make_plan
from lammpsgran.rundir.format import iter_frames
from lammpsgran.scene.model import load_scene
import pytest



@pytest.mark.lammps
def test_np_auto_is_the_default_and_a_two_disk_run_stays_in_process(cli, tmp_path):
    code, out, err = cli("run", "two-disk", "--quiet", "--set", "run.steps=200",
                         "--out", tmp_path)
    assert code == 0, err
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["nprocs"] == 1
    ranks = [c for c in m["choices"] if c["key"] == "ranks"]
    assert ranks and "crossover" in ranks[0]["reason"]
    # the choice is printed, as the manifest keeps it
    assert f"--np auto: 1 MPI rank ({ranks[0]['reason']})" in out


def test_auto_ranks_pays_for_mpiexec_only_when_the_loop_is_long():
    long = make_plan(load_scene("couette", ["run.dt=4e-6", "run.duration=3.0"]))
    short = make_plan(load_scene("couette", ["run.dt=4e-6", "run.steps=500"]))
    n_long, why_long = auto_ranks(long, cores=2)
    n_short, why_short = auto_ranks(short, cores=2)
    assert (n_long, n_short) == (2, 1)
    assert "mpiexec" in why_long["reason"] and "less than" in why_short["reason"]
    one, why_one = auto_ranks(long, cores=1)
    assert one == 1 and "1 core" in why_one["reason"]


def test_np_auto_depends_on_the_scene_and_the_cores_not_the_load(monkeypatch):
    """Issue 18: ``--np auto`` read the load average, so the same command gave a 1-rank run
    on a busy machine and a 2-rank one on an idle machine (for a chaotic flow a diameter
    apart within seconds).  Whatever the load, it now gives one answer: 2 ranks for a long
    couette run on a machine of 2 cores or more."""
    import os
    long = make_plan(load_scene("couette", ["run.dt=4e-6", "run.duration=3.0"]))
    picks = []
    for load in (0.0, 1.0, 2.5, 8.0, 64.0):
        monkeypatch.setattr(os, "getloadavg", lambda load=load: (load, load, load))
        picks.append(auto_ranks(long))
    assert all(p == picks[0] for p in picks), picks
    assert picks[0][0] == (2 if (os.cpu_count() or 1) >= 2 else 1)
    assert "load" not in picks[0][1]["reason"]


@pytest.mark.lammps
def test_progress_hook_reports_steps_and_changes_no_bit(tmp_path):
    seen = []
    plan, out = prepare("bounce", tmp_path / "hooked", ["run.steps=3000",
                                                        "run.dump_every=1000"])
    deck = (out / "in.lammps").read_text()
    from lammpsgran.engines.lammps.runner import run_inprocess, run_subprocess
    run_inprocess(deck, out, plan.steps, progress=seen.append)
    assert seen == [0, 1000, 2000, 3000]     # the setup step, then every 1000
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "in.lammps").write_text(deck)
    (plain / "atoms.data").write_bytes((out / "atoms.data").read_bytes())
    run_subprocess(plain / "in.lammps", plain, plan.steps, nprocs=0)
    a, b = list(iter_frames(out))[-1], list(iter_frames(plain))[-1]
    assert (a.x == b.x).all() and (a.v == b.v).all()
