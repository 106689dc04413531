"""The generated MuJoCo model matches the configuration the controller uses (issue 3).

Every expectation is computed here from the configuration and the geometry's definition
(A_i on a square at L_diag, B_i = A_i + arm_side*L_arm*(-sin b, cos b), the wheel radius, the
steering range), and compared with what MuJoCo itself reports (body, joint, geom and site
positions after mj_forward) -- never with the generator's own numbers.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import mujoco  # noqa: E402  (a runtime dependency: never skipped)

import forceguide as fg  # noqa: E402
from forceguide.sim import (BoxObstacle, CylinderObstacle, SimParams, build_mjcf,  # noqa: E402
                            build_model, expected_c_acc, platform_spec)
from forceguide.sim.model import GROUP_OBSTACLE, GROUP_ROBOT  # noqa: E402


def config_geometry(config):
    """(axes (4, 2), arm (4,), arm_side (4,), steer range (4, 2) [rad], radius) from the TOML
    values, by the definitions in config.py's schema."""
    g = config.to_dict()["geometry"]
    alpha = np.radians(g["alpha_deg"])
    axes = g["l_diag"] * np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
    arm = np.broadcast_to(np.asarray(g["l_arm"], dtype=float), (4,))
    side = np.asarray(g["arm_side"], dtype=float)
    lo = np.radians(np.broadcast_to(np.asarray(g["steer_min_deg"], dtype=float), (4,)))
    hi = np.radians(np.broadcast_to(np.asarray(g["steer_max_deg"], dtype=float), (4,)))
    return axes, arm, side, np.stack([lo, hi], axis=1), g["wheel_radius"]


@pytest.fixture(scope="module")
def default_config():
    return fg.load_config()


