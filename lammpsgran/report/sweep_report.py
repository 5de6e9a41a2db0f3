"""``lammpsgran report SWEEPDIR``: the sweep's page, each observable against its swept keys.

What is drawn, and how:

* **Replicas** (runs that differ only in ``particles.seed``: ``--seeds N`` or a grid over
  the key) are one point: its mean with the standard error across replicas as the error bar
  (``results-mean.csv``, :mod:`lammpsgran.sweep.means`).  A point with a single run shows the run's own
  block-averaging error instead, and the caption says which.  A toggle on the page shows the
  replicas faintly behind the means.
* **Observables only**: the summary observables of ``lammpsgran analyze``, labelled with
  their units and meanings from the one table :data:`lammpsgran.analysis.summary.OBSERVABLES`.
  A column with one value over the sweep (a constant: the packing fraction of a closed box)
  and the bookkeeping (``n_frames``, ``t_start``, ``t_end``, wall time, steps) go into the
  summary table; the wall time gets one cost figure of its own, wall seconds per simulated
  second against the swept key, which is what a larger sweep is planned with.
* **Swept keys** (those with more than one value, besides the replica key): one key on the
  x axis; two keys: the second as colour, or a heat map of the means when both have more
  than 4 values; more keys: one line per combination of the others; ``--zip`` keys move
  together on one axis.  A sweep of one point says so and draws nothing.

Only ``ok`` runs enter the means; the runs table links each run's own report.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from lammpsgran.sweep import RESULTS_CSV, SWEEP_FILE, read_means, read_table
from lammpsgran.sweep.means import COST, MEANS_CSV, cost, replica_key
from lammpsgran.plotting import save_figure

HEAT_MIN = 5           # both keys with more than 4 values: a heat map
COST_LABEL = "wall time per simulated second [s/s]"


def is_sweep_dir(path) -> bool:
    """True when ``path`` is a sweep directory (it holds ``sweep.toml``)."""
    return (Path(path) / SWEEP_FILE).is_file()


def _env():
    """The package's one Jinja2 environment for pages (lammpsgran/jinja.py)."""
    from lammpsgran.jinja import environment
    return environment(html=True)


def _plt():
    from lammpsgran.plotting import pyplot
    return pyplot()


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "" if v is None else str(v)


def _wrap(title: str) -> str:
    """A figure title on lines that fit the axes (a long one would shrink the figure)."""
    import textwrap
    return "\n".join(textwrap.wrap(title, 72))


def _sort_key(x):
    return (0, x, "") if _number(x) else (1, 0, str(x))


def key_label(key: str) -> str:
    """An axis label for a scene key with its unit from the scene schema:
    ``"contact.kn [N/m]"``, ``"contact.mu [1]"`` for a dimensionless one."""
    from lammpsgran.scene.schema import field_of
    f = field_of(key)
    return f"{key} [{f.unit or '1'}]" if f is not None else key


def _unit(key: str) -> str:
    """" N/m" for a scene key with a unit, "" for a dimensionless or unknown one."""
    from lammpsgran.scene.schema import field_of
    f = field_of(key)
    return f" {f.unit}" if f is not None and f.unit else ""


def observables(rows: list[dict]) -> tuple[list[str], list[str]]:
    """(plotted, constant): the summary observables of the ok ``rows`` that vary over the
    sweep, and those with one value (or none finite) over it, both in the table's order."""
    from lammpsgran.analysis.summary import OBSERVABLES
    ok = [r for r in rows if r.get("status") == "ok"]
    plotted, constant = [], []
    for name in OBSERVABLES:
        if not any(name in r for r in ok):
            continue
        vals = [float(r[name]) for r in ok if _number(r.get(name))]
        spread = max(vals) - min(vals) if vals else 0.0
        scale = max(abs(v) for v in vals) if vals else 0.0
        (plotted if vals and spread > 1e-9 * max(scale, 1e-300) else constant).append(name)
    return plotted, constant


