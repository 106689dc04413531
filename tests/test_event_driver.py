"""forceguide.EventDriver from Python: its parameters are the configuration's (ros.scan_delay,
ros.joint_states_timeout, 1 / estimator.sample_rate_hz), and it applies a scan at its slot and
steps with the stamps' dt (the policy itself: core/tests/test_event_driver.cpp)."""
from __future__ import annotations

import math

import numpy as np

import forceguide as fg
from forceguide.config import config_from_mapping

MS = 1_000_000


def test_the_driver_takes_the_configurations_timing():
    config = config_from_mapping({"ros": {"scan_delay": 0.004, "joint_states_timeout": 0.3},
                                  "estimator": {"sample_rate_hz": 500.0}})
    driver = fg.EventDriver(fg.Controller(config), config)
    p = driver.params
    assert (p.scan_delay, p.silence, p.nominal_dt) == (0.004, 0.3, 1.0 / 500.0)
    assert driver.slot(10 * MS) == 14 * MS


def test_a_scan_goes_in_at_its_slot_and_dt_is_the_stamps_step():
    config = config_from_mapping({"ros": {"scan_delay": 0.002}})
    controller = fg.Controller(config)
    driver = fg.EventDriver(controller, config)
    frame = fg.Frame()
    driver.joint_state(0, frame, math.inf)
    assert driver.restarted and driver.last_dt == 1.0 / config.estimator.sample_rate_hz
    ranges = np.full(181, 2.0)
    assert driver.push_scan(1 * MS, driver.slot(1 * MS), ranges, -math.pi / 2, math.pi / 2, math.pi / 180)
    driver.joint_state(2 * MS, frame, 2e-3)
    assert driver.applied == [] and driver.waiting == 1 and driver.last_dt == 2e-3
    driver.joint_state(3 * MS, frame, 1e-3)
    (applied,) = driver.applied
    assert applied.stamp == 1 * MS and applied.stats.accepted and applied.stats.beams == 181
    assert controller.last.scan_age == driver.last_dt  # applied just before this tick's step
