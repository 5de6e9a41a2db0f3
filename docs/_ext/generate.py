"""docs/_generated/*.md, written at the start of every build from the files that hold the
measurements, so no page of the site pastes a number: the evidence tables (from
lammpsgran/data/*.json and reference/) and the gallery (reference/'s figures with the command
that makes each).  Each table says the command that re-measures it and its date (the file's
own, else its last commit's).
"""
from __future__ import annotations

import csv
import json
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _date(path: Path) -> str:
    try:
        out = subprocess.run(["git", "log", "-1", "--format=%cs", "--", str(path)], cwd=ROOT,
                             capture_output=True, text=True, timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        out = ""
    return out or "not committed"


def _num(v) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, float)):
        if isinstance(v, int):
            return f"{v:,}"
        return f"{v:.4g}"
    try:
        return _num(float(v)) if re.fullmatch(r"-?[\d.]+(e-?\d+)?", str(v)) else str(v)
    except ValueError:
        return str(v)


def _cell(v) -> str:
    return _num(v).replace("|", "\\|").replace("\n", " ")


def table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(out) + "\n"


def csv_table(path: Path, limit: int = 40, columns=None) -> str:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    if columns:
        idx = [header.index(c) for c in columns if c in header]
        header = [header[i] for i in idx]
        body = [[r[i] for i in idx] for r in body]
    note = (f"\n*First {limit} of {len(body)} rows; the file holds them all.*\n"
            if len(body) > limit else "")
    return table(header, body[:limit]) + note


def source(path: Path, command: str, date: str | None = None) -> str:
    rel = path.relative_to(ROOT)
    return (f"From `{rel}`, measured by `{command}` (date: {date or _date(path)}).\n")


# -- the evidence -----------------------------------------------------------------------------

def costs() -> str:
    path = ROOT / "lammpsgran/data/costs.json"
    d = json.loads(path.read_text())
    p = d["provenance"]
    out = ["## What each modelling choice costs", "",
           source(path, p["command"], p["date"]),
           f"Machine: {p.get('machine', '?')}, {p.get('cores', '?')} cores; "
           f"{p.get('atoms', '?')} atoms, {p.get('steps', '?')} steps.", "",
           table(["deck", "ns per disk-step"], d["ns_per_disk_step"].items()), "",
           table(["ratio", "value"], d["ratios"].items()), ""]
    extra = [(k, v) for k, v in d.items()
             if k not in ("provenance", "ns_per_disk_step", "ratios") and not isinstance(v, dict)]
    if extra:
        out += [table(["quantity", "value"], extra), ""]
    return "\n".join(out)


def flow_dt() -> str:
    path = ROOT / "lammpsgran/data/flow-dt.json"
    d = json.loads(path.read_text())
    date = re.search(r"\d{4}-\d\d-\d\d", d.get("provenance", ""))
    out = ["## Flow dt: the couette's converge ladder", "",
           source(path, d["command"], date.group(0) if date else None),
           d.get("provenance", ""), "",
           table(["quantity", "value"], [
               ("recommended dt [s]", d["recommended_dt"]),
               ("governing observable", d["governing_observable"]),
               ("collision-rule dt [s]", d["collision_dt"]),
               ("stability bound [s]", d["stability_bound"]),
               ("recommended dt / bound", d["recommended_fraction_of_bound"]),
               ("cost ratio against the collision dt", d["cost_ratio_vs_collision"]),
               ("replicas (seeds)", f"{d['replicas']} ({', '.join(map(str, d['seeds']))})"),
               ("run duration [s]", d["duration"]),
               ("law as run", d["law_as_run"])]), ""]
    dts = d["dts"]
    rows = []
    for name, obs in d["observables"].items():
        per = {round(e["dt"], 15): e for e in obs.get("per_dt", [])}
        row = [name]
        for dt in dts:
            e = per.get(round(dt, 15))
            row.append("" if e is None else
                       f"{_num(e['mean'])} ± {float(e.get('replica_se', 0)):.2g}")
        rows.append(row)
    out += ["Each observable's replica mean ± standard error at each dt [s]:", "",
            table(["observable"] + [_num(t) for t in dts], rows), "",
            table(["dt [s]", "wall time, predicted [s]", "wall time, measured [s]"],
                  [(_num(float(k)), v, d["measured_wall_time"].get(k, ""))
                   for k, v in d["wall_time"].items()]), ""]
    return "\n".join(out)


def scale() -> str:
    path = ROOT / "reference/figures/scale.json"
    d = json.loads(path.read_text())
    cols = ["n", "n_free", "packing", "setup", "settle", "loop", "loop_2", "whole", "whole_2",
            "rss_mb", "report", "report_rss_mb"]
    rows = [[s.get(c, "") for c in cols] for s in d["sizes"]]
    return "\n".join(["## Large systems: stage by stage", "",
                      source(path, d.get("command", "python bench/bench_scale.py"),
                             d.get("date")),
                      "Times in seconds (`_2`: 2 MPI ranks), memory in MB.", "",
                      table(cols, rows), ""])


