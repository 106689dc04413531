// Helpers shared by the OccupancyMap, LocalPlanner and SharedControl tests, written from the
// geometry rather than taken from the core:
//   - a scene of circles and segments in the robot frame, ray-cast by hand into a laser scan;
//   - the map's blocking cells recomputed from its public state and the documented semantics
//     (occupied; unknown inside the field of view; unknown anywhere after a rejected scan);
//   - poses along a constant twist in closed form, and the exact distance between the footprint
//     rectangle at a pose and a map cell's square (separating axes, then vertex distances);
//   - the robot's real body (chassis rectangle and the discs its wheels sweep), from the platform
//     geometry, and its exact distance to map cells and to a scene's obstacles.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "forceguide/geometry.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/types.hpp"

namespace forceguide::testing {

inline constexpr double kScanPi = 3.14159265358979323846;
/// A beam that found nothing within range, as a driver reports it with a reading beyond the
/// range (+inf counts only with OccupancyMapParams::inf_is_no_return: its own tests).
inline constexpr double kNoReturn = 100.0;

struct Circle {
  Vec2 centre;
  double radius;
};

struct Segment {
  Vec2 a, b;
};

/// Obstacles in the robot frame at the time of the scan.
struct Scene {
  std::vector<Circle> circles;
  std::vector<Segment> segments;

  /// Distance from `from` along bearing `bearing` to the first obstacle (kNoReturn: none).
  double cast(Vec2 from, double bearing) const {
    const double ux = std::cos(bearing), uy = std::sin(bearing);
    double best = kNoReturn;
    for (const Circle& c : circles) {  // |from + t u - centre| = radius, nearest t > 0
      const double fx = from.x - c.centre.x, fy = from.y - c.centre.y;
      const double half_b = fx * ux + fy * uy, q = fx * fx + fy * fy - c.radius * c.radius;
      const double disc = half_b * half_b - q;
      if (disc < 0.0) continue;
      const double t = -half_b - std::sqrt(disc);
      if (t > 0.0) best = std::min(best, t);
    }
    for (const Segment& s : segments) {  // from + t u = a + w (b - a), by cross products
      const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
      const double den = ux * ey - uy * ex;
      if (std::abs(den) < 1e-15) continue;
      const double ax = s.a.x - from.x, ay = s.a.y - from.y;
      const double t = (ax * ey - ay * ex) / den, w = (ax * uy - ay * ux) / den;
      if (t > 0.0 && w >= 0.0 && w <= 1.0) best = std::min(best, t);
    }
    return best;
  }

  /// Distance from a point to the nearest obstacle outline (+inf: empty scene).
  double distance_to_outline(Vec2 p) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Circle& c : circles)
      best = std::min(best, std::abs(std::hypot(p.x - c.centre.x, p.y - c.centre.y) - c.radius));
    for (const Segment& s : segments) {
      const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
      const double w = std::clamp(((p.x - s.a.x) * ex + (p.y - s.a.y) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
      best = std::min(best, std::hypot(p.x - s.a.x - w * ex, p.y - s.a.y - w * ey));
    }
    return best;
  }
};

/// `circles` circles (radius 0.05 to 0.3 m) and `segments` segments (0.3 to 1.5 m long) at random
/// within `spread` of P on either axis, none nearer than `keep_out` to P (the robot stands clear).
inline Scene random_scene(std::mt19937& rng, int circles, int segments, double keep_out, double spread) {
  std::uniform_real_distribution<double> pos(-spread, spread), radius(0.05, 0.3), length(0.3, 1.5),
      angle(-kScanPi, kScanPi);
  Scene s;
  while (static_cast<int>(s.circles.size()) < circles) {
    const Circle c{{pos(rng), pos(rng)}, radius(rng)};
    if (std::hypot(c.centre.x, c.centre.y) - c.radius >= keep_out) s.circles.push_back(c);
  }
  while (static_cast<int>(s.segments.size()) < segments) {
    const Vec2 a{pos(rng), pos(rng)};
    const double l = length(rng), th = angle(rng);
    Scene one;
    one.segments.push_back({a, {a.x + l * std::cos(th), a.y + l * std::sin(th)}});
    if (one.distance_to_outline({0.0, 0.0}) >= keep_out) s.segments.push_back(one.segments[0]);
  }
  return s;
}

/// A laser scan's angles: 270 degrees in 1-degree steps by default (271 beams).
struct ScanGeometry {
  double angle_min = -0.75 * kScanPi;
  double increment = kScanPi / 180.0;
  std::size_t count = 271;

