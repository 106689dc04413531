"""Benchmarks of the controller tick, in C++ and through Python. Figures, never pass/fail.

Targets (issue 2): <= 1 us per tick in C++, <= 5 us per tick from Python.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from . import _core
from .config import load_config

TICKS = 5000
REPEATS = 21


def _median_python_ns(step, frames: np.ndarray, frame: _core.Frame, update: bool) -> float:
    """Median over REPEATS passes of the mean cost of one tick [ns]."""
    per_tick = []
    dt = 1e-3
    for _ in range(REPEATS):
        start = time.perf_counter_ns()
        if update:  # a realistic loop: fresh sensor values written into the frame, then step
            for row in frames:
                frame.steer_torque = row[0:4]
                frame.steer_angle = row[4:8]
                frame.wheel_speed = row[8:12]
                step(frame, dt)
        else:
            for _row in frames:
                step(frame, dt)
        per_tick.append((time.perf_counter_ns() - start) / len(frames))
    return statistics.median(per_tick)


def controller_figures(config=None) -> dict:
    """Median ns per Controller tick: C++ loop, Python loop (with and without frame updates),
    and the batch ``Controller.run`` per row."""
    params = (config or load_config()).to_params()
    frames = np.asarray(_core.bench_frames(params, TICKS, 1e-3))
    controller = _core.Controller(params)
    frame = _core.Frame(frames[-1, 0:4], frames[-1, 4:8], frames[-1, 8:12])
    figures = {
        "controller_tick_ns_cpp": _core.bench_controller_ns(params, TICKS, 41),
        "controller_tick_ns_python": _median_python_ns(controller.step, frames, frame, update=False),
        "controller_tick_ns_python_with_frame_update": _median_python_ns(
            controller.step, frames, frame, update=True),
    }
    t = np.arange(TICKS) * 1e-3
    batch = []
    for _ in range(REPEATS):
        controller.reset()
        start = time.perf_counter_ns()
        controller.run(t, frames[:, 0:4], frames[:, 4:8], frames[:, 8:12])
        batch.append((time.perf_counter_ns() - start) / TICKS)
    figures["controller_tick_ns_batch_run"] = statistics.median(batch)
    figures["targets_ns"] = {"cpp": 1000, "python": 5000}
    return figures


def run(json_output: bool = False) -> dict:
    """All benchmark figures as a dict (the CLI prints it)."""
    return {"controller": controller_figures(), "ticks": TICKS, "repeats": REPEATS}
