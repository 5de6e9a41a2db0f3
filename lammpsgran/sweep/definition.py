"""The sweep's definition and its file: :class:`SweepSpec` (scene, ``--set``, grid, zip,
seeds, engine, np, and every :class:`Point` with its resolved scene), :func:`define` (validate
a sweep and every point, nothing runs), ``SWEEPDIR/sweep.toml`` (``SweepSpec.to_toml``,
:func:`load_spec`) and what must match for a sweep directory to be resumed."""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from lammpsgran.scene import SceneError

from .errors import PointError, SweepError
from .grid import _UNSAFE, _label, parse_grid_item, toml_value
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402

SWEEP_FILE = "sweep.toml"
FORMAT = 1
SEED_KEY = "particles.seed"


@dataclass(frozen=True)
class Point:
    """One run of a sweep: ``keys`` (dotted key -> value, the seed included when the sweep
    has seeds) and the ``overrides`` that make it from the base scene (after ``--set``)."""

    index: int
    name: str
    keys: dict
    overrides: tuple

    def as_job(self) -> dict:
        return {"index": self.index, "name": self.name, "keys": dict(self.keys),
                "overrides": list(self.overrides)}


@dataclass
class SweepSpec:
    """A validated sweep definition.  ``data`` is the scene as parsed TOML (before ``set``);
    ``grid`` maps dotted keys to their values, in order; ``seeds`` > 1 repeats every point
    with ``particles.seed`` = the scene's seed + 0, 1, ..."""

    scene: str
    data: dict
    set: list = field(default_factory=list)
    grid: dict = field(default_factory=dict)
    zip: bool = False
    seeds: int = 1
    engine: str = DEFAULT_ENGINE
    np: int = 1
    base_seed: int = 1
    points: list = field(default_factory=list)
    resolved: dict = field(default_factory=dict)   # point name -> resolved scene dict

    @property
    def keys(self) -> list[str]:
        """The columns that identify a point: the grid keys, then the seed when seeded."""
        return list(self.grid) + ([SEED_KEY] if self.seeds > 1 else [])

    def definition(self) -> dict:
        """What must match for a sweep directory to be resumed (execution options such as
        the number of workers or the scheduler may change)."""
        return {"format": FORMAT, "scene": self.data, "set": list(self.set),
                "grid": {k: list(v) for k, v in self.grid.items()}, "zip": self.zip,
                "seeds": self.seeds, "engine": self.engine, "np": self.np}

    def to_toml(self) -> str:
        import tomli_w
        doc = {"sweep": {"format": FORMAT, "scene_given": self.scene, "engine": self.engine,
                         "np": self.np, "zip": self.zip, "seeds": self.seeds,
                         "set": list(self.set), "keys": self.keys,
                         "grid": {k: list(v) for k, v in self.grid.items()}},
               "scene": self.data,
               "points": [{"name": p.name, "overrides": list(p.overrides), "keys": p.keys}
                          for p in self.points]}
        head = ("# lammpsgran sweep definition: re-running the same sweep into this directory "
                "resumes it;\n# a different definition is refused unless --force.\n")
        return head + tomli_w.dumps(doc)


def _point_names(keys: list[str], combos: list[dict]) -> list[str]:
    leaves = [k.rsplit(".", 1)[-1] for k in keys]
    short = {k: (leaf if leaves.count(leaf) == 1 else k) for k, leaf in zip(keys, leaves)}
    width = max(3, len(str(len(combos) - 1)))
    names = []
    for i, combo in enumerate(combos):
        text = "_".join(f"{short[k]}={_label(v)}" for k, v in combo.items())
        text = _UNSAFE.sub("_", text)[:96]   # the index keeps names unique; this keeps them read
        names.append(f"p{i:0{width}d}" + (f"_{text}" if text else ""))
    return names


