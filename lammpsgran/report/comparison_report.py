"""The comparison page: LAMMPS against NumPy against analytic for one scene, with the
stability sweep and the trade-off chart, as one HTML page (``lammpsgran report --compare``);
a view of :func:`lammpsgran.verify.comparison.compare_all`'s numbers.

Sections:

1. the two engines' runs (snapshots, energy) from the same initial state over the window
   the scene calls for (:mod:`lammpsgran.verify.window`: a collision scene to the end of its
   first contact episode, a flow until its chaos baseline loses agreement), what the window
   held (contact-steps, distinct contacts, peak force; flagged when it held no contact), and
   their agreement: to the last bit, said so with why, or the differences plotted where they
   are nonzero (:mod:`lammpsgran.verify.crosscheck`, with a flow's chaos baseline);
2. for a collision scene (:func:`lammpsgran.scene.kind.scene_kind`), the collision: its
   restitution and contact time measured from each run beside the exact law's
   (:mod:`lammpsgran.analysis.collision`);
3. analytic numbers for the scene's law and stiffest pair: restitution and contact time
   (the exact law, which LAMMPS runs too -- ciamarra as the gran/ciamarra plugin, or its
   gran/hooke mapping where the plugin cannot be built), the linear stability bound (ours and the
   seed report's), what ``dt = "auto"`` picked and the error it keeps;
4. the stability sweep on both engines (:mod:`lammpsgran.timestep.evidence.stability`);
5. the trade-off chart for the scene's law on both engines (:mod:`lammpsgran.timestep.evidence.tradeoff`),
   whose errors are against the analytic law for a collision scene.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lammpsgran.laws import law_of
from lammpsgran.report import blocks
from lammpsgran.plotting import save_figure





def stability_figure(sweeps: dict, path: Path) -> Path:
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    colors = {"stable": "C2", "inaccurate": "C1", "unstable": "C3"}
    # (marker, hollow, size) per engine: the reference engine's hollow squares over LAMMPS's
    marks = {"lammps": ("o", False, 4), "numpy": ("s", True, 6)}
    bound = None
    for engine, sw in sweeps.items():
        bound = sw.bound
        for cls in colors:
            pts = [c for c in sw.cases if c.cls == cls]
            if pts:
                mark, hollow, size = marks[engine]
                ax.semilogy([c.dt for c in pts],
                            [max(c.energy_error or 1e-12, 1e-12) for c in pts], mark,
                            color=colors[cls], mfc="none" if hollow else colors[cls],
                            label=f"{cls} ({engine})", ms=size)
    if bound is not None:
        ax.axvline(bound.dt, color="k", lw=1, label="our bound")
        ax.axvline(bound.seed_dt, color="k", ls=":", lw=1, label="seed's bound")
    ax.set_xlabel("dt [s]")
    ax.set_ylabel("energy error (in units of the energy in play)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    save_figure(fig, path, dpi=110)
    return path


def analytic_rows(plan) -> list[tuple]:
    from lammpsgran.engines.lammps.runner import LammpsEngine
    from lammpsgran.plan import conservative_dt
    from lammpsgran.timestep import law_bound
    law, m = plan.law, plan.stiffest
    rows = [("stiffest pair m_eff", f"{m.m_eff:.4g} kg")]
    # the law itself, or a plugin's fallback
    in_lammps = LammpsEngine.laws_run(plan)[0]
    if law.touching:
        exact = law.collision(m)
        rows += [("restitution e (exact law)", f"{exact[0]:.5f}"),
                 ("contact time t_c (exact law)", f"{exact[1]:.5g} s")]
        if in_lammps is not law:
            mapped = in_lammps.collision(m)
            rows += [("LAMMPS's fallback (no plugin): gran/hooke", f"gamma_n {in_lammps.gamma_n:.5g} 1/s: "
                      f"e = {mapped[0]:.5f}, t_c = {mapped[1]:.5g} s")]
        w = law.stability_mode(m)[0]
        rows += [("stability bound (velocity Verlet, damped)",
                  f"{law_bound(in_lammps, m):.4g} s"),
                 ("seed report's bound 1/w", f"{1 / w:.4g} s")]
    else:
        w = law.frequency(m)
        rows += [("small-oscillation frequency w about r_min", f"{w:.5g} rad/s"),
                 ("stability bound 2/w", f"{2 / w:.4g} s"), ("seed report's bound 1/w",
                                                          f"{1 / w:.4g} s")]
    auto = plan.notes.get("dt_auto")
    rows.append(("dt used", f"{plan.dt:.4g} s ({plan.notes.get('dt_rule', '')})"))
    if auto and auto.get("dt") == plan.dt:
        rows.append(("predicted error at that dt", predicted_error_text(auto)))
    elif auto:   # the flow rule chose dt: the collision errors belong to the collision dt
        rows.append((f"predicted error at the collision rule's dt {auto['dt']:.4g} s",
                     predicted_error_text(auto)))
    rows.append(("conservative t_c/50 rule", f"{conservative_dt(law, plan.system)[0]:.4g} s"))
    return rows


def predicted_error_text(auto: dict) -> str:
    """The worst-phase relative errors ``dt = "auto"`` predicted (``plan.notes["dt_auto"]``,
    :func:`lammpsgran.timestep.accurate_dt`), as a reader wants them: each observable's range
    over the onset phases, against the bound asked for."""
    pe = auto.get("predicted_errors", {})
    parts = []
    for key, name in (("restitution", "restitution e"), ("contact_time", "contact time t_c"),
                      ("energy", "collision energy")):
        if key in pe:
            lo, hi = pe.get(f"{key}_range", (None, None))
            rng = f" ({lo:+.2%} to {hi:+.2%} over {auto.get('phases', '?')} onset phases)" \
                if lo is not None else ""
            parts.append(f"{name} {pe[key]:.2%}{rng}")
    if not parts:
        parts.append(f"{auto['error_at_dt']:.3g}")
    text = "; ".join(parts) + f", bound run.accuracy = {auto.get('accuracy', 0):g}"
    if "peak_force_error_at_dt" in auto:
        text += f" (peak force, not bounded: {auto['peak_force_error_at_dt']:.2%})"
    return text


def difference_rows(res) -> list[tuple]:
    """Per dumped quantity: identical to the last bit in every frame, or its largest
    relative difference and the first step it was nonzero."""
    e = res.engines
    n = len(e.steps)
    rows = []
    for name, y in (("positions (per diameter)", e.position), ("velocities", e.velocity),
                    ("angular velocities", e.omega), ("forces", e.force)):
        nz = np.flatnonzero(y > 0)
        if not nz.size:
            rows.append((name, f"identical to the last bit in all {n} frames"))
        else:
            rows.append((name, f"largest relative difference {float(y.max()):.2e}; first "
                         f"nonzero at step {int(e.steps[nz[0]])}, nonzero in {nz.size} of {n} "
                         "frames"))
    c = res.contacts
    rows.append(("per-contact forces (contacts.dump)",
                 "identical to the last bit" if c.get("max_rel_force") == 0.0 and
                 c.get("frames") == c.get("frames_with_same_contacts") else
                 f"largest relative difference {c.get('max_rel_force', 0):.2e}; same contact "
                 f"set in {c.get('frames_with_same_contacts')} of {c.get('frames')} frames"))
    return rows


def collision_rows(res, law) -> tuple[list[str], list[tuple]] | None:
    """(header, rows): the restitution and contact time of the window's first binary
    collision, measured in each engine's run
    (:func:`lammpsgran.analysis.collision.first_collision`), beside the exact law's values at that pair's m_eff (and those of the
    law LAMMPS ran, when it ran a mapping; the NumPy engine's run of the exact law then has
    a column too).  In brackets: each run's difference from the law it ran, i.e. its
    timestep's error.  Row 0 describes the pair.  None when no run had one to measure."""
    # a run without a binary collision records only why ({"reason"})
    got = {k: v for k, v in res.collision.items() if "reason" not in v}
    if not got or not law.touching:
        return None
    c = got.get("lammps") or next(iter(got.values()))
    from lammpsgran.laws import Pair
    m = c["m_eff"]
    pair = Pair(m, c.get("r_eff", 0.0), abs(c["v_in"]))
    exact = law.collision(pair)
    # the law LAMMPS ran, as the NumPy engine mirrored it: the law itself, or where a plugin
    # could not be built, its fallback (ciamarra -> the gran/hooke mapping)
    mapped = law if res.numpy_law == law.to_dict() else (law_of(res.numpy_law) or law)
    ran = mapped.collision(pair)
    runs = [("lammps", "measured, LAMMPS", ran), ("numpy", "measured, NumPy", ran)]
    if mapped is not law:
        runs.append(("numpy-exact", "measured, NumPy, exact law", exact))
    header = ["", *(name for _, name, _ in runs), "exact law"]
    if mapped is not law:
        header.append("law LAMMPS ran (mapping)")
    rows = [("pair", f"disks {c['ids'][0]} and {c['ids'][1]}"
             + (" (a wall disk: infinitely massive)" if c["with_wall"] else "")
             + f", m_eff = {m:.4g} kg; touching at t = {c['t_touch']:.6g} s (dumped frames "
             f"in contact: steps {c['first_frame_step']}-{c['last_frame_step']})")]
    for k, (key, name, unit) in enumerate((("restitution", "restitution e", ""),
                                           ("contact_time", "contact time t_c", " s"))):
        cells = [f"{got[e][key]:.5g}{unit} ({got[e][key] / own[k] - 1:+.2%})"
                 if e in got else "-" for e, _, own in runs]
        row = [name, *cells, f"{exact[k]:.5g}{unit}"]
        if mapped is not law:
            row.append(f"{ran[k]:.5g}{unit}")
        rows.append(tuple(row))
    return header, rows


