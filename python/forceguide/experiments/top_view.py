"""The top view of the platform that the videos and the corridor figures draw: the robot's
footprint (RobotShape: the chassis box and each wheel as a 2R x width rectangle at its contact,
turned to its steering angle), the walls and obstacles, the extent of a picture, a log's fields."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["RobotShape", "draw_obstacles", "log_field", "MODE_NAMES", "ROBOT_COLOR", "OBSTACLE_COLOR",
           "WALL_COLOR"]

MODE_NAMES = {1: "Mode 1 (forward)", 2: "Mode 2 (lateral)", 3: "Mode 3 (rotation)"}
OBSTACLE_COLOR = "tab:red"
WALL_COLOR = "0.45"
ROBOT_COLOR = "tab:blue"


# ------------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class RobotShape:
    """The platform's outline in its own frame: chassis half sizes, steering axes A_i, signed
    contact offsets arm_side*L_arm, wheel radius and width [m]."""

    half_x: float
    half_y: float
    axes: np.ndarray        #: (4, 2) A_i, robot frame
    arm_signed: np.ndarray  #: (4,)
    wheel_radius: float
    wheel_width: float

    @classmethod
    def from_spec(cls, spec) -> "RobotShape":
        s = spec.sim
        return cls(s.chassis_half_x, s.chassis_half_y,
                   np.array([w.axis for w in spec.wheels], dtype=float),
                   np.array([w.arm_side * w.arm for w in spec.wheels], dtype=float),
                   float(spec.wheel_radius), float(s.wheel_width))

    @classmethod
    def default(cls, config: Any = None) -> "RobotShape":
        from forceguide.sim.model import platform_spec

        return cls.from_spec(platform_spec(config))

    @staticmethod
    def _to_world(points: np.ndarray, pose: Sequence[float]) -> np.ndarray:
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        out = np.empty_like(points)
        out[..., 0] = x + c * points[..., 0] - s * points[..., 1]
        out[..., 1] = y + s * points[..., 0] + c * points[..., 1]
        return out

    def chassis(self, pose: Sequence[float]) -> np.ndarray:
        """The chassis box's corners in the world (4, 2)."""
        hx, hy = self.half_x, self.half_y
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return self._to_world(local, pose)

    def contacts(self, steer: Sequence[float]) -> np.ndarray:
        """B_i in the robot frame (4, 2)."""
        b = np.asarray(steer, dtype=float)
        return self.axes + self.arm_signed[:, None] * np.stack([-np.sin(b), np.cos(b)], axis=1)

    def wheels(self, pose: Sequence[float], steer: Sequence[float]) -> np.ndarray:
        """Each wheel's rectangle (2R along its rolling direction, its width across) in the
        world (4, 4, 2)."""
        b = np.asarray(steer, dtype=float)
        u = np.stack([np.cos(b), np.sin(b)], axis=1)
        n = np.stack([-np.sin(b), np.cos(b)], axis=1)
        c = self.contacts(b)
        r, w = self.wheel_radius, self.wheel_width / 2
        local = np.stack([c + r * u + w * n, c - r * u + w * n, c - r * u - w * n, c + r * u - w * n],
                         axis=1)
        return self._to_world(local, pose)

    def heading(self, pose: Sequence[float]) -> np.ndarray:
        """A small triangle at the chassis's front showing +x (3, 2)."""
        hx, hy = self.half_x, self.half_y
        local = np.array([[hx * 0.95, 0.0], [hx * 0.55, 0.25 * hy], [hx * 0.55, -0.25 * hy]])
        return self._to_world(local, pose)


def draw_obstacles(ax, obstacles: Iterable[Any], *, obstacle_color: str = OBSTACLE_COLOR,
                   wall_color: str = WALL_COLOR, zorder: float = 1.0) -> None:
    """Boxes (turned by their yaw) and cylinders, seen from above; geoms named ``wall*`` grey."""
    from matplotlib.patches import Circle, Polygon

    from forceguide.sim import BoxObstacle, CylinderObstacle

    for ob in obstacles:
        color = wall_color if (ob.name or "").startswith("wall") else obstacle_color
        if isinstance(ob, BoxObstacle):
            lx, ly = ob.size[0] / 2, ob.size[1] / 2
            corners = np.array([[lx, ly], [-lx, ly], [-lx, -ly], [lx, -ly]])
            pts = RobotShape._to_world(corners, (ob.center[0], ob.center[1], ob.yaw))
            ax.add_patch(Polygon(pts, closed=True, facecolor=color, edgecolor="none", zorder=zorder))
        elif isinstance(ob, CylinderObstacle):
            ax.add_patch(Circle(ob.center, ob.radius, facecolor=color, edgecolor="none", zorder=zorder))


def _obstacle_extent(obstacles: Sequence[Any]) -> np.ndarray | None:
    """Corners of the obstacles' bounding boxes (2k, 2) or None."""
    from forceguide.sim import BoxObstacle

    pts = []
    for ob in obstacles:
        if isinstance(ob, BoxObstacle):
            lx, ly = ob.size[0] / 2, ob.size[1] / 2
            c = RobotShape._to_world(np.array([[lx, ly], [-lx, ly], [-lx, -ly], [lx, -ly]]),
                                     (ob.center[0], ob.center[1], ob.yaw))
            pts += [c.min(axis=0), c.max(axis=0)]
        else:
            pts += [np.subtract(ob.center, ob.radius), np.add(ob.center, ob.radius)]
    return np.array(pts) if pts else None


def _auto_extent(shape: RobotShape, pose: np.ndarray, obstacles: Sequence[Any],
                 reference_path: Any) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax): everything drawn, plus the robot's reach, plus 0.1 m."""
    reach = math.hypot(shape.half_x, shape.half_y) + shape.wheel_radius
    pts = [pose[:, :2].min(axis=0) - reach, pose[:, :2].max(axis=0) + reach]
    ob = _obstacle_extent(list(obstacles))
    if ob is not None:
        pts += [ob.min(axis=0), ob.max(axis=0)]
    ref = _path_points(reference_path)
    if ref is not None:
        pts += [ref.min(axis=0), ref.max(axis=0)]
    pts = np.array(pts)
    lo, hi = pts.min(axis=0) - 0.1, pts.max(axis=0) + 0.1
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))


def _path_points(reference_path) -> np.ndarray | None:
    if reference_path is None:
        return None
    pts = getattr(reference_path, "points", reference_path)
    pts = np.asarray(pts, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError(f"reference_path must be a ReferencePath or an (N, 2) array, got shape {pts.shape}")
    return pts[:, :2]


def log_field(log: Any, name: str, default: Any = None):
    """A field of a SimLog, of a mapping (e.g. ``numpy.load`` of timeseries.npz) or default."""
    if isinstance(log, Mapping) or hasattr(log, "files"):
        try:
            return np.asarray(log[name])
        except KeyError:
            return default
    value = getattr(log, name, default)
    return default if value is None else np.asarray(value)
