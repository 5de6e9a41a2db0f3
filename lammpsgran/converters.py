"""The vocabulary of checked values, for every layer that declares its inputs (after
HOOMD-blue's ``typeconverter``): the scene schema's fields, a contact law's parameters
(:mod:`lammpsgran.laws.params`) and the options of a study.

``fmt`` (a number as a message shows it), :class:`Invalid` (raised inside a converter),
:class:`Converter` and its kinds -- :class:`Real` (``positive_real``, ``nonnegative_real``,
``in_range``, ``real``), :class:`Integer`, :class:`OneOf`, :class:`Registered`,
:class:`Keyword`, :class:`Either`, :class:`Boolean`, :class:`Text`, :class:`Vector2`,
:class:`ListOf`, :class:`Columns` --, :class:`Derived` (a default computed from the rest of
the scene) and ``scene_error``, which turns :class:`Invalid` into a
:class:`~lammpsgran.errors.SceneError` naming the key, the value and what is allowed.
The two converters of sub-tables, ``Table`` and ``TableList``, read the scene's field table
and live beside it (:mod:`lammpsgran.scene.schema.table`).  This module sits in the lowest
layer: it imports only :mod:`lammpsgran.errors`."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace as _dc_replace
from typing import Any, Callable, Iterable

from lammpsgran.errors import SceneError

MAX_TEXT = 200     # characters of a name (a deck comment line); descriptions get 10x


def fmt(x: Any) -> str:
    """A number as a reader wants it in a message: ints exactly, floats by ``repr`` unless very
    large or small (``1e12``, ``2.5e-05`` -> ``2.5e-5``)."""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float) and x != 0 and math.isfinite(x) and not 1e-3 <= abs(x) < 1e4:
        short = repr(x)
        for digits in range(1, 18):   # the shortest mantissa that reads back the same number
            cand = f"{x:.{digits - 1}e}"
            if float(cand) == x:
                m, e = cand.split("e")
                short = f"{m}e{int(e)}"
                break
        return short if len(short) < len(repr(x)) else repr(x)
    return repr(x)


@dataclass(frozen=True)
class Derived:
    """A default computed from the rest of the scene: ``fn(scene) -> value``; ``doc`` says
    how, for the README and ``--help`` (``"2/7 kn, LAMMPS's NULL"``)."""

    fn: Callable[[Any], Any]
    doc: str


class Invalid(Exception):
    """Raised inside a converter: ``phrase`` completes "must be ...", ``suffix`` locates an
    element (``[1]``), ``value`` is the offending element, ``detail`` says what was wrong."""

    def __init__(self, phrase: str, value: Any = None, suffix: str = "", detail: str = "",
                 has_value: bool = False):
        super().__init__(phrase)
        self.phrase, self.value, self.suffix, self.detail = phrase, value, suffix, detail
        self.has_value = has_value


class Converter:
    """Checks one value.  ``convert(value)`` returns the canonical value or raises
    :class:`Invalid`; calling ``conv(key, value)`` raises :class:`SceneError` instead."""

    pytype: Any = Any        # annotation of the dataclass attribute
    type_name: str = "value"  # the README's "type" column
    unit: str = ""

    def convert(self, value: Any) -> Any:  # pragma: no cover - every converter overrides it
        """The canonical value of ``value`` (a float for a real, a tuple for a vector...), or
        :class:`Invalid` saying what passes."""
        raise NotImplementedError

    @property
    def phrase(self) -> str:
        """What passes, completing "must be ..." (units included)."""
        raise NotImplementedError  # pragma: no cover

    def describe(self) -> str:
        """What passes, for the README's "allowed" column (no units: they have a column)."""
        return _dc_replace(self, unit="").phrase if hasattr(self, "__dataclass_fields__") \
            else self.phrase

    def with_unit(self, unit: str) -> "Converter":
        """The same check with ``unit`` in its messages (``"m"``, ``"N/m"``)."""
        return _dc_replace(self, unit=unit) if hasattr(self, "__dataclass_fields__") else self

    def __call__(self, key: str, value: Any) -> Any:
        try:
            return self.convert(value)
        except Invalid as exc:
            raise scene_error(key, value, exc) from None


def scene_error(key: str, value: Any, exc: Invalid) -> SceneError:
    """The :class:`SceneError` for scene key ``key``: the key (with the element's suffix,
    ``particles.diameters[1]``), the offending value and "must be ..."."""
    msg = f"must be {exc.phrase}" + (f" ({exc.detail})" if exc.detail else "")
    bad = exc.value if (exc.suffix or exc.has_value) else value
    return SceneError(f"{key}{exc.suffix}", bad, msg)


