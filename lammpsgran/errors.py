"""The one base class of invalid input: :class:`InputError` (``key``, ``value``, ``allowed``).

Every error that means "the user asked for something that cannot be" derives from it -- a
bad scene key (:class:`~lammpsgran.errors.SceneError`), a bad sweep grid, an
analysis parameter out of range, a run directory that cannot be used, an unknown integrator
-- so the command line turns them all into exit status 2 with one ``except`` and the message
always names the key, the value and what is allowed.  The lowest layer: it imports nothing of
the package.
"""

from __future__ import annotations

import reprlib
from typing import Any


class _Repr(reprlib.Repr):
    def repr_dict(self, x, level):   # keys in the order given, as the user wrote them
        if not x:
            return "{}"
        if level <= 0:
            return "{...}"
        items = [f"{self.repr1(k, level - 1)}: {self.repr1(x[k], level - 1)}"
                 for k in list(x)[:self.maxdict]]
        return "{" + ", ".join(items) + (", ..." if len(x) > self.maxdict else "") + "}"


_REPR = _Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 4, 120, 120
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 12


def safe_repr(value: Any) -> str:
    """``repr`` that cannot fail or flood a message: deep nesting, huge ints and long strings
    are abbreviated (a fuzzed ``--set`` value must still give a one-line error)."""
    try:
        return _REPR.repr(value)
    except Exception:   # noqa: BLE001 - e.g. an int beyond Python's 4300-digit str limit
        if isinstance(value, int):
            return f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
        return f"<{type(value).__name__}>"


class InputError(ValueError):
    """Invalid input: ``key`` names what was given (a dotted scene key, an option such as
    ``--np``, a parameter), ``value`` the offending value and ``allowed`` what would be
    accepted.  The command line turns it into exit status 2."""

    def __init__(self, key: str, value: Any, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(self._message())

    def _message(self) -> str:
        key = self.key if isinstance(self.key, str) and self.key.isprintable() and self.key \
            else safe_repr(self.key)    # a fuzzed key with a line break stays one line
        return f"{key} = {safe_repr(self.value)}: {self.allowed}"

    def __reduce__(self):   # picklable across processes (dask, multiprocessing)
        return (type(self), (self.key, self.value, self.allowed))


class MessageInputError(InputError):
    """Invalid input whose whole message is written by the caller (it already names the key
    and the value, e.g. ``--out = 'x': is a file``)."""

    def __init__(self, message: str, key: str | None = None, value: Any = None):
        self.message = message
        super().__init__(key, value, message)

    def _message(self) -> str:
        return self.message

    def __reduce__(self):
        return (type(self), (self.message, self.key, self.value))


class SceneError(InputError):
    """Invalid scene input: ``key`` is the dotted key, ``value`` the offending value and
    ``allowed`` what would be accepted.  The command line turns it into exit status 2.
    Raised by every check of the scene schema and of a contact law's parameters (both below
    the scene layer: :mod:`lammpsgran.converters`)."""
