"""Sweeps: thousands of simulated trials over people, layouts and parameters (``forceguide sweep``).

A sweep is a TOML spec (see ``examples/sweep.toml`` and docs/sweeps.md)::

    [sweep]
    name = "virtual-mass"
    scenario = "corridor"      # corridor | step | path
    design = "grid"            # grid: every combination; random: `samples` draws
    seeds = 3                  # the simulated people per point: 0..2 (or a list)
    time_limit = 20.0          # [s] of simulated time per trial

    [axes]
    layout = [1, 4, 7]                           # corridor layout K
    "person.force" = [6.0, 8.0, 10.0]            # the simulated person's parameters
    "motion_assistance.m_ttf" = [5.0, 10.0, 20.0]  # any key of the configuration

Each trial is (scenario, a value per axis, seed); its id is a hash of exactly that, so a trial
runs once per output folder: its result is written (atomically) to ``trials/<id>.json`` the
moment it ends, a rerun skips every trial that has one, and Ctrl-C loses nothing finished. At
the end (or at the interruption) ``results.csv`` holds one row per trial of the spec, and
``report.md`` the figures (:mod:`forceguide.experiments.sweep_report`).

Backends run the same :func:`run_trial`: a local process pool (every core by default) or Ray
(``backend="ray"``, an existing cluster at ``address`` or a local instance bound to 127.0.0.1).
A trial is a deterministic function of its spec, so both give the same results.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from forceguide.config import PARAMS, ConfigError, config_from_mapping

from .runs import atomic_path, jsonable, write_json
from .sweep_backends import make_backend

__all__ = ["SpecError", "SweepSpec", "load_spec", "parse_spec", "trials", "run_trial", "run_sweep",
           "SweepSummary", "METRICS", "SCENARIOS"]

SCENARIOS = ("corridor", "step", "path")
DESIGNS = ("grid", "random")

#: Metric columns of results.csv, in order (empty where a scenario has none).
METRICS = ("collided", "completed", "time", "min_clearance", "est_fx_nrmse", "est_tz_nrmse",
           "fault_to_flag", "fault_to_stop",
           "rise_time", "settling_time", "overshoot", "oscillation", "final_speed",
           "yaw_rise_time", "yaw_oscillation", "completion_time", "mean_deviation", "max_deviation")
BASE_COLUMNS = ("trial", "scenario", "seed", "status", "error", "wall_time", "sim_time")

#: Axes that are neither a configuration key nor a person's parameter.
_SCENARIO_AXES = {"corridor": {"layout", "shared_control", "random_corridor", "person_kind", "fault",
                                "sensor_noise"},
                   "step": {"force", "torque"}, "path": set()}

_STEP_MIN_TIME = 1.5  # [s] step_response.simulate's default start (0.5 s) + 1 s
_SWEEP_KEYS = {"name", "scenario", "design", "samples", "draw_seed", "seeds", "time_limit", "config"}


class SpecError(ValueError):
    """A sweep spec that cannot run; the message names the file and the key."""


# ------------------------------------------------------------------------------------ spec


@dataclass(frozen=True)
class SweepSpec:
    name: str
    scenario: str
    design: str
    axes: Mapping[str, Any]           #: grid: lists of values; random: lists or {min, max[, log]}
    seeds: tuple[int, ...]
    time_limit: float
    samples: int = 0                  #: random design: points drawn
    draw_seed: int = 0                #: random design: the draws' generator
    config: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)  #: fixed overrides
    text: str = ""                    #: the spec as written

    @property
    def trial_count(self) -> int:
        points = self.samples if self.design == "random" else math.prod(len(v) for v in self.axes.values())
        return points * len(self.seeds)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a spec file (SpecError naming the bad key)."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")  # a byte-order mark is no error
    except OSError as exc:
        raise SpecError(f"cannot read sweep spec {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    return parse_spec(text, source=str(path), base_dir=path.parent)


def parse_spec(text: str, source: str = "spec", base_dir: Path | None = None) -> SweepSpec:
    from forceguide.config import tomllib

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: malformed TOML: {exc}") from None
    unknown = sorted(set(doc) - {"sweep", "axes", "config"})
    if unknown:
        raise SpecError(f"{source}: unknown table(s) {unknown}; a spec has [sweep], [axes] and "
                        "optionally [config]")
    head = _table(doc, "sweep", source)
    for key in sorted(set(head) - _SWEEP_KEYS):
        raise SpecError(f"{source}: unknown key sweep.{key} (valid: {', '.join(sorted(_SWEEP_KEYS))})")
    scenario = _choice(head, "scenario", SCENARIOS, source, required=True)
    design = _choice(head, "design", DESIGNS, source, default="grid")
    name = head.get("name", Path(source).stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(f"{source}: sweep.name must be a non-empty name without '/', got {name!r}")
    seeds = _seeds(head.get("seeds", 1), source)
    time_limit = head.get("time_limit", 20.0)
    if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) or not 0 < time_limit <= 3600:
        raise SpecError(f"{source}: sweep.time_limit must be a number of seconds in (0, 3600], "
                        f"got {time_limit!r}")
    if scenario == "step" and not time_limit > _STEP_MIN_TIME:  # what step_response.simulate needs
        raise SpecError(f"{source}: sweep.time_limit must exceed {_STEP_MIN_TIME} s for the step "
                        f"scenario (the push starts at 0.5 s and needs 1 s), got {time_limit!r}")
    samples = head.get("samples", 0)
    if design == "random":
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise SpecError(f"{source}: sweep.samples must be a positive integer for design = "
                            f"\"random\", got {samples!r}")
    elif "samples" in head:
        raise SpecError(f"{source}: sweep.samples applies to design = \"random\" only")
    draw_seed = head.get("draw_seed", 0)
    if isinstance(draw_seed, bool) or not isinstance(draw_seed, int):
        raise SpecError(f"{source}: sweep.draw_seed must be an integer, got {draw_seed!r}")
    config = _fixed_config(doc, head, source, base_dir)
    axes = _table(doc, "axes", source)
    if not axes:
        raise SpecError(f"{source}: [axes] is empty: name at least one axis")
    for axis, values in axes.items():
        _check_axis(axis, values, scenario, design, source)
    spec = SweepSpec(name=name, scenario=scenario, design=design, axes=axes, seeds=seeds,
                     time_limit=float(time_limit), samples=int(samples), draw_seed=int(draw_seed),
                     config=config, text=text)
    # each point's configuration and person before anything runs (the seeds change neither);
    # beyond CHECKED_POINTS a bad point fails its own trials, with the reason in results.csv
    for point in itertools.islice(_points(spec), CHECKED_POINTS):
        _check_trial({"scenario": spec.scenario, "params": point, "config": spec.config}, source)
    return spec


def _table(doc: Mapping, name: str, source: str) -> dict:
    table = doc.get(name, {})
    if not isinstance(table, dict):
        raise SpecError(f"{source}: [{name}] must be a table")
    if name == "sweep" and name not in doc:
        raise SpecError(f"{source}: no [sweep] table (it names the scenario)")
    return table


def _choice(head, key, choices, source, required=False, default=None):
    if key not in head:
        if required:
            raise SpecError(f"{source}: sweep.{key} is required: one of {', '.join(choices)}")
        return default
    if head[key] not in choices:
        raise SpecError(f"{source}: sweep.{key} must be one of {', '.join(choices)}, got {head[key]!r}")
    return head[key]


def _seeds(value, source) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
        return tuple(range(value))
    if (isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool)
                                                   and v >= 0 for v in value)
            and len(set(value)) == len(value)):
        return tuple(value)
    raise SpecError(f"{source}: sweep.seeds must be a count >= 1 or a list of distinct seeds >= 0, "
                    f"got {value!r}")


def _fixed_config(doc, head, source, base_dir) -> dict:
    """[config] tables (and a sweep.config TOML file under them): fixed for every trial."""
    from forceguide.config import load_config

    values: dict[str, dict[str, Any]] = {}
    if "config" in head:
        file = Path(head["config"])
        if not file.is_absolute() and base_dir is not None:
            file = base_dir / file
        try:
            base = load_config(file)
        except ConfigError as exc:
            raise SpecError(f"{source}: sweep.config: {exc}") from None
        values = {s: dict(t) for s, t in base.to_dict().items()}
    for section, table in _table(doc, "config", source).items():
        if not isinstance(table, dict):
            raise SpecError(f"{source}: [config.{section}] must be a table")
        values.setdefault(section, {}).update(table)
    try:
        config_from_mapping(values, f"{source} [config]")
    except ConfigError as exc:
        raise SpecError(str(exc)) from None
    return values


def _person_fields(scenario: str) -> set[str]:
    if scenario == "corridor":  # the walker's (the default person) and the old pusher's
        from forceguide.sim.people import BlindfoldedParams, WalkingPusherParams

        return {f.name for f in fields(WalkingPusherParams)} | {f.name for f in fields(BlindfoldedParams)}
    if scenario == "path":
        from forceguide.sim.people import PathFollowerParams as P
    else:
        return set()
    return {f.name for f in fields(P)}


def _check_axis(axis: str, values: Any, scenario: str, design: str, source: str) -> None:
    where = f"{source}: axes.{axis}"
    if axis.startswith("person."):
        known = _person_fields(scenario)
        if axis[7:] not in known:
            raise SpecError(f"{where}: the {scenario} scenario's person has no parameter "
                            f"{axis[7:]!r} (has: {', '.join(sorted(known)) or 'none'})")
        for value in values if isinstance(values, list) else ():
            try:  # the person itself says whether it takes the value (not every trial, later)
                _person(scenario, {axis[7:]: value})
            except (TypeError, ValueError) as exc:
                raise SpecError(f"{where}: {value!r}: {exc}") from None
    elif "." in axis:
        if axis not in PARAMS:
            import difflib

            hint = difflib.get_close_matches(axis, list(PARAMS), n=1)
            raise SpecError(f"{where}: not a configuration key" + (f"; did you mean {hint[0]}?" if hint else ""))
    elif axis not in _SCENARIO_AXES[scenario]:
        raise SpecError(f"{where}: the {scenario} scenario has no axis {axis!r} (its own: "
                        f"{', '.join(sorted(_SCENARIO_AXES[scenario])) or 'none'}; or a "
                        "configuration key section.key, or person.<parameter>)")
    if isinstance(values, list):
        if not values:
            raise SpecError(f"{where}: an empty list of values")
        _check_scenario_values(axis, values, where)
        if len({json.dumps(v) for v in values}) != len(values):
            raise SpecError(f"{where}: repeated values")
        return
    if design == "random" and isinstance(values, dict):
        bad = sorted(set(values) - {"min", "max", "log", "integer"})
        if bad or "min" not in values or "max" not in values:
            raise SpecError(f"{where}: a random range is {{min = a, max = b}} (optionally log = "
                            f"true, integer = true), got {values!r}")
        low, high = values["min"], values["max"]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high)) \
                or not low < high or (values.get("log") and low <= 0):
            raise SpecError(f"{where}: needs min < max (and min > 0 with log = true), got {values!r}")
        return
    raise SpecError(f"{where}: expected a list of values" +
                    (" or {min, max}" if design == "random" else "") + f", got {values!r}")


def _check_scenario_values(axis: str, values: list, where: str) -> None:
    """Values a trial would only reject when it runs: rejected with the spec instead."""
    if axis == "fault":
        from forceguide.sim.faults import parse_fault

        for v in values:
            if v != "none":
                try:
                    parse_fault(str(v))
                except ValueError as exc:
                    raise SpecError(f"{where}: {exc}") from None
    elif axis == "person_kind":
        from .corridor_people import PERSONS

        bad = [v for v in values if v not in PERSONS]
        if bad:
            raise SpecError(f"{where}: {bad[0]!r} is not a person ({', '.join(PERSONS)})")
    elif axis == "random_corridor":
        bad = [v for v in values if isinstance(v, bool) or not isinstance(v, int) or v < 0]
        if bad:
            raise SpecError(f"{where}: a random corridor is an integer index >= 0, got {bad[0]!r}")


# ---------------------------------------------------------------------------------- trials


#: parse_spec checks this many points (their configuration and person) before anything runs.
CHECKED_POINTS = 5_000
#: A dry run lists trials up to this many to count those already finished; beyond, it counts.
DRY_RUN_LISTING = 200_000


def trial_count(spec: SweepSpec) -> int:
    """How many trials the spec holds, without making them (a 1e6-trial spec took 3 min and
    389 MB to list)."""
    points = math.prod(len(v) for v in spec.axes.values()) if spec.design == "grid" else spec.samples
    return int(points) * len(spec.seeds)


def _points(spec: SweepSpec) -> Iterable[dict[str, Any]]:
    """The spec's points, one at a time, in their fixed order (grid order or draws)."""
    names = list(spec.axes)
    if spec.design == "grid":
        for combo in itertools.product(*spec.axes.values()):
            yield dict(zip(names, combo))
        return
    rng = np.random.default_rng(spec.draw_seed)
    for _ in range(spec.samples):
        yield {a: _draw(rng, spec.axes[a]) for a in names}