def _unit(u: str) -> str:
    return f" {u}" if u else ""


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class Real(Converter):
    """A finite real number in a range.  ``style``: ``"positive"`` (> 0, with an optional
    ``floor``), ``"nonnegative"`` (>= 0) or ``"interval"`` (``in [lo, hi]``).  ``coerce``
    accepts anything ``float()`` takes except text (NumPy 0-d arrays, the elastic API)."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    style: str = "interval"
    floor: float | None = None
    unit: str = ""
    coerce: bool = False

    pytype = float
    type_name = "real"

    @property
    def phrase(self) -> str:
        u = _unit(self.unit)
        if self.style == "positive":
            if self.floor is not None:
                return f"> 0 (from {fmt(self.floor)} to {fmt(self.hi)}{u})"
            return f"> 0 (at most {fmt(self.hi)}{u})" if self.hi is not None else f"> 0{u}"
        if self.style == "nonnegative":
            return f">= 0 (at most {fmt(self.hi)}{u})" if self.hi is not None else f">= 0{u}"
        if self.lo is None and self.hi is None:
            return f"a finite number{u}"
        return f"in {self.interval()}{u}"

    def interval(self) -> str:
        """The accepted range in interval notation, without the unit: ``"(0, 10]"``
        (``positive_real(10)``), ``"[0.001, 10]"`` (with ``floor=1e-3``: a floor is the
        closed lower end), ``"[0, inf]"`` (a missing bound is ``-inf`` or ``inf``)."""
        lo = self.floor if self.floor is not None else self.lo
        lb = "(" if (self.lo_open and self.floor is None) else "["
        rb = ")" if self.hi_open else "]"
        lo_text = "-inf" if lo is None else "0" if lo == 0 else fmt(lo)
        return f"{lb}{lo_text}, {fmt(self.hi) if self.hi is not None else 'inf'}{rb}"

    def describe(self) -> str:
        return self.interval() if (self.lo is not None or self.hi is not None) else "finite"

    def _typed(self) -> str:
        p = self.phrase
        return p if p.startswith("a ") else f"a number {p}"

    def convert(self, value: Any) -> float:
        if isinstance(value, (bool, str, bytes)):
            raise Invalid(self._typed())
        if not _is_number(value):
            if not self.coerce:
                raise Invalid(self._typed())
            try:
                value = float(value)
            except Exception:   # noqa: BLE001 - any object float() refuses
                raise Invalid(self._typed()) from None
        try:
            v = float(value)
        except OverflowError:   # an int beyond the float range
            raise Invalid(self._typed().replace("a number", "a finite number", 1)) from None
        if not math.isfinite(v):
            raise Invalid(self._typed().replace("a number", "a finite number", 1))
        v += 0.0    # -0.0 -> 0.0: equal scenes give byte-identical decks
        lo = self.floor if self.floor is not None else self.lo
        lo_open = self.lo_open and self.floor is None
        if lo is not None and (v < lo or (lo_open and v == lo)):
            raise Invalid(self.phrase)
        if self.style == "positive" and v <= 0:
            raise Invalid(self.phrase)
        if self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)):
            raise Invalid(self.phrase)
        return v


def positive_real(hi: float | None = None, *, floor: float | None = None, coerce=False) -> Real:
    """A number > 0, at most ``hi``; with ``floor``, at least ``floor``."""
    return Real(lo=0.0, hi=hi, lo_open=True, style="positive", floor=floor, coerce=coerce)


def nonnegative_real(hi: float | None = None) -> Real:
    """A real ``>= 0`` (and ``<= hi`` when given)."""
    return Real(lo=0.0, hi=hi, style="nonnegative")


def in_range(lo: float, hi: float, *, lo_open=False, hi_open=False, coerce=False) -> Real:
    """A number in ``[lo, hi]``, either end optionally open."""
    return Real(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, coerce=coerce)


def real(lim: float | None = None, *, coerce=False) -> Real:
    """A finite number, in ``[-lim, lim]`` when ``lim`` is given."""
    return Real(lo=-lim if lim is not None else None, hi=lim, coerce=coerce)


@dataclass(frozen=True)
class Integer(Converter):
    """A whole number in ``[lo, hi]``.  ``integral_floats`` also takes ``8.0`` (elastic API)."""

    lo: int = 0
    hi: int | None = None
    integral_floats: bool = False
    unit: str = ""

    pytype = int
    type_name = "integer"

    @property
    def phrase(self) -> str:
        top = f" (at most {fmt(self.hi)}{_unit(self.unit)})" if self.hi is not None else ""
        return f"a whole number >= {self.lo}{top}"

    def describe(self) -> str:
        return f"[{self.lo}, {fmt(self.hi)}]" if self.hi is not None else f">= {self.lo}"

    def convert(self, value: Any) -> int:
        if isinstance(value, bool):
            raise Invalid(self.phrase)
        if isinstance(value, numbers.Integral):
            v = int(value)
        elif self.integral_floats and _is_number(value) and math.isfinite(float(value)) \
                and float(value).is_integer():
            v = int(value)
        else:
            raise Invalid(self.phrase)
        if v < self.lo or (self.hi is not None and v > self.hi):
            raise Invalid(self.phrase)
        return v


def positive_int(hi: int | None = None) -> Integer:
    """An integer ``>= 1`` (and ``<= hi`` when given)."""
    return Integer(lo=1, hi=hi)


def nonnegative_int(hi: int | None = None) -> Integer:
    """An integer ``>= 0`` (and ``<= hi`` when given)."""
    return Integer(lo=0, hi=hi)


@dataclass(frozen=True)
class OneOf(Converter):
    """One of a fixed set of strings (HOOMD's ``OnlyFrom``)."""

    options: tuple = ()
    unit: str = ""

    pytype = str
    type_name = "string"

    @property
    def phrase(self) -> str:
        return "one of " + ", ".join(repr(o) for o in self.options)

    def describe(self) -> str:
        return ", ".join(f'`"{o}"`' for o in self.options)

    def convert(self, value: Any) -> str:
        if not isinstance(value, str) or value not in self.options:
            raise Invalid(self.phrase)
        return value


def one_of(*options: str) -> OneOf:
    """One of the strings ``options`` (``one_of("box", "annulus", "open")``)."""
    return OneOf(options=tuple(options))


@dataclass(frozen=True)
class Registered(OneOf):
    """One of the names a registry holds *when the value is checked* (``names()``), so a
    name registered later -- an integrator of the user's own -- is allowed too."""

    names: Callable[[], Iterable[str]] = tuple

    @property
    def phrase(self) -> str:
        return "one of " + ", ".join(repr(o) for o in self.names())

    def describe(self) -> str:
        return ", ".join(f'`"{o}"`' for o in self.names())

    def convert(self, value: Any) -> str:
        if not isinstance(value, str) or value not in tuple(self.names()):
            raise Invalid(self.phrase)
        return value


@dataclass(frozen=True)
class Keyword(Converter):
    """Exactly one string, e.g. ``"auto"``."""

    word: str = ""
    unit: str = ""

    pytype = str
    type_name = "string"

    @property
    def phrase(self) -> str:
        return f'"{self.word}"'

    def describe(self) -> str:
        return f'`"{self.word}"`'

    def convert(self, value: Any) -> str:
        if not isinstance(value, str) or value != self.word:
            raise Invalid(self.phrase)
        return value


@dataclass(frozen=True)
class Either(Converter):
    """A string choice or a number: strings go to ``choice``, everything else to ``number``."""

    choice: Converter = field(default_factory=Keyword)
    number: Converter = field(default_factory=Real)
    unit: str = ""

    pytype = Any

    @property
    def type_name(self) -> str:   # type: ignore[override]
        """The README's "type" column: the number's, then "or string" (``"real or string"``)."""
        return f"{self.number.type_name} or string"

    @property
    def phrase(self) -> str:
        num = self.number.with_unit(self.unit)
        text = num._typed() if isinstance(num, Real) else num.phrase   # Integer: "a whole ..."
        return f"{text} or {self.choice.phrase}"

    def describe(self) -> str:
        return f"{self.number.describe()} or {self.choice.describe()}"

    def convert(self, value: Any) -> Any:
        if isinstance(value, str):
            try:
                return self.choice.convert(value)
            except Invalid:
                raise Invalid(self.phrase) from None
        try:
            return self.number.with_unit(self.unit).convert(value)
        except Invalid as exc:
            raise Invalid(f"{exc.phrase} or {self.choice.phrase}") from None


@dataclass(frozen=True)
class Boolean(Converter):
    """``true`` or ``false`` (a TOML boolean; no 0/1 or strings)."""
    unit: str = ""
    pytype = bool
    type_name = "boolean"
    phrase = "true or false"

    def describe(self) -> str:
        return "`true`, `false`"

    def convert(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise Invalid(self.phrase)
        return value


@dataclass(frozen=True)
class Text(Converter):
    """One line of text.  The name and description are written into the deck as ``#``
    comments: a line break would start a LAMMPS command, and a trailing ``&`` would make LAMMPS
    join the next command onto the comment (its line-continuation rule)."""

    nonempty: bool = True
    max_len: int = MAX_TEXT
    unit: str = ""

    pytype = str
    type_name = "string"

    @property
    def phrase(self) -> str:
        return (f"{'a non-empty' if self.nonempty else 'a'} string: one line of at most "
                f"{self.max_len} characters")

    def describe(self) -> str:
        return f"{'non-empty, ' if self.nonempty else ''}one line, <= {self.max_len} characters"

    def convert(self, value: Any) -> str:
        if not isinstance(value, str):
            raise Invalid(self.phrase)
        bad = ("it is empty" if self.nonempty and not value.strip() else
               f"it has {len(value)} characters" if len(value) > self.max_len else
               "it contains a line break or control character"
               if any(ord(c) < 32 or 127 <= ord(c) < 160 or c in "\u2028\u2029"
                      for c in value) else
               "it ends in '&', LAMMPS's line continuation" if value.rstrip().endswith("&")
               else "")
        if not bad:
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                bad = "it is not valid Unicode (a lone surrogate)"
        if bad:
            raise Invalid(self.phrase, detail=bad)
        return value


@dataclass(frozen=True)
class Vector2(Converter):
    """``[x, y]``: two numbers, each checked by ``component``, with ``|v| <= norm``."""

    component: Real = field(default_factory=Real)
    norm: float | None = None
    unit: str = ""

    pytype = tuple
    type_name = "[x, y]"

    @property
    def phrase(self) -> str:
        top = f" with |v| <= {fmt(self.norm)}{_unit(self.unit)}" if self.norm is not None else ""
        return f"a list of two numbers [x, y]{top}"

    def describe(self) -> str:
        return f"two reals, |v| <= {fmt(self.norm)}" if self.norm is not None else "two reals"

    def convert(self, value: Any) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise Invalid(self.phrase)
        out = []
        comp = self.component.with_unit(self.unit)
        for i, v in enumerate(value):
            try:
                out.append(comp.convert(v))
            except Invalid as exc:
                raise Invalid(exc.phrase, v, f"[{i}]") from None
        if self.norm is not None and math.hypot(*out) > self.norm:
            raise Invalid(self.phrase, detail=f"|v| = {fmt(math.hypot(*out))}")
        return (out[0], out[1])


def vector2(component: Real | None = None, norm: float | None = None) -> Vector2:
    """Two reals ``[x, y]``, each checked by ``component`` (default any finite real), the
    length at most ``norm`` when given."""
    return Vector2(component=component or real(), norm=norm)


@dataclass(frozen=True)
class ListOf(Converter):
    """A list of 1 to ``max_len`` items, each checked by ``item`` (errors name ``key[i]``)."""

    item: Converter = field(default_factory=Real)
    max_len: int = 1000
    unit: str = ""

    pytype = list

    @property
    def type_name(self) -> str:   # type: ignore[override]
        """The README's "type" column: ``"list of reals"`` (the item's type, plural)."""
        return f"list of {self.item.type_name}s"

    @property
    def phrase(self) -> str:
        return (f"a non-empty list of at most {self.max_len} numbers "
                f"{self.item.with_unit(self.unit).phrase}")

    def describe(self) -> str:
        return f"1 to {self.max_len} items, each {self.item.describe()}"

    def convert(self, value: Any) -> list:
        if not isinstance(value, (list, tuple)) or not value or len(value) > self.max_len:
            raise Invalid(self.phrase)
        item = self.item.with_unit(self.unit)
        out = []
        for i, v in enumerate(value):
            try:
                out.append(item.convert(v))
            except Invalid as exc:
                raise Invalid(exc.phrase, v, f"[{i}]") from None
        return out


def list_of(item: Converter, max_len: int = 1000) -> ListOf:
    """A list of at most ``max_len`` values, each checked by ``item``."""
    return ListOf(item=item, max_len=max_len)


@dataclass(frozen=True)
class Columns(Converter):
    """``"all"`` or a list of names from ``allowed`` (each at most once)."""

    allowed: tuple = ()
    unit: str = ""

    pytype = Any
    type_name = "list of strings or string"

    @property
    def phrase(self) -> str:
        return '"all" or a list of column names from ' + " ".join(self.allowed)

    def describe(self) -> str:
        return '`"all"` or a list from ' + ", ".join(f"`{c}`" for c in self.allowed)

    def convert(self, value: Any) -> Any:
        if value == "all":
            return "all"
        if not isinstance(value, (list, tuple)) or not value or len(value) > len(self.allowed):
            raise Invalid(self.phrase)
        for i, c in enumerate(value):
            if not isinstance(c, str) or c not in self.allowed:
                raise Invalid(f"a column name from {' '.join(self.allowed)}", c, f"[{i}]")
        if len(set(value)) != len(value):
            raise Invalid("each column at most once")
        return list(value)


@dataclass(frozen=True)
class Table(Converter):
    """A sub-table whose keys are the fields of ``section`` (kept as a dict of checked values;
    the scene schema checks each key with its field).
    ``optional``: absent means "not used" (empty dict, left out of ``scene.toml``)."""

    section: str = ""
    optional: bool = False
    unit: str = ""

    pytype = dict
    type_name = "table"
    phrase = "a table"

    def describe(self) -> str:
        return f"keys of `[{self.section}]`"

    def convert(self, value: Any) -> dict:
        if not isinstance(value, dict):
            raise Invalid(self.phrase)
        return value
