"""Assertions on run directories of either engine, whose failures read as physics.

Each takes a run (a :class:`~lammpsgran.rundir.reader.Run`, e.g. from the ``lammpsgran_run``
fixture, or a run-directory path) and raises :class:`CheckFailed` (an ``AssertionError``)
with a headline and a short table.  Bad input (not a run directory, a run cut short, an
engine or scene that cannot run) fails the same way, saying what and why.

=========================  ==============================================================
check                      against
=========================  ==============================================================
assert_engines_agree       LAMMPS and the NumPy engine run from one System
                           (:func:`lammpsgran.verify.crosscheck.run_both`)
assert_restitution         the analytic e of the run's law for the pair's m_eff
assert_contact_time        the analytic t_c of the same (:mod:`lammpsgran.laws.collision`)
assert_energy_conserved    the total energy at the first frame (``thermo.csv``)
assert_airy                Frocht's closed form for diametral compression
                           (:mod:`lammpsgran.elastic.closed_forms`)
assert_steady              the steady-state criterion of :mod:`lammpsgran.analysis.steady`
assert_observable          a value, within ``sigma`` of an ``analyze`` key's block error
=========================  ==============================================================
"""

from __future__ import annotations

import math
import os

import numpy as np

from lammpsgran.testing.measure import (collision_hint, describe, open_run,
                                        summary)
from lammpsgran.testing.report import CheckFailed, failure, num, tolerance
from lammpsgran.testing.runs import resolve, scene_hash, stopped, work_dir

__all__ = ["CheckFailed", "assert_airy", "assert_contact_time", "assert_energy_conserved",
           "assert_engines_agree", "assert_observable", "assert_restitution", "assert_steady"]


# ------------------------------------------------------------------ engines against each other
_AGREE: dict = {}


def assert_engines_agree(scene, steps: int | None = None, tol_d: float = 1e-9, *,
                         overrides=None, dump_every: int | None = None):
    """LAMMPS and the NumPy engine, started from one System (one Plan), keep every position
    within ``tol_d`` diameters (of the largest free disk) at every dumped frame.

    ``steps`` replaces the scene's duration; ``dump_every`` (default: ~100 frames) sets how
    often they are compared.  The NumPy engine runs the law as LAMMPS does (ciamarra: the
    exact law, LAMMPS's gran/ciamarra plugin; where that cannot be built, the deck's
    gran/hooke fallback).  Many-disk runs are chaotic: rounding differences grow like
    ``exp(lambda t)``, so agreement to 1e-9 holds for some thousands of steps, not forever
    (``lammpsgran compare SCENE`` measures how fast the NumPy engine separates from itself).
    On failure: the first frame and atoms that differ, by how much in diameters, and the
    law, integrator and dt.  Returns the ``BothRuns`` of the two run directories."""
    __tracebackhide__ = True
    tol_d = tolerance("tol_d", tol_d, "the largest position difference, in diameters")
    over = list(overrides or [])
    if steps is not None:
        over.append(f"run.steps={int(steps)}")
    if dump_every is not None:
        over.append(f"run.dump_every={int(dump_every)}")
    sc = resolve(scene, over)
    key = scene_hash(sc)
    if key not in _AGREE:
        # one directory per xdist worker: two workers never write the same pair of runs
        worker = os.environ.get("PYTEST_XDIST_WORKER", "")
        _AGREE[key] = _run_both(sc, work_dir() / "-".join(filter(None, ("agree", key[:8],
                                                                        worker))))
    both = _AGREE[key]
    if isinstance(both, str):
        raise CheckFailed(both)
    for name, m in (("LAMMPS", both.lammps_manifest), ("NumPy", both.numpy_manifest)):
        if m.status != "ok":
            raise CheckFailed(f"the {name} run of scene {sc.name!r} ended {m.status!r}: "
                              f"{m.message} (run directories {both.lammps_dir.parent})")
    from lammpsgran.verify.crosscheck import divergence
    div = divergence(both.lammps_dir, both.numpy_dir, both.diameter)
    n_l = len(list(_steps(both.lammps_dir)))
    if len(div.steps) == 0 or len(div.steps) < n_l:
        raise CheckFailed(f"LAMMPS and NumPy runs of scene {sc.name!r} do not dump the same "
                          f"atoms at the same steps ({len(div.steps)} common frames of {n_l})")
    worst = float(div.position.max(initial=0.0))
    if worst <= tol_d:
        return both
    raise _disagreement(sc, both, div, tol_d)


