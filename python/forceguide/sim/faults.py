"""Fault injection: sensors that lie, stick or go blind, a clock that jitters, a wheel that
stalls -- applied by :class:`~forceguide.sim.SimLoop` between the simulated platform and the
controller, so the controller meets them exactly as it would on a robot.

A fault is a :class:`Fault` (kind, start [s], duration [s], wheel, value); ``parse_fault``
reads the command line's ``KIND@START[+DURATION][=VALUE][/WHEEL]`` (e.g. ``torque_bias@2=1.0/0``,
``laser_blind@3``, ``laser_dropout@3+2``). :class:`FaultInjector` applies a list of them, with
its own seeded generator.

Kinds (``value``'s meaning):
  laser_dropout       no scan reaches the controller
  laser_blind         every beam +inf (a covered laser)
  laser_inf           a fraction ``value`` of the beams +inf, drawn per scan
  torque_stuck        wheel's torque held at its value at the start
  torque_bias         wheel's torque + ``value`` [N m]
  torque_noise        every torque + N(0, ``value``) [N m]
  angle_noise         every steering angle + N(0, ``value``) [rad]
  angle_glitch        one sample of wheel's angle + ``value`` [rad]
  speed_noise         every wheel speed + N(0, ``value``) [rad/s]
  speed_glitch        one sample of wheel's speed + ``value`` [rad/s]
  dt_jitter           the controller's dt x (1 + U(-value, value)) (the physics keeps its step)
  wheel_stall         wheel's drive set point 0 (its motor stalls)
"""
from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Fault", "FaultInjector", "KINDS", "parse_fault"]

KINDS = ("laser_dropout", "laser_blind", "laser_inf", "torque_stuck", "torque_bias", "torque_noise",
         "angle_noise", "angle_glitch", "speed_noise", "speed_glitch", "dt_jitter", "wheel_stall")
_SINGLE_SAMPLE = ("angle_glitch", "speed_glitch")
_DEFAULT_VALUE = {"laser_inf": 0.5, "torque_bias": 1.0, "torque_noise": 0.2, "angle_noise": 1e-3,
                  "angle_glitch": 0.3, "speed_noise": 0.05, "speed_glitch": 100.0, "dt_jitter": 0.5}


@dataclass(frozen=True)
class Fault:
    kind: str
    start: float = 2.0           #: [s] of simulated time
    duration: float = math.inf   #: [s]; a glitch lasts one sample whatever this says
    wheel: int = 0               #: the wheel of a per-wheel kind (0 FL, 1 RL, 2 RR, 3 FR)
    value: float | None = None   #: see the module docstring (None: the kind's default)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown fault kind {self.kind!r}; valid: {', '.join(KINDS)}")
        if not (math.isfinite(self.start) and self.start >= 0.0):
            raise ValueError(f"fault {self.kind}: start must be a finite time >= 0, got {self.start!r}")
        if not self.duration > 0.0:
            raise ValueError(f"fault {self.kind}: duration must be > 0, got {self.duration!r}")
        if self.wheel not in (0, 1, 2, 3):
            raise ValueError(f"fault {self.kind}: wheel must be 0..3, got {self.wheel!r}")
        if self.value is not None and not math.isfinite(self.value):
            raise ValueError(f"fault {self.kind}: value must be finite, got {self.value!r}")
        if self.kind == "laser_inf" and not 0.0 <= self.amount <= 1.0:
            raise ValueError(f"fault laser_inf: value is a fraction in [0, 1], got {self.amount!r}")

    @property
    def amount(self) -> float:
        return _DEFAULT_VALUE.get(self.kind, 0.0) if self.value is None else float(self.value)

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration

    def to_dict(self) -> dict:
        d = asdict(self)
        d["value"] = self.amount
        d["duration"] = None if math.isinf(self.duration) else self.duration
        return d


_SPEC = re.compile(r"^(?P<kind>[a-z_]+)@(?P<start>[0-9.eE+-]+?)(\+(?P<duration>[0-9.eE]+))?"
                   r"(=(?P<value>[-0-9.eE+]+))?(/(?P<wheel>[0-3]))?$")


def parse_fault(text: str) -> Fault:
    """``KIND@START[+DURATION][=VALUE][/WHEEL]`` -> :class:`Fault` (ValueError naming the text)."""
    m = _SPEC.match(text.strip())
    if m is None:
        raise ValueError(f"fault {text!r}: expected KIND@START[+DURATION][=VALUE][/WHEEL], "
                         f"e.g. torque_bias@2=1.0/0; kinds: {', '.join(KINDS)}")
    try:
        return Fault(m["kind"], float(m["start"]),
                     float(m["duration"]) if m["duration"] else math.inf,
                     int(m["wheel"]) if m["wheel"] else 0,
                     float(m["value"]) if m["value"] else None)
    except ValueError as exc:
        raise ValueError(f"fault {text!r}: {exc}") from None


