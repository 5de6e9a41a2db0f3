"""A sweep's table averaged over its replicas: ``results-mean.csv``, one row per point.

Runs that differ only in ``particles.seed`` (``--seeds N``, or a grid over the key) are
replicas of one point: the same physics from another packing.  :func:`aggregate` turns the
per-run rows of ``results.csv`` into one row per point (the point's other keys), with for
every numeric column ``NAME`` of the ``ok`` runs:

==================  ==========================================================================
``NAME``            mean over the replicas (the finite values)
``NAME_sem``        standard error of that mean across replicas, ``std(ddof=1) / sqrt(n)``;
                    NaN with fewer than two replicas
``NAME_err``        the within-run block errors carried to the mean, ``sqrt(sum err_i^2) / n``
                    (only where the runs have a ``NAME_err``: the summary observables): what
                    ``NAME_sem`` would be if the blocks caught all the run-to-run spread, so
                    ``NAME_sem / NAME_err`` shows how much blocks understate it
==================  ==========================================================================

plus ``n_runs`` (replicas in the sweep) and ``n_ok`` (those that ended ``ok``), and the cost
``wall_per_sim_s``: wall seconds per simulated second (``wall_time / (steps_done * dt)``).
Units are those of ``results.csv`` (:data:`lammpsgran.analysis.summary.OBSERVABLES`).  The
sweep writes the file with ``results.csv``; ``lammpsgran report``, the study commands and a
notebook read it the same way (:func:`lammpsgran.sweep.read_means`, or
``pandas.read_csv``).
"""

from __future__ import annotations

import math

MEANS_CSV = "results-mean.csv"
REPLICA_KEY = "particles.seed"
#: per-run columns that are not averaged (the table's own bookkeeping)
NOT_AVERAGED = ("run", "status", "message", "summary_error")
COST = "wall_per_sim_s"


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v) -> bool:
    return _number(v) and math.isfinite(v)


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


def replica_key(keys) -> str | None:
    """The key whose values are replicas (``particles.seed``) when the sweep varies it."""
    return REPLICA_KEY if REPLICA_KEY in keys else None


def cost(row: dict) -> float:
    """Wall seconds per simulated second of one run [s/s] (NaN when unknown)."""
    wall, done, dt = row.get("wall_time"), row.get("steps_done"), row.get("dt")
    if not (_finite(wall) and _finite(done) and _finite(dt)) or done * dt <= 0:
        return math.nan
    return float(wall) / (float(done) * float(dt))


def mean_sem(values) -> tuple[float, float, int]:
    """(mean, standard error across the values, n) over the finite ``values``; NaN mean for
    none, NaN error for fewer than two."""
    vals = [float(v) for v in values if _finite(v)]
    n = len(vals)
    if not n:
        return math.nan, math.nan, 0
    mean = sum(vals) / n
    if n < 2:
        return mean, math.nan, n
    var = sum((v - mean) ** 2 for v in vals) / (n - 1)
    return mean, math.sqrt(var / n), n


def block_error(errors, n: int) -> float:
    """The replicas' block errors carried to their mean: ``sqrt(sum err^2) / n``; NaN unless
    every one of the ``n`` runs has a finite error."""
    errs = [float(e) for e in errors if _finite(e)]
    if n == 0 or len(errs) != n:
        return math.nan
    return math.sqrt(sum(e * e for e in errs)) / n


def aggregate(rows: list[dict], keys: list[str]) -> list[dict]:
    """One row per point (module docstring): ``rows`` as in ``results.csv``, ``keys`` the
    sweep's keys (the replica key among them is averaged over)."""
    rk = replica_key(keys)
    point_keys = [k for k in keys if k != rk]
    numeric = []
    for r in rows:
        for c, v in r.items():
            if c not in numeric and c not in keys and c not in NOT_AVERAGED and _number(v) \
                    and not c.endswith("_err"):
                numeric.append(c)
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(_hashable(r.get(k)) for k in point_keys), []).append(r)
    out = []
    for combo, members in groups.items():
        ok = [r for r in members if r.get("status") == "ok"]
        row = {k: (list(v) if isinstance(v, tuple) else v) for k, v in zip(point_keys, combo)}
        row.update(n_runs=len(members), n_ok=len(ok))
        for c in numeric:
            mean, sem, n = mean_sem(r.get(c) for r in ok)
            row[c], row[f"{c}_sem"] = mean, sem
            if any(f"{c}_err" in r for r in ok):
                row[f"{c}_err"] = block_error([r.get(f"{c}_err") for r in ok
                                               if _finite(r.get(c))], n)
        row[COST], row[f"{COST}_sem"], _ = mean_sem(cost(r) for r in ok)
        out.append(row)
    return out


def columns(means: list[dict], keys: list[str]) -> list[str]:
    """``results-mean.csv``'s columns: the point's keys, the counts, then each quantity
    followed by its ``_sem`` and ``_err``."""
    rk = replica_key(keys)
    fixed = [k for k in keys if k != rk] + ["n_runs", "n_ok"]
    from lammpsgran.analysis.summary import OBSERVABLES
    names = []
    for r in means:
        for c in r:
            base = c[:-4] if c.endswith(("_sem", "_err")) else c
            if base not in names and base not in fixed:
                names.append(base)
    # the observables first, in their table's order, then the cost, then the bookkeeping
    names.sort(key=lambda c: (0, list(OBSERVABLES).index(c)) if c in OBSERVABLES else
               (1, 0) if c == COST else (2, 0))
    cols = list(fixed)
    for name in names:
        cols += [c for c in (name, f"{name}_sem", f"{name}_err")
                 if any(c in r for r in means)]
    return cols
