"""NumPy reference engine versus LAMMPS (1 MPI rank), measured side by side in one run.

    python bench/bench_numpy_vs_lammps.py [--n 20000] [--steps 1000] [--sizes 1000,10000,100000]
    python bench/bench_numpy_vs_lammps.py --against /tmp/base [--n 20000] [--rounds 40]

1. A dense packing of N disks (a triangular lattice of spacing d0 with 5% vacancies, three
   radii 0.96/1.00/1.04 r0, inside a box of ghost wall disks), settled under gravity with the
   NumPy engine: the weight of the column presses neighbours together, about 3.5 contacts
   per disk.
2. The settled System runs ``--steps`` steps in LAMMPS through lammpsgran's own deck
   (``gran/hooke``, the same contact law) and in the NumPy engine; the cost is the step loop
   only (LAMMPS's "Loop time", the engine's ``run_time``), in ns per atom-step.  Both engines
   run the same number of steps ``--repeats`` times, alternately, and the faster of each is
   kept (this machine's timings drift by ~20%, far more when other work shares its cores).
   Also printed: the median of the ratios of the runs paired in time, and the ratio of CPU
   times (LAMMPS's Loop time x its "% CPU use", the engine's ``run_cpu_time``), which leaves
   out the time either waited for a core.
3. The NumPy engine alone at ``--sizes`` (same packing recipe, same law), with peak memory
   (VmHWM of a fresh subprocess per size, settling included).

Targets (issue 3): ratio NumPy/LAMMPS <= 1.5 (aim 1.0); cost per atom-step within 20% across
sizes; peak memory at 100,000 disks under 500 MB.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from lammpsgran.laws import make_law  # noqa: E402
from lammpsgran.setup.system import FREE, WALL, System  # noqa: E402

D0 = 0.01             # mean diameter [m]
AREAL = 3.6           # kg/m^2 (1200 kg/m^3 x 3 mm)
LAW = make_law("hooke", kn=3200.0, gamma_n=1000.0, gamma_t=500.0, mu=0.28)
GRAVITY = (0.0, 0.0)     # a confined packing at rest: no creep, no rebuilds
SETTLE = 3000         # settling steps
VACANCIES = 0.08      # empty lattice sites: ~3.5 contacts per disk once settled
SPACING = 1.0         # lattice spacing / mean diameter


def packing(n: int, seed: int = 0) -> System:
    """Triangular lattice with vacancies, three radii, in a box of tangent ghost disks."""
    rng = np.random.default_rng(seed)
    sites = int(math.ceil(n / (1.0 - VACANCIES)))
    cols = max(2, int(round(math.sqrt(sites * 2 / math.sqrt(3)))))
    rows = int(math.ceil(sites / cols))
    a = SPACING * D0
    h = a * math.sqrt(3) / 2
    k = np.sort(rng.choice(rows * cols, size=n, replace=False))
    r_, c_ = k // cols, k % cols
    x = np.column_stack([(c_ + 0.5 * (r_ % 2) + 1.0) * a, (r_ + 1.0) * h])
    rad = 0.5 * D0 * rng.choice([0.96, 1.0, 1.04], size=n)
    # Ghost walls (diameter D0, tangent to each other) just touching the outermost lattice
    # sites, so the packing stays confined and dense at every size.
    rw = 0.5 * D0
    left, right = a - D0, (cols + 0.5) * a + D0
    bottom, top = h - D0, rows * h + D0
    xs = np.arange(left, right + 0.5 * D0, D0)
    ys = np.arange(bottom + D0, top - 0.5 * D0, D0)
    walls = np.vstack([np.column_stack([xs, np.full(len(xs), bottom)]),
                       np.column_stack([xs, np.full(len(xs), top)]),
                       np.column_stack([np.full(len(ys), left), ys]),
                       np.column_stack([np.full(len(ys), right), ys])])
    width, height = right - left, top - bottom
    X = np.vstack([x, walls])
    R = np.concatenate([rad, np.full(len(walls), rw)])
    role = np.array([FREE] * n + [WALL] * len(walls))
    return System(x=X, v=np.zeros((len(X), 2)), omega=np.zeros(len(X)), radius=R,
                  mass=AREAL * math.pi * R**2, role=role,
                  box=(left - 3 * D0, right + 3 * D0, bottom - 3 * D0, top + 3 * D0))


def timestep() -> float:
    m = AREAL * math.pi * (0.48 * D0) ** 2
    return LAW.contact_time(m / 2) / 50


def settle(system: System, dt: float, steps: int) -> System:
    """Relax the confined packing towards mechanical equilibrium with FIRE (Bitzek et al.,
    PRL 97, 170201 (2006)) at fixed dt: velocities are mixed towards the force direction while
    the power F.v is positive and zeroed when it turns negative.  The returned System is at
    rest (v, omega zero), the same start for both engines."""
    from lammpsgran.engines.numpy import integrate
    model, st = integrate.make_model(system, LAW, dt, GRAVITY)
    integrate.setup(st, model)
    nf = model.n_free
    alpha, since = 0.1, 0
    for _ in range(steps):
        integrate.step(st, model)
        v, f = st.v[:, :nf], st.f[:, :nf]
        if float(np.sum(v * f)) > 0.0:
            vn = math.sqrt(float(np.sum(v * v)))
            fn = math.sqrt(float(np.sum(f * f))) or 1.0
            v *= 1.0 - alpha
            v += (alpha * vn / fn) * f
            since += 1
            if since > 5:
                alpha *= 0.99
        else:
            v[:] = 0.0
            st.omega[:nf] = 0.0
            alpha, since = 0.1, 0
    out = system.copy()
    inv = np.argsort(model.perm)
    out.x = st.x[:, inv].T.copy()
    out.v[:] = 0.0
    out.omega[:] = 0.0
    return out


def contacts_per_disk(system: System) -> float:
    from lammpsgran.engines.numpy import integrate
    model, st = integrate.make_model(system, LAW, 1e-6)
    integrate.setup(st, model)
    t = integrate.pair_terms(st, model, update_history=False)
    free = model.n_free
    touching = np.bincount(t.i, minlength=model.n) + np.bincount(t.j, minlength=model.n)
    return float(touching[:free].mean())


def lammps_plan(system: System, dt: float, steps: int):
    """lammpsgran's own deck for this System (a box scene with its System replaced)."""
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.model import load_scene
    scene = load_scene({"name": "bench", "domain": {"shape": "box", "width": 0.1, "height": 0.1},
                        "walls": {"kind": "ghost", "spacing": "tangent"},
                        "particles": {"count": 10, "diameters": [D0], "density": 1200.0,
                                      "thickness": 0.003},
                        "contact": {"model": "hooke", "kn": LAW.kn, "gamma_n": LAW.gamma_n,
                                    "gamma_t": LAW.gamma_t, "mu": LAW.mu},
                        "run": {"dt": dt, "steps": steps, "dump_every": steps + 1,
                                "gravity": list(GRAVITY)}})
    plan = make_plan(scene)
    return dataclasses.replace(plan, system=system, law=LAW, dt=dt, steps=steps,
                               dump_every=steps + 1, energy_limit=1e30)


