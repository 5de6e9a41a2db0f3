"""HTML reports (Jinja2) with matplotlib figures, for one or more run directories."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lammpsgran.rundir.reader import Run

SNAPSHOTS = 4


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def rotation_angles(frames, dt_frame: float) -> list[np.ndarray]:
    """Each disk's rotation angle [rad] at each frame: the trapezoidal integral of omega
    over the dumped frames (LAMMPS keeps no angle for disks; exact while omega varies
    slowly between frames)."""
    theta = np.zeros(len(frames[0].omega))
    out = [theta.copy()]
    for a, b in zip(frames[:-1], frames[1:]):
        theta = theta + 0.5 * (a.omega + b.omega) * dt_frame
        out.append(theta.copy())
    return out


def snapshot_figure(run: Run, path: Path, n: int = SNAPSHOTS) -> str:
    """Disks coloured by contact-force magnitude, a bar showing each disk's rotation."""
    plt = _plt()
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    frames = list(run.frames())
    contacts = {c.step: c for c in run.contacts()}
    dt_frame = run.dt * run.manifest.get("dump_every", 1)
    angles = rotation_angles(frames, dt_frame)
    picks = sorted(set(np.linspace(0, len(frames) - 1, n).round().astype(int)))
    roles = run.roles()
    forces = [contacts[frames[k].step].per_atom_force(frames[k].id)
              if frames[k].step in contacts else np.zeros(len(frames[k].id)) for k in picks]
    # colour scale: the 99th percentile of the frames after the first (the first can hold the
    # release of the generated packing's small overlaps and would wash out the rest)
    later = [f[f > 0] for f in (forces[1:] or forces)]
    allf = np.concatenate(later) if later else np.zeros(0)
    fmax = float(np.percentile(allf, 99)) if allf.size else 1.0
    fig, axes = plt.subplots(1, len(picks), figsize=(4.2 * len(picks), 4.4), squeeze=False)
    cmap = plt.get_cmap("jet")
    for ax, k, f in zip(axes[0], picks, forces):
        fr = frames[k]
        is_free = np.array([roles.get(int(t)) == "free" for t in fr.type])
        circles = [Circle(p, r) for p, r in zip(fr.x, fr.radius)]
        colors = [cmap(min(fi / fmax, 1.0)) if free else (0.55, 0.55, 0.55, 1.0)
                  for fi, free in zip(f, is_free)]
        ax.add_collection(PatchCollection(circles, facecolors=colors, edgecolors="k",
                                          linewidths=0.2))
        th = angles[k]
        ends = fr.x + fr.radius[:, None] * np.column_stack([np.cos(th), np.sin(th)])
        segs = np.stack([fr.x, ends], axis=1)[is_free]
        ax.add_collection(LineCollection(segs, colors="k", linewidths=0.6))
        xlo, xhi, ylo, yhi = fr.box
        pad = 2 * float(fr.radius.max())
        ax.set_xlim(fr.x[:, 0].min() - pad, fr.x[:, 0].max() + pad)
        ax.set_ylim(fr.x[:, 1].min() - pad, fr.x[:, 1].max() + pad)
        ax.set_aspect("equal")
        ax.set_title(f"t = {fr.step * run.dt:.4g} s", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, fmax))
    fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.8, label="contact force on disk |F| [N]")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return "Snapshots: disks coloured by the sum of their contact-force magnitudes (walls grey); " \
           "the bar in each disk shows its rotation since t = 0 (seed figures 1-4)."


