"""HTML reports (Jinja2) with matplotlib figures, for one or more run directories."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lammpsgran.laws import law_of
from lammpsgran.analysis.base import Analysis
from lammpsgran.rundir.reader import Run
from lammpsgran.plotting import save_figure

SNAPSHOTS = 4


def _plt():
    from lammpsgran.plotting import pyplot
    return pyplot()


BARS_MAX_DISKS = 5000    # rotation bars only where a disk is big enough on the page to show one
PROFILE_FRAMES = 25      # frames of the second half averaged into the velocity profile (at most)


def frame_count(run: Run) -> int:
    """Frames in the run's dump: from the manifest of a finished run (steps done / dump
    interval + 1), else counted by reading the dump through once without parsing it."""
    m = run.manifest
    done, every = m.steps_done, m.dump_every
    if m.status in ("ok", "unstable") and done is not None and every:
        return int(done) // int(every) + 1
    from lammpsgran.rundir.format import count_frames
    return count_frames(run.path)


def _picks(n_frames: int, n: int) -> list[int]:
    return sorted(set(np.linspace(0, max(n_frames - 1, 0), n).round().astype(int).tolist()))


def collision_picks(run: Run, n_frames: int) -> list[int] | None:
    """For a collision scene (:mod:`lammpsgran.scene.kind`), the frames that show its first
    binary collision: the start, the last frame before the contact, the first frame in it, and
    the end -- evenly spaced frames of a short collision scene miss the contact (issue 25: the
    two-disk snapshots showed the disks apart in every panel).  None for a flow, or when no
    dumped frame caught the disks in contact (the figure then falls back to even spacing)."""
    from lammpsgran.analysis.collision import NoCollision, first_collision
    from lammpsgran.scene.kind import is_flow
    every = int(run.manifest.dump_every or 0)
    if is_flow(run.manifest.n_free) or every <= 0 or n_frames < 3:
        return None
    c = first_collision(run)
    if isinstance(c, NoCollision):   # no contact dumped, several at once, or one never ended
        return None
    k = int(round(c.first_frame_step / every))
    if not 0 < k < n_frames:
        return None
    return sorted({0, k - 1, k, n_frames - 1})


def _disks(ax, x: np.ndarray, radius: np.ndarray, colors: np.ndarray, edges: bool) -> None:
    """All disks as one EllipseCollection (sizes in data units): one draw call, where one
    Circle patch per disk costs ~50 us each to build and draw (10^5 disks: 5 s a panel).
    From :data:`lammpsgran.analysis.raster.RASTER_FROM` disks they are painted into an
    image instead (:func:`lammpsgran.analysis.raster.draw_disks`)."""
    from matplotlib.collections import EllipseCollection
    d = 2.0 * radius
    ax.add_collection(EllipseCollection(d, d, np.zeros(len(d)), units="xy", offsets=x,
                                        offset_transform=ax.transData, facecolors=colors,
                                        edgecolors="k" if edges else "none",
                                        linewidths=0.2 if edges else 0.0))


class SnapshotFrames(Analysis):
    """The frames the snapshot figure shows, gathered as an analysis of the report's one pass
    over the dumps (:func:`lammpsgran.analysis.frames.run_windows`: a 10^5-disk gzip run
    decompressed its dumps once for the snapshots and again for the granular figures).

    ``window`` is every frame for runs of up to ``BARS_MAX_DISKS`` disks (their spins are
    integrated for the rotation bars), else only the ``n`` frames shown; each shown frame
    keeps positions, radii, ids and the per-disk contact force, and the last one is handed to
    the photoelastic figure (``_LAST_PAIR``), which images that same frame."""

    needs_contacts = True

    def __init__(self, run: Run, n: int = SNAPSHOTS):
        super().__init__(run)
        run = self._run
        count = frame_count(run)
        self.picks = collision_picks(run, count) or _picks(count, n)
        self.bars = int(run.manifest.n_atoms) <= BARS_MAX_DISKS
        self.window = {} if self.bars else {"frames": self.picks}
        self.done = False

    def _prepare(self) -> None:
        run = self._run
        self.dt_frame = run.dt * run.manifest.dump_every
        self.free_types = np.array(sorted(t for t, r in run.roles().items() if r == "free"))
        self.shown, self.last = {}, None
        self.theta = self.prev = None
        self.done = False

    def _single_frame(self, snap) -> None:      # no samples to average: frames kept as-is
        fr, c = snap.frame, snap.contacts
        if self.bars and fr.omega is not None:
            # each disk's rotation angle: the trapezoidal integral of omega over the dumped
            # frames (LAMMPS keeps no angle for disks; exact while omega varies slowly)
            self.theta = np.zeros(len(fr.id)) if self.theta is None else \
                self.theta + 0.5 * (self.prev + fr.omega) * self.dt_frame
            self.prev = fr.omega
        if snap.index in self.picks:
            self.shown[snap.index] = {
                "step": fr.step, "x": fr.x, "radius": fr.radius, "id": fr.id,
                "free": np.isin(fr.type, self.free_types),
                "theta": None if self.theta is None else self.theta.copy(),
                "force": np.zeros(len(fr.id)) if c is None else c.per_atom_force(fr.id)}
            self.last = (fr, c) if c is not None and c.step == fr.step else None

    def _conclude(self) -> None:
        self.done = True
        if self.last is not None and max(self.shown) == self.picks[-1]:
            # the photoelastic figure images this same last frame: hand it over rather than
            # decompress both dumps to their end a second time
            _LAST_PAIR[str(self._run.path.resolve())] = self.last


def snapshot_figure(run: Run, path: Path, n: int = SNAPSHOTS,
                    frames: "SnapshotFrames | None" = None, progress: bool = False) -> str:
    """Disks coloured by contact-force magnitude, a bar showing each disk's rotation.

    ``frames``: the :class:`SnapshotFrames` of a pass over the dumps already made (the
    report's); without it the dumps are read here, one frame at a time, keeping only the
    ``n`` shown (above ``BARS_MAX_DISKS`` disks a disk is a pixel or two on the page, no bar
    is drawn and the frames in between are skipped unparsed)."""
    plt = _plt()
    from matplotlib.collections import LineCollection
    if frames is None or not frames.done:
        from lammpsgran.analysis import AnalysisInputError, run_windows
        frames = frames or SnapshotFrames(run, n)
        try:
            run_windows([([frames], frames.window)], verbose=progress)
        except AnalysisInputError:
            frames.shown = {}
    shown, bars = frames.shown, frames.bars
    n_atoms = int(run.manifest.n_atoms)
    if not shown:
        raise FileNotFoundError(f"{run.path}: no complete frame in the trajectory dump")
    picks = sorted(shown)
    # colour scale: the 99th percentile of the frames after the first (the first can hold the
    # release of the generated packing's small overlaps and would wash out the rest)
    later = [shown[k]["force"] for k in (picks[1:] or picks)]
    allf = np.concatenate([f[f > 0] for f in later]) if later else np.zeros(0)
    fmax = float(np.percentile(allf, 99)) if allf.size else 1.0
    fmax = fmax if fmax > 0 else 1.0
    from lammpsgran.analysis.raster import RASTER_FROM, draw_disks
    fig, axes = plt.subplots(1, len(picks), figsize=(4.2 * len(picks), 4.4), squeeze=False)
    cmap = plt.get_cmap("jet")
    dpi = 110 if bars else 160
    raster = n_atoms >= RASTER_FROM
    later_draw = []
    for ax, k in zip(axes[0], picks):
        s = shown[k]
        colors = cmap(np.minimum(s["force"] / fmax, 1.0))
        colors[~s["free"]] = (0.55, 0.55, 0.55, 1.0)
        if raster:       # painted once the colour bar has taken its space (below)
            later_draw.append((ax, s, colors))
        else:
            _disks(ax, s["x"], s["radius"], colors, edges=bars)
        if bars and s["theta"] is not None:
            th = s["theta"]
            ends = s["x"] + s["radius"][:, None] * np.column_stack([np.cos(th), np.sin(th)])
            segs = np.stack([s["x"], ends], axis=1)[s["free"]]
            ax.add_collection(LineCollection(segs, colors="k", linewidths=0.6))
        pad = 2 * float(s["radius"].max())
        ax.set_xlim(s["x"][:, 0].min() - pad, s["x"][:, 0].max() + pad)
        ax.set_ylim(s["x"][:, 1].min() - pad, s["x"][:, 1].max() + pad)
        ax.set_aspect("equal")
        ax.set_title(f"t = {s['step'] * run.dt:.4g} s", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, fmax))
    fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.8, label="contact force on disk |F| [N]")
    for ax, s, colors in later_draw:
        pad = 2 * float(s["radius"].max())
        lo, hi = s["x"].min(0) - pad, s["x"].max(0) + pad
        draw_disks(ax, s["x"], s["radius"], colors, extent=(lo[0], hi[0], lo[1], hi[1]),
                   dpi=dpi)
    save_figure(fig, path, dpi=dpi)
    bar_text = ("the bar in each disk shows its rotation since t = 0 (seed figures 1-4)."
                if bars else f"({n_atoms:,} atoms: no rotation bars at this size).")
    return ("Snapshots: disks coloured by the sum of their contact-force magnitudes (walls "
            "grey); " + bar_text)


def energy_figure(run: Run, path: Path) -> str:
    from lammpsgran.analysis import EnergySeries
    EnergySeries(run).run().plot(path)
    law = law_of(run.manifest.law)
    stored = ("" if law is not None and not law.touching else
              "; the elastic energy stored in the contacts is not tallied (LAMMPS's granular "
              "styles do not)")
    return ("Energy against time. Potential = the pair potential's energy + gravity" + stored
            + ".")


def profile_analysis(run: Run):
    """(:class:`lammpsgran.analysis.AzimuthalProfile`, its window) of the report's velocity
    profile: at most :data:`PROFILE_FRAMES` frames of the second half; None when the dump
    has no velocities."""
    from lammpsgran.analysis import AzimuthalProfile
    from lammpsgran.analysis.frames import frame_times
    if "vx" not in run.manifest.dump.get("columns", ["vx"]):
        return None
    first, last, n = frame_times(run)
    step = max(1, (n // 2) // PROFILE_FRAMES)
    return AzimuthalProfile(run), {"step": step, "t_start": first + 0.5 * (last - first)}


def profile_figure(run: Run, path: Path, prepared=None) -> str:
    """The binned azimuthal velocity profile (:class:`lammpsgran.analysis.AzimuthalProfile`,
    with block errors), averaged over at most :data:`PROFILE_FRAMES` frames of the second
    half, read one at a time (a 10^5-disk run stays quick).  ``prepared``: what
    :func:`profile_analysis` gave, already run in a shared pass over the dumps (else it is
    run here)."""
    prepared = prepared or profile_analysis(run)
    if prepared is None:
        plt = _plt()
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ax.text(0.5, 0.5, "no velocities in the dump (run.dump.columns)", ha="center",
                transform=ax.transAxes)
        save_figure(fig, path, dpi=110)
        return "No azimuthal velocity profile: run.dump.columns left out vx and vy."
    p, window = prepared
    if not p._computed:
        p.run(**window)
    p.plot(path)
    return ("Azimuthal velocity of the disks against distance from the rotating wheel "
            f"(error bars: {p.blocks.describe()}), second half of the run (Howell & "
            "Behringer's shear band decays within a few diameters).")


def _costs() -> dict:
    from lammpsgran.engines.orchestrator import measured_costs
    return measured_costs()


def _saving(choice: dict, costs: dict) -> str:
    """The measured cost of the alternative the deck avoided (bench/bench_choices.py)."""
    r = costs.get("ratios", {})
    when = costs.get("provenance", {}).get("date", "")
    if choice.get("key") in ("history", "rotation") and choice["key"] in r:
        return (f" -- measured: keeping it would cost {100 * (r[choice['key']] - 1):.0f}% more "
                f"time per step ({when})")
    if choice.get("key") == "ranks":
        sp = {int(k.split("_")[2]): v for k, v in r.items() if k.startswith("two_ranks_")}
        if sp:
            pts = ", ".join(f"{v:.2f}x at {a}" for a, v in sorted(sp.items()))
            return f" -- measured 2-rank speed-ups: {pts} ({when})"
    return ""


def _law_fact(run: Run) -> str:
    """The scene's law, and what the engine integrated where that differs."""
    asked = law_of(run.manifest.law)
    if asked is None:
        return str(run.manifest.law.get("model", "?"))
    ran = run.law
    return asked.summary() + ("" if ran == asked else f"; run as {ran.summary()}")


def _facts(run: Run) -> list[tuple[str, str]]:
    from lammpsgran.engines.lammps.plugins import PluginStatus
    from lammpsgran.rundir.lifecycle import run_state
    m = run.manifest
    sim = m.simulated_time
    wall = m.wall_time
    facts = [("engine", f"{m.engine} ({m.nprocs} rank(s))"),
             ("disks", f"{m.n_free} free, {m.n_atoms - m.n_free} wall"),
             ("contact law", _law_fact(run)),
             ("dt", f"{m.dt:.4g} s ({m.notes.get('dt_rule', '')})"),
             ("steps", m.completion),
             # the judgment `resume` and `sweep` make: finished however many segments it took
             ("state", run_state(run.path).describe()),
             ("simulated time", "unknown" if sim is None else
              f"{sim:.4g} s of {m.duration or 0:.4g} s"),
             ("wall time", "unknown" if wall is None else f"{wall:.2f} s"
              + (f" in {len(m.segments)} segments (resumed)"
                 if len(m.segments) > 1 else ""))]
    if m.ns_per_atom_step:
        facts.append(("cost", f"{m.ns_per_atom_step:.0f} ns per atom-step"))
    costs = _costs()
    for c in m.choices:
        facts.append((f"choice: {c['choice']}", f"{c['reason']}{_saving(c, costs)}"))
    facts += start_facts(run)
    # the deck's pair style where the law needs lammpsgran's plugin (a LAMMPS run; a NumPy
    # run integrates the law itself either way)
    plugin = PluginStatus.of(m.notes.get("lammps_plugin"))
    if plugin is not None and plugin.available:
        facts.append(("LAMMPS pair style", f"{plugin.style}: lammpsgran's plugin, the law "
                      f"exactly (built for LAMMPS {plugin.lammps_version or '?'})"))
    elif plugin is not None:
        facts.append(("WARNING: LAMMPS runs a fallback", plugin.warning or plugin.reason))
    wall = law_of(m.wall_law)
    if wall is not None:
        facts.append(("the walls' own contact ([walls.contact])", wall.summary()))
    return facts


def first_frame_overlap(run: Run) -> float | None:
    """Largest overlap of the first frame's contacts [m] (None without a contact frame)."""
    from lammpsgran.rundir.format import CONTACTS, TRAJ, dump_file
    if not (dump_file(run.path, TRAJ).exists() and dump_file(run.path, CONTACTS).exists()):
        return None
    fr = next(run.frames(frames={0}), None)
    cf = next(run.contacts(frames={0}), None)
    if fr is None or cf is None or fr.radius is None:
        return None
    a = np.clip(np.searchsorted(fr.id, cf.id1), 0, fr.id.size - 1)
    b = np.clip(np.searchsorted(fr.id, cf.id2), 0, fr.id.size - 1)
    return float(np.max(fr.radius[a] + fr.radius[b] - cf.dist, initial=0.0))


def _touching(record) -> bool:
    """Whether the recorded law is a contact law (a record of no known law counts as one, as
    most runs are)."""
    law = law_of(record)
    return law is None or law.touching


def start_facts(run: Run) -> list[tuple[str, str]]:
    """How the start was prepared (``run.settle``) and, for a flow
    (:func:`lammpsgran.scene.kind.is_flow`), when it reached steady state
    (:mod:`lammpsgran.analysis.steady`), for granular runs with free disks."""
    m = run.manifest
    if not m.n_free or not _touching(m.law):
        return []
    st = m.notes.get("settle")
    d_min = 2 * min((t.radius for t in m.types if t.role == "free"), default=0.0)
    ov = first_frame_overlap(run)
    ov_text = (f"; largest overlap of the first frame {ov / d_min:.2g} of the smallest "
               "diameter" if ov is not None and d_min > 0 else "")
    if st:
        how = (f"settled: packing relaxed to overlaps below {st['packing_target_overlap']:g} "
               f"of a diameter, then {st['chunks']} chunks of {st['every']} steps "
               f"({st['duration']:.3g} s) with the wheel still, the free disks' velocities "
               f"and spins zeroed after each (run.settle, {st['rule']})")
    else:
        how = "as generated (run.settle = 0: no settling stage)"
    facts = [("start", how + ov_text)]
    from lammpsgran.scene.kind import is_flow
    # a steady state is a flow's: a collision scene's kinetic energy is flat, then drops at
    # each collision, and its blocks say nothing (lammpsgran.scene.kind)
    if len(run.thermo.get("time", [])) > 1 and is_flow(m.n_free):
        from lammpsgran.analysis.steady import steady_state
        state = steady_state(run)
        facts.append(("steady state", state.describe()
                      + ("" if state.reached else wheel_turns_hint(run))))
    return facts


def wheel_turns_hint(run: Run) -> str:
    """For a run with a turning wheel that is not steady: how many turns it sheared, and the
    run length of 3 turns (what the Couette study shears at least); "" without a wheel."""
    import math
    try:
        omega = float(run.scene.walls.inner_omega or 0.0)
        t_end = float(run.simulated_time or 0.0)
    except (TypeError, ValueError):
        return ""
    if omega == 0 or t_end <= 0:
        return ""
    turns = abs(omega) * t_end / (2 * math.pi)
    three = 6 * math.pi / abs(omega)
    return (f". The wheel turned {turns:.2g} times in this run; a sheared cell takes a few "
            f"turns to settle into its flow (the Couette study shears at least 3): "
            f"--set run.duration={three:.3g} gives 3 turns, and `lammpsgran resume RUNDIR "
            f"--set run.duration={three:.3g}` extends this run")


def figure_tag(run: Run) -> str:
    """A file-name prefix no other run shares: the directory name and 8 hex digits of its
    resolved path (two runs both called ``run`` in different places differ)."""
    import hashlib
    digest = hashlib.sha256(str(run.path.resolve()).encode()).hexdigest()[:8]
    return f"{run.path.name}-{digest}"


def cut_short(run: Run) -> str | None:
    """A sentence when traj.dump ends before the step the manifest reached (a crash or a
    full disk cut it; every reader stops at the last complete frame), else None."""
    from lammpsgran.rundir.format import frame_steps
    m = run.manifest
    steps = frame_steps(run.path)
    done, every = m.steps_done, m.dump_every or 1
    if done is None or not (run.path / "traj.dump").exists():
        return None
    expected = (int(done) // int(every)) * int(every)
    last = steps[-1] if steps else None
    if last is not None and last >= expected:
        return None
    where = f"step {last}" if last is not None else "before its first complete frame"
    return (f"traj.dump is cut short: it ends at {where} (the last complete frame), though "
            f"the run reached step {done}; every figure here stops there too.")


_LAST_PAIR: dict = {}     # run path -> (Frame, ContactFrame) of the last snapshot shown


def _last_packing_frame(run: Run):
    """The last frame present in both dumps as a
    :class:`lammpsgran.elastic.run_stress.PackingFrame`, parsing only that frame of each dump
    (``elastic.run_stress.read_frame`` parses every frame before it: a minute for a 10^5-disk
    gzip run); None when the dumps share no step."""
    from lammpsgran.elastic.errors import ElasticInputError
    from lammpsgran.elastic.run_stress import PackingFrame
    from lammpsgran.rundir.format import CONTACTS, frame_steps
    try:
        thickness = float(run.scene.particles.thickness)
    except KeyError:
        raise ElasticInputError("scene.toml particles.thickness", None, "a thickness > 0 [m]")
    traj, con = frame_steps(run.path), frame_steps(run.path, CONTACTS)
    both = sorted(set(traj) & set(con))
    if not both:
        return None
    fr, c = _LAST_PAIR.pop(str(run.path.resolve()), (None, None))
    if fr is None or fr.step != both[-1]:
        fr = next(run.frames(frames={traj.index(both[-1])}), None)
        c = next(run.contacts(frames={con.index(both[-1])}), None)
    if fr is None or c is None or c.step != fr.step:
        return None
    out = PackingFrame(fr.step, fr.box, fr.id, fr.x, fr.radius, fr.mass, fr.v, fr.omega,
                       thickness)
    walls = [t for t, role in run.roles().items() if role in ("wall", "wheel")]
    out.wall = np.isin(fr.type, walls)
    out.contacts = {"id1": c.id1, "id2": c.id2, "dist": c.dist, "fn": c.fn,
                    "fnx": c.fn_vec[:, 0], "fny": c.fn_vec[:, 1], "ftx": c.ft_vec[:, 0],
                    "fty": c.ft_vec[:, 1]}
    return out


def _render_last(run: Run, pixels: int):
    """(image, extent, info) as ``elastic.photoelastic.render_rundir(run.path, -1, pixels=,
    stress_optic="auto")`` returns them, from :func:`_last_packing_frame` (the frame the
    snapshots already parsed, when it is the last); None when there is no frame pair or no
    free disk."""
    from lammpsgran.elastic.photoelastic import render_frame
    fr = _last_packing_frame(run)
    if fr is None or fr.wall.all():
        return None
    return render_frame(fr, pixels=pixels, where=str(run.path))


def photoelastic_figure(run: Run, path: Path) -> str | None:
    """The photoelastic image of the last frame (auto exposure, with its fringe scale), or
    None when there is nothing to show (no free disks, no contact forces, not granular)."""
    from lammpsgran.elastic.errors import ElasticInputError
    from lammpsgran.elastic.photoelastic import write_scaled_image
    try:
        got = _render_last(run, pixels=500)
    except ElasticInputError:
        return None
    if got is None:
        return None
    img, extent, info = got
    if not info["contacts"]:
        return None          # no contact force in the last frame: the image would be black
    write_scaled_image(img, extent, info, path)
    return (f"Photoelastic image of the last frame (step {info['step']}): dark-field circular "
            f"polariscope, I = sin²(π C t (σ₁ − σ₂)/λ) from each disk's elastic solution under "
            f"its contact loads; exposure C = {info['stress_optic']:.3g} 1/Pa chosen so a "
            f"median contact shows one fringe at R/2 (the scale gives σ₁ − σ₂ per fringe).")


def run_section(run: Run, fig_dir: Path, rel: Path, progress: bool = False) -> dict:
    fig_dir.mkdir(parents=True, exist_ok=True)
    tag = figure_tag(run)
    figs = []
    from lammpsgran.rundir.format import TRAJ, dump_file
    has_frames = dump_file(run.path, TRAJ).exists() and next(run.frames(), None) is not None
    snaps = SnapshotFrames(run) if has_frames else None
    snap_fig = None
    if has_frames:
        snap_fig = {"src": str(rel / f"{tag}-snapshots.png")}
        figs.append(snap_fig)
    if len(run.thermo.get("time", [])) > 1:
        p = fig_dir / f"{tag}-energy.png"
        figs.append({"src": str(rel / p.name), "caption": energy_figure(run, p)})
    profile = None
    if has_frames and run.scene.domain.shape == "annulus" \
            and run.scene.walls.inner_omega:
        # drawn after the granular pass, which computes it too (one read of the dumps)
        profile = {"path": fig_dir / f"{tag}-profile.png", "prepared": profile_analysis(run)}
        profile["fig"] = {"src": str(rel / profile["path"].name)}
        figs.append(profile["fig"])
    photo = None
    if has_frames and run.manifest.n_free and _touching(run.manifest.law):
        photo = {"src": str(rel / f"{tag}-photoelastic.png")}
        figs.append(photo)
    extra: list[dict] = []
    if has_frames:
        # one pass over the dumps: the granular analyses, the velocity profile and the
        # snapshots' frames (whose last one the photoelastic figure images)
        also = [([profile["prepared"][0]], profile["prepared"][1])] if (
            profile and profile["prepared"]) else []
        also.append(([snaps], snaps.window))
        figs += _granular(run, fig_dir, rel, extra, tag, also, progress)
        snap_fig["caption"] = snapshot_figure(run, fig_dir / f"{tag}-snapshots.png",
                                              frames=snaps, progress=progress)
    if photo is not None:
        photo["caption"] = photoelastic_figure(run, fig_dir / f"{tag}-photoelastic.png")
        if not photo["caption"]:
            figs.remove(photo)
    if profile:
        profile["fig"]["caption"] = profile_figure(run, profile["path"], profile["prepared"])
    _LAST_PAIR.pop(str(run.path.resolve()), None)   # not kept past its run's section
    for f in figs:
        f.setdefault("csv", None)
    m = run.manifest
    message = m.message
    short = cut_short(run)
    if short:
        message = f"{message} {short}".strip()
    return {"name": m.scene or run.path.name, "engine": m.engine,
            "status": m.status, "message": message,
            "description": run.scene.description,
            "facts": _facts(run), "figures": figs, "extra": extra}


def _granular(run: Run, fig_dir: Path, rel: Path, extra: list, tag: str,
              also=(), progress: bool = False) -> list[dict]:
    """The granular-analysis figures (:func:`lammpsgran.analysis.figures.granular_figures`),
    each with its CSV, their names prefixed with ``tag``; an analysis that cannot run on
    this run says why in a note."""
    from lammpsgran.analysis import AnalysisInputError
    from lammpsgran.analysis.figures import granular_figures
    from lammpsgran.report import blocks
    try:
        figs = granular_figures(run, fig_dir, tag=tag, also=also, progress=progress)
    except AnalysisInputError as exc:
        extra.append(blocks.note(f"Granular analysis not drawn: {exc}"))
        return []
    return [{"src": str(rel / f["src"]), "caption": f["caption"],
             "csv": str(rel / f["csv"]) if f["csv"] else None} for f in figs]


def write_report(rundirs: list[Path], out: Path | None = None, extra: list[str] | None = None,
                 title: str | None = None, progress: bool = False) -> Path:
    """Write ``report.html`` with its figures in a ``figures/`` folder beside it; returns the
    report's path.  ``out`` defaults to ``RUNDIR/report.html`` for one run; a report of
    several runs needs ``out`` (it is written into none of them).  ``progress``: a bar on
    stderr over each run's frames, once reading them has taken 2 s."""
    from lammpsgran._version import __version__
    from lammpsgran.rundir.lifecycle import RunDirError
    runs = [Run(d) for d in rundirs]
    if out is None and len(runs) > 1:
        raise RunDirError(f"--out: a report of {len(runs)} runs is written into none of them; "
                          "give --out FILE (e.g. --out compare/report.html)")
    out = Path(out) if out else runs[0].path / "report.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig_dir = out.parent / "figures"
    sections = [run_section(r, fig_dir, Path("figures"), progress) for r in runs]
    if extra:
        sections[-1]["extra"] = extra
    from lammpsgran.jinja import render
    html = render(
        "report.html.j2", title=title or ", ".join(s["name"] for s in sections), version=__version__,
        runs=sections)
    out.write_text(html)
    return out
