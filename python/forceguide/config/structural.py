"""The structural keys: those a running Controller cannot take (docs/parameters.md)."""
from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

from .schema_force import FORCE_SCHEMA

_GEOMETRY = "the platform itself: the set points, the ICR, the statics and the odometry are in its coordinates"
_FILTERS = "the torque and acceleration filters' state is in the coordinates of their coefficients"
_GRID = "the grid and its buffers are sized by it"
_LASER = "the polar table of the scan's geometry is built for it"
_ROLLOUTS = "the roll-outs' and the wavefronts' buffers are sized by it"
_BODY = "the planner's footprint, and the margin floor carried over against it"

#: The keys a running Controller cannot take (Controller.set_params refuses them, naming the
#: core's field; a ROS parameter of one is read-only): they size buffers or give the state its
#: meaning. The core's list is require_same_structure (core/include/forceguide/controller.hpp);
#: tests/test_controller_state.py checks the two agree key by key.
STRUCTURAL: Mapping[str, str] = MappingProxyType({
    **{f"geometry.{p.key}": _GEOMETRY for p in FORCE_SCHEMA if p.section == "geometry"},
    "kinematics.icr_length_scale": "the ICR's sphere is scaled by it: the set points and the ICR are in its coordinates",
    **{f"estimator.{key}": _FILTERS for key in
       ("torque_cutoff", "torque_ripple_db", "accel_filter", "accel_cutoff", "accel_ripple_db")},
    **{f"occupancy_map.{key}": _GRID for key in ("resolution", "size", "clearance_cap")},
    **{f"occupancy_map.{key}": _LASER for key in ("laser_x", "laser_y", "laser_yaw_deg")},
    "occupancy_map.footprint_half_x": "the map's cells under the robot are listed for it",
    "occupancy_map.footprint_half_y": "the map's cells under the robot are listed for it",
    **{f"local_planner.{key}": _ROLLOUTS for key in
       ("curvature_samples", "return_samples", "reach", "step", "unknown_cost", "blocked_cost")},
    **{f"local_planner.{key}": _BODY for key in ("chassis_half_x", "chassis_half_y", "wheel_width", "safety_margin")},
})


def structural_markdown() -> list[str]:
    """docs/parameters.md's section on changing parameters while the controller runs."""
    return [
        "",
        "## Changing parameters while the controller runs",
        "",
        "`Controller.set_params(params)` (and `ros2 param set` on the live graph) takes a new",
        "set from the next tick on, keeping the state: the virtual velocity, the filters, the",
        "pose, the map. The whole set is validated first; an invalid one is refused naming the",
        "field, and nothing changes. So is a change of a *structural* key, which sizes buffers or",
        "gives the state its meaning: it needs a new controller (a restart). Every other key may",
        "change. `Controller.snapshot()` and `restore(state)` refuse a state of other structural",
        "keys alike. The structural keys:",
        "",
        "| key | why |",
        "|---|---|",
        *(f"| `{name}` | {why} |" for name, why in STRUCTURAL.items()),
    ]
