"""TOML configuration of the force-guidance controller.

The defaults are table 4.2 of Fremy (2011) plus every value the thesis leaves open, chosen in
the core's headers (core/include/forceguide/*.hpp) for the reasons given there. One declarative
schema, ``SCHEMA``, drives loading, validation, ``forceguide config show``, the shipped
``examples/default.toml`` and ``docs/parameters.md`` (see :func:`parameters_markdown`).

Units are SI; angles are radians inside the code and degrees only in the user-facing keys,
whose names end in ``_deg``. A file overrides only the keys it names::

    [motion_assistance]
    m_ttf = 20.0   # a heavier virtual mass

    cfg = load_config("my.toml")
    params = cfg.to_params()      # forceguide._core.ControllerParams, validated by the core too
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import tomllib

__all__ = [
    "SCHEMA",
    "SECTIONS", "STRUCTURAL",
    "WHEEL_NAMES",
    "Config",
    "ConfigError",
    "PARAMS",
    "Param",
    "config_from_mapping",
    "core_field",
    "default_toml",
    "format_value",
    "load_config",
    "loads_config",
    "parameters_markdown",
]

from .checks import (KINDS, MAX_PATH_POINTS, WHEEL_NAMES, ConfigError, Param, _Invalid, _RAD,  # noqa: F401
                     _describe, format_value)
from .schema_force import FORCE_SCHEMA
from .schema_safety import SAFETY_SCHEMA, planner_relations
from .structural import STRUCTURAL, structural_markdown

#: Every key, in the order of docs/parameters.md: one declarative table (two files of it).
SCHEMA: tuple[Param, ...] = FORCE_SCHEMA + SAFETY_SCHEMA

#: Section name -> the core attribute of ControllerParams it fills ("" for config-only ones).
SECTIONS: Mapping[str, str] = MappingProxyType({
    "geometry": "geometry",
    "dea": "",
    "estimator": "estimator",
    "mode_selector": "mode_selector",
    "motion_assistance": "motion_assistance",
    "push_intent": "push_intent",
    "kinematics": "kinematics",
    "motion_control": "motion_control",
    "monitor": "monitor",
    "supervisor": "supervisor",
    "occupancy_map": "occupancy_map",
    "local_planner": "local_planner",
    "shared_control": "shared_control",
    "controller": "options",
    "ros": "",
})

#: Section -> the name of the core struct it fills, as the core's messages spell it.
_CORE_STRUCTS: Mapping[str, str] = MappingProxyType({
    "geometry": "Geometry", "estimator": "WrenchEstimatorParams",
    "mode_selector": "ModeSelectorParams", "motion_assistance": "MotionAssistanceParams",
    "push_intent": "PushIntentParams", "kinematics": "KinematicsParams",
    "motion_control": "MotionControlParams", "monitor": "InputMonitorParams",
    "supervisor": "SupervisorParams", "occupancy_map": "OccupancyMapParams",
    "local_planner": "LocalPlannerParams", "shared_control": "SharedControlParams",
    "controller": "ControllerOptions",
})

#: "section.key" -> its Param.
PARAMS: Mapping[str, Param] = MappingProxyType({p.name: p for p in SCHEMA})


# --------------------------------------------------------------------------------------------
# The configuration object.


class _Section:
    """Read-only attribute view of one section's values."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: Mapping[str, Any]):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", MappingProxyType(dict(values)))

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"config section [{self._name}] has no key {key!r}") from None

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("Config is read-only: write a TOML file and load it")

    def __repr__(self) -> str:
        items = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"<[{self._name}] {items}>"