def analysis_checks() -> str:
    path = ROOT / "reference/analysis/checks.json"
    d = json.loads(path.read_text())
    rows = []

    def walk(prefix, v):
        if isinstance(v, dict):
            for k, w in v.items():
                walk(f"{prefix}.{k}" if prefix else k, w)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            rows.append((prefix, v))
    walk("", d)
    return "\n".join(["## Analysis checks", "",
                      source(path, "python reference/analysis/checks.py"), "",
                      table(["check", "value"], rows[:60]), ""])


def reference_tables() -> str:
    out = []
    fig = ROOT / "reference/figures"
    for md in sorted(fig.glob("*-winners.md")):
        text = md.read_text()
        text = re.sub(r"^# ", "### ", text, flags=re.M)
        out += [f"## Speed against accuracy: `{md.name}`", "",
                source(md, _figure_commands().get(md.name.replace("-winners.md", ".png"),
                                                  "lammpsgran tradeoff")), "", text, ""]
    conv = ROOT / "reference/elastic/convergence.md"
    text = re.sub(r"^# ", "### ", conv.read_text(), flags=re.M)
    out += ["## Elasticity: the Airy series' convergence", "",
            source(conv, "python reference/elastic/convergence.py"), "", text, ""]
    return "\n".join(out)


def couette_tables() -> str:
    here = ROOT / "reference/couette-study"
    cmd = "sh reference/couette-study/regenerate.sh"
    out = []
    for name, title in (("phi-c-vs-mu.csv", "The jamming fraction against friction"),
                        ("transition.csv", "The transition, group by group")):
        path = here / name
        out += [f"## {title}", "", source(path, cmd), "", csv_table(path, limit=60), ""]
    path = here / "table.csv"
    out += ["## Every run (selected columns)", "", source(path, cmd), "",
            csv_table(path, limit=30, columns=["group", "role", "phi_scene", "omega_rad_s", "mu",
                                               "seed", "steady_reached", "t_steady",
                                               "mean_pressure", "coordination",
                                               "wall_time"]), ""]
    return "\n".join(out)


# -- the gallery ------------------------------------------------------------------------------

def _figure_commands() -> dict[str, str]:
    """figure file name -> the command reference/figures/README.md gives for it."""
    text = (ROOT / "reference/figures/README.md").read_text()
    out = {}
    for item in re.split(r"\n\* ", "\n" + text):
        m = re.match(r"((?:`[^`]+`,? ?)+):\s*`([^`]+)`", item.strip().replace("\n", " "))
        if not m:
            continue
        names = re.findall(r"`([^`]+)`", m.group(1))
        first = names[0]
        for n in names:
            full = n if "." in n and not n.startswith(".") else first.rsplit(".", 1)[0] + n
            out[full] = re.sub(r"\s+", " ", m.group(2))
    return out


def _figure_notes() -> dict[str, str]:
    text = (ROOT / "reference/figures/README.md").read_text()
    out = {}
    for item in re.split(r"\n\* ", "\n" + text):
        item = re.sub(r"\s+", " ", item.strip())
        for n in re.findall(r"`([\w.-]+\.png)`", item.split(":")[0]):
            out[n] = item
    return out


def gallery() -> str:
    cmds, notes = _figure_commands(), _figure_notes()
    # figures whose command is in the data file beside them rather than the figures README
    cmds.setdefault("scale.png", json.loads((ROOT / "reference/figures/scale.json")
                                            .read_text()).get("command", ""))
    cmds.setdefault("converge-couette.png", json.loads((ROOT / "lammpsgran/data/flow-dt.json")
                                                       .read_text())["command"])
    groups = [
        ("Timestep, speed and accuracy", ROOT / "reference/figures", None),
        ("Elastic disks and photoelastic images", ROOT / "reference/elastic",
         "python reference/elastic/make_figures.py"),
        ("Granular analysis", ROOT / "reference/analysis", "python reference/analysis/checks.py"),
        ("The Couette study", ROOT / "reference/couette-study/figures",
         "sh reference/couette-study/regenerate.sh"),
    ]
    out = []
    for title, folder, default in groups:
        out += [f"## {title}", ""]
        for png in sorted(folder.glob("*.png")):
            rel = png.relative_to(ROOT)
            cmd = cmds.get(png.name) or default
            made = (f"Made by `{cmd}`" if cmd else "Its command: reference/figures/README.md")
            out += [f"### `{png.name}`", "",
                    f"![{png.stem}](../../{rel})", "",
                    f"{made} (last changed {_date(png)}).", ""]
            if png.name in notes:
                out += [notes[png.name].lstrip("* "), ""]
    return "\n".join(out)


PAGES = {
    "evidence-costs.md": costs,
    "evidence-flow-dt.md": flow_dt,
    "evidence-scale.md": scale,
    "evidence-analysis.md": analysis_checks,
    "evidence-reference.md": reference_tables,
    "evidence-couette.md": couette_tables,
    "gallery.md": gallery,
}


def write_all(srcdir) -> None:
    out = Path(srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    for name, make in PAGES.items():
        text = make()
        path = out / name
        if not path.exists() or path.read_text() != text:   # unchanged: no rebuild
            path.write_text(text)