def time_lammps(system: System, dt: float, steps: int) -> tuple[float, dict]:
    from lammpsgran.engines.lammps.deck import render
    from lammpsgran.engines.lammps.runner import run_inprocess
    plan = lammps_plan(system, dt, steps)
    with tempfile.TemporaryDirectory() as tmp:
        run_inprocess(render(plan, inline_atoms=True), Path(tmp), steps)
        log = (Path(tmp) / "log.lammps").read_text()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms",
                  log)
    loop, procs, nsteps, natoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
    neigh = re.search(r"Neighbor list builds = (\d+)", log)
    cpu = re.search(r"([0-9.]+)% CPU use", log)
    share = float(cpu[1]) / 100.0 if cpu else float("nan")
    return loop / (nsteps * natoms) * 1e9, {"procs": procs, "atoms": natoms,
                                           "loop_time": loop,
                                           "cpu_ns": loop * share / (nsteps * natoms) * 1e9,
                                           "neighbor_builds": int(neigh[1]) if neigh else None}


def time_numpy(system: System, dt: float, steps: int) -> tuple[float, dict]:
    from lammpsgran.engines.numpy import simulate
    with tempfile.TemporaryDirectory() as tmp:
        res = simulate(system, LAW, gravity=GRAVITY, dt=dt, steps=steps, dump_every=steps + 1,
                       rundir=Path(tmp))
    assert res["status"] == "ok", res["message"]
    return res["ns_per_atom_step"], {"run_time": res["run_time"],
                                     "cpu_ns": res["run_cpu_time"] / (steps * system.n) * 1e9,
                                     "neighbor_builds": res["neighbor_rebuilds"]}


