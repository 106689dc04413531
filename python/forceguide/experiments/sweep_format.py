"""How a sweep's report writes its axes, metrics and numbers: the thesis's symbols, units, the
cells of its tables."""
from __future__ import annotations

import math
import re
from typing import Any, Iterable, Sequence

import numpy as np

from .sweep_stats import METRICS, Results, is_rate

#: thesis symbols of the configuration keys a sweep is likely to vary
_SYMBOLS = {"motion_assistance.m_ttf": "M_TTF", "motion_assistance.j_rtf": "J_RTF",
            "motion_assistance.d_ttf": "D_TTF", "motion_assistance.d_rtf": "D_RTF",
            "local_planner.c_speed": "C_speed"}
#: units of the scenario options, the simulated people's fields (forceguide.sim.people) and
#: other axes that are not configuration keys (those take their unit from forceguide.config)
_AXIS_UNITS = {"layout": "-", "force": "N", "torque": "N m",  # corridor / step scenario options
               "person.force": "N", "person.force_spread": "-",
               "person.yaw_torque_rms": "N m", "person.yaw_torque_tau": "s",
               "person.push_offset_y": "m", "person.reaction_delay": "s", "person.speed": "m/s",
               "person.smoothing": "s", "person.max_force": "N", "person.max_torque": "N m",
               "person.tremor_force": "N", "person.tremor_torque": "N m", "person.start": "s",
               "person.give_up_after": "s", "person.variability": "-"}

#: the thesis's remark: (axis, rise-time metric, oscillation metric, word for the motion)
_REMARKS = (("motion_assistance.m_ttf", "rise_time", "oscillation", "speed"),
            ("motion_assistance.j_rtf", "yaw_rise_time", "yaw_oscillation", "yaw rate"))


# ------------------------------------------------------------------------------ formatting


def axis_label(axis: str, short: bool = False) -> str:
    """``motion_assistance.m_ttf (M_TTF) [kg]``; ``short``: ``M_TTF [kg]``."""
    symbol = _SYMBOLS.get(axis)
    unit = _axis_unit(axis)
    name = (symbol or axis) if short else (f"{axis} ({symbol})" if symbol else axis)
    return f"{name} [{unit}]" if unit else name


def _axis_unit(axis: str) -> str:
    if axis in _AXIS_UNITS:
        return _AXIS_UNITS[axis]
    try:
        from forceguide.config import PARAMS
    except Exception:  # pragma: no cover - the report does not need the core
        return ""
    param = PARAMS.get(axis)
    return param.unit if param is not None and param.kind == "number" else ""


def _metric_title(metric: str) -> str:
    return METRICS.get(metric, (metric.replace("_", " "), ""))[0]


def _metric_unit(results: Results, metric: str) -> str:
    if is_rate(results, metric):
        return "%"
    return METRICS.get(metric, ("", ""))[1]


def _scale(results: Results, metric: str) -> float:
    return 100.0 if is_rate(results, metric) else 1.0


def _num(x: float) -> str:
    """3 significant digits; NaN as an em dash."""
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.3g}"


def _value(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _cell(text: Any) -> str:
    """Text safe inside a Markdown table cell."""
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def _stat_cell(est: float, low: float, high: float, n: int, scale: float) -> str:
    if n == 0:
        return "— (n 0)"
    ci = f"[{_num(low * scale)}, {_num(high * scale)}]" if math.isfinite(low) else "[—]"
    return f"{_num(est * scale)} {ci} (n {n})"


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]], align: str | None = None) -> list[str]:
    align = align or "l" + "r" * (len(header) - 1)
    marks = {"l": ":--", "r": "--:", "c": ":-:"}
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |",
             "|" + "|".join(marks[a] for a in align) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "axis"
