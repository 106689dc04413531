"""Path following (thesis section 4.6.1, figs. 4.12-4.15): a person pushes the platform along a
5 m line drawn on the floor, once with the estimated wrench driving the Controller and once with
the applied wrench (the thesis's six-axis sensor on the handle pole), same seed, same person.

The path is :func:`~forceguide.sim.people.s_path`: 0.6 m straight, a 90 deg left turn and a
90 deg right turn of 1.25 m radius (2.5 times the Mode-1 minimum turning radius, 0.5 m), 0.47 m
straight -- 5 m (the thesis does not give its shape). The person is a
:class:`~forceguide.sim.people.PathFollower` with its documented defaults: walking 0.3 m/s,
slowing to ~0.19 m/s in the bends, reaction delay 0.15 s, arm lag 0.2 s, force within
[-6, 25] N, torque within 15 N m; seeded spread of its speed and gains.

Metrics of each run, from its log:

* **completion time**, as the thesis measured it: from the first sample where the applied
  force |F_APP| exceeds ``start_threshold`` (1.5 N, C_tf) to the end, the first sample after
  the person let go at which the platform's speed is below ``stop_speed`` (0.03 m/s: the run
  stops there; the controller's standstill is 0.02 m/s). ``reached_end``: the person got to the
  let-go point (0.25 m before the end) and P stopped within ``end_tolerance`` (0.3 m) of it;
  The run stops there on purpose: left at rest longer, the platform does not stay at rest with
  the current core (see the push test's docstring: the FSM's return to Mode 3 re-steers the
  wheels, whose coupled rolling the estimator reads as a push);
* **deviation**: the distance of P to the reference polyline, sampled every 10 ms from the
  start to the let-go (mean, RMS, max; also to the stop, coasting included);
* **estimation**: :func:`~.push_test.component_metrics` of fx and tz over [start, end] (the
  estimate is logged in both runs; in the "truth" run it does not drive the platform);
* the person's effort (force and torque ranges, time at the torque limit) and the motion.

Files: ``summary.json``; ``timeseries.npz/.csv`` (the first source's run, "estimate" by
default) and ``timeseries_<source>.npz/.csv`` for the others; ``path_trajectories.png``
(fig. 4.12), ``path_wrench.png`` (fig. 4.13), ``path_wrench_velocity.png`` (fig. 4.14),
``path_velocity.png`` (fig. 4.15).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..sim.people import PathFollower, PathFollowerParams, ReferencePath, s_path
from .path_figures import path_figures, path_video
from .push_test import _config, _number, component_metrics
from .runs import (ScenarioResult, bag_target, check_options, check_seed, run_dir, write_bag,
                   write_json, write_log)

__all__ = ["NAME", "THESIS", "SOURCES", "simulate", "analyse_run", "run"]

NAME = "path"
SOURCES = ("estimate", "truth")
#: thesis section 4.6.1: mean (std) completion time over 7 participants [s]
THESIS = {"truth": {"mean_s": 26.5, "std_s": 5.6}, "estimate": {"mean_s": 23.0, "std_s": 5.3}}
TIME_LIMIT = 60.0        #: [s] simulated, per run
START_THRESHOLD = 1.5    #: [N] |F_APP| that starts the clock (C_tf, table 4.2)
STOP_SPEED = 0.03        #: [m/s] the run ends below this speed once the person let go
END_TOLERANCE = 0.3      #: [m] P's final distance to the path's end for "reached_end"
DEVIATION_STEP = 0.01    #: [s] sampling of the deviation

_OPTIONS = ("time_limit", "sources", "person", "path", "start_threshold", "stop_speed",
            "end_tolerance", "laser", "figures", "bag")
_DEFAULT_PATH = {"radius": 1.25, "lead": 0.6, "length": 5.0}


# ------------------------------------------------------------------------------ options


def _sources(value: Any) -> tuple[str, ...]:
    if isinstance(value, str):
        value = (value,)
    try:
        out = tuple(value)
    except TypeError:
        out = ()
    if not out or any(s not in SOURCES for s in out) or len(set(out)) != len(out):
        raise ValueError(f"path option sources must be distinct values among {SOURCES}, got {value!r}")
    return out


def _person(value: Any) -> PathFollowerParams:
    if value is None:
        return PathFollowerParams()
    if isinstance(value, PathFollowerParams):
        value.validate()
        return value
    if isinstance(value, dict):
        known = {f.name for f in fields(PathFollowerParams)}
        bad = sorted(set(value) - known)
        if bad:
            raise ValueError(f"path option person: unknown PathFollowerParams field(s) {bad}")
        params = PathFollowerParams(**value)
        params.validate()
        return params
    raise ValueError(f"path option person must be PathFollowerParams or a dict of its fields, "
                     f"got {value!r}")


def _path(value: Any) -> tuple[ReferencePath, dict[str, Any]]:
    if value is None:
        value = {}
    if isinstance(value, ReferencePath):
        return value, {"kind": "custom polyline"}
    if isinstance(value, dict):
        kwargs = {**_DEFAULT_PATH, **value}
        bad = sorted(set(kwargs) - {"radius", "lead", "length", "spacing"})
        if bad:
            raise ValueError(f"path option path: unknown s_path argument(s) {bad}")
        path = s_path(**kwargs)
        tail = kwargs["length"] - kwargs["lead"] - math.pi * kwargs["radius"]
        return path, {"kind": "s_path", **kwargs, "tail": tail}
    raise ValueError(f"path option path must be a ReferencePath or a dict of s_path arguments, "
                     f"got {value!r}")


# ---------------------------------------------------------------------------- simulation


class _Stop:
    """Stops the loop once the person let go and the platform slowed below ``stop_speed``;
    prints progress every 2 s of simulated time when asked."""

    def __init__(self, person: PathFollower, stop_speed: float, progress: bool, label: str):
        self.person, self.stop_speed, self.progress, self.label = person, stop_speed, progress, label
        self.next = 2.0
        self.stopped = False

    def __call__(self, loop) -> bool:
        if self.progress and loop.t >= self.next:
            self.next += 2.0
            x, y, _ = loop.platform.pose().tolist()
            print(f"[{self.label}] t = {loop.t:5.1f} s  s = {self.person.progress:4.2f} m  "
                  f"P = ({x:5.2f}, {y:5.2f})", file=sys.stderr, flush=True)
        if self.person.done_at is not None:
            vx, vy, _ = loop.platform.twist().tolist()
            if math.hypot(vx, vy) < self.stop_speed:
                self.stopped = True
                return True
        return False


def simulate(source: str, *, config: Any = None, seed: int = 0, path: ReferencePath | None = None,
             person: PathFollowerParams | None = None, time_limit: float = TIME_LIMIT,
             stop_speed: float = STOP_SPEED, laser: bool = False, progress: bool = False,
             keep_scans: bool = False):
    """One run with ``wrench_source=source``; returns (log, follower, stopped, loop).
    ``keep_scans``: keep the laser's scans in the log (for a bag)."""
    from ..sim.loop import SimLoop

    path = path or s_path(**_DEFAULT_PATH)
    follower = PathFollower(path, person or PathFollowerParams())
    cfg, _ = _config(config)
    loop = SimLoop(cfg, person=follower, laser=bool(laser), seed=int(seed), wrench_source=source,
                   keep_scans=bool(keep_scans))
    stop = _Stop(follower, stop_speed, progress, f"{NAME} {source} seed={seed}")
    log = loop.run(time_limit, stop=stop)
    return log, follower, stop.stopped, loop