class FaultInjector:
    """Applies ``faults`` (a sequence of :class:`Fault`) to what the controller receives."""

    def __init__(self, faults, seed: int = 0):
        self.faults = tuple(faults)
        self.rng = np.random.default_rng(seed)
        self._held: dict[int, float] = {}
        self._glitched: set[int] = set()

    @property
    def onset(self) -> float:
        """The earliest start [s] (inf: no fault)."""
        return min((f.start for f in self.faults), default=math.inf)

    def frame(self, t: float, torque: list, angle: list, speed: list):
        """The sensor frame as the controller receives it (new lists when changed)."""
        for k, f in enumerate(self.faults):
            if not f.active(t):
                continue
            kind, i, v = f.kind, f.wheel, f.amount
            if kind == "torque_stuck":
                torque = list(torque)
                torque[i] = self._held.setdefault(k, torque[i])
            elif kind == "torque_bias":
                torque = list(torque)
                torque[i] += v
            elif kind == "torque_noise":
                torque = (np.asarray(torque) + self.rng.normal(0.0, v, 4)).tolist()
            elif kind == "angle_noise":
                angle = (np.asarray(angle) + self.rng.normal(0.0, v, 4)).tolist()
            elif kind == "speed_noise":
                speed = (np.asarray(speed) + self.rng.normal(0.0, v, 4)).tolist()
            elif kind in _SINGLE_SAMPLE and k not in self._glitched:
                self._glitched.add(k)
                if kind == "angle_glitch":
                    angle = list(angle)
                    angle[i] += v
                else:
                    speed = list(speed)
                    speed[i] += v
        return torque, angle, speed

    def scan(self, t: float, ranges: np.ndarray) -> np.ndarray | None:
        """The scan as the controller receives it; None: it does not arrive."""
        for f in self.faults:
            if not f.active(t):
                continue
            if f.kind == "laser_dropout":
                return None
            if f.kind == "laser_blind":
                ranges = np.full_like(ranges, np.inf)
            elif f.kind == "laser_inf":
                ranges = np.where(self.rng.random(ranges.size) < f.amount, np.inf, ranges)
        return ranges

    def dt(self, t: float, dt: float) -> float:
        """The controller's dt (the physics keeps its own)."""
        for f in self.faults:
            if f.kind == "dt_jitter" and f.active(t):
                dt *= 1.0 + self.rng.uniform(-f.amount, f.amount)
        return dt

    def command(self, t: float, speed: list) -> list:
        """The wheel-speed set points as the drives execute them."""
        for f in self.faults:
            if f.kind == "wheel_stall" and f.active(t):
                speed = list(speed)
                speed[f.wheel] = 0.0
        return speed

    def describe(self) -> list[dict]:
        return [f.to_dict() for f in self.faults]


def fault_report(injector: "FaultInjector | None", log) -> dict | None:
    """What the faults did in a run's log (a SimLog): the faults injected; the controller's
    fault flags and shared-control flags raised from the onset on (names); the time from the
    onset to the first fault flag (``fault_to_flag_s``) and to the first tick the executed twist
    was zero (``fault_to_stop_s``; it brakes at MotionControl's decel unless a safe stop zeroes
    it at once); None where it never happened; and whether the platform was moving then."""
    if injector is None or not injector.faults:
        return None
    from forceguide.flags import SHARED_NAMES, names_of

    onset = injector.onset
    after = log.t >= onset

    def union(bits):
        return int(np.bitwise_or.reduce(bits[after].astype(np.uint32))) if after.any() else 0

    def first(mask):
        mask = after & mask
        return float(log.t[np.argmax(mask)] - onset) if mask.any() else None

    shared = union(log.shared) if log.shared is not None else 0
    before = max(0, int(np.argmax(after)) - 1)  # the last tick before the onset
    moving = bool(after.any() and np.any(log.cmd_twist[before] != 0.0))
    return {"faults": injector.describe(), "onset": onset, "flags": names_of(union(log.faults)),
            "shared_flags": names_of(shared, SHARED_NAMES), "moving_at_onset": moving,
            "fault_to_flag_s": first(log.faults != 0),
            "fault_to_stop_s": first(np.all(log.cmd_twist == 0.0, axis=1))}