  double bearing(std::size_t b) const { return angle_min + static_cast<double>(b) * increment; }
  double angle_max() const { return bearing(count - 1); }
};

/// The ranges the laser mounted as `p` says measures in `scene` (kNoReturn where it sees nothing).
inline std::vector<double> ranges_of(const Scene& scene, const OccupancyMapParams& p,
                                     const ScanGeometry& g = {}) {
  std::vector<double> r(g.count);
  for (std::size_t b = 0; b < g.count; ++b) r[b] = scene.cast(p.laser_position, p.laser_yaw + g.bearing(b));
  return r;
}

inline ScanView view_of(const std::vector<double>& ranges, const ScanGeometry& g = {}) {
  ScanView v;
  v.ranges = ranges.data();
  v.count = ranges.size();
  v.angle_min = g.angle_min;
  v.angle_max = g.angle_max();
  v.angle_increment = g.increment;
  return v;
}

/// Robot-frame centre of cell (ix, iy) (any integers: cells outside the grid too).
inline Vec2 cell_centre(const OccupancyMap& map, int ix, int iy) {
  const double res = map.params().resolution, o = map.origin();
  return {o + (ix + 0.5) * res, o + (iy + 0.5) * res};
}

/// Bearing of robot-frame point q from the laser, in the laser frame, in (-pi, pi].
inline double laser_bearing(const OccupancyMapParams& p, Vec2 q) {
  const double x = q.x - p.laser_position.x, y = q.y - p.laser_position.y;
  const double c = std::cos(p.laser_yaw), s = std::sin(p.laser_yaw);
  return std::atan2(-s * x + c * y, c * x + s * y);
}

/// Angular position of q relative to the field of view: > 0 inside, < 0 outside, its magnitude
/// the angle to the nearer edge. Each beam covers half an increment on either side of its bearing.
inline double fov_depth(const OccupancyMapParams& p, const ScanGeometry& g, Vec2 q) {
  const double a = laser_bearing(p, q);
  const double lo = g.angle_min - 0.5 * g.increment, hi = g.angle_max() + 0.5 * g.increment;
  return std::min(a - lo, hi - a);
}

/// 1 for every blocking cell of the map, by the documented rule: every cell that is not free
/// (occupied or unknown, in view or not; `scan_accepted` no longer matters). `ambiguous` counts
/// cells within 1e-9 rad of the field of view's edge.
inline std::vector<std::uint8_t> blocking_cells(const OccupancyMap& map, const ScanGeometry& g,
                                                bool scan_accepted, int* ambiguous = nullptr) {
  const int n = map.cells_per_side();
  std::vector<std::uint8_t> blocking(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      const CellState s = map.cell(ix, iy);
      const double depth = fov_depth(map.params(), g, cell_centre(map, ix, iy));
      if (ambiguous && std::abs(depth) < 1e-9) ++*ambiguous;
      (void)scan_accepted;
      const bool block = s != CellState::kFree;
      blocking[static_cast<std::size_t>(iy) * static_cast<std::size_t>(n) + static_cast<std::size_t>(ix)] = block ? 1 : 0;
    }
  }
  return blocking;
}

struct Pose {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

/// Pose after time t at constant twist (vx, vy, wz) from the origin heading +x (closed form).
inline Pose twist_pose(const Twist& tw, double t) {
  const double th = tw.wz * t;
  if (std::abs(th) < 1e-12) return {tw.vx * t, tw.vy * t, th};
  const double s = std::sin(th), c1 = 1.0 - std::cos(th);
  return {(tw.vx * s - tw.vy * c1) / tw.wz, (tw.vx * c1 + tw.vy * s) / tw.wz, th};
}

/// Robot-frame point q expressed in the frame of a robot at `pose`.
inline Vec2 into_frame(const Pose& pose, Vec2 q) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw), dx = q.x - pose.x, dy = q.y - pose.y;
  return {c * dx + s * dy, -s * dx + c * dy};
}

