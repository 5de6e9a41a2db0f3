"""The vocabulary the schema is declared in: :class:`Field` (one key: section, name,
converter, default, unit, meaning, when it applies), :class:`Section` (a table of the scene
file), :class:`When` (the condition under which a key applies), :class:`Derived` (a default
computed from the rest of the scene), ``REQUIRED``, :class:`Exclusive` (keys of which at most
one may be given) and :class:`Rule` (a check across keys); ``lookup_attr`` reads a dotted key
of a scene.  The declarations themselves are in :mod:`lammpsgran.scene.schema.table` and
:mod:`lammpsgran.scene.schema.rules`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from lammpsgran.converters import Converter, Derived, fmt  # noqa: F401 (Derived: the dsl's)


class _Required:
    def __repr__(self):
        return "REQUIRED"


REQUIRED = _Required()
_SAME = object()


@dataclass(frozen=True)
class When:
    """A key applies only when the key ``selector`` (dotted) has one of ``values``, or, with
    ``empty=True``, when the selector's value is empty (not given).  ``strict``: giving the key
    where it does not apply is an error; otherwise it is checked, then ignored."""

    selector: str
    values: tuple = ()
    empty: bool = False
    strict: bool = True

    def holds(self, scene: Any) -> bool:
        """Whether the condition is met in ``scene`` (read with :func:`lookup_attr`: the
        selector's section must be built already)."""
        v = lookup_attr(scene, self.selector)
        return (not v) if self.empty else (v in self.values)

    @property
    def doc(self) -> str:
        """The condition as the schema reference words it (Markdown), by the selector's
        last part: ``"shape = box / open"``; with ``empty``, ``"`material` is absent"``."""
        name = self.selector.rsplit(".", 1)[-1]
        if self.empty:
            return f"`{name}` is absent"
        return f"{name} = " + " / ".join(f"{v}" for v in self.values)


@dataclass(frozen=True)
class Field:
    """One scene key.

    ``section``/``name``: where it lives (``"contact"``/``"kn"``; ``""`` is the top level).
    ``check``: its converter (type and allowed values).  ``default``: the value when the key
    is absent, a :class:`Derived`, or :data:`REQUIRED`.  ``unit``: SI unit ("" if none).
    ``doc``: what it means.  ``when``: the conditions under which it applies; keys that do not
    apply are left out of ``scene.toml`` and hold ``unused``.  ``zero``: what a given 0 means
    (``kt = 0`` is 2/7 kn).  ``placeholder``: the dataclass default where ``default`` is derived.
    """

    section: str
    name: str
    check: Converter
    default: Any
    unit: str = ""
    doc: str = ""
    when: tuple[When, ...] = ()
    zero: Derived | None = None
    unused: Any = _SAME
    placeholder: Any = _SAME

    def __post_init__(self):
        object.__setattr__(self, "check", self.check.with_unit(self.unit))
        if self.placeholder is _SAME:
            object.__setattr__(self, "placeholder",
                               None if isinstance(self.default, (Derived, _Required))
                               else self.default)
        if self.unused is _SAME:
            object.__setattr__(self, "unused", self.placeholder)

    @property
    def key(self) -> str:
        """The dotted key, ``section.name`` (``name`` alone at the top level)."""
        return f"{self.section}.{self.name}" if self.section else self.name

    @property
    def required(self) -> bool:
        """Whether the key must be given (its default is :data:`REQUIRED`)."""
        return self.default is REQUIRED

    def applies(self, scene: Any) -> bool:
        """Whether every condition of ``when`` holds in ``scene`` (True without any)."""
        return all(w.holds(scene) for w in self.when)

    def failed_strict(self, scene: Any) -> When | None:
        """The first strict condition of ``when`` that does not hold in ``scene`` (the key
        is then an error to give), or None."""
        return next((w for w in self.when if w.strict and not w.holds(scene)), None)


@dataclass(frozen=True)
class Section:
    """A table of the scene file.  ``kind``: ``"top"`` (the Scene itself), ``"table"`` (a
    Scene attribute holding a dataclass), ``"dict"`` (a sub-table held as a dict),
    ``"sparse"`` (a sub-table held as a dict of the keys given only: overrides) or
    ``"entries"`` (an array of tables, a list of dataclasses)."""

    name: str
    cls_name: str
    doc: str
    kind: str = "table"


@dataclass(frozen=True)
class Exclusive:
    """Keys of one section of which at most one may be given; ``fallback`` is (key, value)
    when none is.  An override of one replaces the others (``--set run.steps=N`` drops the
    scene's ``duration``)."""

    section: str
    names: tuple
    fallback: tuple

    @property
    def doc(self) -> str:
        """The rule for the schema's "Rules across keys" (Markdown): the keys, the
        fallback, and that overriding one replaces the others."""
        keys = ", ".join(f"`{n}`" for n in self.names)
        return (f"`[{self.section}]`: at most one of {keys}; none given means "
                f"`{self.fallback[0]} = {fmt(self.fallback[1])}`. Overriding one replaces the "
                "others.")

    def message(self, given: list[str]) -> str:
        """The error when more than one of the keys is given (``given``: those given, in
        ``names`` order; the error is raised at the second)."""
        if len(self.names) == 2:
            a, b = (f"{self.section}.{n}" for n in self.names)
            return f"give {a} or {b}, not both"
        return (f"give only one of {', '.join(self.names)} (also got {given[0]})")


@dataclass(frozen=True)
class Rule:
    """A check across keys that a single field cannot express; ``fn(scene, raw)`` raises
    :class:`SceneError` (``raw``: the section as given).  Runs once ``section`` is built."""

    section: str
    doc: str
    fn: Callable[[Any, dict], None]


def lookup_attr(obj: Any, dotted: str) -> Any:
    """``lookup_attr(scene, "contact.model")``; dict-valued sections are indexed."""
    for part in dotted.split("."):
        obj = obj[part] if isinstance(obj, dict) else getattr(obj, part)
    return obj
