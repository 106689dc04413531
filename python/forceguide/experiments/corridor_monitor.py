"""The corridor run's monitor: the SimLoop's ``stop`` callback that watches every tick for a
collision, the end line and the person giving up, and samples the clearance."""
from __future__ import annotations

import math
import sys
from typing import Any, Sequence

from .corridor_layouts import CorridorLayout

__all__ = ["Monitor"]


class Monitor:
    """The loop's ``stop`` callback: collision (every tick), end line, give-up, clearance."""

    def __init__(self, loop, layout: CorridorLayout, pusher, clearance_every: int,
                 progress: bool, label: str):
        import mujoco

        self._mj = mujoco
        self.loop, self.pusher = loop, pusher
        self.platform = p = loop.platform
        self.end_x = layout.end_x
        names = [p.model.geom(int(g)).name for g in p.obstacle_geoms]
        self.obstacle_ids = [int(g) for g, n in zip(p.obstacle_geoms, names) if not n.startswith("wall")]
        self.wall_ids = [int(g) for g, n in zip(p.obstacle_geoms, names) if n.startswith("wall")]
        self.robot_ids = [int(g) for g in p.robot_geoms]
        self._qpos = p.data.qpos
        self.every = max(1, int(clearance_every))
        self.count = 0
        self.outcome: str | None = None
        self.stop_reason: str | None = None
        self.t_outcome: float | None = None
        self.collision: dict[str, Any] | None = None
        self.min_obstacle = (math.inf, None)  # (distance, time)
        self.min_wall = (math.inf, None)
        self.progress, self.label = progress, label
        self._next_report = 0.0
        self.sample()

    def _distance(self, geoms: Sequence[int]) -> float:
        distance, m, d = self._mj.mj_geomDistance, self.platform.model, self.platform.data
        best = 10.0
        for a in self.robot_ids:
            for b in geoms:
                x = distance(m, d, a, b, best, None)
                if x < best:  # min(best, x)
                    best = x
        return best

    def sample(self) -> None:
        t = self.platform.time
        if self.obstacle_ids:
            dist = self._distance(self.obstacle_ids)
            if dist < self.min_obstacle[0]:
                self.min_obstacle = (dist, t)
        if self.wall_ids:
            dist = self._distance(self.wall_ids)
            if dist < self.min_wall[0]:
                self.min_wall = (dist, t)

    def __call__(self, loop) -> bool:
        p = self.platform
        self.count += 1
        # the loop has just called p.in_collision() on this state (SimLoop.collision)
        if loop.collision:
            # The contacts of the step just taken: detected at the state of tick time loop.t.
            self.sample()
            contacts = p.obstacle_contacts()
            x, y, yaw = p.pose().tolist()
            self.outcome, self.t_outcome = "collided", loop.t
            self.collision = {
                "time": loop.t,
                "pose": [x, y, yaw],
                "contacts": [{"robot_geom": c.robot_geom, "obstacle_geom": c.obstacle_geom,
                              "kind": "wall" if c.obstacle_geom.startswith("wall") else "obstacle",
                              "distance": c.distance, "position": list(c.position)}
                             for c in contacts],
            }
            return True
        if self.count % self.every == 0:
            self.sample()
        t_now = loop.t + loop.dt
        if self._qpos.item(0) >= self.end_x:
            self.sample()
            self.outcome, self.t_outcome = "reached_end", t_now
            return True
        if self.pusher.gave_up_at is not None:
            self.sample()
            self.outcome, self.stop_reason, self.t_outcome = "stopped", "gave_up", self.pusher.gave_up_at
            return True
        if self.progress and t_now >= self._next_report:
            self._next_report += 2.0
            x, y, _ = p.pose().tolist()
            print(f"[{self.label}] t = {t_now:5.1f} s  x = {x:5.2f} m  y = {y:+5.2f} m",
                  file=sys.stderr, flush=True)
        return False