def _steps(rundir):
    from lammpsgran.rundir.format import frame_steps
    return frame_steps(rundir)


def _run_both(sc, out):
    from lammpsgran.rundir.lifecycle import RunDirError
    from lammpsgran.scene.model import SceneError
    from lammpsgran.verify.crosscheck import run_both
    try:
        both = run_both(sc, out)
    except (SceneError, ValueError, RunDirError) as exc:
        return (f"scene {sc.name!r} cannot be run by both engines from one System: {exc}")
    stopped(both.lammps_manifest)
    stopped(both.numpy_manifest)
    return both


def _disagreement(sc, both, div, tol_d) -> CheckFailed:
    from lammpsgran.rundir import format as rd
    bad = int(np.flatnonzero(div.position > tol_d)[0])
    step = int(div.steps[bad])
    roles = both.lammps_manifest.roles()
    rows = []
    for fa, fb in zip(rd.iter_frames(both.lammps_dir), rd.iter_frames(both.numpy_dir)):
        if fa.step != step:
            continue
        dx = np.hypot(*(fa.x - fb.x).T) / both.diameter
        for k in np.argsort(-dx)[:3]:
            if dx[k] <= tol_d and rows:
                break
            rows.append((int(fa.id[k]), roles.get(int(fa.type[k]), "?"), float(dx[k]),
                         f"({num(fa.x[k, 0], 9)}, {num(fa.x[k, 1], 9)})",
                         f"({num(fb.x[k, 0], 9)}, {num(fb.x[k, 1], 9)})"))
        break
    plan = both.plan
    until = div.agree_until(tol_d)
    w = int(np.argmax(div.position))
    from lammpsgran.engines.lammps.runner import LammpsEngine
    law_l = LammpsEngine.laws_run(plan)[0]
    law_n = both.numpy_plan.law
    return failure(
        f"LAMMPS and NumPy disagree on scene {sc.name!r}: positions differ by "
        f"{div.position[bad]:.3g} diameters at step {step} (t = {step * plan.dt:.4g} s), "
        f"allowed {tol_d:g}",
        ("atom", "role", "|dx| [d]", "LAMMPS x, y [m]", "NumPy x, y [m]"), rows,
        [f"agree within {tol_d:g} d up to step {until}" if until is not None else
         f"no frame agrees within {tol_d:g} d (not even step 0)",
         f"worst: {div.position[w]:.3g} d at step {int(div.steps[w])} of {plan.steps}",
         "law: " + (law_l.summary() if law_l.name == plan.law.name else
                    f"{plan.law.name}, run by both as {law_l.summary()}")
         + ("" if law_n.to_dict() == law_l.to_dict() else f" (NumPy ran {law_n.summary()})"),
         f"integrator: {plan.scene.run.integrator}, dt = {plan.dt:.4g} s, "
         f"{int(plan.system.n)} atoms, a frame every {plan.dump_every} steps",
         f"runs: {both.lammps_dir} and {both.numpy_dir}",
         "a many-disk run separates like exp(lambda t) from rounding alone: "
         f"`lammpsgran compare SCENE --steps {plan.steps}` shows how fast NumPy separates "
         "from itself nudged by 1 ulp"])


# ------------------------------------------------------------------------ a binary collision
def _default_rel(run) -> float:
    """The run's ``run.accuracy``: the relative error ``dt = "auto"`` guarantees for e and t_c
    of the stiffest head-on pair at the worst onset phase (other pairs are slower)."""
    return float(run.scene.run.accuracy)


