"""What a run's contacts held, and its first collision measured: from the run directory.

:func:`contact_activity` -- how much contact a run (or a window of it) exercised, from
``contacts.dump``: *contact-steps* = sum over dumped frames of the contacts in the frame
times the dump interval (an estimate from the sampled frames: each dumped contact stands
for the ``dump_every`` steps around it), the *distinct contacts* (pairs of disk ids seen in
contact at least once), the *peak force* (largest normal-force magnitude dumped) [N], and
``exercised``: some contact carried a force.

:func:`first_collision` (or :class:`NoCollision`, saying why there is none;
:func:`collision_summary` sets it beside the exact law's values) -- the restitution and contact time of the run's first binary
collision, measured as the exact law defines them: the normal relative velocity at the
moment of touching and at the moment of separating, and the time between.  Those moments
fall between dumped frames; they are found exactly from the free flight on either side:
from the last frame before the contact and the first after it, each disk moves as a
projectile (``x + v t + g t^2 / 2`` for a free disk, at rest for a wall disk; velocity
Verlet integrates that exactly), and the touching time solves ``|x1(t) - x2(t)| = r1 + r2``.
So the measurement carries no dump-interval error, only the run's own.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from lammpsgran.rundir.reader import Run


@dataclass
class ContactActivity:
    """See the module docstring.  ``frames`` dumped, ``frames_with_contact``,
    ``contact_steps`` (estimate), ``distinct_contacts``, ``peak_force`` [N] and the step at
    which it was dumped, ``first_contact_step`` (first dumped frame with a contact, None),
    ``dump_every``."""

    frames: int
    frames_with_contact: int
    contact_steps: int
    distinct_contacts: int
    peak_force: float
    peak_force_step: int | None
    first_contact_step: int | None
    dump_every: int

    @property
    def exercised(self) -> bool:
        """A contact carried a force in the window (else the comparison held free flight)."""
        return self.contact_steps > 0 and self.peak_force > 0.0

    def to_dict(self) -> dict:
        """Every field, with :attr:`exercised`: ``compare.json``'s ``activity``."""
        return {**asdict(self), "exercised": self.exercised}

    def describe(self) -> str:
        """One sentence for reports: the contact-steps, the frames they come from, the
        distinct contacts and the peak force, or that the window held free flight only."""
        if not self.exercised:
            return (f"no contact in any of the {self.frames} dumped frames: the window held "
                    "free flight only")
        return (f"{self.contact_steps} contact-steps (from {self.frames_with_contact} of "
                f"{self.frames} dumped frames, every {self.dump_every} steps), "
                f"{self.distinct_contacts} distinct contact(s), peak normal force "
                f"{self.peak_force:.4g} N at step {self.peak_force_step}")


def contact_activity(rundir) -> ContactActivity:
    """:class:`ContactActivity` of a run directory's ``contacts.dump`` (every frame)."""
    run = rundir if isinstance(rundir, Run) else Run(rundir)
    every = int(run.manifest.dump_every or 1)
    frames = with_contact = rows = 0
    pairs: set = set()
    peak, peak_step, first = 0.0, None, None
    for c in run.contacts():
        frames += 1
        m = len(c.id1)
        if not m:
            continue
        f = np.abs(c.fn)
        if not np.any(f > 0):
            continue
        with_contact += 1
        rows += m
        first = c.step if first is None else first
        pairs.update(zip(c.id1.tolist(), c.id2.tolist()))
        k = int(np.argmax(f))
        if f[k] > peak:
            peak, peak_step = float(f[k]), int(c.step)
    return ContactActivity(frames, with_contact, rows * every, len(pairs), peak, peak_step,
                           first, every)


@dataclass
class Collision:
    """A binary collision measured from the dumps (module docstring): the pair ``ids``,
    ``m_eff`` [kg] (a wall disk is infinitely massive), ``with_wall``; ``t_touch``,
    ``t_separate`` [s]; ``v_in``, ``v_out`` [m/s]: the normal relative velocities then
    (approach negative); ``restitution`` = -v_out / v_in; ``contact_time`` [s]; the dumped
    ``first_frame_step`` and ``last_frame_step`` in contact; ``gravity_share``: the
    velocity gravity gives the pair during the contact, relative to the impact speed
    (``|g| t_c / |v_in|``; 0 without gravity): the exact law's e and t_c are those of a
    contact without an external force, so a measured value differs from them by about this
    much on top of the timestep's error."""

    ids: tuple[int, int]
    m_eff: float
    with_wall: bool
    t_touch: float
    t_separate: float
    v_in: float
    v_out: float
    first_frame_step: int
    last_frame_step: int
    gravity_share: float = 0.0
    r_eff: float = 0.0     # r_i r_j / (r_i + r_j) [m]

    @property
    def pair(self):
        """The :class:`~lammpsgran.laws.Pair` a law's exact collision is computed for: this
        one's ``m_eff``, ``r_eff`` and impact speed ``|v_in|``."""
        from lammpsgran.laws import Pair
        return Pair(self.m_eff, self.r_eff, abs(self.v_in))

    @property
    def restitution(self) -> float:
        """The measured coefficient of restitution ``-v_out / v_in``."""
        return -self.v_out / self.v_in

    @property
    def contact_time(self) -> float:
        """The measured contact time ``t_separate - t_touch`` [s]."""
        return self.t_separate - self.t_touch

    def to_dict(self) -> dict:
        """Every field, with ``restitution`` and ``contact_time``, as ``compare.json``
        records the collision."""
        return {**asdict(self), "restitution": self.restitution,
                "contact_time": self.contact_time}


