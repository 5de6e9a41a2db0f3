"""Input validation for :mod:`lammpsgran.elastic`, with the scene schema's converters.

Validation happens once, where values enter the package (``Load``, ``solve_disk``, the
force-law helpers, the CLI handlers); every error names the parameter, the value and the
allowed range.  The checks are :mod:`lammpsgran.scene.schema`'s converters (one definition of
"a finite number > 0" for the whole package); :class:`ElasticInputError` is a
:class:`~lammpsgran.errors.SceneError`, so a bad material constant reached through a
scene's ``contact.material`` is refused like any other bad input (exit status 2).
"""

from __future__ import annotations

from lammpsgran import converters as C
from lammpsgran.errors import SceneError, safe_repr


class ElasticInputError(SceneError):
    """An input to the elastic-disk code is out of its allowed range.

    ``parameter`` (also ``key``), ``value`` and ``allowed`` are kept as attributes so a CLI
    can print them; ``detail`` adds context.
    """

    def __init__(self, parameter: str, value, allowed: str, detail: str = ""):
        self.parameter, self.detail = parameter, detail
        super().__init__(parameter, value, allowed)

    def _message(self) -> str:
        msg = f"{self.parameter} = {safe_repr(self.value)} is invalid; allowed: {self.allowed}"
        return msg + (f" ({self.detail})" if self.detail else "")

    def __reduce__(self):
        return (type(self), (self.parameter, self.value, self.allowed, self.detail))


def _check(conv: C.Converter, name: str, value):
    try:
        return conv.convert(value)
    except C.Invalid as exc:
        # "in (0, 1] rad" reads as the range itself after "allowed:"
        allowed = exc.phrase[3:] if exc.phrase.startswith("in ") else exc.phrase
        raise ElasticInputError(name + exc.suffix, exc.value if exc.suffix else value,
                                allowed) from None


def _bound(x: float) -> float | int:
    """Bounds as the elastic messages have always printed them: 1.0 -> 1, 0.5 -> 0.5."""
    return int(x) if float(x).is_integer() and abs(x) < 1e15 else float(x)


def real(name: str, value) -> float:
    """A finite real number (NumPy scalars and 0-d arrays too)."""
    return _check(C.real(coerce=True), name, value)


def positive(name: str, value, unit: str = "") -> float:
    """A finite number > 0."""
    return _check(C.positive_real(coerce=True).with_unit(unit), name, value)


def in_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False,
             unit: str = "") -> float:
    """A finite number in [lo, hi] (either end optionally open)."""
    conv = C.in_range(_bound(lo), _bound(hi), lo_open=lo_open, hi_open=hi_open, coerce=True)
    return _check(conv.with_unit(unit), name, value)


def positive_int(name: str, value, lo: int = 1, hi: int = 1 << 20) -> int:
    """An integer in [lo, hi] (``8.0`` counts as 8)."""
    return _check(C.Integer(lo=lo, hi=hi, integral_floats=True), name, value)


def one_of(name: str, value, options) -> str:
    """One of a fixed set of strings."""
    return _check(C.one_of(*options), name, value)
