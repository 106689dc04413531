"""One trial of a sweep: the scenario it names (corridor, step, path), run in a worker, and its
result row (the metrics of sweep_spec.METRICS)."""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping

import numpy as np

from forceguide.config import config_from_mapping


from .sweep_spec import METRICS, _person, _split

def run_trial(trial: Mapping[str, Any]) -> dict[str, Any]:
    """Run one trial; its result row (``status`` "failed" with the error if it raised)."""
    wall0 = time.perf_counter()
    row: dict[str, Any] = {"trial": trial["id"], "scenario": trial["scenario"], "seed": trial["seed"],
                           **trial["params"]}
    try:
        metrics = _RUNNERS[trial["scenario"]](trial)
        row.update({"status": "ok", "error": ""})
        row.update({m: metrics.get(m, math.nan) for m in METRICS})
        row["sim_time"] = float(metrics["sim_time"])
    except Exception as exc:  # noqa: BLE001 - a failed trial is a result, not the end of a sweep
        row.update({"status": "failed", "error": f"{type(exc).__name__}: {exc}"})
        row.update({m: math.nan for m in METRICS})
        row["sim_time"] = math.nan
    row["wall_time"] = time.perf_counter() - wall0
    return row


def _nrmse(log, column: int, raw: bool = False) -> float:
    """NRMSE, while the person pushes (where the true wrench is not zero), of the wrench the
    controller acted on (Command.wrench: the estimate, the last consistent one while the wheels
    are not kinematically consistent), or with ``raw`` of the estimator's own output."""
    from .metrics import nrmse

    pushing = np.any(log.wrench_true != 0.0, axis=1)
    if pushing.sum() < 10:
        return math.nan
    estimate = log.wrench_est if raw or log.wrench_used is None else log.wrench_used
    return float(nrmse(estimate[pushing, column], log.wrench_true[pushing, column]))


def _corridor(trial) -> dict[str, float]:
    from .corridor import simulate

    config, person, scenario = _split(trial)
    layout = scenario.get("layout")
    options: dict[str, Any] = {}
    if scenario.get("random_corridor") is not None:  # corridor i of the random family, alone
        layout = _random_corridor(int(scenario["random_corridor"]))
        options["way_check"] = False  # a stress trial counts collisions, not reach
    kind = scenario.get("person_kind")
    if kind is not None:
        options["person"] = kind
    fault = scenario.get("fault", "none")
    if fault not in (None, "none"):
        options["faults"] = (fault,)
    if scenario.get("sensor_noise"):
        from forceguide.sim import SimParams

        options["sim"] = SimParams().with_sensor_noise()
    result = simulate(config=config_from_mapping(config), seed=trial["seed"], layout=layout,
                      shared_control=scenario.get("shared_control", True),
                      pusher=_person("corridor", person, kind), time_limit=trial["time_limit"],
                      figure=False, **options)
    s = result.summary
    report = s.get("fault") or {}
    return {"collided": float(s["outcome"] == "collided"), "completed": float(s["outcome"] == "reached_end"),
            "time": s["time"], "min_clearance": s["min_clearance_any"],
            "est_fx_nrmse": _nrmse(result.log, 0), "est_tz_nrmse": _nrmse(result.log, 2),
            "fault_to_flag": _or_nan(report.get("fault_to_flag_s")),
            "fault_to_stop": _or_nan(report.get("fault_to_stop_s")),
            "sim_time": result.log.meta["sim_time"]}


def _or_nan(value) -> float:
    return math.nan if value is None else float(value)


def _random_corridor(index: int):
    """Random corridor ``index`` of the stress family: drawn from ``default_rng([index])``,
    the same whatever else the sweep holds."""
    from .corridor import CorridorLayout

    if index < 0:
        raise ValueError(f"random_corridor must be >= 0, got {index}")
    return CorridorLayout.random(np.random.default_rng([int(index)]), index=int(index))


def _step(trial) -> dict[str, float]:
    from .step_response import simulate

    config, _, scenario = _split(trial)
    metrics, log = simulate(config=config_from_mapping(config), seed=trial["seed"],
                            force=scenario.get("force", 4.0), torque=scenario.get("torque", 0.0),
                            time_limit=trial["time_limit"])
    metrics["est_fx_nrmse"] = _nrmse(log, 0)
    metrics["sim_time"] = log.meta["sim_time"]
    return metrics


def _path(trial) -> dict[str, float]:
    from .path_following import analyse_run, simulate

    config, person, _ = _split(trial)
    log, follower, stopped, loop = simulate("estimate", config=config_from_mapping(config),
                                            seed=trial["seed"], person=_person("path", person),
                                            time_limit=trial["time_limit"])
    s = analyse_run(log, follower, stopped, loop.platform.pose().tolist())
    dev = s.get("deviation", {})
    return {"completed": float(s["reached_end"]), "completion_time": s["completion_time"],
            "mean_deviation": dev.get("mean", math.nan), "max_deviation": dev.get("max", math.nan),
            "est_fx_nrmse": _nrmse(log, 0), "est_tz_nrmse": _nrmse(log, 2),
            "sim_time": log.meta["sim_time"]}


_RUNNERS: dict[str, Callable[[Mapping[str, Any]], dict[str, float]]] = {
    "corridor": _corridor, "step": _step, "path": _path}
