"""What a contact law and a wall's own contact cost, on the couette deck, measured side by
side in one run (interleaved repeats, best of K: the machine may be shared).

    .venv/bin/python bench/bench_contact.py [--steps N] [--repeat K]

Cases, each the couette scene (1150 atoms, no settling stage, no dumps but the last frame),
all at the same dt (the smallest of the cases' own flow dts, ``run.dt = "auto"`` of the 3 s
couette) so that every case does the same number of steps over the same motion:

* ``hertz-mindlin`` (pair granular, photoelastic polyurethane: E = 4 MPa, nu = 0.5, e = 0.9,
  mu = 0.28) against ``cundall-strack`` (``gran/hooke/history``, the stock history law) --
  the issue's "Hertz-Mindlin against gran/hooke/history";
* ``ciamarra`` (lammpsgran's ``gran/ciamarra``) with ``[walls.contact] mu = 1.0`` (per-type-
  pair coefficients) against the same without it;
* ``hooke`` with ``[walls.contact]`` (``gran/hooke/typed``) against plain ``gran/hooke``.

Figures: LAMMPS's own "Loop time" and its "Pair" row, in ns per atom-step, 1 rank (plain
``lmp``), and the ratios.  ``--numpy`` adds the NumPy engine with and without the wall law
(``--numpy-steps`` of the same couette)."""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lammpsgran.engines.lammps.deck import render, resolve_plugin, write_atoms_data  # noqa: E402
from lammpsgran.engines.lammps.runner import run_subprocess  # noqa: E402
from lammpsgran.plan import make_plan  # noqa: E402
from lammpsgran.scene.model import load_scene  # noqa: E402

LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
PAIR = re.compile(r"^Pair\s+\|\s+[\d.eE+-]+\s+\|\s+([\d.eE+-]+)", re.M)   # the avg column
HERTZ = ['contact={model="hertz-mindlin", mu=0.28, material={youngs_modulus=4.0e6, '
         'poisson_ratio=0.5, restitution=0.9}}']
CASES = {
    "cundall-strack": ['contact={model="cundall-strack", kn=3200.0, gamma_n=10000.0, '
                       'gamma_t=8000.0, mu=0.28}'],
    "hertz-mindlin": HERTZ,
    "ciamarra": [],
    "ciamarra + walls.contact": ["walls.contact.mu=1.0"],
    "hooke": ['contact={model="hooke", kn=3200.0, gamma_n=10000.0, gamma_t=8000.0, mu=0.28}'],
    "hooke + walls.contact": ['contact={model="hooke", kn=3200.0, gamma_n=10000.0, '
                              'gamma_t=8000.0, mu=0.28}', "walls.contact.mu=1.0"],
}
PAIRS = [("hertz-mindlin", "cundall-strack"), ("ciamarra + walls.contact", "ciamarra"),
         ("hooke + walls.contact", "hooke")]


def plans(steps: int, dt: float | None = None):
    base = [f"run.steps={steps}", f"run.dump_every={steps}", "run.settle=0",
            "run.checkpoint_every=0"]
    if dt is None:     # the smallest of the cases' own flow dts (the 3 s couette's dt = auto)
        dt = min(make_plan(load_scene("couette", over)).dt for over in CASES.values())
    out = {}
    for name, over in CASES.items():
        plan = make_plan(load_scene("couette", base + over + [f"run.dt={dt!r}"]))
        resolve_plugin(plan)
        status = plan.notes.get("lammps_plugin")
        if status and not status["available"]:
            sys.exit(f"{name}: the plugin is unavailable: {status['reason']}")
        out[name] = plan
    return out, dt


def measure(plan, steps: int, work: Path) -> tuple[float, float]:
    """(loop, pair) ns per atom-step of one plain-lmp run of ``plan``."""
    work.mkdir(parents=True)
    (work / "in.lammps").write_text(render(plan))
    write_atoms_data(plan, work / "atoms.data")
    run_subprocess(work / "in.lammps", work, steps, nprocs=0)
    log = (work / "log.lammps").read_text()
    m = LOOP.search(log)
    t, n_steps, atoms = float(m.group(1)), int(m.group(3)), int(m.group(4))
    per = 1e9 / (n_steps * atoms)
    return t * per, float(PAIR.search(log).group(1)) * per


def measure_numpy(plan, steps: int, work: Path) -> float:
    from lammpsgran.engines.numpy.engine import simulate
    res = simulate(plan.system, plan.law, gravity=plan.gravity, dt=plan.dt, steps=steps,
                   dump_every=steps, rundir=work, wall_law=plan.wall_law)
    return res["ns_per_atom_step"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--numpy", action="store_true", help="also the NumPy engine")
    ap.add_argument("--numpy-steps", type=int, default=400)
    args = ap.parse_args()
    ps, dt = plans(args.steps)
    print(f"couette, {ps['ciamarra'].system.n} atoms, dt = {dt:.4g} s, {args.steps} steps, "
          f"1 rank, best of {args.repeat}")
    best: dict[str, tuple[float, float]] = {}
    nbest: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench-contact-") as tmp:
        for k in range(args.repeat):
            for name, plan in ps.items():
                loop, pair = measure(plan, args.steps, Path(tmp) / f"{k}-{len(best)}-{name}")
                old = best.get(name)
                best[name] = (min(loop, old[0]), min(pair, old[1])) if old else (loop, pair)
                time.sleep(0.2)
            if args.numpy:
                for name in ("ciamarra", "ciamarra + walls.contact"):
                    npl = make_plan(load_scene("couette", [
                        f"run.steps={args.numpy_steps}", "run.settle=0",
                        "run.checkpoint_every=0", f"run.dt={dt!r}"] + CASES[name]))
                    ns = measure_numpy(npl, args.numpy_steps, Path(tmp) / f"np-{k}-{name}")
                    nbest[name] = min(ns, nbest.get(name, ns))
    print(f"{'case':28s} {'loop ns/atom-step':>18s} {'pair ns/atom-step':>18s}")
    for name, (loop, pair) in best.items():
        print(f"{name:28s} {loop:18.1f} {pair:18.1f}")
    print()
    for a, b in PAIRS:
        print(f"{a} / {b}: loop {best[a][0] / best[b][0]:.3f}, pair "
              f"{best[a][1] / best[b][1]:.3f}")
    if nbest:
        print()
        for name, ns in nbest.items():
            print(f"NumPy engine, {name:26s} {ns:8.1f} ns/atom-step")
        print(f"NumPy engine, walls.contact / without: "
              f"{nbest['ciamarra + walls.contact'] / nbest['ciamarra']:.3f}")


if __name__ == "__main__":
    main()
