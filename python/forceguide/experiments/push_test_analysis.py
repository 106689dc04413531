"""The push test's analysis: its windows (Mode 3 at rest, the reorientation, Mode 1), each
component's metrics against the true wrench (NRMSE, correlation, delay, gain), the issue's
bounds, the table per segment."""
from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any, Sequence

import numpy as np

from ..sim.people import Segment
from .metrics import correlation, estimation_metrics, nrmse

#: the thesis-level bounds, on the forward force in the ``mode1`` window (delay: the thesis's
#: measured 10 ms)
BOUNDS = {"fx_delay_s": 0.010, "fx_nrmse": 0.15}
#: issue 11's targets for the estimate: Mode-1 fx NRMSE <= 5 % with the delay <= 10 ms, and
#: <= 15 % over every sample after the first push (Mode 3, the reorientation and Mode 1)
TARGETS = {"mode1_fx_nrmse": 0.05, "all_fx_nrmse": 0.15, "fx_delay_s": 0.010}
ALIGN_TOL_DEG = 1.0     #: [deg] the wheels are "in Mode 1" once all are this close to their set point
MAX_LAG = 0.2           #: [s] lags searched for the delay (metrics.delay_by_xcorr's default)


# ------------------------------------------------------------------------------ analysis


def _first(mask: np.ndarray, start: int = 0) -> int | None:
    idx = np.flatnonzero(mask[start:])
    return int(idx[0]) + start if idx.size else None


def component_metrics(truth: np.ndarray, estimate: np.ndarray, dt: float) -> dict[str, Any]:
    """:func:`~.metrics.estimation_metrics` (nrmse, correlation, delay_s) of one component plus
    gain (least-squares slope of the estimate on the truth), bias, RMS error and truth, max
    error. A delay is None (with ``delay_note``) when it cannot be measured."""
    if len(truth) < 3:
        return {"samples": int(len(truth))}
    if len(truth) > 2 * int(round(MAX_LAG / dt)):
        m = estimation_metrics(truth, estimate, dt)  # delay: xcorr peak within +-MAX_LAG
    else:
        m = {"nrmse": nrmse(estimate, truth), "correlation": correlation(estimate, truth),
             "delay_s": None, "delay_note": f"window shorter than twice the +-{MAX_LAG:g} s lag search"}
    if not np.any(truth != truth[0]):
        m["delay_s"] = None  # nothing applied (or constant): no delay to measure
        m["delay_note"] = "the applied signal is constant in this window"
    elif m["correlation"] is None or not m["correlation"] >= 0.5:
        m["delay_s"] = None
        m["delay_note"] = "the estimate does not follow this component (correlation < 0.5)"
    elif m["delay_s"] is not None and abs(m["delay_s"]) >= MAX_LAG - 0.5 * dt:
        m["delay_s"] = None
        m["delay_note"] = (f"no cross-correlation peak within +-{MAX_LAG:g} s (the estimate does "
                           f"not follow this component)")
    energy = float(np.dot(truth, truth))
    err = estimate - truth
    m.update({
        "gain": float(np.dot(estimate, truth) / energy) if energy > 0 else None,
        "bias": float(np.mean(err)),
        "rms_error": float(np.sqrt(np.mean(err ** 2))),
        "rms_true": float(np.sqrt(np.mean(truth ** 2))),
        "max_abs_error": float(np.max(np.abs(err))),
        "samples": int(len(truth)),
    })
    for key in ("nrmse", "correlation"):  # nan (a zero true signal) -> None in the JSON
        if m[key] is not None and not math.isfinite(m[key]):
            m[key] = None
    return m


def _window_metrics(log, a: int | None, b: int | None, dt: float) -> dict[str, Any] | None:
    if a is None or b is None or b - a < 3:
        return None
    out = {"start": float(log.t[a]), "stop": float(log.t[b - 1] + dt), "samples": b - a,
           "modes": sorted(int(m) for m in np.unique(log.mode[a:b]))}
    for k, comp in enumerate(("fx", "fy", "tz")):
        out[comp] = component_metrics(log.wrench_true[a:b, k], log.wrench_est[a:b, k], dt)
    return out