def peak_rss_mb() -> float:
    """Peak resident memory of this process [MB]: VmHWM, which starts afresh at exec (unlike
    ru_maxrss, which a child inherits from the parent it was forked from)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def size_point(n: int, steps: int, repeats: int = 3) -> dict:
    """NumPy engine alone at n disks (run in a fresh process for its peak memory), the
    fastest of ``repeats`` runs: on this shared machine one run's cost drifts by 30% from
    one second to the next, far more than the sizes differ."""
    dt = timestep()
    s = settle(packing(n), dt, SETTLE)
    runs = [time_numpy(s, dt, steps) for _ in range(max(1, repeats))]
    ns, info = min(runs, key=lambda t: t[0])
    peak_mb = peak_rss_mb()
    return {"n": n, "atoms": s.n, "ns_per_atom_step": ns, "peak_mb": peak_mb,
            "contacts_per_disk": contacts_per_disk(s), "runs": [t[0] for t in runs],
            **info, "cpu_ns": min(t[1]["cpu_ns"] for t in runs)}


def _load_tree(root: Path) -> dict:
    """The NumPy engine of another lammpsgran checkout ``root`` (e.g. ``git worktree add
    /tmp/base HEAD``), imported beside this one: its modules are taken out of sys.modules
    again, so this tree's stay in place."""
    import importlib
    mine = {k: m for k, m in sys.modules.items() if k == "lammpsgran" or k.startswith("lammpsgran.")}
    for k in mine:
        del sys.modules[k]
    sys.path.insert(0, str(root))
    try:
        mods = {"integrate": importlib.import_module("lammpsgran.engines.numpy.integrate"),
                "engine": importlib.import_module("lammpsgran.engines.numpy.engine"),
                "laws": importlib.import_module("lammpsgran.laws")}
        where = Path(mods["integrate"].__file__).resolve()
        if not where.is_relative_to(Path(root).resolve()):
            raise SystemExit(f"--against {root}: imported {where} instead")
    finally:
        sys.path.remove(str(root))
        for k in [k for k in sys.modules if k == "lammpsgran" or k.startswith("lammpsgran.")]:
            del sys.modules[k]
        sys.modules.update(mine)
    return mods


