"""The window over which LAMMPS and the NumPy engine are compared, chosen from the scene.

A comparison of free flight cannot fail, so the window must hold what the scene is about
(:func:`lammpsgran.scene.kind.scene_kind` decides which kind it is):

* **collision scene** (few disks): the scene's run up to the end of its first contact
  episode -- the first step any free disk feels a contact force, to the first step after
  it at which none does -- plus a margin of ``max(2 x the episode, a quarter of the steps
  to its end)``, so the disks are seen apart again.  Found by a scout: the NumPy engine
  (running the law as the deck runs it) stepped in memory, no files.  A contact that lasts
  the whole scene (a disk at rest on the floor, a Lennard-Jones pair) gives the scene's own
  steps.  The dump interval resolves the episode with :data:`FRAMES_PER_CONTACT` frames
  (fewer if the window would need more than :data:`MAX_FRAMES`).
* **flow** (many disks, chaotic): until the chaos baseline -- the NumPy engine against
  itself with every free disk nudged by one ulp -- has lost agreement to
  :data:`lammpsgran.verify.divergence.TOLERANCE` (the engines' rounding differences grow no
  faster than that), plus :data:`FLOW_MARGIN` of it, so the page shows whether LAMMPS
  against NumPy separates at the baseline's rate.  The two NumPy runs step in lockstep in
  memory; their frame-by-frame difference is the baseline the page draws.

Both are capped at the scene's own steps (``run.duration``).  The scout's cost is one NumPy
run over the window (two for a flow), measured here at 50-160 us per step for the built-in
scenes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lammpsgran.scene.kind import COLLISION, FLOW, scene_kind
from lammpsgran.verify.divergence import relative_difference

FRAMES_PER_CONTACT = 20   # dumped frames over the first contact episode (at least)
TARGET_FRAMES = 200       # dumped frames over a window without an episode to resolve
MAX_FRAMES = 2000         # at most (a slow approach to a short contact would dump ~10^4)
FLOW_MARGIN = 0.25        # a flow's window runs 25% past the baseline's loss of agreement
CHECK_EVERY = 10          # steps between the lockstep runs' comparisons (flows)


@dataclass
class Window:
    """The compared steps and why.  ``kind``: "collision" or "flow"; ``steps``, ``dump_every``;
    ``rule``: one sentence for the page; ``first_contact``, ``contact_end``: the scout's
    steps of the first contact episode (None: no contact / it did not end); ``horizon``: the
    step at which the chaos baseline lost agreement (flows; None if it never did);
    ``baseline``: that baseline's frame-by-frame difference (a
    :class:`lammpsgran.verify.divergence.Divergence`, flows only)."""

    kind: str
    steps: int
    dump_every: int
    rule: str
    first_contact: int | None = None
    contact_end: int | None = None
    horizon: int | None = None
    baseline: object = None
    scene_steps: int = 0

    def to_dict(self) -> dict:
        return {"kind": self.kind, "steps": self.steps, "dump_every": self.dump_every,
                "rule": self.rule, "first_contact_step": self.first_contact,
                "contact_end_step": self.contact_end, "chaos_horizon_step": self.horizon,
                "scene_steps": self.scene_steps}


def _engine_state(plan, system=None):
    """(model, state, scheme) of the NumPy engine for ``plan`` (its law as given), after the
    settling stage and the step-0 forces, exactly as :func:`engines.numpy.engine.simulate`
    starts."""
    from lammpsgran.engines.numpy import integrate
    from lammpsgran.engines.numpy.engine import make_scheme, settle
    from lammpsgran.integrators import DEFAULT
    model, state = integrate.make_model(system if system is not None else plan.system,
                                        plan.law, plan.dt, plan.gravity,
                                        wall_law=plan.wall_law)
    scheme = make_scheme(plan.notes.get("integrator", DEFAULT))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        if plan.settle_steps:
            settle(state, model, plan.settle_steps, max(1, plan.settle_every),
                   plan.energy_limit)
        scheme.setup(state, model)
    return model, state, scheme


def _touching(state, model) -> bool:
    """Does any free disk feel a contact (or pair) force?  Exact: without one the summed
    pair forces are 0.0 and the force is gravity's to the bit."""
    nf = model.n_free
    f = state.f[:, :nf]
    if np.any(f[0] != model.gforce[0]) or np.any(f[1] != model.gforce[1]):
        return True
    return bool(model.touching and np.any(state.torque[:nf] != 0.0))