def collision_figure(res, path: Path) -> Path | None:
    """The window's contacts seen by both engines: the summed normal force of the contacts
    of each dumped frame against time (repulsive > 0; a dashpot pulls at the end of a Hooke
    contact), LAMMPS a line, NumPy markers, around the first contact episode.  None without
    a contact, and for a flow."""
    from lammpsgran.rundir.reader import Run
    act = res.activity
    if act is None or not act.exercised or res.window.kind == "flow":
        return None        # a flow's thousands of contacts summed make no collision to see
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    series = {}
    for eng in ("lammps", "numpy"):
        run = Run(res.out_dir / eng)
        pts = [(c.step, float(c.fn.sum()), len(c.id1)) for c in run.contacts()]
        series[eng] = np.array(pts, dtype=float).reshape(-1, 3)
    w = res.window
    lo, hi = 0, res.steps
    if w is not None and w.first_contact is not None and w.contact_end is not None:
        ep = w.contact_end - w.first_contact
        lo, hi = max(0, w.first_contact - ep), min(res.steps, w.contact_end + ep)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for eng, style in (("lammps", dict(color="C0", lw=1.5)),
                       ("numpy", dict(color="C1", ls="none", marker="o", ms=3, mfc="none"))):
        d = series[eng]
        sel = (d[:, 0] >= lo) & (d[:, 0] <= hi)
        ax.plot(d[sel, 0] * res.dt * 1e3, d[sel, 1], label=eng, **style)
    ax.set_xlabel("t [ms]")
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set_ylabel("summed normal force [N] (> 0 repulsive)")
    ax.set_title(f"{res.scene}: the contacts of the compared window")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110, tight=False)
    return path