/// Distance between the rectangle of half sides (hx, hy) centred at `pose` and the axis-aligned
/// square of half side h centred at `centre`; 0 when they overlap.
inline double rect_square_distance(const Pose& pose, double hx, double hy, Vec2 centre, double h) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  Vec2 rect[4], square[4];
  for (int k = 0; k < 4; ++k) {
    const double u = (k == 0 || k == 3) ? hx : -hx, v = k < 2 ? hy : -hy;
    rect[k] = {pose.x + c * u - s * v, pose.y + s * u + c * v};
    square[k] = {centre.x + ((k == 0 || k == 3) ? h : -h), centre.y + (k < 2 ? h : -h)};
  }
  const Vec2 axes[4] = {{1.0, 0.0}, {0.0, 1.0}, {c, s}, {-s, c}};
  bool separated = false;
  for (const Vec2& a : axes) {
    double rlo = std::numeric_limits<double>::infinity(), rhi = -rlo, slo = rlo, shi = -rlo;
    for (int k = 0; k < 4; ++k) {
      const double pr = rect[k].x * a.x + rect[k].y * a.y, ps = square[k].x * a.x + square[k].y * a.y;
      rlo = std::min(rlo, pr);
      rhi = std::max(rhi, pr);
      slo = std::min(slo, ps);
      shi = std::max(shi, ps);
    }
    if (rhi < slo || shi < rlo) separated = true;
  }
  if (!separated) return 0.0;
  // Disjoint convex polygons: the distance is attained at a vertex of one of them.
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k) {
    const Vec2 q = into_frame(pose, square[k]);
    best = std::min(best, std::hypot(std::max(std::abs(q.x) - hx, 0.0), std::max(std::abs(q.y) - hy, 0.0)));
    best = std::min(best, std::hypot(std::max(std::abs(rect[k].x - centre.x) - h, 0.0),
                                     std::max(std::abs(rect[k].y - centre.y) - h, 0.0)));
  }
  return best;
}

/// The least of `distance(cell centre)` over the blocking cells (the outside of the grid blocking
/// too) within `extent` of q, and `reach` if none is nearer.
template <typename Distance>
double least_over_blocking_cells(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, Vec2 q,
                                 double extent, double reach, Distance distance) {
  const int n = map.cells_per_side();
  const double res = map.params().resolution, o = map.origin();
  const int x0 = static_cast<int>(std::floor((q.x - extent - o) / res));
  const int x1 = static_cast<int>(std::floor((q.x + extent - o) / res));
  const int y0 = static_cast<int>(std::floor((q.y - extent - o) / res));
  const int y1 = static_cast<int>(std::floor((q.y + extent - o) / res));
  double best = reach;
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      const bool outside = ix < 0 || iy < 0 || ix >= n || iy >= n;
      if (!outside &&
          !blocking[static_cast<std::size_t>(iy) * static_cast<std::size_t>(n) + static_cast<std::size_t>(ix)])
        continue;
      best = std::min(best, distance(cell_centre(map, ix, iy)));
    }
  }
  return best;
}

/// Distance from the footprint rectangle (half sides hx, hy) at robot-frame `pose` to the
/// nearest blocking cell, the outside of the grid counting as blocking; `reach` if none is nearer.
inline double footprint_gap(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, const Pose& pose,
                            double hx, double hy, double reach) {
  const double half = 0.5 * map.params().resolution;
  return least_over_blocking_cells(map, blocking, {pose.x, pose.y}, std::hypot(hx, hy) + reach + 2.0 * half, reach,
                                   [&](Vec2 c) { return rect_square_distance(pose, hx, hy, c, half); });
}

/// The robot as the brute force sees it, from the platform geometry rather than from any
/// planner's covering circles: the chassis rectangle (half sides hx, hy about P) and, per wheel,
/// the disc its tyre sweeps as it steers. The tyre (radius r, width w) is, seen from above, a
/// rectangle centred on the contact B_i, which lies L_arm from the steering axis A_i along the
/// axle n: its corners are A_i + (L_arm +- w/2) n +- r u, so whatever the steering angle it stays
/// within hypot(L_arm + w/2, r) of A_i, a distance its outer corners reach.
struct RobotBody {
  double hx = 0.0, hy = 0.0;
  std::array<Vec2, kNumWheels> axis{};
  std::array<double, kNumWheels> reach{};
};