def collision_window(plan) -> Window:
    """The window of a collision scene (module docstring); ``plan``: the NumPy engine's
    (the law as the deck runs it)."""
    model, state, scheme = _engine_state(plan)
    n = plan.steps
    first = 0 if _touching(state, model) else None
    end = None
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        while state.step < n:
            scheme.step(state, model)
            touching = _touching(state, model)
            if first is None and touching:
                first = state.step
            elif first is not None and not touching:
                end = state.step
                break
    if first is None:
        return Window(COLLISION, n, max(1, n // TARGET_FRAMES), "no contact in the scene's "
                      f"{n} steps: the whole scene is compared", scene_steps=n)
    if end is None:
        return Window(COLLISION, n, max(1, n // TARGET_FRAMES), f"the contact begun at step "
                      f"{first} lasts the whole scene: its {n} steps are compared",
                      first_contact=first, scene_steps=n)
    episode = end - first
    steps = min(n, end + max(2 * episode, math.ceil(end / 4)))
    every = max(1, min(episode // FRAMES_PER_CONTACT, steps // TARGET_FRAMES),
                math.ceil(steps / MAX_FRAMES))
    return Window(COLLISION, steps, every, f"up to the end of the first contact episode "
                  f"(steps {first}-{end}) and a margin of max(2 x the episode, a quarter "
                  "of the steps to its end)", first_contact=first, contact_end=end,
                  scene_steps=n)


def nudged(system):
    """A copy of ``system`` with each free disk's coordinates moved by one ulp (about 1e-16
    relative, the size of the rounding differences between the engines), in random
    directions (seed 0): the chaos baseline's start."""
    out = system.copy()
    free = out.free
    sign = np.random.default_rng(0).choice([-np.inf, np.inf], size=(int(free.sum()), 2))
    out.x[free] = np.nextafter(out.x[free], sign)
    return out


def flow_window(plan, diameter: float, tol: float) -> Window:
    """The window of a flow (module docstring); ``plan``: the NumPy engine's; ``diameter``
    [m]: the unit of position differences; ``tol``: the agreement the baseline must lose."""
    from lammpsgran.verify.divergence import Divergence
    ma, a, sa = _engine_state(plan)
    mb, b, sb = _engine_state(plan, nudged(plan.system))
    n = plan.steps
    rows, horizon, stop = [], None, n

    def record():
        rows.append((a.step, float(np.max(np.abs(a.x - b.x), initial=0.0)) / diameter,
                     relative_difference(a.v, b.v), relative_difference(a.omega, b.omega),
                     relative_difference(a.f, b.f)))
    record()
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        while a.step < stop:
            sa.step(a, ma)
            sb.step(b, mb)
            if a.step % CHECK_EVERY == 0 or a.step == stop:
                record()
                if horizon is None and not rows[-1][1] <= tol:
                    horizon = a.step
                    stop = min(n, math.ceil(horizon * (1 + FLOW_MARGIN)))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    base = Divergence(arr[:, 0].astype(int), arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4])
    if horizon is None:
        rule = (f"the chaos baseline kept {tol:g} of a diameter over the scene's {n} steps: "
                "all are compared")
    else:
        rule = (f"until the chaos baseline (NumPy against NumPy nudged by one ulp) lost "
                f"{tol:g} of a diameter (step {horizon}), and {FLOW_MARGIN:.0%} more")
    return Window(FLOW, stop, max(1, stop // TARGET_FRAMES), rule, horizon=horizon,
                  baseline=base, scene_steps=n)


def choose_window(numpy_plan, diameter: float, tol: float) -> Window:
    """The comparison window for the scene of ``numpy_plan`` (the plan the NumPy engine runs:
    the deck's law), by its kind (:func:`lammpsgran.scene.kind.scene_kind`)."""
    if scene_kind(int(numpy_plan.system.free.sum())) == FLOW:
        return flow_window(numpy_plan, diameter, tol)
    return collision_window(numpy_plan)


def given_window(plan, steps: int, dump_every: int | None) -> Window:
    """A window the user gave (``--steps``): compared as asked, whatever it holds."""
    kind = scene_kind(int(plan.system.free.sum()))
    return Window(kind, int(steps), int(dump_every or max(1, steps // TARGET_FRAMES)),
                  f"{steps} steps, as asked (--steps)", scene_steps=plan.steps)
