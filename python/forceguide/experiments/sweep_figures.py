"""The figures of a sweep's report: small multiples per axis, and the thesis's remark on the
virtual mass (matplotlib, written atomically)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .runs import atomic_path
from .sweep_stats import Group, Results, is_rate

from .sweep_format import _metric_title, _metric_unit, _scale, _value, axis_label

# ------------------------------------------------------------------------------ figures


def _figure(rows: int, cols: int, width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _save(fig, path: Path, dpi: int = 100) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def _positions(values: Sequence[Any]) -> tuple[np.ndarray, list[str] | None]:
    """x of each axis value: the number itself, or 0, 1, ... with tick labels for text/bool."""
    if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float), None
    return np.arange(len(values), dtype=float), [_value(v) for v in values]


def _errorbar(ax, groups: Sequence[Group], scale: float, **style):
    """Estimate with its CI as error bars (no bar where the CI is undefined)."""
    x, ticks = _positions([g[0] for g in groups])
    est = np.array([g[1] for g in groups], dtype=float) * scale
    low = np.array([g[2] for g in groups], dtype=float) * scale
    high = np.array([g[3] for g in groups], dtype=float) * scale
    yerr = np.vstack([np.nan_to_num(est - low), np.nan_to_num(high - est)])
    line = ax.errorbar(x, est, yerr=np.clip(yerr, 0.0, None), capsize=3, marker="o", ms=4, lw=1.2,
                       **style)
    # a tick at each swept value (fewer, readable labels; also much faster to lay out)
    if ticks is not None:
        ax.set_xticks(x, ticks)
        ax.set_xlim(x[0] - 0.5, x[-1] + 0.5)
    elif len(x) <= 8:
        ax.set_xticks(x, [_value(g[0]) for g in groups])
        pad = 0.08 * (x[-1] - x[0]) if x[-1] > x[0] else 0.5
        ax.set_xlim(x[0] - pad, x[-1] + pad)
    else:
        ax.xaxis.set_major_locator(_locator())
    ax.yaxis.set_major_locator(_locator())
    return line


def _locator():
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10])


def _plot_axis(path: Path, results: Results, axis: str, metrics: Sequence[str],
               table: Mapping[str, list[Group]]) -> Path:
    """Small multiples: one panel per metric, the estimate vs the axis value with 95 % CIs."""
    cols = min(4, len(metrics))
    rows = math.ceil(len(metrics) / cols)
    fig, axs = _figure(rows, cols, 3.2 * cols + 0.4, 2.5 * rows + 0.7)
    for k, metric in enumerate(metrics):
        ax = axs[k // cols][k % cols]
        _errorbar(ax, table[metric], _scale(results, metric), color="tab:blue")
        ax.set_title(_metric_title(metric), fontsize=9)
        unit = _metric_unit(results, metric)
        ax.set_ylabel(f"{metric} [{unit}]" if unit else metric, fontsize=8)
        ax.set_xlabel(axis_label(axis, short=True), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if is_rate(results, metric):
            lo, hi = ax.get_ylim()
            ax.set_ylim(max(lo, -5.0), min(hi, 105.0))
    for k in range(len(metrics), rows * cols):
        axs[k // cols][k % cols].set_visible(False)
    fig.suptitle(f"Metrics vs {axis_label(axis)}: rate or mean over ok trials, 95 % CI "
                 f"(other axes and seeds pooled)", fontsize=10)
    return _save(fig, path)


def _plot_remarks(path: Path, results: Results, remarks: Sequence[dict]) -> Path:
    """Rise time (left axis) and oscillation (right axis) against M_TTF / J_RTF."""
    fig, axs = _figure(1, len(remarks), 5.4 * len(remarks) + 0.4, 4.3)
    for ax, r in zip(axs[0], remarks):
        handles = []
        if r["rise"] is not None:
            h = _errorbar(ax, r["rise"], 1.0, color="tab:blue", label=f"{r['rise_metric']} (left)")
            handles.append(h)
            ax.set_ylabel(f"{_metric_title(r['rise_metric'])} [s]", color="tab:blue")
            ax.tick_params(axis="y", labelcolor="tab:blue")
        ax.set_xlabel(axis_label(r["axis"]))
        ax.grid(alpha=0.3)
        if r["osc"] is not None:
            twin = ax.twinx()
            h = _errorbar(twin, r["osc"], 1.0, color="tab:red", ls="--",
                          label=f"{r['osc_metric']} (right)")
            handles.append(h)
            twin.set_ylabel(f"{_metric_title(r['osc_metric'])} [{_metric_unit(results, r['osc_metric'])}]",
                            color="tab:red")
            twin.tick_params(axis="y", labelcolor="tab:red")
        # below the axes: inside it would hide points (constrained layout makes room)
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=2,
                  fontsize=8, frameon=False)
        ax.set_title(f"{r['what'].capitalize()} response vs {r['symbol']} (mean, 95 % CI)", fontsize=10)
    fig.suptitle("Lower virtual mass / inertia: faster response, but stability? (thesis 4.6.1)",
                 fontsize=11)
    return _save(fig, path)
