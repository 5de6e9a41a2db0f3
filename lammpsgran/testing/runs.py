"""Runs for tests: a scene run once per session on an engine, into a temporary (or kept)
run directory, and looked up again by the resolved scene's hash.

The cache key is ``(sha256 of the resolved scene's TOML, engine, MPI ranks)``: two tests that
ask for the same scene with the same ``--set`` overrides share one run, a test that changes
any key gets its own.  Where the runs go: ``pytest``'s session temporary directory (under
``pytest-of-USER/``), or ``--lammpsgran-keep DIR`` (kept after the session, one directory per
run named ``SCENE-ENGINE-HASH``, as ``lammpsgran run`` names its default directories).
Outside pytest: a new temporary directory ``lammpsgran-tests-*``, left for you to inspect.
Under pytest-xdist each worker has its own cache; with ``--lammpsgran-keep`` the workers
share DIR and a lock file makes the second one reuse the first one's run of this session.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from lammpsgran.testing.report import CheckFailed
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402

#: marker file in a kept run directory: the session that wrote it
SESSION_FILE = ".lammpsgran-session"


@dataclass
class Settings:
    """What the pytest plugin sets from the command line (defaults outside pytest).

    ``np``: MPI ranks of LAMMPS runs (1, N or "auto"); ``keep``: directory for run
    directories (None: a temporary one); ``update_baselines``: assert_matches_baseline
    rewrites instead of comparing; ``baseline_dir``: the ``lammpsgran_baselines`` ini value
    (None: ``baselines/`` beside the test file); ``tmp_factory``: pytest's TempPathFactory
    (else the session's, through the plugin); ``test_dir``: where baselines are looked for
    outside a pytest test; ``session``: this session's id."""

    np: int | str = 1
    keep: Path | None = None
    update_baselines: bool = False
    baseline_dir: Path | None = None
    tmp_factory: object = None
    test_dir: Path | None = None
    session: str = field(default_factory=lambda: uuid.uuid4().hex)
    _work: Path | None = None


SETTINGS = Settings()
_CACHE: dict[tuple, Path | str] = {}


def pytest_state() -> dict:
    """The running pytest session's config and test item, as the plugin records them
    (empty outside pytest)."""
    import sys
    plugin = sys.modules.get("lammpsgran.testing.plugin")
    return getattr(plugin, "STATE", {}) or {}


def current_test_dir() -> Path | None:
    """Directory of the test file running now (None outside a test)."""
    item = pytest_state().get("item")
    return Path(item.path).parent if item is not None else SETTINGS.test_dir


def work_dir() -> Path:
    """Where run directories go (created on first use)."""
    s = SETTINGS
    if s._work is None:
        factory = s.tmp_factory or getattr(pytest_state().get("config"), "_tmp_path_factory",
                                           None)
        if s.keep is not None:
            s._work = Path(s.keep).resolve()
        elif factory is not None:
            s._work = Path(factory.getbasetemp()) / "lammpsgran"
        else:
            s._work = Path(tempfile.mkdtemp(prefix="lammpsgran-tests-"))
        s._work.mkdir(parents=True, exist_ok=True)
    return s._work


def scene_hash(scene) -> str:
    """16 hex digits of the resolved scene's TOML (every default filled in)."""
    return hashlib.sha256(scene.to_toml().encode()).hexdigest()[:16]


def _label(scene) -> str:
    if isinstance(scene, (str, Path)):
        return repr(str(scene))
    name = scene.get("name") if isinstance(scene, dict) else getattr(scene, "name", None)
    return repr(name) if name else "(unnamed)"


def resolve(scene, overrides=None):
    """The validated Scene, or a :class:`CheckFailed` naming the key, the value and what
    is allowed (the scene's own validation, before anything runs)."""
    __tracebackhide__ = True
    from lammpsgran.scene.model import SceneError, load_scene
    try:
        return load_scene(scene, list(overrides or []))
    except SceneError as exc:
        raise CheckFailed(f"scene {_label(scene)} is not valid: {exc}") from None


def check_engine(engine: str) -> str:
    """``engine`` if it names an engine (``"lammps"``, ``"numpy"``), else
    :class:`~lammpsgran.testing.assertions.CheckFailed` listing them."""
    __tracebackhide__ = True
    from lammpsgran.engines import ENGINE_NAMES
    if engine not in ENGINE_NAMES:
        raise CheckFailed(f"engine = {engine!r}: no such engine; must be one of "
                          f"{', '.join(repr(e) for e in ENGINE_NAMES)}")
    return engine


def run_scene(scene, engine: str = DEFAULT_ENGINE, *, overrides=None, np=None, expect: str | None = "ok"):
    """Run ``scene`` (a built-in name, a TOML path, a dict or a Scene, with ``--set``-style
    ``overrides``) on ``engine`` once per session; returns its :class:`lammpsgran.rundir.reader.Run`.

    ``np``: MPI ranks for LAMMPS (default ``--lammpsgran-np``, 1; the NumPy engine always
    runs on one).  ``expect``: the status the run must end with ("ok"; "unstable" to test a
    scene that should blow up; None: any) -- otherwise the test fails with the manifest's
    message.  A scene that is not valid, or one the engine cannot run, fails the test saying
    why, before anything runs.  This is what the ``lammpsgran_run`` fixture calls."""
    __tracebackhide__ = True
    sc = resolve(scene, overrides)
    check_engine(engine)
    from lammpsgran.engines import ENGINE_NAMES, engine_class
    kind = engine_class(engine)       # its capabilities: several ranks only with mpi
    if not kind.mpi and np not in (None, 1):
        mpi = " or ".join(f'engine="{e}"' for e in ENGINE_NAMES if engine_class(e).mpi)
        raise CheckFailed(f"np = {np!r}: the {kind.label} runs on one process; give np=1 "
                          f"(or None) or {mpi}")
    ranks = (SETTINGS.np if np is None else np) if kind.mpi else 1
    key = (scene_hash(sc), engine, ranks)
    if key not in _CACHE:
        _CACHE[key] = _execute(sc, engine, ranks, key[0])
    outcome = _CACHE[key]
    if isinstance(outcome, str):
        raise CheckFailed(outcome)
    from lammpsgran.rundir.reader import Run
    run = Run(outcome)
    if expect is not None and run.status != expect:
        raise CheckFailed(f"the {engine} run of scene {sc.name!r} ended {run.status!r}, not "
                          f"{expect!r}: {run.manifest.message} (run directory "
                          f"{run.path})")
    return run


def _execute(sc, engine: str, ranks, digest: str) -> Path | str:
    """Run a validated scene; returns the run directory, or why it could not start."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "-", sc.name or "scene").strip("-") or "scene"
    out = work_dir() / f"{slug}-{engine}-{digest[:8]}"
    result = once_per_session(out, f"{ranks}", lambda: _run(sc, engine, ranks, out))
    return out if result is None else result


def once_per_session(out: Path, tag: str, make):
    """``make()`` (which writes ``out``), unless ``out`` was written by this session already:
    with ``--lammpsgran-keep`` xdist workers share the directory, so the first one runs it
    under a lock file and the others reuse it.  Returns what ``make`` returns, or ``out``."""
    if SETTINGS.keep is None:
        return make()
    import fcntl
    with open(out.with_name(out.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)      # another xdist worker may be running it
        marker = out / SESSION_FILE
        if marker.is_file() and marker.read_text() == f"{SETTINGS.session} {tag}":
            return None
        result = make()
        if not isinstance(result, str):
            marker.write_text(f"{SETTINGS.session} {tag}")
        return result


def _run(sc, engine: str, ranks, out: Path) -> Path | str:
    from lammpsgran.engines.orchestrator import run_scene as orchestrate
    from lammpsgran.rundir.lifecycle import RunDirError
    from lammpsgran.scene.model import SceneError
    try:
        m = orchestrate(sc, out, engine=engine, nprocs=ranks, progress=False, exist="replace")
    except SceneError as exc:      # valid alone, but not on this engine (or not packable)
        return f"the {engine} engine cannot run scene {sc.name!r}: {exc}"
    except (ValueError, RunDirError) as exc:
        return f"the {engine} engine cannot run scene {sc.name!r}: {exc}"
    stopped(m)
    return out


def stopped(manifest: dict) -> None:
    """A run stopped by Ctrl-C (or SIGTERM) ends ``interrupted`` rather than raising: the
    session must stop as the user asked, not go on to the next test."""
    if manifest.status == "interrupted":
        raise KeyboardInterrupt(manifest.message)
