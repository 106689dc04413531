"""What the simulated people share: patience (giving up after being held still) and the checks
of their parameters."""
from __future__ import annotations

import math

__all__ = ["Patience", "check_fields"]



class Patience:
    """Gives up after the platform has been held still for ``give_up_after`` seconds: planar
    speed of P below ``still_speed`` and yaw rate below ``still_yaw_rate`` (turning in place is
    moving), counted from ``grace`` seconds after ``start`` (setting off takes a moment)."""

    def __init__(self, give_up_after: float, still_speed: float, still_yaw_rate: float,
                 start: float = 0.0, grace: float = 1.0):
        self.give_up_after, self.still_speed = float(give_up_after), float(still_speed)
        self.still_yaw_rate, self.start, self.grace = float(still_yaw_rate), float(start), float(grace)
        self.still_since: float | None = None
        self.gave_up_at: float | None = None

    def reset(self) -> None:
        self.still_since, self.gave_up_at = None, None

    def update(self, t: float, speed: float, yaw_rate: float) -> bool:
        """True once the person has given up (from then on)."""
        if self.gave_up_at is not None:
            return True
        if speed < self.still_speed and abs(yaw_rate) < self.still_yaw_rate and \
                t > self.start + self.grace:
            if self.still_since is None:
                self.still_since = t
            if t - self.still_since >= self.give_up_after:
                self.gave_up_at = t
                return True
        else:
            self.still_since = None
        return False


def check_fields(params, positive=(), non_negative=(), name=""):
    for key in positive:
        value = getattr(params, key)
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                           and value > 0.0):
            raise ValueError(f"{name}.{key} must be a finite number > 0, got {value!r}")
    for key in non_negative:
        value = getattr(params, key)
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                           and value >= 0.0):
            raise ValueError(f"{name}.{key} must be a finite number >= 0, got {value!r}")
