"""ROS parameters named as the TOML configuration: ``estimator.c_acc`` is ``[estimator] c_acc``.

Each node of the graph declares the configuration sections of its stage (:data:`NODE_SECTIONS`);
the graph gathers them into one :class:`~forceguide.config.Config`, so the schema's validation
(and its messages naming ``section.key``) applies to ROS parameters too. A parameters file is the
usual ROS YAML, for every node at once::

    /**:
      ros__parameters:
        estimator:
          c_acc: 0.0587
        shared_control:
          enabled: true

:func:`read_params_file` checks such a file against the schema before anything starts;
:func:`params_yaml` writes one from a Config (``forceguide ros params``).
"""
from __future__ import annotations

import math

from pathlib import Path
from typing import Any, Iterable, Mapping

from forceguide import _core
from forceguide.config import (PARAMS, SCHEMA, SECTIONS, STRUCTURAL, Config, ConfigError, config_from_mapping,
                               core_field)

__all__ = ["NODE_SECTIONS", "READ_ONLY", "ros_defaults", "read_params_file", "params_yaml",
           "declare_sections", "gather_config", "live", "read_only_reason", "with_parameters", "LiveParameters"]

#: The configuration sections each node of annex B owns (the stage it runs).
NODE_SECTIONS: Mapping[str, tuple[str, ...]] = {
    "user_force_control": ("geometry", "monitor", "estimator", "mode_selector", "motion_assistance",
                           "push_intent"),
    "local_avoidance": ("occupancy_map", "local_planner"),
    "shared_control": ("shared_control",),
    "walker_supervisor": ("supervisor", "controller", "ros"),
    "twist_to_icr": ("kinematics", "motion_control"),
    "azimut_sim": ("dea",),
}
assert sorted(s for v in NODE_SECTIONS.values() for s in v) == sorted(SECTIONS)


def ros_defaults() -> dict[str, dict[str, Any]]:
    """The graph's defaults: the configuration's, with shared control on (a ROS robot has its
    /scan; without one the watchdog stops the robot, so turn it off explicitly)."""
    return {"shared_control": {"enabled": True}}


def _merge(base: dict[str, dict[str, Any]], over: Mapping[str, Mapping[str, Any]]) -> dict:
    out = {s: dict(t) for s, t in base.items()}
    for section, table in over.items():
        out.setdefault(section, {}).update(table)
    return out


def read_params_file(path: str | Path, base: Mapping[str, Mapping[str, Any]] | None = None) -> Config:
    """The configuration a ROS parameters file gives, over ``base`` (``{section: {key:
    value}}``, default: the graph's defaults, :func:`ros_defaults`).

    Every ``ros__parameters`` block applies (``/**`` and node names alike); an unknown key, a
    wrong type or a value out of range raises ConfigError naming the file and the key."""
    import yaml

    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"cannot read parameters file {path}: {exc.strerror or exc}") from exc
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: malformed YAML: {exc}") from exc
    if not isinstance(document, dict):
        raise ConfigError(f"{path}: a ROS parameters file maps node names to "
                          f"{{ros__parameters: ...}}, got {type(document).__name__}")
    values = _merge({}, base) if base is not None else ros_defaults()
    for node, block in document.items():
        if not isinstance(block, dict) or "ros__parameters" not in block:
            raise ConfigError(f"{path}: {node}: expected a 'ros__parameters' mapping")
        table = block["ros__parameters"]
        if not isinstance(table, dict):
            raise ConfigError(f"{path}: {node}.ros__parameters must be a mapping")
        values = _merge(values, _sections(_flatten(table), f"{path}: {node}"))
    return config_from_mapping(values, str(path))


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{'a': {'b': 1}} and {'a.b': 1} both -> {'a.b': 1} (ROS accepts either spelling)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


_ROS_OWN = {"use_sim_time"}  # parameters every ROS node has


def _sections(flat: Mapping[str, Any], where: str) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, value in flat.items():
        if name in _ROS_OWN:
            continue
        section, _, key = name.partition(".")
        if not key:
            raise ConfigError(f"{where}: parameter {name!r} has no section (expected "
                              f"section.key, e.g. estimator.c_acc)")
        out.setdefault(section, {})[key] = value
    return out


def params_yaml(config: Config) -> str:
    """A ROS parameters file holding every value of ``config`` (for all nodes: ``/**``)."""
    lines = ["# forceguide ROS 2 parameters: the TOML configuration's keys, for every node.",
             "# Generated by `forceguide ros params`; docs/parameters.md explains each key.",
             "/**:", "  ros__parameters:"]
    values = config.to_dict()
    for section in SECTIONS:
        lines.append(f"    {section}:")
        for p in (p for p in SCHEMA if p.section == section):
            lines.append(f"      {p.key}: {_yaml_value(values[section][p.key])}")
    return "\n".join(lines) + "\n"


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


# ------------------------------------------------------------------------- node parameters


def _ros_value(value: Any) -> Any:
    """A configuration value as a ROS parameter: arrays of one type (ints become doubles where
    the schema takes numbers)."""
    if isinstance(value, (tuple, list)):
        if any(isinstance(v, float) for v in value):
            return [float(v) for v in value]
        return list(value)
    return value


