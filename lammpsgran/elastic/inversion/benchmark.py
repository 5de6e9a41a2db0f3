"""One benchmark case: a run frame rendered, degraded, inverted and scored (what
``lammpsgran invert RUNDIR`` and ``bench/bench_inversion.py`` run)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lammpsgran.elastic.inversion.degrade import Degradation, degrade_image, jitter_geometry


@dataclass
class Case:
    """A scored inversion: the imaged frame, the degraded image and geometry handed to the
    fit, the inversion and its scores."""

    frame: object            # ImagedFrame (truth, exact geometry)
    image: np.ndarray        # what the fit saw
    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    inversion: object        # Inversion
    scores: dict
    degradation: Degradation


def friction_of(run, default: float) -> float:
    """The friction coefficient of the contact laws a run integrated
    (:class:`~lammpsgran.rundir.reader.Run`'s ``law`` and, where the walls have their own,
    ``wall_law``; the larger of the two: wall contacts are fitted too), the bound
    ``|f_t| <= mu f_n``; ``default`` for a law without friction (mu = 0, Lennard-Jones) or
    one this lammpsgran does not know."""
    try:
        laws = (run.law, run.wall_law)
    except ValueError:              # manifest.json records an unknown law
        return default
    mus = [float(getattr(law, "mu", 0.0) or 0.0) for law in laws if law is not None]
    mu = max(mus, default=0.0)
    return mu if mu > 0 else default


def run_case(imaged, d: Degradation, *, method: str, friction: float, progress=None,
             rim: float | None = None, alias: float | None = None) -> Case:
    """Degrade ``imaged`` (an :class:`~lammpsgran.elastic.inversion.frames.ImagedFrame`) as
    ``d`` says, find candidates from the (jittered) geometry, invert with ``method``, score
    against the frame's true forces."""
    from lammpsgran.elastic.inversion.candidates import find_candidates
    from lammpsgran.elastic.inversion.fit import ALIAS, DEFAULT_RIM, invert
    from lammpsgran.elastic.inversion.score import score
    rng = np.random.default_rng(d.seed)
    img = degrade_image(imaged.image, d, rng)
    x, y, r = jitter_geometry(imaged.x, imaged.y, imaged.r, d, rng)
    cand = find_candidates(x, y, r, gap=d.gap, keep=imaged.fit)
    inv = invert(img, x, y, r, candidates=cand, fit=imaged.fit, brightfield=imaged.brightfield,
                 friction=friction, method=method, newton_per_q=imaged.newton_per_q,
                 rim=DEFAULT_RIM if rim is None else rim,
                 alias=ALIAS if alias is None else alias, progress=progress)
    return Case(imaged, img, x, y, r, inv, score(inv, imaged.truth, imaged.fit), d)