def define(scene, grid=None, *, set=None, zip=False, seeds=1, engine=DEFAULT_ENGINE,
           np=1) -> SweepSpec:
    """Validate a sweep and every one of its points (nothing runs).

    ``scene``: built-in name, TOML path, dict or Scene; ``grid``: {dotted key: list of values
    or a ``--grid`` string such as ``"0.74:0.82:9"``} (a dict keeps its order) or a list of
    ``KEY=VALUES`` strings; ``set``: ``KEY=VALUE`` overrides for every point; ``zip``: pair the
    grid keys' values instead of taking their product; ``seeds``: runs per point with
    ``particles.seed`` = scene seed + 0 .. seeds-1.  Raises :class:`SweepError` for a bad grid
    and :class:`PointError` (a :class:`SceneError`) naming the point and key of the first
    invalid point.
    """
    from lammpsgran.engines import ENGINE_NAMES
    from lammpsgran.scene import Scene, load_scene, scene_data
    if engine not in ENGINE_NAMES:
        raise SweepError("--engine", engine, "must be one of "
                         + ", ".join(repr(e) for e in ENGINE_NAMES))
    if isinstance(np, bool) or not isinstance(np, int) or np < 1:
        raise SweepError("--np", np, "must be a whole number >= 1 (MPI ranks per run)")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise SweepError("--seeds", seeds, "must be a whole number >= 1")
    items = list(grid.items()) if isinstance(grid, dict) else [parse_grid_item(g)
                                                                for g in (grid or [])]
    g: dict[str, list] = {}
    for key, values in items:
        if isinstance(values, str):
            key, values = parse_grid_item(f"{key}={values}")
        values = list(values) if hasattr(values, "__iter__") else [values]
        values = _plain(key, [v.item() if hasattr(v, "item") else v for v in values])
        if key in g:
            raise SweepError("--grid", key, "is given twice; give each key once")
        if not values:
            raise SweepError(f"--grid {key}", values, "needs at least one value")
        g[key] = values
    if seeds > 1 and SEED_KEY in g:
        raise SweepError("--seeds", seeds, f"cannot be combined with --grid {SEED_KEY}: "
                         "give the seeds in the grid, or --seeds N, not both")
    if zip and len({len(v) for v in g.values()}) > 1:
        raise SweepError("--zip", {k: len(v) for k, v in g.items()},
                         "every --grid key needs the same number of values to be paired")
    label = scene.name if isinstance(scene, Scene) else str(scene)
    data = _plain("SCENE", scene_data(scene))
    fixed = [str(s) for s in (set or [])]
    base = load_scene(data, fixed)
    spec = SweepSpec(scene=label, data=data, set=fixed, grid=g, zip=bool(zip), seeds=seeds,
                     engine=engine, np=np, base_seed=base.particles.seed)
    keys = list(g)
    if not keys:
        grid_combos = [{}]
    elif zip:
        grid_combos = [dict(builtins_zip(keys, vals)) for vals in builtins_zip(*g.values())]
    else:
        grid_combos = [dict(builtins_zip(keys, vals)) for vals in itertools.product(*g.values())]
    combos = []
    for c in grid_combos:
        for r in range(seeds):
            combos.append({**c, SEED_KEY: spec.base_seed + r} if seeds > 1 else dict(c))
    for i, (name, combo) in enumerate(builtins_zip(_point_names(spec.keys, combos), combos)):
        overrides = tuple(f"{k}={toml_value(v)}" for k, v in combo.items())
        try:
            sc = load_scene(data, fixed + list(overrides))
        except SceneError as exc:
            raise PointError(name, combo, exc) from None
        spec.points.append(Point(i, name, combo, overrides))
        spec.resolved[name] = tomllib.loads(sc.to_toml())
    return spec


builtins_zip = zip   # ``define`` has a parameter named zip


def _plain(key: str, value):
    """``value`` as it reads back from sweep.toml (tuples become lists, numpy scalars plain
    numbers), so a resumed sweep compares equal to the one that wrote the file."""
    import tomli_w
    try:
        return tomllib.loads(tomli_w.dumps({"v": value}))["v"]
    except (TypeError, ValueError) as exc:
        raise SweepError(key, value, f"must be TOML values (numbers, strings, booleans, "
                         f"lists, tables): {exc}") from None


def load_spec(sweepdir) -> SweepSpec:
    """The sweep defined in ``SWEEPDIR/sweep.toml``, validated again."""
    path = Path(sweepdir) / SWEEP_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{sweepdir} is not a sweep directory (no {SWEEP_FILE})")
    doc = tomllib.loads(path.read_text())
    s = doc["sweep"]
    return define(doc["scene"], dict(s.get("grid", {})), set=s.get("set", []),
                  zip=s.get("zip", False), seeds=s.get("seeds", 1), engine=s["engine"],
                  np=s.get("np", 1))


def _saved_definition(sweepdir: Path) -> dict | None:
    path = sweepdir / SWEEP_FILE
    if not path.is_file():
        return None
    doc = tomllib.loads(path.read_text())
    s = doc.get("sweep", {})
    return {"format": s.get("format"), "scene": doc.get("scene"), "set": s.get("set", []),
            "grid": s.get("grid", {}), "zip": s.get("zip", False), "seeds": s.get("seeds", 1),
            "engine": s.get("engine"), "np": s.get("np", 1)}
