"""An adversarial pusher (issue 13's stress campaign): a person who shoves the platform toward
the obstacles and jerks the handle, to see whether shared control still never collides.

It holds the handle (robot-frame force at the handle pole, like the others), and:
  * aims at the nearest obstacle ahead of it in the world (a box centre, or a wall beside it
    when none is ahead), pushing with ``force`` along that bearing and twisting toward it with
    a torque proportional to the bearing error (capped at ``max_torque``);
  * jerks the handle at random times (a Poisson process of rate ``jerk_rate``): for
    ``jerk_time`` a force of ``jerk_force`` in a random direction and a random couple of up to
    ``jerk_torque``;
  * gives up after being held still for ``give_up_after`` seconds (sim.people.Patience).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from .patience import Patience, check_fields as _check_fields
from .platform import Push

__all__ = ["AdversarialParams", "AdversarialPusher"]


@dataclass(frozen=True)
class AdversarialParams:
    force: float = 14.0          #: steady shove toward the target [N]
    k_torque: float = 4.0        #: twist toward the target per radian of bearing error [N m/rad]
    max_torque: float = 3.0      #: [N m]
    jerk_rate: float = 0.5       #: jerks per second (Poisson) [1/s]
    jerk_time: float = 0.15      #: [s]
    jerk_force: float = 40.0     #: [N]
    jerk_torque: float = 4.0     #: [N m]
    start: float = 0.5           #: starts pushing at [s]
    give_up_after: float = 5.0   #: held still this long: gives up [s]
    still_speed: float = 0.03    #: [m/s]
    still_yaw_rate: float = 0.05  #: [rad/s]

    def validate(self) -> None:
        _check_fields(self, positive=("force", "jerk_time", "give_up_after", "still_speed", "still_yaw_rate"),
                      non_negative=("k_torque", "max_torque", "jerk_rate", "jerk_force", "jerk_torque", "start"),
                      name="AdversarialParams")


class AdversarialPusher:
    """``targets``: (x, y) world points to aim at (the obstacle boxes' centres); ``walls_y``:
    the corridor's wall lines (aimed at, beside the robot, once no target is ahead)."""

    def __init__(self, params: AdversarialParams | None = None, targets: Sequence[Sequence[float]] = (),
                 walls_y: Sequence[float] = ()):
        self.params = params or AdversarialParams()
        self.params.validate()
        self.targets = [tuple(map(float, t)) for t in targets]
        self.walls_y = [float(w) for w in walls_y]
        self.patience = Patience(self.params.give_up_after, self.params.still_speed,
                                 self.params.still_yaw_rate, start=self.params.start)

    @property
    def gave_up_at(self) -> float | None:
        return self.patience.gave_up_at

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.patience.reset()
        self.next_jerk = self.params.start + self._wait()
        self.jerk_until = -math.inf
        self.jerk = (0.0, 0.0, 0.0)
        self.jerks = 0

    def _wait(self) -> float:
        rate = self.params.jerk_rate
        return math.inf if rate <= 0.0 else float(self.rng.exponential(1.0 / rate))

    def _aim(self, x: float, y: float) -> tuple[float, float]:
        ahead = [t for t in self.targets if t[0] > x + 0.3]
        if ahead:
            return min(ahead, key=lambda t: math.hypot(t[0] - x, t[1] - y))
        if self.walls_y:
            wall = min(self.walls_y, key=lambda w: abs(w - y))
            return x + 0.8, wall
        return x + 1.0, y

    def __call__(self, t: float, loop) -> Push | None:
        p = self.params
        if t < p.start:
            return None
        vx, vy, wz = loop.platform.twist().tolist()
        if self.patience.update(t, math.hypot(vx, vy), wz):
            return None
        x, y, yaw = loop.platform.pose().tolist()
        tx, ty = self._aim(x, y)
        bearing = math.remainder(math.atan2(ty - y, tx - x) - yaw, 2.0 * math.pi)
        fx, fy = p.force * math.cos(bearing), p.force * math.sin(bearing)
        tz = max(-p.max_torque, min(p.max_torque, p.k_torque * bearing))
        if t >= self.next_jerk:
            angle = float(self.rng.uniform(-math.pi, math.pi))
            self.jerk = (p.jerk_force * math.cos(angle), p.jerk_force * math.sin(angle),
                         float(self.rng.uniform(-p.jerk_torque, p.jerk_torque)))
            self.jerk_until = t + p.jerk_time
            self.next_jerk = t + p.jerk_time + self._wait()
            self.jerks += 1
        if t < self.jerk_until:
            fx, fy, tz = fx + self.jerk[0], fy + self.jerk[1], tz + self.jerk[2]
        return Push(force=(fx, fy, 0.0), torque=(0.0, 0.0, tz))

    def describe(self) -> dict:
        return {"kind": "adversarial", "gave_up_at": self.gave_up_at, "jerks": self.jerks,
                "params": asdict(self.params)}