def _collision_check(run, what, expected, rel):
    __tracebackhide__ = True
    from lammpsgran.analysis.collision import NoCollision, first_collision
    run = open_run(run, need=("traj.dump", "contacts.dump"))
    law = run.law
    if not law.touching:
        raise CheckFailed(f"{what} needs a contact law with a collision (a touching law); "
                          f"run {str(run.path)!r} ran {law.summary()}")
    col = first_collision(run)
    if isinstance(col, NoCollision):   # why there is no binary collision to measure
        raise CheckFailed(f"no binary collision to measure in run {str(run.path)!r}: {col}"
                          + collision_hint(run, law, col))
    e_th, tc_th = law.collision(col.pair)
    rel = _default_rel(run) if rel is None else tolerance("rel", rel, "a relative error")
    got = col.restitution if what == "restitution" else col.contact_time
    ref = (e_th if what == "restitution" else tc_th) if expected is None else float(expected)
    source = f"analytic, {law.name} as run by {run.manifest.engine}" \
        if expected is None else "given"
    err = got / ref - 1.0 if ref else math.inf
    if math.isfinite(err) and abs(err) <= rel:
        return col
    unit = "" if what == "restitution" else " s"
    rows = [("restitution e", col.restitution, e_th, col.restitution / e_th - 1 if e_th else
             math.nan),
            ("contact time t_c [s]", col.contact_time, tc_th,
             col.contact_time / tc_th - 1 if math.isfinite(tc_th) else math.nan)]
    rows = [(a, num(b, 5), num(c, 5), f"{d:+.2%}" if math.isfinite(d) else "-")
            for a, b, c, d in rows]
    kind = "disk-wall" if col.with_wall else "disk-disk"
    raise failure(
        f"{what} of atoms {col.ids[0]}-{col.ids[1]} ({kind}) is {num(got, 5)}{unit}, expected "
        f"{num(ref, 5)}{unit} ({source}): off by {err:+.2%}, allowed {rel:.2%}",
        ("quantity", "measured", "analytic", "error"), rows,
        [f"pair m_eff = {col.m_eff:.4g} kg; normal speed {abs(col.v_in):.4g} m/s in, "
         f"{abs(col.v_out):.4g} m/s out; in contact in the frames of steps "
         f"{col.first_frame_step} to {col.last_frame_step}",
         f"gravity during the contact: {col.gravity_share:.2%} of the impact speed (the law's "
         "closed form has no external force)" if col.gravity_share > 1e-4 else "",
         f"law: {describe(run)}"])


def assert_restitution(run, expected: float | None = None, rel: float | None = None):
    """The normal restitution of the run's first binary collision is ``expected`` (default:
    the analytic e of the run's law for that pair's m_eff, the law as the engine ran it)
    within ``rel`` (default: the run's ``run.accuracy``, which the automatic dt
    guarantees).  Measured by :func:`lammpsgran.analysis.collision.first_collision` (touch
    and separation found from the free flight on either side of the contact); returns its
    :class:`~lammpsgran.analysis.collision.Collision`."""
    __tracebackhide__ = True
    return _collision_check(run, "restitution", expected, rel)


def assert_contact_time(run, expected: float | None = None, rel: float | None = None):
    """The duration [s] of the run's first binary collision is ``expected`` (default: the
    analytic t_c of the run's law) within ``rel`` (default ``run.accuracy``).  Touch and
    separation are found from the frames around the contact, so the dump interval need not
    be short; returns the Collision."""
    __tracebackhide__ = True
    return _collision_check(run, "contact time", expected, rel)


