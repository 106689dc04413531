"""The walking pusher (issue 12): a blindfolded participant whose hands hold the handle through a
spring-damper arm, who walks behind the platform, pushes toward where they mean to go in the
world, turns with the platform and gives up only after a documented patience. The corridor's
default person."""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .patience import Patience, check_fields as _check_fields
from .platform import Push

__all__ = ["WalkingPusherParams", "WalkingPusher"]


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