def against(other: Path, n: int, steps: int, rounds: int) -> int:
    """The NumPy engine's step loop of this tree and of ``other``, in one process, on the
    same settled packing, in interleaved rounds of ``steps`` steps (CPU time): a 5% change
    shows through the machine's 30% drift, which separate runs cannot resolve.  The disks
    get a small velocity pattern first (|v| <= 1 mm/s) so that dashpot and friction act.
    Also says whether the two trajectories are bit for bit the same."""
    from lammpsgran.engines.numpy import engine, integrate
    dt = timestep()
    system = settle(packing(n), dt, SETTLE)
    trees = [("this tree", {"integrate": integrate, "engine": engine,
                            "laws": sys.modules["lammpsgran.laws"]}),
             (str(other), _load_tree(other))]
    engine.tune_allocator()
    runs = []
    for name, mods in trees:
        law = mods["laws"].make_law(LAW.model, **{k: getattr(LAW, k) for k in LAW.parameters
                                                   if hasattr(LAW, k)})
        model, state = mods["integrate"].make_model(system, law, dt, GRAVITY)
        mods["integrate"].setup(state, model)
        state.v[:, :model.n_free] += 1e-3 * np.sin(np.arange(model.n_free))
        runs.append((name, mods["integrate"], model, state, []))
    for _ in range(rounds):
        for name, integ, model, state, cost in runs:
            c = time.process_time()
            for _ in range(steps):
                integ.step(state, model)
            cost.append((time.process_time() - c) / (steps * model.n) * 1e9)
    print(f"NumPy step loop at {system.n} atoms, {rounds} interleaved rounds of {steps} steps, "
          "CPU ns/atom-step:")
    for name, _, _, _, cost in runs:
        print(f"  {name:40s} min {min(cost):7.1f}   20th percentile "
              f"{np.percentile(cost, 20):7.1f}   median {np.median(cost):7.1f}")
    a, b = runs[0][3], runs[1][3]
    same = all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("x", "v", "omega", "f"))
    gap = float(np.abs(a.x - b.x).max()) / D0
    print(f"  ratio of medians {np.median(runs[0][4]) / np.median(runs[1][4]):.3f}; "
          f"trajectories after {rounds * steps} steps: "
          + ("bit for bit the same" if same else f"differ by up to {gap:.2e} diameters"))
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=20000)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--settle", type=int, default=SETTLE)
    p.add_argument("--sizes", default="1000,10000,100000")
    p.add_argument("--repeats", type=int, default=3,
                   help="alternating runs of each engine at --n (default 3)")
    p.add_argument("--size-repeats", type=int, default=3,
                   help="runs per size, the fastest kept (default 3)")
    p.add_argument("--size-point", type=int, help=argparse.SUPPRESS)
    p.add_argument("--json", help="also write the figures to this file")
    p.add_argument("--against", type=Path, metavar="TREE",
                   help="instead: time the NumPy step loop of this tree against the lammpsgran "
                        "checkout TREE in one process, interleaved (at --n disks)")
    p.add_argument("--rounds", type=int, default=40, help="rounds for --against (default 40)")
    args = p.parse_args(argv)
    if args.against:
        return against(args.against, args.n, max(1, min(args.steps, int(4e5 / args.n))),
                       args.rounds)
    if args.size_point:
        print(json.dumps(size_point(args.size_point, args.steps, args.size_repeats)))
        return 0

    dt = timestep()
    t0 = time.perf_counter()
    system = settle(packing(args.n), dt, args.settle)
    z = contacts_per_disk(system)
    print(f"packing: {args.n} disks + {system.n - args.n} wall disks, {z:.2f} contacts per disk "
          f"after {args.settle} settling steps ({time.perf_counter() - t0:.0f} s); dt = {dt:.3e} s; "
          f"law {LAW.model} kn={LAW.kn:g} gamma_n={LAW.gamma_n:g} gamma_t={LAW.gamma_t:g} "
          f"mu={LAW.mu:g}")
    lam, npy = [], []
    for _ in range(max(1, args.repeats)):
        lam.append(time_lammps(system, dt, args.steps))
        npy.append(time_numpy(system, dt, args.steps))
    (l_ns, l_info) = min(lam, key=lambda t: t[0])
    (n_ns, n_info) = min(npy, key=lambda t: t[0])
    ratio = n_ns / l_ns
    paired = float(np.median([b[0] / a[0] for a, b in zip(lam, npy)]))
    l_cpu = min(t[1]["cpu_ns"] for t in lam)
    n_cpu = min(t[1]["cpu_ns"] for t in npy)
    print(f"{'engine':8s} {'ns/atom-step':>13s}  (all runs)         CPU ns/atom-step  "
          f"neighbour builds")
    print(f"{'LAMMPS':8s} {l_ns:13.1f}  ({', '.join(f'{t[0]:.1f}' for t in lam)})  {l_cpu:8.1f}  "
          f"{l_info['neighbor_builds']}   [1 MPI rank, {l_info['atoms']} atoms, {args.steps} steps]")
    print(f"{'NumPy':8s} {n_ns:13.1f}  ({', '.join(f'{t[0]:.1f}' for t in npy)})  {n_cpu:8.1f}  "
          f"{n_info['neighbor_builds']}")
    print(f"ratio NumPy / LAMMPS = {ratio:.2f}   (target <= 1.5, aim 1.0); median of the "
          f"{len(lam)} paired runs {paired:.2f}; CPU time {n_cpu / l_cpu:.2f}")

    sizes = []
    for n in [int(s) for s in args.sizes.split(",") if s]:
        steps = max(100, min(args.steps, int(5e7 / n)))
        out = subprocess.run([sys.executable, __file__, "--size-point", str(n),
                              "--steps", str(steps), "--size-repeats", str(args.size_repeats)],
                             capture_output=True, text=True, check=True)
        sizes.append(json.loads(out.stdout.strip().splitlines()[-1]))
        q = sizes[-1]
        print(f"NumPy at {n:>7d} disks: {q['ns_per_atom_step']:7.1f} ns/atom-step "
              f"(CPU {q['cpu_ns']:6.1f}), peak memory {q['peak_mb']:6.0f} MB, {q['contacts_per_disk']:.2f} contacts/disk, "
              f"{q['neighbor_builds']} neighbour builds in {steps} steps")
    if sizes:
        c = [q["ns_per_atom_step"] for q in sizes]
        spread = max(c) / min(c) - 1
        cc = [q["cpu_ns"] for q in sizes]
        print(f"cost spread across sizes: {100 * spread:.0f}% (target within 20%); "
              f"in CPU time {100 * (max(cc) / min(cc) - 1):.0f}%")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "n": args.n, "steps": args.steps, "dt": dt, "contacts_per_disk": z,
            "lammps_ns": l_ns, "numpy_ns": n_ns, "ratio": ratio, "lammps_runs": [t[0] for t in lam],
            "numpy_runs": [t[0] for t in npy], "paired_ratio_median": paired,
            "lammps_cpu_ns": l_cpu, "numpy_cpu_ns": n_cpu, "cpu_ratio": n_cpu / l_cpu,
            "sizes": sizes}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
