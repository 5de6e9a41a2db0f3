"""LAMMPS through lammpsgran against the plain `lmp` binary on the very same deck, measured
side by side in one run (interleaved repeats, best of K: the machine is shared).

    .venv/bin/python bench/bench_lammps.py [--steps N] [--repeat K] [--scenes box,couette]

Per scene (``run.steps = N``, ~10 dumps):

* **loop overhead**: ns per atom-step from LAMMPS's own "Loop time" (log.lammps), in-process
  with lammpsgran's progress hook as it is now (``fix external pf/callback E E``), with the
  hook as it was (``pf/callback E 1``: zero forces added to every atom every step), and the
  plain ``lmp -in in.lammps`` process; overhead = in-process / plain.
* **whole run**: wall time of the whole ``lammpsgran run`` path (validation, packing, deck,
  LAMMPS start, run, manifest) / the whole plain ``lmp`` process on the rendered deck --
  cold (packing generated); *cached* when ``lammpsgran.setup.cache`` exists (a second run of
  the same scene), else what a packing cache would give: the same minus the packing time.
* **ranks at the default**: the wall time of ``--np auto`` (what it picks, and why) against
  ``--np 1`` and ``--np 2``.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.engines.lammps.deck import split_run  # noqa: E402
from lammpsgran.engines.lammps.mpi import import_lammps  # noqa: E402
from lammpsgran.engines.lammps.runner import run_subprocess  # noqa: E402
from lammpsgran.engines.orchestrator import auto_ranks, prepare, run_plan  # noqa: E402

LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def loop_ns(rundir: Path) -> float:
    m = LOOP.search((rundir / "log.lammps").read_text())
    t, _, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    return 1e9 * t / (steps * atoms)


def old_hook(deck: str, rundir: Path, steps: int, apply_every: int | None = 1) -> None:
    """The deck in-process with the hook as it was (``apply_every = 1``: zero forces added
    to every atom every step), or with no hook at all (``None``)."""
    lammps = import_lammps()
    head, tail = split_run(deck)
    rundir.mkdir(parents=True, exist_ok=True)
    lmp = lammps.lammps(cmdargs=["-log", str(rundir / "log.lammps"), "-screen", "none",
                                 "-nocite"])
    import os
    old = os.getcwd()
    os.chdir(rundir)
    try:
        lmp.commands_string(head)
        if apply_every is not None:
            every = max(1000, steps // 100)
            lmp.command(f"fix lammpsgran_progress all external pf/callback {every} "
                        f"{apply_every}")

            def cb(_c, _s, _n, _t, _x, fext):
                fext[:] = 0.0
            lmp.set_fix_external_callback("lammpsgran_progress", cb, None)
        lmp.commands_string(tail)
    finally:
        os.chdir(old)
        lmp.close()


def packing_time(scene: str, over: list[str]) -> float:
    from lammpsgran.scene.model import load_scene
    from lammpsgran.setup.packing import build_system
    sc = load_scene(scene, over)
    t0 = time.perf_counter()
    build_system(sc)
    return time.perf_counter() - t0


def bench(scene: str, steps: int, repeat: int, tmp: Path, sections=("loop", "whole", "ranks")
          ) -> dict:
    over = [f"run.steps={steps}", f"run.dump_every={max(1, steps // 10)}"]
    best: dict = {}
    cache = importlib.util.find_spec("lammpsgran.setup.cache") is not None

    def keep(key, value):
        best[key] = min(best.get(key, value), value)

    for k in range(repeat):
        d_in = tmp / f"{scene}-inproc-{k}"
        t0 = time.perf_counter()
        plan, out, deck = prepare(scene, d_in, over)
        m = run_plan(plan, out, deck, progress=False)
        keep("wall_cold", time.perf_counter() - t0)
        assert m["status"] == "ok", m["message"]
        keep("inproc", loop_ns(d_in))
        best.setdefault("pairs", []).append(loop_ns(d_in))
        if cache and "whole" in sections:
            t0 = time.perf_counter()
            plan2, out2, deck2 = prepare(scene, tmp / f"{scene}-cached-{k}", over)
            run_plan(plan2, out2, deck2, progress=False)
            keep("wall_cached", time.perf_counter() - t0)
        d_old = tmp / f"{scene}-oldhook-{k}"
        old_hook(deck, d_old, steps)
        keep("oldhook", loop_ns(d_old))
        d_none = tmp / f"{scene}-nohook-{k}"
        old_hook(deck, d_none, steps, None)
        keep("nohook", loop_ns(d_none))
        best.setdefault("hook_pairs", []).append(loop_ns(d_in) / loop_ns(d_none))
        for label, nprocs in (("lmp-1", 0), ("mpi-2", 2)):
            if label == "mpi-2" and "ranks" not in sections:
                continue
            d = tmp / f"{scene}-{label}-{k}"
            d.mkdir()
            (d / "in.lammps").write_text(deck)
            t0 = time.perf_counter()
            run_subprocess(d / "in.lammps", d, steps, nprocs=nprocs)
            keep(f"wall_{label}", time.perf_counter() - t0)
            keep(label, loop_ns(d))
            if label == "lmp-1":
                best["pairs"][-1] /= loop_ns(d)
        for label, nprocs in (("np1", 1), ("np2", 2), ("npauto", "auto")):
            if "ranks" not in sections:
                break
            d = tmp / f"{scene}-{label}-{k}"
            t0 = time.perf_counter()
            run_plan(plan, *prepare(scene, d, over)[1:], nprocs=nprocs, progress=False)
            keep(f"wall_{label}", time.perf_counter() - t0)
        if "whole" in sections:
            keep("packing", packing_time(scene, over))
    best["atoms"] = plan.system.n
    best["auto"] = auto_ranks(plan)
    best["cache"] = cache
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenes", default="box,couette")
    ap.add_argument("--sections", default="loop,whole,ranks",
                    help="comma list of loop, whole, ranks (loop is always measured)")
    args = ap.parse_args()
    sections = tuple(args.sections.split(","))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene in args.scenes.split(","):
            rows.append((scene, bench(scene, args.steps, args.repeat, Path(tmp), sections)))
    print(f"steps per run: {args.steps}; best of {args.repeat} interleaved repeats")
    print("\nloop time, ns per atom-step (LAMMPS's Loop time)")
    print(f"{'scene':8s} {'atoms':>6s} {'in-proc':>8s} {'old hook':>9s} {'lmp 1':>8s} "
          f"{'mpi 2':>8s} {'loop ovh':>9s} {'old ovh':>8s} {'median pair':>12s} "
          f"{'no hook':>8s} {'hook/none':>10s}")
    for scene, b in rows:
        import statistics
        mpi = f"{b['mpi-2']:8.1f}" if "mpi-2" in b else f"{'-':>8s}"
        print(f"{scene:8s} {b['atoms']:6d} {b['inproc']:8.1f} {b['oldhook']:9.1f} "
              f"{b['lmp-1']:8.1f} {mpi} {b['inproc'] / b['lmp-1']:9.3f} "
              f"{b['oldhook'] / b['lmp-1']:8.3f} {statistics.median(b['pairs']):12.3f} "
              f"{b['nohook']:8.1f} {statistics.median(b['hook_pairs']):10.3f}")
    if "whole" not in sections:
        return
    print("\nwhole run, wall seconds (lammpsgran run path vs the plain lmp process)")
    print(f"{'scene':8s} {'lmp':>7s} {'cold':>7s} {'ratio':>6s} {'packing':>8s} "
          f"{'cached':>7s} {'ratio':>6s}")
    for scene, b in rows:
        lmp = b["wall_lmp-1"]
        if b["cache"]:
            cached, how = b["wall_cached"], ""
        else:
            cached, how = b["wall_cold"] - b["packing"], " (no cache on this tree: cold "\
                "minus the packing time)"
        print(f"{scene:8s} {lmp:7.2f} {b['wall_cold']:7.2f} {b['wall_cold'] / lmp:6.2f} "
              f"{b['packing']:8.2f} {cached:7.2f} {cached / lmp:6.2f}{how}")
    if "ranks" not in sections:
        return
    print("\nranks at the default (--np auto), whole run wall seconds")
    print(f"{'scene':8s} {'np 1':>7s} {'np 2':>7s} {'auto':>7s}  auto picks")
    for scene, b in rows:
        n, why = b["auto"]
        print(f"{scene:8s} {b['wall_np1']:7.2f} {b['wall_np2']:7.2f} {b['wall_npauto']:7.2f}  "
              f"{n}: {why['reason']}")
    print("\nloop ovh = best in-process / best plain lmp loop time (the progress hook's cost);"
          "\nold ovh = the same with zero forces added every step (the hook before this change);"
          "\nmedian pair = median over repeats of in-process / plain lmp run back to back;"
          "\nhook/none = median of in-process with the hook / in-process without any hook"
          "\n(the plain lmp process also prints its thermo lines to a pipe; in-process does not)")


if __name__ == "__main__":
    main()