# ------------------------------------------------------------------------------ analysis


def analyse_run(log, follower: PathFollower, stopped: bool, final_pose: Sequence[float], *,
                start_threshold: float = START_THRESHOLD,
                end_tolerance: float = END_TOLERANCE) -> dict[str, Any]:
    """The metrics of one run (see the module docstring)."""
    dt = float(log.meta["dt"])
    t = log.t
    n = len(t)
    path = follower.path
    p = follower.params
    force = np.hypot(log.wrench_true[:, 0], log.wrench_true[:, 1])
    above = np.flatnonzero(force > start_threshold)
    i_start = int(above[0]) if above.size else None
    t_release = follower.done_at
    i_release = n if t_release is None else min(n, int(round(t_release / dt)))
    t_stop = float(t[-1] + dt) if stopped else None
    final_xy = np.asarray(final_pose[:2], dtype=float)
    end_distance = float(np.hypot(*(final_xy - path.points[-1])))
    got_to_let_go = follower.progress >= path.length - p.stop_distance - 1e-9
    out: dict[str, Any] = {
        "wrench_source": log.meta["wrench_source"],
        "stopped": bool(stopped),
        "end_reason": "stopped after letting go" if stopped else
                      ("time limit, still moving after letting go" if t_release is not None
                       else "time limit before the end"),
        "t_start": None if i_start is None else float(t[i_start]),
        "t_release": t_release,
        "t_stop": t_stop,
        "completion_time": (t_stop - float(t[i_start])) if (stopped and i_start is not None) else None,
        "reached_end": bool(stopped and got_to_let_go and end_distance <= end_tolerance),
        "progress": float(follower.progress),
        "final_pose": [float(v) for v in final_pose],
        "end_distance": end_distance,
        "simulated_time": float(log.meta["sim_time"]),
    }
    if i_start is None:
        return out
    step = max(1, int(round(DEVIATION_STEP / dt)))
    idx = np.arange(i_start, max(i_start + 1, i_release), step)
    dev = path.distances(log.pose[idx, :2])
    idx_all = np.arange(i_start, n, step)
    dev_all = path.distances(log.pose[idx_all, :2])
    k = int(np.argmax(dev))
    out["deviation"] = {"window": "start to let-go", "mean": float(dev.mean()),
                        "rms": float(np.sqrt(np.mean(dev ** 2))), "max": float(dev[k]),
                        "t_max": float(t[idx[k]]), "samples": int(len(dev)),
                        "max_until_stop": float(dev_all.max()),
                        "mean_until_stop": float(dev_all.mean())}
    i_end = n
    sl = slice(i_start, i_end)
    est = {"window": [float(t[i_start]), float(t[i_end - 1] + dt)]}
    for comp, j in (("fx", 0), ("tz", 2)):
        est[comp] = component_metrics(log.wrench_true[sl, j], log.wrench_est[sl, j], dt)
    est["fy"] = {"rms_estimate": float(np.sqrt(np.mean(log.wrench_est[sl, 1] ** 2))),
                 "note": "the person applies no lateral force; in Mode 1 it would not be observable"}
    out["estimation"] = est
    tz = log.wrench_true[sl, 2]
    fx = log.wrench_true[sl, 0]
    out["person"] = {"max_force": float(fx.max()), "min_force": float(fx.min()),
                     "mean_force": float(fx.mean()), "max_abs_torque": float(np.abs(tz).max()),
                     "rms_torque": float(np.sqrt(np.mean(tz ** 2))),
                     "time_at_torque_limit": float(np.sum(np.abs(tz) >= 0.97 * p.max_torque) * dt),
                     "time_at_pull_limit": float(np.sum(fx <= 0.97 * p.min_force) * dt)
                     if p.min_force < 0 else 0.0}
    v = np.hypot(log.twist[sl, 0], log.twist[sl, 1])
    changes = np.flatnonzero(np.diff(log.mode)) + 1
    out["motion"] = {"mean_speed": float(v.mean()), "max_speed": float(v.max()),
                     "max_abs_yaw_rate": float(np.abs(log.twist[sl, 2]).max()),
                     "min_forward_speed_after_5s": float(log.twist[(t >= 5.0) & (np.arange(n) < i_release), 0].min())
                     if np.any((t >= 5.0) & (np.arange(n) < i_release)) else None,
                     "mode_changes": [{"t": float(t[c]), "from": int(log.mode[c - 1]),
                                       "to": int(log.mode[c])} for c in changes]}
    return out


