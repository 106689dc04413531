"""The results report of a parameter sweep: ``report.md`` and its figures, from ``results.csv``.

Input: a sweep's ``results.csv``, one row per trial, with the columns

* ``trial`` (hex id), ``scenario``, ``seed``, ``status`` ("ok" / anything else = failed),
  ``error``, ``wall_time`` [s] -- the bookkeeping columns (:data:`NON_METRIC`);
* one column per swept axis, named after it (``layout``, ``shared_control``,
  ``motion_assistance.m_ttf``, ``person.force`` ...); numbers, ``true``/``false`` or text;
* the metric columns: every other column whose non-empty cells are numbers (or ``true``/``false``).
  An empty cell is "not applicable" (another scenario's metric, a failed trial): NaN, ignored.

Statistics (pure functions, usable on their own):

* rates (``collided``, ``completed``, and any true/false metric): the proportion with the Wilson
  score interval, :func:`wilson_interval`;
* continuous metrics: the mean with a Student t interval, :func:`mean_interval`; one sample has
  no interval (its bounds are NaN, shown as "—"), identical samples a zero-width one;
* :func:`group_by`: per value of one axis, marginalised over the other axes, scenarios and seeds.

Failed trials never enter a statistic (only rows whose status is "ok" are used), whatever their
metric cells hold; they are counted and listed.

Output (:func:`write_report`): ``out_dir/report.md`` (plain Markdown) with the PNGs in
``out_dir/figures/``: the sweep's summary and spec, the overall metrics, one small-multiples
figure and table per swept axis with at least two values, and the thesis's remark on the
virtual mass M_TTF / inertia J_RTF (section 4.6.1, on fig. 4.15: lowering them improves the
response time but can impact stability) as a figure with a sentence computed from the data.
Every file is written to a temporary name and renamed into place, and ``report.md`` last: an
error on the way leaves no (new) report.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .runs import atomic_path
from .sweep_figures import _plot_axis, _plot_remarks
from .sweep_format import (_REMARKS, _SYMBOLS, _axis_unit, _metric_title, _metric_unit, _num, _scale,
                           _slug, _stat_cell, _table, _value, axis_label)
from .sweep_stats import (METRICS, NON_METRIC, RATE_METRICS, Group, Results,  # noqa: F401
                          axis_values, estimate, group_by, is_rate, load_results, mean_interval,
                          metric_columns, numeric, ok_mask, row_count, upper_bound,
                          wilson_interval)

__all__ = ["NON_METRIC", "RATE_METRICS", "METRICS", "load_results", "wilson_interval",
           "mean_interval", "estimate", "group_by", "metric_columns", "is_rate", "ok_mask",
           "axis_values", "axis_label", "write_report"]


# ------------------------------------------------------------------------------ the remark


def _ends(groups: list[Group] | None) -> tuple[Group, Group] | None:
    """The groups at the lowest and highest axis value that have an estimate."""
    if not groups:
        return None
    have = [g for g in groups if g[4] > 0 and math.isfinite(g[1])]
    return (have[0], have[-1]) if len(have) >= 2 else None


def _disjoint(a: Group, b: Group) -> bool | None:
    if not all(math.isfinite(x) for x in (a[2], a[3], b[2], b[3])):
        return None
    return a[3] < b[2] or b[3] < a[2]


def _ci_note(a: Group, b: Group) -> str:
    d = _disjoint(a, b)
    return "" if d is None else (" (95 % CIs disjoint)" if d else " (95 % CIs overlap)")


_SHORT = {"rise_time": "rise time", "oscillation": "speed oscillation",
          "yaw_rise_time": "yaw rise time", "yaw_oscillation": "yaw-rate oscillation"}


def _change(metric: str, ends: tuple[Group, Group], unit: str, sym: str, u: str) -> str:
    a, b = ends
    name = _SHORT.get(metric, metric)
    if _num(a[1]) == _num(b[1]):
        return (f"the mean {name} stays at {_num(a[1])} {unit} from {sym} = {_value(a[0])}{u} "
                f"to {sym} = {_value(b[0])}{u}")
    verb = "rises" if b[1] > a[1] else "falls"
    return (f"the mean {name} {verb} from {_num(a[1])} {unit} at {sym} = {_value(a[0])}{u} "
            f"to {_num(b[1])} {unit} at {sym} = {_value(b[0])}{u}{_ci_note(a, b)}")


def _remark_sentence(r: dict, unit: str) -> str:
    """One sentence on what the data show, from the group means at the lowest and the highest
    value of the axis (no canned claim: the verbs and the verdict follow the numbers)."""
    sym, u = r["symbol"], _axis_unit(r["axis"])
    u = f" {u}" if u and u != "-" else ""
    rise, osc = _ends(r["rise"]), _ends(r["osc"])
    parts = []
    faster = worse = None
    if rise:
        parts.append(_change(r["rise_metric"], rise, "s", sym, u))
        faster = _num(rise[0][1]) != _num(rise[1][1]) and rise[0][1] < rise[1][1]
    if osc:
        parts.append(_change(r["osc_metric"], osc, unit, sym, u))
        worse = _num(osc[0][1]) != _num(osc[1][1]) and osc[0][1] > osc[1][1]
    low = f"a lower {sym}"
    if faster is not None and worse is not None:
        verdict = {(True, True): f"{low} shortens the response but costs stability (more oscillation)",
                   (True, False): f"{low} shortens the response without more oscillation",
                   (False, True): f"{low} does not shorten the response and oscillates more",
                   (False, False): f"{low} neither shortens the response nor oscillates more",
                   }[(faster, worse)]
    elif faster is not None:
        verdict = f"{low} {'shortens' if faster else 'does not shorten'} the response"
    else:
        verdict = f"{low} {'oscillates more' if worse else 'does not oscillate more'}"
    text = "; ".join(parts)
    return f"{text[0].upper()}{text[1:]}: in these trials {verdict}."


def _remarks(results: Results, axes: Sequence[str], metrics: Sequence[str]) -> list[dict]:
    ok = ok_mask(results)
    out = []
    for axis, rise_m, osc_m, what in _REMARKS:
        if axis not in axes or len(axis_values(results, axis, ok)) < 2:
            continue
        rise = group_by(results, axis, rise_m, rate=False) if rise_m in metrics else None
        osc = group_by(results, axis, osc_m, rate=False) if osc_m in metrics else None
        if _ends(rise) is None and _ends(osc) is None:
            continue
        out.append({"axis": axis, "symbol": _SYMBOLS[axis], "what": what, "rise_metric": rise_m,
                    "osc_metric": osc_m, "rise": rise if _ends(rise) else None,
                    "osc": osc if _ends(osc) else None})
    return out


# ------------------------------------------------------------------------------ the report

#: An axis with more distinct values than this is not tabulated value by value.
MAX_TABULATED = 40


_SUMMARY_KEYS = (  # (label, keys the runner may use, unit)
    ("trials", ("trials", "n_trials", "total"), ""),
    ("done", ("done", "n_done", "completed_trials"), ""),
    ("failed", ("failed", "n_failed"), ""),
    ("wall time", ("wall_time", "elapsed", "elapsed_s", "wall_time_s"), "s"),
    ("trials per minute", ("trials_per_minute", "rate_per_minute"), ""),
    ("real-time factor per worker", ("real_time_factor",), "x"),
    ("workers", ("workers", "n_workers", "jobs"), ""),
    ("backend", ("backend",), ""),
)


_PRIVATE_KEYS = ("out_dir",)


def _is_absolute_path(value: Any) -> bool:
    if isinstance(value, Path):
        return value.is_absolute()
    return isinstance(value, str) and len(value) > 1 and (value.startswith("/") or
                                                          re.match(r"^[A-Za-z]:[\\/]", value) is not None)


def _summary_lines(results: Results, summary: Mapping | None) -> list[str]:
    summary = dict(summary or {})
    n = row_count(results)
    ok = ok_mask(results)
    n_ok, n_failed = int(ok.sum()), int(n - ok.sum())
    wall = numeric(results["wall_time"]) if "wall_time" in results else None
    got: dict[str, Any] = {}
    used: set[str] = set()
    for label, keys, _ in _SUMMARY_KEYS:
        for key in keys:
            if key in summary and summary[key] is not None:
                got[label] = summary[key]
                used.add(key)
                break
    if "trials per minute" not in got:
        try:
            done = float(got.get("done", n))
            elapsed = float(got["wall time"])
            if elapsed > 0:
                got["trials per minute"] = round(60.0 * done / elapsed, 2)
        except (KeyError, TypeError, ValueError):
            pass
    rows = []
    for label, _, unit in _SUMMARY_KEYS:
        if label in got:
            v = got[label]
            text = f"{v:.4g}" if isinstance(v, float) else str(v)
            rows.append((label, f"{text} {unit}".strip()))
    rows.append(("trials in results.csv", f"{n} ({n_ok} ok, {n_failed} failed)"))
    if wall is not None and np.any(np.isfinite(wall)):
        w = wall[np.isfinite(wall)]
        rows.append(("trial wall time (sum, mean per trial)",
                     f"{_num(float(w.sum()))} s, {_num(float(w.mean()))} s"))
    if "scenario" in results and n:
        counts = {s: int(np.sum(results["scenario"] == s)) for s in dict.fromkeys(results["scenario"])}
        rows.append(("scenarios", ", ".join(f"{s} ({c})" for s, c in counts.items())))
    for key, v in summary.items():
        if key in used or key in _PRIVATE_KEYS or _is_absolute_path(v):
            continue  # a folder of this machine is no part of a report meant to be shared
        rows.append((str(key), v if isinstance(v, str) else json.dumps(v, default=str)))
    return _table(("", "value"), rows, "ll")


def _fence(text: str) -> str:
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    return "`" * max(3, longest + 1)


def write_report(results_csv: str | Path, out_dir: str | Path, *, axes: Sequence[str], title: str,
                 spec_text: str | None = None, summary: Mapping | None = None) -> Path:
    """Write ``out_dir/report.md`` and ``out_dir/figures/*.png`` from a sweep's results.csv;
    returns the path of report.md. ``axes``: the swept axes (column names, in the spec's
    order); ``summary``: the runner's numbers (trials, done, failed, wall_time [s],
    trials_per_minute, workers, backend; other keys are listed as given, except ``out_dir`` and
    absolute paths); ``spec_text``: the sweep spec, quoted verbatim. ValueError if an axis has
    no column."""
    results = load_results(results_csv)
    axes = list(axes)
    missing = [a for a in axes if a not in results]
    if missing:
        raise ValueError(f"axes {missing} have no column in {results_csv}; columns: {list(results)}")
    out_dir = Path(out_dir)
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)

    ok = ok_mask(results)
    metrics = metric_columns(results, axes)
    values = {m: numeric(results[m]) for m in metrics}
    lines = [f"# {title}", ""]

    lines += ["## Sweep", ""] + _summary_lines(results, summary) + [""]
    if spec_text is not None:
        fence = _fence(spec_text)
        lines += ["Spec:", "", fence, spec_text.rstrip("\n"), fence, ""]

    lines += ["## Overall metrics", "",
              "Over the ok trials of every scenario and axis value (a failed trial enters no "
              "statistic; an empty cell is \"not applicable\"). Rates: proportion with the Wilson "
              "score 95 % interval; continuous metrics: mean with the Student t 95 % interval "
              "(\"—\": undefined, e.g. one trial).", ""]
    if metrics:
        rows = []
        for m in metrics:
            rate = is_rate(results, m)
            est, low, high, n = estimate(values[m][ok], rate)
            s = _scale(results, m)
            rows.append((f"`{m}`", _metric_title(m), _metric_unit(results, m), _num(est * s),
                         f"[{_num(low * s)}, {_num(high * s)}]", n,
                         "rate, Wilson" if rate else "mean, t"))
        lines += _table(("metric", "what", "unit", "estimate", "95 % CI", "n", "statistic"), rows,
                        "lllrrrl") + [""]
        if "collided" in metrics:
            hits = values["collided"][ok]
            hits = hits[np.isfinite(hits)]
            k = int(np.count_nonzero(hits))
            lines += [f"Collisions: {k} in {hits.size} trials; the collision rate is below "
                      f"{upper_bound(k, hits.size):.3g} with 95 % confidence (exact one-sided "
                      "Clopper-Pearson bound).", ""]
        scenarios = axis_values(results, "scenario", ok) if "scenario" in results else []
        if len(scenarios) > 1:
            lines += ["By scenario (estimate [95 % CI] (n)):", ""]
            by = {m: group_by(results, "scenario", m) for m in metrics}
            rows = [(f"`{m}` [{_metric_unit(results, m)}]",
                     *(_stat_cell(*g[1:], _scale(results, m)) for g in by[m])) for m in metrics]
            lines += _table(("metric", *scenarios), rows) + [""]
    else:
        lines += ["No metric has a value (no ok trial?).", ""]

    lines += ["## Swept axes", ""]
    fixed, drawn = [], []
    for axis in axes:
        distinct = axis_values(results, axis, ok)
        if len(distinct) < 2:
            fixed.append(f"`{axis}` = {', '.join(_value(v) for v in distinct) or '(no ok trial)'}")
            continue
        if len(distinct) > MAX_TABULATED:  # a random draw per trial (a corridor index): no table
            drawn.append(f"`{axis}` ({len(distinct)} values)")
            continue
        table = {m: group_by(results, axis, m) for m in metrics}
        lines += [f"### `{axis}`", "", f"{axis_label(axis)}: {len(distinct)} values, "
                  f"other axes, scenarios and seeds pooled.", ""]
        if metrics:
            name = f"axis_{_slug(axis)}.png"
            _plot_axis(fig_dir / name, results, axis, metrics, table)
            lines += [f"![metrics vs {axis}](figures/{name})", ""]
            header = ("metric [unit]", *(f"{_SYMBOLS.get(axis, axis)} = {_value(v)}" for v in distinct))
            rows = [(f"`{m}` [{_metric_unit(results, m)}]",
                     *(_stat_cell(*g[1:], _scale(results, m)) for g in table[m])) for m in metrics]
            lines += _table(header, rows) + [""]
    if fixed:
        lines += ["Axes with a single value (no figure): " + "; ".join(fixed) + ".", ""]
    if drawn:
        lines += [f"Axes with more than {MAX_TABULATED} values (drawn per trial; not tabulated): "
                  + "; ".join(drawn) + ".", ""]

    remarks = _remarks(results, axes, metrics)
    if remarks:
        name = "response_vs_virtual_mass.png"
        _plot_remarks(fig_dir / name, results, remarks)
        lines += ["## Response vs virtual mass and inertia", "",
                  "The thesis (section 4.6.1): \"the response time of the platform can be "
                  "improved by lowering the values of the mass and inertia factors M_TTF and "
                  "J_RTF [...], but these changes can also impact the stability of the device\". "
                  "What these step trials show (group means over the ok trials, the other axes "
                  "pooled; rise time to 63 % of the final speed, oscillation = std of the speed "
                  "over the last second):", ""]
        for r in remarks:
            lines += [f"- {_remark_sentence(r, _metric_unit(results, r['osc_metric']))}"]
        lines += ["", f"![rise time and oscillation vs virtual mass](figures/{name})", ""]

    failed = np.flatnonzero(~ok)
    lines += ["## Failed trials", ""]
    if failed.size:
        cols = [c for c in ("trial", "scenario", "seed", *axes) if c in results]
        rows = [(*(_value(_py(results[c][i])) for c in cols),
                 _short(str(results["error"][i])) if "error" in results else "") for i in failed]
        lines += [f"{failed.size} failed (excluded from every statistic):", ""]
        lines += _table((*cols, "error"), rows, "l" * (len(cols) + 1)) + [""]
    else:
        lines += ["None.", ""]

    report = out_dir / "report.md"
    with atomic_path(report) as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    return report


def _short(text: str, limit: int = 400) -> str:
    """An error message on one line, cut to ``limit`` characters (a traceback's end is kept)."""
    text = " ".join(text.split())
    return text if len(text) <= limit else "…" + text[-(limit - 1):]


def _py(v: Any) -> Any:
    """A numpy scalar as Python (integral floats as int, NaN as empty)."""
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return ""
        return int(v) if float(v).is_integer() else float(v)
    return v
