"""The schema's building blocks: the value kinds, the checks (each a one-line requirement for
docs/parameters.md), one key's Param, and the error a bad value raises."""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, Mapping

#: Wheel order of every array of four (core/include/forceguide/types.hpp).
WHEEL_NAMES = ("front-left", "rear-left", "rear-right", "front-right")
#: Capacity of the core's push-intent path (kMaxPathPoints in push_intent.hpp).
MAX_PATH_POINTS = 128


class ConfigError(ValueError):
    """An invalid configuration file or value; the message names the file and section.key."""


class _Invalid(Exception):
    """Raised by a converter or a check with the reason only; the caller adds section.key."""


# --------------------------------------------------------------------------------------------
# Value kinds: convert a TOML value into the stored Python value or raise _Invalid.


def _describe(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(f"expected a number, got {_describe(value)}")
    if not math.isfinite(value):
        raise _Invalid(f"must be finite, got {value!r}")
    return float(value)


def _four_numbers(value: Any) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise _Invalid(f"expected a list of 4 numbers (one per wheel), got {_describe(value)}")
    if len(value) != 4:
        raise _Invalid(f"expected a list of 4 numbers (one per wheel), got {len(value)}")
    return tuple(_number(v) for v in value)


def _four_signs(value: Any) -> tuple[int, ...]:
    numbers = _four_numbers(value)
    if any(v not in (-1.0, 1.0) for v in numbers):
        raise _Invalid(f"each entry must be +1 or -1, got {format_value(numbers)}")
    return tuple(int(v) for v in numbers)


def _number_or_four(value: Any) -> tuple[float, ...]:
    if isinstance(value, list):
        return _four_numbers(value)
    return (_number(value),) * 4


def _integer(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Invalid(f"expected a whole number, got {_describe(value)}")
    return int(value)


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Invalid(f"expected true or false, got {_describe(value)}")
    return value


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise _Invalid(f"expected a string, got {_describe(value)}")
    return value


KINDS: Mapping[str, Callable[[Any], Any]] = MappingProxyType({
    "number": _number,
    "4 numbers": _four_numbers,
    "4 signs": _four_signs,
    "number or 4 numbers": _number_or_four,
    "integer": _integer,
    "boolean": _boolean,
    "string": _text,
})


# --------------------------------------------------------------------------------------------
# Checks on converted values: return None or raise _Invalid. Lists are checked element-wise.


def _require(value: Any, ok: Callable[[float], bool], requirement: str) -> None:
    """Raise _Invalid("must be <requirement>, got ...") unless every entry satisfies ok."""
    entries = value if isinstance(value, tuple) else (value,)
    bad = [(i, v) for i, v in enumerate(entries) if not ok(v)]
    if not bad:
        return
    if len(set(entries)) == 1:
        got = format_value(entries[0])
    else:
        got = ", ".join(f"{format_value(v)} for wheel {i} ({WHEEL_NAMES[i]})" for i, v in bad)
    raise _Invalid(f"must be {requirement}, got {got}")


def _check(requirement: str, ok: Callable[[float], bool],
           bounds: tuple[float, float] | None = None) -> Callable[[Any], None]:
    """A check; ``bounds``: the closed interval [low, high] of the values it accepts (an open
    end as the nearest double inside), what a ROS parameter's range shows (ros/params.py); by
    default read from a requirement that ends "in [a, b]", "in (a, b]", ... (None otherwise)."""
    def check(value: Any) -> None:
        _require(value, ok, requirement)
    check.__doc__ = requirement
    check.bounds = bounds if bounds is not None else _interval(requirement)  # type: ignore[attr-defined]
    return check


_INTERVAL = re.compile(r"in ([\[(])\s*([-+0-9.e]+)\s*,\s*([-+0-9.e]+)\s*([\])])$")


def _interval(requirement: str) -> tuple[float, float] | None:
    m = _INTERVAL.search(requirement)
    if m is None:
        return None
    low, high = float(m.group(2)), float(m.group(3))
    return (low if m.group(1) == "[" else _above(low), high if m.group(4) == "]" else math.nextafter(high, -math.inf))


def _above(x: float) -> float:
    return math.nextafter(x, math.inf)


positive = _check("> 0", lambda v: v > 0, (_above(0.0), math.inf))
non_negative = _check(">= 0", lambda v: v >= 0, (0.0, math.inf))
inside_unit_interval = _check("inside (0, 1)", lambda v: 0 < v < 1, (_above(0.0), math.nextafter(1.0, 0.0)))


def half_open(low: float, high: float) -> Callable[[Any], None]:
    return _check(f"inside ({low:g}, {high:g}]", lambda v: low < v <= high, (_above(low), high))


def between(low: float, high: float) -> Callable[[Any], None]:
    return _check(f"inside [{low:g}, {high:g}]", lambda v: low <= v <= high, (low, high))


def signs(value: Any) -> None:
    """each +1 or -1"""  # enforced by the "4 signs" kind; here for the docs


def frame_name(value: Any) -> None:
    """a ROS frame id: letters, digits, '_' and '/', not empty"""
    if not value or not all(c.isalnum() or c in "_/" for c in value):
        raise _Invalid(f"must be a ROS frame id (letters, digits, '_', '/'), got {value!r}")


def namespace(value: Any) -> None:
    """empty (the root) or a ROS namespace: '/'-separated names of letters, digits and '_', each
    not starting with a digit"""
    names = value[1:].split("/") if value.startswith("/") else [None]
    if value and not all(n and (n[0].isalpha() or n[0] == "_") and all(c.isalnum() or c == "_" for c in n)
                         for n in names):
        raise _Invalid(f"must be empty or a ROS namespace such as '/walker1', got {value!r}")


def one_of(*choices: str) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        if value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise _Invalid(f"must be one of {', '.join(map(repr, choices))}, got {value!r}{tip}")
    check.__doc__ = "one of " + ", ".join(choices)
    return check


def anything(value: Any) -> None:
    """finite"""


# --------------------------------------------------------------------------------------------
# The schema.


@dataclass(frozen=True)
class Param:
    """One configuration key: its default, unit, provenance and validation.

    ``core`` names the field of the core's parameter struct it fills (None: not passed to the
    core) and ``to_core`` converts the user value (e.g. degrees to radians).
    """

    section: str
    key: str
    default: Any
    unit: str
    source: str  # "table 4.2", "table 4.2, corrected", "thesis 4.5.1" or "chosen"
    reason: str
    kind: str = "number"
    check: Callable[[Any], None] = anything
    core: str | None = None
    to_core: Callable[[Any], Any] = lambda v: v

    @property
    def name(self) -> str:
        return f"{self.section}.{self.key}"


def _p(section: str, key: str, default: Any, unit: str, source: str, reason: str, **kw: Any) -> Param:
    core = kw.pop("core", key)
    return Param(section, key, default, unit, source, reason, core=core, **kw)


_RAD = math.radians


def _filter_kind(name: str):
    """The core's FilterKind for "chebyshev1" or "butterworth"."""
    from forceguide import _core

    return {"chebyshev1": _core.FilterKind.CHEBYSHEV1,
            "butterworth": _core.FilterKind.BUTTERWORTH}[name]


_T42 = "table 4.2"


def format_value(value: Any) -> str:
    """A value as the docs and messages show it (floats to 6 significant digits)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.1f}" if value.is_integer() and abs(value) < 1e6 else f"{value:.6g}"
    if isinstance(value, str):
        return f'"{value}"'
    return str(value)