def layout(means: list[dict], point_keys: list[str], zipped: bool) -> dict:
    """How the points are drawn: ``kind`` "none" (one point), "lines" (``x`` on the axis,
    one line per combination of ``colour`` keys) or "heat" (``x`` and ``y`` both with more
    than 4 values); ``fixed``: point keys with one value over the sweep."""
    values = {k: sorted({_hashable(m.get(k)) for m in means}, key=_sort_key)
              for k in point_keys}
    varying = [k for k in point_keys if len(values[k]) > 1]
    fixed = [k for k in point_keys if len(values[k]) <= 1]
    if not varying:
        return {"kind": "none", "fixed": fixed, "values": values}
    if zipped:     # paired keys move together: the first on the axis, the rest ride along
        return {"kind": "lines", "x": varying[0], "colour": [], "paired": varying[1:],
                "fixed": fixed, "values": values}
    if len(varying) == 2 and all(len(values[k]) >= HEAT_MIN for k in varying):
        return {"kind": "heat", "x": varying[0], "y": varying[1], "fixed": fixed,
                "values": values}
    return {"kind": "lines", "x": varying[0], "colour": varying[1:], "paired": [],
            "fixed": fixed, "values": values}


def _positions(values: list) -> tuple[dict, bool]:
    numeric = all(_number(v) for v in values)
    return {v: (v if numeric else i) for i, v in enumerate(values)}, numeric


def _colours(combos: list, numeric: bool):
    plt = _plt()
    if len(combos) <= 1:
        return ["C0"]
    if numeric:       # an ordered key: an ordered colour map
        cmap = plt.get_cmap("viridis")
        return [cmap(0.9 * i / (len(combos) - 1)) for i in range(len(combos))]
    return [f"C{i % 10}" for i in range(len(combos))]


def line_figure(rows: list[dict], means: list[dict], name: str, lay: dict, path: Path, *,
                ylabel: str, title: str, value=None, replicas: bool = False) -> str:
    """``name`` (mean over replicas, error bars) against ``lay["x"]``, one line per value of
    the colour keys; with ``replicas`` each ok run's own value faintly behind.  ``value``
    maps a per-run row to the quantity (default ``row[name]``).  Returns the error-bar note
    for the caption."""
    plt = _plt()
    value = value or (lambda r: r.get(name))
    x, colour = lay["x"], lay["colour"]
    pos, numeric_x = _positions(lay["values"][x])
    combos = sorted({tuple(_hashable(m.get(k)) for k in colour) for m in means},
                    key=lambda c: tuple(_sort_key(v) for v in c))
    numeric_c = all(_number(v) for c in combos for v in c)
    colours = dict(zip(combos, _colours(combos, numeric_c)))
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    bars = set()
    span = (max(pos.values()) - min(pos.values())) or 1.0
    for i, combo in enumerate(combos):
        # lines a little apart so that their error bars do not hide each other
        dodge = (i - (len(combos) - 1) / 2) * 0.012 * span
        pts = []
        for m in means:
            if tuple(_hashable(m.get(k)) for k in colour) != combo or not _number(m.get(name)):
                continue
            sem, blk = m.get(f"{name}_sem"), m.get(f"{name}_err")
            if (m.get("n_ok") or 0) > 1 and _number(sem):
                err, bars = sem, bars | {"replicas"}
            elif _number(blk):
                err, bars = blk, bars | {"blocks"}
            else:
                err = 0.0
            pts.append((pos[_hashable(m.get(x))] + dodge, float(m[name]), float(err)))
        if not pts:
            continue
        pts.sort()
        label = ", ".join(f"{k.rsplit('.', 1)[-1]} = {_fmt(v)}{_unit(k)}"
                          for k, v in zip(colour, combo))
        ax.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts],
                    marker="o", ms=4, capsize=3, lw=1.4, color=colours[combo],
                    label=label or None, zorder=3)
        if replicas:
            mine = [r for r in rows if r.get("status") == "ok" and _number(value(r))
                    and tuple(_hashable(r.get(k)) for k in colour) == combo]
            # side by side around their point (two replicas sit exactly on the error bar's
            # ends: mean +- sem of two values), in a fixed order: the same page every time
            at: dict = {}
            for r in mine:
                at.setdefault(_hashable(r.get(x)), []).append(float(value(r)))
            for xv, vals in at.items():
                offs = [(i - (len(vals) - 1) / 2) * 0.05 * span for i in range(len(vals))]
                ax.plot([pos[xv] + dodge + o for o in offs], vals, "o", ms=5, alpha=0.4,
                        color=colours[combo], mec="none", zorder=2)
    if not numeric_x:
        ax.set_xticks(range(len(lay["values"][x])), [_fmt(v) for v in lay["values"][x]])
    xl = key_label(x)
    if lay.get("paired"):
        xl += f" (paired with {', '.join(lay['paired'])})"
    ax.set_xlabel(xl)
    ax.set_ylabel(ylabel)
    ax.set_title(_wrap(title), fontsize=8.5, loc="left")
    ax.grid(alpha=0.3)
    if colour and len(combos) > 1:
        ax.legend(fontsize=7, title=None)
    save_figure(fig, path, dpi=100)
    if bars == {"replicas"}:
        return "error bars: standard error of the mean across replicas"
    if bars == {"blocks"}:
        return "error bars: the run's within-run block error (one run per point)"
    if bars:
        return ("error bars: standard error across replicas where a point has several ok "
                "runs, else the run's block error")
    return "no error bars (none known)"


