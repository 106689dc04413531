"""The lattice search's geometry: the real footprint (chassis and wheels, their swept area), the
boxes and the exact distances to them, and Dubins paths (the shortest forward paths of bounded
curvature). The search itself is :mod:`.lattice`."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["Footprint", "boxes_of", "distance_to_boxes", "dubins_path", "dubins_sample", "TWO_PI"]

TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- footprint


@dataclass(frozen=True)
class Footprint:
    """The platform's footprint as a union of discs in the robot frame: ``discs`` (n, 3) rows
    (x, y, r) [m]. ``bulge``: how far the union reaches beyond the true shape at most [m];
    ``inscribed``: the radius of the disc about P inside the true shape [m]; ``reach``: the
    farthest point of the union from P [m]."""

    discs: tuple[tuple[float, float, float], ...]
    bulge: float
    inscribed: float
    description: str = ""

    @property
    def array(self) -> np.ndarray:
        return np.array(self.discs, dtype=float)

    @property
    def reach(self) -> float:
        return max(math.hypot(x, y) + r for x, y, r in self.discs)

    def width_y(self) -> float:
        """Width across the heading [m] (the union of discs)."""
        return 2.0 * max(abs(y) + r for _, y, r in self.discs)

    @classmethod
    def from_spec(cls, spec=None, *, margin: float = 0.0) -> "Footprint":
        """The chassis box and the wheels' swept discs of a PlatformSpec (default: the default
        configuration's), every disc grown by ``margin`` [m]."""
        if spec is None:
            from forceguide.sim.model import platform_spec

            spec = platform_spec()
        s = spec.sim
        hx, hy = float(s.chassis_half_x), float(s.chassis_half_y)
        swept = [(float(w.axis[0]), float(w.axis[1]),
                  math.hypot(float(w.arm) + s.wheel_width / 2, float(spec.wheel_radius)))
                 for w in spec.wheels]
        return cls.of_shape(hx, hy, swept, margin=margin,
                            description=f"chassis {2 * hx:.3f} x {2 * hy:.3f} m + 4 swept wheel "
                                        f"discs r = {swept[0][2]:.4f} m at the steering axes")

    @classmethod
    def of_shape(cls, hx: float, hy: float, swept: Sequence[tuple[float, float, float]], *,
                 margin: float = 0.0, description: str = "") -> "Footprint":
        """A rectangle (half sizes hx, hy about P) plus discs (x, y, r): the discs and cover
        discs for what of the rectangle they leave, on its long axis (as few as keep the bulge
        under 1 cm)."""
        swept = [tuple(map(float, d)) for d in swept]
        # the rectangle's boundary and interior, sampled every 2 mm
        n = max(50, int(2 * max(hx, hy) / 0.002))
        gx, gy = np.meshgrid(np.linspace(-hx, hx, n), np.linspace(-hy, hy, n))
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        covered = np.zeros(len(pts), dtype=bool)
        for x, y, r in swept:
            covered |= np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= r + 1e-12
        rest = pts[~covered]
        long_x = hx >= hy
        covers: list[tuple[float, float, float]] = []
        if len(rest):
            for count in range(1, 9):
                along = max(hx, hy) - min(hx, hy)
                centres = np.linspace(-along, along, count) if count > 1 else np.zeros(1)
                cxy = np.column_stack([centres, np.zeros(count)] if long_x else
                                      [np.zeros(count), centres])
                d = np.hypot(rest[:, None, 0] - cxy[None, :, 0], rest[:, None, 1] - cxy[None, :, 1])
                owner = np.argmin(d, axis=1)
                radii = np.array([d[owner == j, j].max() if np.any(owner == j) else 0.0
                                  for j in range(count)])
                covers = [(float(cxy[j, 0]), float(cxy[j, 1]), float(radii[j]))
                          for j in range(count) if radii[j] > 0.0]
                if _bulge(covers, hx, hy, swept) < 0.01:
                    break
        discs = [(x, y, r + margin) for x, y, r in covers + swept]
        bulge = _bulge(covers, hx, hy, swept) + margin
        inscribed = min(hx, hy) + margin
        return cls(tuple(discs), float(bulge), float(inscribed), description)


def _bulge(covers, hx, hy, swept) -> float:
    """How far the cover discs reach beyond the rectangle and the swept discs [m]."""
    worst = 0.0
    a = np.linspace(0.0, TWO_PI, 720, endpoint=False)
    for x, y, r in covers:
        px, py = x + r * np.cos(a), y + r * np.sin(a)
        # distance outside the rectangle
        dx = np.maximum(np.abs(px) - hx, 0.0)
        dy = np.maximum(np.abs(py) - hy, 0.0)
        out = np.hypot(dx, dy)
        for sx, sy, sr in swept:
            out = np.minimum(out, np.maximum(np.hypot(px - sx, py - sy) - sr, 0.0))
        worst = max(worst, float(out.max()))
    return worst