def analyse(log, labelled: Sequence[tuple[str, Segment]], *,
            align_tol_deg: float = ALIGN_TOL_DEG) -> dict[str, Any]:
    """Windows, per-window metrics, per-segment table, the bounds and the no-push residual."""
    import forceguide as fg

    dt = float(log.meta["dt"])
    n = len(log.t)
    pushed = np.any(log.wrench_true != 0.0, axis=1)
    i_push = _first(pushed)
    mode = log.mode
    i_mode1 = _first(mode == 1, i_push or 0) if i_push is not None else None
    aligning = (log.status & fg.STATUS_ALIGNING) != 0
    misalign = np.max(np.abs(np.angle(np.exp(1j * (log.steer_angle - log.cmd_steer)))), axis=1)
    i_aligned = None
    if i_mode1 is not None:
        i_aligned = _first((misalign <= math.radians(align_tol_deg)) & ~aligning & (mode == 1), i_mode1)
    i_mode1_end = n
    if i_aligned is not None:
        left = _first(mode != 1, i_aligned)
        i_mode1_end = left if left is not None else n
    changes = np.flatnonzero(np.diff(mode)) + 1
    windows = {
        "all": _window_metrics(log, i_push, n, dt),
        "mode3": _window_metrics(log, i_push, i_mode1 if i_mode1 is not None else n, dt),
        "reorientation": _window_metrics(log, i_mode1, i_aligned, dt),
        "mode1": _window_metrics(log, i_aligned, i_mode1_end, dt),
    }
    why = {
        "all": "every sample from the first push to the end of the run",
        "mode3": "first push to the switch to Mode 1: wheels tangent to the circle, a torque fully "
                 "sensed, a forward push only partly (the rest goes through tyre friction)",
        "reorientation": "switch to Mode 1 until every wheel is within "
                         f"{align_tol_deg:g} deg of its set point: the wheels turn under load",
        "mode1": "wheels parallel in Mode 1 (after the re-orientation) to the end or the next mode "
                 "change: the condition of the thesis's fig. 4.13; the bounds apply here",
    }
    # per segment
    segments = []
    for label, seg in labelled:
        a, b = int(round(seg.start / dt)), min(n, int(round(seg.stop / dt)))
        if b - a < 1:
            continue
        sl = slice(a, b)
        segments.append({
            "label": label, **_segment_dict(seg),
            "modes": sorted(int(m) for m in np.unique(mode[sl])),
            "mean_true": log.wrench_true[sl].mean(axis=0).tolist(),
            "mean_estimate": log.wrench_est[sl].mean(axis=0).tolist(),
            "rms_error": np.sqrt(np.mean((log.wrench_est[sl] - log.wrench_true[sl]) ** 2, axis=0)).tolist(),
        })
    # estimate while nobody pushes (after the first push): the inertial residual when the
    # platform brakes by itself, sensor noise, steering transients
    quiet = ~pushed
    if i_push is not None:
        quiet[:i_push] = False
    if np.any(quiet):
        f = np.hypot(log.wrench_est[quiet, 0], log.wrench_est[quiet, 1])
        no_push = {"samples": int(quiet.sum()), "max_force": float(f.max()),
                   "rms_force": float(np.sqrt(np.mean(f ** 2))),
                   "max_torque": float(np.max(np.abs(log.wrench_est[quiet, 2])))}
    else:
        no_push = {"samples": 0}
    m1 = windows["mode1"]
    bounds: dict[str, Any] = {"window": "mode1", "fx_delay_s_max": BOUNDS["fx_delay_s"],
                              "fx_nrmse_max": BOUNDS["fx_nrmse"]}
    if m1 is not None and m1["fx"].get("nrmse") is not None and m1["fx"].get("delay_s") is not None:
        bounds["fx_delay_s"] = m1["fx"]["delay_s"]
        bounds["fx_nrmse"] = m1["fx"]["nrmse"]
        bounds["delay_ok"] = bool(m1["fx"]["delay_s"] <= BOUNDS["fx_delay_s"] + 1e-9)
        bounds["nrmse_ok"] = bool(m1["fx"]["nrmse"] <= BOUNDS["fx_nrmse"])
        bounds["met"] = bounds["delay_ok"] and bounds["nrmse_ok"]
    else:
        bounds["met"] = None  # no Mode-1 stretch in this script
    return {
        "targets": _targets(m1, windows["all"]),
        "windows": windows,
        "window_definitions": why,
        "events": {
            "first_push": None if i_push is None else float(log.t[i_push]),
            "mode1_at": None if i_mode1 is None else float(log.t[i_mode1]),
            "aligned_at": None if i_aligned is None else float(log.t[i_aligned]),
            "mode_changes": [{"t": float(log.t[k]), "from": int(mode[k - 1]), "to": int(mode[k])}
                             for k in changes],
        },
        "segments": segments,
        "no_push": no_push,
        "bounds": bounds,
        "motion": {"max_speed": float(np.max(np.hypot(log.twist[:, 0], log.twist[:, 1]))),
                   "max_yaw_rate": float(np.max(np.abs(log.twist[:, 2]))),
                   "distance": float(np.sum(np.hypot(np.diff(log.pose[:, 0]), np.diff(log.pose[:, 1])))),
                   "final_pose": log.pose[-1].tolist()},
    }


def _segment_dict(seg: Segment) -> dict[str, Any]:
    d = asdict(seg)
    d["force"] = list(seg.force)
    d["point"] = None if seg.point is None else list(seg.point)
    return d


def _targets(mode1: dict | None, every: dict | None) -> dict[str, Any]:
    """Issue 11's targets (:data:`TARGETS`) against this run's figures; a target whose window
    this script does not have is None."""
    def nrmse_of(window):
        return None if window is None else window["fx"].get("nrmse")

    figures = {"mode1_fx_nrmse": nrmse_of(mode1), "all_fx_nrmse": nrmse_of(every),
               "fx_delay_s": None if mode1 is None else mode1["fx"].get("delay_s")}
    out: dict[str, Any] = {}
    for key, bound in TARGETS.items():
        value = figures[key]
        out[key] = {"value": value, "max": bound,
                    "met": None if value is None else bool(value <= bound + 1e-9)}
    return out
