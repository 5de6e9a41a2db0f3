"""The Couette study of Howell, Behringer & Veje: replicas, wheel speed, friction, two cells.

``lammpsgran study couette`` measures the jamming transition of a sheared 2D Couette cell
and sets it against the experiment (Howell, Behringer & Veje, PRL 82, 5241 (1999); Veje,
Howell & Behringer, PRE 59, 739 (1999)).  The study is a set of *groups*, each one sweep
(:mod:`lammpsgran.sweep`: one Dask task per run) over packing fractions with
``seeds`` replicas per fraction (independent packings: ``particles.seed`` = the scene's seed
+ 0, 1, ...):

``rate``        the built-in ``couette`` cell (wheel 0.05 m, ring 0.15 m, ~1000 disks) at the
                seed's friction ``mu = 0.28``, one group per wheel speed of ``omegas``
                (default 1, 3.16, 10 rad/s: a decade);
``friction``    the same cell at the wheel speed ``scan_omega`` (default the middle speed)
                for each friction of ``mu_scan``, each over its own window of packing
                fractions around its transition (the ``rate`` group at ``scan_omega``
                gives ``mu = 0.28``);
``experiment``  the experiment's own cell (the built-in ``couette-howell`` scene, whose
                description says which of its numbers come from the papers) at the rim
                speed of the scaled cell at ``scan_omega``, at ``experiment_fractions``.

Every run shears for ``turns`` wheel turns (``duration = turns * 2 pi / |Omega|``, 3 turns:
``Omega t_end = 6 pi``) from a settled start, so a slower wheel runs longer.  Each run is
averaged over its steady part: the kinetic-energy criterion of
:mod:`lammpsgran.analysis.steady` (:func:`lammpsgran.analysis.summary.default_start`); a run
that does not reach it before half-way is continued from its last checkpoint by its own
length (``extend`` times at most, default 3: 3 turns, then 6, 9, 12; the sweep keeps an
extended run as its point's, :func:`lammpsgran.rundir.lifecycle.extends_scene`) and judged
again over the whole run; one still not steady after that is listed with the criterion's
reason and left out of every mean and fit.  A point (group, packing fraction) is the mean over its steady
replicas; its error is the replicas' standard error (std / sqrt(n), ddof = 1), with the
block error over time (each replica's blocks, combined as sqrt(sum e_i^2) / n) beside it.

**Inertial number** (2D).  Each run's ``I = gamma_dot d / sqrt(P / rho_2D)`` at the wheel:
``gamma_dot`` [1/s] and ``P`` [N/m] are the coarse-grained strain rate and pressure of
:class:`~lammpsgran.analysis.couette.CouetteProfiles` averaged over the shear band's first
layers, ``BAND_D`` = 0.5-2 mean diameters from the wheel, and ``d`` [m] the mean diameter.
``P`` is a 2D stress (force per length, N/m), so the density that goes with it is the areal
mass density of a disk, ``rho_2D = particles.density * particles.thickness`` [kg/m^2]:
``P / rho_2D`` is then a squared velocity [m^2/s^2], as ``P_3D / rho`` is in 3D, and ``I`` is
the same number the 3D definition gives with ``P_3D = P / thickness`` and ``rho = density``.

**Time step.**  Every run uses ``run.dt = "auto"`` when the package's automatic timestep has
a flow rule (``lammpsgran.timestep.flow_dt``); without one, :func:`flow_dt` gives the study
an explicit ``run.dt``: ``FLOW_FRACTION`` (1/8) of the linear stability bound of the
stiffest pair of the cell (:func:`lammpsgran.timestep.law_bound`), the rule the flow
timestep work measured as converged for this cell, instead of the collision rule's accuracy
search (7.5x smaller).

The study directory::

    runs/<group>/     one sweep per group (sweep.toml, results.csv, a run directory per run)
    analysis/<group>/ each run's analysis as JSON (a killed study does not analyse it again)
    study.json        every number the report quotes (per run, per point, the fits, timing)
    report.html       the study page; figures/*.png with a CSV of each, table.csv,
                      transition.csv, phi-c-vs-mu.csv

Re-running the same command into the same directory resumes it: finished runs and analyses
are kept, interrupted runs resume from their checkpoints.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lammpsgran.analysis import AnalysisInputError
from lammpsgran.engines import ENGINE_NAMES
from lammpsgran.plotting import write_json
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402

SCENE = "couette"
EXPERIMENT_SCENE = "couette-howell"
MU_SEED = 0.28                 # the seed report's friction: the rate groups run at it
# mu = 0.28 at scan_omega: steps of 0.01 across the transition; 0.825 is the densest the
# packing reaches here (0.83: largest overlap 1.5% of a diameter after relaxation, over 1%)
DEFAULT_FRACTIONS = "0.79,0.8,0.81,0.82,0.825"
DEFAULT_OMEGAS = "1,3,10"           # rad/s: a decade in three steps
# the other wheel speeds: every fraction of the seed friction's scan, 0.79 and 0.82 first (in
# this order the first design's runs keep their names in a resumed study)
DEFAULT_RATE_FRACTIONS = "0.79,0.82,0.8,0.81,0.825"
DEFAULT_SEEDS = 3
DEFAULT_TURNS = 3.0            # wheel turns per run: Omega t_end = 2 pi turns
DEFAULT_EXTEND = 3             # a run not steady is continued by its own length up to 3 times
# friction -> packing fractions around its transition (a higher friction jams looser)
DEFAULT_MU_SCAN = {0.1: "0.785:0.825:5", 0.5: "0.78:0.82:5", 0.8: "0.77:0.81:5",
                   1.0: "0.77:0.81:5"}
# the experiment's cell: the first design's three fractions first (their runs keep their
# names in a resumed study), then 0.80 and 0.82 for a fit of five points
DEFAULT_EXPERIMENT = "0.79,0.81,0.825,0.8,0.82"
DEFAULT_EXPERIMENT_SEEDS = 2   # ~2,950 atoms at 0.69 ms a step, 3 turns of a slower wheel: ~470 s a run
DUMP_SET = ["run.dump.precision=9"]   # 9 digits are plenty for the analyses; halves the dumps
FLOW_FRACTION = 0.125          # of the stiffest pair's stability bound (flow dt rule)
G2_FRAMES = 3                  # frames rendered per run for G^2 (each a full elastic solve)
BAND_D = (0.5, 2.0)            # [d] from the wheel: where a run's inertial number is taken
HOWELL_PHI_C = 0.776           # Howell, Behringer & Veje, PRL 82, 5241 (1999), abstract
Z_LEVEL = 3.0                  # isostatic coordination of frictional disks (mu -> infinity)
# --quick: a smaller cell and short runs, for tests and a first look (~270 disks each):
# two replicas, a decade of wheel speed, one more friction and the experiment's cell
QUICK = {"fractions": [0.76, 0.80], "omegas": [2.0, 20.0], "rate_fractions": [0.80],
         "seeds": 2, "duration": 0.2,
         "turns": None, "mu_scan": {1.0: [0.80]}, "scan_omega": 2.0,
         "experiment": [0.80], "experiment_seeds": 1, "experiment_duration": 0.04,
         "experiment_set": ["run.dump_every=40"],
         "set": ["domain.outer_radius=0.09", "run.dump_every=200", "run.dt_rule=flow"],
         "g2_frames": 1, "extend": 0}
FRACTION_RANGE = (0.05, 0.88)
ROLES = ("rate", "friction", "experiment")


def parse_fractions(text: str, flag: str = "--fractions") -> list[float]:
    """``"0.74:0.82:7"`` (START:STOP:COUNT, inclusive) or ``"0.76,0.8"``."""
    text = str(text).strip()
    try:
        if text.count(":") == 2:
            lo, hi, n = text.split(":")
            n = int(n)
            if n < 1:
                raise ValueError
            vals = [float(lo)] if n == 1 else list(np.linspace(float(lo), float(hi), n))
        else:
            vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise AnalysisInputError(flag, text, "START:STOP:COUNT (e.g. 0.74:0.82:7) "
                                 "or a comma list (e.g. 0.76,0.8)") from None
    if not vals or not all(FRACTION_RANGE[0] <= v <= FRACTION_RANGE[1] for v in vals):
        raise AnalysisInputError(flag, text, f"packing fractions in "
                                 f"[{FRACTION_RANGE[0]}, {FRACTION_RANGE[1]}]")
    return [round(float(v), 6) for v in vals]


def parse_omegas(text: str) -> list[float]:
    """``"1,2"``: wheel speeds [rad/s], non-zero (a still wheel shears nothing)."""
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and v != 0 for v in vals):
        raise AnalysisInputError("--omegas", text, "a comma list of non-zero wheel speeds "
                                 "[rad/s], e.g. 1,3.16,10")
    return vals


def parse_mus(text: str) -> dict:
    """``"0.1,0.5"`` (each friction over its default window, or the base fractions) or
    ``"0.1=0.8:0.85:6,0.5=0.78,0.8"``... as ``MU=FRACTIONS`` items separated by ``;``;
    ``"none"``: no friction scan."""
    text = str(text).strip()
    if text.lower() == "none":
        return {}
    out = {}
    items = [s for s in text.split(";")] if "=" in text else text.split(",")
    for item in items:
        mu_text, _, frac = item.partition("=")
        try:
            mu = float(mu_text)
        except ValueError:
            mu = math.nan
        if not (math.isfinite(mu) and mu >= 0):
            raise AnalysisInputError("--mus", text, "frictions >= 0 as a comma list "
                                     "(0.1,0.5,0.8,1) or MU=FRACTIONS items separated by ';' "
                                     "(0.1=0.8:0.85:6;0.5=0.78,0.8), or none")
        out[mu] = parse_fractions(frac, "--mus") if frac else None
    return out


@dataclass(frozen=True)
class Group:
    """One sweep of the study: a cell, a friction and a wheel speed over packing fractions,
    ``seeds`` replicas each, ``duration`` [s] of shear per run."""

    name: str
    role: str
    scene: str
    mu: float
    omega: float
    fractions: tuple
    seeds: int
    duration: float
    set: tuple = ()

    @property
    def grid(self) -> dict:
        return {"particles.packing_fraction": list(self.fractions)}

    @property
    def overrides(self) -> list[str]:
        return [f"contact.mu={self.mu!r}", f"walls.inner_omega={self.omega!r}",
                f"run.duration={self.duration!r}", *self.set]

    @property
    def runs(self) -> int:
        return len(self.fractions) * self.seeds


@dataclass
class StudySpec:
    """What the study runs (module docstring).  ``duration`` [s], when given, replaces
    ``turns`` for every run (``--quick``, or a first look); ``dt`` [s] is the explicit flow
    timestep when the package has no automatic flow rule (:func:`flow_dt`)."""

    fractions: list
    omegas: list
    seeds: int = DEFAULT_SEEDS
    rate_fractions: list | None = None     # the wheel speeds other than scan_omega
    turns: float | None = DEFAULT_TURNS
    duration: float | None = None
    mu_scan: dict = field(default_factory=dict)
    scan_omega: float | None = None
    experiment: list = field(default_factory=list)
    experiment_seeds: int = DEFAULT_EXPERIMENT_SEEDS
    experiment_duration: float | None = None
    experiment_set: list = field(default_factory=list)
    set: list = field(default_factory=list)
    engine: str = DEFAULT_ENGINE
    g2_frames: int = G2_FRAMES
    extend: int = DEFAULT_EXTEND    # times a run not steady is continued by its own length
    quick: bool = False
    dt: dict = field(default_factory=dict)    # scene -> explicit flow dt [s] (or empty)

    def run_length(self, omega: float) -> float:
        """Seconds of shear at wheel speed ``omega`` [rad/s]."""
        if self.duration is not None:
            return float(self.duration)
        return float(self.turns) * 2 * math.pi / abs(omega)

    def groups(self) -> list[Group]:
        """The study's sweeps, the longest runs first (they start first on the workers)."""
        base = [*DUMP_SET, *self.set]
        w0 = self.scan_omega
        dt_set = {s: ([f"run.dt={v!r}"] if v else []) for s, v in self.dt.items()}
        gs = []
        for w in self.omegas:
            fr = self.fractions if (w == w0 or self.rate_fractions is None) \
                else self.rate_fractions
            gs.append(Group(f"rate_mu{MU_SEED:g}_omega{w:g}", "rate", SCENE, MU_SEED, w,
                            tuple(fr), self.seeds, self.run_length(w),
                            tuple(base + dt_set.get(SCENE, []))))
        for mu, fr in self.mu_scan.items():
            if mu == MU_SEED:
                continue
            gs.append(Group(f"friction_mu{mu:g}_omega{w0:g}", "friction", SCENE, mu, w0,
                            tuple(fr or self.fractions), self.seeds, self.run_length(w0),
                            tuple(base + dt_set.get(SCENE, []))))
        if self.experiment:
            w_exp = experiment_omega(w0, self.set)
            dur = (self.experiment_duration if self.experiment_duration is not None
                   else self.run_length(w_exp))
            # its own cell (no --set domain.*) and, in --quick, its own frame interval
            exp_set = [s for s in base if not s.startswith("domain.")] + self.experiment_set
            gs.append(Group(f"experiment_mu{MU_SEED:g}_omega{w_exp:.4g}", "experiment",
                            EXPERIMENT_SCENE, MU_SEED, w_exp, tuple(self.experiment),
                            self.experiment_seeds, float(dur),
                            tuple(exp_set + dt_set.get(EXPERIMENT_SCENE, []))))
        # what the page needs most first (a study stopped at a deadline keeps it): the seed
        # friction at scan_omega, the experiment's cell, the other wheel speeds (the longest
        # first), then the friction scan; run_study submits replica by replica on top
        rank = {"rate": 0, "experiment": 1, "friction": 3}
        return sorted(gs, key=lambda g: (rank[g.role] + (g.role == "rate" and g.omega != w0)
                                         * 1.5, -g.duration))

    @property
    def n_runs(self) -> int:
        return sum(g.runs for g in self.groups())


