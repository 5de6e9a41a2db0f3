"""The results table: one row per run in ``results.csv`` (and ``results.parquet`` when
pyarrow is installed), one row per point in ``results-mean.csv``
(:mod:`lammpsgran.sweep.means`); :func:`write_table`, :func:`read_table`,
:func:`read_means`, :func:`as_table` (a DataFrame when pandas is installed), ``parse_cell``,
and :func:`exit_status` (0 every run ok, 1 some failed, 3 some went unstable)."""

from __future__ import annotations

import csv
import io
import json
import os
import tomllib
from pathlib import Path

from .definition import SWEEP_FILE

RESULTS_CSV, RESULTS_PARQUET = "results.csv", "results.parquet"
MANIFEST_COLUMNS = ("status", "message", "wall_time", "ns_per_atom_step", "steps_done", "steps",
                    "dt")
EXIT_OK, EXIT_FAILED, EXIT_UNSTABLE = 0, 1, 3


def _columns(rows: list[dict], keys: list[str]) -> list[str]:
    fixed = ["run", *keys, *MANIFEST_COLUMNS]
    extra = sorted({c for r in rows for c in r} - set(fixed) - {"summary_error"},
                   key=lambda c: (c[:-4] if c.endswith("_err") else c, c.endswith("_err")))
    tail = ["summary_error"] if any("summary_error" in r for r in rows) else []
    return fixed + extra + tail


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


def parse_cell(text: str):
    """A results.csv cell back to a value: numbers (``nan``, ``inf`` too, as written from
    floats), lists, booleans; else the text."""
    if text == "":
        return None
    if text in ("nan", "inf", "-inf"):
        return float(text)
    try:
        return json.loads(text)
    except ValueError:
        return text


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _csv(rows: list[dict], cols: list[str]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue().encode()


def write_table(rows: list[dict], out, keys: list[str]) -> list[Path]:
    """``results.csv`` (always), ``results-mean.csv`` (one row per point, averaged over the
    replicas: :mod:`lammpsgran.sweep.means`) and ``results.parquet`` (when pyarrow is installed)."""
    from lammpsgran.sweep.means import MEANS_CSV, aggregate, columns
    out = Path(out)
    cols = _columns(rows, keys)
    _write_atomic(out / RESULTS_CSV, _csv(rows, cols))
    means = aggregate(rows, keys)
    _write_atomic(out / MEANS_CSV, _csv(means, columns(means, keys)))
    written = [out / RESULTS_CSV, out / MEANS_CSV]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    data = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} and kinds:
            vals = [None if v is None else (float(v) if float in kinds else v) for v in vals]
        elif len(kinds) > 1 or kinds & {dict}:
            vals = [None if v is None else _cell(v) for v in vals]   # mixed: as written in CSV
        data[c] = vals
    try:
        sink = pa.BufferOutputStream()
        pq.write_table(pa.table(data), sink)
    except Exception as exc:  # noqa: BLE001 - results.csv is written; Parquet is a bonus
        import warnings
        warnings.warn(f"results.parquet not written ({type(exc).__name__}: {exc}); "
                      f"{RESULTS_CSV} has the table", stacklevel=2)
        return written
    _write_atomic(out / RESULTS_PARQUET, sink.getvalue().to_pybytes())
    written.append(out / RESULTS_PARQUET)
    return written


def read_table(sweepdir, name: str = RESULTS_CSV) -> list[dict]:
    """``SWEEPDIR/results.csv`` (or another table of the sweep, ``name``) as a list of dicts
    (values parsed back: numbers, lists, NaN)."""
    with open(Path(sweepdir) / name, newline="") as f:
        return [{k: parse_cell(v) for k, v in r.items()} for r in csv.DictReader(f)]


def read_means(sweepdir) -> list[dict]:
    """``SWEEPDIR/results-mean.csv``: one row per point, each quantity's mean over the
    replicas with ``_sem`` (across replicas) and ``_err`` (within-run blocks), as
    :mod:`lammpsgran.sweep.means` describes; computed from ``results.csv`` for a sweep written before
    the file existed.  The report and the study commands read a sweep's means through this;
    in a notebook ``pandas.read_csv("SWEEPDIR/results-mean.csv")`` reads the same table."""
    from lammpsgran.sweep.means import MEANS_CSV, aggregate
    sweepdir = Path(sweepdir)
    if (sweepdir / MEANS_CSV).is_file():
        return read_table(sweepdir, MEANS_CSV)
    keys = list(tomllib.loads((sweepdir / SWEEP_FILE).read_text())["sweep"].get("keys", []))
    return aggregate(read_table(sweepdir), keys)


def as_table(rows: list[dict], keys: list[str]):
    """A pandas DataFrame when pandas is installed, else the list of dicts."""
    try:
        import pandas as pd
    except ImportError:
        return rows
    return pd.DataFrame(rows, columns=_columns(rows, keys))


def exit_status(rows: list[dict]) -> int:
    """0 every run ok; 1 some run failed (error); 3 some went unstable and none failed."""
    statuses = {r.get("status") for r in rows}
    if statuses - {"ok", "unstable"}:
        return EXIT_FAILED
    return EXIT_UNSTABLE if "unstable" in statuses else EXIT_OK