# ------------------------------------------------------------------------------------ energy
def assert_energy_conserved(run, rel: float = 1e-3):
    """The total energy ``ke_trans + ke_rot + pe`` of the free disks (``thermo.csv``, at
    every dumped frame) stays within ``rel`` of its first value, relative to the larger of
    ``|E(0)|`` and the largest kinetic energy.

    The Hooke family's springs store energy ``thermo.csv`` does not hold, so for them only
    frames without a contact are compared (a scene with lasting contacts cannot be checked
    this way, and says so).  A law with damping or friction dissipates by design: the
    failure says which parameter does."""
    __tracebackhide__ = True
    from lammpsgran.rundir import format as rd
    rel = tolerance("rel", rel, "of the energy in play")
    run = open_run(run, need=("thermo.csv", "contacts.dump"))
    th = run.thermo
    steps = np.asarray(th["step"], dtype=int)
    e = (np.asarray(th["ke_trans"], float) + np.asarray(th["ke_rot"], float)
         + np.asarray(th["pe"], float))
    ke = np.asarray(th["ke_trans"], float) + np.asarray(th["ke_rot"], float)
    if steps.size < 2:
        raise CheckFailed(f"{str(run.path)!r}: thermo.csv has {steps.size} rows; energy "
                          "conservation needs at least two")
    law = run.law
    use = np.ones(steps.size, bool)
    skipped = ""
    if law.touching:
        touching = {int(c.step) for c in rd.iter_contacts(run.path) if len(c.id1)}
        use = np.array([int(s) not in touching for s in steps])
        skipped = f" ({int((~use).sum())} frames with contacts left out: spring energy is " \
                  "not in thermo.csv)"
        if use.sum() < 2:
            raise CheckFailed(f"energy conservation of {str(run.path)!r} cannot be checked: "
                              f"{int(use.sum())} of {steps.size} frames have no contact, and "
                              f"the springs of {law.name} hold energy thermo.csv does not "
                              "count; check a scene whose disks fly apart between contacts")
    idx = np.flatnonzero(use)
    e0 = e[idx[0]]
    scale = max(abs(e0), float(np.max(np.abs(ke))), 1e-300)
    dev = np.abs(e[idx] - e0) / scale
    k = int(np.argmax(dev))
    if dev[k] <= rel:
        return float(dev[k])
    dt = float(run.manifest.dt)
    worst = idx[k]
    first_bad = idx[int(np.flatnonzero(dev > rel)[0])]
    rows = [(f"first ({'t = 0' if idx[0] == 0 else 'first compared'})", int(steps[idx[0]]),
             steps[idx[0]] * dt, e0, 0.0)]
    for label, r in (("first beyond", first_bad), ("worst", worst)):
        rows.append((label, int(steps[r]), steps[r] * dt, e[r], (e[r] - e0) / scale))
    rows = [(a, b, num(c), num(d, 6), f"{f:+.3g}") for a, b, c, d, f in rows]
    dissip = [f"{p} = {getattr(law, p):g}" for p in ("gamma_n", "gamma_t", "mu")
              if law.touching and getattr(law, p, 0)]
    acc = run.scene.run.accuracy
    auto = run.scene.run.dt == "auto"
    raise failure(
        f"energy not conserved in {str(run.path)!r}: the total changes by {dev[k]:+.3g} of "
        f"the energy in play, allowed {rel:g}{skipped}",
        ("frame", "step", "t [s]", "E [J]", "(E - E0) / scale"), rows,
        [f"law: {describe(run)}",
         f"the law can dissipate ({', '.join(dissip)}; gamma_t and mu only where contacts "
         "slide)" if dissip else "",
         f"dt = \"auto\" keeps a collision's e within run.accuracy = {acc:g}, so its energy "
         f"within ~{2 * acc:.2g}: tighten run.accuracy (or dt) for a stricter check"
         if auto and acc else "a smaller dt reduces the integration error"])


# --------------------------------------------------------------------------- steady state
def assert_steady(run, by: float | None = None):
    """The run reaches steady state by the criterion of :mod:`lammpsgran.analysis.steady`
    (kinetic energy of the grains: no block mean after ``t_steady`` leaves the last half's
    mean by more than 3 of its block spreads), before half-way, and by ``by`` [s] if given.
    Returns the :class:`~lammpsgran.analysis.steady.SteadyState`."""
    __tracebackhide__ = True
    from lammpsgran.analysis.steady import MIN_FRAMES, steady_state
    run = open_run(run, need=("thermo.csv",))
    st = steady_state(run)
    if st.block_frames == 0:
        raise CheckFailed(f"{str(run.path)!r}: {st.time.size} frames, the steady-state "
                          f"criterion needs at least {MIN_FRAMES} (run.dump_every)")
    late = by is not None and st.t_steady > by
    if st.reached and not late:
        return st
    rows = []
    for t0, m, d in zip(st.block_t0, st.block_mean, st.deviating):
        rows.append((num(t0), num(m), f"{(m - st.reference_mean) / st.reference_spread:+.1f}"
                     if st.reference_spread > 0 else "-", "deviates" if d else ""))
    if len(rows) > 8:     # the start-up and the end: what a reader needs
        rows = rows[:4] + [("...", "", "", "")] + rows[-3:]
    head = (f"run {str(run.path)!r} reaches steady state at t = {st.t_steady:.4g} s, after "
            f"by = {by:g} s" if st.reached else
            f"run {str(run.path)!r} is not steady before half-way")
    raise failure(head, ("block from t [s]", "mean E_kin [J]", "(mean - ref) / spread",
                         "verdict"),
                  rows, [st.describe(), f"law: {describe(run)}"])