def _path_summary(path: ReferencePath, description: dict[str, Any], config: Any) -> dict[str, Any]:
    kappa = np.abs(path.curvature)
    min_radius = float(1.0 / kappa.max()) if kappa.max() > 0 else math.inf
    try:
        r1 = float(config.to_params().supervisor.mode1_min_turn_radius)
    except AttributeError:
        r1 = float(getattr(getattr(config, "supervisor", None), "mode1_min_turn_radius", 0.5))
    return {**description, "polyline_length": path.length, "vertices": int(len(path.points)),
            "start": path.points[0].tolist(), "end": path.points[-1].tolist(),
            "min_turn_radius": min_radius, "mode1_min_turn_radius": r1,
            "followable_in_mode1": bool(min_radius >= r1)}


# ----------------------------------------------------------------------------------- run


def run(out_dir: Path, *, config=None, seed: int = 0, video: Path | None = None,
        progress: bool = False, **options) -> ScenarioResult:
    """Both runs (estimate, truth) of the path-following trial with the same seed; writes the
    run folder (module docstring) and returns a ScenarioResult.

    ``options``: ``time_limit`` [s] per run (60), ``sources`` (("estimate", "truth")),
    ``person`` (PathFollowerParams or a dict of its fields), ``path`` (a ReferencePath or a
    dict of s_path arguments: radius, lead, length, spacing), ``start_threshold`` [N] (1.5),
    ``stop_speed`` [m/s] (0.03), ``end_tolerance`` [m] (0.3), ``laser`` (False), ``figures``
    (True), ``bag`` (a new folder: the first source's run as a rosbag2 bag, see
    forceguide.bag). A bad value raises ValueError naming the option. Deterministic under ``seed``
    except ``summary["timing"]``."""
    check_options("path", options, _OPTIONS)
    check_seed(seed)
    time_limit = _number("time_limit", options.get("time_limit", TIME_LIMIT), strict=True)
    start_threshold = _number("start_threshold", options.get("start_threshold", START_THRESHOLD), strict=True)
    stop_speed = _number("stop_speed", options.get("stop_speed", STOP_SPEED), strict=True)
    end_tolerance = _number("end_tolerance", options.get("end_tolerance", END_TOLERANCE), strict=True)
    sources = _sources(options.get("sources", SOURCES))
    person = _person(options.get("person"))
    path, path_description = _path(options.get("path"))
    laser = bool(options.get("laser", False))
    bag = bag_target(options.get("bag"))
    cfg, source_text = _config(config)

    w0 = time.perf_counter()
    runs: dict[str, dict[str, Any]] = {}
    logs: dict[str, Any] = {}
    sim_meta: dict[str, Any] = {}
    timing: dict[str, Any] = {}
    for src in sources:
        log, follower, stopped, loop = simulate(src, config=cfg, seed=seed, path=path, person=person,
                                                time_limit=time_limit, stop_speed=stop_speed,
                                                laser=laser, progress=progress,
                                                keep_scans=bag is not None and src == sources[0])
        runs[src] = analyse_run(log, follower, stopped, loop.platform.pose().tolist(),
                                start_threshold=start_threshold, end_tolerance=end_tolerance)
        runs[src]["person_draws"] = {"speed": follower.speed, "k_speed": follower.k_speed,
                                     "k_yaw": follower.k_yaw}
        logs[src] = log
        timing[src] = {"wall_time_s": log.meta["wall_time"],
                       "real_time_factor": log.meta["real_time_factor"]}
        sim_meta = {"physics_timestep": log.meta["physics_timestep"],
                    "control_rate_hz": 1.0 / log.meta["dt"], "substeps": log.meta["substeps"],
                    "laser_rate_hz": log.meta["laser_rate_hz"],
                    "torque_noise_std": loop.platform.sim.torque_noise_std}
    w1 = time.perf_counter()

    out = run_dir(out_dir, NAME)
    files: dict[str, Any] = {"summary": "summary.json", "timeseries": {}}
    for k, src in enumerate(sources):
        name = "timeseries" if k == 0 else f"timeseries_{src}"
        write_log(out, logs[src], name=name)
        files["timeseries"][src] = [f"{name}.npz", f"{name}.csv"]
    if bag is not None:
        files["bag"] = write_bag(bag, logs[sources[0]], cfg, scenario=NAME, seed=seed, options={
            "source": sources[0], "time_limit": time_limit, "stop_speed": stop_speed,
            "laser": laser, "path": path_description})
    if options.get("figures", True):
        files["figures"] = path_figures(out, logs, path, seed)
    comparison = _compare(runs)
    summary: dict[str, Any] = {
        "scenario": NAME,
        "seed": int(seed),
        "config_source": source_text,
        "path": _path_summary(path, path_description, cfg),
        "person": asdict(person),
        "criteria": {"start_threshold_N": start_threshold, "stop_speed_m_s": stop_speed,
                     "end_tolerance_m": end_tolerance, "time_limit_s": time_limit,
                     "deviation_sampling_s": DEVIATION_STEP},
        "runs": runs,
        "comparison": comparison,
        "thesis": {"completion_time": THESIS, "participants": 7,
                   "note": "thesis section 4.6.1; its path's shape is not given"},
        "notes": [
            "estimation.tz.gain: in Mode 1 tyre friction carries part of a torque, so the wheels "
            "sense about half of it; the estimate-driven person twists harder "
            "(comparison.torque_effort_ratio_estimate_over_truth)",
            "estimation.fx: a torque applied while the wheels are steered for a bend also reads "
            "as a forward force (the unsensed axle forces of the steered wheels project on x): "
            "fx is biased up in bends, the estimate-driven platform speeds up there and the "
            "person holds it back (person.min_force)",
            "the run stops at stop_speed after the person let go, before the controller's own "
            "standstill (0.02 m/s) and its return to Mode 3",
        ],
        "sim": sim_meta,
        "files": files,
    }
    if video is not None:
        files["video"] = path_video(logs[sources[0]], out, video, path, summary, timing)
    timing["total_wall_time_s"] = time.perf_counter() - w0
    timing["simulation_wall_time_s"] = w1 - w0
    summary["timing"] = timing  # the only block that differs between two runs of the same seed
    write_json(out / "summary.json", summary)
    return ScenarioResult(NAME, summary, _lines(summary, out), out)


