"""The simulated platform against rigid-body statics, the DEA's admittance, the laser's geometry
and the closed loop with the core Controller (issue 3).

Expectations come from physics: a wheel's steering torque balances the moment of the ground's
rolling force about its axis, tau_i = arm_side*L_arm*f_i (annex A.7); a push held by four equal
velocity servos loads each wheel with f_i = -F/4; a force along the axles passes through the
steering axes; the DEA is a spring K about its set point; a wall at distance r returns r.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg  # noqa: E402
from forceguide.sim import (BoxObstacle, ConstantPush, Laser, LaserParams, Platform, Push,  # noqa: E402
                            SimLoop, SimParams, expected_c_acc)

ARM = 0.0903
SIDE = np.array([1.0, 1.0, -1.0, -1.0])  # wheel order FL, RL, RR, FR: contacts outboard
EXACT = SimParams(torque_noise_std=0.0)   # statics without sensor noise


def at_rest(platform: Platform, steer, push: Push, seconds: float = 1.0) -> None:
    platform.reset(steer=steer)
    platform.apply_command(steer_angle=steer, wheel_speed=np.zeros(4))
    platform.settle(0.3)
    platform.set_push(push)
    platform.step(int(round(seconds / platform.timestep)))


def estimate(platform: Platform) -> np.ndarray:
    w = fg.wrench_from_steer_torques(platform.core_geometry(), platform.steer_actuator_torque(),
                                     platform.steer_angles())
    return np.array([w.fx, w.fy, w.tz])


@pytest.fixture(scope="module")
def platform():
    return Platform(sim=EXACT, steer=np.zeros(4))


@pytest.mark.parametrize("timestep", [1e-3, 5e-4])
def test_forward_push_is_sensed_as_the_rolling_force_of_each_wheel(timestep):
    """F at the handle, wheels parallel, propulsion holding zero speed: each wheel's ground
    force is -F/4 along x, so tau_i = arm_side*L_arm*(-F/4): left -L_arm F/4, right +L_arm F/4."""
    p = Platform(sim=SimParams(torque_noise_std=0.0, timestep=timestep), steer=np.zeros(4))
    force = 20.0
    at_rest(p, np.zeros(4), Push(force=(force, 0.0, 0.0)))
    expected = SIDE * ARM * (-force / 4)
    np.testing.assert_allclose(p.steer_actuator_torque(), expected, rtol=0.10)
    fx, fy, tz = estimate(p)
    assert fx == pytest.approx(force, rel=0.02)
    assert abs(fy) < 0.05 and abs(tz) < 0.05
    assert np.allclose(p.true_wrench(), (force, 0.0, 0.0))
    assert abs(p.twist()[0]) < 0.005  # held: a creep of millimetres per second


def test_lateral_push_with_parallel_wheels_passes_through_the_axes(platform):
    at_rest(platform, np.zeros(4), Push(force=(0.0, 20.0, 0.0)))
    assert np.max(np.abs(platform.steer_actuator_torque())) < 0.01
    assert abs(platform.twist()[1]) < 0.005  # and friction holds it


def test_pure_torque_is_sensed_positive_and_fully_in_mode_3(platform):
    torque = 5.0
    # Mode 3: axles through P, so only rolling forces can balance a torque about P
    at_rest(platform, platform.mode3_steer(), Push(torque=(0.0, 0.0, torque)))
    fx, fy, tz = estimate(platform)
    assert tz == pytest.approx(torque, rel=0.05)
    assert abs(fx) < 0.1 and abs(fy) < 0.1
    # parallel wheels: lateral friction takes a share, the sign stays right
    at_rest(platform, np.zeros(4), Push(torque=(0.0, 0.0, torque)))
    assert 0.1 * torque < estimate(platform)[2] <= 1.05 * torque


def test_forward_push_in_mode_3_is_sensed_forward_but_biased_low(platform):
    force = 20.0
    at_rest(platform, platform.mode3_steer(), Push(force=(force, 0.0, 0.0)))
    fx, fy, tz = estimate(platform)
    assert 0.1 * force < fx < force  # friction along the axles takes the rest
    assert abs(fy) < 0.1 and abs(tz) < 0.1


def test_push_off_centre_reduces_to_p_with_its_moment(platform):
    point = (-0.25, 0.25, 0.1)
    at_rest(platform, np.zeros(4), Push(force=(20.0, 0.0, 0.0), point=point))
    fx, fy, tz = platform.true_wrench()
    assert (fx, fy) == (20.0, 0.0) and tz == pytest.approx(-point[1] * 20.0)
    est = estimate(platform)
    assert est[0] == pytest.approx(20.0, rel=0.02)
    assert est[2] < 0.0  # the sign of the moment is sensed (magnitude shared with friction)


def test_world_frame_push_is_reported_in_the_robot_frame():
    p = Platform(sim=EXACT, pose=(1.0, 2.0, math.pi / 2), steer=np.zeros(4))
    p.set_push(Push(force=(10.0, 0.0, 0.0), point=(0.2, 0.0, 0.0), frame="world"))
    fx, fy, tz = p.true_wrench()
    # robot x points along world +y: a world +x force is robot -y, at a point 0.2 m ahead
    assert fx == pytest.approx(0.0, abs=1e-9) and fy == pytest.approx(-10.0)
    assert tz == pytest.approx(0.2 * -10.0)
    np.testing.assert_allclose(p.pose(), (1.0, 2.0, math.pi / 2), atol=1e-12)
    np.testing.assert_allclose(p.body_point((1.0, 2.2, p.data.qpos[2])), (0.2, 0.0, 0.0), atol=1e-12)


def test_dea_follows_its_set_point_and_deflects_as_a_spring(platform):
    platform.reset(steer=np.zeros(4))
    target = np.array([0.4, -0.3, 0.2, -0.5])
    platform.apply_command(steer_angle=target, wheel_speed=np.zeros(4))
    platform.step(1000)  # 0.5 rad at <= 2 rad/s with the profile and the set-point lag: < 1 s
    np.testing.assert_allclose(platform.steer_angles(), target, atol=1e-3)
    assert abs(platform.pose()[0]) < 0.01  # turning offset wheels does not drag the chassis
    # under a load the hinge sits off its set point by tau / K (X/F = 1/(Ds + K) at DC)
    at_rest(platform, np.zeros(4), Push(force=(20.0, 0.0, 0.0)))
    k = platform.spec.dea_k
    deflection = platform.steer_angles() - platform.steer_reference()
    np.testing.assert_allclose(deflection, -platform.steer_actuator_torque() / k, atol=2e-5)


def test_the_inertial_steering_torque_matches_c_acc():
    """Accelerating the platform on its own: s_i*tau_i / phi_ddot = C_acc (eq. 4.3)."""
    p = Platform(sim=EXACT, steer=np.zeros(4))
    p.apply_command(steer_angle=np.zeros(4), wheel_speed=np.zeros(4))
    p.settle(0.3)
    f, amp, n = 0.5, 3.0, 4000
    torque, speed = [], []
    for k in range(n):
        p.apply_command(wheel_speed=np.full(4, amp * math.sin(2 * math.pi * f * k * 1e-3)))
        p.step(1)
        torque.append(p.steer_actuator_torque() * SIDE)
        speed.append(p.wheel_speeds()[0])
    t = np.arange(n)[n // 2:] * 1e-3
    accel = np.gradient(np.array(speed), 1e-3)[n // 2:]
    tau = np.array(torque)[n // 2:].mean(axis=1)
    basis = np.stack([np.sin(2 * math.pi * f * t), np.cos(2 * math.pi * f * t), np.ones_like(t)], 1)
    a_fit = np.linalg.lstsq(basis, accel, rcond=None)[0]
    t_fit = np.linalg.lstsq(basis, tau, rcond=None)[0]
    ratio = complex(*t_fit[0:2]) / complex(*a_fit[0:2])
    assert abs(ratio) == pytest.approx(expected_c_acc(p.spec), rel=0.03)
    assert abs(ratio) == pytest.approx(5.87e-2, rel=0.03)  # table 4.2
    assert abs(math.degrees(np.angle(ratio))) < 5.0


def test_laser_sees_a_wall_at_its_distance_and_not_the_robot():
    wall_x = 2.0
    p = Platform(sim=SimParams(torque_noise_std=0.0), steer=np.zeros(4),
                 obstacles=[BoxObstacle((wall_x + 0.1, 0.0), (0.2, 6.0, 1.0), name="wall")])
    laser = Laser(p, seed=4)
    ranges = laser.scan()
    assert len(ranges) == 683
    mount = laser.pose_in_robot()[0]
    ahead = np.abs(laser.angles) < math.radians(1.0)
    # perpendicular distance from the scanner to the wall's face, within the 1 cm noise
    assert np.all(np.abs(ranges[ahead] - (wall_x - mount)) < 0.04)
    # off-axis beams hit the same plane: r cos(angle) = distance
    front = (ranges <= laser.params.range_max) & (np.abs(laser.angles) < math.radians(60))
    np.testing.assert_allclose(ranges[front] * np.cos(laser.angles[front]), wall_x - mount, atol=0.05)
    # beams that miss everything (backwards of +-90 deg: nothing there) read just beyond the
    # range (the map's "no return"), or +inf (REP-117) with no_return_inf
    missed = np.abs(laser.angles) > math.radians(100)
    above = float(np.nextafter(np.float32(laser.params.range_max), np.float32(np.inf)))
    assert np.all(ranges[missed] == above) and above > laser.params.range_max
    rep117 = Laser(p, LaserParams(no_return_inf=True), seed=4).scan()
    assert np.all(np.isinf(rep117[missed]))
    # with no obstacles at all the scan is empty: the robot's own geoms are never seen
    bare = Platform(sim=SimParams().with_laser(mount_x=0.0))
    assert np.all(Laser(bare).scan() == above)


def test_collisions_are_mujoco_contacts_with_obstacles_and_clearance_is_a_distance():
    gap = 0.3
    front = 0.25  # chassis half length
    p = Platform(sim=EXACT, steer=np.zeros(4),
                 obstacles=[BoxObstacle((front + gap + 0.05, 0.0), (0.1, 0.4, 1.0), name="block")])
    p.settle(0.1)
    assert not p.in_collision()
    assert p.clearance() == pytest.approx(gap, abs=0.01)
    # push it into the block
    p.set_push(Push(force=(80.0, 0.0, 0.0), point=(0.0, 0.0, 0.1)))
    p.apply_command(steer_angle=np.zeros(4), wheel_speed=np.full(4, 0.4 / 0.08))
    hit = False
    for _ in range(3000):
        p.step(1)
        if p.in_collision():
            hit = True
            break
    assert hit
    contacts = p.obstacle_contacts()
    assert contacts and all(c.obstacle_geom == "block" for c in contacts)
    assert p.clearance() < 0.005


def run_push(seed: int, seconds: float, **sim):
    loop = SimLoop(sim=SimParams(**sim), person=ConstantPush(Push(force=(10.0, 0.0, 0.0)), start=0.2),
                   laser=True, seed=seed)
    return loop.run(seconds)


def test_a_steady_push_at_the_handle_drives_the_platform_forward_with_the_controller():
    log = run_push(seed=3, seconds=5.0)
    params = fg.load_config().to_params().motion_assistance
    v_goal = min(10.0 / params.d_ttf, params.v_max)
    last = log.t > log.t[-1] - 1.0
    assert log.pose[-1, 0] > 1.0                       # it went forward ...
    assert np.all(np.abs(log.pose[:, 1]) < 0.05)       # ... straight ...
    assert log.twist[last, 0].mean() == pytest.approx(v_goal, rel=0.1)  # ... at the set speed
    assert np.all(log.mode[last] == int(fg.Mode.FORWARD))
    # at constant speed the ground holds back exactly the push: the estimate is the push
    assert log.wrench_est[last, 0].mean() == pytest.approx(10.0, rel=0.1)
    np.testing.assert_allclose(log.wrench_true[last], [[10.0, 0.0, 0.0]] * int(last.sum()))
    assert not log.collision.any()
    assert len(log.scan_t) == pytest.approx(5.0 * 10, abs=1)  # the laser at 10 Hz


def test_same_seed_same_run_other_seed_other_noise():
    a, b, c = (run_push(seed=s, seconds=1.0) for s in (7, 7, 8))
    for name, value in a.as_dict().items():
        np.testing.assert_array_equal(value, b.as_dict()[name], err_msg=name)
    assert not np.array_equal(a.steer_torque, c.steer_torque)
