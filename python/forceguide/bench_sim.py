"""Benchmarks of the closed-loop simulation (issue 14): figures, never pass/fail.

``forceguide bench --sim`` runs, in one fresh worker process (a sweep's worker, spawned):

* the real-time factor of the corridor (layout 4, shared control on, 10 s), the push test and
  the path-following trial (its estimate run), each as the scenario itself reports it;
* how a corridor trial's cost grows with the number of obstacles (1, 3, 10, 30 boxes, drawn
  once from a fixed seed) and with the laser's beam count (683, 1081, 2160);
* the worker's peak resident memory after all of them.

Targets (issue 14, for the native loop to come): corridor >= 60x real time on one core, push
test and path >= 80x.
"""
from __future__ import annotations

import multiprocessing
import resource
from dataclasses import replace

import numpy as np

OBSTACLE_COUNTS = (1, 3, 10, 30)
BEAM_COUNTS = (683, 1081, 2160)
GROWTH_TIME = 5.0     # [s] simulated per growth trial
CORRIDOR_TIME = 10.0  # [s] simulated for the corridor's real-time factor
TARGETS = {"corridor": 60.0, "push_test": 80.0, "path": 80.0}


def _corridor_rtf(time_limit: float, **options) -> float:
    from .experiments import corridor

    sim = corridor.simulate(seed=0, time_limit=time_limit, way_check=False, **options)
    return float(sim.summary["sim"]["real_time_factor"])


def _boxes(count: int):
    """``count`` boxes 0.3 m wide spread along a 3.2 m corridor, from ``default_rng(14)``: the
    same draw every run, so that only the count changes between the growth trials."""
    from .experiments.corridor_layouts import (CORRIDOR_LENGTH, ENTRANCE_X, OBSTACLE_SIZE,
                                               CorridorLayout)

    rng = np.random.default_rng(14)
    width = 3.2
    boxes = tuple(((round(ENTRANCE_X + float(rng.uniform(0.8, CORRIDOR_LENGTH - 0.3)), 4),
                    round(float(rng.uniform(-width / 2 + 0.15, width / 2 - 0.15)), 4)),
                   (0.3, 0.3, OBSTACLE_SIZE[2])) for _ in range(count))
    return CorridorLayout(0, (), width=width, boxes=boxes, source="random")


def _scenario_figures() -> dict:
    from .experiments import path_following, push_test

    push_log = push_test.simulate(seed=0)[0]
    path_log = path_following.simulate("estimate", seed=0)[0]
    return {
        "corridor_layout_4_shared_control": _corridor_rtf(CORRIDOR_TIME, layout=4),
        "push_test": float(push_log.meta["real_time_factor"]),
        "path_estimate": float(path_log.meta["real_time_factor"]),
    }


def _growth_figures() -> dict:
    from .sim import SimParams

    sim = SimParams()
    obstacles = {str(n): _corridor_rtf(GROWTH_TIME, layout=_boxes(n)) for n in OBSTACLE_COUNTS}
    beams = {str(n): _corridor_rtf(GROWTH_TIME, layout=4, sim=replace(sim, laser=replace(sim.laser, beams=n)))
             for n in BEAM_COUNTS}
    return {"simulated_s_per_trial": GROWTH_TIME,
            "real_time_factor_by_obstacles": obstacles,
            "real_time_factor_by_beams": beams}


def _worker() -> dict:
    figures = {"real_time_factor": _scenario_figures(), "growth": _growth_figures()}
    # Linux reports ru_maxrss in KiB
    figures["worker_peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return figures


def sim_figures() -> dict:
    """All the figures above, measured in one spawned worker (about a minute here)."""
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        figures = pool.apply(_worker)
    figures["targets_real_time_factor"] = dict(TARGETS)
    return figures