def trials(spec: SweepSpec) -> list[dict[str, Any]]:
    """Every trial of the spec, in a fixed order: points (grid order or draws) x seeds."""
    out = []
    for point in _points(spec):
        for seed in spec.seeds:
            trial = {"scenario": spec.scenario, "params": point, "seed": int(seed),
                     "time_limit": spec.time_limit, "config": spec.config}
            trial["id"] = trial_id(trial)
            out.append(trial)
    return out


def _draw(rng: np.random.Generator, values: Any) -> Any:
    if isinstance(values, list):
        return values[int(rng.integers(len(values)))]
    low, high = float(values["min"]), float(values["max"])
    x = math.exp(rng.uniform(math.log(low), math.log(high))) if values.get("log") else rng.uniform(low, high)
    return int(round(x)) if values.get("integer") else float(x)


def trial_id(trial: Mapping[str, Any]) -> str:
    """A hash of what determines the trial's result (not of the sweep it belongs to)."""
    key = {k: trial[k] for k in ("scenario", "params", "seed", "time_limit", "config")}
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _split(trial: Mapping[str, Any]) -> tuple[dict, dict, dict]:
    """(configuration mapping, person parameters, scenario parameters) of a trial."""
    config = {s: dict(t) for s, t in trial["config"].items()}
    person, scenario = {}, {}
    for axis, value in trial["params"].items():
        if axis.startswith("person."):
            person[axis[7:]] = value
        elif "." in axis:
            section, key = axis.split(".", 1)
            config.setdefault(section, {})[key] = value
        else:
            scenario[axis] = value
    return config, person, scenario


