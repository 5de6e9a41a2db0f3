"""The schema reference page's block (docs/reference/scene-schema.md, once the README's
schema section), rendered from the table and the rules: ``markdown`` (one
markdown table per section and the rules across keys, between the ``BEGIN``/``END``
markers), ``readme_block`` (the block of a README's text) and ``write_readme`` (replace it in
a file).  ``tests/scene/test_schema.py`` checks that the README holds exactly this rendering."""

from __future__ import annotations

from typing import Any

from lammpsgran.converters import fmt
from .dsl import Derived, Field
from .rules import RULES
from .table import EXCLUSIVE, SECTIONS, exclusive_of, fields_of

BEGIN, END = "<!-- schema:begin -->", "<!-- schema:end -->"


def _literal(v: Any) -> str:
    if isinstance(v, str):
        return f'`"{v}"`'
    if isinstance(v, (list, tuple)):
        return "`[" + ", ".join(fmt(x) for x in v) + "]`"
    if isinstance(v, dict):
        return "`{}`" if not v else f"`{v}`"
    return f"`{fmt(v)}`"


def _default_text(f: Field) -> str:
    if f.required:
        return "required"
    text = f.default.doc if isinstance(f.default, Derived) else _literal(f.default)
    if f.zero is not None:
        text += f" (0: {f.zero.doc})"
    g = exclusive_of(f.section)
    if g and f.name == g.fallback[0]:
        text += f"; `{fmt(g.fallback[1])}` if none of " + ", ".join(g.names) + " is given"
    return text


def _cell(text: str) -> str:
    return text.replace("\n", " ").replace("|", "\\|").replace("\\\\|", "\\|")


def markdown() -> str:
    """The schema as markdown: one table per section (key, type, default, unit, allowed,
    meaning) and the rules across keys, between the README markers."""
    out = [BEGIN, "<!-- generated from lammpsgran/scene/schema/ by "
           "`python -m lammpsgran.scene --write docs/reference/scene-schema.md`; do not edit by hand -->", ""]
    for sec in SECTIONS:
        title = ("top level" if not sec.name else
                 f"`[[{sec.name}]]`" if sec.kind == "entries" else f"`[{sec.name}]`")
        out += [f"## {title}", "", "| key | type | default | unit | allowed | meaning |",
                "|---|---|---|---|---|---|"]
        for f in fields_of(sec.name):
            meaning = f.doc
            only = [w.doc for w in f.when if w.strict]
            ignored = [w.doc for w in f.when if not w.strict]
            if only:
                meaning += f" (only with {', '.join(only)})"
            if ignored:
                meaning += f" (ignored unless {', '.join(ignored)})"
            out.append("| " + " | ".join(_cell(c) for c in (
                f"`{f.name}`", f.check.type_name, _default_text(f), f.unit or "-",
                f.check.describe(), meaning)) + " |")
        out.append("")
    out += ["## Rules across keys", ""]
    out += [f"- {g.doc}" for g in EXCLUSIVE]
    out += [f"- `[{r.section}]` {r.doc}" for r in RULES]
    out += ["- A key marked \"only with\" is an error elsewhere (e.g. `kn` for lennard-jones, "
            "`width` for an annulus); one marked \"ignored unless\" is checked, then ignored. "
            "`scene.toml`, the resolved scene of a run, leaves out both.", "", END]
    return "\n".join(out) + "\n"


def readme_block(text: str) -> str | None:
    """The block between the markers of ``text`` (markers included), or None."""
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        return None
    return text[i:j + len(END)] + "\n"


def write_readme(path) -> bool:
    """Replace the README's schema block with :func:`markdown`; True if it changed."""
    from pathlib import Path
    p = Path(path)
    text = p.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise SystemExit(f"{p}: no {BEGIN} ... {END} markers")
    new = text[:i] + markdown().rstrip("\n") + text[j + len(END):]
    if new != text:
        p.write_text(new)
    return new != text
