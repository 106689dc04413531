"""Simulated people who push the platform. Each is ``person(t, loop) -> Push | None`` with a
``reset(rng)`` that the loop calls with its seeded generator, so a run is a function of its seed.

* :class:`ScriptedPush` -- steps, ramps and impulses at chosen points: estimator validation.
* :class:`PathFollower` -- walks behind the handle along a reference path, pushing with limited
  force and torque, a reaction delay and a tremor (thesis section 4.6.1).
* :class:`BlindfoldedPusher` -- pushes forward with a chosen force and a small random yaw
  torque, never steers on purpose, gives up after being held still (thesis section 4.6.2).
  The sweeps' corridor person until issue 12; kept as it was.
* :class:`WalkingPusher` -- a blindfolded participant worth simulating (issue 12): the hands
  hold the handle through a spring-damper arm, the body walks behind the platform with its own
  walking dynamics and preferred speed, the push goes toward where the person means to go *in
  the world* (the corridor's far end), the body turns with the platform, and the person gives
  up only after a documented patience. The corridor's default person.
* :class:`SightedWalker` -- a sighted participant: a :class:`PathFollower` walking a path they
  see (in the corridor, a collision-free path the lattice search finds), with the same
  patience.

Forces are in the robot frame (a hand on the handle turns with the platform), except the
:class:`WalkingPusher`'s, which come from where the hands and the handle are in the world.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .path_follower import (PathFollower, PathFollowerParams, ReferencePath,  # noqa: F401
                            SightedParams, SightedWalker, s_path)
from .patience import Patience, check_fields as _check_fields  # noqa: F401
from .platform import Push
from .walker import WalkingPusher, WalkingPusherParams  # noqa: F401

# The people live one per module (path_follower, walker, adversary); their names stay here too.
__all__ = ["Segment", "ScriptedPush", "PathFollower", "PathFollowerParams", "BlindfoldedPusher",
           "BlindfoldedParams", "WalkingPusher", "WalkingPusherParams", "SightedWalker",
           "SightedParams", "Patience", "ReferencePath", "s_path"]

# ------------------------------------------------------------------------------- scripted


@dataclass(frozen=True)
class Segment:
    """One scripted push: ``shape`` "step" (constant), "ramp" (0 to full over the segment),
    "impulse" (a half-sine of the segment's duration); ``force`` (fx, fy) [N] and ``torque`` tz
    [N m] in the robot frame, at ``point`` (robot frame, None = the handle above P).

    ``rise`` [s] (default 0: ideal edges) gives a step a raised-cosine onset and release of that
    duration, and a ramp a raised-cosine release: a person's hand builds up and lets go of a force
    over ~0.1-0.2 s, it cannot apply an ideal step (whose edges also excite the chassis's ~15 Hz
    mode on the DEA springs). An impulse is smooth already and ignores it."""

    start: float
    stop: float
    force: tuple[float, float] = (0.0, 0.0)
    torque: float = 0.0
    point: tuple[float, float, float] | None = None
    shape: str = "step"
    rise: float = 0.0

    def __post_init__(self):
        if self.shape not in ("step", "ramp", "impulse"):
            raise ValueError(f"Segment.shape must be step, ramp or impulse, not {self.shape!r}")
        if not (math.isfinite(self.start) and math.isfinite(self.stop)):
            raise ValueError(f"Segment start and stop must be finite, got {self.start}, {self.stop}")
        if not self.stop > self.start:
            raise ValueError(f"Segment.stop ({self.stop}) must be after start ({self.start})")
        if not (math.isfinite(self.rise) and self.rise >= 0.0):
            raise ValueError(f"Segment.rise must be a finite number >= 0 s, got {self.rise}")
        edges = 2.0 if self.shape == "step" else 1.0
        if self.shape != "impulse" and edges * self.rise > self.stop - self.start + 1e-12:
            raise ValueError(f"Segment.rise ({self.rise} s) does not fit in a {self.shape} of "
                             f"{self.stop - self.start:g} s")
        values = (*self.force, self.torque, *(self.point or ()))
        if len(self.force) != 2 or not all(math.isfinite(float(v)) for v in values):
            raise ValueError("Segment force must be (fx, fy) and force, torque, point finite")

    @property
    def pushes(self) -> bool:
        """True if the segment applies a force (a pure couple has no point)."""
        return any(float(f) != 0.0 for f in self.force)

    def scale(self, t: float) -> float:
        u = (t - self.start) / (self.stop - self.start)
        if self.shape == "impulse":
            return math.sin(math.pi * u)
        k = u if self.shape == "ramp" else 1.0
        if self.rise > 0.0:
            if self.shape == "step":
                k *= _smooth_edge((t - self.start) / self.rise)
            k *= _smooth_edge((self.stop - t) / self.rise)
        return k


def _smooth_edge(x: float) -> float:
    """0 -> 1 along a raised cosine for x in [0, 1]; 0 before, 1 after."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return 0.5 - 0.5 * math.cos(math.pi * x)


class ScriptedPush:
    """A script of :class:`Segment` s; nothing outside them.

    Segments may overlap: their forces and torques add (e.g. a torque step while a forward push
    goes on). Overlapping segments that both apply a force must apply it at the same point (one
    hand); a pure torque (force (0, 0)) is a couple and combines with any."""

    def __init__(self, segments: Sequence[Segment]):
        self.segments = sorted(segments, key=lambda s: s.start)
        for i, a in enumerate(self.segments):
            for b in self.segments[i + 1:]:
                if b.start >= a.stop:
                    break
                if a.pushes and b.pushes and a.point != b.point:
                    raise ValueError(f"scripted segments pushing at different points overlap at "
                                     f"t = {b.start} s ({a.point} and {b.point})")
        self._last: Push | None = None
        self._last_key: tuple | None = None

    def reset(self, rng: np.random.Generator) -> None:  # deterministic: nothing to draw
        self._last, self._last_key = None, None

    def __call__(self, t: float, loop) -> Push | None:
        fx = fy = tz = 0.0
        point = None
        active = False
        for seg in self.segments:
            if seg.start > t:
                break
            if t < seg.stop:
                k = seg.scale(t)
                fx += k * seg.force[0]
                fy += k * seg.force[1]
                tz += k * seg.torque
                if seg.pushes:
                    point = seg.point
                active = True
        if not active:
            self._last, self._last_key = None, None
            return None
        key = (fx, fy, tz, point)
        if key != self._last_key:  # the same object while nothing changes: no per-tick update
            self._last_key = key
            self._last = Push(force=(fx, fy, 0.0), torque=(0.0, 0.0, tz), point=point)
        return self._last

    @property
    def duration(self) -> float:
        return self.segments[-1].stop if self.segments else 0.0


# ------------------------------------------------------------------------------ blindfolded


@dataclass(frozen=True)
class BlindfoldedParams:
    """A blindfolded participant of the obstacle course."""

    force: float = 8.0           #: forward push [N] (seeded spread below)
    force_spread: float = 0.25   #: relative uniform spread of the force between people
    yaw_torque_rms: float = 0.3  #: random yaw torque, an Ornstein-Uhlenbeck process [N m]
    yaw_torque_tau: float = 1.0  #: its correlation time [s]
    start: float = 0.5           #: starts pushing at [s]
    give_up_after: float = 3.0   #: stops pushing after being held still this long [s]
    still_speed: float = 0.03    #: below this planar speed of P the platform is "held still" [m/s]
    still_yaw_rate: float = 0.05  #: ... and below this yaw rate [rad/s] (turning in place is moving)
    #: the hand's lateral offset from the handle pole [m] (+ left): an off-centre push, whose
    #: force also turns the platform (0: on the pole, above P)
    push_offset_y: float = 0.0

    def validate(self) -> None:
        _check_fields(self, positive=("force", "yaw_torque_tau", "give_up_after", "still_speed",
                                      "still_yaw_rate"),
                      non_negative=("force_spread", "yaw_torque_rms", "start"), name="BlindfoldedParams")
        value = self.push_offset_y
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise ValueError(f"BlindfoldedParams.push_offset_y must be a finite number, got {value!r}")


class BlindfoldedPusher:
    """Pushes straight ahead (robot frame) and never steers on purpose; gives up when held still."""

    def __init__(self, params: BlindfoldedParams | None = None):
        self.params = params or BlindfoldedParams()
        self.gave_up_at: float | None = None

    def reset(self, rng: np.random.Generator) -> None:
        p = self.params
        self.rng = rng
        self.force = p.force * (1.0 + p.force_spread * float(rng.uniform(-1.0, 1.0)))
        self.torque = 0.0
        self.still_since: float | None = None
        self.gave_up_at = None
        self.last_t = 0.0

    def __call__(self, t: float, loop) -> Push | None:
        p = self.params
        dt, self.last_t = t - self.last_t, t
        if t < p.start or self.gave_up_at is not None:
            return None
        # Ornstein-Uhlenbeck: exact discretisation, stationary RMS yaw_torque_rms.
        a = math.exp(-dt / p.yaw_torque_tau)
        self.torque = a * self.torque + p.yaw_torque_rms * math.sqrt(1 - a * a) * float(self.rng.normal())
        vx, vy, wz = loop.platform.twist().tolist()
        held = math.hypot(vx, vy) < p.still_speed and abs(wz) < p.still_yaw_rate
        if held and t > p.start + 1.0:
            self.still_since = t if self.still_since is None else self.still_since
            if t - self.still_since >= p.give_up_after:
                self.gave_up_at = t
                return None
        else:
            self.still_since = None
        point = None
        if p.push_offset_y:
            x, y, z = loop.platform.handle_point
            point = (x, y + p.push_offset_y, z)
        return Push(force=(self.force, 0.0, 0.0), point=point, torque=(0.0, 0.0, self.torque))
