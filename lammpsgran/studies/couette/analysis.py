"""What the Couette study measures in one run (on a Dask worker), as plain numbers.

:func:`analyze_point` reads a finished run directory in two passes over its frames:

1. :class:`~lammpsgran.analysis.stationarity.ObservableSeries` over every frame: the
   pressure and coordination frame by frame, so that the run is judged steady on its
   kinetic energy, pressure and coordination
   (:func:`~lammpsgran.analysis.stationarity.steadiness`), and the averaging window starts
   where all three are steady;
2. :class:`~lammpsgran.analysis.couette.CouetteProfiles` and
   :class:`~lammpsgran.analysis.network.ContactNetwork` over that window: the profiles,
   the mean pressure and coordination with their block errors, the wheel's slip and torque,
   the shear band, the contact network; the sheared layer's inertial number
   (:func:`~lammpsgran.analysis.regime.layer_inertial_number`) and ``P / k_n``.

:func:`analyze_cached` keeps the result as JSON beside the study and reuses it while the
run's manifest is unchanged and the analysis is this version's (``ANALYSIS_VERSION``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lammpsgran.plotting import write_json

ANALYSIS_VERSION = 3      # 1: lammpsgran 0.1's kinetic-energy steadiness; 2: issue 31's;
                          # 3: a stopped continuation's wall time counts the run's segments
G2_FRAMES = 3


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def _run(rundir):
    from lammpsgran.rundir.reader import Run
    return Run(rundir)


def run_wall_time(m) -> float:
    """A run's wall time [s] over its segments: every segment that ended with its time
    recorded, plus the stopped one's where the run was stopped in a continuation (the
    manifest's own ``wall_time`` is then that segment's alone, up to its last heartbeat).
    A segment killed without a record (a worker stopped before it wrote one) is not
    counted, so this is a lower bound for a run resumed after such a stop."""
    done = sum(float(sg.wall_time) for sg in m.segments if sg.wall_time)
    last = m.segments[-1] if m.segments else None
    if last is not None and not last.wall_time and m.wall_time:
        return done + float(m.wall_time)
    return done if done > 0 else float(m.wall_time or 0.0)


def analyze_point(rundir) -> dict:
    """Everything the study needs from one run directory (module docstring), as plain
    numbers and lists (picklable and JSON-able)."""
    from lammpsgran.analysis import ContactNetwork, CouetteProfiles, run_analyses
    from lammpsgran.analysis.regime import layer_inertial_number
    from lammpsgran.analysis.stationarity import ObservableSeries, as_record, steadiness
    from lammpsgran.analysis.transition import fluidity_length
    run = _run(rundir)
    series = ObservableSeries(run)
    run_analyses([series])
    st = steadiness(run, series)
    C, N = CouetteProfiles(run), ContactNetwork(run)
    run_analyses([C, N], t_start=st.t_start)
    r, n = C.results, N.results
    dom = C.domain
    x = r["distance_d"]
    x_max = (dom.r_out - dom.r_in) / dom.d_mean
    sel = (x >= 0) & (x <= x_max)
    fl = fluidity_length(x, r["strain_rate"], r["mu"], r.get("strain_rate_err"),
                         r["fit_window_d"])
    m, scene = run.manifest, run.scene
    rho_2d = float(scene.particles.density) * float(scene.particles.thickness)
    kn = float(getattr(scene.contact, "kn", math.nan) or math.nan)
    wall = dict(scene.walls.contact or {})
    out = {"analysis_version": ANALYSIS_VERSION, "rundir": str(run.path),
           "name": run.path.name, "scene": scene.name,
           "phi_nominal": float(scene.particles.packing_fraction),
           "omega": float(scene.walls.inner_omega), "mu": float(scene.contact.mu),
           "wall_mu": float(wall.get("mu", scene.contact.mu)),
           "kn": kn, "seed": int(scene.particles.seed), "rho_2d": rho_2d,
           "n_free": int(m.n_free), "n_atoms": int(m.n_atoms),
           "wall_time": run_wall_time(m), "dt": float(m.dt),
           "duration": float(m.duration or 0.0), "steps": int(m.steps or 0),
           "settle": m.notes.get("settle", {}), "dt_rule": str(m.notes.get("dt_rule", "")),
           "t_steady": st.t_start, "steady_reached": bool(st.reached),
           "steady": st.describe(), "steadiness": as_record(st),
           "t_start": C.blocks.t_start, "t_end": C.blocks.t_end,
           "n_frames": C.blocks.n_frames, "blocks": C.blocks.describe(),
           "inner_radius": dom.r_in, "outer_radius": dom.r_out, "d_mean": dom.d_mean,
           "width": C.width}
    out["turns"] = abs(out["omega"]) * out["t_end"] / (2 * math.pi)
    out["window_turns"] = abs(out["omega"]) * (out["t_end"] - out["t_start"]) / (2 * math.pi)
    for k in ("mean_packing_fraction", "mean_pressure", "mean_pressure_kinetic",
              "wheel_torque", "outer_torque", "wheel_slip", "decay_length_d"):
        v, e = _plain(r.get(k)), _plain(r.get(f"{k}_err"))
        # a constant (the packing fraction of a closed cell) has a block spread of rounding
        if isinstance(v, float) and isinstance(e, float) and abs(e) <= 1e-12 * abs(v):
            e = 0.0
        out[k], out[f"{k}_err"] = v, e
    out["pressure_over_kn"] = out["mean_pressure"] / kn if kn > 0 else math.nan
    out["fit_window_d"] = _plain(r["fit_window_d"])
    out["decay_amplitude"] = _plain(r["decay_amplitude"])
    for k in ("coordination", "rattler_fraction", "force_tail", "tail_amplitude",
              "anisotropy", "chain_fraction"):
        out[k], out[f"{k}_err"] = _plain(n.get(k)), _plain(n.get(f"{k}_err"))
    prof = {"distance_d": x[sel], "r": C.r[sel]}
    for k in ("v_norm", "mu", "strain_rate", "pressure", "packing_fraction", "shear_stress"):
        prof[k], prof[f"{k}_err"] = r[k][sel], r[f"{k}_err"][sel]
    out["profile"] = {k: _plain(v) for k, v in prof.items()}
    layer = layer_inertial_number(x[sel], r["strain_rate"][sel], r["pressure"][sel],
                                  dom.d_mean, rho_2d)
    out["inertial_number"] = layer["I"]
    out["gamma_dot_layer"] = layer["gamma_dot"]
    out["pressure_layer"] = layer["pressure"]
    # the rate the wheel would impose on a layer one diameter thick without slip, beside it
    out["gamma_dot_wheel_nominal"] = abs(out["omega"]) * dom.r_in / dom.d_mean
    out["forces"] = {k: _plain(n[k]) for k in ("force_centers", "pdf", "pdf_err")}
    out["n_forces"] = int(np.sum(N._acc.total["ftot"])) if N._acc.total else 0
    out["fluidity"] = {k: _plain(v) for k, v in fl.items()}
    th = run.thermo
    s = series.results.series
    out["series"] = {"time": _plain(np.asarray(series.times)),
                     "pressure": _plain(s.pressure), "coordination": _plain(s.coordination),
                     "energy_time": _plain(th["time"]),
                     "energy": _plain(th["ke_trans"] + th["ke_rot"])}
    return out


def analyze_cached(rundir, cache) -> dict:
    """:func:`analyze_point`, kept as JSON in ``cache`` and reused while the run's manifest
    is unchanged and the cache is this analysis version's (a resumed study does not analyse
    finished runs again).  The point's ``rundir`` is where the run is now (a study moved, or
    resumed from another directory, reads its runs where they are, not where they were
    analysed)."""
    rundir, cache = Path(rundir), Path(cache)
    stamp = (rundir / "manifest.json").stat().st_mtime_ns
    if cache.is_file():
        try:
            saved = json.loads(cache.read_text())
            if saved.get("_manifest_mtime_ns") == stamp and \
                    saved.get("analysis_version") == ANALYSIS_VERSION:
                return saved | {"rundir": str(rundir)}
        except (OSError, ValueError):
            pass
    out = analyze_point(rundir)
    out["_manifest_mtime_ns"] = stamp
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp")
    write_json(tmp, out, indent=None)
    tmp.replace(cache)
    return out


def stress_optic_for(rundir) -> float:
    """The one stress-optic coefficient [1/Pa] of the whole study: ``"auto"`` (one fringe at
    R/2 from a contact carrying the 95th percentile load) on the last frame of the most
    loaded run, so that every image of the study shares one calibration."""
    from lammpsgran.analysis.gsquared import GSquared
    G = GSquared(rundir, stress_optic="auto").run(start=-1)
    return float(G.results["stress_optic"])


def g2_point(rundir, stress_optic: float, t_start: float, frames: int = G2_FRAMES) -> dict:
    """G^2 of the synthetic photoelastic images of ``frames`` frames of the averaging window
    (from ``t_start`` [s]) of one run (one ``stress_optic`` [1/Pa] for the whole study): per
    image the mean G^2 over the disks' interiors [1/px^2] and the frame's contact pressure
    [N/m]."""
    from lammpsgran.analysis.frames import frame_times
    from lammpsgran.analysis.gsquared import GSquared
    run = _run(rundir)
    first, last, n = frame_times(run)
    k0 = int(math.ceil((t_start - first) / max(last - first, 1e-300) * (n - 1)))
    step = max(1, (n - k0) // max(1, frames))
    G = GSquared(run, stress_optic=stress_optic).run(start=k0, step=step,
                                                     stop=k0 + step * frames)
    r = G.results
    return {"name": run.path.name, "rundir": str(run.path),
            "image_g2": _plain(r["image_g2"]),
            "image_pressure": _plain(r["image_pressure"]), "times": _plain(G.times),
            "stress_optic": float(r["stress_optic"]), "m_per_pixel": float(r["m_per_pixel"])}