def energy_figure(run: Run, path: Path) -> str:
    from lammpsgran.analysis import EnergySeries
    plt = _plt()
    e = EnergySeries().compute(run)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for label, y in e.parts.items():
        ax.plot(e.time, y, label=label, lw=1.4 if label == "total" else 1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy of the free disks [J]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return ("Energy against time. Potential = pair energy (Lennard-Jones) + gravity; the "
            "springs of the Hooke-family laws store energy that LAMMPS does not tally.")


def profile_figure(run: Run, path: Path) -> str:
    from lammpsgran.analysis import AzimuthalProfile
    plt = _plt()
    p = AzimuthalProfile().compute(run)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(p.distance_d, p.normalised, "o-")
    ax.set_xlabel("distance from the wheel [mean diameters]")
    ax.set_ylabel(r"$v_\theta / (\Omega R_{in})$")
    ax.axhline(0, color="k", lw=0.5)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return ("Azimuthal velocity of the disks against distance from the rotating wheel, "
            "averaged over the second half of the run (Howell & Behringer's shear band decays "
            "within a few diameters).")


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


def _facts(run: Run) -> list[tuple[str, str]]:
    from lammpsgran.rundir.lifecycle import completion, simulated_time
    m = run.manifest
    law = m.get("law", {})
    sim = simulated_time(m)
    wall = m.get("wall_time")
    facts = [("engine", f"{m.get('engine')} ({m.get('nprocs', 1)} rank(s))"),
             ("disks", f"{m.get('n_free')} free, {m.get('n_atoms', 0) - m.get('n_free', 0)} wall"),
             ("contact law", law.get("model", "?")),
             ("dt", f"{m.get('dt', 0):.4g} s ({m.get('notes', {}).get('dt_rule', '')})"),
             ("steps", completion(m)),
             ("simulated time", "unknown" if sim is None else
              f"{sim:.4g} s of {m.get('duration', 0):.4g} s"),
             ("wall time", "unknown" if wall is None else f"{wall:.2f} s"
              + (f" in {len(m['segments'])} segments (resumed)"
                 if len(m.get("segments", [])) > 1 else ""))]
    if m.get("ns_per_atom_step"):
        facts.append(("cost", f"{m['ns_per_atom_step']:.0f} ns per atom-step"))
    costs = _costs()
    for c in m.get("choices", []):
        facts.append((f"choice: {c['choice']}", f"{c['reason']}{_saving(c, costs)}"))
    cm = m.get("notes", {}).get("ciamarra_mapping")
    if cm:
        facts.append(("ciamarra -> gran/hooke", (
            f"gamma_n {cm['ciamarra_gamma_n']:g} -> {cm['hooke_gamma_n']:.5g} 1/s, same "
            f"restitution {cm['restitution']:.4f} at m_eff = {cm['reference_m_eff']:.3g} kg; "
            f"contact time {cm['ciamarra_contact_time']:.4g} s (exact) vs "
            f"{cm['hooke_contact_time']:.4g} s (mapped)")))
    return facts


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
    done, every = m.get("steps_done"), m.get("dump_every") or 1
    if done is None or not (run.path / "traj.dump").exists():
        return None
    expected = (int(done) // int(every)) * int(every)
    last = steps[-1] if steps else None
    if last is not None and last >= expected:
        return None
    where = f"step {last}" if last is not None else "before its first complete frame"
    return (f"traj.dump is cut short: it ends at {where} (the last complete frame), though "
            f"the run reached step {done}; every figure here stops there too.")


def photoelastic_figure(run: Run, path: Path) -> str | None:
    """The photoelastic image of the last frame (auto exposure, with its fringe scale), or
    None when there is nothing to show (no free disks, no contact forces, not granular)."""
    from lammpsgran.elastic.errors import ElasticInputError
    from lammpsgran.elastic.photoelastic import render_rundir, save_figure
    try:
        img, extent, info = render_rundir(run.path, -1, pixels=500, stress_optic="auto")
    except ElasticInputError:
        return None
    if not info["contacts"]:
        return None          # no contact force in the last frame: the image would be black
    save_figure(img, extent, info, path)
    return (f"Photoelastic image of the last frame (step {info['step']}): dark-field circular "
            f"polariscope, I = sin²(π C t (σ₁ − σ₂)/λ) from each disk's elastic solution under "
            f"its contact loads; exposure C = {info['stress_optic']:.3g} 1/Pa chosen so a "
            f"median contact shows one fringe at R/2 (the scale gives σ₁ − σ₂ per fringe).")


def run_section(run: Run, fig_dir: Path, rel: Path) -> dict:
    fig_dir.mkdir(parents=True, exist_ok=True)
    tag = figure_tag(run)
    figs = []
    has_frames = (run.path / "traj.dump").exists() and next(run.frames(), None) is not None
    if has_frames:
        p = fig_dir / f"{tag}-snapshots.png"
        figs.append({"src": str(rel / p.name), "caption": snapshot_figure(run, p)})
    if len(run.thermo.get("time", [])) > 1:
        p = fig_dir / f"{tag}-energy.png"
        figs.append({"src": str(rel / p.name), "caption": energy_figure(run, p)})
    if has_frames and run.scene.get("domain", {}).get("shape") == "annulus" \
            and run.scene.get("walls", {}).get("inner_omega"):
        p = fig_dir / f"{tag}-profile.png"
        figs.append({"src": str(rel / p.name), "caption": profile_figure(run, p)})
    if has_frames and run.manifest.get("n_free") and run.manifest.get("law", {}).get(
            "model") != "lennard-jones":
        p = fig_dir / f"{tag}-photoelastic.png"
        caption = photoelastic_figure(run, p)
        if caption:
            figs.append({"src": str(rel / p.name), "caption": caption})
    m = run.manifest
    message = m.get("message", "")
    short = cut_short(run)
    if short:
        message = f"{message} {short}".strip()
    return {"name": m.get("scene", run.path.name), "engine": m.get("engine"),
            "status": m.get("status"), "message": message,
            "description": run.scene.get("description", ""),
            "facts": _facts(run), "figures": figs, "extra": []}


def write_report(rundirs: list[Path], out: Path | None = None, extra: list[str] | None = None,
                 title: str | None = None) -> Path:
    """Write ``report.html`` with its figures in a ``figures/`` folder beside it; returns the
    report's path.  ``out`` defaults to ``RUNDIR/report.html`` for one run; a report of
    several runs needs ``out`` (it is written into none of them)."""
    from lammpsgran import __version__
    from lammpsgran.rundir.lifecycle import RunDirError
    runs = [Run(d) for d in rundirs]
    if out is None and len(runs) > 1:
        raise RunDirError(f"--out: a report of {len(runs)} runs is written into none of them; "
                          "give --out FILE (e.g. --out compare/report.html)")
    out = Path(out) if out else runs[0].path / "report.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig_dir = out.parent / "figures"
    sections = [run_section(r, fig_dir, Path("figures")) for r in runs]
    if extra:
        sections[-1]["extra"] = extra
    from lammpsgran.jinja import render
    html = render(
        "report.html.j2", title=title or ", ".join(s["name"] for s in sections), version=__version__,
        runs=sections)
    out.write_text(html)
    return out
