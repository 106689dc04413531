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
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .platform import Push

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

    @property
    def curvature(self) -> np.ndarray:
        """Signed curvature [1/m] at each vertex: the heading's turn over the mean length of the
        two adjacent segments (0 at the ends; left turns positive)."""
        if getattr(self, "_curvature", None) is None:
            seg = np.diff(self.points, axis=0)
            heading = np.arctan2(seg[:, 1], seg[:, 0])
            turn = np.angle(np.exp(1j * np.diff(heading)))
            out = np.zeros(len(self.points))
            if len(turn):
                out[1:-1] = turn / np.maximum(0.5 * (self.lengths[:-1] + self.lengths[1:]), 1e-9)
            self._curvature = out
        return self._curvature

    def at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        return np.array([np.interp(s, self.s, self.points[:, 0]), np.interp(s, self.s, self.points[:, 1])])

    def project(self, p: Sequence[float], near: float | None = None,
                window: float = 1.0) -> tuple[float, float]:
        """(arc length of the nearest point, distance to the path) for a point p. With ``near``
        (an arc length) only the stretch [near - window, near + window] is searched: a
        follower's progress cannot jump to another part of the path that passes close by."""
        lo, hi = 0, len(self.lengths)
        if near is not None:
            lo = max(0, int(np.searchsorted(self.s, near - window, side="right")) - 1)
            hi = max(lo + 1, min(hi, int(np.searchsorted(self.s, near + window, side="left")) + 1))
        a = self.points[lo:hi]
        seg = self.points[lo + 1:hi + 1] - a
        lengths = self.lengths[lo:hi]
        rel = np.asarray(p[:2], dtype=float) - a
        u = np.clip(np.sum(rel * seg, axis=1) / np.maximum(lengths ** 2, 1e-18), 0.0, 1.0)
        nearest = a + u[:, None] * seg
        d = np.hypot(*(nearest - np.asarray(p[:2], dtype=float)).T)
        k = int(np.argmin(d))
        return float(self.s[lo + k] + u[k] * lengths[k]), float(d[k])

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distance of each point (N, 2) to the polyline [m] (the nearest point of any segment)."""
        pts = np.asarray(points, dtype=float)[:, :2]
        a, seg = self.points[:-1], np.diff(self.points, axis=0)
        out = np.empty(len(pts))
        for i in range(0, len(pts), 512):  # (512 x segments) blocks: bounded memory
            rel = pts[i:i + 512, None, :] - a[None]
            u = np.clip(np.sum(rel * seg[None], axis=2) / np.maximum(self.lengths ** 2, 1e-18), 0.0, 1.0)
            d = np.hypot(*(rel - u[..., None] * seg[None]).transpose(2, 0, 1))
            out[i:i + 512] = d.min(axis=1)
        return out


def s_path(spacing: float = 0.01, *, radius: float = 1.25, lead: float = 0.6,
           length: float = 5.0) -> ReferencePath:
    """The 5 m reference path of the path-following trial (the thesis's shape is not given):
    from the origin along +x, a ``lead`` straight, a 90 deg left turn of ``radius``, a 90 deg
    right turn of ``radius`` (an S), and a straight to ``length`` in all. Defaults: 0.6 m, two
    turns of 1.25 m radius (2.5 times the Mode-1 minimum turning radius, 0.5 m), a final
    straight of 0.47 m; it ends at (3.57, 2.5) heading +x. (With 1 m bends the estimate-driven
    platform stalls at the inflection in this simulator: the torque it needs is twice what is
    sensed, see :class:`PathFollowerParams`.) The turns are exact arcs sampled every ``spacing``
    (at 1 cm their chords make the polyline 1e-5 m shorter than ``length``); the tangent is
    continuous at every junction."""
    if not (spacing > 0.0 and radius > 0.0 and lead >= 0.0):
        raise ValueError(f"s_path needs spacing > 0, radius > 0 and lead >= 0 "
                         f"(got {spacing}, {radius}, {lead})")
    tail = length - lead - math.pi * radius
    if tail < 0.0:
        raise ValueError(f"s_path: a {lead} m lead and two quarter turns of {radius} m exceed "
                         f"{length} m")
    n = max(2, int(math.ceil(0.5 * math.pi * radius / spacing)))
    a = np.linspace(0.0, 0.5 * math.pi, n + 1)[1:]
    left = np.column_stack([lead + radius * np.sin(a), radius - radius * np.cos(a)])
    # right turn, heading +y -> +x: centre to the right of the heading, at (lead + 2r, r)
    right = np.column_stack([lead + 2 * radius - radius * np.cos(a), radius + radius * np.sin(a)])
    pts = [np.array([[0.0, 0.0]])]
    if lead > 0.0:
        pts.append(np.array([[lead, 0.0]]))
    pts += [left, right]
    if tail > 0.0:
        pts.append(right[-1:] + np.array([[tail, 0.0]]))
    return ReferencePath(np.vstack(pts))


# --------------------------------------------------------------------------- path follower


@dataclass(frozen=True)
class PathFollowerParams:
    """A person walking a path behind the handle. Seeded draws perturb speed and gains.

    Defaults tuned on the default :func:`s_path` (seeds 0-4, both wrench sources of the path
    scenario): 28-31 s from start to stop (the thesis's participants: 26.5 s and 23 s on
    average), P within 0.05 m of the line with the applied wrench and 0.14 m with the estimate.
    Why these values:

    * ``speed`` 0.3 m/s, ``turn_yaw_rate`` 0.15 rad/s: the person slows to 0.19 m/s in the
      1.25 m bends. A steady yaw rate w takes a torque D_RTF w = 30 w N m (table 4.2), and in
      Mode 1 the wheels sense only about half of a torque in this simulator (tyre friction
      carries the rest), so a bend takes ~5 N m when the six-axis sensor's wrench drives the
      platform and ~10-15 N m when the estimate does: ``max_torque`` 15 N m.
    * A torque applied while the wheels are steered for a bend also reads as a forward force
      (about +0.3-0.5 N per N m here: the unsensed axle forces of the steered wheels project on
      x), so with the estimate the platform speeds up in bends: the person holds it back, hence
      ``min_force`` -6 N (a pull on the handle) and the slow integral ``k_speed_int``.
    * The torque is a feed-forward D_RTF * w_wanted (the platform's rotational damping learnt by
      feel, as ``feedforward_damping`` is for the force), a small proportional term on the yaw
      rate error and a slow integral (``k_yaw_int``): a person adapts within seconds to a
      platform that turns less than expected. Proportional gains of the order of D_RTF
      oscillate with the reaction delay; this torque stays smooth.
    * ``smoothing``: the arm answers a decision along a first-order lag of 0.2 s, on top of the
      0.15 s ``reaction_delay``: force and torque have no steps (fast yaw changes fool the torque
      estimate, see ``sim/model.py``). ``start_accel`` sets off gently, ``approach`` slows down
      before letting go ``stop_distance`` before the end, so that the platform coasts to the end.
    """

    speed: float = 0.3             #: walking speed wanted on straight parts [m/s]
    turn_yaw_rate: float = 0.15    #: slows in bends so that they need at most this yaw rate [rad/s]
    preview: float = 0.8           #: how far ahead along the path the person looks for bends [m]
    lookahead: float = 0.6         #: pure-pursuit look-ahead distance [m]
    k_speed: float = 40.0          #: push per speed error [N/(m/s)]
    k_speed_int: float = 15.0      #: push per integrated speed error (adaptation) [N/m]
    k_yaw: float = 10.0            #: torque per yaw-rate error [N m/(rad/s)]
    k_yaw_int: float = 10.0        #: torque per integrated yaw-rate error (adaptation) [N m/rad]
    max_force: float = 25.0        #: the person's push limit [N]
    min_force: float = -6.0        #: the person's pull limit (holding back) [N]
    max_torque: float = 15.0       #: the person's torque limit [N m]
    reaction_delay: float = 0.15   #: between seeing and pushing [s]
    smoothing: float = 0.2         #: time constant of the arm's response to a decision [s]
    decision_rate_hz: float = 100.0  #: how often the person re-decides (looks) [Hz]
    tremor_force: float = 0.8      #: RMS of the force tremor [N]
    tremor_torque: float = 0.2     #: RMS of the torque tremor [N m]
    tremor_hz: float = 6.0         #: centre of the physiological tremor band [Hz]
    stop_distance: float = 0.25    #: lets go when the end is this close [m]
    approach: float = 0.6          #: slows down over this distance before letting go [m]
    approach_speed: float = 0.15   #: ... to this speed [m/s]
    start_accel: float = 0.2       #: the wanted speed grows from 0 at this rate at the start [m/s^2]
    variability: float = 0.1       #: relative seeded spread of speed and gains

    def validate(self) -> None:
        for name in ("speed", "turn_yaw_rate", "lookahead", "max_force", "max_torque",
                     "decision_rate_hz", "tremor_hz", "start_accel"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"PathFollowerParams.{name} must be > 0, got {value!r}")
        for name in ("preview", "k_speed", "k_speed_int", "k_yaw", "k_yaw_int", "reaction_delay",
                     "smoothing", "tremor_force", "tremor_torque", "stop_distance", "approach",
                     "approach_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"PathFollowerParams.{name} must be >= 0, got {value!r}")
        if not (math.isfinite(self.min_force) and self.min_force <= 0.0):
            raise ValueError(f"PathFollowerParams.min_force must be <= 0, got {self.min_force!r}")
        if not (0.0 <= self.variability < 1.0):
            raise ValueError(f"PathFollowerParams.variability must be in [0, 1), got {self.variability!r}")


class PathFollower:
    """Pushes along a :class:`ReferencePath` from behind the handle (no lateral force).

    Every 1/``decision_rate_hz`` s the person looks: where P is on the path (projected near
    the progress made so far, so that a cut corner never skips a stretch), the speed wanted
    (``speed``, less before a bend), a pure-pursuit yaw rate toward the point ``lookahead``
    ahead. The force is a speed loop with the platform's damping as feed-forward (a steady push
    of D_TTF v, learnt by feel); the torque a feed-forward D_RTF w plus a proportional and a slow
    integral yaw-rate loop. Decisions act after ``reaction_delay`` through a first-order lag
    (``smoothing``), plus tremor. Near the end the person lets go (``done_at``: when the hands
    are off)."""

    def __init__(self, path: ReferencePath | None = None, params: PathFollowerParams | None = None,
                 feedforward_damping: float = 9.0, feedforward_yaw_damping: float = 30.0):
        self.path = path or s_path()
        self.params = params or PathFollowerParams()
        self.params.validate()
        self.feedforward_damping = feedforward_damping
        self.feedforward_yaw_damping = feedforward_yaw_damping
        self.done_at: float | None = None
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        p = self.params
        spread = lambda: 1.0 + p.variability * float(rng.uniform(-1.0, 1.0))  # noqa: E731
        self.speed, self.k_speed, self.k_yaw = p.speed * spread(), p.k_speed * spread(), p.k_yaw * spread()
        self.phase = rng.uniform(0, 2 * math.pi, size=4)
        self.freq = p.tremor_hz * (1.0 + 0.2 * rng.uniform(-1.0, 1.0, size=4))
        #: decisions (time they act, (fx, tz) or None = let go), reaction_delay after being made
        self.pending: deque[tuple[float, tuple[float, float] | None]] = deque()
        self.held: tuple[float, float] | None = (0.0, 0.0)
        self.contact = False       # hands on the handle (from the first decision acted on)
        self.fx = self.tz = 0.0    # the arm's output, before tremor
        self.yaw_integral = 0.0
        self.speed_integral = 0.0
        self.next_decision = 0.0
        self.decision_time = 0.0  # time since the first decision [s]
        self.last_t: float | None = None
        self.done_at = None
        self.progress = 0.0
        self.wanted_speed = self.speed
        self.wanted_yaw_rate = 0.0

    def _intent(self, loop, dt: float) -> tuple[float, float] | None:
        """The push the person decides on now, from what they see: (fx [N], tz [N m]), or None
        to let go."""
        p = self.params
        x, y, yaw = loop.platform.pose().tolist()
        vx, _, wz = loop.platform.twist().tolist()
        s, _ = self.path.project((x, y), near=self.progress, window=max(1.0, 2 * p.lookahead))
        self.progress = max(self.progress, s)
        if self.path.length - self.progress < p.stop_distance:
            return None
        ahead = (self.path.s >= self.progress) & (self.path.s <= self.progress + p.preview)
        kappa = float(np.max(np.abs(self.path.curvature[ahead]))) if np.any(ahead) else 0.0
        v_wanted = min(self.speed, p.turn_yaw_rate / kappa) if kappa > 0.0 else self.speed
        v_wanted = min(v_wanted, p.start_accel * self.decision_time)  # sets off gently
        to_go = self.path.length - self.progress - p.stop_distance
        if p.approach > 0.0 and to_go < p.approach:  # slows down to stop at the end
            v_wanted = min(v_wanted, p.approach_speed + (v_wanted - p.approach_speed) * to_go / p.approach)
        self.wanted_speed = v_wanted
        target = self._ahead(self.progress + p.lookahead)
        dx, dy = target[0] - x, target[1] - y
        alpha = math.atan2(dy, dx) - yaw
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        curvature = 2.0 * math.sin(alpha) / max(math.hypot(dx, dy), 1e-6)
        w_wanted = max(vx, 0.05) * curvature
        self.wanted_yaw_rate = w_wanted
        force = self.feedforward_damping * v_wanted + self.k_speed * (v_wanted - vx)
        if p.k_speed_int > 0.0 and vx > 0.05:  # adapts once the platform rolls
            limit = p.max_force / p.k_speed_int
            self.speed_integral = min(max(self.speed_integral + (v_wanted - vx) * dt, -limit), limit)
            force += p.k_speed_int * self.speed_integral
        error = w_wanted - wz
        torque = self.feedforward_yaw_damping * w_wanted + self.k_yaw * error
        if p.k_yaw_int > 0.0:  # integrate, but never beyond what the torque limit can use
            limit = p.max_torque / p.k_yaw_int
            self.yaw_integral = min(max(self.yaw_integral + error * dt, -limit), limit)
            torque += p.k_yaw_int * self.yaw_integral
        return (min(max(force, p.min_force), p.max_force),
                min(max(torque, -p.max_torque), p.max_torque))

    def _ahead(self, s: float) -> np.ndarray:
        """The path's point at arc length s, continued straight beyond the end (so that the
        pursuit point does not collapse onto the end point as the platform nears it)."""
        if s <= self.path.length:
            return self.path.at(s)
        end, before = self.path.points[-1], self.path.points[-2]
        tangent = (end - before) / max(float(np.hypot(*(end - before))), 1e-12)
        return end + (s - self.path.length) * tangent

    def __call__(self, t: float, loop) -> Push | None:
        p = self.params
        if self.done_at is not None:
            return None
        dt = 0.0 if self.last_t is None else t - self.last_t
        self.last_t = t
        if t + 1e-12 >= self.next_decision:
            period = 1.0 / p.decision_rate_hz
            self.pending.append((t + p.reaction_delay, self._intent(loop, period)))
            self.next_decision += period
            self.decision_time += period
        while self.pending and self.pending[0][0] <= t + 1e-12:
            self.held = self.pending.popleft()[1]
            self.contact = True
        if not self.contact:
            return None
        target = (0.0, 0.0) if self.held is None else self.held
        a = 1.0 if p.smoothing <= 0.0 else -math.expm1(-dt / p.smoothing)
        self.fx += a * (target[0] - self.fx)
        self.tz += a * (target[1] - self.tz)
        if self.held is None and (abs(self.fx) < 0.1 and abs(self.tz) < 0.05 or p.smoothing <= 0.0):
            self.done_at = t  # hands off
            return None
        w = 2 * math.pi * self.freq * t + self.phase
        tremor_f = p.tremor_force * math.sqrt(2.0) * 0.5 * (math.sin(w[0]) + math.sin(w[1]))
        tremor_t = p.tremor_torque * math.sqrt(2.0) * 0.5 * (math.sin(w[2]) + math.sin(w[3]))
        fx = min(max(self.fx + tremor_f, p.min_force), p.max_force)
        return Push(force=(fx, 0.0, 0.0), torque=(0.0, 0.0, self.tz + tremor_t))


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



# ------------------------------------------------------------------------------- patience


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


def _check_fields(params, positive=(), non_negative=(), name=""):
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


# ------------------------------------------------------------------- blindfolded, walking


@dataclass(frozen=True)
class WalkingPusherParams:
    """A blindfolded participant of the obstacle course (thesis 4.6.2) who walks behind the
    platform holding its handle. Every field is a sweep axis (``person.<field>``); the defaults
    and why (nothing here is given by the thesis, which says only that its seven participants
    were blindfolded and told to go through the course):

    Where they go
      * ``speed`` 0.35 m/s: their preferred walking speed. Blindfolded people walk at about
        half their normal 1.2-1.4 m/s; pushing a device they cannot see, slower still. Below
        the platform's v_max (0.5 m/s) so that the person's pace, not the controller's limit,
        sets the speed; the course then takes ~12 s.
      * ``aim`` "direction": they keep pushing along the world heading from where they start
        toward the goal they were shown (the far end): a sense of direction, not of position
        (they cannot see how far aside the platform went). "point": toward the goal point from
        where the handle is (perfect dead reckoning, an upper bound on what a person knows).
      * ``aim_offset`` 0 rad: a constant bias of that heading (+ left), for people who veer;
        ``heading_drift_rms`` 0.03 rad (1.7 deg) with ``heading_drift_tau`` 5 s: its slow random
        drift (an Ornstein-Uhlenbeck process): blindfolded walkers veer by a few degrees.
    How they push (the hands and arms)
      * ``arm_stiffness`` K 300 N/m and ``arm_damping`` D 20 N s/m: the hand's impedance
        between where the person holds it and where the handle is, F = K (target - handle) +
        D (target velocity - handle velocity). Human hand stiffness in the horizontal plane is
        200-800 N/m holding a posture (Mussa-Ivaldi et al. 1985), damping 5-30 N s/m (Tsuji et
        al. 1995); a relaxed pushing arm sits at the low end of both.
      * ``arm_time`` 0.15 s: the arm adjusts the hand's target to push with the force the person
        means, on this time constant (reflexes and voluntary correction); ``arm_range`` 0.15 m:
        how far the hands can move from their comfortable place before the body must follow.
      * ``feedforward_damping`` 9 N s/m: the push per unit of speed the person has learnt the
        platform needs (its D_TTF, by feel), so a steady walk at ``speed`` takes ~3 N;
        ``k_speed`` 30 N/(m/s) and ``k_speed_int`` 10 N/m: they push harder the more the
        platform lags their pace, and keep pushing harder while it stays slow (a blocked
        platform meets ``max_force`` within ~2 s), up to ``max_force`` 20 N (a sustained
        comfortable push on a cart is 20-40 N; 20 is a cautious one); ``min_force`` 0 N: a
        blindfolded pusher never pulls, they ease off.
      * ``reaction_delay`` 0.15 s and ``decision_rate_hz`` 100 Hz: what they feel (their own
        walking speed) changes the force they mean only after a delay.
      * ``tremor_force`` 0.3 N RMS at ``tremor_hz`` 6 Hz (physiological tremor), and a random
        twist of the wrists, ``yaw_torque_rms`` 0.3 N m with ``yaw_torque_tau`` 1 s (as
        :class:`BlindfoldedParams`): never a deliberate steering torque.
      * ``push_offset_y`` 0 m: where the hands grip, aside from the pole (+ left): an off-pole
        grip makes every push also a couple about P.
    How they walk (the body)
      * ``arm_reach`` 0.55 m: the body stands this far behind the grip (the chassis's rear face
        is 0.25 m behind the pole, then a step's room and half a torso).
      * ``walk_time`` 0.5 s: the body closes the gap to its place behind the handle on this
        time constant; ``step_time`` 0.3 s and ``walk_accel`` 1.0 m/s^2: the gait's velocity
        response and acceleration limit (a walker speeds up and slows down over a step or two);
        ``walk_speed_max`` 1.0 m/s.
      * ``turn_time`` 0.6 s, ``turn_rate_max`` 1.5 rad/s: the body turns with the platform (it
        stays behind the handle) on this time constant.
      * ``start`` 0.5 s: hands on the handle; ``start_accel`` 0.3 m/s^2: the wanted pace grows
        from 0 at this rate (setting off).
    When they give up
      * ``give_up_after`` 8 s: held still (P slower than ``still_speed`` 0.03 m/s and turning
        slower than ``still_yaw_rate`` 0.05 rad/s) this long, they let go. Longer than the old
        3 s, which ended trials while the planner was still slowing and turning before an
        obstacle: 8 s is several of the planner's re-plans and of the person's pushes harder,
        yet a stuck trial ends well within the 40 s limit.
    Between people
      * ``variability`` 0.1: seeded relative spread of ``speed``, the arm's K and D and
        ``max_force`` (uniform +-10 %).
    Rates
      * ``update_rate_hz`` 250 Hz: the arm's force is recomputed at this rate and held in
        between (the spring-damper on the platform is slow: sqrt(K / M_TTF) = 5.5 rad/s).
    """

    speed: float = 0.35             #: preferred walking speed [m/s]
    aim: str = "direction"          #: "direction" (a world heading) or "point" (the goal point)
    aim_offset: float = 0.0         #: bias of the heading aimed at, + left [rad]
    heading_drift_rms: float = 0.03  #: random drift of the heading aimed at (OU) [rad]
    heading_drift_tau: float = 5.0  #: its correlation time [s]
    arm_stiffness: float = 300.0    #: K of the hand on the handle [N/m]
    arm_damping: float = 20.0       #: D of the hand on the handle [N s/m]
    arm_time: float = 0.15          #: the arm's force-regulation time constant [s]
    arm_range: float = 0.15         #: how far the hands move from their comfortable place [m]
    feedforward_damping: float = 9.0  #: push per speed learnt by feel [N/(m/s)]
    k_speed: float = 30.0           #: push per speed shortfall [N/(m/s)]
    k_speed_int: float = 10.0       #: push per integrated speed shortfall [N/m]
    max_force: float = 20.0         #: the strongest push [N]
    min_force: float = 0.0          #: the weakest (0: never pulls) [N]
    reaction_delay: float = 0.15    #: between feeling and pushing [s]
    decision_rate_hz: float = 100.0  #: how often the intended force is re-decided [Hz]
    tremor_force: float = 0.3       #: RMS of the force tremor [N]
    tremor_hz: float = 6.0          #: centre of the tremor band [Hz]
    yaw_torque_rms: float = 0.3     #: random wrist twist, OU [N m]
    yaw_torque_tau: float = 1.0     #: its correlation time [s]
    push_offset_y: float = 0.0      #: the grip's lateral offset from the pole, + left [m]
    arm_reach: float = 0.55         #: the body's distance behind the grip [m]
    walk_time: float = 0.5          #: the body's time constant to its place [s]
    step_time: float = 0.3          #: the gait's velocity time constant [s]
    walk_accel: float = 1.0         #: the gait's acceleration limit [m/s^2]
    walk_speed_max: float = 1.0     #: [m/s]
    turn_time: float = 0.6          #: the body's turning time constant [s]
    turn_rate_max: float = 1.5      #: [rad/s]
    start: float = 0.5              #: hands on the handle at [s]
    start_accel: float = 0.3        #: the wanted pace grows from 0 at this rate [m/s^2]
    give_up_after: float = 8.0      #: lets go after being held still this long [s]
    still_speed: float = 0.03       #: "held still": P slower than this [m/s] ...
    still_yaw_rate: float = 0.05    #: ... and turning slower than this [rad/s]
    variability: float = 0.1        #: seeded relative spread between people
    update_rate_hz: float = 250.0   #: the arm's force update rate [Hz]

    def validate(self) -> None:
        name = "WalkingPusherParams"
        _check_fields(self, positive=(
            "speed", "heading_drift_tau", "arm_stiffness", "arm_time", "arm_range", "max_force",
            "decision_rate_hz", "tremor_hz", "yaw_torque_tau", "arm_reach", "walk_time",
            "step_time", "walk_accel", "walk_speed_max", "turn_time", "turn_rate_max",
            "start_accel", "give_up_after", "still_speed", "still_yaw_rate", "update_rate_hz"),
            non_negative=("heading_drift_rms", "arm_damping", "feedforward_damping", "k_speed",
                          "k_speed_int", "reaction_delay", "tremor_force", "yaw_torque_rms",
                          "start"), name=name)
        for key in ("aim_offset", "push_offset_y", "min_force"):
            value = getattr(self, key)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"{name}.{key} must be a finite number, got {value!r}")
        if self.aim not in ("direction", "point"):
            raise ValueError(f"{name}.aim must be 'direction' or 'point', got {self.aim!r}")
        if not self.min_force <= self.max_force:
            raise ValueError(f"{name}.min_force ({self.min_force}) must be <= max_force ({self.max_force})")
        if not (isinstance(self.variability, (int, float)) and 0.0 <= self.variability < 1.0):
            raise ValueError(f"{name}.variability must be in [0, 1), got {self.variability!r}")


class WalkingPusher:
    """A blindfolded person pushing the platform through a spring-damper arm while walking
    behind it (see :class:`WalkingPusherParams` for every parameter and its default).

    Model (world frame, the plane; ``goal`` is where the person means to go):

    * the grip H is on the handle (the pole's top, ``push_offset_y`` aside), moving with the
      platform; the person's body B walks behind it, facing psi, which follows the platform's
      yaw (first order, ``turn_time``);
    * the hands' target is h = B + R(psi) (arm_reach, 0) + e, where e (|e| <= ``arm_range``) is
      the arm's own adjustment; the force on the handle is the arm's spring-damper,
      F = K (h - H) + D (dh/dt - dH/dt), applied at the grip in the world frame (so a yawed
      platform sees a lateral component, and an off-pole grip a couple);
    * the person means a force F* along the aim direction u (world): u is fixed at the first
      push from the grip toward ``goal`` (``aim`` "direction"; "point": re-aimed at the goal),
      plus ``aim_offset`` and a slow drift; |F*| = feedforward_damping * v* + k_speed (v* - v)
      + k_speed_int * integral(v* - v), within [min_force, max_force], where v is the body's own
      walking speed along u and v* the preferred ``speed`` (ramping up at ``start_accel``),
      decided every 1/decision_rate_hz s and acting ``reaction_delay`` later;
    * the arm regulates the force: de/dt = (F* - F) / (K arm_time) (solved implicitly with the
      damper); the body walks to its place, where the arm is comfortable (e = 0) and pushes F*:
      B* = H - R(psi) (arm_reach, 0) + F* / K, with a velocity command dH/dt + (B* - B) /
      walk_time (<= walk_speed_max) that the gait follows on ``step_time`` within
      ``walk_accel``;
    * tremor, a random wrist twist (a pure yaw couple), and :class:`Patience`: held still for
      ``give_up_after`` seconds they let go (``gave_up_at``).

    The body is not a physical object (it is never in the way). Randomness (the spread between
    people, the drift, the tremor's phases, the twist) comes from the generator ``reset`` gets:
    a run is a function of its seed."""

    def __init__(self, params: WalkingPusherParams | None = None, *,
                 goal: Sequence[float] = (3.68, 0.0)):
        self.params = params or WalkingPusherParams()
        self.params.validate()
        self.goal = (float(goal[0]), float(goal[1]))
        self.gave_up_at: float | None = None
        self.reset(np.random.default_rng(0))

    # ------------------------------------------------------------------- state

    def reset(self, rng: np.random.Generator) -> None:
        p = self.params
        self.rng = rng
        spread = lambda: 1.0 + p.variability * float(rng.uniform(-1.0, 1.0))  # noqa: E731
        self.speed = p.speed * spread()
        self.k = p.arm_stiffness * spread()
        self.d = p.arm_damping * spread()
        self.max_force = max(p.max_force * spread(), p.min_force)
        self.phase = rng.uniform(0.0, 2.0 * math.pi, size=2)
        self.freq = p.tremor_hz * (1.0 + 0.2 * rng.uniform(-1.0, 1.0, size=2))
        self.patience = Patience(p.give_up_after, p.still_speed, p.still_yaw_rate, start=p.start)
        self.gave_up_at = None
        self._loop = None
        self.started = False
        self.last_t: float | None = None
        self.next_update = 0.0
        self.next_decision = 0.0
        self.pending: deque[tuple[float, float, float]] = deque()  # (acts at, F*x, F*y)
        self.fdes = (0.0, 0.0)       # the force meant, acting now (world) [N]
        self.force = (0.0, 0.0)      # the arm's force on the handle (world) [N]
        self.aim_heading = 0.0       # the world heading aimed at, without the drift [rad]
        self.drift = 0.0
        self.twist = 0.0
        self.speed_integral = 0.0
        self.wanted = 0.0            # the pace wanted now [m/s]
        self.body = [0.0, 0.0]       # B
        self.body_v = [0.0, 0.0]
        self.psi = 0.0
        self.e = [0.0, 0.0]
        self._push: Push | None = None

    def _bind(self, loop) -> None:
        platform = loop.platform
        self._loop = loop
        self._qpos = platform.data.qpos
        self._qvel = platform.data.qvel
        self._handle_z = float(platform.handle_point[2])

    def _state(self):
        """(x, y, yaw, world vx, vy, yaw rate) of P."""
        x, y, _, qw, qx, qy, qz = self._qpos[0:7].tolist()
        vx, vy, _, _, _, wz = self._qvel[0:6].tolist()
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return x, y, yaw, vx, vy, wz

    def describe(self) -> dict:
        """What the summary records about this person (the seeded draws included)."""
        from dataclasses import asdict

        return {"kind": "walker", "params": asdict(self.params), "goal": list(self.goal),
                "speed": self.speed, "arm_stiffness": self.k, "arm_damping": self.d,
                "max_force": self.max_force, "aim_heading": self.aim_heading,
                "gave_up_at": self.gave_up_at}

    # -------------------------------------------------------------------- tick

    def __call__(self, t: float, loop) -> Push | None:
        p = self.params
        if self.gave_up_at is not None or t < p.start:
            self.last_t = t
            return None
        if self.started and t + 1e-12 < self.next_update:
            return self._push  # held between updates
        if loop is not self._loop:
            self._bind(loop)
        x, y, yaw, vx, vy, wz = self._state()
        c, s = math.cos(yaw), math.sin(yaw)
        off = p.push_offset_y
        hx, hy = x - s * off, y + c * off               # the grip, world
        hvx, hvy = vx - wz * c * off, vy - wz * s * off  # its velocity (w x r, r = R (0, off))
        if self.patience.update(t, math.hypot(vx, vy), wz):
            self.gave_up_at = self.patience.gave_up_at
            self._push = None
            return None
        if not self.started:  # hands on the handle: the body stands behind it, at rest
            self.started = True
            self.psi = yaw
            self.body = [hx - p.arm_reach * c, hy - p.arm_reach * s]
            self.body_v = [0.0, 0.0]
            self.aim_heading = math.atan2(self.goal[1] - hy, self.goal[0] - hx) + p.aim_offset
            self.last_t = t
            self.next_update = t
            self.next_decision = t
        dt = t - self.last_t
        self.last_t = t
        self.next_update += 1.0 / p.update_rate_hz
        # the force meant: decided at the decision rate, acting after the reaction delay
        while t + 1e-12 >= self.next_decision:
            period = 1.0 / p.decision_rate_hz
            fx, fy = self._decide(hx, hy, period)
            self.pending.append((self.next_decision + p.reaction_delay, fx, fy))
            self.next_decision += period
        while self.pending and self.pending[0][0] <= t + 1e-12:
            _, fx, fy = self.pending.popleft()
            self.fdes = (fx, fy)
        fdx, fdy = self.fdes
        k, d = self.k, self.d
        # the body: facing follows the platform's yaw; walks to its place behind the grip
        turn = math.remainder(yaw - self.psi, 2.0 * math.pi) / p.turn_time
        turn = min(max(turn, -p.turn_rate_max), p.turn_rate_max)
        self.psi += turn * dt
        cp, sp = math.cos(self.psi), math.sin(self.psi)
        ax, ay = p.arm_reach * cp, p.arm_reach * sp      # R(psi) (reach, 0)
        bx, by = self.body
        place_x, place_y = hx - ax + fdx / k, hy - ay + fdy / k
        cmd_x = hvx + (place_x - bx) / p.walk_time
        cmd_y = hvy + (place_y - by) / p.walk_time
        n = math.hypot(cmd_x, cmd_y)
        if n > p.walk_speed_max:
            cmd_x, cmd_y = cmd_x * p.walk_speed_max / n, cmd_y * p.walk_speed_max / n
        bvx, bvy = self.body_v
        ddx, ddy = (cmd_x - bvx) * dt / p.step_time, (cmd_y - bvy) * dt / p.step_time
        n, lim = math.hypot(ddx, ddy), p.walk_accel * dt
        if n > lim:
            ddx, ddy = ddx * lim / n, ddy * lim / n
        bvx, bvy = bvx + ddx, bvy + ddy
        bx, by = bx + bvx * dt, by + bvy * dt
        self.body, self.body_v = [bx, by], [bvx, bvy]
        # the arm: the spring-damper between the hands' target and the grip, the target
        # adjusted to push what is meant (implicit in the damper: F = F0 + D de/dt)
        ex, ey = self.e
        tvx, tvy = bvx - turn * ay, bvy + turn * ax      # the target's velocity without de/dt
        f0x = k * (bx + ax + ex - hx) + d * (tvx - hvx)
        f0y = k * (by + ay + ey - hy) + d * (tvy - hvy)
        gain = 1.0 / (k * p.arm_time)
        fx = (f0x + d * gain * fdx) / (1.0 + d * gain)
        fy = (f0y + d * gain * fdy) / (1.0 + d * gain)
        dex, dey = (fdx - fx) * gain, (fdy - fy) * gain
        nex, ney = ex + dex * dt, ey + dey * dt
        n = math.hypot(nex, ney)
        if n > p.arm_range:  # the hands at the end of their range: the body must follow
            nex, ney = nex * p.arm_range / n, ney * p.arm_range / n
            if dt > 0.0:
                dex, dey = (nex - ex) / dt, (ney - ey) / dt
            fx, fy = f0x + d * dex, f0y + d * dey
        self.e = [nex, ney]
        if p.tremor_force > 0.0:
            w0 = 2.0 * math.pi * self.freq[0] * t + self.phase[0]
            w1 = 2.0 * math.pi * self.freq[1] * t + self.phase[1]
            fx += p.tremor_force * math.sin(w0)
            fy += p.tremor_force * math.sin(w1)
        # the wrists' random twist (OU, exact discretisation)
        if p.yaw_torque_rms > 0.0 and dt > 0.0:
            a = math.exp(-dt / p.yaw_torque_tau)
            self.twist = a * self.twist + p.yaw_torque_rms * math.sqrt(1.0 - a * a) * float(self.rng.normal())
        self.force = (fx, fy)
        self._push = Push(force=(fx, fy, 0.0), point=(0.0, off, self._handle_z),
                          torque=(0.0, 0.0, self.twist), frame="world")
        return self._push

    def _decide(self, hx: float, hy: float, period: float) -> tuple[float, float]:
        """The force the person means now (world) [N]: along the aim, by the pace."""
        p = self.params
        if p.heading_drift_rms > 0.0:
            a = math.exp(-period / p.heading_drift_tau)
            self.drift = a * self.drift + p.heading_drift_rms * math.sqrt(1.0 - a * a) * float(self.rng.normal())
        if p.aim == "point":
            heading = math.atan2(self.goal[1] - hy, self.goal[0] - hx) + p.aim_offset + self.drift
        else:
            heading = self.aim_heading + self.drift
        ux, uy = math.cos(heading), math.sin(heading)
        self.wanted = min(self.speed, self.wanted + p.start_accel * period)
        v = self.body_v[0] * ux + self.body_v[1] * uy
        error = self.wanted - v
        force = p.feedforward_damping * self.wanted + p.k_speed * error
        if p.k_speed_int > 0.0:
            limit = self.max_force / p.k_speed_int
            self.speed_integral = min(max(self.speed_integral + error * period, -limit), limit)
            force += p.k_speed_int * self.speed_integral
        force = min(max(force, p.min_force), self.max_force)
        return force * ux, force * uy


# ----------------------------------------------------------------------------- sighted


@dataclass(frozen=True)
class SightedParams(PathFollowerParams):
    """A sighted participant: a :class:`PathFollowerParams` walker (every field of it) who
    also gives up when held still (as :class:`WalkingPusherParams`: ``give_up_after`` 8 s,
    ``still_speed``, ``still_yaw_rate``, counted from ``start`` + 1 s; the path follower starts
    at once, ``start`` 0)."""

    give_up_after: float = 8.0
    still_speed: float = 0.03
    still_yaw_rate: float = 0.05
    start: float = 0.0

    def validate(self) -> None:
        super().validate()
        _check_fields(self, positive=("give_up_after", "still_speed", "still_yaw_rate"),
                      non_negative=("start",), name="SightedParams")


class SightedWalker(PathFollower):
    """A :class:`PathFollower` on a path the person sees (e.g. the collision-free path the
    corridor's lattice search finds), with :class:`Patience`: ``gave_up_at`` once held still
    for ``give_up_after`` seconds."""

    def __init__(self, path: ReferencePath, params: SightedParams | None = None, **kw):
        params = params or SightedParams()
        self.patience = Patience(params.give_up_after, params.still_speed, params.still_yaw_rate,
                                 start=params.start)
        self.gave_up_at: float | None = None
        super().__init__(path, params, **kw)

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self.patience.reset()
        self.gave_up_at = None

    def describe(self) -> dict:
        from dataclasses import asdict

        return {"kind": "sighted", "params": asdict(self.params), "speed": self.speed,
                "path_length": self.path.length, "gave_up_at": self.gave_up_at,
                "done_at": self.done_at}

    def __call__(self, t: float, loop) -> Push | None:
        if self.gave_up_at is not None or t < self.params.start:
            return None
        vx, vy, wz = loop.platform.twist().tolist()
        if self.patience.update(t, math.hypot(vx, vy), wz):
            self.gave_up_at = self.patience.gave_up_at
            return None
        return super().__call__(t, loop)
