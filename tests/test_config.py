"""The TOML configuration: thesis defaults, validation messages, overrides, generated docs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from conftest import cli_runner
from hypothesis import given, settings
from hypothesis import strategies as st

import forceguide
from forceguide import _core
from forceguide.cli import main
from forceguide.config import (PARAMS, SCHEMA, Config, ConfigError, default_toml, load_config,
                               loads_config, parameters_markdown)

ROOT = Path(__file__).resolve().parents[1]

# Table 4.2 of Fremy (2011), typed from the thesis (not from the code).
TABLE_4_2 = {
    "dea.d": 1,                        # D
    "dea.k": 800,                      # K
    "estimator.c_acc": 5.87e-2,        # C_acc
    "estimator.t_dz": 2e-2,            # T_dz
    "geometry.l_diag": 0.2501,         # L_diag
    "motion_assistance.d_ttf": 9,      # D_TTF
    "motion_assistance.m_ttf": 10,     # M_TTF
    "motion_assistance.j_rtf": 5,      # J_RTF
    "motion_assistance.d_rtf": 30,     # D_RTF
    "mode_selector.c_tf": 1.5,         # C_tf
    "motion_assistance.v_max": 0.5,    # Vymax
    "push_intent.c_rho_g": 5,          # C_rho_g
    "push_intent.c_gamma_g": 3,        # C_gamma_g
    "local_planner.c_d_goal": 0.8,     # C_d_goal
    "local_planner.c_d_path": 0.6,     # C_d_path
    "local_planner.c_speed": 0.1,      # C_speed
}


def write(tmp_path: Path, text: str, name: str = "cfg.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------------------- defaults


@pytest.mark.parametrize("name, thesis_value", TABLE_4_2.items())
def test_defaults_are_table_4_2(name, thesis_value):
    cfg = load_config()
    assert cfg.value(name) == thesis_value
    assert next(p for p in SCHEMA if p.name == name).source == "table 4.2"


def test_l_arm_is_the_corrected_table_value():
    # The thesis prints L_arm = 0.903 m, 3.6 times L_diag: a slipped decimal point.
    assert load_config().geometry.l_arm == (0.903 / 10,) * 4


def test_torque_cutoff_is_the_thesis_normalised_cutoff():
    assert load_config().estimator.torque_cutoff == 0.05  # section 4.5.1, eq. 4.2


def test_every_parameter_has_unit_source_and_reason():
    for p in SCHEMA:
        assert p.unit and p.reason, p.name
        assert p.source in {"table 4.2", "table 4.2, corrected", "thesis 4.5.1", "thesis 4.6.2", "chosen", "REP-105"}, p.name


def _fields(struct) -> dict:
    return {k: getattr(struct, k) for k in dir(struct)
            if not k.startswith("_") and not callable(getattr(struct, k))}


def test_defaults_agree_with_the_core_defaults():
    params, core = load_config().to_params(), _core.ControllerParams()
    for section in ("estimator", "mode_selector", "motion_assistance", "push_intent",
                    "kinematics", "supervisor", "options"):
        ours, theirs = _fields(getattr(params, section)), _fields(getattr(core, section))
        for key, value in theirs.items():
            assert ours[key] == pytest.approx(value, rel=1e-12) if isinstance(value, float) \
                else ours[key] == value, f"{section}.{key}"
    azimut3 = _core.azimut3_geometry()
    assert params.geometry.wheel_radius == azimut3.wheel_radius
    for mine, reference in zip(params.geometry.wheels, azimut3.wheels):
        for key, value in _fields(reference).items():
            assert getattr(mine, key) == pytest.approx(value, abs=1e-15), key


def test_config_is_read_only_and_comparable():
    cfg = load_config()
    with pytest.raises(AttributeError):
        cfg.estimator = None
    with pytest.raises(AttributeError):
        cfg.estimator.c_acc = 1.0
    assert cfg == load_config()
    assert issubclass(ConfigError, ValueError)


def test_geometry_table_follows_the_wheel_order():
    table = load_config().geometry_table()
    names = [w["name"] for w in table["wheels"]]
    assert names == ["front-left", "rear-left", "rear-right", "front-right"]
    for w in table["wheels"]:
        alpha = math.radians(w["alpha_deg"])
        assert (w["axis_x"], w["axis_y"]) == pytest.approx((0.2501 * math.cos(alpha),
                                                             0.2501 * math.sin(alpha)))
        assert w["l_arm"] == 0.0903 and (w["steer_min_deg"], w["steer_max_deg"]) == (-90, 90)
    assert [w["arm_side"] for w in table["wheels"]] == [1, 1, -1, -1]
    assert table["wheel_radius"] == 0.08


# ----------------------------------------------------------------------------- validation

INVALID = [
    ("motion_assistance", "m_ttf", "-10.0", "must be > 0"),          # negative mass
    ("motion_assistance", "m_ttf", "0", "must be > 0"),
    ("motion_assistance", "j_rtf", "-5", "must be > 0"),
    ("motion_assistance", "d_ttf", "0", "must be > 0"),
    ("motion_assistance", "d_rtf", "-1", "must be > 0"),
    ("motion_assistance", "v_max", "1e300", "in (0, 100]"),
    ("motion_assistance", "w_max", "nan", "must be finite"),
    ("motion_assistance", "m_ttf", '"10"', "expected a number"),     # wrong type
    ("motion_assistance", "m_ttf", "true", "expected a number"),
    ("motion_assistance", "m_ttf", "inf", "must be finite"),
    ("geometry", "l_arm", "0", "must be > 0"),                       # zero arm length
    ("geometry", "l_arm", "-0.09", "must be > 0"),
    ("geometry", "l_arm", "[0.09, 0.09, 0.0, 0.09]", "must be > 0"),
    ("geometry", "l_arm", "[0.09, 0.09]", "expected a list of 4"),
    ("geometry", "l_diag", "1e6", "in (0, 10]"),
    ("geometry", "wheel_radius", "-0.08", "must be > 0"),
    ("geometry", "alpha_deg", "[45, 135, 225]", "expected a list of 4"),  # wrong length
    ("geometry", "alpha_deg", "45", "expected a list of 4"),
    ("geometry", "alpha_deg", '[45, 135, 225, "x"]', "expected a number"),
    ("geometry", "arm_side", "[1, 1, -1, 0]", "+1 or -1"),
    ("geometry", "arm_side", "[1, 1, -1, -1, 1]", "expected a list of 4"),
    ("geometry", "steer_min_deg", "[-90, -90, -90]", "expected a list of 4"),
    ("geometry", "steer_max_deg", "45", "must be >= geometry.steer_min_deg + 180"),
    ("geometry", "steer_max_deg", "400", "inside [-360, 360]"),
    ("dea", "k", "0", "must be > 0"),
    ("dea", "d", "-1", "must be >= 0"),
    ("estimator", "sample_rate_hz", "1e300", "in [1, 100000]"),
    ("estimator", "torque_cutoff", "0", "inside (0, 1)"),            # cutoff outside (0, 1)
    ("estimator", "torque_cutoff", "1", "inside (0, 1)"),
    ("estimator", "torque_cutoff", "1.5", "inside (0, 1)"),
    ("estimator", "accel_cutoff", "-0.05", "inside (0, 1)"),
    ("estimator", "torque_ripple_db", "0", "must be > 0"),
    ("estimator", "accel_ripple_db", "-0.5", "must be > 0"),
    ("estimator", "accel_filter", '"chebyshev"', "did you mean 'chebyshev1'"),
    ("estimator", "accel_filter", "1", "expected a string"),
    ("estimator", "c_acc", "-5.87e-2", "must be >= 0"),
    ("estimator", "t_dz", "1e300", "in [0, 10]"),
    ("estimator", "t_dz_blend", "1.5", "in [0, 1]"),
    ("mode_selector", "c_tf", "0", "must be > 0"),
    ("mode_selector", "c_tt", "-0.4", "must be > 0"),
    ("mode_selector", "c_in", "0", "must be > 0"),
    ("push_intent", "c_rho_g", "0", "must be > 0"),
    ("push_intent", "c_gamma_g", "-3", "must be > 0"),
    ("push_intent", "rho_max", "0", "must be > 0"),
    ("push_intent", "t_deadband", "-0.4", "must be >= 0"),
    ("push_intent", "gamma_max_deg", "120", "inside (0, 90]"),
    ("push_intent", "gamma_max_deg", "0", "inside (0, 90]"),
    ("push_intent", "path_spacing", "0.01", "more than 128 points"),
    ("push_intent", "path_spacing", "0", "must be > 0"),
    ("kinematics", "icr_length_scale", "0", "must be > 0"),
    ("supervisor", "mode1_min_turn_radius", "-0.5", "must be > 0"),
    ("supervisor", "mode2_min_turn_radius", "0", "must be > 0"),
    ("controller", "standstill_speed", "0", "must be > 0"),
    ("controller", "standstill_yaw_rate", "-1", "must be > 0"),
    ("controller", "steer_tolerance_deg", "0", "inside (0, 180]"),
    ("ros", "joint_states_timeout", "0", "must be > 0"),
    ("ros", "watchdog_rate_hz", "-100", "must be > 0"),
    ("ros", "scan_delay", "-0.001", "must be >= 0"),
    ("ros", "telemetry_rate_hz", "-1", "must be >= 0"),
    ("ros", "goal_rate_hz", "0", "must be > 0"),
    ("ros", "costmap_rate_hz", "0", "must be > 0"),
    ("ros", "diagnostics_rate_hz", "0", "must be > 0"),
    ("ros", "base_frame", '""', "ROS frame id"),
    ("ros", "odom_frame", '"odom frame"', "ROS frame id"),
    ("ros", "namespace", '"walker1"', "ROS namespace"),
    ("ros", "namespace", '"/walker1/"', "ROS namespace"),
    ("ros", "namespace", '"/1st"', "ROS namespace"),
    ("ros", "cmd_vel_stamped", '"yes"', "expected true or false"),
    ("controller", "consistency_residual", "0", "must be > 0"),
    ("controller", "consistency_angle_deg", "0", "inside (0, 45]"),
    ("controller", "consistency_icr_rate", "-1", "must be > 0"),
    ("controller", "settle_time", "-0.1", "must be >= 0"),
    ("controller", "consistency_jerk", "0", "must be > 0"),
    ("controller", "hold_time", "-1", "must be >= 0"),
    ("controller", "max_dt", "1e17", "in (0, 10]"),
    ("estimator", "drive_time_constant", "0", "must be > 0"),
    ("estimator", "speed_correction_hz", "-2", "must be >= 0"),
    ("estimator", "rho", "-1", "inside [0, 1000]"),
    ("estimator", "load_fight", "11", "in [0, 10]"),
    ("estimator", "push_height", "0", "in (0, 10]"),
    ("estimator", "creep_damping", "-1", "in [0, 1e6]"),
    ("estimator", "inertia_height", "-0.1", "in [0, 10]"),
    ("estimator", "force_noise", "0", "must be > 0"),
    ("estimator", "prior_force", "0", "must be > 0"),
    ("estimator", "prior_torque", "-1", "must be > 0"),
    ("estimator", "min_resolution", "1", "inside (0, 1)"),
    ("estimator", "j_acc", "-1.4", "must be >= 0"),
    ("estimator", "steer_inertia", "11", "in [0, 10]"),
    ("estimator", "max_steer_accel", "0", "must be > 0"),
    ("estimator", "slew_mass", "-1", "in [0, 10000]"),
    ("estimator", "slew_relaxation", "11", "in [0, 10]"),
    ("mode_selector", "c_dwell", "-0.1", "must be >= 0"),
    ("supervisor", "mode2_margin_deg", "15", "in [0, 15)"),
    ("motion_control", "icr_rate", "0", "must be > 0"),
    ("motion_control", "icr_accel", "-2", "must be > 0"),
    ("motion_control", "icr_brake", "0", "must be > 0"),
    ("motion_control", "steer_rate", "0", "must be > 0"),
    ("motion_control", "steer_accel", "0", "must be > 0"),
    ("motion_control", "decel", "0", "must be > 0"),
    ("motion_control", "speed_time_constant", "-0.1", "must be >= 0"),
    ("motion_control", "aligned_deg", "0", "inside (0, 45]"),
    ("motion_control", "start_slew_deg", "0", "inside (0, 180]"),
    ("monitor", "torque_max", "0", "must be > 0"),
    ("monitor", "torque_rate_max", "-1", "must be > 0"),
    ("monitor", "torque_noise", "-0.2", "must be >= 0"),
    ("monitor", "steer_rate_max", "0", "must be > 0"),
    ("monitor", "angle_noise", "-0.01", "must be >= 0"),
    ("monitor", "wheel_speed_max", "0", "must be > 0"),
    ("monitor", "wheel_accel_max", "0", "must be > 0"),
    ("monitor", "speed_noise", "-1", "must be >= 0"),
    ("monitor", "odometry_residual_max", "0", "must be > 0"),
    ("monitor", "steer_track_max", "0", "must be > 0"),
    ("monitor", "latch_time", "0", "must be > 0"),
    ("monitor", "recovery_time", "0", "must be > 0"),
    ("monitor", "torque_stuck_time", "-0.1", "must be >= 0"),
    ("monitor", "statics_residual_max", "0", "must be > 0"),
    ("monitor", "statics_residual_time", "0", "must be > 0"),
    ("monitor", "statics_residual_jolt_max", "0", "must be > 0"),
    ("monitor", "statics_residual_jolt_max", "2", "must be >= monitor.statics_residual_max"),
    ("monitor", "statics_ring_time", "-0.01", "must be >= 0"),
    ("controller", "steer_tolerance_deg", "[20, 20, 20, 20]", "expected a number"),
    ("occupancy_map", "resolution", "0", "must be > 0"),
    ("occupancy_map", "size", "-1", "must be > 0"),
    ("occupancy_map", "median_window", "4", "odd"),
    ("occupancy_map", "median_window", "5.0", "expected a whole number"),
    ("occupancy_map", "max_range", "0", "must be > 0"),
    ("occupancy_map", "min_range", "-0.1", "must be >= 0"),
    ("occupancy_map", "memory_time", "-1", "must be >= 0"),
    ("occupancy_map", "laser_x", "nan", "must be finite"),
    ("occupancy_map", "laser_y", '"left"', "expected a number"),
    ("occupancy_map", "laser_yaw_deg", "inf", "must be finite"),
    ("occupancy_map", "footprint_half_x", "0", "must be > 0"),
    ("occupancy_map", "footprint_half_y", "-0.3", "must be > 0"),
    ("occupancy_map", "clearance_cap", "0", "must be > 0"),
    ("local_planner", "horizon", "0", "must be > 0"),
    ("local_planner", "sim_dt", "-0.1", "must be > 0"),
    ("local_planner", "accel", "0", "must be > 0"),
    ("local_planner", "window_time", "0", "must be > 0"),
    ("local_planner", "min_turn_radius", "0", "must be > 0"),
    ("local_planner", "time_to_collision", "-1", "must be >= 0"),
    ("local_planner", "safety_margin", "-0.01", "must be >= 0"),
    ("local_planner", "c_d_goal", "-0.8", "must be >= 0"),
    ("local_planner", "c_d_path", "-0.6", "must be >= 0"),
    ("local_planner", "c_speed", "-0.1", "must be >= 0"),
    ("estimator", "model_tolerance", "0", "must be > 0"),
    ("estimator", "model_settle_time", "-0.1", "must be >= 0"),
    ("push_intent", "world_anchored", "1", "expected true or false"),
    ("push_intent", "turn_torque", "-0.8", "must be >= 0"),
    ("push_intent", "deliberate_time", "-1", "must be >= 0"),
    ("push_intent", "turn_time_constant", "0", "must be > 0"),
    ("push_intent", "reanchor_after", "-1", "must be >= 0"),
    ("push_intent", "min_push_rho", "-0.05", "must be >= 0"),
    ("push_intent", "reach_time_constant", "-0.5", "must be >= 0"),
    ("occupancy_map", "free_memory_time", "-1", "must be >= 0"),
    ("occupancy_map", "shadow_memory_time", "-3", "must be >= 0"),
    ("occupancy_map", "inf_is_no_return", "0", "expected true or false"),
    ("occupancy_map", "suspect_time", "-1", "must be >= 0"),
    ("occupancy_map", "suspect_cells", "0", "in [1, 1000]"),
    ("occupancy_map", "initial_free_radius", "-0.45", "must be >= 0"),
    ("local_planner", "curvature_samples", "0", "in [1, 201]"),
    ("local_planner", "return_samples", "52", "in [1, 51]"),
    ("local_planner", "switch_distance", "0", "must be > 0"),
    ("local_planner", "reach", "-2", "must be > 0"),
    ("local_planner", "step", "0", "must be > 0"),
    ("local_planner", "curvature_rate", "0", "must be > 0"),
    ("local_planner", "chassis_half_x", "0", "must be > 0"),
    ("local_planner", "chassis_half_y", "-0.25", "must be > 0"),
    ("local_planner", "wheel_width", "-0.04", "must be >= 0"),
    ("local_planner", "traversable", "-0.3", "must be >= 0"),
    ("local_planner", "unknown_cost", "0", "in [1, 20]"),
    ("local_planner", "blocked_cost", "201", "in [1, 200]"),
    ("local_planner", "max_detour", "-1", "must be >= 0"),
    ("local_planner", "stop_distance", "-0.1", "must be >= 0"),
    ("local_planner", "unknown_cost", "2.5", "expected a whole number"),
    ("local_planner", "c_steer", "-0.2", "must be >= 0"),
    ("local_planner", "c_clearance", "-1", "must be >= 0"),
    ("local_planner", "traversable", "0.7", "must be <= occupancy_map.clearance_cap"),
    ("local_planner", "squeeze", "-0.1", "must be >= 0"),
    ("local_planner", "squeeze", "0.4", "must be <= local_planner.traversable"),
    ("local_planner", "squeeze_cost", "0", "in [1, 20]"),
    ("local_planner", "blocked_cost", "2", "must be >= local_planner.unknown_cost"),
    ("local_planner", "comfort", "-0.25", "must be >= 0"),
    ("local_planner", "min_speed", "-0.02", "must be >= 0"),
    ("shared_control", "enabled", "1", "expected true or false"),
    ("shared_control", "scan_timeout", "0", "must be > 0"),
    ("shared_control", "planner_period", "0", "must be > 0"),
    ("shared_control", "unseen_speed", "-0.15", "must be >= 0"),
    ("shared_control", "unseen_yaw_rate", "-0.3", "must be >= 0"),
    ("shared_control", "min_speed", "-0.02", "must be >= 0"),
]


@pytest.mark.parametrize("section, key, literal, reason", INVALID,
                         ids=[f"{s}.{k}={v}" for s, k, v, _ in INVALID])
def test_invalid_value_names_the_key(tmp_path, section, key, literal, reason):
    path = write(tmp_path, f"[{section}]\n{key} = {literal}\n")
    with pytest.raises(ConfigError) as error:
        load_config(path)
    message = str(error.value)
    assert f"{section}.{key}" in message
    assert reason in message
    assert str(path) in message


def test_every_key_has_an_invalid_case():
    covered = {f"{s}.{k}" for s, k, _, _ in INVALID}
    untestable = {"geometry.alpha_deg"} - covered  # any finite angle is valid
    assert {p.name for p in SCHEMA} - covered - untestable == set()


def test_unknown_key_suggests_the_closest(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown key estimator\.c_ac; did you mean estimator\.c_acc\?"):
        load_config(write(tmp_path, "[estimator]\nc_ac = 0.05\n"))


def test_unknown_section_suggests_the_closest(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown section \[estimater\]; did you mean \[estimator\]\?"):
        load_config(write(tmp_path, "[estimater]\nc_acc = 0.05\n"))


def test_top_level_key_points_to_its_section(tmp_path):
    with pytest.raises(ConfigError, match=r"did you mean motion_assistance\.m_ttf"):
        load_config(write(tmp_path, "m_ttf = 12.0\n"))


def test_malformed_toml_names_the_file_and_line(tmp_path):
    path = write(tmp_path, "[estimator]\nc_acc = 0.05\nt_dz = = 2\n")
    with pytest.raises(ConfigError) as error:
        load_config(path)
    assert str(path) in str(error.value) and "malformed TOML" in str(error.value)
    assert "line 3" in str(error.value)


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "nope.toml")


def test_partial_file_overrides_only_its_keys(tmp_path):
    cfg = load_config(write(tmp_path, "[motion_assistance]\nm_ttf = 20\n"))
    defaults = load_config()
    assert cfg.motion_assistance.m_ttf == 20.0
    changed = {k for k in (p.name for p in SCHEMA) if cfg.value(k) != defaults.value(k)}
    assert changed == {"motion_assistance.m_ttf"}
    assert cfg.to_params().motion_assistance.m_ttf == 20.0
    assert cfg.path == tmp_path / "cfg.toml"


def test_per_wheel_values_take_a_scalar_or_a_list(tmp_path):
    cfg = load_config(write(tmp_path, "[geometry]\nl_arm = 0.1\nsteer_min_deg = [-90, -100, -90, -90]\n"))
    assert cfg.geometry.l_arm == (0.1,) * 4
    wheels = cfg.to_params().geometry.wheels
    assert [w.arm for w in wheels] == [0.1] * 4
    assert wheels[1].steer_min == pytest.approx(math.radians(-100))


def test_degrees_become_radians_only_in_the_core(tmp_path):
    cfg = load_config(write(tmp_path, "[push_intent]\ngamma_max_deg = 45\n"
                                      "[controller]\nsteer_tolerance_deg = 10\n"))
    params = cfg.to_params()
    assert params.push_intent.gamma_max == pytest.approx(math.pi / 4)
    assert params.options.steer_tolerance == pytest.approx(math.radians(10))


def test_butterworth_maps_to_the_core_enum(tmp_path):
    cfg = load_config(write(tmp_path, '[estimator]\naccel_filter = "butterworth"\n'))
    assert cfg.to_params().estimator.accel_filter == _core.FilterKind.BUTTERWORTH
    forceguide.Controller(cfg)  # the core accepts it


@settings(max_examples=40, deadline=None)
@given(m=st.floats(1e-3, 1e3), d=st.floats(1e-3, 1e3), cutoff=st.floats(1e-3, 0.999))
def test_valid_values_round_trip_to_the_core(m, d, cutoff):
    # repr() of a finite float is a TOML float (tomli_w is not a test dependency).
    text = (f"[motion_assistance]\nm_ttf = {m!r}\nd_ttf = {d!r}\n"
            f"[estimator]\ntorque_cutoff = {cutoff!r}\n")
    params = loads_config(text).to_params()
    assert (params.motion_assistance.m_ttf, params.motion_assistance.d_ttf) == (m, d)
    assert params.estimator.torque_cutoff == cutoff


# ------------------------------------------------------------------------ generated files


def test_parameters_doc_is_up_to_date():
    doc = ROOT / "docs" / "parameters.md"
    assert doc.read_text(encoding="utf-8") == parameters_markdown(), (
        "docs/parameters.md is stale: run `forceguide config docs --out docs/parameters.md`")


def test_default_toml_is_up_to_date_and_loads_to_the_defaults():
    path = ROOT / "examples" / "default.toml"
    assert path.read_text(encoding="utf-8") == default_toml(), (
        "examples/default.toml is stale: run `forceguide config defaults --out examples/default.toml`")
    assert load_config(path) == load_config()


def test_every_key_is_documented():
    doc = parameters_markdown()
    for p in SCHEMA:
        assert f"| `{p.key}` |" in doc


def test_config_show_json_parses_and_has_the_geometry():
    result = cli_runner().invoke(main, ["config", "show", "--json"])
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["parameters"]["motion_assistance"]["m_ttf"] == 10
    geometry = document["geometry"]
    assert [w["name"] for w in geometry["wheels"]] == ["front-left", "rear-left", "rear-right",
                                                       "front-right"]
    assert geometry["wheels"][0]["axis_x"] == pytest.approx(0.2501 / math.sqrt(2))
    assert geometry["wheels"][0]["l_arm"] == 0.0903 and geometry["wheel_radius"] == 0.08
    assert isinstance(load_config(), Config)


def test_a_value_the_core_rejects_is_a_config_error_naming_the_section():
    # Config() itself does not validate: build one past the schema to reach the core's check.
    values = {name: load_config().value(name) for name in (p.name for p in SCHEMA)}
    values["motion_assistance.m_ttf"] = -1.0
    with pytest.raises(ConfigError, match=r"MotionAssistanceParams\.m_ttf.*\[motion_assistance\]"):
        Config(values).to_params()


def _core_rejects(p, value) -> bool:
    """Whether the core itself (its validate(), not this schema) rejects the value of ``p``."""
    from forceguide.config import core_field

    params = _core.ControllerParams()
    attribute, field = core_field(p)
    struct = getattr(params, attribute)
    try:
        setattr(struct, field, p.to_core(value))
    except (TypeError, ValueError):
        return True  # the binding's own type check
    setattr(params, attribute, struct)
    try:
        params.validate()
    except ValueError:
        return True
    return False


def _numeric_invalid_cases():
    from forceguide.config import tomllib

    for section, key, text, _ in INVALID:
        p = PARAMS[f"{section}.{key}"]
        if not p.core or section == "geometry":  # geometry is built whole: test_geometry.cpp
            continue
        if p.kind not in ("number", "integer"):
            continue
        value = tomllib.loads(f"v = {text}")["v"]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue  # a type error: the TOML layer's, the core never sees it
        yield pytest.param(p, value, id=f"{section}.{key}={text}")


@pytest.mark.parametrize("p, value", list(_numeric_invalid_cases()))
def test_the_core_rejects_what_the_schema_rejects(p, value):
    # one validation (issue 13): C++ and Python once disagreed (c_rho_g > 0 in Python, only
    # finite in C++); every numeric value the schema rejects, the core rejects too
    assert _core_rejects(p, value), f"{p.name} = {value!r}: the schema rejects it, the core accepts it"


def test_each_parameter_range_is_exactly_what_its_check_accepts():
    """The interval a ROS parameter's descriptor shows (ros/params.py) is the schema check's own:
    both ends accepted, the next double outside each finite end refused; every default inside."""
    from forceguide.config import SCHEMA
    from forceguide.config.checks import _Invalid

    ranged = [p for p in SCHEMA if getattr(p.check, "bounds", None) is not None and p.kind in ("number", "integer")]
    assert len(ranged) > 100
    for p in ranged:
        low, high = p.check.bounds
        assert low <= p.default <= high, p.name
        for inside in (low, high):
            if math.isfinite(inside) and (p.kind == "number" or float(inside).is_integer()):
                if p.kind == "integer" and "odd" in (p.check.__doc__ or ""):
                    continue
                p.check(int(inside) if p.kind == "integer" else inside)
        for outside in (math.nextafter(low, -math.inf), math.nextafter(high, math.inf)):
            if math.isfinite(outside):
                with pytest.raises(_Invalid):
                    p.check(outside)