# ----------------------------------------------------------------------------- obstacles


def boxes_of(obstacles) -> np.ndarray:
    """(n, 5) rows (cx, cy, half_x, half_y, yaw) of BoxObstacles (walls included if given)."""
    rows = []
    for ob in obstacles:
        size = getattr(ob, "size", None)
        if size is None:
            raise ValueError(f"only box obstacles are supported, got {ob!r}")
        rows.append((float(ob.center[0]), float(ob.center[1]), float(size[0]) / 2,
                     float(size[1]) / 2, float(getattr(ob, "yaw", 0.0))))
    return np.array(rows, dtype=float).reshape(-1, 5)


def distance_to_boxes(x: np.ndarray, y: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Euclidean distance from points to the nearest box (0 inside one) [m]; +inf with none."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    out = np.full(np.broadcast(x, y).shape, np.inf)
    for cx, cy, hx, hy, yaw in boxes:
        px, py = x - cx, y - cy
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            px, py = c * px + s * py, -s * px + c * py
        d = np.hypot(np.maximum(np.abs(px) - hx, 0.0), np.maximum(np.abs(py) - hy, 0.0))
        np.minimum(out, d, out=out)
    return out


# -------------------------------------------------------------------------------- dubins


def _mod2pi(a: float) -> float:
    return a - TWO_PI * math.floor(a / TWO_PI)


def dubins_path(q0: Sequence[float], q1: Sequence[float], radius: float):
    """The shortest Dubins path (forward, curvature <= 1/radius) from pose q0 to q1:
    ``(word, (t, p, q), length)`` with word e.g. "LSR" and the three segments' lengths in
    units of ``radius`` (arcs as angles), or None if q0 == q1. (Shkel & Lumelsky 2001.)"""
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    d = math.hypot(dx, dy) / radius
    phi = math.atan2(dy, dx)
    a, b = _mod2pi(q0[2] - phi), _mod2pi(q1[2] - phi)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    best = None
    # LSL
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        t1 = math.atan2(cb - ca, d + sa - sb)
        cand = ("LSL", (_mod2pi(-a + t1), math.sqrt(p2), _mod2pi(b - t1)))
        best = _better(best, cand)
    # RSR
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        t1 = math.atan2(ca - cb, d - sa + sb)
        cand = ("RSR", (_mod2pi(a - t1), math.sqrt(p2), _mod2pi(-b + t1)))
        best = _better(best, cand)
    # LSR
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t1 = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        cand = ("LSR", (_mod2pi(-a + t1), p, _mod2pi(-b + t1)))
        best = _better(best, cand)
    # RSL
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t1 = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        cand = ("RSL", (_mod2pi(a - t1), p, _mod2pi(b - t1)))
        best = _better(best, cand)
    # RLR
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        cand = ("RLR", (t, p, _mod2pi(a - b - t + p)))
        best = _better(best, cand)
    # LRL
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        cand = ("LRL", (t, p, _mod2pi(_mod2pi(b) - a - t + p)))
        best = _better(best, cand)
    if best is None:
        return None
    word, params = best
    # check by integration (a formula slip would show here, not as a wrong path)
    end = dubins_sample(q0, word, params, radius, np.array([sum(params) * radius]))[-1]
    if math.hypot(end[0] - q1[0], end[1] - q1[1]) > 1e-6 * max(1.0, radius) or \
            abs(math.remainder(end[2] - q1[2], TWO_PI)) > 1e-6:
        raise AssertionError(f"dubins_path: {word} {params} misses {q1} (ends at {end})")
    return word, params, sum(params) * radius


def _better(best, cand):
    if best is None or sum(cand[1]) < sum(best[1]) - 1e-12:
        return cand
    return best


def dubins_sample(q0, word, params, radius, s: np.ndarray) -> np.ndarray:
    """Poses (n, 3) at arc lengths s along a Dubins path."""
    x, y, th = float(q0[0]), float(q0[1]), float(q0[2])
    out = np.empty((len(s), 3))
    seg_len = [p * radius for p in params]
    # pose at each segment start
    poses = [(x, y, th)]
    for kind, L in zip(word, seg_len):
        poses.append(_advance(poses[-1], kind, L, radius))
    bounds = np.cumsum([0.0] + seg_len)
    for i, si in enumerate(s):
        k = min(int(np.searchsorted(bounds, si, side="right")) - 1, 2)
        k = max(k, 0)
        out[i] = _advance(poses[k], word[k], si - bounds[k], radius)
    return out


def _advance(q, kind: str, length: float, radius: float):
    x, y, th = q
    if kind == "S":
        return (x + length * math.cos(th), y + length * math.sin(th), th)
    sign = 1.0 if kind == "L" else -1.0
    dth = sign * length / radius
    # exact arc
    return (x + sign * radius * (math.sin(th + dth) - math.sin(th)),
            y - sign * radius * (math.cos(th + dth) - math.cos(th)), th + dth)