def _touch_time(r, v, a, radsum: float, forward: bool) -> float | None:
    """The time ``t`` (after 0 when ``forward``, else before) nearest 0 at which
    ``|r + v t + a t^2 / 2| = radsum``: the roots of the quartic in ``t``."""
    coeffs = [0.25 * a @ a, v @ a, v @ v + r @ a, 2.0 * r @ v, r @ r - radsum * radsum]
    while coeffs and coeffs[0] == 0.0:
        coeffs = coeffs[1:]
    roots = np.roots(coeffs) if len(coeffs) > 1 else np.array([])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    real = real[real >= 0] if forward else real[real <= 0]
    if not real.size:
        return None
    return float(real.min() if forward else real.max())


@dataclass(frozen=True)
class NoCollision:
    """A run without a binary collision to measure, and why (no contact; several contacts at
    once; the contact did not end in the run; it began at the first frame)."""

    reason: str

    def __str__(self) -> str:
        return self.reason

    def to_dict(self) -> dict:
        """``{"reason": ...}``: how ``compare.json`` and :func:`collision_summary` record a
        collision that could not be measured."""
        return {"reason": self.reason}


def first_collision(rundir) -> Collision | NoCollision:
    """The run's first binary collision (:class:`Collision`), or :class:`NoCollision` saying
    why there is none to measure.  One pass over ``contacts.dump``, then only the two
    trajectory frames on either side of the contact are parsed."""
    run = rundir if isinstance(rundir, Run) else Run(rundir)
    before = pair = first_step = last = None
    for k, c in enumerate(run.contacts()):
        live = set(zip(c.id1[c.fn != 0].tolist(), c.id2[c.fn != 0].tolist())) \
            if len(c.id1) else set()
        if pair is None:
            if not live:
                before = k
                continue
            if len(live) > 1:
                return NoCollision(f"{len(live)} contacts begin at once (step {c.step}): no "
                                   "binary collision")
            if before is None:
                return NoCollision(f"in contact from the first frame (step {c.step}): no "
                                   "approach to measure")
            pair, first_step = next(iter(live)), c.step
        if live - {pair}:
            return NoCollision(f"another contact joins the first one at step {c.step}: no "
                               "binary collision to measure")
        if pair in live:
            last = c.step
            continue
        fr_before, fr_after = run.frames(frames={before, k})
        g = np.asarray(run.manifest.gravity, dtype=float)
        return _measure(run, run.roles(), g, pair, fr_before, fr_after, first_step, last)
    if pair is None:
        return NoCollision("no contact in the run")
    return NoCollision(f"the contact begun at step {first_step} had not ended by the run's "
                       "last frame")


def collision_summary(rundir) -> dict | None:
    """For a collision scene (:func:`lammpsgran.scene.kind.is_flow` false), the first binary
    collision measured (``measured``) against the exact law the engine ran (``exact``,
    :attr:`lammpsgran.rundir.reader.Run.law`: ciamarra in LAMMPS is the plugin's exact law, or
    the fallback's mapping) and their ``relative_error``; ``{"reason"}`` when there is none
    to measure; None for a flow."""
    import math
    from lammpsgran.scene.kind import is_flow
    run = rundir if isinstance(rundir, Run) else Run(rundir)
    if is_flow(run.manifest.n_free):
        return None
    c = first_collision(run)
    if isinstance(c, NoCollision):
        return c.to_dict()
    law = run.law
    out = {"measured": c.to_dict()}
    if law.touching:
        e, tc = law.collision(c.pair)
        out["exact"] = {"restitution": e, "contact_time": tc, "law": law.summary()}
        out["relative_error"] = {
            "restitution": c.restitution / e - 1.0 if e else math.nan,
            "contact_time": c.contact_time / tc - 1.0 if math.isfinite(tc) and tc else math.nan}
    return out


def _measure(run, roles, g, pair, before, after, first_step, last_step) -> Collision:
    i, j = (int(np.searchsorted(before.id, k)) for k in pair)
    free = [roles.get(int(before.type[k])) == "free" for k in (i, j)]
    acc = [g if f else np.zeros(2) for f in free]
    radsum = float(before.radius[i] + before.radius[j])

    def rel(fr):
        return fr.x[i] - fr.x[j], fr.v[i] - fr.v[j]
    a = acc[0] - acc[1]
    dt = run.dt
    r0, v0 = rel(before)
    r1, v1 = rel(after)
    t0 = _touch_time(r0, v0, a, radsum, forward=True)
    t1 = _touch_time(r1, v1, a, radsum, forward=False)
    t_touch = before.step * dt + (t0 if t0 is not None else 0.0)
    t_sep = after.step * dt + (t1 if t1 is not None else 0.0)

    def v_normal(r, v, t):
        p = r + v * t + 0.5 * a * t * t
        return float((v + a * t) @ (p / np.linalg.norm(p)))
    v_in = v_normal(r0, v0, t0 or 0.0)
    v_out = v_normal(r1, v1, t1 or 0.0)
    m = [float(before.mass[k]) for k in (i, j)]
    if all(free):
        m_eff = m[0] * m[1] / (m[0] + m[1])
    else:
        m_eff = m[0] if free[0] else m[1]
    share = float(np.linalg.norm(a)) * (t_sep - t_touch) / abs(v_in) if v_in else 0.0
    ri, rj = float(before.radius[i]), float(before.radius[j])
    return Collision((int(pair[0]), int(pair[1])), m_eff, not all(free), t_touch, t_sep,
                     v_in, v_out, int(first_step), int(last_step), share, ri * rj / (ri + rj))
