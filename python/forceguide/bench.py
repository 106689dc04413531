"""Benchmarks of the controller tick, in C++ and through Python. Figures, never pass/fail.

Targets (issue 2): <= 1 us per tick in C++, <= 5 us per tick from Python.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from . import _bench, _core
from .bench_peer import peer_figures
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
    frames = np.asarray(_bench.frames(params, TICKS, 1e-3))
    controller = _core.Controller(params)
    frame = _core.Frame(frames[-1, 0:4], frames[-1, 4:8], frames[-1, 8:12])
    figures = {
        "controller_tick_ns_cpp": _bench.controller_ns(params, TICKS, 41),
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


def shared_control_figures() -> dict:
    """Map update from a 1081-beam scan, and one full plan in C++: the free-space wavefronts of a
    new scan plus every candidate shape (issue 12: plan <= 1 ms median, with its candidates;
    issue 14: <= 0.1 ms, with as many; map update <= 30 us)."""
    plan_ns, candidates = _bench.plan_ns(101)
    return {"map_update_1081_beams_ns_cpp": _bench.map_update_ns(1081, 201),
            "plan_ns_cpp": plan_ns, "plan_candidates": candidates,
            "plan_includes": "free-space wavefronts from the goal and the path + every candidate",
            "targets_ns": {"map_update": 30_000, "plan": 100_000}}


def ros_figures() -> dict:
    """Latency of the composed ROS 2 graph, /joint_states -> /cmd_vel (needs forceguide[ros])."""
    try:
        import rclpy  # noqa: F401
    except ImportError:
        return {"skipped": "rclpy not installed: pip install 'forceguide[ros]'"}
    from forceguide.ros.latency import measure

    return {"latency": measure()}


SWEEP_BENCH_SPEC = """
[sweep]
name = "bench"
scenario = "corridor"
seeds = 4
time_limit = 15.0
[axes]
layout = [0, 1, 4, 7, 13, 19]
"""


def sweep_figures(worker_counts=(1, 2)) -> dict:
    """Corridor trials per minute (24 trials of up to 15 s, shared control on) with 1 and 2
    workers of the local pool, start-up of the workers included: what a sweep of the obstacle
    course costs on this machine."""
    import tempfile

    from forceguide.experiments.sweep import parse_spec, run_sweep

    spec = parse_spec(SWEEP_BENCH_SPEC, source="bench")
    out = {"trials": spec.trial_count, "time_limit_s": spec.time_limit}
    for workers in worker_counts:
        with tempfile.TemporaryDirectory(prefix="forceguide-sweep-bench-") as tmp:
            summary = run_sweep(spec, tmp, workers=workers, progress=False, report=False)
        out[f"workers_{workers}"] = {"trials_per_minute": summary.trials_per_minute,
                                     "real_time_factor_per_worker": summary.real_time_factor,
                                     "wall_time_s": summary.wall_time, "failed": summary.failed}
    return out


def run(json_output: bool = False, ros: bool = True, sweep: bool = False, sim: bool = False) -> dict:
    """All benchmark figures as a dict (the CLI prints it)."""
    figures = {"controller": controller_figures(), "shared_control": shared_control_figures(),
               "ticks": TICKS, "repeats": REPEATS}
    figures["planner_peer"] = peer_figures(figures["shared_control"]["plan_ns_cpp"])
    if ros:
        figures["ros"] = ros_figures()
    if sim:
        from .bench_sim import sim_figures

        figures["sim"] = sim_figures()
    if sweep or sim:
        figures["sweep"] = sweep_figures()
    return figures
