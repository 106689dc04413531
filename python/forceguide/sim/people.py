"""Simulated people who push the platform. Each is ``person(t, loop) -> Push | None`` with a
``reset(rng)`` that the loop calls with its seeded generator, so a run is a function of its seed.

* :class:`ScriptedPush` -- steps, ramps and impulses at chosen points: estimator validation.
* :class:`PathFollower` -- walks behind the handle along a reference path, pushing with limited
  force and torque, a reaction delay and a tremor (thesis section 4.6.1).
* :class:`BlindfoldedPusher` -- pushes forward with a chosen force and a small random yaw
  torque, never steers on purpose, gives up after being held still (thesis section 4.6.2).

Forces are in the robot frame (a hand on the handle turns with the platform).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .platform import Push

__all__ = ["Segment", "ScriptedPush", "PathFollower", "PathFollowerParams", "BlindfoldedPusher",
           "BlindfoldedParams", "ReferencePath", "s_path"]


# ------------------------------------------------------------------------------- scripted


@dataclass(frozen=True)
class Segment:
    """One scripted push: ``shape`` "step" (constant), "ramp" (0 to full over the segment),
    "impulse" (a half-sine of the segment's duration); ``force`` (fx, fy) [N] and ``torque`` tz
    [N m] in the robot frame, at ``point`` (robot frame, None = the handle above P)."""

    start: float
    stop: float
    force: tuple[float, float] = (0.0, 0.0)
    torque: float = 0.0
    point: tuple[float, float, float] | None = None
    shape: str = "step"

    def __post_init__(self):
        if self.shape not in ("step", "ramp", "impulse"):
            raise ValueError(f"Segment.shape must be step, ramp or impulse, not {self.shape!r}")
        if not self.stop > self.start:
            raise ValueError(f"Segment.stop ({self.stop}) must be after start ({self.start})")

    def scale(self, t: float) -> float:
        u = (t - self.start) / (self.stop - self.start)
        if self.shape == "ramp":
            return u
        if self.shape == "impulse":
            return math.sin(math.pi * u)
        return 1.0


class ScriptedPush:
    """A sequence of non-overlapping :class:`Segment` s; nothing between them."""

    def __init__(self, segments: Sequence[Segment]):
        self.segments = sorted(segments, key=lambda s: s.start)
        for a, b in zip(self.segments, self.segments[1:]):
            if b.start < a.stop:
                raise ValueError(f"scripted segments overlap at t = {b.start} s")

    def reset(self, rng: np.random.Generator) -> None:  # deterministic: nothing to draw
        pass

    def __call__(self, t: float, loop) -> Push | None:
        for seg in self.segments:
            if seg.start <= t < seg.stop:
                k = seg.scale(t)
                return Push(force=(k * seg.force[0], k * seg.force[1], 0.0),
                            torque=(0.0, 0.0, k * seg.torque), point=seg.point)
        return None

    @property
    def duration(self) -> float:
        return self.segments[-1].stop if self.segments else 0.0


# --------------------------------------------------------------------------- reference path


class ReferencePath:
    """A polyline in the world plane with arc-length parametrisation."""

    def __init__(self, points: np.ndarray):
        self.points = np.asarray(points, dtype=float)
        seg = np.diff(self.points, axis=0)
        self.lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.s = np.concatenate([[0.0], np.cumsum(self.lengths)])

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        return np.array([np.interp(s, self.s, self.points[:, 0]), np.interp(s, self.s, self.points[:, 1])])

    def project(self, p: Sequence[float]) -> tuple[float, float]:
        """(arc length of the nearest point, distance to the path) for a point p."""
        a, seg = self.points[:-1], np.diff(self.points, axis=0)
        rel = np.asarray(p[:2]) - a
        u = np.clip(np.sum(rel * seg, axis=1) / np.maximum(self.lengths ** 2, 1e-18), 0.0, 1.0)
        nearest = a + u[:, None] * seg
        d = np.hypot(*(nearest - np.asarray(p[:2])).T)
        k = int(np.argmin(d))
        return float(self.s[k] + u[k] * self.lengths[k]), float(d[k])


def s_path(spacing: float = 0.01) -> ReferencePath:
    """The 5 m reference path of the path-following trial (the thesis's shape is not given):
    1.2 m straight, a 90 deg left turn of radius 1.2 m, a 90 deg right turn of radius 1.2 m,
    and a straight to 5 m in all. Radii well above the Mode-1 minimum (0.5 m)."""
    r, straight = 1.2, 1.2
    arc = 0.5 * math.pi * r
    tail = 5.0 - straight - 2 * arc
    pts = [np.array([0.0, 0.0]), np.array([straight, 0.0])]
    for a in np.arange(spacing / r, 0.5 * math.pi + 1e-12, spacing / r):  # left, centre (straight, r)
        pts.append(np.array([straight + r * math.sin(a), r - r * math.cos(a)]))
    cx, cy = straight + 2 * r, r  # right turn, heading +y -> +x, centre to the right of the heading
    for a in np.arange(spacing / r, 0.5 * math.pi + 1e-12, spacing / r):
        pts.append(np.array([cx - r * math.cos(a), cy + r * math.sin(a)]))
    end = pts[-1]
    pts.append(end + np.array([tail, 0.0]))
    return ReferencePath(np.array(pts))


# --------------------------------------------------------------------------- path follower


@dataclass(frozen=True)
class PathFollowerParams:
    """A person walking a path behind the handle. Seeded draws perturb speed and gains."""

    speed: float = 0.35            #: walking speed wanted along the path [m/s]
    lookahead: float = 0.6         #: pure-pursuit look-ahead distance [m]
    k_speed: float = 40.0          #: push per speed error [N/(m/s)]
    k_yaw: float = 40.0            #: torque per yaw-rate error [N m/(rad/s)]
    max_force: float = 25.0        #: the person's force limit [N]
    max_torque: float = 8.0        #: the person's torque limit [N m]
    reaction_delay: float = 0.15   #: between seeing and pushing [s]
    tremor_force: float = 0.8      #: RMS of the force tremor [N]
    tremor_torque: float = 0.2     #: RMS of the torque tremor [N m]
    tremor_hz: float = 6.0         #: centre of the physiological tremor band [Hz]
    stop_distance: float = 0.25    #: lets go when the end is this close [m]
    variability: float = 0.1       #: relative seeded spread of speed and gains


class PathFollower:
    """Pushes along a :class:`ReferencePath`: a speed loop on the forward force (with the
    platform's damping as feed-forward learnt by feel: a steady push of D*v) and a pure-pursuit
    yaw-rate loop on the torque; both delayed by the reaction time, plus tremor."""

    def __init__(self, path: ReferencePath | None = None, params: PathFollowerParams | None = None,
                 feedforward_damping: float = 9.0):
        self.path = path or s_path()
        self.params = params or PathFollowerParams()
        self.feedforward_damping = feedforward_damping
        self.done_at: float | None = None

    def reset(self, rng: np.random.Generator) -> None:
        p = self.params
        spread = lambda: 1.0 + p.variability * float(rng.uniform(-1.0, 1.0))  # noqa: E731
        self.speed, self.k_speed, self.k_yaw = p.speed * spread(), p.k_speed * spread(), p.k_yaw * spread()
        self.phase = rng.uniform(0, 2 * math.pi, size=4)
        self.freq = p.tremor_hz * (1.0 + 0.2 * rng.uniform(-1.0, 1.0, size=4))
        self.pending: deque[tuple[float, float, float]] = deque()
        self.held = (0.0, 0.0)  # the decision being acted on, reaction_delay after it was made
        self.done_at = None
        self.progress = 0.0

    def _intent(self, loop) -> tuple[float, float]:
        """The push the person decides on now, from what they see: (fx [N], tz [N m])."""
        p = self.params
        x, y, yaw = loop.platform.pose()
        vx, _, wz = loop.platform.twist()
        s, _ = self.path.project((x, y))
        self.progress = max(self.progress, s)
        if self.path.length - self.progress < p.stop_distance:
            return 0.0, 0.0
        target = self.path.at(self.progress + p.lookahead)
        dx, dy = target[0] - x, target[1] - y
        alpha = math.atan2(dy, dx) - yaw
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        curvature = 2.0 * math.sin(alpha) / max(math.hypot(dx, dy), 1e-6)
        force = self.feedforward_damping * self.speed + self.k_speed * (self.speed - vx)
        torque = self.k_yaw * (max(vx, 0.05) * curvature - wz)
        return float(np.clip(force, 0.0, p.max_force)), float(np.clip(torque, -p.max_torque, p.max_torque))

    def __call__(self, t: float, loop) -> Push | None:
        p = self.params
        self.pending.append((t + p.reaction_delay, *self._intent(loop)))
        while self.pending and self.pending[0][0] <= t:
            self.held = self.pending.popleft()[1:]
        fx, tz = self.held
        if fx == 0.0 and tz == 0.0:
            if self.progress > 0.5 * self.path.length and self.done_at is None:
                self.done_at = t
            return None
        w = 2 * math.pi * self.freq * t + self.phase
        tremor_f = p.tremor_force * math.sqrt(2.0) * 0.5 * (math.sin(w[0]) + math.sin(w[1]))
        tremor_t = p.tremor_torque * math.sqrt(2.0) * 0.5 * (math.sin(w[2]) + math.sin(w[3]))
        return Push(force=(max(fx + tremor_f, 0.0), 0.0, 0.0), torque=(0.0, 0.0, tz + tremor_t))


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
    still_speed: float = 0.03    #: below this forward speed the platform is "held still" [m/s]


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
        if loop.platform.twist()[0] < p.still_speed and t > p.start + 1.0:
            self.still_since = t if self.still_since is None else self.still_since
            if t - self.still_since >= p.give_up_after:
                self.gave_up_at = t
                return None
        else:
            self.still_since = None
        return Push(force=(self.force, 0.0, 0.0), torque=(0.0, 0.0, self.torque))
