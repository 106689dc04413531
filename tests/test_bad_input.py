"""Components used alone reject bad input with a ValueError naming the field."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg


@pytest.fixture
def estimator(geometry):
    return fg.WrenchEstimator(geometry, fg.WrenchEstimatorParams())


@pytest.mark.parametrize("field,args", [
    ("steer_torque", ([0, 0, 0], np.zeros(4), np.zeros(4))),
    ("steer_angle", (np.zeros(4), np.zeros(5), np.zeros(4))),
    ("wheel_speed", (np.zeros(4), np.zeros(4), [0.0])),
    ("steer_torque\\[1\\]", ([0, math.nan, 0, 0], np.zeros(4), np.zeros(4))),
    ("steer_angle\\[3\\]", (np.zeros(4), [0, 0, 0, math.inf], np.zeros(4))),
    ("wheel_speed\\[0\\]", (np.zeros(4), np.zeros(4), [-math.inf, 0, 0, 0])),
])
def test_estimator_names_the_bad_field(estimator, field, args):
    with pytest.raises(ValueError, match=field):
        estimator.step(*args, 1e-3)


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf])
def test_non_positive_or_non_finite_dt(estimator, dt):
    with pytest.raises(ValueError, match="dt"):
        estimator.step(np.zeros(4), np.zeros(4), np.zeros(4), dt)
    with pytest.raises(ValueError, match="dt"):
        fg.MotionAssistance(fg.MotionAssistanceParams()).step(fg.Mode.FORWARD, fg.Wrench(), dt)
    with pytest.raises(ValueError, match="dt"):
        fg.ModeSelector(fg.ModeSelectorParams()).step(fg.Wrench(), True, dt)


def test_non_finite_wrench_and_twist(geometry):
    with pytest.raises(ValueError, match="wrench.fy"):
        fg.MotionAssistance(fg.MotionAssistanceParams()).step(fg.Mode.FORWARD, fg.Wrench(fy=math.nan), 1e-3)
    with pytest.raises(ValueError, match="twist"):
        fg.Kinematics(geometry, fg.KinematicsParams()).to_wheels(fg.Twist(math.inf, 0, 0))
    with pytest.raises(ValueError, match="steer_angle"):
        fg.Kinematics(geometry, fg.KinematicsParams()).to_twist([0, 0, 0], np.zeros(4))


def test_frame_rejects_wrong_lengths_but_carries_nan_to_the_controller():
    with pytest.raises(ValueError, match="wheel_speed"):
        fg.Frame(np.zeros(4), np.zeros(4), np.zeros(3))
    frame = fg.Frame([math.nan] * 4, np.zeros(4), np.zeros(4))
    assert fg.Controller().step(frame, 1e-3).faults & fg.FAULT_STEER_TORQUE


@pytest.mark.parametrize("section,field,value", [
    ("motion_assistance", "m_ttf", -10.0),
    ("motion_assistance", "d_ttf", -1.0),
    ("motion_assistance", "v_max", 0.0),
    ("estimator", "torque_cutoff", 1.0),
    ("estimator", "torque_ripple_db", 0.0),
    ("estimator", "t_dz", -0.1),
    ("mode_selector", "c_tf", 0.0),
    ("push_intent", "path_spacing", 0.001),
    ("supervisor", "mode1_min_turn_radius", -0.5),
    ("options", "steer_tolerance", 4.0),
])
def test_invalid_parameters_name_the_field(section, field, value):
    params = fg.ControllerParams()
    setattr(getattr(params, section), field, value)
    with pytest.raises(ValueError, match=field):
        fg.Controller(params)


def test_invalid_geometry_names_the_wheel_and_field():
    params = fg.ControllerParams()
    params.geometry.wheels[2].arm = 0.0
    with pytest.raises(ValueError, match=r"wheels\[2\]\.arm"):
        fg.Controller(params)
    params = fg.ControllerParams()
    params.geometry.wheels[1].arm_side = 0.5
    with pytest.raises(ValueError, match="arm_side"):
        fg.Controller(params)
    params = fg.ControllerParams()
    params.geometry.wheel_radius = -0.08
    with pytest.raises(ValueError, match="wheel_radius"):
        fg.Controller(params)
