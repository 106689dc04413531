"""A person who walks behind the handle along a path: :class:`PathFollower` (thesis section
4.6.1: limited force and torque, a reaction delay, a tremor) and :class:`SightedWalker`, a
sighted participant who walks a path they see, with patience."""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .patience import Patience, check_fields as _check_fields
from .platform import Push

__all__ = ["ReferencePath", "s_path", "PathFollowerParams", "PathFollower", "SightedParams",
           "SightedWalker"]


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