inline RobotBody robot_body(const Geometry& g, double hx, double hy, double wheel_width) {
  RobotBody b;
  b.hx = hx;
  b.hy = hy;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    b.axis[i] = g.wheels[i].axis;
    b.reach[i] = std::hypot(g.wheels[i].arm + 0.5 * wheel_width, g.wheel_radius);
  }
  return b;
}

/// Body-frame point p of a robot at `pose`, in the frame the pose is given in.
inline Vec2 from_frame(const Pose& pose, Vec2 p) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  return {pose.x + c * p.x - s * p.y, pose.y + s * p.x + c * p.y};
}

/// Distance from q to the axis-aligned square of half side h centred at `centre` (0 inside).
inline double point_square_distance(Vec2 q, Vec2 centre, double h) {
  return std::hypot(std::max(std::abs(q.x - centre.x) - h, 0.0), std::max(std::abs(q.y - centre.y) - h, 0.0));
}

/// Distance from the disc (centre q, radius r) to the nearest blocking cell, the outside of the
/// grid blocking too; `reach` if none is nearer.
inline double disc_gap(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, Vec2 q, double r,
                       double reach) {
  const double half = 0.5 * map.params().resolution;
  return least_over_blocking_cells(map, blocking, q, r + reach + 2.0 * half, reach, [&](Vec2 c) {
    return std::max(0.0, point_square_distance(q, c, half) - r);
  });
}

/// Distance from the real body at `pose` to the nearest blocking cell (0 when they overlap);
/// `reach` if none is nearer.
inline double body_gap(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, const RobotBody& body,
                       const Pose& pose, double reach) {
  double best = footprint_gap(map, blocking, pose, body.hx, body.hy, reach);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    best = std::min(best, disc_gap(map, blocking, from_frame(pose, body.axis[i]), body.reach[i], reach));
  return best;
}

inline double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const double ex = b.x - a.x, ey = b.y - a.y, len2 = ex * ex + ey * ey;
  const double w = len2 > 0.0 ? std::clamp(((p.x - a.x) * ex + (p.y - a.y) * ey) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(p.x - a.x - w * ex, p.y - a.y - w * ey);
}

/// Distance from body-frame point q to the rectangle |x| <= hx, |y| <= hy (0 inside).
inline double point_rect_distance(Vec2 q, double hx, double hy) {
  return std::hypot(std::max(std::abs(q.x) - hx, 0.0), std::max(std::abs(q.y) - hy, 0.0));
}

/// Distance between the segment ab (body frame) and the rectangle |x| <= hx, |y| <= hy: 0 if the
/// segment enters it (Liang-Barsky clipping), otherwise attained at a vertex of one of them.
inline double segment_rect_distance(Vec2 a, Vec2 b, double hx, double hy) {
  double t0 = 0.0, t1 = 1.0;
  const double d[2] = {b.x - a.x, b.y - a.y}, lo[2] = {-hx - a.x, -hy - a.y}, hi[2] = {hx - a.x, hy - a.y};
  bool inside = true;
  for (int k = 0; k < 2 && inside; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      inside = lo[k] <= 0.0 && 0.0 <= hi[k];
    } else {
      double u0 = lo[k] / d[k], u1 = hi[k] / d[k];
      if (u0 > u1) std::swap(u0, u1);
      t0 = std::max(t0, u0);
      t1 = std::min(t1, u1);
      inside = t0 <= t1;
    }
  }
  if (inside) return 0.0;
  double best = std::min(point_rect_distance(a, hx, hy), point_rect_distance(b, hx, hy));
  for (int k = 0; k < 4; ++k) {
    const Vec2 corner{(k == 0 || k == 3) ? hx : -hx, k < 2 ? hy : -hy};
    best = std::min(best, point_segment_distance(corner, a, b));
  }
  return best;
}

