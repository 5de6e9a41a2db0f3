"""Everything the comparison page shows, computed: one scene run by LAMMPS and the NumPy
engine from the same state over the window it calls for (:mod:`.crosscheck`,
:mod:`.window`), the timestep stability sweep on both engines and the speed/accuracy trade-off
for the scene's law (:mod:`lammpsgran.timestep.evidence`).  The page is
:mod:`lammpsgran.report.comparison_report`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: s, per stability case (0.1 s, or less, shows a blow-up)
STABILITY_DURATION = 0.1


@dataclass
class Comparison:
    """:func:`compare_all`'s results: the scene, its plan, the engines' comparison
    (:class:`~lammpsgran.verify.crosscheck.CompareResult`), the stability sweeps by engine
    and the trade-off points, and the directory the runs are in."""

    scene: object
    plan: object
    engines: object
    sweeps: dict = field(default_factory=dict)
    tradeoff: list = field(default_factory=list)
    work: Path | None = None


def compare_all(scene, work, *, steps: int | None = None, overrides=None,
                stability_cases: int = 8, tradeoff_points: int = 4,
                stability_duration: float | None = None, progress=print) -> Comparison:
    """Run the comparison of ``scene`` (a name, path, dict or Scene; ``overrides`` as
    ``--set``) into ``work``: the engines over ``steps`` (None: the window the scene calls
    for), ``stability_cases`` timesteps per engine of ``stability_duration`` seconds each
    (default: the run or :data:`STABILITY_DURATION`, whichever is shorter), and
    ``tradeoff_points`` timesteps per engine of the trade-off sweep.  ``progress`` gets one
    line per stage."""
    from lammpsgran.engines.orchestrator import prepare
    from lammpsgran.scene.model import load_scene
    from lammpsgran.timestep.evidence import stability, tradeoff
    from lammpsgran.verify.crosscheck import compare
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    sc = load_scene(scene, list(overrides or []))
    plan, _ = prepare(sc, work / "plan")
    progress(f"[1/4] LAMMPS and NumPy from the same state ({sc.name}, "
             + (f"{steps} steps" if steps else "window chosen from the scene") + ")")
    res = compare(sc.to_dict(), steps, work / "compare")
    progress(f"      compared {res.steps} steps: {res.window.rule}; "
             + ("exercised" if res.exercised else "NOT EXERCISED (no contact)"))
    progress("[2/4] analytic numbers")
    dur = stability_duration or min(plan.duration, STABILITY_DURATION)
    progress(f"[3/4] stability sweep, {stability_cases} cases of {dur:.3g} s per engine")
    sweeps = {e: stability.StabilitySweep().compute(sc, engine=e, n=stability_cases,
                                                    duration=dur)
              for e in ("lammps", "numpy")}
    progress(f"[4/4] trade-off, {tradeoff_points} timesteps per engine")
    fracs = tuple(np.geomspace(tradeoff.FRACTIONS[0], tradeoff.FRACTIONS[-1], tradeoff_points))
    pts = tradeoff.sweep(sc, laws=(plan.law.model,), fractions=fracs)
    return Comparison(sc, plan, res, sweeps, pts, work)