class Config:
    """A validated, read-only configuration: ``cfg.estimator.c_acc``, ``cfg.value("a.b")``."""

    __slots__ = ("_values", "_path", "_sections")

    def __init__(self, values: Mapping[str, Any], path: Path | None = None):
        object.__setattr__(self, "_values", MappingProxyType(dict(values)))
        object.__setattr__(self, "_path", path)
        sections = {s: _Section(s, {p.key: values[p.name] for p in SCHEMA if p.section == s})
                    for s in SECTIONS}
        object.__setattr__(self, "_sections", MappingProxyType(sections))

    def __getattr__(self, section: str) -> _Section:
        try:
            return self._sections[section]
        except KeyError:
            raise AttributeError(f"no config section [{section}]") from None

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("Config is read-only: write a TOML file and load it")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and dict(self._values) == dict(other._values)

    def __hash__(self) -> int:
        return hash(tuple(self._values.items()))

    def __repr__(self) -> str:
        return f"Config(path={str(self._path) if self._path else None!r})"

    @property
    def path(self) -> Path | None:
        """The file it was loaded from (None: the defaults)."""
        return self._path

    def value(self, name: str) -> Any:
        """The value of ``section.key``."""
        return self._values[name]

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain dict {section: {key: value}}, lists for the per-wheel values."""
        out: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
        for p in SCHEMA:
            v = self._values[p.name]
            out[p.section][p.key] = list(v) if isinstance(v, tuple) else v
        return out

    def wheel_axes(self) -> list[tuple[float, float]]:
        """Steering axis A_i of each wheel in the robot frame [m]."""
        g = self.geometry
        return [(g.l_diag * math.cos(_RAD(a)), g.l_diag * math.sin(_RAD(a))) for a in g.alpha_deg]

    def geometry_table(self) -> dict[str, Any]:
        """Per-wheel geometry in the wheel order, plus the wheel radius (SI, angles in deg)."""
        g = self.geometry
        wheels = []
        for i, (ax, ay) in enumerate(self.wheel_axes()):
            wheels.append({
                "index": i, "name": WHEEL_NAMES[i], "axis_x": ax, "axis_y": ay,
                "alpha_deg": g.alpha_deg[i], "l_arm": g.l_arm[i], "arm_side": int(g.arm_side[i]),
                "steer_min_deg": g.steer_min_deg[i], "steer_max_deg": g.steer_max_deg[i],
            })
        return {"wheels": wheels, "wheel_radius": g.wheel_radius}

    def to_params(self):
        """The core's ControllerParams, validated by the core (ConfigError if it disagrees)."""
        from forceguide import _core

        params = _core.ControllerParams()
        params.geometry = self._core_geometry(_core)
        for section, attribute in SECTIONS.items():
            if not attribute or section == "geometry":
                continue
            struct = getattr(params, attribute)  # a copy: fill it, then assign it back
            for p in SCHEMA:
                target = core_field(p)
                if target is not None and target[0] == attribute:
                    setattr(struct, target[1], p.to_core(self._values[p.name]))
            setattr(params, attribute, struct)
        try:
            params.validate()
        except ValueError as exc:
            section = next((s for s, struct in _CORE_STRUCTS.items() if str(exc).startswith(struct)),
                           None)
            hint = f" (config section [{section}])" if section else ""
            raise ConfigError(f"{self._where()}the core rejects the parameters: {exc}{hint}") from exc
        return params

    def _core_geometry(self, _core):
        g = self.geometry
        wheels = []
        for i, (ax, ay) in enumerate(self.wheel_axes()):
            w = _core.WheelGeometry()
            w.axis_x, w.axis_y = ax, ay
            w.arm, w.arm_side = g.l_arm[i], float(g.arm_side[i])
            w.steer_min, w.steer_max = _RAD(g.steer_min_deg[i]), _RAD(g.steer_max_deg[i])
            wheels.append(w)
        geometry = _core.Geometry()
        geometry.wheels = wheels
        geometry.wheel_radius = g.wheel_radius
        return geometry

    def _where(self) -> str:
        return f"{self._path}: " if self._path else ""


# --------------------------------------------------------------------------------------------
# Loading and validation.


def load_config(path: str | Path | None = None) -> Config:
    """Load a TOML file over the defaults (None: the defaults). Raises ConfigError."""
    if path is None:
        return _build({}, None)
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")  # a byte-order mark (Windows editors) is no error
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    return loads_config(text, path)


def loads_config(text: str, path: Path | None = None) -> Config:
    """Parse TOML text over the defaults; ``path`` only names the source in messages."""
    where = f"{path}: " if path else ""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}malformed TOML: {exc}") from exc
    return _build(document, path)


def core_field(p: Param) -> tuple[str, str] | None:
    """(ControllerParams attribute, field) that the key fills, or None: ``p.core`` is a field of
    its own section's struct, or "attribute.field" of another's (the DEAs' K, which the
    estimator's compliance steer needs, stays one key of [dea])."""
    if not p.core:
        return None
    if "." in p.core:
        attribute, _, field = p.core.rpartition(".")
        return attribute, field
    attribute = SECTIONS[p.section]
    return (attribute, p.core) if attribute else None


def config_from_mapping(document: Mapping[str, Any], source: str | None = None) -> Config:
    """The configuration of a ``{section: {key: value}}`` mapping over the defaults (what a
    TOML file parses to; the ROS parameters are gathered into one). ``source`` names where the
    values came from in messages. Raises ConfigError."""
    return _build(document, Path(source) if source else None)


def _build(document: Mapping[str, Any], path: Path | None) -> Config:
    where = f"{path}: " if path else ""
    values = {p.name: _convert(p, p.default, where) for p in SCHEMA}
    for section, table in document.items():
        if section not in SECTIONS:
            raise ConfigError(f"{where}{_unknown_section(section, table)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{where}[{section}] must be a table of keys, got {_describe(table)}")
        for key, raw in table.items():
            name = f"{section}.{key}"
            if name not in PARAMS:
                keys = [p.key for p in SCHEMA if p.section == section]
                hint = difflib.get_close_matches(key, keys, n=1)
                tip = f"; did you mean {section}.{hint[0]}?" if hint else ""
                raise ConfigError(f"{where}unknown key {name}{tip}")
            values[name] = _convert(PARAMS[name], raw, where)
    _check_relations(values, where)
    return Config(values, path)