def heat_figure(means: list[dict], name: str, lay: dict, path: Path, *, label: str,
                title: str) -> str:
    """The mean of ``name`` over the ``x`` by ``y`` grid of points, as a heat map."""
    plt = _plt()
    import numpy as np
    xs, ys = lay["values"][lay["x"]], lay["values"][lay["y"]]
    grid = np.full((len(ys), len(xs)), np.nan)
    for m in means:
        if _number(m.get(name)):
            grid[ys.index(_hashable(m.get(lay["y"]))), xs.index(_hashable(m.get(lay["x"])))] \
                = float(m[name])
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys], fontsize=7)
    ax.set_xlabel(key_label(lay["x"]))
    ax.set_ylabel(key_label(lay["y"]))
    ax.set_title(_wrap(title), fontsize=8.5, loc="left")
    fig.colorbar(im, ax=ax).set_label(label)
    save_figure(fig, path, dpi=100)
    return "colour: the mean over replicas; the points table gives its errors"


def _run_report(rundir: Path) -> Path | None:
    """The run's own report (written when missing); None when it cannot be made."""
    page = rundir / "report.html"
    if page.is_file():
        return page
    try:
        from lammpsgran.report.run_report import write_report
        return write_report([rundir], page)
    except Exception:  # noqa: BLE001 - the sweep page links what exists
        return None


def _span(vals) -> str:
    vals = [v for v in vals if _number(v)]
    if not vals:
        return "unknown"
    lo, hi = min(vals), max(vals)
    return _fmt(lo) if math.isclose(lo, hi, rel_tol=1e-9, abs_tol=0) else \
        f"{_fmt(lo)} to {_fmt(hi)}"


