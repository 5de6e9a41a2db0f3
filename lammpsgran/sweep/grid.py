"""Reading a grid as ``--grid`` gives it: ``parse_grid_item`` (``KEY=VALUES``),
``parse_values`` (a list ``0.1,0.3`` or a range ``START:STOP:COUNT``), ``toml_value`` (a value
written as ``--set`` reads it back), and the labels that name a point's run directory."""

from __future__ import annotations

import math
import re
import tomllib
from typing import Any

from .errors import SweepError


def _split_top(text: str) -> list[str]:
    """Split on commas outside brackets and quotes: ``[0,-9.81],[0,-5]`` -> two items."""
    items, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    items.append("".join(cur))
    return [s.strip() for s in items]


def _toml_scalar(raw: str) -> Any:
    """A value as ``--set`` reads it: TOML, or a bare word taken as a string."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def parse_values(key: str, text: str) -> list:
    """The values of one ``--grid KEY=VALUES``.

    ``0.76,0.78,0.8`` is a list (each item TOML, or a bare word: ``gap,tangent``);
    ``START:STOP:COUNT`` is COUNT evenly spaced values from START to STOP inclusive
    (``0.74:0.82:9``), whole numbers when START, STOP and the spacing are whole.
    """
    text = text.strip()
    parts = text.split(":")
    if len(parts) == 3 and "[" not in text and '"' not in text:
        lo, hi, n = (_toml_scalar(p.strip()) for p in parts)
        if not (_is_number(lo) and _is_number(hi)) or isinstance(n, bool) \
                or not isinstance(n, int) or n < 1:
            raise SweepError(f"--grid {key}", text, "a range is START:STOP:COUNT with numbers "
                             "START, STOP and a whole COUNT >= 1, e.g. 0.74:0.82:9")
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise SweepError(f"--grid {key}", text, "START and STOP must be finite")
        if n == 1:
            return [lo]
        step = (hi - lo) / (n - 1)
        vals = [lo + i * step for i in range(n - 1)] + [hi]
        if all(isinstance(v, int) for v in (lo, hi)) and float(step).is_integer():
            return [int(round(v)) for v in vals]
        # 12 significant digits: 0.74 + 0.01 * 5 is 0.79, not 0.7900000000000001
        return [float(f"{v:.12g}") for v in vals]
    items = _split_top(text)
    if not text or any(not s for s in items):
        raise SweepError(f"--grid {key}", text, "give a list of values, e.g. 0.76,0.78,0.8, "
                         "or a range START:STOP:COUNT, e.g. 0.74:0.82:9")
    return [_toml_scalar(s) for s in items]


def parse_grid_item(item: str) -> tuple[str, list]:
    """``contact.mu=0.1,0.3`` -> ("contact.mu", [0.1, 0.3])."""
    if "=" not in item:
        raise SweepError("--grid", item, "must be KEY=VALUES, e.g. contact.mu=0.1,0.3,0.5 or "
                         "particles.packing_fraction=0.74:0.82:9")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise SweepError("--grid", item, "KEY must be a dotted scene key like contact.mu")
    return key, parse_values(key, text)


def toml_value(value: Any) -> str:
    """A value written as ``--set`` reads it back exactly (floats round-trip)."""
    import tomli_w
    return tomli_w.dumps({"v": value}).split("=", 1)[1].strip()


def _label(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return ",".join(_label(v) for v in value)
    return str(value)


_UNSAFE = re.compile(r"[^A-Za-z0-9._=+,-]+")