#: How a read-only parameter is changed (what ``ros2 param describe`` shows, after the reason).
READ_ONLY = ("set it in a parameters file (`forceguide ros params`) and restart the graph with --params")

_READ_ONCE = "the node reads it once, as it starts"
_LIVE = ("takes effect at the next tick; refused, naming the reason, if the configuration it "
         "makes is invalid")


def live(p) -> bool:
    """A key ``ros2 param set`` may change on a running graph: the core's, and not structural
    (Controller.set_params takes it from the next tick, the state kept)."""
    return core_field(p) is not None and p.name not in STRUCTURAL


def read_only_reason(p) -> str:
    """Why a key is read-only on a running graph, and how to change it."""
    why = STRUCTURAL.get(p.name, _READ_ONCE)
    return f"read-only while the graph runs ({why}): {READ_ONLY}"


def declare_sections(node, sections: Iterable[str], config: Config, settable_live: bool = False) -> None:
    """Declare the node's parameters, one per key of ``sections``, at ``config``'s values (the
    parameters file's overrides, already in ``config``, win either way). With
    ``settable_live`` (the graph's nodes, whose on-set callback is :class:`LiveParameters`'s)
    the live keys (:func:`live`) may be set; every other key, and every key of a node without
    that callback (the simulator's), is read-only: ``ros2 param set`` is refused with rclpy's
    reason and the descriptor's, never accepted and then ignored."""
    from rcl_interfaces.msg import ParameterDescriptor

    values = config.to_dict()
    for section in sections:
        for p in (p for p in SCHEMA if p.section == section):
            settable = settable_live and live(p)
            descriptor = ParameterDescriptor(description=f"[{p.unit}] {p.reason}",
                                             additional_constraints=_LIVE if settable else read_only_reason(p),
                                             dynamic_typing=True, read_only=not settable)
            _add_range(descriptor, p)
            node.declare_parameter(p.name, _ros_value(values[section][p.key]), descriptor)


def _plain(raw: Any) -> Any:
    """A ROS parameter's value as the schema takes it (arrays as lists)."""
    return list(raw) if hasattr(raw, "__len__") and not isinstance(raw, str) else raw


def with_parameters(config: Config, parameters: Iterable[Any], source: str = "ros2 param set") -> Config:
    """``config`` with the ROS parameters (name, value) changed, validated as one configuration
    by the schema (ConfigError naming ``section.key``). Names that are no key (rclpy's own,
    such as use_sim_time) are left out."""
    values = config.to_dict()
    for parameter in parameters:
        if parameter.name in PARAMS:
            section, _, key = parameter.name.partition(".")
            values[section][key] = _plain(parameter.value)
    return config_from_mapping(values, source)


def _add_range(descriptor, p) -> None:
    """The schema check's interval as the descriptor's range (``ros2 param describe`` shows it),
    for the scalar numbers and whole numbers that have one."""
    bounds = getattr(p.check, "bounds", None)
    if bounds is None or p.kind not in ("number", "integer"):
        return
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange

    low, high = bounds
    if p.kind == "number":
        descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    else:  # the whole numbers inside the interval, within int64
        top = 2**63 - 1
        descriptor.integer_range = [IntegerRange(from_value=max(-top - 1, math.ceil(low)),
                                                 to_value=top if math.isinf(high) else math.floor(high), step=1)]


def gather_config(nodes: Iterable[Any], source: str = "ROS parameters") -> Config:
    """The configuration the nodes' declared parameters hold (validated by the schema)."""
    values: dict[str, dict[str, Any]] = {}
    for node in nodes:
        for section in NODE_SECTIONS[node.get_name()]:
            for p in (p for p in SCHEMA if p.section == section):
                values.setdefault(section, {})[p.key] = _plain(node.get_parameter(p.name).value)
    assert set(values) <= set(SECTIONS) and all(f"{s}.{k}" in PARAMS for s, t in values.items() for k in t)
    return config_from_mapping(values, source)


class LiveParameters:
    """``ros2 param set`` on a running graph: every node's on-set-parameters callback
    (:meth:`on_set`). A change is checked at once -- the schema's validation of the whole
    configuration it makes, then the core's ``Controller.set_params`` on a probe -- and refused
    with the reason, or accepted and handed to the controller at the start of the next tick
    (:meth:`apply`), never in the middle of one."""

    def __init__(self, config: Config, controller):
        self.config = config  # the configuration the graph runs, accepted changes included
        self.controller = controller
        self._pending = None  # ControllerParams accepted, for the next tick

    def on_set(self, parameters):
        from rcl_interfaces.msg import SetParametersResult

        try:
            candidate = with_parameters(self.config, parameters)
            params = candidate.to_params()  # the core's validate(), as the config's message
            _core.Controller(self.controller.params).set_params(params)  # the structural check
        except (ConfigError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.config, self._pending = candidate, params
        return SetParametersResult(successful=True)

    def apply(self) -> bool:
        """Before a tick: hands an accepted change to the controller (True if there was one)."""
        pending, self._pending = self._pending, None
        if pending is None:
            return False
        self.controller.set_params(pending)
        return True
