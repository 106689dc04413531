"""The forward-facing planar laser, cast with MuJoCo's batched ray function ``mj_multiRay``.

Beams are spread evenly over the field of view, from -fov/2 (right) to +fov/2 (left), in the
plane of the ``laser`` site (the chassis's x-y plane at the mounting height), counter-clockwise
like a ROS ``LaserScan`` (angle_min = -fov/2, angle_increment = fov/(beams-1)).

Only geoms of the obstacle group (0) are seen -- walls and obstacles added at generation time --
so the robot's own chassis, pole and wheels (group 1) never shadow the scan, whatever the
mounting; the floor (group 2) is seen only with ``LaserParams.see_floor``.

A ray that hits nothing within ``range_max`` returns a reading just beyond it (the next float32
above range_max), as drivers that report "no return" as an out-of-range value do: the
controller's map takes it as no obstacle within range. With ``LaserParams.no_return_inf`` it
returns +inf instead (REP-117), which the controller trusts only with
``occupancy_map.inf_is_no_return`` (a blinded laser reports +inf too). A hit nearer than
``range_min`` returns ``range_min``. Gaussian noise (``noise_std`` +
``noise_rel`` x range) from the laser's own seeded ``numpy.random.Generator`` is added to hits
only, then clipped to [range_min, range_max].

Ranges and the angle fields are float32 values (held in float64), as a ROS ``LaserScan``
carries them: the controller in the simulation sees exactly what it sees when a rosbag2 log of
the run is replayed (``forceguide.bag``). ``angle_max`` is angle_min + (beams - 1) x
angle_increment, rounded to float32 (2e-7 rad short of +fov/2 for the default 683 beams).

MuJoCo 4's signature (note ``normal`` before ``nray``)::

    mj_multiRay(m, d, pnt, vec, geomgroup, flg_static, bodyexclude, geomid, dist, normal, nray, cutoff)
"""
from __future__ import annotations

import math

import numpy as np

from .model import GROUP_FLOOR, GROUP_OBSTACLE, LaserParams

__all__ = ["Laser"]


def _f32(x: float) -> float:
    """The float32 nearest to x, as a Python float."""
    return float(np.float32(x))


class Laser:
    """A laser scanner on a :class:`~forceguide.sim.platform.Platform` (or any model with a
    ``laser`` site and ``chassis`` body). ``seed`` seeds the range noise."""

    def __init__(self, platform, params: LaserParams | None = None, *, seed: int = 0,
                 site: str = "laser"):
        import mujoco

        self._mj = mujoco
        self.platform = platform
        self.model, self.data = platform.model, platform.data
        self.params = params or platform.sim.laser
        self.params.validate()
        p = self.params
        self.site_id = self.model.site(site).id
        n = p.beams
        fov = math.radians(p.fov_deg)
        # float32 like a real ROS laser's LaserScan, so that a bag replays bit-identically
        self.angle_min = _f32(-fov / 2)
        self.angle_increment = _f32(fov / (n - 1)) if n > 1 else 0.0
        self.angle_max = _f32(self.angle_min + (n - 1) * self.angle_increment)
        self.angles = self.angle_min + self.angle_increment * np.arange(n)  # as a ROS user computes them
        # Directions in the site's frame (x forward, y left).
        self._local = np.stack([np.cos(self.angles), np.sin(self.angles), np.zeros(n)], axis=1)
        self._vec = np.empty(3 * n)
        self._dist = np.empty(n)
        self._geomid = np.empty(n, dtype=np.int32)
        groups = np.zeros(6, dtype=np.uint8)
        groups[GROUP_OBSTACLE] = 1
        if p.see_floor:
            groups[GROUP_FLOOR] = 1
        self._groups = groups
        self.period = 1.0 / p.rate_hz
        self.rng = np.random.default_rng(seed)

    def cast(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact distances along every beam (-1: no hit within range_max) and the geom hit."""
        d = self.data
        rot = d.site_xmat[self.site_id].reshape(3, 3)
        self._vec[:] = (self._local @ rot.T).ravel()
        self._mj.mj_multiRay(self.model, d, d.site_xpos[self.site_id], self._vec, self._groups, 1,
                             -1, self._geomid, self._dist, None, self.params.beams,
                             self.params.range_max)
        return self._dist, self._geomid

    def scan(self, noise: bool = True) -> np.ndarray:
        """One scan: ranges [m], :meth:`no_return` where nothing is within range_max (a new
        array)."""
        p = self.params
        dist, _ = self.cast()
        hit = (dist >= 0.0) & (dist <= p.range_max)
        out = np.full(p.beams, self.no_return())
        r = dist[hit]
        if noise and (p.noise_std > 0.0 or p.noise_rel > 0.0):
            sigma = p.noise_std + p.noise_rel * r
            r = r + sigma * self.rng.standard_normal(r.size)
        out[hit] = np.clip(r, p.range_min, p.range_max)
        # float32 like a real ROS laser's LaserScan.ranges, so that a bag replays bit-identically
        return out.astype(np.float32).astype(np.float64)

    def no_return(self) -> float:
        """The reading of a beam that found nothing within range_max: +inf (REP-117) with
        ``no_return_inf``, else the float32 just above range_max."""
        if self.params.no_return_inf:
            return math.inf
        return float(np.nextafter(np.float32(self.params.range_max), np.float32(np.inf)))

    def points(self, ranges: np.ndarray) -> np.ndarray:
        """(x, y) of the returns in the laser's frame [m] (N, 2)."""
        ok = np.isfinite(ranges) & (ranges <= _f32(self.params.range_max))
        return np.stack([ranges[ok] * np.cos(self.angles[ok]), ranges[ok] * np.sin(self.angles[ok])],
                        axis=1)

    def describe(self) -> dict:
        """The scan geometry as a ``sensor_msgs/LaserScan`` states it (float32 values), the rate
        and the mounting (x, y, z in the robot frame [m]; the laser's axes are the robot's)."""
        p = self.params
        return {"angle_min": self.angle_min, "angle_max": self.angle_max,
                "angle_increment": self.angle_increment, "range_min": _f32(p.range_min),
                "range_max": _f32(p.range_max), "scan_time": self.period, "rate_hz": p.rate_hz,
                "beams": p.beams, "position": self.pose_in_robot().tolist()}

    def pose_in_robot(self) -> np.ndarray:
        """The laser's (x, y, z) in the robot frame [m] (its axes are the robot's)."""
        return self.model.site_pos[self.site_id].copy()