def _check_trial(trial: Mapping[str, Any], source: str) -> None:
    config, person, scenario = _split(trial)
    axes = ", ".join(f"{a} = {v!r}" for a, v in trial["params"].items())
    try:
        config_from_mapping(config, source).to_params()
    except ConfigError as exc:
        raise SpecError(f"{source}: the point {axes}: {exc}") from None
    try:
        _person(trial["scenario"], person)
        if "layout" in scenario:
            from .corridor import layout_positions

            layout_positions(scenario["layout"])
        if "shared_control" in scenario and not isinstance(scenario["shared_control"], bool):
            raise ValueError(f"shared_control must be true or false, got {scenario['shared_control']!r}")
        for key in ("force", "torque"):
            if key in scenario and (isinstance(scenario[key], bool) or not isinstance(scenario[key], (int, float))):
                raise ValueError(f"{key} must be a number, got {scenario[key]!r}")
    except (TypeError, ValueError) as exc:
        raise SpecError(f"{source}: the point {axes}: {exc}") from None


def _person(scenario: str, values: Mapping[str, Any], kind: str | None = None):
    from dataclasses import replace

    if scenario == "corridor":  # corridor.person_params owns which person a set of fields means
        from .corridor_people import person_params

        return person_params(kind, dict(values) or None)[1]
    if scenario == "path":
        from forceguide.sim.people import PathFollowerParams

        params = replace(PathFollowerParams(), **values)
        params.validate()
        return params
    return None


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


