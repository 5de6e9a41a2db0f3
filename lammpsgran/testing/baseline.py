"""Baselines of observables, not bits: what a run measured (every ``lammpsgran analyze`` key
with its block-averaging error), stored as a small JSON file with its provenance, and
compared within the stated errors.

A baseline ``NAME`` is the file ``NAME.json`` in the baseline directory:

* from the command line, ``lammpsgran baseline save RUNDIR NAME`` writes into
  ``--dir`` (default ``tests/baselines``, relative to the current directory);
* in a test, :func:`assert_matches_baseline` reads from the ``lammpsgran_baselines`` ini
  option (relative to pytest's rootdir) when set, else from ``baselines/`` beside the test
  file (``tests/baselines/`` for ``tests/test_x.py``: where the command line writes when
  run from the project's root; outside pytest, ``tests/baselines`` of the current directory);
  ``pytest --lammpsgran-update-baselines`` rewrites them.

The file::

    {"format": 1, "name": ..., "sigma": 3.0,
     "observables": {"pressure": {"value": ..., "error": ..., "unit": "N/m"}, ...},
     "window": {"start": null, "t_start": ..., "t_end": ..., "n_frames": ...},
     "scene_hash": ..., "scene": {the resolved scene},
     "provenance": {"run": path, "engine": ..., "nprocs": ..., "dt": ..., "steps": ...,
                    "versions": {...}, "created": ISO time, "by": what wrote it}}

Two values agree when ``|a - b| <= sigma * sqrt(err_a^2 + err_b^2)``: the difference of two
independent estimates has that spread.  A value both runs report without error (a closed
box's packing fraction) must agree to 1e-9 relative; NaN (not measurable) must be NaN in
both.  A run of another scene (any resolved key differing) is refused, naming the keys.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

from lammpsgran.errors import InputError
from lammpsgran.testing.report import CheckFailed, failure, num

FORMAT = 1
DEFAULT_DIR = Path("tests") / "baselines"
SIGMA = 3.0


class BaselineError(InputError):
    """Bad input to a baseline: names the argument (``key``, also ``name``), the value and
    what is allowed -- the package's one invalid-input error
    (:class:`lammpsgran.errors.InputError`), so the command line exits 2 on it as on any."""

    @property
    def name(self) -> str:
        """The argument the error is about (the same as ``key``)."""
        return self.key


def _check_name(name: str) -> str:
    if not isinstance(name, str) or not name or any(c in name for c in "/\\") \
            or name.startswith("."):
        raise BaselineError("NAME", name, "a file name without a directory (letters, digits, "
                            "'-', '_', '.'), e.g. 'hopper'")
    return name


def path_of(name: str, directory) -> Path:
    """The file of baseline ``name`` in ``directory``: ``DIRECTORY/NAME.json``.

    Raises :class:`BaselineError` for a name that is empty, starts with a dot or holds a
    path separator."""
    return Path(directory) / f"{_check_name(name)}.json"


def _clean(x):
    return None if isinstance(x, float) and not math.isfinite(x) else x


def measure(run, start: float | None = None) -> dict:
    """A baseline's content (module docstring) from a run (a Run or a path)."""
    import hashlib
    from lammpsgran.analysis.summary import UNITS
    from lammpsgran.testing.measure import open_run, summary
    try:
        run = open_run(run)
    except CheckFailed as exc:
        raise BaselineError("RUNDIR", str(run), str(exc)) from None
    s = summary(run, start)
    obs = {k: {"value": _clean(float(v)), "error": _clean(float(s.get(f"{k}_err", math.nan))),
               "unit": UNITS.get(k, "")}
           for k, v in s.items() if not k.endswith("_err") and k not in ("t_start", "t_end",
                                                                          "n_frames")}
    text = (run.path / "scene.toml").read_text()
    m = run.manifest
    return {"format": FORMAT, "sigma": SIGMA, "observables": obs,
            "window": {"start": start, "t_start": s["t_start"], "t_end": s["t_end"],
                       "n_frames": s["n_frames"]},
            "scene_hash": hashlib.sha256(text.encode()).hexdigest()[:16],
            "scene": run.scene_data,
            "provenance": {"run": str(run.path.resolve()), "engine": m.engine,
                           "nprocs": m.nprocs, "dt": m.dt,
                           "steps": m.steps_done, "seed": m.seed,
                           "versions": m.versions,
                           "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}}


def save(run, name: str, directory=DEFAULT_DIR, *, start: float | None = None,
         by: str = "lammpsgran baseline save") -> Path:
    """Measure ``run`` and write baseline ``name`` into ``directory``; returns the path."""
    path = path_of(name, directory)
    data = {"name": name, **measure(run, start)}
    data["provenance"]["by"] = by
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)
    return path


def load(name: str, directory=DEFAULT_DIR) -> dict:
    """The stored baseline ``name`` (observable -> mean, error, unit, ...), as
    ``lammpsgran baseline save`` or ``--lammpsgran-update-baselines`` wrote it.

    Raises :class:`BaselineError` naming how to record it when there is none."""
    path = path_of(name, directory)
    if not path.is_file():
        raise BaselineError("NAME", name, f"no baseline {path}: record it with `lammpsgran "
                            f"baseline save RUNDIR {name} --dir {path.parent}`, or run pytest "
                            "with --lammpsgran-update-baselines")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise BaselineError("NAME", name, f"{path} is not JSON ({exc})") from None
    if data.get("format") != FORMAT or "observables" not in data:
        raise BaselineError("NAME", name, f"{path} is not a lammpsgran baseline (format "
                            f"{FORMAT})")
    return data


def _scene_diff(a: dict, b: dict, prefix="") -> list[str]:
    keys = []
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            keys += _scene_diff(x, y, f"{prefix}{k}.")
        elif x != y:
            keys.append(f"{prefix}{k}")
    return keys


def compare(base: dict, now: dict, sigma: float | None = None) -> list[tuple]:
    """One row per observable: ``(key, baseline, its error, now, its error, z, ok)``."""
    sigma = float(base.get("sigma", SIGMA) if sigma is None else sigma)
    rows = []
    for key, b in base["observables"].items():
        n = now["observables"].get(key, {"value": None, "error": None})
        bv, be, nv, ne = (math.nan if v is None else float(v)
                          for v in (b["value"], b["error"], n["value"], n["error"]))
        if math.isnan(bv) or math.isnan(nv):
            ok, z = math.isnan(bv) and math.isnan(nv), math.nan
        else:
            spread = math.hypot(be if math.isfinite(be) else 0.0,
                                ne if math.isfinite(ne) else 0.0)
            if spread > 0:
                z = (nv - bv) / spread
                ok = abs(z) <= sigma
            else:
                z = math.nan
                ok = abs(nv - bv) <= 1e-9 * max(abs(bv), abs(nv), 1e-300)
        rows.append((key, bv, be, nv, ne, z, ok))
    return rows


def assert_matches_baseline(run, name: str, *, sigma: float | None = None, directory=None,
                            start: float | None = None):
    """The observables of ``run`` agree with baseline ``name`` within the stated errors
    (module docstring); with ``--lammpsgran-update-baselines`` the baseline is rewritten
    from ``run`` instead.  ``directory``: where baselines live (default: see module
    docstring); ``start`` [s]: the averaging window (default: the baseline's)."""
    __tracebackhide__ = True
    from lammpsgran.testing.measure import open_run
    from lammpsgran.testing.runs import SETTINGS
    from lammpsgran.testing.report import tolerance
    if sigma is not None:
        sigma = tolerance("sigma", sigma, "combined standard errors")
    directory = Path(directory) if directory is not None else baseline_dir()
    run = open_run(run)
    try:
        if SETTINGS.update_baselines:
            save(run, name, directory, start=start, by="pytest --lammpsgran-update-baselines")
            return None
        base = load(name, directory)
        now = measure(run, base["window"].get("start") if start is None else start)
    except BaselineError as exc:
        raise CheckFailed(f"baseline {name!r}: {exc.allowed}") from None
    if now["scene_hash"] != base.get("scene_hash"):
        diff = _scene_diff(base.get("scene", {}), now["scene"])
        raise CheckFailed(f"baseline {name!r} was recorded from another scene (differs in "
                          f"{', '.join(diff[:8]) or 'its name'}): rerun with "
                          "--lammpsgran-update-baselines if the change is meant")
    rows = compare(base, now, sigma)
    bad = [r for r in rows if not r[6]]
    if not bad:
        return rows
    sig = float(base.get("sigma", SIGMA) if sigma is None else sigma)
    prov = base.get("provenance", {})
    table_rows = [(k, num(bv, 5), num(be, 3), num(nv, 5), num(ne, 3),
                   "-" if math.isnan(z) else f"{z:+.1f}", "ok" if ok else "DIFFERS")
                  for k, bv, be, nv, ne, z, ok in sorted(rows, key=lambda r: r[6])]
    raise failure(
        f"{len(bad)} of {len(rows)} observables of {str(run.path)!r} differ from baseline "
        f"{name!r} by more than {sig:g} sigma",
        ("observable", "baseline", "+-", "now", "+-", "z", ""), table_rows,
        [f"baseline: {path_of(name, directory)}, from a {prov.get('engine')} run of "
         f"{prov.get('created')} (lammpsgran {prov.get('versions', {}).get('lammpsgran')})",
         "if the change is meant: pytest --lammpsgran-update-baselines"])


def baseline_dir() -> Path:
    """Where :func:`assert_matches_baseline` looks (module docstring)."""
    from lammpsgran.testing.runs import SETTINGS, current_test_dir
    if SETTINGS.baseline_dir is not None:
        return SETTINGS.baseline_dir
    here = current_test_dir()
    return here / "baselines" if here is not None else DEFAULT_DIR
