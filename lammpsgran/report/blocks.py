"""Structured blocks of a report page: what a section adds below its figures (a heading, a
table, a figure, a note).  ``templates/report.html.j2`` lays them out and escapes every value;
no HTML is built in Python."""

from __future__ import annotations


def block(heading=None, table=None, figure=None, note=None, warning=None) -> dict:
    """Every key the template reads, so StrictUndefined catches real omissions only."""
    return {"heading": heading, "table": table, "figure": figure, "note": note,
            "warning": warning}


def heading(text: str) -> dict:
    """A section heading (``<h2>``)."""
    return block(heading=text)


def table(rows: list[tuple], header: tuple | None = None) -> dict:
    """A table of ``rows`` (one cell per item), under the column names ``header`` when
    given (None: no header row)."""
    return block(table={"header": list(header or ()), "rows": [list(r) for r in rows]})


def figure(src: str, caption: str) -> dict:
    """An image ``src`` (a path relative to the page, ``figures/x.png``) with its
    ``caption``, which is also its alt text."""
    return block(figure={"src": src, "caption": caption})


def note(text: str) -> dict:
    """A paragraph of explanation in the page's note style."""
    return block(note=text)


def warning(text: str) -> dict:
    """A note the reader must not miss (e.g. a comparison that exercised nothing)."""
    return block(warning=text)
