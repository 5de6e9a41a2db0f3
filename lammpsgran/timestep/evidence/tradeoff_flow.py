"""The flow trade-off with the statistical floor: each observable's timestep error against
cost, from ``lammpsgran converge`` evidence (issue 20, item 5).

::

    lammpsgran tradeoff couette --from-converge lammpsgran/data/flow-dt.json --out DIR

``tradeoff SCENE`` alone scores a many-disk scene by a trajectory difference after 20
contact times; a sustained flow is read through its averaged observables, whose run-to-run
noise is far larger.  This chart reads a ``converge.json`` (:mod:`.converge`) and plots, for
every observable it judged and every dt of its ladder:

* **x, the cost**: wall seconds per simulated second, the ladder's measured median time per
  step at that dt over dt (``time_per_step_by_dt``; the pooled median ``time_per_step``
  where a dt has none);
* **y, the systematic error**: converge's own estimate, ``systematic`` at that dt -- the
  larger of the first-order fit's ``sqrt(C^2 + sigma_C^2) dt`` and the resolved part of the
  raw difference from the smallest dt (``|mean(dt) - mean(dt_min)| - its error``) -- relative
  to the dt -> 0 value ``|a|``.  Beside it, faint, the raw difference with its combined
  error bar ``sigma sqrt(1/n + 1/n_ref)``: what the ladder saw;
* **the statistical floor**: ``sigma``, the replica spread of one run's value (pooled over
  the ladder), as a line with a band of its own uncertainty ``sigma / sqrt(2 dof)``; and,
  dashed, the statistical error at the evidence's wall-time budget,
  ``sigma sqrt(W(dt) / budget)`` (the budget spent on runs at that dt).

Where the systematic error lies below the floor a smaller dt buys nothing one run can see:
the **winner** of an observable is the cheapest dt whose systematic error is below
``sigma`` (:func:`winners`; also the cheapest below the budget's floor).  One series per
(engine, integrator) the evidence holds: several ``--from-converge`` files of one scene (e.g.
a NumPy engine ladder with ``--set run.integrator=...``) give several series; the methods the
package has but no evidence measured are named as not measured, never drawn.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields
from pathlib import Path

from lammpsgran.errors import InputError
from lammpsgran.plotting import save_figure

CHART_FILE, CSV_FILE, WINNERS_MD, WINNERS_CSV = ("tradeoff.png", "tradeoff.csv",
                                                 "winners.md", "winners.csv")


class EvidenceError(InputError):
    """Converge evidence that cannot be charted (exit status 2 on the command line)."""


@dataclass
class FlowPoint:
    """One observable at one dt of one method's ladder (a row of ``tradeoff.csv``, a point
    of the chart; module docstring): ``dt`` [s] and ``fraction_of_bound`` (dt over the
    evidence's stability bound), ``collision_dt`` (the per-collision rung), ``cost`` [wall s
    per simulated s]; the systematic error, the raw difference with its error and the
    floors in the observable's units, the error and the floors also relative (``_rel``) to
    ``scale``, ``|a|``, the dt -> 0 value; ``budget`` [s] the evidence's wall-time budget
    (NaN: none recorded)."""

    observable: str
    engine: str
    integrator: str
    dt: float
    fraction_of_bound: float        # NaN without a stability bound in the evidence
    collision_dt: bool               # the ladder's per-collision rung
    cost: float                      # wall seconds per simulated second
    systematic: float                # converge's estimate, in the observable's units
    systematic_rel: float            # ... relative to |a| (the dt -> 0 value)
    raw_diff: float                  # mean(dt) - mean(dt_min)
    raw_diff_err: float              # its combined error sigma sqrt(1/n + 1/n_ref)
    floor: float                     # sigma: one run's replica spread
    floor_rel: float
    floor_err_rel: float             # the band: sigma_rel / sqrt(2 dof)
    floor_budget: float              # sigma sqrt(W(dt) / budget)
    floor_budget_rel: float
    scale: float                     # |a|
    budget: float

    @property
    def method(self) -> str:
        """``engine/integrator`` (``"lammps/velocity-verlet"``): one series of the chart."""
        return f"{self.engine}/{self.integrator}"

    @property
    def below_floor(self) -> bool:
        """The systematic error is below one run's statistical floor ``sigma`` (a smaller dt
        buys nothing one run can see)."""
        return self.systematic < self.floor

    @property
    def below_budget_floor(self) -> bool:
        """The systematic error is below the statistical error at the evidence's budget
        (``floor_budget``; False where that is NaN)."""
        return self.systematic < self.floor_budget


def method_of(evidence: dict) -> tuple[str, str]:
    """``(engine, integrator)`` of a converge evidence (the integrator its scene ran)."""
    from lammpsgran.integrators import DEFAULT
    engine = evidence.get("engine") or "lammps"
    integ = ((evidence.get("identity") or {}).get("run") or {}).get("integrator") or DEFAULT
    return engine, integ


def all_methods() -> list[str]:
    """Every ``engine/integrator`` the package can run."""
    from lammpsgran import integrators as registry
    from lammpsgran.engines import ENGINE_NAMES, engine_class
    return [f"{e}/{i}" for e in ENGINE_NAMES for i in registry.names()
            if engine_class(e).runs(i)]


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def points(evidence: dict, where: str = "evidence", key: str = "evidence") -> list[FlowPoint]:
    """The chart's points of one converge evidence (module docstring); errors name ``key``
    (e.g. ``--from-converge``) and ``where`` (its path)."""
    obs = evidence.get("observables") if isinstance(evidence, dict) else None
    if not isinstance(obs, dict) or not obs:
        raise EvidenceError(key, where, "has no 'observables': must be a converge.json "
                            "(lammpsgran converge SCENE --out DIR writes DIR/converge.json)")
    engine, integ = method_of(evidence)
    budget = evidence.get("budget")
    bound = evidence.get("stability_bound")
    coll = evidence.get("collision_dt")
    per_step = evidence.get("time_per_step_by_dt") or {}
    pooled = evidence.get("time_per_step")
    out = []
    for name, o in obs.items():
        if "skipped" in o or not _num(o.get("sigma")):
            continue
        per = o.get("per_dt") or []
        n_ok = [p["n"] for p in per if (p.get("n") or 0) > 1]
        dof = sum(n - 1 for n in n_ok)
        fit = o.get("fit") or {}
        scale = abs(fit.get("dt0_value") or 0.0) or abs(per[0].get("mean") or 0.0) or 1.0
        sigma = float(o["sigma"])
        for p in per:
            if not _num(p.get("systematic")):
                continue
            dt = float(p["dt"])
            t = per_step.get(repr(dt))
            t = t if _num(t) else pooled
            if not _num(t):
                raise EvidenceError(key, where, f"dt {dt:g} s has no time per step: needs "
                                    "time_per_step_by_dt or time_per_step (written by "
                                    "lammpsgran converge)")
            stat = p.get("statistical")
            stat = float(stat) if _num(stat) else math.nan
            out.append(FlowPoint(
                observable=name, engine=engine, integrator=integ, dt=dt,
                fraction_of_bound=dt / bound if _num(bound) and bound > 0 else math.nan,
                collision_dt=bool(_num(coll) and coll > 0 and abs(dt / coll - 1) < 1e-3),
                cost=float(t) / dt, systematic=float(p["systematic"]),
                systematic_rel=float(p["systematic"]) / scale,
                raw_diff=float(p.get("diff") or 0.0),
                raw_diff_err=float(p.get("diff_err") or 0.0),
                floor=sigma, floor_rel=sigma / scale,
                floor_err_rel=sigma / scale / math.sqrt(2 * dof) if dof else math.nan,
                floor_budget=stat, floor_budget_rel=stat / scale,
                scale=scale, budget=float(budget) if _num(budget) else math.nan))
    if not out:
        raise EvidenceError(key, where, "judges no observable: needs at least one that "
                            "converge judged (replicas >= 2 at two timesteps or more)")
    return out


def gather(evidences: list[tuple[str, dict]], scene: str | None = None,
           key: str = "evidence") -> list[FlowPoint]:
    """The points of several evidences (``(path, evidence)``) of one flow: one series per
    (engine, integrator).  ``scene``, when given, must be the evidences' scene; errors name
    ``key`` and the path."""
    pts: list[FlowPoint] = []
    seen: dict[str, str] = {}
    first = None
    for where, ev in evidences:
        name = ev.get("scene") if isinstance(ev, dict) else None
        if scene is not None and name is not None and name != scene:
            raise EvidenceError(key, where, f"holds the evidence of scene {name!r}: must be "
                                f"converge evidence of {scene!r} (the SCENE given)")
        ident = ev.get("identity") if isinstance(ev, dict) else None
        if first is not None and ident is not None and first[1] is not None:
            a = {k: v for k, v in ident.items() if k != "run"}
            b = {k: v for k, v in first[1].items() if k != "run"}
            if a != b:
                raise EvidenceError(key, where, "holds a different flow: must be the flow "
                                    f"of {first[0]} (scene keys other than run.* must match)")
        first = first or (where, ident)
        new = points(ev, where, key)
        m = new[0].method
        if m in seen:
            raise EvidenceError(key, where, f"measures {m}, as {seen[m]} does: one evidence "
                                "per engine/integrator")
        seen[m] = where
        pts += new
    return pts


def winners(pts: list[FlowPoint]) -> list[dict]:
    """Per observable and method: the cheapest dt whose systematic error is below one run's
    statistical floor ``sigma``, and the cheapest below the budget's floor; None where no dt
    of the ladder is.  ``cheaper_than_smallest_dt``: how much cheaper than the ladder's smallest
    dt (the most accurate, dearest rung)."""
    rows = []
    for name in dict.fromkeys(p.observable for p in pts):
        for m in dict.fromkeys(p.method for p in pts if p.observable == name):
            mine = sorted((p for p in pts if p.observable == name and p.method == m),
                          key=lambda p: p.dt)
            below = [p for p in mine if p.below_floor]
            below_b = [p for p in mine if p.below_budget_floor]
            win = min(below, key=lambda p: p.cost) if below else None
            win_b = min(below_b, key=lambda p: p.cost) if below_b else None
            ref = mine[0]
            rows.append({
                "observable": name, "method": m, "floor": ref.floor, "floor_rel": ref.floor_rel,
                "dt": win.dt if win else None,
                "fraction_of_bound": win.fraction_of_bound if win else None,
                "cost": win.cost if win else None,
                "systematic_over_floor": win.systematic / win.floor if win else None,
                "cheaper_than_smallest_dt": ref.cost / win.cost if win else None,
                "budget": ref.budget,
                "budget_dt": win_b.dt if win_b else None,
                "budget_cost": win_b.cost if win_b else None,
                "smallest_dt": ref.dt, "smallest_dt_cost": ref.cost,
                "smallest_is_collision_dt": ref.collision_dt})
    return rows


def _frac(f) -> str:
    if f is None or not _num(f):
        return "-"
    return f"1/{1 / f:.3g}" if f < 1 else f"{f:.3g}"


def winners_markdown(rows: list[dict], measured: list[str]) -> str:
    """:func:`winners` as a Markdown table, with the methods not measured named below it."""
    head = ("| observable | method | floor: one run's spread | cheapest dt below it [s] | "
            "x bound | cost [s/s] | sys / floor there | cheaper than the smallest dt | "
            "cheapest dt below the budget's floor [s] | cost [s/s] |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        win = r["dt"] is not None
        wb = r["budget_dt"] is not None
        lines.append(
            f"| {r['observable']} | {r['method']} | {100 * r['floor_rel']:.3g}% | "
            + (f"{_s(r['dt'])} | {_frac(r['fraction_of_bound'])} | {r['cost']:.3g} | "
               f"{r['systematic_over_floor']:.2f} | {r['cheaper_than_smallest_dt']:.3g}x | "
               if win else "none on the ladder | - | - | - | - | ")
            + (f"{_s(r['budget_dt'])} | {r['budget_cost']:.3g} |" if wb
               else "none on the ladder | - |"))
    missing = [m for m in all_methods() if m not in measured]
    budget = {r["budget"] for r in rows if _num(r["budget"])}
    coll = any(r["smallest_is_collision_dt"] for r in rows)
    notes = [f"\nMeasured: {', '.join(measured)}."
             + (f" Not measured on this flow: {', '.join(missing)} (no evidence; run "
                "`lammpsgran converge` with that engine and `--set run.integrator=...` and "
                "give its converge.json too)." if missing else ""),
             "The floor is the replica spread of one run's value (pooled over the ladder); "
             "the budget's floor is the statistical error of "
             + (f"{', '.join(f'{b:g}' for b in sorted(budget))} s" if budget else "the budget")
             + " of wall time spent on runs at that dt. The smallest dt is the ladder's first "
             "rung" + (" (the per-collision dt)" if coll else "") + "."]
    return "\n".join(lines) + "\n" + "\n".join(notes) + "\n"


def write_csv(pts: list[FlowPoint], path) -> Path:
    """Write ``pts`` to ``path`` as CSV (``tradeoff.csv``): ``method``, every
    :class:`FlowPoint` field, ``below_floor`` and ``below_budget_floor``; returns the path."""
    names = [f.name for f in fields(FlowPoint)]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["method"] + names + ["below_floor", "below_budget_floor"])
        for p in pts:
            w.writerow([p.method] + [getattr(p, k) for k in names]
                       + [p.below_floor, p.below_budget_floor])
    return Path(path)


def write_winners_csv(rows: list[dict], path) -> Path:
    """Write the rows of :func:`winners` to ``path`` as CSV (``winners.csv``), a column per
    key of the first row, None as an empty cell; returns the path."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return Path(path)