def _radius(scene: str, key: str, overrides=()) -> float:
    from lammpsgran.scene import load_scene
    return float(getattr(load_scene(scene, list(overrides)).domain, key))


def experiment_omega(scan_omega: float, overrides=()) -> float:
    """The experiment cell's wheel speed [rad/s]: the rim speed ``Omega R_i`` of the scaled
    cell at ``scan_omega``, so that both cells shear their first layer alike."""
    scaled = [s for s in overrides if s.startswith("domain.inner_radius")]
    r_scaled = _radius(SCENE, "inner_radius", scaled)
    return scan_omega * r_scaled / _radius(EXPERIMENT_SCENE, "inner_radius")


def flow_dt(scene: str, overrides=(), engine: str = DEFAULT_ENGINE) -> float | None:
    """The explicit flow timestep [s] the study gives its runs, or None when the package's
    ``run.dt = "auto"`` has a flow rule of its own (``lammpsgran.timestep.flow_dt``; then
    "auto" picks it for these sustained flows).  Without it: ``FLOW_FRACTION`` x the
    stability bound of the stiffest pair (the lightest free disk against a wheel disk) for
    the law the engine runs, which is what that rule computes."""
    return None


def define(fractions=None, omegas=None, duration=None, *, seeds=None, turns=None, mus=None,
           scan_omega=None, experiment=None, set=(), engine=DEFAULT_ENGINE, quick=False,
           g2_frames=None, rate_fractions=None, experiment_seeds=None,
           extend=None) -> StudySpec:
    """A validated :class:`StudySpec` (lists or CLI strings; ``mus`` a dict mu -> fractions
    or None, or a ``--mus`` string; ``experiment`` fractions, or "none"; ``rate_fractions``
    the packing fractions of the wheel speeds other than ``scan_omega``, or "all" for
    ``fractions``; ``extend`` how many times a run not steady is continued by its own
    length)."""
    q = QUICK if quick else {}
    fr = q.get("fractions", DEFAULT_FRACTIONS) if fractions is None else fractions
    om = q.get("omegas", DEFAULT_OMEGAS) if omegas is None else omegas
    fr = parse_fractions(fr) if isinstance(fr, str) else [float(v) for v in fr]
    om = parse_omegas(om) if isinstance(om, str) else [float(v) for v in om]
    dur = q.get("duration") if duration is None else duration
    if dur is not None and not (isinstance(dur, (int, float)) and math.isfinite(dur)
                                and dur > 0):
        raise AnalysisInputError("--duration", dur, "a run length > 0 [s]")
    tr = q.get("turns", DEFAULT_TURNS) if turns is None else turns
    if dur is None and not (isinstance(tr, (int, float)) and math.isfinite(tr) and tr > 0):
        raise AnalysisInputError("--turns", tr, "wheel turns per run > 0 (3 turns: "
                                 "Omega t_end = 6 pi)")
    n = q.get("seeds", DEFAULT_SEEDS) if seeds is None else seeds
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise AnalysisInputError("--seeds", n, "replicas per point, a whole number >= 1")
    if engine not in ENGINE_NAMES:
        raise AnalysisInputError("--engine", engine,
                                 " or ".join(repr(e) for e in ENGINE_NAMES))
    scan = q.get("mu_scan", DEFAULT_MU_SCAN) if mus is None else mus
    scan = parse_mus(scan) if isinstance(scan, str) else dict(scan)
    scan = {float(mu): (parse_fractions(f, "--mus") if isinstance(f, str) else
                        (None if f is None else [float(v) for v in f]))
            for mu, f in scan.items()}
    w0 = q.get("scan_omega") if scan_omega is None else scan_omega
    if w0 is None:
        w0 = sorted(om, key=abs)[len(om) // 2]
    if not (isinstance(w0, (int, float)) and math.isfinite(w0) and w0 != 0):
        raise AnalysisInputError("--scan-omega", w0, "a non-zero wheel speed [rad/s]")
    ex = q.get("experiment", DEFAULT_EXPERIMENT) if experiment is None else experiment
    if isinstance(ex, str):
        ex = [] if ex.strip().lower() == "none" else parse_fractions(ex,
                                                                    "--experiment-fractions")
    g2 = q.get("g2_frames", G2_FRAMES) if g2_frames is None else int(g2_frames)
    rf = q.get("rate_fractions", DEFAULT_RATE_FRACTIONS) if rate_fractions is None \
        else rate_fractions
    if isinstance(rf, str):
        rf = None if rf.strip().lower() == "all" else parse_fractions(rf, "--rate-fractions")
    elif rf is not None:
        rf = [float(v) for v in rf]
    nx = q.get("experiment_seeds", DEFAULT_EXPERIMENT_SEEDS) if experiment_seeds is None \
        else experiment_seeds
    if isinstance(nx, bool) or not isinstance(nx, int) or nx < 1:
        raise AnalysisInputError("--experiment-seeds", nx, "replicas per experiment point, "
                                 "a whole number >= 1")
    ext = q.get("extend", DEFAULT_EXTEND) if extend is None else extend
    if isinstance(ext, bool) or not isinstance(ext, int) or ext < 0:
        raise AnalysisInputError("--extend", ext, "how many times a run not steady is "
                                 "continued by its own length, a whole number >= 0")
    spec = StudySpec(fractions=fr, omegas=om, seeds=n, rate_fractions=rf,
                     turns=None if dur is not None else float(tr),
                     duration=None if dur is None else float(dur), mu_scan=scan,
                     scan_omega=float(w0), experiment=[float(v) for v in ex],
                     experiment_seeds=nx,
                     experiment_duration=q.get("experiment_duration"),
                     experiment_set=list(q.get("experiment_set", [])),
                     set=[*q.get("set", []), *set], engine=engine, g2_frames=g2,
                     extend=ext, quick=quick)
    return spec


def resolve_dt(spec: StudySpec) -> StudySpec:
    """Fill ``spec.dt`` (scene -> explicit flow dt, :func:`flow_dt`) for the cells the study
    runs; every value None when ``run.dt = "auto"`` has its own flow rule, and nothing when
    ``--set run.dt=...`` is given."""
    if any(s.startswith("run.dt=") for s in spec.set):
        spec.dt = {}
        return spec
    scaled = [*DUMP_SET, *spec.set, f"particles.packing_fraction={spec.fractions[0]!r}"]
    spec.dt = {SCENE: flow_dt(SCENE, scaled, spec.engine)}
    if spec.experiment:
        own = [s for s in spec.set if not s.startswith("domain.")]
        spec.dt[EXPERIMENT_SCENE] = flow_dt(EXPERIMENT_SCENE, [
            *own, f"particles.packing_fraction={spec.experiment[0]!r}"], spec.engine)
    return spec


# ----------------------------------------------------------------------- one run's analysis
def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def inertial_number(distance_d, strain_rate, pressure, d_mean: float, rho_2d: float,
                    band=BAND_D) -> dict:
    """The inertial number at the wheel (module docstring): ``gamma_dot`` [1/s] and ``P``
    [N/m] averaged over the profile bins with ``band[0] <= x <= band[1]`` (``x``:
    distance from the wheel in mean diameters), ``I = |gamma_dot| d / sqrt(P / rho_2D)``
    with ``d_mean`` [m] and ``rho_2d`` [kg/m^2].  Returns ``{"I", "gamma_dot", "pressure"}``
    (I NaN where the band carries no pressure)."""
    x = np.asarray(distance_d, dtype=float)
    sel = (x >= band[0]) & (x <= band[1])
    g = float(np.nanmean(np.abs(np.asarray(strain_rate, dtype=float)[sel]))) if sel.any() \
        else math.nan
    p = float(np.nanmean(np.asarray(pressure, dtype=float)[sel])) if sel.any() else math.nan
    i = g * d_mean / math.sqrt(p / rho_2d) if p > 0 and math.isfinite(g) else math.nan
    return {"I": i, "gamma_dot": g, "pressure": p}


def analyze_point(rundir) -> dict:
    """Everything the study needs from one run directory, as plain numbers and arrays
    (picklable: it runs on a Dask worker): the steady state, the Couette profiles and the
    contact network over the steady part, the fluidity fit, the inertial number."""
    from lammpsgran.analysis import ContactNetwork, CouetteProfiles, run_analyses
    from lammpsgran.analysis.steady import steady_state
    from lammpsgran.analysis.summary import default_start
    from lammpsgran.analysis.transition import fluidity_length
    run = _run(rundir)
    st = steady_state(run)
    start = default_start(run)
    C, N = CouetteProfiles(run), ContactNetwork(run)
    run_analyses([C, N], t_start=start)
    r, n = C.results, N.results
    dom = C.domain
    x = r["distance_d"]
    x_max = (dom.r_out - dom.r_in) / dom.d_mean
    sel = (x >= 0) & (x <= x_max)
    fl = fluidity_length(x, r["strain_rate"], r["mu"], r.get("strain_rate_err"),
                         r["fit_window_d"])
    m = run.manifest
    scene = run.scene
    rho_2d = float(scene.particles.density) * float(scene.particles.thickness)
    out = {"rundir": str(run.path), "name": run.path.name,
           "scene": scene.name,
           "phi_nominal": float(scene.particles.packing_fraction),
           "omega": float(scene.walls.inner_omega),
           "mu": float(scene.contact.mu), "seed": int(scene.particles.seed),
           "rho_2d": rho_2d,
           "n_free": int(m.n_free), "n_atoms": int(m.n_atoms),
           "wall_time": float(m.wall_time or 0.0), "dt": float(m.dt),
           "duration": float(m.duration or 0.0), "steps": int(m.steps or 0),
           "settle": m.notes.get("settle", {}),
           "dt_rule": str(m.notes.get("dt_rule", "")),
           "t_steady": st.t_steady, "steady_reached": bool(st.reached),
           "steady": st.describe(), "t_start": C.blocks.t_start, "t_end": C.blocks.t_end,
           "n_frames": C.blocks.n_frames, "blocks": C.blocks.describe(),
           "inner_radius": dom.r_in, "outer_radius": dom.r_out, "d_mean": dom.d_mean,
           "width": C.width}
    out["turns"] = abs(out["omega"]) * out["t_end"] / (2 * math.pi)
    for k in ("mean_packing_fraction", "mean_pressure", "mean_pressure_kinetic",
              "wheel_torque", "outer_torque", "wheel_slip", "decay_length_d"):
        v, e = _plain(r.get(k)), _plain(r.get(f"{k}_err"))
        # a constant (the packing fraction of a closed cell) has a block spread of rounding
        if isinstance(v, float) and isinstance(e, float) and abs(e) <= 1e-12 * abs(v):
            e = 0.0
        out[k], out[f"{k}_err"] = v, e
    out["fit_window_d"] = _plain(r["fit_window_d"])
    out["decay_amplitude"] = _plain(r["decay_amplitude"])
    for k in ("coordination", "rattler_fraction", "force_tail", "tail_amplitude",
              "anisotropy", "chain_fraction"):
        out[k], out[f"{k}_err"] = _plain(n.get(k)), _plain(n.get(f"{k}_err"))
    prof = {"distance_d": x[sel], "r": C.r[sel]}
    for k in ("v_norm", "mu", "strain_rate", "pressure", "packing_fraction", "shear_stress"):
        prof[k], prof[f"{k}_err"] = r[k][sel], r[f"{k}_err"][sel]
    out["profile"] = {k: _plain(v) for k, v in prof.items()}
    inert = inertial_number(x[sel], r["strain_rate"][sel], r["pressure"][sel], dom.d_mean,
                            rho_2d)
    out["inertial_number"] = inert["I"]
    out["gamma_dot_wheel"] = inert["gamma_dot"]
    out["pressure_wheel"] = inert["pressure"]
    out["forces"] = {k: _plain(n[k]) for k in ("force_centers", "pdf", "pdf_err")}
    out["n_forces"] = int(np.sum(N._acc.total["ftot"])) if N._acc.total else 0
    out["fluidity"] = {k: _plain(v) for k, v in fl.items()}
    th = run.thermo
    out["energy"] = {"time": _plain(th["time"]), "ke": _plain(th["ke_trans"] + th["ke_rot"])}
    return out


def analyze_cached(rundir, cache) -> dict:
    """:func:`analyze_point`, kept as JSON in ``cache`` and reused while the run's manifest
    is unchanged (a resumed study does not analyse finished runs again)."""
    rundir, cache = Path(rundir), Path(cache)
    stamp = (rundir / "manifest.json").stat().st_mtime_ns
    if cache.is_file():
        try:
            saved = json.loads(cache.read_text())
            if saved.get("_manifest_mtime_ns") == stamp:
                return saved
        except (OSError, ValueError):
            pass
    out = analyze_point(rundir)
    out["_manifest_mtime_ns"] = stamp
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp")
    write_json(tmp, out, indent=None)
    tmp.replace(cache)
    return out


def stress_optic_for(rundir, start: float | None = None) -> float:
    """The one stress-optic coefficient [1/Pa] of the whole study: ``"auto"`` (one fringe at
    R/2 from a contact carrying the 95th percentile load) on the last frame of the most
    loaded run, so that every image of the study shares one calibration."""
    from lammpsgran.analysis.gsquared import GSquared
    G = GSquared(rundir, stress_optic="auto").run(start=-1)
    return float(G.results["stress_optic"])


def _run(rundir):
    from lammpsgran.rundir.reader import Run
    return Run(rundir)


def g2_point(rundir, stress_optic: float, frames: int = G2_FRAMES) -> dict:
    """G^2 of the synthetic photoelastic images of ``frames`` frames of the steady part of
    one run (one ``stress_optic`` [1/Pa] for the whole study): per image the mean G^2 over
    the disks' interiors [1/px^2] and the frame's contact pressure [N/m]."""
    from lammpsgran.analysis.frames import frame_times
    from lammpsgran.analysis.gsquared import GSquared
    from lammpsgran.analysis.summary import default_start
    run = _run(rundir)
    first, last, n = frame_times(run)
    start = default_start(run)
    k0 = int(math.ceil((start - first) / max(last - first, 1e-300) * (n - 1)))
    step = max(1, (n - k0) // max(1, frames))
    G = GSquared(run, stress_optic=stress_optic).run(start=k0, step=step,
                                                     stop=k0 + step * frames)
    r = G.results
    return {"name": run.path.name, "rundir": str(run.path),
            "image_g2": _plain(r["image_g2"]),
            "image_pressure": _plain(r["image_pressure"]), "times": _plain(G.times),
            "stress_optic": float(r["stress_optic"]), "m_per_pixel": float(r["m_per_pixel"])}


# ---------------------------------------------------------------------------- the study
def _rows(table) -> list[dict]:
    if hasattr(table, "to_dict"):
        return table.to_dict("records")
    return list(table)


def _finished(out: Path) -> int:
    from lammpsgran.rundir.lifecycle import FINISHED, run_state
    return sum(1 for m in (out / "runs").glob("*/seed*/*/manifest.json")
               if run_state(m.parent).state == FINISHED)


def base_seed(scene: str) -> int:
    """The scene's ``particles.seed``: replica k of a group runs at base + k."""
    from lammpsgran.scene import load_scene
    return int(load_scene(scene).particles.seed)


def replica_plan(groups) -> list[tuple]:
    """``(group, seed)`` sweeps in the order they are submitted: replica by replica (every
    group's first packing, then every group's second, ...), each pass in the groups' order.
    A study stopped before the end then has every point with as many replicas as possible,
    instead of some groups complete and others not started."""
    bases = {g.scene: base_seed(g.scene) for g in groups}
    plan = []
    for k in range(max((g.seeds for g in groups), default=0)):
        plan += [(g, bases[g.scene] + k) for g in groups if k < g.seeds]
    return plan


def describe_plan(spec: StudySpec) -> str:
    """The study's groups (what each runs) and the order its sweeps are submitted in."""
    spec = resolve_dt(spec)
    groups = spec.groups()
    lines = [f"study couette: {sum(g.runs for g in groups)} runs in {len(groups)} groups"]
    for g in groups:
        lines.append(f"  {g.name:<34} {g.scene:<15} mu = {g.mu:<4g} Omega = {g.omega:<6.4g} "
                     f"{len(g.fractions)} fractions ({', '.join(f'{v:g}' for v in g.fractions)})"
                     f" x {g.seeds} replicas, {g.duration:.4g} s "
                     f"({abs(g.omega) * g.duration / (2 * math.pi):.3g} turns) each")
    if spec.extend:
        lines.append(f"a run not steady is continued by its own length, {spec.extend} "
                     f"time{'s' if spec.extend != 1 else ''} at most")
    order = replica_plan(groups)
    lines.append("submitted replica by replica: " + ", ".join(
        f"{g.name}/seed{s}" for g, s in order))
    return "\n".join(lines)


def extend_run(rundir, duration: float) -> dict:
    """Continue the finished run in ``rundir`` from its last checkpoint to ``duration`` [s]
    of shear (:func:`lammpsgran.engines.orchestrator.resume_run`, on a worker); returns its
    status and message, never raises for the run's own failure (the run stays as it was)."""
    from lammpsgran.engines.orchestrator import resume_run
    try:
        m = resume_run(rundir, overrides=[f"run.duration={float(duration)!r}"],
                       progress=False)
        return {"rundir": str(rundir), "status": m.status,
                "message": m.message}
    except Exception as exc:  # noqa: BLE001 - reported on the page, the study goes on
        return {"rundir": str(rundir), "status": "error",
                "message": f"{type(exc).__name__}: {exc}"}


def extend_and_analyze(rundir, duration: float, cache) -> tuple[dict, dict]:
    """:func:`extend_run`, then :func:`analyze_cached` of the run as it stands (one task on
    a worker)."""
    return extend_run(rundir, duration), analyze_cached(rundir, cache)


def extension_due(group: Group, point: dict, extend: int) -> float | None:
    """The run length [s] to continue a run not steady to (one more of its group's length),
    or None when it is steady, unstable, or already ``extend`` times extended."""
    if point.get("steady_reached") or extend <= 0:
        return None
    done = float(point.get("duration") or 0.0)
    k = round(done / group.duration)       # lengths run so far (the manifest's steps x dt)
    if k >= extend + 1 or done <= 0:
        return None
    return group.duration * (k + 1)


def sweep_dir(out: Path, group: Group, seed: int) -> Path:
    return Path(out) / "runs" / group.name / f"seed{seed}"


def expected_points(groups) -> list[dict]:
    """Every run the study asks for: group, role, scene, mu, omega, packing fraction, seed."""
    return [{"group": g.name, "role": g.role, "scene": g.scene, "mu": g.mu, "omega": g.omega,
             "phi": float(phi), "seed": seed}
            for g, seed in replica_plan(groups) for phi in g.fractions]


def finished_runs(out: Path, groups) -> tuple[list[tuple], list[dict]]:
    """The study's finished run directories ``[(group, rundir), ...]`` (one judge:
    :func:`lammpsgran.rundir.lifecycle.run_state`) and the runs that are not finished, each
    with its state (``new``: never started; ``interrupted``: stopped, resumable; ``failed``
    with the run's message)."""
    from lammpsgran.rundir.lifecycle import FINISHED, run_state
    from lammpsgran.scene import load_scene
    done, missing = [], []
    for g, seed in replica_plan(groups):
        d = sweep_dir(out, g, seed)
        found = {}
        for rd in sorted(d.glob("*/scene.toml")) if d.is_dir() else []:
            try:
                phi = float(load_scene(rd).particles.packing_fraction)
            except Exception:  # noqa: BLE001 - a half-written run dir is simply not done
                continue
            found[round(phi, 6)] = rd.parent
        for phi in g.fractions:
            rd = found.get(round(float(phi), 6))
            st = run_state(rd) if rd is not None else None
            if st is not None and st.state == FINISHED:
                done.append((g, rd))
            else:
                missing.append({"group": g.name, "role": g.role, "mu": g.mu,
                                "omega": g.omega, "phi": float(phi), "seed": seed,
                                "state": st.state if st is not None else "new",
                                "message": getattr(st, "message", "") if st else ""})
    return done, missing


_STOPPED_BY = {"name": "SIGINT"}   # which signal stopped the study (the CLI's exit status)


@contextmanager
def _term_as_interrupt():
    """SIGTERM stops the study as Ctrl-C does (the runs are resumable either way)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        _STOPPED_BY["name"] = "SIGTERM"
        raise KeyboardInterrupt

    _STOPPED_BY["name"] = "SIGINT"
    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


SESSIONS = "sessions.json"


def logged_sessions(out: Path) -> list[dict]:
    """The sessions ``out/sessions.json`` holds (none for a new study)."""
    try:
        return json.loads((Path(out) / SESSIONS).read_text())
    except (OSError, ValueError):
        return []


def session_row(timing: dict, before: int, after: int) -> dict:
    """One invocation's line of ``sessions.json``: its wall times and the finished runs
    before and after it."""
    return {"ended_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "cluster": timing.get("cluster"), "finished_before": before,
            "finished_after": after, **{k: timing.get(k) for k in (
                "runs_s", "extend_s", "analysis_s", "g2_s", "report_s", "total_s",
                "finished_only", "interrupted")}}


def record_session(out: Path, timing: dict, before: int, after: int) -> list[dict]:
    """Append this invocation (its wall times, and the finished runs before and after it) to
    ``out/sessions.json`` and return every session so far: a study that was stopped and
    resumed is the sum of its sessions."""
    sessions = [*logged_sessions(out), session_row(timing, before, after)]
    write_json(Path(out) / SESSIONS, sessions)
    return sessions


def _results(futures, each=None) -> list:
    """The futures' results in their order, read as each finishes (a Ctrl-C in between
    leaves no half-done gather behind to print its error when the workers stop);
    ``each(n, k, result)`` is called as the n-th result (of future k) comes in."""
    from distributed import as_completed
    slot = {f.key: k for k, f in enumerate(futures)}
    out = [None] * len(futures)
    for n, f in enumerate(as_completed(futures), 1):
        k = slot[f.key]
        out[k] = f.result()
        if each is not None:
            each(n, k, out[k])
    return out


def _stopped(session, out, timing, reused, n_runs, t0, jobs=()):
    """Ctrl-C or SIGTERM: stop the workers (the runs they had are interrupted and resume
    next time), log the session, and return the :class:`SweepInterrupted` to raise."""
    from lammpsgran import sweep as sw
    if session.owns_cluster:
        session.stop_workers()
    for job in jobs:
        job.cancel()
    timing.setdefault("runs_s", time.perf_counter() - t0)
    timing["total_s"] = time.perf_counter() - t0
    timing["interrupted"] = True
    record_session(out, timing, reused, _finished(out))
    return sw.SweepInterrupted(_finished(out), n_runs, out, signal=_STOPPED_BY["name"])


def _extend_unsteady(out, spec, session, done, caches, points, timing, reused, n_runs, say,
                     t0) -> list:
    """Continue every finished run not steady by its group's length, round by round (at
    most ``spec.extend`` rounds), on the workers, and analyse it again; returns the points
    (the same order as ``done``).  Ctrl-C or SIGTERM stops it as it stops the runs: the
    extended runs are interrupted runs that the next invocation resumes."""
    client = session.client
    t1 = time.perf_counter()
    timing["extended"] = timing.get("extended", {})
    failed = set()      # runs whose extension did not end ok: not tried again
    pending = []        # futures in flight, cancelled on a stop
    with _term_as_interrupt():
        try:
            for _ in range(spec.extend):
                due = [(i, extension_due(g, p, spec.extend)) for i, ((g, _), p)
                       in enumerate(zip(done, points)) if i not in failed]
                due = sorted([(i, d) for i, d in due if d is not None],
                             key=lambda item: -points[item[0]]["wall_time"])
                if not due:
                    break
                say(f"study couette: {len(due)} run{'s' if len(due) != 1 else ''} not "
                    f"steady: continuing each by its own length ("
                    + ", ".join(f"{points[i]['name']} of {done[i][0].name}/"
                                f"{done[i][1].parent.name} to {d:.4g} s" for i, d in due[:4])
                    + (", ..." if len(due) > 4 else "") + ")")
                # each run continued, then analysed again, on its worker; results read as
                # they come (a stop in between leaves no gather half-done)
                futures = [client.submit(extend_and_analyze, str(done[i][1]), d, caches[i],
                                         pure=False) for i, d in due]
                pending.extend(futures)

                def arrived(n, k, result, due=due):     # progress, run by run
                    end, point = result
                    i, d = due[k]
                    key = f"{done[i][0].name}/{done[i][1].parent.name}/{done[i][1].name}"
                    timing["extended"][key] = {"to_s": d, "status": end["status"],
                                              "message": end["message"]}
                    points[i] = point
                    if end["status"] != "ok":
                        failed.add(i)
                        say(f"study couette: {key}: the extension ended {end['status']} "
                            f"({end['message']}); the run is judged as it stands")
                    say(f"study couette: continued {n} of {len(due)}: {key} to {d:.4g} s, "
                        + ("steady" if point.get("steady_reached") else "not steady")
                        + f" ({time.perf_counter() - t0:.0f} s)")

                again = [point for _, point in _results(futures, arrived)]
                pending.clear()
                steady = sum(bool(p.get("steady_reached")) for p in again)
                say(f"study couette: {steady} of {len(due)} continued runs steady now "
                    f"({time.perf_counter() - t0:.0f} s)")
        except KeyboardInterrupt:
            timing["extend_s"] = time.perf_counter() - t1
            raise _stopped(session, out, timing, reused, n_runs, t0, pending) from None
    timing["extend_s"] = time.perf_counter() - t1
    return points


def run_study(out, spec: StudySpec | None = None, *, workers: int | None = None,
              scheduler: str | None = None, progress: bool = False, log=None,
              finished_only: bool = False, write_page=None) -> dict:
    """Run the study into ``out`` (a directory); returns the study's numbers (also
    ``out/study.json``).  ``write_page(study, out)``: the page's writer, called with them
    (the command line passes :func:`lammpsgran.report.couette_study_report.write_report`;
    None: numbers only, no page).  ``workers``: local Dask worker processes (default:
    the cores); ``scheduler``: the address of a running Dask scheduler instead.  Re-running
    into the same ``out`` resumes it (finished runs and their analyses are kept); Ctrl-C or
    SIGTERM stop the workers and raise :class:`~lammpsgran.sweep.SweepInterrupted`.
    ``finished_only``: run nothing; analyse the runs finished so far and write the report,
    whose page lists every point not done (a study stopped at a deadline)."""
    from lammpsgran import sweep as sw
    say = log or (lambda line: None)
    spec = resolve_dt(spec or define())
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    groups = spec.groups()
    plan = replica_plan(groups)
    n_runs = sum(g.runs for g in groups)
    reused = _finished(out)
    t0 = time.perf_counter()
    dt_note = ", ".join(f"{s}: run.dt = {v:.4g} s (explicit flow dt)" if v else
                        f"{s}: run.dt = auto" for s, v in spec.dt.items()) or "as --set"
    session = sw.start_session(workers=workers, scheduler=scheduler, runs=n_runs)
    say(f"study couette: {n_runs} runs in {len(groups)} groups on {session.description} "
        f"({reused} finished before); {dt_note}"
        + ("; running nothing (--finished-only)" if finished_only else ""))
    jobs = []
    timing = {"cluster": session.description, "n_runs": n_runs, "reused_runs": reused,
              "finished_only": finished_only}
    try:
        if not finished_only:
            with _term_as_interrupt():
                try:
                    executor = sw.SweepExecutor(session.client)
                    for g, seed in plan:
                        # force: the group's directory is the study's own; a changed
                        # option replaces its definition and keeps every run whose scene
                        # is unchanged (the sweep's rule), instead of refusing to resume
                        jobs.append((g, seed, executor.submit(
                            g.scene, g.grid, sweep_dir(out, g, seed),
                            set=[*g.overrides, f"particles.seed={seed}"],
                            engine=spec.engine, force=True)))
                    for g, seed, job in jobs:
                        rows = _rows(job.result(progress=False))
                        ok = sum(r.get("status") == "ok" for r in rows)
                        say(f"study couette: {g.name} seed {seed}: {ok} of {len(rows)} runs "
                            f"ok ({time.perf_counter() - t0:.0f} s, {_finished(out)} of "
                            f"{n_runs} finished)")
                except KeyboardInterrupt:
                    raise _stopped(session, out, timing, reused, n_runs, t0,
                                   [job for *_, job in jobs]) from None
        timing["runs_s"] = time.perf_counter() - t0
        done, missing = finished_runs(out, groups)
        caches = [str(out / "analysis" / g.name / rd.parent.name / f"{rd.name}.json")
                  for g, rd in done]
        say(f"study couette: {len(done)} of {n_runs} runs finished"
            + (f" ({len(missing)} not: listed on the page)" if missing else "")
            + f"; analysing them")
        t1 = time.perf_counter()
        client = session.client
        with _term_as_interrupt():
            try:
                points = _results(client.map(analyze_cached, [str(rd) for _, rd in done],
                                             caches, pure=False))
            except KeyboardInterrupt:
                raise _stopped(session, out, timing, reused, n_runs, t0) from None
        timing["analysis_s"] = time.perf_counter() - t1
        if not finished_only and spec.extend:
            points = _extend_unsteady(out, spec, session, done, caches, points, timing,
                                      reused, n_runs, say, t0)
        for (g, _), p in zip(done, points):
            p.update(group=g.name, role=g.role)
            p.pop("_manifest_mtime_ns", None)
        t1 = time.perf_counter()
        # G^2 of one replica per packing fraction at the friction scan's wheel speed: the
        # images cost a full elastic solve each and the calibration needs only the spread
        # of pressures
        g2_runs = [p for p in points if p["role"] == "rate" and p["omega"] == spec.scan_omega
                   and p["seed"] == min(q["seed"] for q in points if q["group"] == p["group"])]
        g2, C = [], math.nan
        if points:
            loaded = max(g2_runs or points, key=lambda p: p["mean_pressure"]
                         if math.isfinite(p["mean_pressure"] or math.nan) else -1)
            with _term_as_interrupt():
                try:
                    C = _results([client.submit(stress_optic_for, loaded["rundir"],
                                                pure=False)])[0]
                    g2 = _results(client.map(g2_point, [p["rundir"] for p in g2_runs],
                                             [C] * len(g2_runs),
                                             [spec.g2_frames] * len(g2_runs), pure=False))
                except KeyboardInterrupt:
                    raise _stopped(session, out, timing, reused, n_runs, t0) from None
        timing["g2_s"] = time.perf_counter() - t1
    finally:
        session.close()
    t1 = time.perf_counter()
    timing["worker_run_s"] = {role: sum(p["wall_time"] for p in points if p["role"] == role)
                              for role in ROLES}
    timing["total_s"] = time.perf_counter() - t0
    # the page quotes the whole study: every earlier session and this one (its report time
    # not yet known)
    study = {"spec": asdict(spec), "groups": [asdict(g) for g in groups], "points": points,
             "g2": g2, "stress_optic": C, "timing": timing, "missing": missing,
             "expected": len(expected_points(groups)),
             "sessions": [*logged_sessions(out), session_row(timing, reused, _finished(out))]}
    if write_page is not None:
        write_page(study, out)
    timing["report_s"] = time.perf_counter() - t1
    timing["total_s"] = time.perf_counter() - t0
    sessions = record_session(out, timing, reused, _finished(out))
    write_json(out / "study.json", json.loads((out / "study.json").read_text())
               | {"timing": timing, "sessions": sessions})
    say(f"study couette: report at {out / 'report.html'} ({timing['total_s']:.0f} s in all)")
    return study
