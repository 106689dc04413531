"""The planner against a peer: the C ``dynamic-window-approach`` package from PyPI (module
``dwa``, a brute-force DWA: every trajectory's every step against every laser point), on the scan
of the C++ benchmark (core/bench/workload.hpp), timed in the same run as ours.

The peer needs Cython to build and does not declare it (``make bench-peer`` installs both); the
figures say how to install it when it is missing. Figures, never pass/fail.
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np

__all__ = ["peer_figures", "corridor_scan", "PEER", "INSTALL"]

PEER = "dynamic-window-approach==1.1.1"
INSTALL = f"pip install cython==3.3.2 && pip install --no-build-isolation {PEER}"
BEAMS = 683                #: a URG-04LX's 240 deg at 0.35 deg
FIELD_OF_VIEW = math.radians(240.0)
MAX_RANGE = 5.6            #: [m]
REPEATS = 7


def corridor_scan(angles: np.ndarray, max_range: float) -> np.ndarray:
    """The C++ benchmark's scan (core/bench/workload.hpp): side walls at 1.32 m, a box face at
    x = 1.5 m for |y - 0.3| < 0.2."""
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(np.abs(s) > 1e-9, 1.32 / np.abs(s), np.inf)
        t = np.where(c > 1e-9, 1.5 / c, np.inf)
    box = np.abs(t * s - 0.3) < 0.2
    r = np.where(box & (t < r), t, r)
    return np.where(r < max_range, r, 2.0 * max_range)  # no return: a reading beyond the range


def _points() -> np.ndarray:
    angles = np.linspace(-FIELD_OF_VIEW / 2.0, FIELD_OF_VIEW / 2.0, BEAMS)
    ranges = corridor_scan(angles, MAX_RANGE)
    hit = ranges < MAX_RANGE
    return np.column_stack([ranges[hit] * np.cos(angles[hit]), ranges[hit] * np.sin(angles[hit])]).astype(np.float32)


def peer_figures(plan_ns: float) -> dict:
    """The peer's median plan [ns] on the same scene (cruising at 0.25 m/s toward a goal 2.5 m
    ahead; 20 x 28 = 560 trajectories of 20 steps of 0.1 s, the chassis as its 0.7 x 0.58 m
    box), and how many times slower than ``plan_ns`` (ours) it is."""
    try:
        import dwa
    except ImportError:
        return {"skipped": f"the peer is not installed: {INSTALL}"}
    window = {"max_speed": 0.5, "min_speed": 0.0, "max_yawrate": 1.0, "max_accel": 1.0,
              "max_dyawrate": 1.4, "velocity_resolution": 0.01, "yawrate_resolution": 0.01,
              "dt": 0.1, "predict_time": 2.0}
    config = dwa.Config(**window, heading=0.15, clearance=1.0, velocity=1.0, base=[-0.35, -0.29, 0.35, 0.29])
    points = _points()
    pose, velocity, goal = (0.0, 0.0, 0.0), (0.25, 0.0), (2.5, 0.0)
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter_ns()
        dwa.planning(pose, velocity, goal, points, config)
        times.append(time.perf_counter_ns() - start)
    peer_ns = statistics.median(times)
    return {"peer": PEER, "plan_ns": peer_ns, "trajectories": _trajectories(window, velocity),
            "steps": round(window["predict_time"] / window["dt"]),
            "points": int(len(points)), "ours_faster_by": peer_ns / plan_ns if plan_ns > 0 else math.nan}


def _trajectories(window: dict, velocity: tuple[float, float]) -> int:
    """How many (v, w) pairs the peer's dynamic window holds (its createDynamicWindow, in float32)."""
    f = np.float32
    dv, dw = f(window["max_accel"]) * f(window["dt"]), f(window["max_dyawrate"]) * f(window["dt"])
    v_lo, v_hi = max(f(window["min_speed"]), f(velocity[0]) - dv), min(f(window["max_speed"]), f(velocity[0]) + dv)
    w_lo, w_hi = max(-f(window["max_yawrate"]), f(velocity[1]) - dw), min(f(window["max_yawrate"]), f(velocity[1]) + dw)
    return int((v_hi - v_lo) / f(window["velocity_resolution"])) * int((w_hi - w_lo) / f(window["yawrate_resolution"]))