# -------------------------------------------------------------------------------- running


@dataclass
class SweepSummary:
    name: str
    out_dir: Path
    trials: int            #: in the spec
    done: int              #: with a result (this run or before)
    ran: int               #: run now
    skipped: int           #: finished before, not run again
    failed: int
    interrupted: bool
    backend: str
    workers: int
    wall_time: float       #: of this run [s]
    trials_per_minute: float  #: of this run's trials
    #: simulated seconds per second a worker spent on a trial, over this run's trials (NaN: none)
    real_time_factor: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}

    def one_line(self) -> str:
        state = "interrupted" if self.interrupted else "done"
        return (f"sweep {self.name}: {state}: {self.done}/{self.trials} trials "
                f"({self.ran} run now, {self.skipped} finished before, {self.failed} failed) "
                f"in {self.wall_time:.1f} s on {self.workers} {self.backend} worker(s): "
                f"{self.trials_per_minute:.1f} trials/min, {self.real_time_factor:.1f}x real time per worker")


def _result_path(out_dir: Path, tid: str) -> Path:
    return out_dir / "trials" / f"{tid}.json"


def finished(out_dir: Path, spec_trials: Iterable[Mapping[str, Any]]) -> dict[str, dict]:
    """The results already written for these trials (unreadable files are run again)."""
    out = {}
    for trial in spec_trials:
        path = _result_path(out_dir, trial["id"])
        if path.exists():
            try:
                out[trial["id"]] = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
    return out