def summary_table(rows, constant, fixed_keys, means) -> list[dict]:
    """The summary table: constants (observables and point keys with one value over the
    sweep) and bookkeeping, each with its unit and meaning."""
    from lammpsgran.analysis.summary import BOOKKEEPING, OBSERVABLES, UNITS
    ok = [r for r in rows if r.get("status") == "ok"]
    out = []
    for k in fixed_keys:
        out.append({"name": k, "value": _fmt(means[0].get(k)) if means else "",
                    "unit": key_label(k).rsplit("[", 1)[-1].rstrip("]") if "[" in
                    key_label(k) else "", "what": "swept key with one value", "kind": "fixed"})
    for name in constant:
        vals = [r.get(name) for r in ok if _number(r.get(name))]
        errs = [r.get(f"{name}_err") for r in ok if _number(r.get(f"{name}_err"))]
        v = _fmt(vals[0]) if vals else "not measured (nan)"
        if vals and errs and max(errs) > 0:
            v += f" ± {_fmt(max(errs))}"
        out.append({"name": name, "value": v, "unit": OBSERVABLES[name][0],
                    "what": OBSERVABLES[name][1], "kind": "constant over the sweep"})
    for name in BOOKKEEPING:
        out.append({"name": name, "value": _span(r.get(name) for r in ok),
                    "unit": UNITS[name], "what": BOOKKEEPING[name][1], "kind": "bookkeeping"})
    walls = [r.get("wall_time") for r in rows if _number(r.get("wall_time"))]
    book = [("steps", _span(r.get("steps_done") for r in ok), "steps", "steps run"),
            ("dt", _span(r.get("dt") for r in ok), "s", "timestep"),
            ("wall_time", _span(walls), "s", "wall time of one run (all its segments)"),
            ("wall_time total", _fmt(sum(walls)) if walls else "unknown", "s",
             "wall time of every run together"),
            ("ns_per_atom_step", _span(r.get("ns_per_atom_step") for r in ok), "ns",
             "wall time per atom and step"),
            (COST, _span(cost(r) for r in ok), "s/s", "wall seconds per simulated second")]
    for name, value, unit, what in book:
        out.append({"name": name, "value": value, "unit": unit, "what": what,
                    "kind": "bookkeeping"})
    return out


