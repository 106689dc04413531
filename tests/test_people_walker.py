"""The blindfolded walker of issue 12 (sim/people.py WalkingPusher) and the sighted walker:
the arm's spring-damper force against its closed form, a push toward the far end in the world
(a yawed platform sees a lateral force, an off-pole grip a couple), the patience, determinism
under the seed, and how the corridor picks its person (the sweeps' person.<field> axes)."""
from __future__ import annotations

import math
from dataclasses import asdict, fields, replace
from types import SimpleNamespace

import numpy as np
import pytest

from forceguide.sim.people import (BlindfoldedParams, Patience, ReferencePath, SightedParams,
                                   SightedWalker, WalkingPusher, WalkingPusherParams)

QUIET = dict(tremor_force=0.0, yaw_torque_rms=0.0, heading_drift_rms=0.0, variability=0.0)


class FakePlatform:
    """What the walker reads of a Platform: qpos (x, y, z, quaternion), qvel (world linear,
    body angular) and the handle point."""

    def __init__(self, x=0.0, y=0.0, yaw=0.0, vx=0.0, vy=0.0, wz=0.0, z=0.85):
        self.data = SimpleNamespace(qpos=np.zeros(7), qvel=np.zeros(6))
        self.handle_point = (0.0, 0.0, z)
        self.set(x, y, yaw, vx, vy, wz)

    def set(self, x, y, yaw, vx=0.0, vy=0.0, wz=0.0):
        q = self.data.qpos
        q[0:3] = (x, y, 0.08)
        q[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        self.data.qvel[:] = (vx, vy, 0.0, 0.0, 0.0, wz)


def fake_loop(**state):
    return SimpleNamespace(platform=FakePlatform(**state))


# ------------------------------------------------------------------ the arm's force


def test_spring_damper_force_is_its_closed_form():
    """The arm frozen (arm_time and step_time huge: the hands' target and the body do not
    move): once the grip is displaced by d and moves at v, F = K (target - grip) + D (target
    velocity - grip velocity) = -K d - D v, in the world frame, at the grip."""
    k, d = 300.0, 20.0
    params = WalkingPusherParams(arm_stiffness=k, arm_damping=d, arm_time=1e9, step_time=1e9,
                                 walk_time=1e9, update_rate_hz=1000.0, start=0.0, **QUIET)
    person = WalkingPusher(params, goal=(10.0, 0.0))
    person.reset(np.random.default_rng(0))
    loop = fake_loop()
    assert person(0.0, loop) is not None              # hands on, body behind the handle
    assert person.force == pytest.approx((0.0, 0.0), abs=1e-12)
    disp, vel = (0.02, -0.01), (0.3, 0.05)
    loop.platform.set(disp[0], disp[1], 0.0, *vel)
    push = person(0.001, loop)
    expected = (-k * disp[0] - d * vel[0], -k * disp[1] - d * vel[1])
    assert push.frame == "world"
    assert push.force[0] == pytest.approx(expected[0], rel=1e-6, abs=1e-6)
    assert push.force[1] == pytest.approx(expected[1], rel=1e-6, abs=1e-6)
    assert push.point == (0.0, 0.0, 0.85)           # the top of the pole above P


def test_the_arm_pushes_the_force_meant_along_the_aim():
    """Against a platform that does not move, the arm's regulation settles the force on the
    meant force: along the world direction to the goal, growing to max_force (the platform lags
    the pace); the body has walked to its place behind the grip."""
    params = WalkingPusherParams(start=0.0, max_force=12.0, update_rate_hz=250.0, **QUIET)
    person = WalkingPusher(params, goal=(3.0, 4.0))   # the aim: atan2(4, 3) from the origin
    person.reset(np.random.default_rng(0))
    loop = fake_loop()
    for k in range(6000):
        person(k * 1e-3, loop)
    fx, fy = person.force
    assert math.hypot(fx, fy) == pytest.approx(12.0, rel=0.02)
    assert math.atan2(fy, fx) == pytest.approx(math.atan2(4.0, 3.0), abs=0.01)
    assert math.hypot(*person.e) < 0.05                # the arm back near its comfortable place


# ------------------------------------------------------------- toward the far end (world)


def _run(pose, params, seconds=2.5, seed=0, goal=(3.68, 0.0)):
    from forceguide.sim import SimLoop

    person = WalkingPusher(params, goal=goal)
    loop = SimLoop(None, person=person, pose=pose, seed=seed, laser=False)
    return loop.run(seconds), person


def test_a_yawed_platform_sees_a_lateral_force():
    """The goal straight ahead in the world, the platform yawed 0.5 rad left: the person pushes
    along world +x, so in the robot frame fy / fx = -tan(0.5)."""
    yaw = 0.5
    log, person = _run((-0.6, 0.0, yaw), WalkingPusherParams(**QUIET), seconds=1.5)
    assert person.aim_heading == pytest.approx(0.0, abs=1e-9)
    pushing = log.wrench_true[:, 0] > 1.0
    assert pushing.sum() > 200
    w = log.wrench_true[pushing]
    yaw_now = log.pose[pushing, 2]
    # world direction of the robot-frame force = yaw + atan2(fy, fx): the aim, 0
    world = yaw_now + np.arctan2(w[:, 1], w[:, 0])
    assert np.max(np.abs(world)) < 0.06
    assert np.median(w[:, 1] / w[:, 0]) == pytest.approx(-math.tan(yaw), abs=0.05)


def test_an_off_pole_grip_makes_a_couple():
    """The grip 0.2 m left of the pole: a forward push fx there is also tz = -0.2 fx about P."""
    log, _ = _run((-0.6, 0.0, 0.0), WalkingPusherParams(push_offset_y=0.2, **QUIET), seconds=1.5)
    pushing = log.wrench_true[:, 0] > 1.0
    w = log.wrench_true[pushing]
    assert np.allclose(w[:, 2], 0.0 * w[:, 1] - 0.2 * w[:, 0], atol=0.02)


def test_the_walker_pushes_the_platform_at_its_pace():
    """A free floor: after setting off the platform rolls at about the preferred speed."""
    log, person = _run((0.0, 0.0, 0.0), WalkingPusherParams(speed=0.3, **QUIET), seconds=7.0)
    late = log.t > 5.0
    assert np.mean(log.twist[late, 0]) == pytest.approx(0.3, abs=0.05)
    assert person.gave_up_at is None


# -------------------------------------------------------------------------- patience


def test_patience_counts_held_still_time_and_resets_on_motion():
    p = Patience(give_up_after=2.0, still_speed=0.03, still_yaw_rate=0.05, start=0.0, grace=1.0)
    assert not p.update(0.5, 0.0, 0.0)              # within the grace
    assert not p.update(1.5, 0.0, 0.0)              # still from 1.5 s
    assert not p.update(3.0, 0.0, 0.0)
    assert not p.update(3.2, 0.2, 0.0)              # moved: starts over
    assert not p.update(3.3, 0.0, 0.1)              # turning in place is moving
    assert not p.update(3.4, 0.0, 0.0)
    assert p.update(5.4, 0.0, 0.0) and p.gave_up_at == 5.4
    assert p.update(5.5, 1.0, 0.0)                  # gave up stays given up


def test_the_walker_gives_up_after_its_patience():
    """A platform held still: the person pushes on, and lets go give_up_after seconds after
    the grace second that follows the start (default patience 8 s, longer than the old 3 s)."""
    assert WalkingPusherParams().give_up_after == 8.0 > BlindfoldedParams().give_up_after
    params = WalkingPusherParams(start=0.5, give_up_after=3.0, **QUIET)
    person = WalkingPusher(params)
    person.reset(np.random.default_rng(0))
    loop = fake_loop()
    pushes = [person(k * 1e-3, loop) for k in range(6000)]
    assert person.gave_up_at == pytest.approx(0.5 + 1.0 + 3.0, abs=0.005)
    k_gave = int(round(person.gave_up_at / 1e-3))
    assert pushes[k_gave - 10] is not None and all(p is None for p in pushes[k_gave + 1:])


# ----------------------------------------------------------------------- determinism


def test_same_seed_same_person_other_seed_another():
    a, pa = _run((0.0, 0.0, 0.0), WalkingPusherParams(), seconds=1.5, seed=3)
    b, pb = _run((0.0, 0.0, 0.0), WalkingPusherParams(), seconds=1.5, seed=3)
    c, pc = _run((0.0, 0.0, 0.0), WalkingPusherParams(), seconds=1.5, seed=4)
    assert np.array_equal(a.wrench_true, b.wrench_true) and np.array_equal(a.pose, b.pose)
    assert pa.describe() == pb.describe()
    assert pa.speed != pc.speed and not np.array_equal(a.wrench_true, c.wrench_true)


def test_reset_restarts_the_person():
    person = WalkingPusher(WalkingPusherParams(start=0.0))
    loop = fake_loop()
    person.reset(np.random.default_rng(7))
    first = [person(k * 1e-3, loop).force for k in range(300)]
    person.reset(np.random.default_rng(7))
    again = [person(k * 1e-3, loop).force for k in range(300)]
    assert first == again


# ------------------------------------------------------------------------ parameters


def test_every_parameter_is_validated():
    WalkingPusherParams().validate()
    for bad in ({"speed": 0.0}, {"arm_stiffness": -1.0}, {"aim": "north"}, {"variability": 1.0},
                {"min_force": 30.0}, {"give_up_after": math.nan}, {"push_offset_y": math.inf}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            replace(WalkingPusherParams(), **bad).validate()


def test_the_corridor_person_and_the_sweep_axes():
    """person.<field> axes are applied as replace(Params(), **values): every field of the new
    person is one; a full BlindfoldedParams record (what the sweeps pass today, asdict of one)
    still selects the old pusher; a partial dict is the walker's."""
    from forceguide.experiments.corridor import person_params

    kind, p = person_params(None, None)
    assert kind == "walker" and p == WalkingPusherParams()
    for f in fields(WalkingPusherParams):
        value = getattr(WalkingPusherParams(), f.name)
        assert person_params(None, {f.name: value}) == ("walker", WalkingPusherParams())
    assert person_params(None, asdict(BlindfoldedParams(force=6.0))) == \
        ("blindfolded", BlindfoldedParams(force=6.0))
    assert person_params("blindfolded", {"force": 6.0})[1] == BlindfoldedParams(force=6.0)
    assert person_params(None, {"speed": 0.2, "give_up_after": 5.0})[1].give_up_after == 5.0
    assert person_params(None, SightedParams(speed=0.25))[0] == "sighted"
    with pytest.raises(TypeError, match="forse"):
        person_params(None, {"forse": 1.0})
    with pytest.raises(ValueError, match="speed"):
        person_params(None, {"speed": -1.0})


# -------------------------------------------------------------------------- sighted


def test_the_sighted_walker_follows_its_path_and_has_patience():
    """A straight path along +x from the start: the sighted walker pushes the platform along
    it (the path follower), and gives up when the platform is held still."""
    from forceguide.sim import SimLoop

    path = ReferencePath(np.array([[0.0, 0.0], [3.0, 0.0]]))
    walker = SightedWalker(path, SightedParams(give_up_after=2.0))
    log = SimLoop(None, person=walker, seed=0, laser=False).run(6.0)
    assert log.pose[-1, 0] > 0.5 and abs(log.pose[-1, 1]) < 0.1
    assert walker.gave_up_at is None
    still = SightedWalker(path, SightedParams(give_up_after=2.0, max_force=0.5, tremor_force=0.0))
    still.reset(np.random.default_rng(0))
    loop = SimpleNamespace(platform=SimpleNamespace(twist=lambda: np.zeros(3),
                                                    pose=lambda: np.zeros(3)))
    for k in range(4000):
        still(k * 1e-3, loop)
    assert still.gave_up_at == pytest.approx(3.0, abs=0.005)
