"""The summary observables of a run, averaged over its steady part: one row of a sweep table.

``summarize(run_or_path, start=None) -> dict`` returns exactly the keys of
:data:`OBSERVABLES` (each with a ``<name>_err``: its block-averaging error, same unit) and of
:data:`BOOKKEEPING`, plain Python floats (``n_frames`` an int), NaN where a quantity cannot be
measured (no repulsive contact, no tail), JSON-serialisable.  :data:`OBSERVABLES` is the one
table of their units and meanings: ``lammpsgran analyze`` prints from it and the sweep report
labels its axes and tables from it (:func:`label`).

The annulus keys (and their ``_err``) are present only for annulus runs.  Definitions:
:mod:`.fields` (pressure, with compression positive and the wall boundary term),
:mod:`.network` (coordination, rattlers, force tail), :mod:`.couette` (decay length, torque,
slip); errors: :mod:`.base` (block averaging over time).

The window starts at ``start`` [s] (default :func:`default_start`: the steady-state start of
:mod:`.steady`, at most half-way) and ends with the last frame.  All quantities come from one pass over the frames.
"""

from __future__ import annotations

import math

from .errors import AnalysisInputError  # noqa: F401
from .frames import as_run, frame_times, run_analyses  # noqa: F401

#: name -> (unit, one-line meaning) of every summary observable: the one table ``analyze``,
#: the sweep report and its tables read ("1": dimensionless; "d": mean disk diameters)
OBSERVABLES: dict[str, tuple[str, str]] = {
    "packing_fraction": ("1", "free-disk area / domain area"),
    "coordination": ("1", "contacts per non-rattler free disk (walls count)"),
    "rattler_fraction": ("1", "free disks with < 2 contacts (iterated) / free disks"),
    # (tr sum_c f (x) b + int tr sigma^k dA) / (2 A): see .fields
    "pressure": ("N/m", "2D mean pressure of the free disks, contact + kinetic"),
    "pressure_kinetic": ("N/m", "kinetic part of the pressure (fluctuations about the local "
                                "mean velocity)"),
    "force_tail": ("1", "beta of P(f/<f>) ~ exp(-beta f/<f>) on f/<f> in [1, 4]"),
    "decay_length_d": ("d", "annulus: shear-band decay length of v_theta"),
    "wheel_torque": ("N m", "annulus: torque the wheel applies to the grains (CCW > 0)"),
    "wheel_slip": ("1", "annulus: 1 - <v_theta / r> / Omega of the first layer"),
}
#: name -> (unit, meaning) of the window the observables were averaged over
BOOKKEEPING: dict[str, tuple[str, str]] = {
    "t_start": ("s", "start of the window analysed (first frame used)"),
    "t_end": ("s", "end of the window analysed (last frame used)"),
    "n_frames": ("frames", "frames analysed"),
}
ANNULUS_KEYS = ("decay_length_d", "wheel_torque", "wheel_slip")
BASE_KEYS = tuple(k for k in OBSERVABLES if k not in ANNULUS_KEYS)
UNITS = {k: unit for k, (unit, _) in {**OBSERVABLES, **BOOKKEEPING}.items()}


def label(name: str) -> str:
    """An axis label: ``"pressure [N/m]"``; a ``<name>_err`` takes its observable's unit,
    a name outside the tables is returned as it is."""
    unit = UNITS.get(name[:-4] if name.endswith("_err") else name)
    return f"{name} [{unit}]" if unit else name


def meaning(name: str) -> str:
    """The one-line meaning of an observable or bookkeeping key ("" when unknown)."""
    return {**OBSERVABLES, **BOOKKEEPING}.get(name, ("", ""))[1]


def keys(annulus: bool) -> list[str]:
    """The keys :func:`summarize` returns, in order (for a sweep table's columns)."""
    names = list(BASE_KEYS) + (list(ANNULUS_KEYS) if annulus else [])
    out = []
    for k in names:
        out += [k, f"{k}_err"]
    return out + ["t_start", "t_end", "n_frames"]


def default_start(run) -> float:
    """Where the steady part starts when none is given [s]: the steady-state start of
    :func:`lammpsgran.analysis.steady.steady_state` (a criterion on the kinetic energy of the
    grains: the first block after which no block mean leaves the last half's mean by more
    than 3 times its block spread) when that comes before half-way, else half-way through
    the run (a run that never settled by the criterion: its second half)."""
    from .steady import steady_state
    first, last, _ = frame_times(run)
    half = first + 0.5 * (last - first)
    st = steady_state(run)
    return min(st.t_steady, half) if st.reached else half


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def summarize(run_or_path, start: float | None = None) -> dict:
    """The summary observables of a run (module docstring): a Run or a run-directory path;
    ``start`` [s] the beginning of the averaging window (default: :func:`default_start`)."""
    from .couette import CouetteProfiles
    from .fields import CoarseGrainedFields
    from .network import ContactNetwork
    run = as_run(run_or_path)
    first, last, _ = frame_times(run)
    if start is None:
        start = default_start(run)
    elif not (isinstance(start, (int, float)) and math.isfinite(start)
              and first <= start <= last):
        raise AnalysisInputError("start", start, f"a time in [{first:.6g}, {last:.6g}] s "
                                 "(the run's first and last frames)")
    annulus = run.scene.domain.shape == "annulus"
    fields = CouetteProfiles(run) if annulus else CoarseGrainedFields(run)
    net = ContactNetwork(run)
    run_analyses([fields, net], t_start=float(start))
    r = {**fields.results, **net.results}
    src = {"packing_fraction": "mean_packing_fraction", "coordination": "coordination",
           "rattler_fraction": "rattler_fraction", "pressure": "mean_pressure",
           "pressure_kinetic": "mean_pressure_kinetic", "force_tail": "force_tail",
           "decay_length_d": "decay_length_d", "wheel_torque": "wheel_torque",
           "wheel_slip": "wheel_slip"}
    out: dict = {}
    for k in BASE_KEYS + (ANNULUS_KEYS if annulus else ()):
        out[k] = _f(r.get(src[k]))
        err = _f(r.get(f"{src[k]}_err"))
        # a constant (the packing fraction of a closed cell) has a block spread of rounding
        out[f"{k}_err"] = 0.0 if abs(err) <= 1e-12 * abs(out[k]) else err
    out["t_start"], out["t_end"] = float(fields.times[0]), float(fields.times[-1])
    out["n_frames"] = int(fields.n_frames)
    return out
