"""A sweep's spec (TOML: the scenario, its axes, the design) and the trials it stands for, each
with a stable id; checked before anything runs (every value a trial would use)."""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from forceguide.config import PARAMS, ConfigError, config_from_mapping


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
