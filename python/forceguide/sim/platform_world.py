"""The simulated AZIMUT-3 in its world: pose, twist, contact points, collisions, clearance.

Ground truth read from MuJoCo's state (never from a sensor or a map): what the experiments score
and the laser and the people look at. A part of :class:`forceguide.sim.platform.Platform` (a
mixin on its state).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PlatformInWorld", "Contact"]


@dataclass(frozen=True)
class Contact:
    """A contact between a robot geom and an obstacle geom."""

    robot_geom: str
    obstacle_geom: str
    distance: float                       #: signed distance, negative = penetration [m]
    position: tuple[float, float, float]  #: world [m]


class PlatformInWorld:
    """Where the platform is and what it touches."""

    def _rotation(self) -> np.ndarray:
        """Chassis orientation of the current state (from qpos; xmat is one step older)."""
        rot = np.empty(9)
        self._mj.mju_quat2Mat(rot, self.data.qpos[3:7])
        return rot.reshape(3, 3)

    @property
    def handle_point(self) -> tuple[float, float, float]:
        """The default push point, the top of the handle pole, in robot coordinates [m]."""
        return tuple(self._handle)

    def pose(self) -> np.ndarray:
        """(x, y, yaw) of P in the world [m, m, rad]."""
        q = self.data.qpos
        w, x, y, z = q[3:7]
        return np.array([q[0], q[1], math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))])

    def twist(self) -> np.ndarray:
        """True twist of P in the robot frame: (vx, vy, wz) [m/s, m/s, rad/s]."""
        # Free joint: qvel[0:3] is the linear velocity of the body origin (P) in the world,
        # qvel[3:6] the angular velocity in the body frame. R^T v with R from the quaternion.
        w, x, y, z = self._quat.tolist()
        vx, vy, vz, _, _, wz = self._qvel6.tolist()
        bx = (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz
        by = 2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz
        return np.array((bx, by, wz))

    def world_velocity(self) -> np.ndarray:
        """(vx, vy) of P in the world and the yaw rate [m/s, m/s, rad/s]."""
        d = self.data
        w = self._rotation() @ d.qvel[3:6]
        return np.array([d.qvel[0], d.qvel[1], w[2]])

    def contact_points(self) -> np.ndarray:
        """Ground contact B_i of each wheel in the robot frame (x, y) [m] (the contact sites,
        as of the last forward pass)."""
        d = self.data
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        out = np.empty((4, 2))
        for i, site in enumerate(self._contact_sites):
            out[i] = (rot.T @ (d.site_xpos[site] - d.xpos[self.chassis_id]))[0:2]
        return out

    # ---------------------------------------------------------------------------- collisions

    def in_collision(self) -> bool:
        """True if any robot geom touches any obstacle geom (MuJoCo contacts, never a map)."""
        d = self.data
        n = d.ncon
        if n == 0 or self.obstacle_geoms.size == 0:
            return False
        contact = d.contact
        g1 = contact.geom1.tolist()
        floor = self._floor
        # By the collision filter every contact is tyre-floor or robot-obstacle: look closer
        # only at contacts that do not involve the floor (usually none: geom2 is not even read).
        if g1.count(floor) == n:
            return False
        g2 = contact.geom2.tolist()
        is_robot, is_obstacle = self._is_robot, self._is_obstacle
        for a, b in zip(g1, g2):
            if a != floor and b != floor and ((is_robot[a] and is_obstacle[b]) or
                                              (is_robot[b] and is_obstacle[a])):
                return True
        return False

    def obstacle_contacts(self) -> list[Contact]:
        """Every current contact between a robot geom and an obstacle."""
        d, m = self.data, self.model
        out = []
        for k in range(d.ncon):
            c = d.contact[k]
            a, b = int(c.geom1), int(c.geom2)
            if self._is_obstacle[a] and self._is_robot[b]:
                a, b = b, a
            if self._is_robot[a] and self._is_obstacle[b]:
                out.append(Contact(m.geom(a).name, m.geom(b).name, float(c.dist),
                                   tuple(float(v) for v in c.pos)))
        return out

    def clearance(self, distmax: float = 10.0) -> float:
        """Smallest signed distance between any robot geom and any obstacle [m]
        (``mj_geomDistance``; negative = penetration; ``distmax`` if nothing is nearer)."""
        mj, m, d = self._mj, self.model, self.data
        best = float(distmax)
        for a in self.robot_geoms:
            for b in self.obstacle_geoms:
                best = min(best, mj.mj_geomDistance(m, d, int(a), int(b), best, None))
        return best