def sweep_report(sweepdir, out=None, *, run_reports: bool = True) -> Path:
    """Write the sweep's HTML page (default ``SWEEPDIR/report.html``, figures in
    ``figures/`` beside it) and, with ``run_reports``, each ok or unstable run's report where
    it has none; returns the page's path."""
    import os
    from lammpsgran._version import __version__
    from lammpsgran.analysis.summary import OBSERVABLES, label
    from lammpsgran.rundir.lifecycle import run_state
    sweepdir = Path(sweepdir)
    doc = tomllib.loads((sweepdir / SWEEP_FILE).read_text())
    s = doc["sweep"]
    keys = list(s.get("keys", list(s.get("grid", {}))))
    if not (sweepdir / RESULTS_CSV).is_file():
        raise FileNotFoundError(f"{sweepdir} has no {RESULTS_CSV} yet: run the sweep first")
    rows = read_table(sweepdir)
    means = read_means(sweepdir)
    rk = replica_key(keys)
    point_keys = [k for k in keys if k != rk]
    n_rep = max((m.get("n_runs") or 1 for m in means), default=1)
    out = Path(out) if out else sweepdir / "report.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig_dir = out.parent / "figures"
    fig_dir.mkdir(exist_ok=True)
    for old in fig_dir.glob("sweep-*.png"):     # figures of an earlier layout
        old.unlink()
    plotted, constant = observables(rows)
    # drawn: the points with a result (a killed sweep's missing points are in the tables)
    drawn = [m for m in means if (m.get("n_ok") or 0) > 0]
    shown_means = drawn or means
    lay = layout(shown_means, point_keys, bool(s.get("zip")))
    has_replicas = rk is not None and n_rep > 1 and lay["kind"] == "lines"
    rel = lambda p: os.path.relpath(p, out.parent)   # noqa: E731
    figures = []
    if lay["kind"] != "none":
        todo = [(n, label(n), f"{n}: {OBSERVABLES[n][1]}", None) for n in plotted]
        if any(_number(m.get(COST)) for m in means):   # older tables have no dt column
            todo.append((COST, COST_LABEL, "cost: wall seconds per simulated second", cost))
        for name, ylabel, title, value in todo:
            p = fig_dir / f"sweep-{name}.png"
            if lay["kind"] == "heat":
                note = heat_figure(shown_means, name, lay, p, label=ylabel, title=title)
                fig = {"src": rel(p), "replicas": None}
            else:
                note = line_figure(rows, shown_means, name, lay, p, ylabel=ylabel, title=title,
                                   value=value)
                fig = {"src": rel(p), "replicas": None}
                if has_replicas:
                    q = fig_dir / f"sweep-{name}-replicas.png"
                    line_figure(rows, shown_means, name, lay, q, ylabel=ylabel, title=title,
                                value=value, replicas=True)
                    fig["replicas"] = rel(q)
            against = (f"{lay['x']} and {lay['y']}" if lay["kind"] == "heat" else
                       lay["x"] + (f", one line per {', '.join(lay['colour'])}"
                                   if lay["colour"] else ""))
            fig["caption"] = f"{title}; against {against}; {note}."
            fig["name"] = name
            figures.append(fig)
    one_point = None
    if lay["kind"] == "none":
        missing = len(means) - len(drawn)
        one_point = (f"This sweep has one point ({n_rep} run{'s' if n_rep != 1 else ''}"
                     + (f", replicas over {rk}" if rk and n_rep > 1 else "") + ")"
                     + (f" with a result ({missing} more without an ok run yet)" if missing
                        else "") +
                     ": there is nothing to plot against. The points table gives each "
                     "observable's mean and its errors.")
    # the points table: one row per point, each plotted observable mean ± sem (blocks)
    shown = plotted or constant
    point_rows = []
    for m in means:
        cells = []
        for name in shown:
            sem, blk = m.get(f"{name}_sem"), m.get(f"{name}_err")
            cells.append({"mean": _fmt(m.get(name)),
                          "sem": _fmt(sem) if _number(sem) else "",
                          "blocks": _fmt(blk) if _number(blk) else ""})
        point_rows.append({"point": [_fmt(m.get(k)) for k in point_keys],
                           "runs": f"{m.get('n_ok')} of {m.get('n_runs')}", "cells": cells,
                           "cost": _fmt(m.get(COST))})
    table = []
    for r in rows:
        rundir = sweepdir / str(r["run"])
        page = _run_report(rundir) if run_reports and r.get("status") in ("ok", "unstable") \
            else (rundir / "report.html" if (rundir / "report.html").is_file() else None)
        table.append({"run": r["run"], "link": rel(page) if page else "",
                      # judged from the run directory as `sweep` and `resume` judge it
                      "state": run_state(rundir).describe(),
                      "point": [_fmt(_hashable(r.get(k))) for k in keys],
                      "status": r.get("status") or "", "message": r.get("message") or "",
                      "wall_time": _fmt(r.get("wall_time")),
                      "ns": _fmt(r.get("ns_per_atom_step")),
                      "obs": [_fmt(r.get(c)) for c in shown]})
    errors = sorted({r["summary_error"] for r in rows if r.get("summary_error")})
    counts = {k: sum(1 for r in rows if r.get("status") == k)
              for k in ("ok", "unstable", "error", "pending")}
    page = _env().get_template("sweep.html.j2").render(
        title=f"sweep of {s.get('scene_given', doc['scene'].get('name', 'scene'))}",
        version=__version__, grid=[(k, ", ".join(_fmt(v) for v in vals))
                                   for k, vals in s.get("grid", {}).items()],
        fixed=s.get("set", []), seeds=s.get("seeds", 1), engine=s.get("engine", ""),
        np=s.get("np", 1), zip=s.get("zip", False), counts=counts, figures=figures,
        has_replicas=has_replicas, replica_key=rk, n_replicas=n_rep, one_point=one_point,
        summary=summary_table(rows, constant, lay["fixed"], means),
        point_keys=point_keys, shown=[(n, label(n), OBSERVABLES[n][1]) for n in shown],
        points=point_rows, keys=keys, rows=table, summary_errors=errors,
        means_csv=MEANS_CSV, sweepdir=str(sweepdir))   # the page's environment escapes
    out.write_text(page)
    return out