def engine_blocks(res, plan, cmp_png: Path, col_png: Path | None) -> list[dict]:
    """The "LAMMPS against NumPy" section: the window and what it held, the agreement (to the
    bit, or the differences where they are defined), the collision or the chaos baseline."""
    from lammpsgran.scene.kind import FLOW_MIN_DISKS
    w, act = res.window, res.activity
    n_free = int(plan.system.free.sum())
    out = [blocks.heading("LAMMPS against NumPy")]
    rows = [("scene kind", f"{w.kind}: {n_free} free disk(s), "
             f"{'at least' if w.kind == 'flow' else 'fewer than'} {FLOW_MIN_DISKS} "
             "(lammpsgran.scene.kind)"),
            ("compared window", f"{res.steps} steps of {res.dt:.4g} s = "
             f"{res.steps * res.dt:.4g} s of the scene's {w.scene_steps * res.dt:.4g} s: "
             f"{w.rule}"),
            ("frames compared", f"{len(res.engines.steps)}, every {w.dump_every} steps"),
            ("law (LAMMPS / NumPy)", f"{res.law['model']} / {res.numpy_law['model']}"),
            ("what the window held (LAMMPS's contacts.dump)", act.describe()),
            ("status", f"LAMMPS {res.lammps_status}; NumPy {res.numpy_status}")]
    out.append(blocks.table(rows))
    if not res.exercised:
        out.append(blocks.warning(
            "NOT EXERCISED: no contact carried a force in the compared window, so the "
            "engines' agreement below is that of free flight and says nothing about their "
            "contact laws. Compare over a window that holds a contact (leave out --steps to "
            "let the scene choose it)."))
    out.append(blocks.heading("Agreement"))
    if res.bit_identical:
        out.append(blocks.note(
            f"LAMMPS and NumPy agree to the last bit: every position, velocity, spin and "
            f"force in all {len(res.engines.steps)} frames, and every contact force, through "
            f"the first contact at step {act.first_contact_step}. Exact equality, not a "
            "small difference: both engines do the same floating-point operations in the "
            "same order on the same numbers (the NumPy engine mirrors the deck's pair style "
            "and velocity Verlet), and few disks leave no freedom in the order in which "
            "forces are summed."))
    out.append(blocks.table(difference_rows(res), ("quantity", "LAMMPS against NumPy")))
    if res.perturbed is not None:
        out.append(blocks.table([
            ("positions agree to 1e-9 diameter until step", res.agree_until),
            ("chaos baseline (NumPy vs NumPy nudged 1 ulp) agrees until",
             res.perturbed.agree_until())]))
    out.append(blocks.figure(f"figures/{cmp_png.name}", (
        "Largest relative difference between the engines, frame by frame, drawn only where "
        "it is nonzero (an exact zero has no place on a log scale and is not drawn as a "
        "floor)" + ("; dotted: the chaos baseline, the NumPy engine against itself nudged by "
                    "one rounding error" if res.perturbed is not None else "")
        + ("; dashed red: the first dumped contact." if res.window.kind != "flow" else "."))))
    if col_png is not None:
        out.append(blocks.figure(f"figures/{col_png.name}", (
            "The contacts both engines saw: summed normal force of the contacts in each "
            "dumped frame (repulsive > 0; negative: an attraction, a Lennard-Jones pair's "
            "or a dashpot's pull as the disks part), "
            "LAMMPS (line) and NumPy (circles).")))
    return out