# ------------------------------------------------------------------------------ observables
def assert_observable(run, key: str, value: float, sigma: float = 3.0, *, rel: float = 0.0,
                      start: float | None = None):
    """The ``lammpsgran analyze`` observable ``key`` of the run (e.g. ``"pressure"``,
    ``"coordination"``; see :mod:`lammpsgran.analysis.summary`) equals ``value`` within
    ``sigma`` times its block-averaging error, plus ``rel * |value|`` (a systematic
    allowance; a constant with no error, like the packing fraction of a closed box, is
    compared to 1e-9).  ``start`` [s]: the averaging window's start (default: the steady
    part).  Returns ``(measured, error)``."""
    __tracebackhide__ = True
    sigma = tolerance("sigma", sigma, "standard errors")
    rel = tolerance("rel", rel, "a relative allowance")
    run = open_run(run, need=("traj.dump", "contacts.dump", "thermo.csv"))
    s = summary(run, start)
    names = [k for k in s if not k.endswith("_err") and k not in ("t_start", "t_end",
                                                                   "n_frames")]
    if key not in names:
        raise CheckFailed(f"key = {key!r}: not an observable of this run; one of "
                          f"{', '.join(names)}")
    from lammpsgran.analysis.summary import UNITS
    got, err = float(s[key]), float(s.get(f"{key}_err", math.nan))
    value = float(value)
    allowed = (sigma * (err if math.isfinite(err) else 0.0) + rel * abs(value)
               or 1e-9 * max(abs(value), abs(got)))
    unit = UNITS.get(key, "")
    if math.isfinite(got) and abs(got - value) <= allowed:
        return got, err
    why = ("could not be measured in this window (NaN: e.g. no repulsive contact, no force "
           "tail)" if not math.isfinite(got) else
           f"off by {(got - value) / err:+.2f} sigma" if err > 0 else
           f"off by {got - value:+.4g} {unit}")
    raise failure(
        f"{key} of {str(run.path)!r} is {num(got, 5)} +- {num(err, 3)} {unit}, expected "
        f"{num(value, 5)}: {why}, allowed {num(allowed, 3)} ({sigma:g} sigma"
        + (f" + {rel:g} relative" if rel else "") + ")",
        ("observable", "measured", "error", "expected", "unit"),
        [(key, num(got, 5), num(err, 3), num(value, 5), unit)],
        [f"window t = {num(s['t_start'])} to {num(s['t_end'])} s, {s['n_frames']} frames "
         "(errors: block averages over time)", f"law: {describe(run)}"])