def _unknown_section(section: str, table: Any) -> str:
    if not isinstance(table, dict):  # a key written above every [section] header
        owners = [p.name for p in SCHEMA if p.key == section]
        tip = f"; did you mean {owners[0]} (under [{owners[0].split('.')[0]}])?" if owners else ""
        return f"top-level key {section!r}: every key belongs to a [section]{tip}"
    return f"unknown section [{section}]{_suggest(section, SECTIONS)}"


def _convert(p: Param, raw: Any, where: str) -> Any:
    if isinstance(raw, tuple):
        raw = list(raw)
    try:
        value = KINDS[p.kind](raw)
        p.check(value)
    except _Invalid as exc:
        raise ConfigError(f"{where}{p.name}: {exc}") from None
    return value


def _check_relations(values: Mapping[str, Any], where: str) -> None:
    """Checks that involve several keys, named after the one a user would change."""
    lows, highs = values["geometry.steer_min_deg"], values["geometry.steer_max_deg"]
    for i, (low, high) in enumerate(zip(lows, highs)):
        if high - low < 180.0:
            raise ConfigError(
                f"{where}geometry.steer_max_deg must be >= geometry.steer_min_deg + 180 (every "
                f"direction reachable): wheel {i} ({WHEEL_NAMES[i]}) steers in "
                f"[{format_value(low)}, {format_value(high)}] deg, {format_value(high - low)} deg wide")
    if values["monitor.statics_residual_jolt_max"] < values["monitor.statics_residual_max"]:
        raise ConfigError(f"{where}monitor.statics_residual_jolt_max must be >= "
                          "monitor.statics_residual_max (a jolt only widens the bound)")
    if values["occupancy_map.suspect_time"] > values["occupancy_map.memory_time"]:
        raise ConfigError(f"{where}occupancy_map.suspect_time must be <= occupancy_map.memory_time "
                          "(an obstacle must still be remembered to be found erased)")
    problem = planner_relations(values)
    if problem is not None:
        raise ConfigError(f"{where}{problem}")
    rho, gamma = values["push_intent.rho_max"], _RAD(values["push_intent.gamma_max_deg"])
    longest_arc = rho * gamma / math.sin(gamma)  # chord rho at bearing gamma on a tangent arc
    spacing = values["push_intent.path_spacing"]
    if math.ceil(longest_arc / spacing) > MAX_PATH_POINTS:
        raise ConfigError(
            f"{where}push_intent.path_spacing = {format_value(spacing)}: the longest path "
            f"({longest_arc:.3g} m, from rho_max and gamma_max_deg) needs more than "
            f"{MAX_PATH_POINTS} points; use a spacing >= {longest_arc / MAX_PATH_POINTS:.3g} m")


def _suggest(word: str, options) -> str:
    hint = difflib.get_close_matches(word, list(options), n=1)
    return f"; did you mean [{hint[0]}]?" if hint else ""


# --------------------------------------------------------------------------------------------
# Generated documents.


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return f'"{value}"'
    return str(value)


def default_toml() -> str:
    """The defaults as a commented TOML file (examples/default.toml)."""
    lines = ["# forceguide configuration: the defaults (table 4.2 of Fremy 2011 + chosen values).",
             "# Generated by forceguide.config.default_toml(); a file may name only the keys it",
             "# changes. Units in brackets; see docs/parameters.md for the reasons."]
    for section in SECTIONS:
        lines += ["", f"[{section}]"]
        for p in (p for p in SCHEMA if p.section == section):
            lines.append(f"# {p.reason}")
            lines.append(f"{p.key} = {_toml_value(p.default)}  # [{p.unit}] {p.source}")
    return "\n".join(lines) + "\n"


def parameters_markdown() -> str:
    """docs/parameters.md, generated from SCHEMA (tests check that the file is up to date)."""
    out = [
        "# Parameters",
        "",
        "<!-- Generated by forceguide.config.parameters_markdown(): edit the schema in",
        "     python/forceguide/config.py, then run `forceguide config docs --out docs/parameters.md`. -->",
        "",
        "The controller reads one TOML file (`forceguide ... --config FILE`); a file names only",
        "the keys it changes, the others keep the defaults below. `examples/default.toml` lists",
        "them all. Defaults are table 4.2 of Fremy (2011) where the thesis gives a value",
        "(*source* `table 4.2`), and otherwise values chosen for this project (*source*",
        "`chosen`). Units are SI; angles are degrees only in keys ending in `_deg`.",
        "Per-wheel values follow the wheel order 0 front-left, 1 rear-left, 2 rear-right,",
        "3 front-right; a `number or 4 numbers` key takes one value for all wheels or a list.",
        *structural_markdown(),
    ]
    for section in SECTIONS:
        core = SECTIONS[section]
        target = (f"Fills `ControllerParams.{core}`." if core else
                  "Not passed to the controller (read by the tools that need it).")
        out += ["", f"## [{section}]", "", target, "",
                "| key | default | unit | source | kind | valid | reason |",
                "|---|---|---|---|---|---|---|"]
        for p in (p for p in SCHEMA if p.section == section):
            cells = [f"`{p.key}`", format_value(p.default), p.unit, p.source, p.kind,
                     (p.check.__doc__ or "").strip(), p.reason]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(out) + "\n"