/// Exact distance from the real body at `pose` (scene frame) to the scene's obstacles (0 on
/// contact, +inf for an empty scene).
inline double body_scene_gap(const Scene& scene, const RobotBody& body, const Pose& pose) {
  double best = kNoReturn;
  for (const Circle& c : scene.circles) {
    best = std::min(best, std::max(0.0, point_rect_distance(into_frame(pose, c.centre), body.hx, body.hy) - c.radius));
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const Vec2 w = from_frame(pose, body.axis[i]);
      best = std::min(best, std::max(0.0, std::hypot(w.x - c.centre.x, w.y - c.centre.y) - c.radius - body.reach[i]));
    }
  }
  for (const Segment& s : scene.segments) {
    best = std::min(best, segment_rect_distance(into_frame(pose, s.a), into_frame(pose, s.b), body.hx, body.hy));
    for (std::size_t i = 0; i < kNumWheels; ++i)
      best = std::min(best, std::max(0.0, point_segment_distance(from_frame(pose, body.axis[i]), s.a, s.b) - body.reach[i]));
  }
  return best;
}

/// A 1081-beam scan over 270 degrees (0.25 degree steps, a UTM-30LX): the geometry the map's
/// clearance is measured against, to the beam spacing (about 1 cm at 2.5 m).
inline ScanGeometry fine_scan() { return {-0.75 * kScanPi, kScanPi / 720.0, 1081}; }

/// The unknown cells the map must block as whole cells: all but those in the shadow just behind
/// a return (within shadow_depth of it along a beam near the cell's bearing, `spread` beams
/// either side for the median filter), which the returns and the silhouettes' rays bound.
inline std::vector<std::uint8_t> deep_unknown_cells(const OccupancyMap& map, const ScanGeometry& g,
                                                    const std::vector<double>& ranges, double shadow_depth,
                                                    int spread = 2) {
  const OccupancyMapParams& p = map.params();
  const int n = map.cells_per_side();
  const double res = p.resolution;
  std::vector<std::uint8_t> deep(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      if (map.cell(ix, iy) != CellState::kUnknown) continue;
      const Vec2 c = cell_centre(map, ix, iy);
      const double rho = std::hypot(c.x - p.laser_position.x, c.y - p.laser_position.y);
      const long nearest = std::lround((laser_bearing(p, c) - g.angle_min) / g.increment);
      bool near_shadow = false;
      for (long b = nearest - spread; b <= nearest + spread && !near_shadow; ++b) {
        if (b < 0 || b >= static_cast<long>(g.count)) continue;
        const double r = ranges[static_cast<std::size_t>(b)];
        near_shadow = std::isfinite(r) && r < p.max_range && rho > r - res && rho <= r + shadow_depth + res;
      }
      deep[static_cast<std::size_t>(iy) * static_cast<std::size_t>(n) + static_cast<std::size_t>(ix)] = near_shadow ? 0 : 1;
    }
  return deep;
}

/// What the robot must not touch, as the brute force sees it: the scene's obstacles, exactly,
/// and the unknown cells the map must block whole (as squares; the outside of the grid too).
struct Truth {
  const OccupancyMap* map = nullptr;
  std::vector<std::uint8_t> deep;
  Scene scene;

  /// The real body's distance to it at `pose` (0 on contact); `reach` if nothing is nearer.
  double gap(const RobotBody& body, const Pose& pose, double reach) const {
    return std::min({body_gap(*map, deep, body, pose, reach), body_scene_gap(scene, body, pose), reach});
  }
};

/// The truth of a map built from one scan of `scene` (robot frame) with scan geometry g.
inline Truth truth_of(const OccupancyMap& map, const Scene& scene, const ScanGeometry& g,
                      const std::vector<double>& ranges, double shadow_depth = 0.3) {
  return Truth{&map, deep_unknown_cells(map, g, ranges, shadow_depth), scene};
}

/// The scene as a robot at `pose` (scene frame) sees it, in its own frame.
inline Scene scene_seen_from(const Scene& scene, const Pose& pose) {
  Scene out;
  for (const Circle& c : scene.circles) out.circles.push_back({into_frame(pose, c.centre), c.radius});
  for (const Segment& s : scene.segments) out.segments.push_back({into_frame(pose, s.a), into_frame(pose, s.b)});
  return out;
}

}  // namespace forceguide::testing
