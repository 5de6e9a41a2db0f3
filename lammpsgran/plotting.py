"""The one place figures meet matplotlib: the backend, saving a figure, and the data files
(CSV, JSON) written beside it.

:func:`pyplot` picks the non-interactive ``Agg`` backend only when nobody has chosen one: not
when ``matplotlib.pyplot`` is already imported (a script or a notebook that plots), not when
``MPLBACKEND`` is set, not inside IPython/Jupyter (whose inline backend stays); so a page
written from a headless run needs no display, and a notebook that calls ``Analysis.plot`` keeps
showing its figures.  matplotlib is imported here, inside the functions, never at import time.
"""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import numpy as np


def pyplot():
    """``matplotlib.pyplot``, with the ``Agg`` backend if no backend was chosen yet."""
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND") \
            and "IPython" not in sys.modules:
        import matplotlib
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, path, dpi: int = 110, *, tight: bool = True, **savefig) -> str:
    """Write ``fig`` to ``path`` and close it; returns the file name.  The one figure saver
    of the package: ``tight`` crops to the drawn area (``bbox_inches="tight"``), ``savefig``
    passes on (``facecolor=`` ...)."""
    if tight:
        savefig.setdefault("bbox_inches", "tight")
    fig.savefig(path, dpi=dpi, **savefig)
    pyplot().close(fig)
    return Path(path).name


def axes_for(path_or_ax, figsize=(6.4, 4.0)):
    """(fig, ax, path): a new figure when given a path or None, else the given Axes (an
    analysis's ``plot(path_or_ax)`` draws into a notebook's axes or writes a file)."""
    plt = pyplot()
    if path_or_ax is None or isinstance(path_or_ax, (str, Path)):
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax, path_or_ax
    return path_or_ax.figure, path_or_ax, None


def finish_figure(fig, path):
    """What ``plot(path_or_ax)`` returns: the file written (:func:`save_figure`) when it was
    given a path, else the figure (left open, to show)."""
    if path is not None:
        save_figure(fig, path)
        return Path(path)
    return fig


def _cell(v) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{v:.8g}"
    return v


def write_columns_csv(path, columns: dict) -> str:
    """The data of a figure as CSV: one column per key of ``columns`` (arrays or scalars; a
    shorter column is padded with empty cells), floats to 8 significant digits.  Returns
    the file name (what a page links to)."""
    path = Path(path)
    keys = list(columns)
    cols = [np.atleast_1d(np.asarray(columns[k], dtype=object)) for k in keys]
    n = max((len(c) for c in cols), default=0)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for i in range(n):
            w.writerow([_cell(c[i]) if i < len(c) else "" for c in cols])
    return path.name


def _json_default(o):
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def write_json(path, data, indent: int = 1) -> str:
    """``data`` as JSON (NumPy scalars and arrays as numbers and lists, anything else that
    JSON lacks as its ``str``; NaN and inf kept as JavaScript writes them).  Returns the file
    name."""
    path = Path(path)
    path.write_text(json.dumps(data, indent=indent, default=_json_default, allow_nan=True)
                    + "\n")
    return path.name


__all__ = ["pyplot", "save_figure", "axes_for", "finish_figure", "write_columns_csv",
           "write_json"]
