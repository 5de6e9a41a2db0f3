"""Scenes: the dataclasses, TOML loading, ``--set`` overrides, typed :func:`replace` and
validation, all driven by the field table of :mod:`lammpsgran.scene.schema`.

This is the one place input is checked.  Every problem raises :class:`SceneError`, whose
message names the key, the value and what is allowed; the command line turns it into exit
status 2 before any simulation starts.  :func:`load_scene` has no other failure mode.

Units are SI (m, kg, s).  Disks are 2D with a thickness: ``mass = density * pi r^2 * thickness``.
The README's schema section (generated from the table) lists every key.

The section dataclasses (:class:`Domain`, :class:`Walls`, :class:`Particles`,
:class:`Particle`, :class:`Contact`, :class:`Run`) and :class:`Scene` are made from the table,
so a key is declared once; their methods live in the ``_*Methods`` classes below.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from lammpsgran.errors import SceneError
from lammpsgran.scene import schema as S
from lammpsgran.scene.schema.limits import SPACINGS


# ---------------------------------------------------------------------------- methods
class _DomainMethods:
    @property
    def area(self) -> float:
        """Interior area [m^2]."""
        if self.shape == "annulus":
            return math.pi * (self.outer_radius**2 - self.inner_radius**2)
        return self.width * self.height


class _WallsMethods:
    @property
    def spacing_ratio(self) -> float:
        """Centre distance of neighbouring wall disks over their diameter."""
        return SPACINGS[self.spacing] if isinstance(self.spacing, str) else float(self.spacing)


class _ParticlesMethods:
    def mass_of(self, diameter: float) -> float:
        """Mass [kg] of a disk of ``diameter`` [m]: density * pi r^2 * thickness."""
        return self.density * math.pi * (0.5 * diameter) ** 2 * self.thickness


class _ParticleMethods:
    pass


class _ContactMethods:
    pass


class _RunMethods:
    pass


class _SceneMethods:
    @property
    def mean_diameter(self) -> float:
        """Number-weighted mean diameter [m] of the free disks (of the list, if given)."""
        p = self.particles
        if p.list:
            ds = [q.diameter for q in p.list]
            return sum(ds) / len(ds)
        return sum(d * f for d, f in zip(p.diameters, p.fractions))

    @property
    def wall_diameter(self) -> float:
        return self.walls.diameter or self.mean_diameter

    @property
    def gravity(self) -> tuple[float, float]:
        return tuple(self.run.gravity)

    def to_dict(self) -> dict:
        """The resolved scene: every default filled in, keys that do not apply left out, so
        that it loads back to the same scene."""
        return _dump_scene(self)

    def to_toml(self) -> str:
        import tomli_w
        return tomli_w.dumps(self.to_dict())

    def replace(self, changes: Mapping[str, Any] | None = None, /, **kw) -> "Scene":
        """A new validated scene with dotted keys changed: see :func:`replace`."""
        return replace(self, changes, **kw)


_METHODS = {"Scene": _SceneMethods, "Domain": _DomainMethods, "Walls": _WallsMethods,
            "Particles": _ParticlesMethods, "Particle": _ParticleMethods,
            "Contact": _ContactMethods, "Run": _RunMethods}


# ---------------------------------------------------------------------------- dataclasses
def _attr(f: S.Field):
    if f.required:
        return dataclasses.field()
    v = f.placeholder
    if isinstance(v, (list, dict)):
        return dataclasses.field(default_factory=lambda v=v: copy.deepcopy(v))
    return dataclasses.field(default=v)


def _docstring(sec: S.Section) -> str:
    """The class's docstring from the table: the section's doc and one attribute per key
    (type, unit, meaning: the schema reference page, docs/reference/scene-schema.md, has
    their defaults and allowed values)."""
    def rst(text: str) -> str:   # the table's markdown `code` as reST ``code``
        return re.sub(r"(?<!`)`([^`]+)`(?!`)", r"``\1``", text)

    lines = [rst(sec.doc), "", "Every key is an attribute (SI units)."]
    if not sec.name:
        lines += ["", "Made by :func:`load_scene` (a built-in name, a TOML path, a dict, with "
                  "``--set``-style overrides), validated on construction; a changed copy "
                  "comes from ``scene.replace({\"contact.mu\": 0.5})`` (:func:`replace`); "
                  ":func:`lammpsgran.plan.make_plan` resolves it into what an engine runs.",
                  "", "Examples", "--------",
                  ">>> from lammpsgran import load_scene",
                  ">>> scene = load_scene(\"box\", [\"contact.mu=0.5\"])",
                  ">>> scene.contact.mu, scene.domain.shape",
                  "(0.5, 'box')",
                  ">>> scene.replace({\"contact.mu\": 0.1}).contact.mu",
                  "0.1"]
    lines += ["", "Attributes", "----------"]
    for f in S.fields_of(sec.name):
        unit = f", [{f.unit}]" if f.unit else ""
        lines += [f.name, f"    {rst(f.doc)} ({f.check.type_name}{unit})"]
    return "\n".join(lines)


def _make(sec: S.Section, extra: list | None = None):
    fields = [(f.name, f.check.pytype, _attr(f)) for f in S.fields_of(sec.name)]
    fields.sort(key=lambda t: t[2].default is dataclasses.MISSING
                and t[2].default_factory is dataclasses.MISSING, reverse=True)
    cls = dataclasses.make_dataclass(sec.cls_name, fields + (extra or []),
                                     bases=(_METHODS[sec.cls_name],),
                                     namespace={"__doc__": _docstring(sec)})
    cls.__module__ = __name__   # picklable: the class is this module's attribute
    return cls


Domain = _make(S.section_of("domain"))
Walls = _make(S.section_of("walls"))
Particle = _make(S.section_of("particles.list"))
Particles = _make(S.section_of("particles"))
Contact = _make(S.section_of("contact"))
Run = _make(S.section_of("run"))
_CLASSES = {"domain": Domain, "walls": Walls, "particles": Particles, "particles.list": Particle,
            "contact": Contact, "run": Run}


def _rebuild_contact(_cls=None) -> None:
    """A law registered after import may bring parameters no other law has: the Contact
    dataclass (whose attributes are every law's parameters) is made again with them."""
    global Contact
    names = {f.name for f in S.fields_of("contact")}
    if names != {f.name for f in dataclasses.fields(Contact)}:
        Contact = _CLASSES["contact"] = _make(S.section_of("contact"))


from lammpsgran.laws import LISTENERS as _LAW_LISTENERS  # noqa: E402
_LAW_LISTENERS.append(_rebuild_contact)

Scene = _make(S.section_of(""), [
    (sec.name, _CLASSES[sec.name], dataclasses.field(default_factory=_CLASSES[sec.name]))
    for sec in S.top_sections()])


# ---------------------------------------------------------------------------- building
def _check_table(section: str, value: Any, prefix: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(prefix.rstrip(".") or "SCENE", value, "must be a table")
    allowed = S.allowed_keys(section)
    for k in value:
        if k not in allowed:
            raise S.unknown_key(section, k, value[k], prefix)
    return value


def _build_order(section: str) -> list[S.Field]:
    """Table order, except that keys others depend on (selectors) come first."""
    fields = S.fields_of(section)
    selectors = {w.selector for f in fields for w in f.when}
    first = [f for f in fields if f.key in selectors]
    return first + [f for f in fields if f.key not in selectors]


def _not_used(f: S.Field, when: S.When, scene, section: str, key: str, value: Any) -> SceneError:
    sel = when.selector.rsplit(".", 1)[-1]
    takes = [g.name for g in S.fields_of(section)
             if g.when and g.failed_strict(scene) is None and g.key != when.selector]
    return SceneError(key, value, f"not used by {sel} = {S.lookup_attr(scene, when.selector)!r}"
                      f" (it takes {', '.join(takes)})")


def _default(f: S.Field, key: str, scene) -> Any:
    if f.required:
        names = [g.name for g in S.fields_of(f.section) if g.required]
        more = f" (give {', '.join(names)})" if len(names) > 1 else ""
        raise SceneError(key, None, "is required" + more)
    if isinstance(f.default, S.Derived):
        return f.default.fn(scene)
    if isinstance(f.check, S.Table) and not f.check.optional:   # a table of defaults
        return _convert(f, key, copy.deepcopy(f.default), scene)
    return copy.deepcopy(f.default)


def _convert(f: S.Field, key: str, value: Any, scene) -> Any:
    v = f.check(key, value)
    if isinstance(f.check, S.Table):
        out: dict = {}
        _fill(f.check.section, _check_table(f.check.section, v, key + "."), out, scene, key + ".")
        return out
    if isinstance(f.check, S.TableList):
        entries = []
        cls = _CLASSES[f.check.section]
        required = {g.name: 0.0 for g in S.fields_of(f.check.section) if g.required}
        for i, entry in enumerate(v):
            where = f"{key}[{i}]."
            obj = cls(**required)
            _fill(f.check.section, _check_table(f.check.section, entry, where), obj, scene, where)
            entries.append(obj)
        return entries
    return v


def _fill(section: str, raw: dict, obj: Any, scene, prefix: str) -> None:
    """Check ``raw`` (one section as given) field by field into ``obj``, then the section's
    rules.  ``scene`` is the scene being built (earlier sections are complete)."""
    put = obj.__setitem__ if isinstance(obj, dict) else (lambda k, v: setattr(obj, k, v))
    group = S.exclusive_of(section)
    chosen = None
    if group:
        given = [n for n in group.names if n in raw]
        if len(given) > 1:
            raise SceneError(prefix + given[1], raw[given[1]], group.message(given))
        chosen = given[0] if given else None
    sparse = getattr(S.section_of(section), "kind", "") == "sparse"
    for f in _build_order(section):
        key = prefix + f.name
        present = f.name in raw
        if sparse and not present:      # overrides: a key not given is not there
            continue
        if group and f.name in group.names:
            if f.name == chosen:
                value = _convert(f, key, raw[f.name], scene)
            elif chosen is None and f.name == group.fallback[0]:
                value = group.fallback[1]
            else:
                value = copy.deepcopy(f.unused)
            put(f.name, value)
            continue
        strict = f.failed_strict(scene)
        if strict is not None:           # does not apply: an error to give it
            if present:
                raise _not_used(f, strict, scene, section, key, raw[f.name])
            value = copy.deepcopy(f.unused)
        elif f.applies(scene):
            value = _convert(f, key, raw[f.name], scene) if present else _default(f, key, scene)
        else:                            # superseded (walls of an open domain, kn beside a
            if present:                  # material): checked, then as if not given
                _convert(f, key, raw[f.name], scene)
            value = _default(f, key, scene)
        if f.zero is not None and strict is None and not isinstance(value, bool) and value == 0:
            value = f.zero.fn(scene)
        put(f.name, value)
    for rule in S.rules_of(section):
        rule.fn(scene, raw)


def scene_from_dict(data: dict) -> Scene:
    """Validate a scene given as nested dicts (parsed TOML) and fill in defaults."""
    raw = _check_table("", data, "")
    s = Scene()
    _fill("", raw, s, s, "")
    for name in S.BUILD_ORDER:
        obj = _CLASSES[name]()
        setattr(s, name, obj)
        _fill(name, _check_table(name, raw.get(name, {}), name + "."), obj, s, name + ".")
    s.__dict__["_source"] = raw     # for replace(): re-validated from the input as given
    return s


def upgrade_scene_data(data: dict, version: int) -> dict:
    """A run directory's ``scene.toml`` (as dicts) in today's schema; ``version``: its
    manifest's (:data:`lammpsgran.rundir.manifest.VERSION`).

    Version 0 (lammpsgran 0.1) wrote the parameters of every law under ``[contact]`` (a
    ciamarra scene's ``kt``, a hooke scene's ``epsilon``); today a key the law does not take
    is an error, so those are dropped here: they never reached the law."""
    if version >= 1 or not isinstance(data.get("contact"), dict):
        return data
    from lammpsgran.laws import REGISTRY
    contact = dict(data["contact"])
    cls = REGISTRY.get(contact.get("model"))
    if cls is not None:
        takes = {p.name for p in cls.parameters} | {"model"}
        contact = {k: v for k, v in contact.items() if k in takes}
    return {**data, "contact": contact}


# ---------------------------------------------------------------------------- writing back
def _chosen(group: S.Exclusive | None, obj: Any) -> str | None:
    if group is None:
        return None
    get = obj.get if isinstance(obj, dict) else (lambda k: getattr(obj, k))
    for name in reversed(group.names):    # list > packing_fraction > count; duration > steps
        f = S.field_of(f"{group.section}.{name}")
        if get(name) != f.unused:
            return name
    return group.fallback[0]


def _plain(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def _dump(section: str, obj: Any, scene) -> dict:
    get = obj.get if isinstance(obj, dict) else (lambda k: getattr(obj, k))
    group = S.exclusive_of(section)
    chosen = _chosen(group, obj)
    out = {}
    sparse = getattr(S.section_of(section), "kind", "") == "sparse"
    for f in S.fields_of(section):
        if not f.applies(scene) or (group and f.name in group.names and f.name != chosen):
            continue
        if sparse and f.name not in obj:
            continue
        v = get(f.name)
        if isinstance(f.check, S.Table):
            if f.check.optional and not v:
                continue
            v = _dump(f.check.section, v, scene)
        elif isinstance(f.check, S.TableList):
            v = [_dump(f.check.section, e, scene) for e in v]
        else:
            v = _plain(v)
        out[f.name] = v
    return out


def _dump_scene(scene) -> dict:
    d = _dump("", scene, scene)
    for sec in S.top_sections():
        d[sec.name] = _dump(sec.name, getattr(scene, sec.name), scene)
    return d


# ---------------------------------------------------------------------------- loading
def builtin_names() -> list[str]:
    files = resources.files("lammpsgran.scene") / "builtin"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    if not isinstance(name, str) or name not in builtin_names():   # no path tricks: a name
        raise SceneError("SCENE", name, "no such built-in scene or file; built-in scenes: "
                         + ", ".join(builtin_names()))
    return (resources.files("lammpsgran.scene") / "builtin" / f"{name}.toml").read_text()


def _toml_value(raw: str) -> Any:
    return tomllib.loads(f"v = {raw}")["v"]


def parse_override(item: str) -> tuple[list[str], Any]:
    """``contact.mu=0.5`` -> (["contact", "mu"], 0.5).  Values are TOML (``[0,-9.81]``,
    ``"gap"``); a bare word that is not TOML is taken as a string (``walls.spacing=gap``)."""
    if not isinstance(item, str):
        raise SceneError("--set", item, "must be a string KEY=VALUE, e.g. contact.mu=0.5")
    if "=" not in item:
        raise SceneError("--set", item, "must be KEY=VALUE, e.g. contact.mu=0.5")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise SceneError("--set", item, "must be KEY=VALUE with a dotted key like run.steps")
    try:
        value = _toml_value(raw.strip())
    except RecursionError:
        raise SceneError(key, raw.strip(), "is nested too deeply") from None
    except ValueError:   # TOMLDecodeError, or an integer too long to convert
        value = raw.strip()
    return key.split("."), value


def _switch_law(contact: dict, model: Any) -> None:
    """``contact.model`` set to another law: the scene's values of the parameters that law
    takes stay, the others go (a hooke scene's ``gamma_n`` means nothing to hertz-mindlin),
    so ``--set contact.model=X`` gives X with its defaults for what the scene did not say."""
    from lammpsgran.laws import REGISTRY
    cls = REGISTRY.get(model) if isinstance(model, str) else None
    if cls is None or contact.get("model") == model:
        return
    takes = {p.name for p in cls.parameters}
    for k in [k for k in contact if k != "model" and k not in takes]:
        del contact[k]


def _assign(data: dict, path: list[str], value: Any) -> None:
    """Set a dotted key in parsed scene data.  Setting one of an :class:`~.schema.Exclusive`
    group's keys drops the others (``run.steps`` replaces the scene's ``run.duration``);
    setting ``contact.model`` to another law drops the keys it does not take
    (:func:`_switch_law`)."""
    if path == ["contact", "model"] and isinstance(data.get("contact"), dict):
        _switch_law(data["contact"], value)
    if len(path) == 2:
        group = S.exclusive_of(path[0])
        if group and path[1] in group.names and isinstance(data.get(path[0]), dict):
            for k in group.names:
                if k != path[1]:
                    data[path[0]].pop(k, None)
    node = data
    for part in path[:-1]:
        nxt = node.setdefault(part, {})
        if not isinstance(nxt, dict):
            raise SceneError(".".join(path), value, f"{part} is not a table")
        node = nxt
    node[path[-1]] = value


def _override_list(overrides: Any) -> list:
    if overrides is None:
        return []
    if isinstance(overrides, (str, bytes, dict)) or not hasattr(overrides, "__iter__"):
        raise SceneError("--set", overrides, "must be a list of KEY=VALUE strings")
    return list(overrides)


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply dotted ``KEY=VALUE`` overrides to a parsed scene.  ``run.steps`` replaces the
    scene's ``run.duration`` (and back); ``particles.count``, ``packing_fraction`` and
    ``list`` replace each other likewise."""
    if not isinstance(data, dict):
        raise SceneError("SCENE", data, "must be a table")
    for item in _override_list(overrides):
        path, value = parse_override(item)
        _assign(data, path, value)
    return data


def _replay_data(scene: Scene) -> dict:
    """The input a Scene was validated from (so that derived defaults, such as kt = 2/7 kn,
    follow a change), or its resolved dict if it was built or changed by hand since."""
    src = scene.__dict__.get("_source")
    if src is not None:
        try:
            if scene_from_dict(copy.deepcopy(src)) == scene:
                return copy.deepcopy(src)
        except Exception:   # noqa: BLE001 - edited by hand into anything: use what it holds
            pass
    try:
        return _dump_scene(scene)
    except (AttributeError, TypeError, KeyError, IndexError, ValueError, RecursionError) as exc:
        raise SceneError("SCENE", type(scene).__name__, "is a Scene edited into something that "
                         f"is not a scene ({type(exc).__name__}: {exc})") from None


def scene_data(scene: str | Path | dict | Scene) -> dict:
    """The scene as nested dicts, not yet validated: parsed TOML of a built-in name or a path,
    a copy of a dict, or a Scene's data (safe to modify)."""
    if isinstance(scene, Scene):
        return _replay_data(scene)
    if isinstance(scene, dict):
        try:
            return copy.deepcopy(scene)
        except RecursionError:
            raise SceneError("SCENE", "<dict>", "is nested too deeply") from None
        except Exception as exc:   # noqa: BLE001 - objects deepcopy refuses
            raise SceneError("SCENE", "<dict>", f"cannot be copied ({type(exc).__name__}); "
                             "give plain TOML values") from None
    if not isinstance(scene, (str, Path)):
        raise SceneError("SCENE", scene, "must be a built-in scene name, a .toml path, a "
                         "dict or a Scene")
    try:
        path = Path(scene)
        is_path = path.suffix == ".toml" or path.exists()
        if is_path and not path.is_file():
            raise SceneError("SCENE", str(scene), "file not found; give a built-in scene "
                             "name (" + ", ".join(builtin_names()) + ") or a .toml path")
        text = path.read_text(encoding="utf-8") if is_path else builtin_text(str(scene))
    except SceneError:
        raise
    except UnicodeDecodeError:
        raise SceneError("SCENE", str(scene), "is not UTF-8 text") from None
    except (OSError, ValueError) as exc:
        raise SceneError("SCENE", str(scene), f"cannot be read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError("SCENE", str(scene), f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise SceneError("SCENE", str(scene), "is not valid TOML: nested too deeply") from None
    except ValueError as exc:   # e.g. an integer literal beyond Python's digit limit
        raise SceneError("SCENE", str(scene), f"is not valid TOML: {exc}") from None


def load_scene(scene: str | Path | dict | Scene, overrides: list[str] | None = None) -> Scene:
    """A validated :class:`Scene` from a built-in name, a TOML path, a dict or a Scene, with
    ``--set``-style overrides applied.  Raises :class:`SceneError` and nothing else."""
    return scene_from_dict(apply_overrides(scene_data(scene), overrides))


# ---------------------------------------------------------------------------- replace
def _python(value: Any) -> Any:
    """Plain TOML-like data from Python values: dataclasses (a Particle) become dicts."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        # fields left at their dataclass default count as not given, so that derived
        # defaults (a Particle's diameter) are derived again
        return {f.name: _python(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.default is dataclasses.MISSING or getattr(value, f.name) != f.default}
    if isinstance(value, (list, tuple)):
        return [_python(v) for v in value]
    if isinstance(value, dict):
        return {k: _python(v) for k, v in value.items()}
    return value


def replace(scene: Scene, changes: Mapping[str, Any] | None = None, /, **kw) -> Scene:
    """A new validated Scene with dotted keys set to Python values::

        replace(scene, {"contact.mu": 0.5, "run.dt": 1e-5})
        replace(scene, **{"run.duration": 0.2})        # replaces the scene's run.steps
        scene.replace(contact={"model": "lennard-jones", "epsilon": 1e-4})   # a whole section

    Values are checked by the same converters as a scene file (``run.steps`` must be an int,
    ``run.gravity`` two numbers); a key outside the schema is a :class:`SceneError`.  Keys that
    exclude each other replace each other, as with ``--set``; defaults derived from other keys
    (``kt = 2/7 kn``, ``sigma`` = the mean diameter) follow the change when they were derived.
    """
    changes = {**dict(changes or {}), **kw}
    data = _replay_data(scene)
    for key, value in changes.items():
        if not isinstance(key, str) or not S.known_key(key):
            raise SceneError(str(key), value, "unknown key; give a dotted key of the schema, "
                             "e.g. contact.mu, run.dt, or a section name")
        _assign(data, key.split("."), _python(value))
    return scene_from_dict(data)
