"""The schema, second half: the safety, navigation and ROS keys (supervisor, occupancy_map,
local_planner, shared_control, controller, ros), in the order of docs/parameters.md."""
from __future__ import annotations

from .checks import (Param, _RAD, _check, _p, anything, frame_name, half_open, namespace,
                     non_negative, positive)

SAFETY_SCHEMA: tuple[Param, ...] = (
    # supervisor
    _p("supervisor", "mode1_min_turn_radius", 0.5, "m", "chosen",
       "Mode 1 keeps the ICR on the lateral axis at |y| >= this, outside the chassis",
       check=positive),
    _p("supervisor", "mode2_min_turn_radius", 0.5, "m", "chosen",
       "Mode 2 keeps the ICR on the longitudinal axis at |x| >= this", check=positive),
    _p("supervisor", "mode2_margin_deg", 2.0, "deg", "chosen",
       "Mode 2's wheels point this far inside the 90 deg end of the steering range (on the hinge "
       "limit the joint stop takes part of the sensed moment); Mode 2's axis is tilted by it",
       check=_check("in [0, 15)", lambda v: 0 <= v < 15), core="mode2_margin", to_core=_RAD),
    # occupancy_map (section 4.5.5, fig. 4.10)
    _p("occupancy_map", "resolution", 0.1, "m", "thesis 4.6.2", "cell size of the local map",
       check=positive),
    _p("occupancy_map", "size", 7.0, "m", "chosen",
       "side of the robot-centred grid: 3.5 m ahead, so that the way around a first obstacle is "
       "chosen seeing the next (at 5 m, 7 of 90 corridor runs with a way stopped)",
       check=positive),
    _p("occupancy_map", "median_window", 5, "beams", "chosen",
       "median filter over neighbouring beams (odd): removes single-beam outliers",
       kind="integer", check=_check("odd, in [1, 31]", lambda v: v % 2 == 1 and 1 <= v <= 31)),
    _p("occupancy_map", "max_range", 5.6, "m", "chosen",
       "laser range (Hokuyo URG-04LX): a reading at or beyond it means no obstacle there",
       check=positive),
    _p("occupancy_map", "inf_is_no_return", False, "-", "chosen",
       "+inf means no return within range (REP-117), as the laser's driver says; off, +inf is "
       "invalid and clears nothing (Nav2's inf_is_valid): a covered laser is not open space",
       kind="boolean", check=anything),
    _p("occupancy_map", "suspect_time", 1.0, "s", "chosen",
       "a scan whose no-return beams would erase obstacles seen less than this long ago is "
       "suspect: they are kept, the scan is not fresh (a laser fault; stopped once stale)",
       check=non_negative),
    _p("occupancy_map", "suspect_cells", 3, "cells", "chosen",
       "... when it would erase at least this many cells (a median filter may see past an "
       "obstacle's edge cell)",
       kind="integer", check=_check("in [1, 1000]", lambda v: 1 <= v <= 1000)),
    _p("occupancy_map", "min_range", 0.02, "m", "chosen", "shorter returns are invalid",
       check=non_negative),
    _p("occupancy_map", "memory_time", 30.0, "s", "chosen",
       "obstacles are remembered this long after last seen (long: forgetting a wall beside the "
       "robot is what hurts; an obstacle seen gone is forgotten at once)", check=non_negative),
    _p("occupancy_map", "free_memory_time", 10.0, "s", "chosen",
       "cells seen free are trusted this long once out of view; out of view, space never seen "
       "free (or not recently) blocks like unknown space in view", check=non_negative),
    _p("occupancy_map", "shadow_memory_time", 3.0, "s", "chosen",
       "... and this long in a shadow the laser has in view but cannot see into (behind the "
       "obstacle being passed, where it looked a moment ago)", check=non_negative),
    _p("occupancy_map", "initial_free_radius", 0.6, "m", "chosen",
       "at the first scan the disc of this radius about P counts as seen free: the robot was "
       "placed there and turns in place within it (chassis and wheels reach 0.39 m, plus the "
       "planner's margin and a map cell)",
       check=non_negative),
    _p("occupancy_map", "laser_x", 0.27, "m", "chosen",
       "laser origin ahead of P: 2 cm ahead of the 0.25 m chassis front, as the simulator mounts it",
       check=anything),
    _p("occupancy_map", "laser_y", 0.0, "m", "chosen", "laser origin left of P", check=anything),
    _p("occupancy_map", "laser_yaw_deg", 0.0, "deg", "chosen", "laser heading (0: forward)",
       check=anything, core="laser_yaw", to_core=_RAD),
    _p("occupancy_map", "footprint_half_x", 0.32, "m", "chosen",
       "half length of the footprint: chassis and wheels at any steering angle", check=positive),
    _p("occupancy_map", "footprint_half_y", 0.32, "m", "chosen",
       "half width of the footprint: contacts 0.27 m out, plus the wheel's half width and radius",
       check=positive),
    _p("occupancy_map", "clearance_cap", 0.6, "m", "chosen",
       "clearances are exact up to this (the footprint check needs about 0.45 m)", check=positive),
    # local_planner (section 4.5.5, eq. 4.22)
    _p("local_planner", "curvature_samples", 21, "-", "chosen",
       "first-arc curvatures sampled over +-1/min_turn_radius (21 x 9 = 189 two-arc shapes)",
       kind="integer", check=_check("in [1, 201]", lambda v: 1 <= v <= 201)),
    _p("local_planner", "return_samples", 9, "-", "chosen", "second-arc curvatures sampled",
       kind="integer", check=_check("in [1, 51]", lambda v: 1 <= v <= 51)),
    _p("local_planner", "switch_distance", 0.6, "m", "chosen",
       "where a shape's second arc begins: a swerve, then a return", check=positive),
    _p("local_planner", "reach", 2.0, "m", "chosen",
       "length of each shape: past a 0.4 m obstacle and back, inside the 5 m map", check=positive),
    _p("local_planner", "step", 0.1, "m", "chosen", "between rolled-out poses (a map cell: every footprint circle is wider)",
       check=positive),
    _p("local_planner", "horizon", 2.0, "s", "chosen",
       "roll-out time of SharedControl's time-to-collision check of a user's twist", check=positive),
    _p("local_planner", "sim_dt", 0.1, "s", "chosen", "its step", check=positive),
    _p("local_planner", "accel", 1.0, "m/s^2", "chosen", "acceleration and braking limit",
       check=positive),
    _p("local_planner", "window_time", 0.25, "s", "chosen",
       "the dynamic window spans this much acceleration around the current speed", check=positive),
    _p("local_planner", "curvature_rate", 2.0, "1/(m s)", "chosen",
       "how fast the executed curvature can change: MotionControl's ICR slew (icr_rate / L_c)",
       check=positive),
    _p("local_planner", "chassis_half_x", 0.25, "m", "chosen",
       "half length of the chassis (the footprint adds each wheel's swept disc from the geometry)",
       check=positive),
    _p("local_planner", "chassis_half_y", 0.25, "m", "chosen", "half width of the chassis",
       check=positive),
    _p("local_planner", "wheel_width", 0.04, "m", "chosen",
       "tyre width: each wheel sweeps the disc of radius sqrt((L_arm + w/2)^2 + r^2) about its axis",
       check=non_negative),
    _p("local_planner", "traversable", 0.35, "m", "chosen",
       "the wavefronts (d_goal, d_path through free space) cross cells this far from an obstacle's "
       "returns freely: the footprint's half width over the wheels (0.287 m) plus safety_margin; at "
       "most occupancy_map.clearance_cap, where the map's distances end",
       check=non_negative),
    _p("local_planner", "squeeze", 0.29, "m", "chosen",
       "cells nearer than this to an obstacle's returns cannot hold P (blocked_cost): the "
       "footprint's least half width (0.313 m, over the wheels' swept discs) plus safety_margin, "
       "less half a cell's diagonal; between squeeze and traversable a cell is tight "
       "(squeeze_cost), so that a gap with 5 cm to spare a side stays a way; at most traversable",
       check=non_negative),
    _p("local_planner", "squeeze_cost", 3, "-", "chosen",
       "a wavefront step into a tight cell (between squeeze and traversable) costs this many: a "
       "way keeps clear of obstacles where it can",
       kind="integer", check=_check("in [1, 20]", lambda v: 1 <= v <= 20)),
    _p("local_planner", "unknown_cost", 3, "-", "chosen",
       "a wavefront step into an unknown cell costs this many: a seen way beats a shadow",
       kind="integer", check=_check("in [1, 20]", lambda v: 1 <= v <= 20)),
    _p("local_planner", "stop_distance", 0.15, "m", "chosen",
       "a shape with less free distance than this is not admissible: facing a wall the platform "
       "stops rather than creeping the last map cell at d / time_to_collision", check=non_negative),
    _p("local_planner", "max_detour", 1.5, "m", "chosen",
       "a free way to the goal longer than the straight line by more than this is not what the "
       "push means: behind a wall across, the platform slows and stops in front (the thesis's "
       "answer) rather than going round its end; the way's length is its geometry (an unknown or "
       "tight cell counted once, a blocked one blocked_cost times)", check=non_negative),
    _p("local_planner", "blocked_cost", 50, "-", "chosen",
       "a wavefront step into a cell within `squeeze` of an obstacle costs this many: never "
       "the short way, yet a goal behind obstacles keeps a distance set by the way around; at "
       "least unknown_cost and squeeze_cost",
       kind="integer", check=_check("in [1, 200]", lambda v: 1 <= v <= 200)),
    _p("local_planner", "c_steer", 0.2, "1/(1/m)", "chosen",
       "per 1/m of curvature away from the executed one: the wheels are not swung between shapes "
       "that score alike", check=non_negative),
    _p("local_planner", "min_speed", 0.02, "m/s", "chosen", "a shape slower than this is not admissible",
       check=non_negative),
    _p("local_planner", "c_clearance", 1.0, "1/m", "chosen",
       "per metre of a shape's least clearance short of `comfort`: in a gap the middle is preferred",
       check=non_negative),
    _p("local_planner", "comfort", 0.25, "m", "chosen",
       "clearance beyond the footprint and margin that costs nothing", check=non_negative),
    _p("local_planner", "min_turn_radius", 0.5, "m", "chosen",
       "Mode 1 turning-radius limit, as supervisor.mode1_min_turn_radius", check=positive),
    _p("local_planner", "time_to_collision", 1.5, "s", "chosen",
       "an arc must stay free this long: the approach to an obstacle slows smoothly",
       check=non_negative),
    _p("local_planner", "safety_margin", 0.05, "m", "chosen",
       "footprint inflation; covers the map's interpolation error (resolution / sqrt 2)",
       check=non_negative),
    _p("local_planner", "c_d_goal", 0.8, "-", "table 4.2", "weight of the distance to the goal (eq. 4.22)",
       check=non_negative),
    _p("local_planner", "c_d_path", 0.6, "-", "table 4.2", "weight of the distance to the path (eq. 4.22)",
       check=non_negative),
    _p("local_planner", "c_speed", 0.1, "-", "table 4.2", "weight of 1/(V_x + 1) (eq. 4.22)",
       check=non_negative),
    # shared_control (annex B)
    _p("shared_control", "enabled", False, "-", "chosen",
       "obstacle avoidance on: needs a laser (the simulator's corridor and the ROS graph turn it on)",
       kind="boolean", check=anything),
    _p("shared_control", "scan_timeout", 0.5, "s", "chosen",
       "an older scan is stale: forward motion stops", check=positive),
    _p("shared_control", "planner_period", 0.05, "s", "chosen", "re-planning interval", check=positive),
    _p("shared_control", "unseen_speed", 0.15, "m/s", "chosen",
       "speed limit toward space the forward laser cannot see (backward)", check=non_negative),
    _p("shared_control", "unseen_yaw_rate", 0.3, "rad/s", "chosen",
       "yaw-rate limit in place (the rear corners sweep unseen space)", check=non_negative),
    _p("shared_control", "min_speed", 0.02, "m/s", "chosen",
       "below this the planner's command becomes a stop", check=non_negative),
    # controller (the core's ControllerOptions)
    _p("controller", "standstill_speed", 0.02, "m/s", "chosen",
       "measured and commanded speed below which the platform is at a standstill",
       check=positive),
    _p("controller", "standstill_yaw_rate", 0.05, "rad/s", "chosen",
       "measured and commanded yaw rate below which the platform is at a standstill",
       check=positive),
    _p("controller", "consistency_residual", 0.02, "m/s", "chosen",
       "the statics hold while the wheel speeds fit one ICR within this rms", check=positive),
    _p("controller", "consistency_angle_deg", 2.9, "deg", "chosen",
       "... and every wheel is this close to the model of its commanded angle",
       check=half_open(0.0, 45.0), core="consistency_angle", to_core=_RAD),
    _p("controller", "consistency_icr_rate", 0.05, "rad/s", "chosen",
       "while the ICR slews faster (and settle_time after), the push intent takes no torque as "
       "fresh evidence of a deliberate turn (the estimate stands: the estimator removes the tyre "
       "fight of a moving ICR)",
       check=positive),
    _p("controller", "consistency_jerk", 15.0, "m/s^3", "chosen",
       "while the model's acceleration changes faster (yaw jerks times 0.25 m; and settle_time "
       "after), eq. 4.3's compensation is behind the chassis ringing on its DEA springs: the last "
       "consistent estimate is held", check=positive),
    _p("controller", "settle_time", 0.15, "s", "chosen",
       "after a fast ICR slew (the push intent's torque) or a jolt (the estimate), this long more",
       check=non_negative),
    _p("controller", "hold_time", 2.5, "s", "chosen",
       "an inconsistent estimate is replaced by the last consistent one this long at most, "
       "then the wrench is unknown", check=non_negative),
    _p("controller", "max_dt", 0.1, "s", "chosen",
       "a step longer than this is a gap: a dt fault (safe stop) and the last scan is stale",
       check=_check("in (0, 10]", lambda v: 0 < v <= 10)),
    _p("controller", "steer_tolerance_deg", 20.0, "deg", "chosen",
       "motion is held while a wheel is farther than this from its set point",
       check=half_open(0.0, 180.0), core="steer_tolerance", to_core=_RAD),
    # ros: the ROS 2 graph's own settings (forceguide.ros); never passed to the core.
    _p("ros", "joint_states_timeout", 0.1, "s", "chosen",
       "joint_states older than this: the watchdog publishes a zero /cmd_vel and an ERROR",
       check=positive, core=None),
    _p("ros", "scan_delay", 0.005, "s", "chosen",
       "a scan is applied before the first joint state stamped this much later: scans and "
       "joint states then meet in the order of their stamps, not of their arrival over DDS, "
       "and a recorded bag replays to the very outputs (the map is this much older)",
       check=non_negative, core=None),
    _p("ros", "watchdog_rate_hz", 100.0, "Hz", "chosen",
       "rate of the watchdog's check: a silent /joint_states is caught within one period",
       check=positive, core=None),
    _p("ros", "telemetry_rate_hz", 100.0, "Hz", "chosen",
       "rate of /user_cmd_vel, /applied_wrench and /mode (0: every control tick); /cmd_vel and "
       "/wheel_commands go out every tick", check=non_negative, core=None),
    _p("ros", "goal_rate_hz", 10.0, "Hz", "chosen", "rate of /push_goal and /push_path",
       check=positive, core=None),
    _p("ros", "costmap_rate_hz", 2.0, "Hz", "chosen", "rate of /local_costmap", check=positive,
       core=None),
    _p("ros", "diagnostics_rate_hz", 1.0, "Hz", "chosen",
       "rate of /diagnostics (also sent at once when the level changes)", check=positive,
       core=None),
    _p("ros", "base_frame", "base_link", "-", "REP-105", "frame of the robot's body (P)",
       kind="string", check=frame_name, core=None),
    _p("ros", "odom_frame", "odom", "-", "REP-105", "odometry frame", kind="string",
       check=frame_name, core=None),
    _p("ros", "namespace", "", "-", "chosen",
       "the graph's (and the simulator bridge's) nodes and topics under this namespace, e.g. "
       "'/walker1' for /walker1/cmd_vel; empty: the root", kind="string", check=namespace,
       core=None),
    _p("ros", "cmd_vel_stamped", False, "-", "chosen",
       "publish /cmd_vel as geometry_msgs/TwistStamped (stamped with the joint state it answers, "
       "frame base_frame), as ros2_control's drive controllers take it since Jazzy; false: Twist",
       kind="boolean", check=anything, core=None),
)


def planner_relations(values) -> "str | None":
    """What is wrong among the local planner's keys that depend on each other (None: nothing)."""
    def lp(key):
        return values[f"local_planner.{key}"]
    if lp("traversable") > values["occupancy_map.clearance_cap"]:
        return ("local_planner.traversable must be <= occupancy_map.clearance_cap (the map's "
                "distances to obstacles end there)")
    if lp("squeeze") > lp("traversable"):
        return "local_planner.squeeze must be <= local_planner.traversable (tight cells lie between)"
    if lp("blocked_cost") < max(lp("unknown_cost"), lp("squeeze_cost")):
        return ("local_planner.blocked_cost must be >= local_planner.unknown_cost and "
                "local_planner.squeeze_cost (a blocked cell is the dearest)")
    return None