def _label(p: FlowPoint) -> str:
    return "coll." if p.collision_dt else _frac(p.fraction_of_bound)


def _s(dt: float, digits: int = 4) -> str:
    """A timestep as 1.213e-4 (not 0.0001213)."""
    return f"{dt:.{digits}g}" if dt >= 1e-3 else \
        f"{dt:.{digits - 1}e}".replace("e-0", "e-")


def _ticks(axis, lo: float, hi: float) -> None:
    """1-2-5 ticks labelled plainly on a log axis spanning a decade or two (matplotlib's
    minor labels then crowd into each other)."""
    from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter
    nice = [m * 10.0 ** e for e in range(math.floor(math.log10(lo)) - 1,
                                        math.ceil(math.log10(hi)) + 1) for m in (1, 2, 5)]
    axis.set_major_locator(FixedLocator([t for t in nice if lo <= t <= hi]))
    axis.set_major_formatter(FormatStrFormatter("%g"))
    axis.set_minor_formatter(NullFormatter())


def chart(pts: list[FlowPoint], path, title: str = "", caption: str = "",
          rows: list[dict] | None = None) -> Path:
    """A panel per observable: systematic error against cost per method, the floor band,
    the budget's floor, the raw differences, and each method's winner ringed; one legend
    for all panels, the caption below it."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    rows = rows if rows is not None else winners(pts)
    names = list(dict.fromkeys(p.observable for p in pts))
    methods = list(dict.fromkeys(p.method for p in pts))
    cols = min(4, len(names))
    nrow = math.ceil(len(names) / cols)
    foot = 1.2                       # inches below the panels: the legend and the caption
    height = 3.5 * nrow + foot + 0.4
    fig, axes = plt.subplots(nrow, cols, figsize=(4.3 * cols, height), squeeze=False)
    handles: dict = {}

    def keep(h, label):
        handles.setdefault(label, h)

    for ax, name in zip(axes.flat, names):
        mine = [p for p in pts if p.observable == name]
        xs = sorted(p.cost for p in mine)
        f = mine[0]
        if _num(f.floor_err_rel):
            keep(ax.axhspan(100 * max(f.floor_rel - f.floor_err_rel, 1e-9),
                            100 * (f.floor_rel + f.floor_err_rel), color="C3", alpha=0.12,
                            lw=0), "its uncertainty, sigma / sqrt(2 dof)")
        keep(ax.axhline(100 * f.floor_rel, color="C3", lw=1.3),
             "statistical floor: one run's replica spread sigma")
        wins = []
        for k, m in enumerate(methods):
            ser = sorted((p for p in mine if p.method == m), key=lambda p: p.cost)
            if not ser:
                continue
            c = f"C{k}" if k < 3 else f"C{k + 1}"
            x = [p.cost for p in ser]
            ser_min = min(p.dt for p in ser)       # the reference rung: no difference
            if abs(ser[0].floor_rel / f.floor_rel - 1) > 0.01:   # this evidence's own floor
                keep(ax.axhline(100 * ser[0].floor_rel, color=c, lw=1.1, ls=":"),
                     f"{m}: its own floor (another sigma)")
            (h,) = ax.plot(x, [100 * p.floor_budget_rel for p in ser], "--", color="C3", lw=1)
            keep(h, f"floor at the {f.budget:g} s budget, sigma sqrt(W(dt) / budget)")
            raw = [p for p in ser if p.dt != ser_min]
            if raw:
                h = ax.errorbar([p.cost * 1.06 for p in raw],
                                [100 * abs(p.raw_diff) / p.scale for p in raw],
                                yerr=[100 * p.raw_diff_err / p.scale for p in raw], fmt="x",
                                color="0.6", ms=4, lw=0.7, capsize=2)
                keep(h, "|mean - mean(smallest dt)| +- combined error (what the ladder saw)")
            (h,) = ax.loglog(x, [100 * max(p.systematic_rel, 1e-9) for p in ser], "o-",
                             color=c, ms=5, lw=1.3)
            keep(h, f"{m}: systematic error (converge's estimate)")
            for p in ser:
                ax.annotate(_label(p), (p.cost, 100 * p.systematic_rel), fontsize=6.5,
                            xytext=(6, 4), textcoords="offset points", color=c)
            win = next((r for r in rows if r["observable"] == name and r["method"] == m), None)
            if win and win["dt"] is not None:
                w = next(p for p in ser if p.dt == win["dt"])
                (h,) = ax.plot([w.cost], [100 * w.systematic_rel], "o", ms=13, mfc="none",
                               mec="k", mew=1.4)
                keep(h, "the cheapest dt below the floor")
                wins.append(f"{_s(w.dt)} s ({_label(w)})")
            else:
                wins.append("none")
        ax.set_xlim(xs[0] / 1.5, xs[-1] * 1.5)
        _ticks(ax.xaxis, xs[0] / 1.5, xs[-1] * 1.5)
        ax.set_title(f"{name}: floor {100 * f.floor_rel:.3g}%\ncheapest below it: "
                     + ", ".join(wins), fontsize=8)
        ax.set_xlabel("cost: wall seconds per simulated second", fontsize=7)
        ax.set_ylabel("error relative to the dt -> 0 value [%]", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, which="both")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle(title or "timestep error against cost, with the statistical floor",
                 fontsize=10)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=3,
               fontsize=7, frameon=False, bbox_to_anchor=(0.5, 0.55 / height))
    if caption:
        fig.text(0.5, 0.08 / height, caption, ha="center", va="bottom", fontsize=7, wrap=True)
    fig.tight_layout(rect=(0, foot / height, 1, 1 - 0.3 / height))
    save_figure(fig, path, dpi=110, tight=False)
    return Path(path)


def caption_of(evidences: list[dict], pts: list[FlowPoint]) -> str:
    """What the chart shows and what it does not: the methods measured and not, the law as
    run, the ladder."""
    measured = list(dict.fromkeys(p.method for p in pts))
    missing = [m for m in all_methods() if m not in measured]
    parts = []
    for ev in evidences:
        law = ev.get("law_as_run") or "law as run: not recorded in the evidence"
        parts.append(f"{'/'.join(method_of(ev))}: {ev.get('replicas', '?')} replicas, "
                     f"{ev.get('duration', '?')} s runs, {law}")
    text = "; ".join(parts) + "."
    if missing:
        text += f" Not measured on this flow: {', '.join(missing)}."
    return text + (" Labels: dt as a fraction of the stability bound (coll. = the "
                   "per-collision dt). Ringed: the cheapest dt whose systematic error is "
                   "below one run's spread.")


def from_converge(paths, out, scene: str | None = None) -> dict:
    """Read converge evidence (files or directories), write ``OUT/tradeoff.png``,
    ``tradeoff.csv``, ``winners.md`` and ``winners.csv``; returns ``{"points", "winners",
    "measured", "not_measured", "files"}``."""
    from .converge import load_evidence
    evs = []
    for path in paths:
        where = str(path)
        try:
            evs.append((where, load_evidence(path)))
        except FileNotFoundError:
            raise EvidenceError("--from-converge", str(path), "must be a converge.json or "
                                "a converge output directory holding one") from None
        except (OSError, ValueError) as exc:
            raise EvidenceError("--from-converge", str(path),
                                f"must be readable JSON ({exc})") from None
    pts = gather(evs, scene, "--from-converge")
    rows = winners(pts)
    measured = list(dict.fromkeys(p.method for p in pts))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    name = scene or evs[0][1].get("scene") or "flow"
    write_csv(pts, out / CSV_FILE)
    write_winners_csv(rows, out / WINNERS_CSV)
    table = winners_markdown(rows, measured)
    source = "".join(f"* {w}: {'/'.join(method_of(e))}, {e.get('replicas', '?')} replicas, "
                     f"{e.get('duration', '?')} s runs; "
                     f"{e.get('law_as_run') or 'law as run: not recorded'}\n" for w, e in evs)
    (out / WINNERS_MD).write_text(f"# {name}: the cheapest dt whose timestep error is below "
                                  "the statistical floor\n\nFrom converge evidence:\n\n"
                                  + source + "\n" + table)
    chart(pts, out / CHART_FILE,
          f"{name}: each observable's timestep error against cost, with the statistical floor",
          caption_of([e for _, e in evs], pts), rows)
    files = [str(out / f) for f in (CHART_FILE, CSV_FILE, WINNERS_MD, WINNERS_CSV)]
    return {"points": pts, "winners": rows, "measured": measured,
            "not_measured": [m for m in all_methods() if m not in measured], "files": files,
            "table": table}