def _compare(runs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    if not {"estimate", "truth"} <= set(runs):
        return {}
    e, t = runs["estimate"], runs["truth"]
    out: dict[str, Any] = {}
    if e.get("completion_time") is not None and t.get("completion_time") is not None:
        out["completion_time_estimate_minus_truth"] = e["completion_time"] - t["completion_time"]
    if "deviation" in e and "deviation" in t:
        out["max_deviation_estimate_minus_truth"] = e["deviation"]["max"] - t["deviation"]["max"]
    if "person" in e and "person" in t and t["person"]["rms_torque"] > 0:
        out["torque_effort_ratio_estimate_over_truth"] = e["person"]["rms_torque"] / t["person"]["rms_torque"]
    return out


def _lines(summary: dict[str, Any], out: Path) -> list[str]:
    lines = []
    for src, r in summary["runs"].items():
        rtf = summary["timing"][src]["real_time_factor"]
        if r.get("completion_time") is None:
            lines.append(f"path ({src}): not completed ({r['end_reason']}); {rtf:.1f}x real time")
            continue
        d, e = r["deviation"], r["estimation"]
        lines.append(
            f"path ({src}): {r['completion_time']:.1f} s, end {'reached' if r['reached_end'] else 'NOT reached'}"
            f" ({r['end_distance']:.2f} m from it); deviation mean {d['mean']:.3f} m, max {d['max']:.3f} m; "
            f"fx nrmse {100 * e['fx']['nrmse']:.0f} % corr {e['fx']['correlation']:.2f}, "
            f"tz nrmse {100 * e['tz']['nrmse']:.0f} % gain {e['tz']['gain']:.2f}; {rtf:.1f}x real time")
    th = summary["thesis"]["completion_time"]
    lines.append(f"thesis: {th['truth']['mean_s']} s (sd {th['truth']['std_s']}) with F_APP, "
                 f"{th['estimate']['mean_s']} s (sd {th['estimate']['std_s']}) with F'_APP")
    lines.append(f"wrote {out}")
    return lines