# ------------------------------------------------------------------------------- elasticity
def assert_airy(run, frame: int = -1, atom: int | None = None, rtol: float = 0.03, *,
                angle_tol: float = 0.02, balance_tol: float = 0.01, points: int = 200):
    """The elastic (Airy series) solution of the disks of a frame that are in diametral
    compression (:func:`lammpsgran.elastic.solve_packing`, inertial balance) agrees with Frocht's
    closed form (:func:`lammpsgran.elastic.closed_forms.frocht_diametral`) within ``rtol`` of the Brazilian stress ``P / (pi R)``.

    A disk qualifies with exactly two contacts within ``angle_tol`` [rad] of opposite whose
    normal forces agree within ``balance_tol`` (``atom``: that disk only, which must
    qualify).  Compared at ``points`` points with r < 0.8 R (point loads are singular at the
    rim) on the two rotation invariants, ``sxx + syy`` and ``sigma_1 - sigma_2`` (the
    photoelastic one).  Returns the number of disks checked."""
    __tracebackhide__ = True
    from lammpsgran.elastic import contact_loads, read_frame, solve_packing
    from lammpsgran.elastic.closed_forms import frocht_diametral
    from lammpsgran.scene.model import SceneError
    # a frame's elastic state does not need a finished run (nor one of lammpsgran's engines)
    run = open_run(run, need=("traj.dump", "contacts.dump"), status=None)
    try:
        fr = read_frame(run.path, frame)
    except SceneError as exc:
        raise CheckFailed(f"cannot read frame {frame} of {str(run.path)!r}: {exc}") from None
    loads = contact_loads(fr)
    cands, near = [], []
    for k, ld in enumerate(loads):
        if fr.wall is not None and fr.wall[k] or (atom is not None and fr.ids[k] != atom):
            continue
        if len(ld) != 2:
            near.append((int(fr.ids[k]), f"{len(ld)} contacts", math.inf, math.inf))
            continue
        off = abs(abs(np.angle(np.exp(1j * (ld[0].angle - ld[1].angle)))) - np.pi)
        p1, p2 = ld[0].force, ld[1].force
        imb = abs(p1 - p2) / max(abs(p1), abs(p2), 1e-300)
        if off <= angle_tol and imb <= balance_tol and min(p1, p2) > 0:
            cands.append((k, ld))
        else:
            near.append((int(fr.ids[k]), "2 contacts", float(off), float(imb)))
    if not cands:
        near.sort(key=lambda r: (r[2], r[3]))
        near = [(a, b, "-" if math.isinf(c) else f"{c:.3g}", "-" if math.isinf(d) else
                 f"{d:.2%}") for a, b, c, d in near]
        who = f"atom {atom} is" if atom is not None else f"no disk of frame {frame} (step " \
            f"{fr.step}) is"
        raise failure(f"{who} in diametral compression (two contacts within {angle_tol:g} rad "
                      f"of opposite, forces equal within {balance_tol:.0%}): Frocht's closed "
                      "form covers that case only", ("atom", "contacts", "angle off [rad]",
                                                     "force imbalance"), near[:5])
    rng = np.random.default_rng(0)
    rho, th = 0.8 * np.sqrt(rng.random(points)), 2 * np.pi * rng.random(points)
    rows = []
    sols = solve_packing(fr)       # what reports paint: every disk in one vectorised pass
    for k, ld in cands:
        R = float(fr.radius[k])
        P = 0.5 * (ld[0].force + ld[1].force)
        sol = sols[k]
        # Frocht's loads are on the y axis: rotate the sample points onto the load axis
        phi = ld[0].angle - np.pi / 2
        xl, yl = R * rho * np.cos(th), R * rho * np.sin(th)
        xg = xl * np.cos(phi) - yl * np.sin(phi)
        yg = xl * np.sin(phi) + yl * np.cos(phi)
        a = sol.stress(xg, yg)
        b = frocht_diametral(xl, yl, P, R)
        scale = P / (np.pi * R)
        err = max(float(np.max(np.abs(_trace(a) - _trace(b)))),
                  float(np.max(np.abs(_diff(a) - _diff(b))))) / scale
        rows.append((int(fr.ids[k]), num(P), num(err, 3)))
    bad = [r for r in rows if not float(r[2]) <= rtol]
    if not bad:
        return len(rows)
    raise failure(f"{len(bad)} of {len(rows)} disks in diametral compression in frame {frame} "
                  f"(step {fr.step}) of {str(run.path)!r} differ from Frocht's closed form by "
                  f"more than {rtol:g} of P/(pi R)", ("atom", "P [N/m]", "max error / (P/pi R)"),
                  sorted(bad, key=lambda r: -float(r[2]))[:5])


def _trace(s):
    return s[0] + s[1]


def _diff(s):
    return np.sqrt((s[0] - s[1]) ** 2 + 4 * s[2] ** 2)

