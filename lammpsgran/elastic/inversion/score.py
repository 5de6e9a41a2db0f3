"""Scores of an inversion against the run's true contact forces, per contact.

Which contacts are scored: every true contact (a pair in the run's ``contacts.dump``) of
which at least one disk was fitted.  Relative errors are quoted over the *resolved* ones,
carrying at least ``WEAK`` (5%) of the median true force: a weaker contact puts less than a
twentieth of a fringe at R/2 in an image exposed for 1-3 fringes at the median contact, below
what any fit can resolve, and its relative error would say nothing (they are counted, and their
error as a fraction of the median force is quoted apart).

* ``normal``: ``|f_n,fit - f_n,true| / f_n,true``.
* ``tangential``: ``|f_t,fit - f_t,true| / |F_true|``.
* ``lost``: a resolved true contact fitted below ``LOST`` (10%) of its true normal force, or
  not a candidate at all.
* ``spurious``: candidates that are not true contacts; ``kept`` if fitted above ``WEAK`` of
  the median true force.
* ``gross``: scored true contacts and kept spurious candidates whose fitted normal force is
  off by more than the median true force (``GROSS``), whatever their size, and the worst such
  error as a multiple of the largest true force (``worst_of_max_force``): the percentiles
  above leave out the weak contacts and the top tenth, where a contact at a wall fitted at
  tens of times the strongest true force would otherwise hide.
* ``residual``: per fitted disk, the rms intensity residual over its fitted pixels.
"""

from __future__ import annotations

import numpy as np

WEAK = 0.05
LOST = 0.10
GROSS = 1.0     # an error above this many median true forces


def _pct(v, q):
    v = np.asarray(v, float)
    return float(np.percentile(v, q)) if v.size else float("nan")


def match(inv, truth: dict, fit: np.ndarray) -> dict:
    """Per true contact seen by a fitted disk and per candidate: the arrays the scores and
    ``forces.csv`` are made of.  Returns ``{"true": {...}, "cand": {...}}``: for true contacts
    ``i j fn ft`` and ``fn_fit ft_fit`` (0 when not a candidate), ``candidate`` (bool); for
    candidates ``spurious`` (bool)."""
    cand = inv.candidates
    index = {(int(a), int(b)): c for c, (a, b) in enumerate(zip(cand.i, cand.j))}
    seen = fit[truth["i"]] | fit[truth["j"]]
    ti, tj = truth["i"][seen], truth["j"][seen]
    fn, ft = truth["fn"][seen], truth["ft"][seen]
    c = np.array([index.get((int(a), int(b)), -1) for a, b in zip(ti, tj)], np.intp)
    has = c >= 0
    fn_fit = np.where(has, inv.fn[np.maximum(c, 0)], 0.0)
    ft_fit = np.where(has, inv.ft[np.maximum(c, 0)], 0.0)
    true_pairs = set(zip(truth["i"].tolist(), truth["j"].tolist()))
    spurious = np.array([(int(a), int(b)) not in true_pairs for a, b in zip(cand.i, cand.j)],
                        bool)
    return {"true": {"i": ti, "j": tj, "fn": fn, "ft": ft, "fn_fit": fn_fit, "ft_fit": ft_fit,
                     "candidate": has, "index": c},
            "cand": {"spurious": spurious}}


def score(inv, truth: dict, fit: np.ndarray) -> dict:
    """The scores of module docstring, as a JSON-ready dict (floats, counts)."""
    mt = match(inv, truth, fit)
    t = mt["true"]
    F = np.hypot(t["fn"], t["ft"])
    med = float(np.median(F)) if F.size else float("nan")
    resolved = F >= WEAK * med
    fn, fnf = t["fn"][resolved], t["fn_fit"][resolved]
    with np.errstate(divide="ignore", invalid="ignore"):
        en = np.abs(fnf - fn) / fn
        et = np.abs(t["ft_fit"][resolved] - t["ft"][resolved]) / F[resolved]
    lost = (fnf < LOST * fn) | ~t["candidate"][resolved]
    weak_err = np.abs(t["fn_fit"][~resolved] - t["fn"][~resolved]) / med if med > 0 else \
        np.zeros(0)
    sp = mt["cand"]["spurious"]
    kept = sp & (inv.fn > WEAK * med)
    errs = np.concatenate([np.abs(t["fn_fit"] - t["fn"]), inv.fn[kept]])
    gross = int((errs > GROSS * med).sum()) if med > 0 else 0
    worst = float(errs.max() / F.max()) if errs.size and F.size and F.max() > 0 else 0.0
    disks = np.flatnonzero(fit & np.isfinite(inv.rms))
    n_fit = int(fit.sum())
    newton = inv.newton_residual()[~sp]
    newton = newton[np.isfinite(newton) & np.all(np.isfinite(inv.sides[~sp, :, 0]), axis=1)]
    return {
        "contacts": int(F.size), "resolved": int(resolved.sum()),
        "weak": int((~resolved).sum()), "median_force_N": med,
        "normal_median": _pct(en, 50), "normal_p90": _pct(en, 90), "normal_max": _pct(en, 100),
        "tangential_median": _pct(et, 50), "tangential_p90": _pct(et, 90),
        "lost": int(lost.sum()), "lost_fraction": float(lost.mean()) if lost.size else 0.0,
        "not_candidates": int((~t["candidate"]).sum()),
        "weak_error_median_of_median_force": _pct(weak_err, 50),
        "spurious": int(sp.sum()), "spurious_kept": int(kept.sum()),
        "gross": gross, "worst_of_max_force": worst,
        "spurious_rejected_fraction": float(1 - kept.sum() / sp.sum()) if sp.sum() else 1.0,
        "residual_median": _pct(inv.rms[disks], 50), "residual_p90": _pct(inv.rms[disks], 90),
        "newton_median": _pct(newton, 50), "newton_p90": _pct(newton, 90),
        "disks": n_fit, "seconds": float(inv.seconds["total"]),
        "cpu_seconds": float(inv.seconds.get("cpu", inv.seconds["total"])),
        # one core's time (BLAS on one thread): CPU seconds per fitted disk
        "seconds_per_disk": float(inv.seconds.get("cpu", inv.seconds["total"]) / max(n_fit, 1)),
        "method": inv.method,
    }


TARGETS = {
    # (score, limit, applies to): the targets
    "noiseless": {"normal_median": 0.001, "normal_p90": 0.01},
    "degraded": {"normal_median": 0.03, "normal_p90": 0.10, "lost_fraction": 0.02,
                 "tangential_p90": 0.10},
    "spurious_rejected_fraction": 0.95,
    "seconds_per_disk": 0.05,
}
