"""What the checks read from a run directory: the run itself (complete, or why not), the law
its engine integrated (``Run.law``), what ran, and the ``analyze`` summary (once per run and window).  The
first collision is measured by :func:`lammpsgran.analysis.collision.first_collision`.
"""

from __future__ import annotations

from lammpsgran.testing.report import CheckFailed


def open_run(run, need=("traj.dump", "contacts.dump", "thermo.csv"), status=("ok",)):
    """The :class:`~lammpsgran.rundir.reader.Run` of ``run`` (a Run or a path), or a
    :class:`CheckFailed` saying what is missing: not a run directory, a file absent, a run
    that did not finish (incomplete, still running, unstable...)."""
    __tracebackhide__ = True
    from pathlib import Path
    from lammpsgran.rundir import format as rd
    from lammpsgran.rundir.manifest import MANIFEST
    from lammpsgran.rundir.reader import Run
    if isinstance(run, Run):
        path = run.path
    else:
        path = Path(run)
        if not (path / MANIFEST).is_file():
            raise CheckFailed(f"{str(path)!r} is not a run directory: no {MANIFEST} (give a "
                              "directory written by `lammpsgran run`, or the fixture's run)")
        run = Run(path)
    missing = [n for n in need
               if not (rd.dump_file(path, n) if n.endswith(".dump") else path / n).is_file()]
    if missing:
        how = "" if run.status == "ok" else f" ({run.completion})"
        raise CheckFailed(f"run directory {str(path)!r} is incomplete: no "
                          f"{', '.join(missing)}{how}")
    if status and run.status not in status:
        raise CheckFailed(f"run directory {str(path)!r} did not finish: {run.completion}"
                          + (f" -- {run.manifest.message}"
                             if run.manifest.message else ""))
    return run


def describe(run) -> str:
    """"hooke kn = ..., as run by lammps, velocity-verlet, dt = 1e-05 s": what ran."""
    from lammpsgran.laws import law_of
    m = run.manifest
    integ = run.scene.run.integrator
    law, ran = law_of(m.law), run.law
    what = ran.summary() if ran == law else f"{law.name}, run as {ran.summary()}"
    return f"{what}; {m.engine} engine, {integ}, dt = {float(m.dt):.4g} s"


def collision_hint(run, law, reason) -> str:
    """Why a collision may be missing: a contact that never ended because the law makes
    the pair stick (overdamped), or one that fell between frames."""
    reason = str(reason)       # a NoCollision says why
    masses = [float(t.mass or 0) for t in run.manifest.types if t.role == "free"]
    if not law.touching or not hasattr(law, "gamma_n") or not masses or min(masses) <= 0:
        return ""
    m_eff = min(masses) / 2          # the lightest free pair
    if "had not ended" in reason:
        e, _ = law.collision(m_eff)
        if e == 0.0:
            return (f"; the law makes such a pair stick: damping gamma_n / 2 = "
                    f"{law.gamma_n / 2:.4g} 1/s exceeds w0 = sqrt(kn / m_eff) = "
                    f"{law.natural_frequency(m_eff):.4g} rad/s (overdamped)")
        return ""
    if "no contact" not in reason:
        return ""
    dt = float(run.manifest.dt)
    tc = law.contact_time(m_eff)
    every = int(run.manifest.dump_every)
    if every * dt <= 0.5 * tc:
        return ""
    return (f"; a contact lasts ~{tc:.3g} s and frames are {every * dt:.3g} s apart, so one "
            f"may fall between frames: set run.dump_every <= {max(1, int(0.5 * tc / dt))}")


_SUMMARIES: dict = {}


def summary(run, start=None) -> dict:
    """:func:`lammpsgran.analysis.summary.summarize` of a run, once per run and window."""
    __tracebackhide__ = True
    import os
    from lammpsgran.analysis import AnalysisInputError
    from lammpsgran.analysis.summary import summarize
    from lammpsgran.rundir.format import TRAJ, dump_file
    key = (str(run.path.resolve()), os.stat(dump_file(run.path, TRAJ)).st_mtime_ns, start)
    if key not in _SUMMARIES:
        try:
            _SUMMARIES[key] = summarize(run, start=start)
        except AnalysisInputError as exc:
            raise CheckFailed(f"cannot analyse {str(run.path)!r}: {exc.name} = {exc.value!r}: "
                              f"{exc.allowed}") from None
    return _SUMMARIES[key]
