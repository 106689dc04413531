"""The statistics of a sweep's results.csv: reading it into columns, which columns are metrics
and rates, and the intervals the report gives -- Wilson for rates, Student t for means, the
exact one-sided bound on a rate -- with their quantiles from scipy.special. The report itself
(markdown and figures) is :mod:`.sweep_report`."""
from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["NON_METRIC", "RATE_METRICS", "METRICS", "numeric", "row_count", "Results", "Group", "load_results", "ok_mask",
           "metric_columns", "is_rate", "upper_bound", "wilson_interval", "mean_interval",
           "estimate", "axis_values", "group_by"]

#: bookkeeping columns of results.csv: never a metric, never an axis
NON_METRIC = ("trial", "scenario", "seed", "status", "error", "wall_time")
#: columns always read as text (a hex id such as "1e50" must not become a number)
_TEXT_COLUMNS = ("trial", "scenario", "status", "error")
#: metrics that are 0/1 per trial: reported as a proportion with a Wilson interval
RATE_METRICS = ("collided", "completed")

#: known metrics, in report order: (title, unit); rates are shown in %
METRICS: Mapping[str, tuple[str, str]] = {
    "collided": ("collision rate", "%"),
    "completed": ("completion rate", "%"),
    "time": ("time to the outcome", "s"),
    "min_clearance": ("minimum clearance", "m"),
    "est_fx_nrmse": ("force estimation error (NRMSE)", "-"),
    "est_tz_nrmse": ("torque estimation error (NRMSE)", "-"),
    "rise_time": ("rise time (63 % of final speed)", "s"),
    "settling_time": ("settling time", "s"),
    "overshoot": ("overshoot (fraction)", "-"),
    "oscillation": ("speed oscillation (std, last 1 s)", "m/s"),
    "final_speed": ("final speed", "m/s"),
    "yaw_rise_time": ("yaw rise time (63 %)", "s"),
    "yaw_oscillation": ("yaw-rate oscillation (std, last 1 s)", "rad/s"),
    "completion_time": ("path completion time", "s"),
    "mean_deviation": ("mean deviation from the path", "m"),
    "max_deviation": ("max deviation from the path", "m"),
}

Results = Mapping[str, np.ndarray]
Group = tuple[Any, float, float, float, int]


# ------------------------------------------------------------------------------ reading


def load_results(path: str | Path) -> dict[str, np.ndarray]:
    """results.csv as columns (in file order), each an array over the trials:

    * ``trial``, ``scenario``, ``status``, ``error``: text (object arrays);
    * ``true``/``false`` columns: bool, or float 1/0 with NaN if some cells are empty;
    * numeric columns: float64 with NaN for empty cells (``seed``: int64 when complete);
    * anything else: text.
    """
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file, no header")
        rows = [r for r in reader if r]
    for i, row in enumerate(rows):
        if len(row) != len(header):
            raise ValueError(f"{path}: row {i + 2} has {len(row)} cells, the header {len(header)}")
    cells = list(zip(*rows)) if rows else [()] * len(header)
    return {name: _parse_column(name, list(col)) for name, col in zip(header, cells)}


def _parse_column(name: str, cells: list[str]) -> np.ndarray:
    text = np.array(cells, dtype=object)
    if name in _TEXT_COLUMNS:
        return text
    stripped = [c.strip() for c in cells]
    filled = [c for c in stripped if c]
    if not filled:
        return np.full(len(cells), np.nan)
    lowered = {c.lower() for c in filled}
    if lowered <= {"true", "false"}:
        if len(filled) == len(cells):
            return np.array([c.lower() == "true" for c in stripped], dtype=bool)
        return np.array([np.nan if not c else float(c.lower() == "true") for c in stripped])
    try:
        values = np.array([float(c) if c else np.nan for c in stripped])
    except ValueError:
        return text
    if name == "seed" and np.all(np.isfinite(values)) and np.all(values == np.round(values)):
        return values.astype(np.int64)
    return values


def ok_mask(results: Results) -> np.ndarray:
    """True for the trials whose status is "ok" (all trials if there is no status column)."""
    n = row_count(results)
    if "status" not in results:
        return np.ones(n, dtype=bool)
    return np.array([str(s).strip().lower() == "ok" for s in results["status"]], dtype=bool)


def row_count(results: Results) -> int:
    return len(next(iter(results.values()))) if results else 0


def numeric(column: np.ndarray) -> np.ndarray | None:
    """The column as float (bool as 0/1), or None if it is text."""
    column = np.asarray(column)
    if column.dtype == bool or np.issubdtype(column.dtype, np.number):
        return column.astype(float)
    return None


def metric_columns(results: Results, axes: Sequence[str] = ()) -> list[str]:
    """The metrics present: numeric or true/false columns that are neither bookkeeping nor an
    axis, with at least one value among the ok trials; known metrics first, in
    :data:`METRICS` order, then the others in file order."""
    ok = ok_mask(results)
    present = []
    for name, column in results.items():
        if name in NON_METRIC or name in axes:
            continue
        values = numeric(column)
        if values is not None and np.any(np.isfinite(values[ok])):
            present.append(name)
    known = [m for m in METRICS if m in present]
    return known + [m for m in present if m not in METRICS]


def is_rate(results: Results, metric: str) -> bool:
    """Whether a metric is a 0/1 outcome (a rate): the known rates and true/false columns."""
    return metric in RATE_METRICS or np.asarray(results[metric]).dtype == bool


# ------------------------------------------------------------------------------ statistics


# The quantiles come from scipy.special (ndtri, stdtrit): the functions behind
# scipy.stats.norm.ppf and scipy.stats.t.ppf, without scipy.stats' import time (~0.7 s).

