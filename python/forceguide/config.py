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
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping

import tomllib

__all__ = [
    "SCHEMA",
    "SECTIONS",
    "WHEEL_NAMES",
    "Config",
    "ConfigError",
    "PARAMS",
    "Param",
    "config_from_mapping",
    "default_toml",
    "format_value",
    "load_config",
    "loads_config",
    "parameters_markdown",
]

#: Wheel order of every array of four (core/include/forceguide/types.hpp).
WHEEL_NAMES = ("front-left", "rear-left", "rear-right", "front-right")
#: Capacity of the core's push-intent path (kMaxPathPoints in push_intent.hpp).
MAX_PATH_POINTS = 128


class ConfigError(ValueError):
    """An invalid configuration file or value; the message names the file and section.key."""


class _Invalid(Exception):
    """Raised by a converter or a check with the reason only; the caller adds section.key."""


# --------------------------------------------------------------------------------------------
# Value kinds: convert a TOML value into the stored Python value or raise _Invalid.


def _describe(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(f"expected a number, got {_describe(value)}")
    if not math.isfinite(value):
        raise _Invalid(f"must be finite, got {value!r}")
    return float(value)


def _four_numbers(value: Any) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise _Invalid(f"expected a list of 4 numbers (one per wheel), got {_describe(value)}")
    if len(value) != 4:
        raise _Invalid(f"expected a list of 4 numbers (one per wheel), got {len(value)}")
    return tuple(_number(v) for v in value)


def _four_signs(value: Any) -> tuple[int, ...]:
    numbers = _four_numbers(value)
    if any(v not in (-1.0, 1.0) for v in numbers):
        raise _Invalid(f"each entry must be +1 or -1, got {format_value(numbers)}")
    return tuple(int(v) for v in numbers)


def _number_or_four(value: Any) -> tuple[float, ...]:
    if isinstance(value, list):
        return _four_numbers(value)
    return (_number(value),) * 4


def _integer(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Invalid(f"expected a whole number, got {_describe(value)}")
    return int(value)


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Invalid(f"expected true or false, got {_describe(value)}")
    return value


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise _Invalid(f"expected a string, got {_describe(value)}")
    return value


KINDS: Mapping[str, Callable[[Any], Any]] = MappingProxyType({
    "number": _number,
    "4 numbers": _four_numbers,
    "4 signs": _four_signs,
    "number or 4 numbers": _number_or_four,
    "integer": _integer,
    "boolean": _boolean,
    "string": _text,
})


# --------------------------------------------------------------------------------------------
# Checks on converted values: return None or raise _Invalid. Lists are checked element-wise.


def _require(value: Any, ok: Callable[[float], bool], requirement: str) -> None:
    """Raise _Invalid("must be <requirement>, got ...") unless every entry satisfies ok."""
    entries = value if isinstance(value, tuple) else (value,)
    bad = [(i, v) for i, v in enumerate(entries) if not ok(v)]
    if not bad:
        return
    if len(set(entries)) == 1:
        got = format_value(entries[0])
    else:
        got = ", ".join(f"{format_value(v)} for wheel {i} ({WHEEL_NAMES[i]})" for i, v in bad)
    raise _Invalid(f"must be {requirement}, got {got}")


def _check(requirement: str, ok: Callable[[float], bool]) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        _require(value, ok, requirement)
    check.__doc__ = requirement
    return check


positive = _check("> 0", lambda v: v > 0)
non_negative = _check(">= 0", lambda v: v >= 0)
inside_unit_interval = _check("inside (0, 1)", lambda v: 0 < v < 1)


def half_open(low: float, high: float) -> Callable[[Any], None]:
    return _check(f"inside ({low:g}, {high:g}]", lambda v: low < v <= high)


def between(low: float, high: float) -> Callable[[Any], None]:
    return _check(f"inside [{low:g}, {high:g}]", lambda v: low <= v <= high)


def signs(value: Any) -> None:
    """each +1 or -1"""  # enforced by the "4 signs" kind; here for the docs


def frame_name(value: Any) -> None:
    """a ROS frame id: letters, digits, '_' and '/', not empty"""
    if not value or not all(c.isalnum() or c in "_/" for c in value):
        raise _Invalid(f"must be a ROS frame id (letters, digits, '_', '/'), got {value!r}")


def namespace(value: Any) -> None:
    """empty (the root) or a ROS namespace: '/'-separated names of letters, digits and '_', each
    not starting with a digit"""
    names = value[1:].split("/") if value.startswith("/") else [None]
    if value and not all(n and (n[0].isalpha() or n[0] == "_") and all(c.isalnum() or c == "_" for c in n)
                         for n in names):
        raise _Invalid(f"must be empty or a ROS namespace such as '/walker1', got {value!r}")


def one_of(*choices: str) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        if value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise _Invalid(f"must be one of {', '.join(map(repr, choices))}, got {value!r}{tip}")
    check.__doc__ = "one of " + ", ".join(choices)
    return check


def anything(value: Any) -> None:
    """finite"""


# --------------------------------------------------------------------------------------------
# The schema.


@dataclass(frozen=True)
class Param:
    """One configuration key: its default, unit, provenance and validation.

    ``core`` names the field of the core's parameter struct it fills (None: not passed to the
    core) and ``to_core`` converts the user value (e.g. degrees to radians).
    """

    section: str
    key: str
    default: Any
    unit: str
    source: str  # "table 4.2", "table 4.2, corrected", "thesis 4.5.1" or "chosen"
    reason: str
    kind: str = "number"
    check: Callable[[Any], None] = anything
    core: str | None = None
    to_core: Callable[[Any], Any] = lambda v: v

    @property
    def name(self) -> str:
        return f"{self.section}.{self.key}"


def _p(section: str, key: str, default: Any, unit: str, source: str, reason: str, **kw: Any) -> Param:
    core = kw.pop("core", key)
    return Param(section, key, default, unit, source, reason, core=core, **kw)


_RAD = math.radians


def _filter_kind(name: str):
    """The core's FilterKind for "chebyshev1" or "butterworth"."""
    from forceguide import _core

    return {"chebyshev1": _core.FilterKind.CHEBYSHEV1,
            "butterworth": _core.FilterKind.BUTTERWORTH}[name]


_T42 = "table 4.2"

SCHEMA: tuple[Param, ...] = (
    # geometry: built into _core.Geometry by Config.to_params, not field by field.
    _p("geometry", "l_diag", 0.2501, "m", _T42,
       "distance from the centre P to each steering axis A_i",
       check=_check("in (0, 10]", lambda v: 0 < v <= 10), core=None),
    _p("geometry", "alpha_deg", (45.0, 135.0, 225.0, 315.0), "deg", "chosen",
       "direction of each A_i from P (fig. 4.5: a square), in the wheel order",
       kind="4 numbers", core=None),
    _p("geometry", "l_arm", 0.0903, "m", "table 4.2, corrected",
       "distance A_i B_i: offset of each contact from its steering axis; the printed 0.903 m is a slipped "
       "decimal point (C_acc = 5.87e-2 kg m^2 ~ l_arm m r / 4 for a 34 kg platform, r = 0.08 m)",
       kind="number or 4 numbers", check=positive, core=None),
    _p("geometry", "arm_side", (1, 1, -1, -1), "-", "chosen",
       "+1: contact left of the rolling direction; +1 left, -1 right keeps contacts outboard",
       kind="4 signs", check=signs, core=None),
    _p("geometry", "wheel_radius", 0.08, "m", "chosen",
       "AZIMUT-3 wheel radius, converts wheel speed [rad/s] to contact speed [m/s]",
       check=positive, core=None),
    _p("geometry", "steer_min_deg", -90.0, "deg", "chosen",
       "lower steering limit; the range must span at least 180 deg",
       kind="number or 4 numbers", check=between(-360.0, 360.0), core=None),
    _p("geometry", "steer_max_deg", 90.0, "deg", "chosen",
       "upper steering limit; [-90, 90] covers every direction with a wheel-speed sign flip",
       kind="number or 4 numbers", check=between(-360.0, 360.0), core=None),
    # dea: the steering actuators' admittance X/F = 1/(D s + K); used by the simulator.
    _p("dea", "d", 1.0, "N m s/rad", _T42,
       "DEA damping of the steering axis (the table prints kg.s^-2 for D and K)",
       check=non_negative, core=None),
    _p("dea", "k", 800.0, "N m/rad", _T42, "DEA stiffness of the steering axis",
       check=positive, core=None),
    # estimator
    _p("estimator", "sample_rate_hz", 1000.0, "Hz", "chosen",
       "torque sampling rate behind the normalised cutoff: 1 kHz gives a 6 ms filter delay; "
       "used only for the first row's dt of a replay, never passed to the core",
       check=_check("in [1, 100000]", lambda v: 1 <= v <= 1e5), core=None),
    _p("estimator", "torque_cutoff", 0.05, "x Nyquist", "thesis 4.5.1",
       "cutoff of the 2nd-order Chebyshev low-pass on each steering torque (eq. 4.2)",
       check=inside_unit_interval),
    _p("estimator", "torque_ripple_db", 0.5, "dB", "chosen",
       "Chebyshev pass-band ripple (not given); the DC gain is normalised to 1",
       check=positive),
    _p("estimator", "accel_filter", "chebyshev1", "-", "chosen",
       "2nd-order low-pass on the differentiated wheel speed (eq. 4.3)",
       kind="string", check=one_of("chebyshev1", "butterworth"), to_core=_filter_kind),
    _p("estimator", "accel_cutoff", 0.05, "x Nyquist", "chosen",
       "equal to the torque cutoff so that eq. 4.3 subtracts signals of equal delay",
       check=inside_unit_interval),
    _p("estimator", "accel_ripple_db", 0.5, "dB", "chosen",
       "pass-band ripple of the acceleration filter when it is a Chebyshev",
       check=positive),
    _p("estimator", "c_acc", 5.87e-2, "kg m^2", _T42,
       "C_acc of eq. 4.3: steering torque per unit wheel acceleration, L_arm r m / 4: it gives the "
       "sensed (above-the-wheels) mass 4 C_acc / (r L_arm) of the chassis-level compensation",
       check=non_negative),
    _p("estimator", "j_acc", 1.4, "kg m^2", "chosen",
       "yaw inertia about P of the sensed part (chassis and forks; the simulated AZIMUT-3's): "
       "eq. 4.3's compensation of a yaw acceleration", check=non_negative),
    _p("estimator", "steer_inertia", 0.0131, "kg m^2", "chosen",
       "what each DEA accelerates itself when it steers a wheel on the ground (rotor reflected, "
       "fork, the wheel about its vertical diameter; the wheel's mass at its arm is moved by the "
       "ground; the simulated AZIMUT-3's): I beta_ddot is removed from each reading (0: the "
       "thesis's model)",
       check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "slew_mass", 40.0, "kg", "chosen",
       "mass-like coefficient of the tyre force a rolling wheel's change of heading makes, k v_i "
       "beta_dot_i across each axle while the ICR moves: the fight it makes is removed (fitted on "
       "the simulated AZIMUT-3 by `forceguide calibrate --slew`; 0: the thesis's model)",
       check=_check("in [0, 10000]", lambda v: 0 <= v <= 1e4)),
    _p("estimator", "slew_relaxation", 0.02, "s", "chosen",
       "the tyres' forces build up behind a wheel's heading with this time constant (fitted with "
       "slew_mass)", check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "max_steer_accel", 20.0, "rad/s^2", "chosen",
       "bound on the steering acceleration of the model of the commanded steering (a set point "
       "that jumps is no acceleration the wheels can make)", check=positive),
    _p("estimator", "t_dz", 2e-2, "N m", _T42,
       "T_dz of eq. 4.4: dead zone on each compensated steering torque (a zone wider than "
       "any push's torque is a platform that never moves)",
       check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "drive_time_constant", 0.005, "s", "chosen",
       "the drive follows its set points through this lag: the model whose acceleration eq. 4.3 "
       "compensates (the simulated velocity servo: about 1.3 ms)", check=positive),
    _p("estimator", "speed_correction_hz", 2.0, "Hz", "chosen",
       "bandwidth of the measured wheel speed's correction of the drive model: low, because a "
       "differentiated speed's noise becomes torque", check=non_negative),
    _p("estimator", "model_tolerance", 0.05, "m/s", "chosen",
       "the measured twist farther than this from the model of the commanded motion (a safe stop "
       "on braking wheels, a stalled wheel): the model is re-synchronised, the estimate not acted on",
       check=positive),
    _p("estimator", "model_settle_time", 0.1, "s", "chosen",
       "the estimate stays flagged this long after the model and the odometry agree again, while "
       "the acceleration filter forgets the episode",
       check=non_negative),
    _p("estimator", "rho", 2.0, "-", "chosen",
       "lateral (tyre) over rolling (drive) contact stiffness of the statics G(beta, rho); "
       "0 is the thesis's rigid model; `forceguide calibrate` fits it (the simulated AZIMUT-3: 1.96)",
       check=between(0.0, 1000.0)),
    _p("estimator", "force_noise", 1.0, "N", "chosen",
       "std of one wheel's rolling-force misfit (noise and model) in the Bayesian inversion of G",
       check=positive),
    _p("estimator", "prior_force", 30.0, "N", "chosen", "prior std of each applied force component",
       check=positive),
    _p("estimator", "prior_torque", 10.0, "N m", "chosen", "prior std of the applied torque",
       check=positive),
    _p("estimator", "min_resolution", 0.95, "-", "chosen",
       "a component is observable (reported) when 1 - posterior/prior variance is at least this",
       check=inside_unit_interval),
    # mode_selector
    _p("mode_selector", "c_tf", 1.5, "N", _T42,
       "C_tf: force that leaves Mode 3 for Mode 1 or 2 (fig. 4.7)", check=positive),
    _p("mode_selector", "c_tt", 0.4, "N m", "chosen",
       "torque below which no torque is perceived for inactivity (about C_tf times L_diag)",
       check=positive),
    _p("mode_selector", "c_in", 2.0, "s", "chosen",
       "C_in: inactivity period before returning to Mode 3", check=positive),
    _p("mode_selector", "c_dwell", 0.08, "s", "chosen",
       "from Mode 3 the force stays above C_tf this long before its direction picks the mode (at "
       "a push's onset the four torques cross the dead zone one by one)", check=non_negative),
    # motion_assistance
    _p("motion_assistance", "m_ttf", 10.0, "kg", _T42, "M_TTF: virtual mass (eq. 4.18)",
       check=positive),
    _p("motion_assistance", "d_ttf", 9.0, "kg/s", _T42,
       "D_TTF: translational damping (eq. 4.18); > 0: without it a push never stops",
       check=positive),
    _p("motion_assistance", "j_rtf", 5.0, "kg m^2", _T42, "J_RTF: virtual inertia (eq. 4.19)",
       check=positive),
    _p("motion_assistance", "d_rtf", 30.0, "kg m^2/s", _T42,
       "D_RTF: rotational damping (eq. 4.19); > 0: without it a turn never stops",
       check=positive),
    _p("motion_assistance", "v_max", 0.5, "m/s", _T42,
       "Vymax: translational speed limit (at most 100 m/s: beyond any platform)",
       check=_check("in (0, 100]", lambda v: 0 < v <= 100)),
    _p("motion_assistance", "w_max", 1.0, "rad/s", "chosen",
       "rotational speed limit (not given; at most 100 rad/s)",
       check=_check("in (0, 100]", lambda v: 0 < v <= 100)),
    # push_intent
    _p("push_intent", "c_rho_g", 5.0, "m/N", _T42,
       "C_rho_g of eq. 4.20: goal distance per newton of forward force", check=positive),
    _p("push_intent", "c_gamma_g", 3.0, "rad/(N m)", _T42,
       "C_gamma_g of eq. 4.21: goal bearing per newton-metre of torque", check=positive),
    _p("push_intent", "t_deadband", 0.4, "N m", "chosen",
       "torque below this is no intent to turn (= mode_selector.c_tt): estimate noise must not "
       "swing the goal by C_gamma_g = 3 rad per N m", check=non_negative),
    _p("push_intent", "rho_max", 3.4, "m", "chosen",
       "limit of |rho_g|: the goal stays inside the 7 m local map", check=positive),
    _p("push_intent", "gamma_max_deg", 90.0, "deg", "chosen",
       "limit of |gamma_g|: at 90 deg the arc to the goal is a half circle",
       check=half_open(0.0, 90.0), core="gamma_max", to_core=_RAD),
    _p("push_intent", "path_spacing", 0.1, "m", "chosen",
       "distance between path points (the 10 cm map resolution)", check=positive),
    _p("push_intent", "world_anchored", True, "-", "chosen",
       "the intent lives in the odometry frame (false: the thesis's robot-frame goal and arc)",
       kind="boolean", check=anything),
    _p("push_intent", "turn_torque", 0.8, "N m", "chosen",
       "a torque beyond this for deliberate_time is deliberate: only then does eq. 4.21 turn the "
       "goal and the intent line (twice C_tt: an unsteady hand's 0.3 N m rms rarely stays there)",
       check=non_negative),
    _p("push_intent", "deliberate_time", 0.5, "s", "chosen",
       "how long a torque stays beyond turn_torque to be deliberate", check=non_negative),
    _p("push_intent", "turn_time_constant", 2.0, "s", "chosen",
       "a deliberate torque turns the intent line toward gamma_g at gamma_g / this", check=positive),
    _p("push_intent", "reanchor_after", 1.0, "s", "chosen",
       "no push this long: the intent is forgotten, the next push anchors a new one",
       check=non_negative),
    _p("push_intent", "min_push_rho", 0.05, "m", "chosen", "rho_g below this is no push",
       check=non_negative),
    _p("push_intent", "reach_time_constant", 0.5, "s", "chosen",
       "the world goal's distance ahead follows rho_g through this lag: a single low sample of "
       "the estimate must not pull the goal back beside the robot", check=non_negative),
    # kinematics
    _p("kinematics", "icr_length_scale", 0.2501, "m", "chosen",
       "makes wz commensurable with vx, vy on the ICR sphere (L_diag)", check=positive),
    # motion_control (the ICR on the sphere, coordinated steering)
    _p("motion_control", "icr_rate", 0.5, "rad/s", "chosen",
       "fastest the ICR moves on the unit sphere: straight to a 0.5 m turn is 0.46 rad",
       check=positive),
    _p("motion_control", "icr_brake", 10.0, "rad/s^2", "chosen",
       "how fast the ICR's slew brakes before it reverses (a slew reversed at once reverses every "
       "steering rate, which the wheels cannot follow)", check=positive),
    _p("motion_control", "icr_accel", 2.0, "rad/s^2", "chosen", "the ICR's angular acceleration limit",
       check=positive),
    _p("motion_control", "steer_rate", 1.5, "rad/s", "chosen",
       "fastest a steering set point moves (below the DEAs' 2 rad/s)", check=positive),
    _p("motion_control", "steer_accel", 5.0, "rad/s^2", "chosen",
       "acceleration limit of a reconfiguring set point (below the DEAs' 10 rad/s^2)", check=positive),
    _p("motion_control", "decel", 1.0, "m/s^2", "chosen",
       "braking when the ICR cannot follow the target (the steering range's edge)", check=positive),
    _p("motion_control", "speed_time_constant", 0.1, "s", "chosen",
       "the speed along the ICR follows the target's through this lag: the set-point smoothing the "
       "admittance loop needs (docs/physics.md), applied before the ICR gives the wheels' set points",
       check=non_negative),
    _p("motion_control", "aligned_deg", 1.15, "deg", "chosen",
       "a reconfiguration at rest ends with every wheel this close to its new angle",
       check=half_open(0.0, 45.0), core="aligned", to_core=_RAD),
    _p("motion_control", "start_slew_deg", 8.6, "deg", "chosen",
       "from rest toward an ICR farther than this on the sphere, the wheels turn first",
       check=half_open(0.0, 180.0), core="start_slew", to_core=_RAD),
    # monitor (input plausibility)
    _p("monitor", "torque_max", 56.5, "N m", "chosen",
       "steering torque sensor full scale (TRT-500): beyond, the reading is implausible",
       check=positive),
    _p("monitor", "torque_rate_max", 2500.0, "N m/s", "chosen",
       "fastest change of a DEA torque: its stiffness K times the fastest relative steering rate",
       check=positive),
    _p("monitor", "torque_noise", 0.2, "N m", "chosen", "torque noise allowance of the jump test",
       check=non_negative),
    _p("monitor", "steer_rate_max", 3.0, "rad/s", "chosen",
       "fastest the steering can turn (the DEAs: 2 rad/s) with margin", check=positive),
    _p("monitor", "angle_noise", 0.01, "rad", "chosen", "encoder noise allowance of the jump test",
       check=non_negative),
    _p("monitor", "wheel_speed_max", 30.0, "rad/s", "chosen", "wheel speed range (2.4 m/s at the contact)",
       check=positive),
    _p("monitor", "wheel_accel_max", 100.0, "rad/s^2", "chosen",
       "fastest physical change of a wheel speed", check=positive),
    _p("monitor", "speed_noise", 1.0, "rad/s", "chosen",
       "allowance for speed noise and the drive's chatter in the jump test (the simulated wheels "
       "chatter by 0.4 rad/s from tick to tick)", check=non_negative),
    _p("monitor", "odometry_residual_max", 0.06, "m/s", "chosen",
       "rms misfit of the wheel speeds to one ICR beyond which they are implausible", check=positive),
    _p("monitor", "steer_track_max", 0.35, "rad", "chosen",
       "a wheel farther than this from the model of its set point is not following it",
       check=positive),
    _p("monitor", "latch_time", 0.05, "s", "chosen",
       "a sensor rejected (or a wheel not following) this long latches a fault: motion stops",
       check=positive),
    _p("monitor", "recovery_time", 0.2, "s", "chosen", "healthy this long, the latch clears",
       check=positive),
    _p("monitor", "torque_stuck_time", 0.1, "s", "chosen",
       "a steering torque repeating its value exactly while another's changed this long is a "
       "stuck sensor (0: not checked)", check=non_negative),
    _p("monitor", "statics_residual_max", 2.5, "N", "chosen",
       "rms rolling-force residual no wrench explains that marks a disagreeing torque sensor "
       "(<= 0.5 N under any grid push, <= 2.1 N in the corridor; 1 N m of bias: 3.2 N)",
       check=positive),
    _p("monitor", "statics_residual_time", 0.06, "s", "chosen",
       "... sustained this long (above counts up, below counts down): longer than a jolt's "
       "misfit (a handle jerked sideways: 6 N for 20 ms), short enough to stop within 0.1 s",
       check=positive),
    _p("monitor", "statics_residual_jolt_max", 12.0, "N", "chosen",
       "the residual's bound while the chassis rings after a jolt (a jerked handle misfits the "
       "statics by up to 7 N for 0.1 s, a stalled wheel by 60 N); >= statics_residual_max",
       check=positive),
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
       "returns: the footprint's half width over the wheels (0.287 m) plus safety_margin; at most "
       "occupancy_map.clearance_cap, where the map's distances end",
       check=non_negative),
    _p("local_planner", "unknown_cost", 3, "-", "chosen",
       "a wavefront step into an unknown cell costs this many: a seen way beats a shadow",
       kind="integer", check=_check("in [1, 20]", lambda v: 1 <= v <= 20)),
    _p("local_planner", "stop_distance", 0.15, "m", "chosen",
       "a shape with less free distance than this is not admissible: facing a wall the platform "
       "stops rather than creeping the last map cell at d / time_to_collision", check=non_negative),
    _p("local_planner", "max_detour", 1.5, "m", "chosen",
       "a free way to the goal longer than the straight line by more than this is not what the "
       "push means: behind a wall across, the platform slows and stops in front (the thesis's "
       "answer) rather than going round its end", check=non_negative),
    _p("local_planner", "blocked_cost", 50, "-", "chosen",
       "a wavefront step into a cell within `traversable` of an obstacle costs this many: never "
       "the short way, yet a goal behind obstacles keeps a distance set by the way around",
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
                if p.section == section and p.core:
                    setattr(struct, p.core, p.to_core(self._values[p.name]))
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
    if values["local_planner.traversable"] > values["occupancy_map.clearance_cap"]:
        raise ConfigError(f"{where}local_planner.traversable must be <= occupancy_map.clearance_cap "
                          "(the map's distances to obstacles end there)")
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


def format_value(value: Any) -> str:
    """A value as the docs and messages show it (floats to 6 significant digits)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.1f}" if value.is_integer() and abs(value) < 1e6 else f"{value:.6g}"
    if isinstance(value, str):
        return f'"{value}"'
    return str(value)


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