def run_sweep(spec: SweepSpec, out_dir: str | Path, *, backend: str = "local",
              workers: int | None = None, address: str | None = None, progress: bool = True,
              report: bool = True, on_result: Callable[[dict], None] | None = None) -> SweepSummary:
    """Run the spec's unfinished trials into ``out_dir``; write results.csv (and the report).

    KeyboardInterrupt (Ctrl-C) stops the backend; what finished is kept and tabulated, and the
    summary says ``interrupted``."""
    out_dir = Path(out_dir)
    runner = make_backend(backend, workers=workers, address=address)  # bad options: nothing written
    (out_dir / "trials").mkdir(parents=True, exist_ok=True)
    all_trials = trials(spec)
    done = finished(out_dir, all_trials)
    todo = [t for t in all_trials if t["id"] not in done]
    write_json(out_dir / "spec.json", {"name": spec.name, "scenario": spec.scenario,
                                       "axes": list(spec.axes), "trials": len(all_trials)})
    with atomic_path(out_dir / "spec.toml") as tmp:
        tmp.write_text(spec.text, encoding="utf-8")
    bar = _progress(len(all_trials), len(done), spec.name, progress)
    failed = sum(1 for r in done.values() if r.get("status") != "ok")
    ran = 0
    simulated = worked = 0.0  # of this run's trials that simulated
    interrupted = False
    wall0 = time.perf_counter()
    try:
        for row in runner.run(todo, run_trial):
            for m in METRICS:  # a worker that died yields no metrics
                row.setdefault(m, math.nan)
            write_json(_result_path(out_dir, row["trial"]), row)
            done[row["trial"]] = row
            ran += 1
            failed += row["status"] != "ok"
            if math.isfinite(row.get("sim_time", math.nan)):
                simulated += row["sim_time"]
                worked += row["wall_time"]
            bar.update(1)
            bar.set_postfix(failed=failed, refresh=False)
            if on_result is not None:
                on_result(row)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        runner.close()
        bar.close()
    wall = time.perf_counter() - wall0
    summary = SweepSummary(name=spec.name, out_dir=out_dir, trials=len(all_trials), done=len(done),
                           ran=ran, skipped=len(all_trials) - len(todo), failed=failed,
                           interrupted=interrupted, backend=backend, workers=runner.workers,
                           wall_time=wall, trials_per_minute=60.0 * ran / wall if wall > 0 else 0.0,
                           real_time_factor=simulated / worked if worked > 0 else math.nan)
    rows = [done[t["id"]] for t in all_trials if t["id"] in done]
    write_results(out_dir / "results.csv", rows, list(spec.axes))
    write_json(out_dir / "summary.json", summary.as_dict())
    if report and rows:
        from .sweep_report import write_report

        write_report(out_dir / "results.csv", out_dir, axes=list(spec.axes),
                     title=f"Sweep {spec.name} ({spec.scenario})", spec_text=spec.text,
                     summary=summary.as_dict())
    return summary


def _progress(total: int, initial: int, name: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=f"sweep {name}", unit="trial",
                disable=not enabled, dynamic_ncols=True, smoothing=0.1)


def write_results(path: Path, rows: Sequence[Mapping[str, Any]], axes: Sequence[str]) -> Path:
    """results.csv: the base columns, the axes, the metrics; one row per trial (atomic)."""
    import csv

    columns = list(BASE_COLUMNS[:3]) + list(axes) + list(BASE_COLUMNS[3:]) + list(METRICS)
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])
    return path


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(jsonable(value))
