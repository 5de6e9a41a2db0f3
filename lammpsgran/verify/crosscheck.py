"""``lammpsgran compare``: run a scene in LAMMPS and in the NumPy engine and compare them.

Both engines start from the same :class:`~lammpsgran.setup.system.System` (one Plan), so any
difference is a difference in the physics they apply.  They run over the window the scene
calls for (:mod:`lammpsgran.verify.window`), or the steps asked for; the result says whether
that window exercised a contact at all (a comparison of free flight cannot fail), whether the
engines agreed to the last bit, and where they first did not.  For every dumped frame the report
gives the largest relative difference in positions (per diameter), velocities, angular
velocities and forces, and how long positions agree to ``TOLERANCE`` (1e-9 of a diameter).

Many-disk runs are chaotic: two runs that differ by one rounding error (the order in which
contact forces are summed differs between the engines) separate exponentially, by a factor
``exp(lambda t)``.  So agreement to 1e-9 holds for a while and then goes; the report says
until when.  To tell chaos from a physics difference, the NumPy engine is also run against
itself with the positions of the free disks nudged by one ulp (~1e-16 relative) (``perturbed``): if
LAMMPS-vs-NumPy separates no faster than NumPy-vs-nudged-NumPy, the engines agree up to
rounding.

The exact ``ciamarra`` law (damping only while approaching) runs in LAMMPS as lammpsgran's
``gran/ciamarra`` plugin, so both engines run it.  Where the plugin cannot be built the deck
falls back to ``gran/hooke`` with the equivalent-restitution damping; a ciamarra scene is then
compared like for like (NumPy running that same mapped Hooke law), and the exact law is run as
well and reported separately (it is not expected to agree to 1e-9).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lammpsgran.rundir import format as rd
from lammpsgran.rundir.manifest import Manifest
from lammpsgran.laws import ContactLaw
from lammpsgran.plotting import save_figure, write_json

# the frame-by-frame difference of two runs has its own module (the window's chaos baseline
# uses it too); its names are this module's as well
from lammpsgran.verify.divergence import (  # noqa: F401
    TOLERANCE, Divergence, divergence, relative_difference)


def contact_agreement(dir_a, dir_b) -> dict:
    """Largest relative difference of the per-contact forces where the contact sets agree."""
    worst, frames, same = 0.0, 0, 0
    for ca, cb in zip(rd.iter_contacts(dir_a), rd.iter_contacts(dir_b)):
        frames += 1
        if len(ca.id1) != len(cb.id1) or np.any(ca.id1 != cb.id1) or np.any(ca.id2 != cb.id2):
            break
        same += 1
        if len(ca.id1):
            scale = max(float(np.abs(ca.fn).max()), 1e-300)
            worst = max(worst, float(np.abs(ca.fn - cb.fn).max()) / scale,
                        float(np.abs(ca.ft_vec - cb.ft_vec).max()) / scale)
    return {"frames": frames, "frames_with_same_contacts": same, "max_rel_force": worst}


@dataclass
class CompareResult:
    """What :func:`compare` found.  ``window``: the compared steps and why
    (:class:`lammpsgran.verify.window.Window`); ``activity``: what the window's contacts held
    (LAMMPS's dumps, :class:`lammpsgran.analysis.collision.ContactActivity`); ``collision``:
    the first binary collision measured in each engine's run (``{"lammps": ..., "numpy":
    ...}``, each a :class:`lammpsgran.analysis.collision.Collision` dict or the reason there
    is none); ``perturbed``: the chaos baseline (None for a collision scene, which is not
    chaotic over its window)."""

    scene: str
    steps: int
    dt: float
    law: dict
    numpy_law: dict
    diameter: float
    engines: Divergence
    perturbed: Divergence | None
    contacts: dict
    out_dir: Path
    exact: dict = field(default_factory=dict)
    lammps_status: str = ""
    numpy_status: str = ""
    window: object = None
    activity: object = None
    collision: dict = field(default_factory=dict)

    @property
    def agree_until(self) -> int | None:
        """The last dumped step up to which the engines' positions agree within
        :data:`lammpsgran.verify.divergence.TOLERANCE` (None: not even at step 0)."""
        return self.engines.agree_until()

    @property
    def max_position_difference(self) -> float:
        """The largest position difference between the engines over the window, relative
        to a diameter (as :data:`lammpsgran.verify.divergence.TOLERANCE` is)."""
        return float(self.engines.position.max(initial=0.0))

    @property
    def exercised(self) -> bool:
        """The window held a contact carrying a force (else it compared free flight)."""
        return bool(self.activity is not None and self.activity.exercised)

    @property
    def bit_identical(self) -> bool:
        """Every dumped position, velocity, spin and force, and every per-contact force, the
        same to the last bit in both engines over the whole window."""
        e = self.engines
        return bool(len(e.steps) and all(not np.any(getattr(e, k)) for k in
                                         ("position", "velocity", "omega", "force"))
                    and self.contacts.get("max_rel_force", 1.0) == 0.0
                    and self.contacts.get("frames") == self.contacts.get(
                        "frames_with_same_contacts"))

    @property
    def first_difference_step(self) -> int | None:
        """The first dumped step at which any dumped quantity differs (None: none does)."""
        e = self.engines
        bad = (e.position > 0) | (e.velocity > 0) | (e.omega > 0) | (e.force > 0)
        return int(e.steps[np.argmax(bad)]) if bad.any() else None

    def summary(self) -> str:
        """The text ``lammpsgran compare`` prints: the window, its activity, where the
        engines agree and the first collision's e and t_c in each."""
        a = self.agree_until
        w = self.window
        lines = [f"compare {self.scene}: {self.steps} steps of {self.dt:.4g} s, law "
                 f"{self.law['model']} (NumPy ran {self.numpy_law['model']})"]
        if w is not None:
            lines.append(f"  window ({w.kind} scene): {w.rule}")
        if self.activity is not None:
            lines.append(f"  contacts: {self.activity.describe()}")
        if not self.exercised:
            lines.append("  NOT EXERCISED: no contact force in the window, so the engines' "
                         "agreement says nothing about their contact laws")
        lines += [f"  lammps: {self.lammps_status}; numpy: {self.numpy_status}"]
        if self.bit_identical:
            lines.append(f"  identical to the last bit over all {len(self.engines.steps)} "
                         "dumped frames and every contact")
        else:
            lines += [f"  first difference at step {self.first_difference_step}; max position "
                      f"difference {self.max_position_difference:.3e} of a diameter; "
                      f"within {TOLERANCE:g} up to step {a}",
                      f"  max relative difference: velocity "
                      f"{self.engines.velocity.max(initial=0):.3e},"
                      f" omega {self.engines.omega.max(initial=0):.3e},"
                      f" force {self.engines.force.max(initial=0):.3e}"]
        if self.perturbed is not None:
            lines.append(f"  NumPy vs NumPy nudged by 1 ulp: within {TOLERANCE:g} up to step "
                         f"{self.perturbed.agree_until()}")
        for eng, c in self.collision.items():
            if "reason" not in c:
                lines.append(f"  first collision ({eng}): e = {c['restitution']:.5f}, t_c = "
                             f"{c['contact_time']:.5g} s")
        if self.exact:
            lines.append(f"  exact ciamarra law vs LAMMPS (hooke fallback): max position difference "
                         f"{self.exact['max_position_difference']:.3e} of a diameter")
        lines.append(f"  report: {self.out_dir / 'compare.json'}, plot: "
                     f"{self.out_dir / 'compare.png'}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """What ``compare.json`` holds (see the compare-engines how-to)."""
        act = self.activity.to_dict() if self.activity is not None else None
        return {"scene": self.scene, "steps": self.steps, "dt": self.dt, "law": self.law,
                "numpy_law": self.numpy_law, "diameter": self.diameter,
                "window": self.window.to_dict() if self.window is not None else None,
                "exercised": self.exercised, "activity": act,
                "bit_identical": self.bit_identical,
                "first_difference_step": self.first_difference_step,
                "tolerance": TOLERANCE, "agree_until": self.agree_until,
                "max_position_difference": self.max_position_difference,
                "engines": self.engines.to_dict(),
                "perturbed": self.perturbed.to_dict() if self.perturbed is not None else None,
                "contacts": self.contacts, "collision": self.collision, "exact": self.exact,
                "lammps_status": self.lammps_status, "numpy_status": self.numpy_status}


def _scene_data(scene, overrides, steps, dump_every) -> dict:
    """The scene as a TOML dict with the overrides, ``run.steps`` and ``run.dump_every``."""
    from lammpsgran.scene.model import apply_overrides, scene_data
    data = apply_overrides(scene_data(scene), list(overrides or []))
    run = data.setdefault("run", {})
    if steps is not None:
        run.pop("duration", None)
        run["steps"] = int(steps)
    if dump_every is not None:
        run["dump_every"] = int(dump_every)
    return data


def like_for_like(plan) -> tuple[ContactLaw, ContactLaw | None]:
    """The laws (the grains', the walls') the NumPy engine runs to mirror the deck: the
    plan's, or, where a plugin style they need could not be built (``plan.notes
    ["lammps_plugin"]``), the stock styles the deck fell back to (ciamarra -> its gran/hooke
    mapping)."""
    from lammpsgran.engines.lammps.runner import LammpsEngine
    return LammpsEngine.laws_run(plan)


@dataclass
class BothRuns:
    """One scene run by both engines from the same System (NumPy running the deck's law)."""

    plan: object
    numpy_plan: object
    lammps_dir: Path
    numpy_dir: Path
    lammps_manifest: Manifest
    numpy_manifest: Manifest
    diameter: float     # the largest free diameter [m], the unit of position differences


def run_both(scene, out, *, progress: bool = False) -> BothRuns:
    """Run a validated ``scene`` in LAMMPS (``out/lammps``) and in the NumPy engine
    (``out/numpy``) from one Plan; the NumPy engine runs the law as LAMMPS does
    (:func:`like_for_like`)."""
    from lammpsgran.engines.orchestrator import prepare, run_plan
    out = Path(out)
    plan, ldir = prepare(scene, out / "lammps", engine="lammps")
    m_l = run_plan(plan, ldir, engine="lammps", progress=progress)
    law, wall_law = like_for_like(plan)
    nplan = dataclasses.replace(plan, law=law, wall_law=wall_law)
    _, ndir = prepare(scene, out / "numpy", engine="numpy")
    m_n = run_plan(nplan, ndir, engine="numpy", progress=progress)
    return BothRuns(plan, nplan, ldir, ndir, m_l, m_n, _diameter(plan.system))


def compare(scene, steps: int | None = None, out_dir="compare-out", *, overrides=None,
            dump_every: int | None = None, progress: bool = False) -> CompareResult:
    """Run ``scene`` in both engines from the same System; write and return the comparison.

    ``steps`` None: the window is chosen from the scene
    (:func:`lammpsgran.verify.window.choose_window`: a collision scene to the end of its
    first contact episode and a margin, a flow until the chaos baseline loses agreement);
    else exactly ``steps`` steps, whatever they hold.  ``dump_every``: the compared frames'
    interval (default: the window's).  The result says whether the window was exercised
    (a contact carried a force), whether the engines agreed to the last bit, and the first
    step they did not.

    ``out_dir`` gets ``lammps/``, ``numpy/`` (``numpy-perturbed/`` for a flow compared over
    given steps, and ``numpy-exact/`` for ciamarra) run directories, ``compare.json``,
    ``compare.csv`` and ``compare.png``.
    """
    from lammpsgran.analysis.collision import contact_activity, first_collision
    from lammpsgran.engines.orchestrator import execute
    from lammpsgran.plan import make_plan
    from lammpsgran.scene.kind import FLOW
    from lammpsgran.scene.model import load_scene
    from lammpsgran.verify import window as win

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    from lammpsgran.engines.lammps.deck import resolve_plugin
    data = _scene_data(scene, overrides, None, None)
    full = make_plan(load_scene(data))
    # the scene's own timestep rule, whatever the window's length (a window of a few thousand
    # steps is no longer "a run of many contact times", and dt = "auto" would then take the
    # collision rule: the engines would be compared at a dt the scene never runs)
    rule = full.notes.get("dt_choice", {}).get("rule")
    if rule:
        data.setdefault("run", {})["dt_rule"] = rule
    if steps is not None:
        data = _scene_data(data, None, steps, None)
        full = make_plan(load_scene(data))
    resolve_plugin(full)      # the scout mirrors what the deck will run
    law, wall_law = like_for_like(full)
    nfull = dataclasses.replace(full, law=law, wall_law=wall_law)
    if steps is None:
        if progress:
            print(f"choosing the window: NumPy scout of {full.scene.name}", flush=True)
        w = win.choose_window(nfull, _diameter(full.system), TOLERANCE)
    else:
        w = win.given_window(full, steps, dump_every)
    if dump_every is not None:
        w.dump_every = int(dump_every)
    data = _scene_data(data, None, w.steps, w.dump_every)
    sc = load_scene(data)
    both = run_both(sc, out, progress=progress)
    plan, nplan, law = both.plan, both.numpy_plan, both.plan.law
    if plan.dt != full.dt or not np.array_equal(plan.system.x, full.system.x):
        raise RuntimeError("the comparison window changed the scene's dt or its disks")
    ldir, ndir, m_l, m_n, diameter = (both.lammps_dir, both.numpy_dir, both.lammps_manifest,
                                      both.numpy_manifest, both.diameter)
    perturbed = None
    if w.kind == FLOW:
        if w.baseline is not None:
            perturbed = w.baseline
        else:
            # the chaos baseline: the same engine, each free disk moved by one ulp (about
            # 1e-16 relative, the size of the rounding differences between the engines)
            pdir = out / "numpy-perturbed"
            execute(dataclasses.replace(nplan, system=win.nudged(plan.system)), pdir,
                    engine="numpy")
            perturbed = divergence(ndir, pdir, diameter)
    exact = {}
    if nplan.law is not law:   # LAMMPS ran a mapping: the exact law runs too
        edir = out / "numpy-exact"
        execute(plan, edir, engine="numpy")
        ed = divergence(ldir, edir, diameter)
        exact = {"max_position_difference": float(ed.position.max(initial=0.0)),
                 "divergence": ed.to_dict(),
                 "mapping": plan.notes.get("ciamarra_mapping", {})}
    collision = {}
    if w.kind != FLOW:
        runs = [("lammps", ldir), ("numpy", ndir)] + ([("numpy-exact", out / "numpy-exact")]
                                                      if exact else [])
        for eng, d in runs:
            c = first_collision(d)
            collision[eng] = c.to_dict()
    res = CompareResult(scene=sc.name, steps=plan.steps, dt=plan.dt, law=law.to_dict(),
                        numpy_law=nplan.law.to_dict(), diameter=diameter,
                        engines=divergence(ldir, ndir, diameter), perturbed=perturbed,
                        contacts=contact_agreement(ldir, ndir), out_dir=out, exact=exact,
                        lammps_status=f"{m_l.status} {m_l.message}".strip(),
                        numpy_status=f"{m_n.status} {m_n.message}".strip(),
                        window=w, activity=contact_activity(ldir), collision=collision)
    write_json(out / "compare.json", res.to_dict(), indent=2)
    e = res.engines
    np.savetxt(out / "compare.csv", np.column_stack([e.steps, e.position, e.velocity, e.omega,
                                                     e.force]),
               delimiter=",", header="step,position_per_diameter,velocity,omega,force",
               comments="")
    plot(res, out / "compare.png")
    return res


def _diameter(system) -> float:
    """The largest free diameter [m] (all disks' if none is free): the unit of position
    differences."""
    free = system.free
    return 2.0 * float(system.radius[free].max() if free.any() else system.radius.max())


def _defined(steps, y):
    """The (steps, values) where a relative difference is defined on a log scale (> 0): a
    difference of exactly zero is agreement to the bit, not a tiny measured number."""
    steps, y = np.asarray(steps), np.asarray(y, dtype=float)
    keep = y > 0
    return steps[keep], y[keep]


def plot(res: CompareResult, path: Path) -> Path:
    """The engines' largest relative differences frame by frame, drawn only where they are
    nonzero (log scale; no floor stands in for an exact zero), with the chaos baseline for
    a flow; an engine pair that agreed to the bit is said so on the figure."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    e = res.engines
    drawn = False
    for name, y in (("positions / diameter", e.position), ("velocities", e.velocity),
                    ("angular velocities", e.omega), ("forces", e.force)):
        xs, ys = _defined(e.steps, y)
        if len(xs):
            ax.semilogy(xs, ys, ".-", ms=3, label=f"{name} ({len(xs)} of {len(e.steps)} "
                        "frames nonzero)")
            drawn = True
    if res.perturbed is not None:
        xs, ys = _defined(res.perturbed.steps, res.perturbed.position)
        if len(xs):
            ax.semilogy(xs, ys, "k:", label="positions, NumPy vs NumPy nudged 1 ulp")
            drawn = True
    if res.exact:
        d = res.exact["divergence"]
        xs, ys = _defined(d["steps"], d["position"])
        if len(xs):
            ax.semilogy(xs, ys, "--", label="positions, exact ciamarra vs LAMMPS")
            drawn = True
    ax.set_xlim(0, max(int(e.steps[-1]) if len(e.steps) else 1, 1))
    act = res.activity
    flow = res.window is not None and res.window.kind == "flow"
    if act is not None and act.first_contact_step is not None and not flow:
        ax.axvline(act.first_contact_step, color="C3", lw=0.8, ls="--",
                   label=f"first contact (step {act.first_contact_step})")
    if drawn:
        ax.axhline(TOLERANCE, color="grey", lw=0.8, label=f"{TOLERANCE:g} (agreement bound)")
        ax.set_ylabel("largest relative difference")
        ax.legend(fontsize=7, loc="best")
    else:
        ax.set_yticks([])
        ax.text(0.5, 0.5, f"LAMMPS and NumPy identical to the last bit\nin all "
                f"{len(e.steps)} frames: no difference to plot", ha="center", va="center",
                transform=ax.transAxes)
        if act is not None and act.first_contact_step is not None and not flow:
            ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("step")
    ax.set_title(f"{res.scene}: LAMMPS vs NumPy ({res.numpy_law['model']})")
    fig.tight_layout()
    save_figure(fig, path, dpi=110, tight=False)
    return path