def collision_blocks(res, law) -> list[dict]:
    """A collision scene's own section: the measured restitution and contact time beside
    the exact law's."""
    got = collision_rows(res, law)
    out = [blocks.heading("The collision")]
    if got is None:
        why = "; ".join(f"{k}: {v['reason']}" for k, v in res.collision.items()
                        if "reason" in v)
        out.append(blocks.note("No binary collision to measure in the window"
                               + (f" ({why})." if why else ".")))
        return out
    header, rows = got
    out.append(blocks.table(rows[1:], tuple(header)))
    out.append(blocks.note(
        f"{rows[0][1]}. Measured as the exact law defines them: the normal relative velocity "
        "at touching and at separating (found from the free flight on either side of the "
        "contact, so the dump interval adds no error), and the time between; in brackets "
        "each run's difference from the law it ran, which is its timestep's error."
        + gravity_note(res)))
    return out


def gravity_note(res) -> str:
    """A sentence when gravity acted during the measured contact (the law's e and t_c are
    for a contact without external force), else ''."""
    c = res.collision.get("lammps")
    share = c.get("gravity_share", 0.0) if isinstance(c, dict) else 0.0
    if not share:
        return ""
    return (f" Gravity acts during the contact too: over t_c it changes the pair's velocity "
            f"by {share:.2%} of the impact speed, which the exact law leaves out, so the "
            "measured values also differ from it by up to about that much.")


def comparison_page(scene, out: Path, *, steps: int | None = None, overrides=None,
                    stability_cases: int = 8, tradeoff_points: int = 4,
                    stability_duration: float | None = None, progress=print):
    """Run everything (:func:`lammpsgran.verify.comparison.compare_all`) and write ``out``
    (an HTML file; figures and runs beside it); returns ``(out, the engines'
    CompareResult)``.  ``steps`` None: the engines are compared over the window the scene
    calls for (:mod:`lammpsgran.verify.window`)."""
    from lammpsgran.report.run_report import write_report
    from lammpsgran.scene.kind import FLOW
    from lammpsgran.timestep.evidence import tradeoff
    from lammpsgran.verify.comparison import compare_all
    from lammpsgran.verify.crosscheck import plot

    out = Path(out)
    work = out.parent / (out.stem + "-runs")
    figs = out.parent / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    c = compare_all(scene, work, steps=steps, overrides=overrides,
                    stability_cases=stability_cases, tradeoff_points=tradeoff_points,
                    stability_duration=stability_duration, progress=progress)
    res, plan, sweeps = c.engines, c.plan, c.sweeps
    stab_png = stability_figure(sweeps, figs / f"{out.stem}-stability.png")
    trade_png = tradeoff.chart(c.tradeoff, figs / f"{out.stem}-tradeoff.png",
                               f"{c.scene.name}: error against cost")
    tradeoff.write_csv(c.tradeoff, out.parent / f"{out.stem}-tradeoff.csv")
    cmp_png = plot(res, figs / f"{out.stem}-compare.png")
    col_png = collision_figure(res, figs / f"{out.stem}-contacts.png")
    sections = engine_blocks(res, plan, cmp_png, col_png)
    if res.window.kind != FLOW:
        sections += collision_blocks(res, plan.law)
    sections += [
        blocks.heading("Analytic"), blocks.table(analytic_rows(plan)),
        blocks.heading("Stability"),
        blocks.table([(eng, f"{sw.measured_dt_max:.4g} s" if sw.measured_dt_max else "none stable",
                 f"{sw.bound.dt:.4g} s", f"{sw.bound.seed_dt:.4g} s")
                for eng, sw in sweeps.items()],
               ("engine", "measured largest stable dt", "our bound", "seed's bound")),
        blocks.figure(f"figures/{stab_png.name}", "Timestep sweep: each case's energy error, coloured by "
             "class; vertical lines: our bound and the seed report's."),
        blocks.heading("Speed against accuracy"),
        blocks.figure(f"figures/{trade_png.name}", "Error against cost for the scene's law on both "
             "engines (log-log); data in the CSV beside this page."),
    ]
    path = write_report([work / "compare" / "lammps", work / "compare" / "numpy"], out,
                        extra=sections, title=f"comparison: {c.scene.name}")
    return path, res