def _z(confidence: float) -> float:
    """The two-sided normal quantile, scipy.stats.norm.ppf(0.5 + confidence / 2)."""
    from scipy.special import ndtri

    _check_confidence(confidence)
    return float(ndtri(0.5 + confidence / 2.0))


def _check_confidence(confidence: float) -> None:
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def upper_bound(events: int, n: int, confidence: float = 0.95) -> float:
    """The exact one-sided upper bound on a rate after ``events`` in ``n`` trials (Clopper-Pearson:
    the rate at which seeing at most ``events`` has probability 1 - confidence); for 0 events
    1 - (1 - confidence)^(1/n), about 3/n (the rule of three). n = 0: NaN."""
    from scipy.special import betaincinv

    k, n = int(events), int(n)
    if n < 0 or not (0 <= k <= max(n, 0)):
        raise ValueError(f"need 0 <= events <= n, got events={events!r}, n={n!r}")
    if n == 0:
        return math.nan
    if k == n:
        return 1.0
    return float(betaincinv(k + 1, n - k, confidence))


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float, float]:
    """(p, low, high): the proportion k/n and its Wilson score interval (no continuity
    correction), as scipy's ``binomtest(k, n).proportion_ci(method="wilson")``. With z the
    normal quantile, low/high = (p + z²/2n ± z sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n); the bound
    is exactly 0 at k = 0 and 1 at k = n. n = 0: all NaN."""
    k, n = int(successes), int(n)
    if n < 0 or not (0 <= k <= max(n, 0)):
        raise ValueError(f"need 0 <= successes <= n, got successes={successes!r}, n={n!r}")
    z = _z(confidence)
    if n == 0:
        return math.nan, math.nan, math.nan
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return p, low, high


def mean_interval(values: Iterable[float], confidence: float = 0.95) -> tuple[float, float, float, int]:
    """(mean, low, high, n) over the finite values (NaN and inf ignored), with the Student t
    interval mean ± t_{n-1} s/sqrt(n), as ``scipy.stats.t.interval(confidence, n-1, mean, sem)``.

    Decided edge cases: n = 0 gives (nan, nan, nan, 0); n = 1 gives (x, nan, nan, 1), since one
    sample says nothing about the spread (the report shows "—"); n >= 2 identical values give
    the zero-width interval (x, x, x, n)."""
    from scipy.special import stdtrit

    _check_confidence(confidence)
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(np.mean(v))
    if n == 1:
        return mean, math.nan, math.nan, 1
    sem = float(np.std(v, ddof=1)) / math.sqrt(n)
    if sem == 0.0:
        return mean, mean, mean, n
    half = float(stdtrit(n - 1, 0.5 + confidence / 2.0)) * sem  # = scipy.stats.t.ppf(q, n - 1)
    return mean, mean - half, mean + half, n


def estimate(values: Iterable[float], rate: bool,
             confidence: float = 0.95) -> tuple[float, float, float, int]:
    """(estimate, low, high, n) of one sample: a Wilson proportion (values 0/1, nonzero counts
    as a success) if ``rate``, else a t mean. Non-finite values are ignored."""
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=float).ravel()
    if not rate:
        return mean_interval(v, confidence)
    v = v[np.isfinite(v)]
    p, low, high = wilson_interval(int(np.count_nonzero(v)), int(v.size), confidence)
    return p, low, high, int(v.size)


def axis_values(results: Results, axis: str, mask: np.ndarray | None = None) -> list[Any]:
    """The distinct values of a column (over ``mask``), sorted: booleans false < true, numbers
    ascending (as int when every value is integral), text in the order it first appears
    (the sweep's order). Missing values (NaN, empty text) are left out."""
    column = np.asarray(results[axis])
    if mask is not None:
        column = column[mask]
    if column.dtype == bool:
        return [v for v in (False, True) if np.any(column == v)]
    values = numeric(column)
    if values is not None:
        values = values[np.isfinite(values)]
        distinct = np.unique(values)
        if np.all(distinct == np.round(distinct)) and np.all(np.abs(distinct) < 2 ** 53):
            return [int(v) for v in distinct]
        return [float(v) for v in distinct]
    return list(dict.fromkeys(str(v) for v in column if str(v).strip()))


def _matches(column: np.ndarray, value: Any) -> np.ndarray:
    column = np.asarray(column)
    if column.dtype == bool:
        return column == bool(value)
    values = numeric(column)
    if values is not None:
        return values == float(value)
    return np.array([str(v) == value for v in column], dtype=bool)


def group_by(results: Results, axis: str, metric: str, *, rate: bool | None = None,
             confidence: float = 0.95) -> list[Group]:
    """Per value of ``axis`` (sorted as :func:`axis_values`), the metric over the ok trials
    with that value, whatever the other axes, scenarios and seeds: a list of
    (value, estimate, low, high, n). ``rate`` (default :func:`is_rate`) picks the Wilson
    proportion over the t mean. A value whose trials all lack the metric has n = 0 and NaNs."""
    if axis not in results:
        raise KeyError(f"no column {axis!r} in the results")
    if metric not in results:
        raise KeyError(f"no column {metric!r} in the results")
    rate = is_rate(results, metric) if rate is None else rate
    values = numeric(results[metric])
    if values is None:
        raise ValueError(f"metric {metric!r} is not numeric")
    ok = ok_mask(results)
    column = np.asarray(results[axis])
    groups = []
    for value in axis_values(results, axis, ok):
        sel = ok & _matches(column, value)
        groups.append((value, *estimate(values[sel], rate, confidence)))
    return groups