@pytest.fixture(scope="module")
def custom_config(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "custom.toml"
    path.write_text(
        "[geometry]\n"
        "l_diag = 0.3\n"
        "l_arm = [0.05, 0.06, 0.07, 0.08]\n"
        "wheel_radius = 0.1\n"
        "steer_min_deg = -100.0\n"
        "steer_max_deg = 95.0\n"
        "[dea]\n"
        "k = 500.0\n"
        "d = 2.5\n")
    return fg.load_config(path)


def robot_frame(m, d, world_xy):
    """World (x, y) of points -> the chassis frame (the chassis is the robot frame)."""
    cid = m.body("chassis").id
    rot = d.xmat[cid].reshape(3, 3)
    pts = np.atleast_2d(world_xy)
    full = np.column_stack([pts, np.zeros(len(pts))]) if pts.shape[1] == 2 else pts
    return ((full - d.xpos[cid]) @ rot)[:, 0:2]


@pytest.mark.parametrize("which", ["default_config", "custom_config"])
def test_axes_contacts_limits_and_radius_follow_the_config(request, which):
    config = request.getfixturevalue(which)
    axes, arm, side, limits, radius = config_geometry(config)
    m, _ = build_model(config)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    for trial in range(4):
        beta = rng.uniform(limits[:, 0], limits[:, 1])
        for i in range(4):
            d.qpos[m.joint(f"steer{i}").qposadr[0]] = beta[i]
        mujoco.mj_forward(m, d)
        for i in range(4):
            hinge = m.joint(f"steer{i}")
            # steering axis: vertical hinge through A_i
            np.testing.assert_allclose(robot_frame(m, d, d.xanchor[hinge.id][None, 0:2])[0], axes[i],
                                       atol=1e-9)
            np.testing.assert_allclose(d.xaxis[hinge.id], [0, 0, 1], atol=1e-12)
            # wheel centre and contact: offset by arm_side*arm along the axle n(beta)
            n = np.array([-math.sin(beta[i]), math.cos(beta[i])])
            expected_b = axes[i] + side[i] * arm[i] * n
            tyre = m.geom(f"tyre{i}").id
            np.testing.assert_allclose(robot_frame(m, d, d.geom_xpos[tyre][None, 0:2])[0], expected_b,
                                       atol=1e-9)
            contact = d.site_xpos[m.site(f"contact{i}").id]
            np.testing.assert_allclose(contact[2], 0.0, atol=1e-9)  # on the floor at rest pose
            # the spin axis is the axle n(beta), and the core's contact point agrees
            spin = m.joint(f"spin{i}").id
            np.testing.assert_allclose(d.xaxis[spin][0:2], n, atol=1e-9)
            core_b = config.to_params().geometry.wheels[i].contact_point(beta[i])
            np.testing.assert_allclose([core_b.x, core_b.y], expected_b, atol=1e-12)
    for i in range(4):
        hinge = m.joint(f"steer{i}")
        assert m.jnt_limited[hinge.id]
        np.testing.assert_allclose(m.jnt_range[hinge.id], limits[i], atol=1e-12)
        np.testing.assert_allclose(m.geom(f"tyre{i}").size[0], radius)
        np.testing.assert_allclose(m.geom(f"wheel{i}").size[0], radius)


def test_dea_and_drive_actuators_follow_the_config(custom_config):
    m, spec = build_model(custom_config)
    k, dd = custom_config.to_dict()["dea"]["k"], custom_config.to_dict()["dea"]["d"]
    for i in range(4):
        a = m.actuator(f"dea{i}")
        assert m.actuator_trnid[a.id, 0] == m.joint(f"steer{i}").id
        # force = K ctrl - K q - D qdot: a spring K and a damper D about the set point
        np.testing.assert_allclose(a.gainprm[0], k)
        np.testing.assert_allclose(a.biasprm[0:3], [0.0, -k, -dd])
        drive = m.actuator(f"drive{i}")
        assert m.actuator_trnid[drive.id, 0] == m.joint(f"spin{i}").id
        assert drive.forcerange[1] == spec.sim.propulsion_torque_limit


def test_masses_reproduce_the_thesis_c_acc():
    """C_acc = L_arm * R * (m_total/4 - m_wheel) for the model's masses is table 4.2's 5.87e-2."""
    m, spec = build_model()
    total = float(np.sum(m.body_mass))
    np.testing.assert_allclose(total, spec.total_mass)
    wheel = float(m.body("wheel0").mass[0])
    c_acc = 0.0903 * 0.08 * (total / 4 - wheel)
    assert c_acc == pytest.approx(5.87e-2, rel=0.01)
    assert expected_c_acc(spec) == pytest.approx(c_acc)


def test_the_platform_rests_on_its_tyres_only_with_the_chassis_clear_of_the_floor():
    m, spec = build_model()
    d = mujoco.MjData(m)
    d.qpos[2] = spec.wheel_radius
    mujoco.mj_step(m, d, 500)
    tyres = {m.geom(f"tyre{i}").id for i in range(4)}
    touching = {int(g) for g in d.contact.geom[: d.ncon].ravel()} - {m.geom("floor").id}
    assert touching == tyres
    chassis = m.geom("chassis").id
    bottom = d.geom_xpos[chassis][2] - m.geom_size[chassis][2]
    assert bottom > 0.1  # a wheel diameter up, a few cm clear of the wheel tops
    # sunk by the soft contact only (well under a millimetre)
    assert abs(d.qpos[2] - spec.wheel_radius) < 1e-3


def test_obstacles_are_static_seen_by_the_laser_group_and_collide_with_the_robot():
    obstacles = [BoxObstacle((2.0, 1.0), (0.4, 0.2, 0.8), yaw=0.3, name="box"),
                 CylinderObstacle((-1.0, 0.5), 0.15, 0.6)]
    m, _ = build_model(obstacles=obstacles)
    box, cyl = m.geom("box"), m.geom("obstacle1")
    assert box.bodyid[0] == 0 and cyl.bodyid[0] == 0  # world body: static
    np.testing.assert_allclose(box.pos, [2.0, 1.0, 0.4])
    np.testing.assert_allclose(box.size, [0.2, 0.1, 0.4])
    np.testing.assert_allclose(cyl.size[0:2], [0.15, 0.3])
    assert box.group[0] == GROUP_OBSTACLE
    # every robot collider can touch an obstacle, the floor cannot
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != 0 and m.geom_group[g] == GROUP_ROBOT and m.geom_contype[g] == 0 \
                and m.geom_conaffinity[g]:
            assert m.geom_conaffinity[g] & box.contype[0]
    floor = m.geom("floor")
    assert not (floor.contype[0] & box.conaffinity[0]) and not (box.contype[0] & floor.conaffinity[0])


def test_bad_sim_parameters_are_rejected_with_their_name():
    with pytest.raises(ValueError, match="SimParams.timestep"):
        platform_spec(None, SimParams(timestep=0.0))
    with pytest.raises(ValueError, match="LaserParams.beams"):
        platform_spec(None, SimParams().with_laser(beams=0))
    with pytest.raises(ValueError, match="obstacle"):
        build_mjcf(obstacles=[BoxObstacle((0, 0), (0.0, 1.0, 1.0))])
