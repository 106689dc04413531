// The LocalPlanner as it was before its speed-up (issue 14, item 4), kept verbatim -- only renamed
// -- as the reference that test_local_planner_equivalence.cpp compares the planner with: the
// speed-up must not change a single plan (a simulation campaign runs on these plans).
// Not part of the library; do not change it to follow the planner.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "forceguide/geometry.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/types.hpp"

namespace forceguide::reference {

namespace detail_ref {
constexpr float kUnreached = 1e3f;  // [m] a wavefront value where no free way leads
constexpr double kSeedRadius = 0.5;  // [m] cells this close to the goal seed its wavefront (by distance)
constexpr std::int32_t kNoCost = std::numeric_limits<std::int32_t>::max();
// [m] inside the margin, what a motion "along" an obstacle may lose of its clearance (the
// shapes' poses are 0.1 m apart, a wall beside them is not exactly parallel)
constexpr double kAlongTolerance = 1e-3;

// Pose advanced by ds along a path of curvature k: the exact arc, by its series (|k ds| <= 0.25
// here, so the terms kept are exact to ~1e-7), rotating (c, s) without a sine or cosine.
struct PathWalker {
  double x = 0.0, y = 0.0, c = 1.0, s = 0.0, travelled = 0.0;
  void advance(double k, double ds) {
    const double d = k * ds, d2 = d * d;
    const double along = ds * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);   // sin(d) / k
    const double across = ds * d * (0.5 - d2 / 24.0 + d2 * d2 / 720.0);  // (1 - cos d) / k
    x += c * along - s * across;
    y += s * along + c * across;
    const double cd = 1.0 - d2 / 2.0 + d2 * d2 / 24.0, sd = d * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);
    const double nc = c * cd - s * sd;
    s = s * cd + c * sd;
    c = nc;
    const double norm = 1.5 - 0.5 * (c * c + s * s);  // keeps (c, s) on the unit circle
    c *= norm;
    s *= norm;
    travelled += ds;
  }
};

inline double clamp_curvature(double k, double limit) { return std::clamp(k, -limit, limit); }
}  // namespace detail_ref
using detail_ref::PathWalker;
using detail_ref::clamp_curvature;
using detail_ref::kUnreached;
using detail_ref::kSeedRadius;
using detail_ref::kNoCost;
using detail_ref::kAlongTolerance;

inline Footprint reference_footprint(const Geometry& geometry, const LocalPlannerParams& p) {
  // The chassis rectangle as nine covering circles (a 3 x 3 division, each circle through its
  // cell's corners: the union bulges out by at most 0.03 m), and each wheel's swept disc: the
  // tyre (radius r, width w) turns about the steering axis A_i with its centre at L_arm, so it
  // stays within sqrt((L_arm + w/2)^2 + r^2) of A_i at every steering angle.
  Footprint f;
  const double hx = p.chassis_half_x, hy = p.chassis_half_y;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) {
      f.centre[f.count] = {i * 2.0 * hx / 3.0, j * 2.0 * hy / 3.0};
      f.radius[f.count] = std::hypot(hx / 3.0, hy / 3.0);
      ++f.count;
    }
  for (const WheelGeometry& w : geometry.wheels) {
    f.centre[f.count] = w.axis;
    f.radius[f.count] = std::hypot(w.arm + 0.5 * p.wheel_width, geometry.wheel_radius);
    ++f.count;
  }
  for (std::size_t k = 0; k < f.count; ++k)
    f.outer = std::max(f.outer, std::hypot(f.centre[k].x, f.centre[k].y) + f.radius[k]);
  f.inner = std::min(hx, hy);
  return f;
}

class ReferencePlanner {
 public:
  ReferencePlanner(const Geometry& geometry, const OccupancyMapParams& map, const LocalPlannerParams& params);

  /// `current`: the twist being executed; `user`: MotionAssistance's (after the Supervisor),
  /// whose vx > 0 caps the speed; `goal`: PushIntent's goal and path (robot frame, now).
  Plan plan(const OccupancyMap& map, const Twist& current, const Twist& user, const PushGoal& goal);

  /// True if the footprint at robot-frame pose (x, y, yaw) is closer than the margin to an
  /// occupied or unknown cell.
  bool collides(const OccupancyMap& map, double x, double y, double yaw) const;
  /// Distance along the constant-curvature path from P until the footprint first collides, up
  /// to `reach` [m] (reach is clamped to what the map can hold).
  double free_distance(const OccupancyMap& map, double curvature, double reach) const;
  /// Time along the arc (v, w) until the footprint first collides, up to the horizon [s] (with
  /// the margin that is left where the robot stands, as plan(): see update_margin).
  double time_free(const OccupancyMap& map, const Twist& twist);
  /// Forgets the margin left from a pose inside the margin (and the cached fields).
  void reset();

  /// The wavefront distances [m] through free cells to the goal and to the path, sampled at a
  /// robot-frame point (as of the last plan); large where no free way leads there.
  double goal_distance(const OccupancyMap& map, double x, double y) const;
  double path_distance(const OccupancyMap& map, double x, double y) const;

  const LocalPlannerParams& params() const { return params_; }
  const Footprint& footprint() const { return footprint_; }

 private:
  bool collides_at(const OccupancyMap& map, double x, double y, double cos_yaw, double sin_yaw) const;
  bool clear_with_margin(const OccupancyMap& map, double x, double y, double cos_yaw, double sin_yaw,
                         double look, double margin, double& slack) const;
  /// The margin for the motions planned now: safety_margin, or, closer than that to something,
  /// the least clearance read since (the platform moves along or away, never closer).
  double update_margin(const OccupancyMap& map);
  void update_fields(const OccupancyMap& map, const PushGoal& goal);
  void wavefront(const OccupancyMap& map, std::vector<float>& field, bool from_path, const PushGoal& goal);
  double sample(const OccupancyMap& map, const std::vector<float>& field, double x, double y) const;
  /// The goal wavefront's way from padded cell k back to its seeds, each step into a cell
  /// lighter than blocked_cost counted at weight 1 [m] (issue 12, session 7).
  double way_cost(std::size_t k, std::size_t side, float per_unit) const;

  LocalPlannerParams params_;
  Footprint footprint_{};
  double margin_floor_ = 0.0;  ///< the margin inside the margin (safety_margin: not inside) [m]
  // Wavefront fields over the map's grid (the frame of its last scan), buffers allocated once.
  std::vector<float> goal_field_, path_field_;
  // The wavefronts' work buffers are on the grid padded by one cell each side (see wavefront).
  std::vector<std::int32_t> cost_;         ///< wavefront costs, 10 per cell step
  std::vector<std::int32_t> goal_cost_;    ///< the goal wavefront's (cost_ is reused for the path's)
  std::vector<std::uint8_t> settled_;
  std::vector<std::uint8_t> traversable_;  ///< wavefront step weight of each cell (0: the border)
  std::vector<std::int32_t> entry_cell_, entry_next_;  ///< the queue's entries: a cell, the next in its bucket
  std::vector<std::int32_t> bucket_head_;  ///< the first entry of each circular bucket of cost
  std::uint64_t fields_scan_ = ~std::uint64_t{0};  ///< the scan the fields were computed for
  Vec2 fields_goal_{};                             ///< and the goal (scan frame)
  bool fields_valid_ = false;
  bool goal_reached_ = false, path_reached_ = false;  ///< a free way leads from P to them
  Vec2 goal_point_{};                                 ///< the plan's goal and path (robot frame)
  std::array<Vec2, kMaxPathPoints> path_{};
  std::size_t path_size_ = 0;
};

inline ReferencePlanner::ReferencePlanner(const Geometry& geometry, const OccupancyMapParams& map,
                           const LocalPlannerParams& params)
    : params_(params) {
  geometry.validate();
  map.validate();
  footprint_ = reference_footprint(geometry, params_);
  margin_floor_ = params_.safety_margin;
  const auto n = static_cast<std::size_t>(std::ceil(map.size / map.resolution - 1e-9));
  goal_field_.assign(n * n, kUnreached);
  path_field_.assign(n * n, kUnreached);
  // The wavefronts run on the grid with a border of cells that no step enters (weight 0), so
  // that a cell's eight neighbours are fixed offsets, never checked against the edges.
  const std::size_t padded = (n + 2) * (n + 2);
  cost_.assign(padded, kNoCost);
  goal_cost_.assign(padded, kNoCost);
  settled_.assign(padded, 0);
  traversable_.assign(padded, 0);
  // Each queued cell is an entry; a cell is queued at most once per neighbour that lowers its
  // cost, plus once as a seed.
  entry_cell_.assign(9 * padded, 0);
  entry_next_.assign(9 * padded, -1);
  // Dial's circular buckets: every queued cost lies within the largest step (or the seeds'
  // spread, at the start) of the cost being settled.
  const auto heaviest =
      static_cast<std::size_t>(std::max({1, params_.unknown_cost, params_.squeeze_cost, params_.blocked_cost}));
  const auto seeds = static_cast<std::size_t>(std::ceil(10.0 * kSeedRadius / map.resolution)) + 1;
  bucket_head_.assign(std::max<std::size_t>(14 * heaviest, seeds) + 1, -1);
}

inline bool ReferencePlanner::collides(const OccupancyMap& map, double x, double y, double yaw) const {
  return collides_at(map, x, y, std::cos(yaw), std::sin(yaw));
}

inline bool ReferencePlanner::collides_at(const OccupancyMap& map, double x, double y, double c, double s) const {
  double ignored = 0.0;
  return !clear_with_margin(map, x, y, c, s, 0.0, params_.safety_margin, ignored);
}

inline bool ReferencePlanner::clear_with_margin(const OccupancyMap& map, double x, double y, double c, double s,
                                     double look, double margin, double& slack) const {
  // slack: the footprint's least clearance beyond its circles and the margin, up to `look`.
  // Far from everything the clearance at P bounds it from below (every circle lies within
  // `outer` of P and clearances are 1-Lipschitz): one look-up decides most poses.
  const double around = map.clearance(x, y);
  if (around >= footprint_.outer + margin) {
    slack = std::min(look, around - footprint_.outer - margin);
    return true;
  }
  if (around < footprint_.inner + margin) return false;
  slack = look;
  for (std::size_t k = 0; k < footprint_.count; ++k) {
    const Vec2& p = footprint_.centre[k];
    const double spare = map.clearance(x + c * p.x - s * p.y, y + s * p.x + c * p.y) - footprint_.radius[k] - margin;
    if (spare < 0.0) return false;
    slack = std::min(slack, spare);
  }
  return true;
}

inline double ReferencePlanner::free_distance(const OccupancyMap& map, double curvature, double reach) const {
  // Nothing beyond the grid is free: the walk is bounded by the map, whatever reach asks.
  const double limit = std::min(std::isfinite(reach) ? std::max(reach, 0.0) : 0.0, 0.5 * map.params().size);
  const double k = std::isfinite(curvature) ? clamp_curvature(curvature, 1.0 / params_.min_turn_radius) : 0.0;
  PathWalker walk;
  const double ds = 0.5 * params_.step;
  while (walk.travelled < limit) {
    walk.advance(k, ds);
    if (collides_at(map, walk.x, walk.y, walk.c, walk.s)) return walk.travelled - ds;
  }
  return limit;
}

inline double ReferencePlanner::update_margin(const OccupancyMap& map) {
  // Already closer than the margin to something (it appeared, or a new scan's cells read the
  // obstacle nearer): the margin is the least clearance the map has read since, so that the
  // platform may move along or away, not stop beside a free way -- but never closer by its own
  // motion. (It was what is left now less 2 cm, re-read at every plan: in stop-and-go pushes
  // toward a box the platform crept 4 cm into its margin, 2 mm a plan.) The floor follows the
  // map down, never the motion; it is the full margin again once that is clear. Never below 0:
  // the map's clearance is a lower bound, so the real body still touches nothing.
  double spare = std::numeric_limits<double>::infinity();  // exact, circle by circle
  for (std::size_t k = 0; k < footprint_.count; ++k)
    spare = std::min(spare, map.clearance(footprint_.centre[k].x, footprint_.centre[k].y) - footprint_.radius[k]);
  if (!(spare >= 0.0)) return params_.safety_margin;  // touching already, by the map: nothing moves
  margin_floor_ = spare >= params_.safety_margin ? params_.safety_margin
                                                  : std::min(margin_floor_, std::max(0.0, spare - kAlongTolerance));
  return margin_floor_;
}

inline void ReferencePlanner::reset() {
  margin_floor_ = params_.safety_margin;
  fields_valid_ = false;
}

inline double ReferencePlanner::time_free(const OccupancyMap& map, const Twist& twist) {
  // Exact poses of a constant twist every sim_dt (any twist, also sideways or in place).
  const LocalPlannerParams& p = params_;
  if (!(std::isfinite(twist.vx) && std::isfinite(twist.vy) && std::isfinite(twist.wz))) return 0.0;
  const double margin = update_margin(map);
  const int steps = static_cast<int>(std::ceil(p.horizon / p.sim_dt - 1e-9));
  for (int k = 1; k <= steps; ++k) {
    const Pose at = twist_motion(twist, std::min(k * p.sim_dt, p.horizon));
    double slack = 0.0;
    if (!clear_with_margin(map, at.x, at.y, std::cos(at.yaw), std::sin(at.yaw), 0.0, margin, slack))
      return (k - 1) * p.sim_dt;
  }
  return p.horizon;
}

// ------------------------------------------------------------------------------ wavefronts

inline void ReferencePlanner::wavefront(const OccupancyMap& map, std::vector<float>& field, bool from_path,
                             const PushGoal& goal) {
  // Dijkstra over the grid, 8-connected, from the goal's neighbourhood (or from the path's free
  // cells), each step weighted by the cell it enters (free 1, unknown unknown_cost, within
  // `traversable` of an obstacle blocked_cost). Steps cost 10 and 14 (sqrt 2, to 1 %): integer
  // costs let a bucket queue (Dial's algorithm) replace the heap. Its buckets are circular, as
  // wide as the largest step, so every cost is exact however large; a cell queued again at a
  // lower cost leaves its old entry behind, skipped once the cell is settled. Buffers are
  // allocated in the constructor.
  const int n = map.cells_per_side(), m = n + 2;  // m: the padded grid's side
  const double res = map.params().resolution, o = map.origin();
  const auto to_scan = map.to_scan();  // cos, sin, x, y: robot frame now -> frame of the scan
  auto scan_point = [&](const Vec2& v) {
    return Vec2{to_scan[0] * v.x - to_scan[1] * v.y + to_scan[2], to_scan[1] * v.x + to_scan[0] * v.y + to_scan[3]};
  };
  std::fill(cost_.begin(), cost_.end(), kNoCost);
  std::fill(settled_.begin(), settled_.end(), std::uint8_t{0});
  std::fill(bucket_head_.begin(), bucket_head_.end(), -1);
  const auto buckets = static_cast<std::int32_t>(bucket_head_.size());
  std::int32_t entries = 0, queued = 0, lowest = std::numeric_limits<std::int32_t>::max();
  auto push_to = [&](int k, std::int32_t value, std::int32_t bucket_of_value) {
    const auto kk = static_cast<std::size_t>(k);
    if (value >= cost_[kk] || settled_[kk]) return;
    cost_[kk] = value;
    const auto e = static_cast<std::size_t>(entries++);
    const auto bucket = static_cast<std::size_t>(bucket_of_value);
    entry_cell_[e] = k;
    entry_next_[e] = bucket_head_[bucket];
    bucket_head_[bucket] = static_cast<std::int32_t>(e);
    ++queued;
  };
  auto push = [&](int k, std::int32_t value) {  // a seed: the settling starts at the lowest
    lowest = std::min(lowest, value);
    push_to(k, value, value % buckets);
  };
  auto seed_near = [&](const Vec2& p, double radius, bool by_distance, bool free_only = false) {
    const int r = static_cast<int>(std::ceil(radius / res));
    const double fx = std::floor((p.x - o) / res), fy = std::floor((p.y - o) / res);
    if (!(std::abs(fx) < 1e6 && std::abs(fy) < 1e6)) return;  // far outside the grid (or NaN)
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    for (int iy = std::max(0, cy - r); iy <= std::min(n - 1, cy + r); ++iy)
      for (int ix = std::max(0, cx - r); ix <= std::min(n - 1, cx + r); ++ix) {
        const double d = std::hypot(o + (ix + 0.5) * res - p.x, o + (iy + 0.5) * res - p.y);
        const int k = (iy + 1) * m + ix + 1;
        if (d > radius || (free_only && traversable_[static_cast<std::size_t>(k)] != 1)) continue;
        push(k, by_distance ? static_cast<std::int32_t>(std::lround(10.0 * d / res)) : 0);
      }
  };
  if (from_path) {  // the path's free cells (all of them where it lies wholly in obstacles)
    const std::size_t points = std::min<std::size_t>(goal.path_size, kMaxPathPoints);  // a caller's goal may lie
    for (std::size_t j = 0; j < points; ++j) seed_near(scan_point(goal.path[j]), 0.75 * res, false, true);
    if (queued == 0)
      for (std::size_t j = 0; j < points; ++j) seed_near(scan_point(goal.path[j]), 0.75 * res, false, false);
  } else {
    seed_near(scan_point(goal.point), kSeedRadius, true);
  }
  // Settle the cells bucket by bucket, in order of cost.
  const int offset[8] = {-m - 1, -m, -m + 1, -1, 1, m - 1, m, m + 1};
  const std::int32_t step[8] = {14, 10, 14, 10, 10, 14, 10, 14};
  std::int32_t bucket = queued > 0 ? lowest % buckets : 0;  // cost % buckets, without a division a cost
  for (std::int32_t cost = lowest; queued > 0; ++cost, bucket = bucket + 1 == buckets ? 0 : bucket + 1) {
    std::int32_t& head = bucket_head_[static_cast<std::size_t>(bucket)];
    while (head >= 0) {
      const auto e = static_cast<std::size_t>(head);
      head = entry_next_[e];
      --queued;
      const int k = entry_cell_[e];
      const auto kk = static_cast<std::size_t>(k);
      if (settled_[kk]) continue;  // queued again at a lower cost, and settled then
      settled_[kk] = 1;
      for (int d = 0; d < 8; ++d) {
        const int to = k + offset[d];
        const std::uint8_t weight = traversable_[static_cast<std::size_t>(to)];
        if (weight == 0) continue;  // the border, off the grid
        const std::int32_t delta = step[d] * weight;  // < buckets: lands ahead, never wraps twice
        const std::int32_t to_bucket = bucket + delta;
        push_to(to, cost + delta, to_bucket >= buckets ? to_bucket - buckets : to_bucket);
      }
    }
  }
  const float per_unit = static_cast<float>(res / 10.0);
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const std::int32_t c = cost_[static_cast<std::size_t>((iy + 1) * m + ix + 1)];
      field[static_cast<std::size_t>(iy * n + ix)] = c == kNoCost ? kUnreached : static_cast<float>(c) * per_unit;
    }
}

inline void ReferencePlanner::update_fields(const OccupancyMap& map, const PushGoal& goal) {
  // Once per scan (and again if the goal moves by more than a cell in the scan's frame).
  const double res = map.params().resolution;
  const auto t = map.to_scan();
  const Vec2 g{t[0] * goal.point.x - t[1] * goal.point.y + t[2], t[1] * goal.point.x + t[0] * goal.point.y + t[3]};
  if (fields_valid_ && fields_scan_ == map.scan_count() &&
      std::hypot(g.x - fields_goal_.x, g.y - fields_goal_.y) < res)
    return;
  fields_scan_ = map.scan_count();
  fields_goal_ = g;
  // Where P can be: not within `traversable` of an occupied (seen or remembered) cell; such
  // cells are crossed only at blocked_cost a step, the last resort of a goal behind obstacles.
  // Unknown cells cost unknown_cost a step: a way through what has been seen is preferred to
  // one through a shadow, where something may hide (the footprint check, which treats unknown
  // as blocking, stays the safety).
  // The distance is the map's, from each cell centre to the nearest obstacle box.
  const std::vector<CellState>& cells = map.cells();
  const std::vector<float>& obstacle = map.obstacle_distances();
  const auto unknown = static_cast<std::uint8_t>(params_.unknown_cost);
  // Session 7 of issue 12: cells within `squeeze` block, those between squeeze and
  // `traversable` are tight (squeeze_cost, at least unknown_cost where unknown).
  const auto blocked = static_cast<std::uint8_t>(params_.blocked_cost);
  const auto tight = static_cast<std::uint8_t>(params_.squeeze_cost);
  const auto near = static_cast<float>(params_.traversable);
  const auto nearest = static_cast<float>(params_.squeeze);
  const auto n = static_cast<std::size_t>(map.cells_per_side());
  for (std::size_t iy = 0; iy < n; ++iy)
    for (std::size_t ix = 0; ix < n; ++ix) {
      const std::size_t k = iy * n + ix;
      const std::uint8_t seen = cells[k] == CellState::kUnknown ? unknown : std::uint8_t{1};
      traversable_[(iy + 1) * (n + 2) + ix + 1] =
          obstacle[k] < nearest ? blocked : obstacle[k] < near ? std::max(seen, tight) : seen;
    }
  wavefront(map, goal_field_, false, goal);
  goal_cost_ = cost_;
  wavefront(map, path_field_, true, goal);
  fields_valid_ = true;
  // No free way from P to the goal that the push can mean (off the grid, or a detour around a
  // wall across): the distances fall back to straight lines, and stopping in front is the
  // right answer.
  // Session 7: the detour is the way's geometry (blocked cells at their weight), not its cost.
  const double through = sample(map, goal_field_, 0.0, 0.0);
  double way = kUnreached;
  {
    const double gx = (t[2] - map.origin()) / res - 0.5, gy = (t[3] - map.origin()) / res - 0.5;
    if (gx >= 0.0 && gy >= 0.0 && gx < n - 1.0 && gy < n - 1.0) {
      const auto ix = static_cast<std::size_t>(gx), iy = static_cast<std::size_t>(gy);
      const double ux = gx - ix, uy = gy - iy;
      const std::size_t m = n + 2, k = (iy + 1) * m + ix + 1;
      const auto u = static_cast<float>(res / 10.0);
      way = (1.0 - uy) * ((1.0 - ux) * way_cost(k, m, u) + ux * way_cost(k + 1, m, u)) +
            uy * ((1.0 - ux) * way_cost(k + m, m, u) + ux * way_cost(k + m + 1, m, u));
    }
  }
  goal_reached_ = through < 0.5 * kUnreached && way - std::hypot(goal.point.x, goal.point.y) <= params_.max_detour;
  path_reached_ = sample(map, path_field_, 0.0, 0.0) < 0.5 * kUnreached;
}

inline double ReferencePlanner::sample(const OccupancyMap& map, const std::vector<float>& field, double x_now,
                            double y_now) const {
  const auto t = map.to_scan();
  const double x = t[0] * x_now - t[1] * y_now + t[2], y = t[1] * x_now + t[0] * y_now + t[3];
  const int n = map.cells_per_side();
  const double res = map.params().resolution, o = map.origin();
  const double gx = (x - o) / res - 0.5, gy = (y - o) / res - 0.5;
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n - 1.0 && gy < n - 1.0)) return kUnreached;
  const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
  const double ux = gx - ix, uy = gy - iy;
  const std::size_t k = static_cast<std::size_t>(iy) * static_cast<std::size_t>(n) + static_cast<std::size_t>(ix);
  const std::size_t up = static_cast<std::size_t>(n);
  return (1.0 - uy) * ((1.0 - ux) * field[k] + ux * field[k + 1]) + uy * ((1.0 - ux) * field[k + up] + ux * field[k + up + 1]);
}

inline double ReferencePlanner::way_cost(std::size_t k, std::size_t side, float per_unit) const {
  // Back from k to a seed: the first neighbour (in the order below) whose cost plus the step
  // into the current cell is the current cell's cost, until there is none (a seed).
  const auto m = static_cast<std::ptrdiff_t>(side);
  const std::ptrdiff_t offset[8] = {-m - 1, -m, -m + 1, -1, 1, m - 1, m, m + 1};
  const long length[8] = {14, 10, 14, 10, 10, 14, 10, 14};
  if (goal_cost_[k] == kNoCost || goal_cost_[k] < 0) return kUnreached;
  long total = 0;
  for (std::size_t guard = 0; guard < goal_cost_.size(); ++guard) {
    const long w = traversable_[k], c = goal_cost_[k];
    bool found = false;
    for (int d = 0; d < 8 && !found; ++d) {
      const auto from = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(k) + offset[d]);
      const long before = goal_cost_[from];
      if (before >= 0 && before != kNoCost && before + length[d] * w == c) {
        total += length[d] * (w >= params_.blocked_cost ? w : 1);
        k = from;
        found = true;
      }
    }
    if (!found) break;
  }
  return static_cast<float>(total + goal_cost_[k]) * per_unit;
}

inline double ReferencePlanner::goal_distance(const OccupancyMap& map, double x, double y) const {
  if (!goal_reached_) return std::hypot(x - goal_point_.x, y - goal_point_.y);
  return sample(map, goal_field_, x, y);
}

inline double ReferencePlanner::path_distance(const OccupancyMap& map, double x, double y) const {
  if (!path_reached_) {  // the nearest path point, as the crow flies
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < path_size_; ++j) best = std::min(best, std::hypot(x - path_[j].x, y - path_[j].y));
    return path_size_ > 0 ? best : 0.0;
  }
  return sample(map, path_field_, x, y);
}

// ------------------------------------------------------------------------------ the plan

inline Plan ReferencePlanner::plan(const OccupancyMap& map, const Twist& current, const Twist& user, const PushGoal& goal) {
  const LocalPlannerParams& p = params_;
  Plan best;
  best.cost = std::numeric_limits<double>::infinity();
  const double v_user = std::isfinite(user.vx) ? std::max(0.0, user.vx) : 0.0;
  const double v_now = std::isfinite(current.vx) ? std::max(0.0, current.vx) : 0.0;
  const double v_cap = std::min(v_user, v_now + p.accel * p.window_time);
  if (!(v_cap > 0.0)) {
    best.twist = {};
    return best;
  }
  update_fields(map, goal);
  goal_point_ = goal.point;
  path_size_ = std::min<std::size_t>(goal.path_size, kMaxPathPoints);
  std::copy(goal.path.begin(), goal.path.begin() + static_cast<std::ptrdiff_t>(path_size_), path_.begin());
  // Already closer than the margin to something: the platform may move along or away but never
  // closer (update_margin) -- rather than every shape failing at its first step, a stop beside
  // a free way.
  const double margin = update_margin(map);
  const double k_max = 1.0 / p.min_turn_radius;
  const double k_now = (v_now > 1e-3 && std::isfinite(current.wz)) ? clamp_curvature(current.wz / v_now, k_max) : 0.0;
  // How fast the curvature can change per metre: MotionControl slews the ICR in time.
  const double ramp = p.curvature_rate / std::max(v_now, 0.2) * p.step;
  const int steps = static_cast<int>(std::ceil(p.reach / p.step - 1e-9));
  // A goal nearer than the reach is scored where a shape has come as far as the goal: at the
  // shape's end a swerve that curls back onto the goal would beat the one that follows the push.
  const double goal_along = std::max(p.step, std::hypot(goal.point.x, goal.point.y));
  const int switch_step = static_cast<int>(std::ceil(p.switch_distance / p.step - 1e-9));
  const int n1 = p.curvature_samples, n2 = p.return_samples;
  // A shape's first arc (to switch_distance) is shared by its n2 returns: rolled out once.
  struct Rollout {
    PathWalker walk;
    double k = 0.0, path_sum = 0.0, least = 0.0, free = 0.0;
    int poses = 0;
    bool collided = false;
    Vec2 end{};
  };
  auto advance = [&](Rollout& r, double target, int steps_to) {
    for (int step = r.poses + 1; step <= steps_to && !r.collided; ++step) {
      r.k += std::clamp(target - r.k, -ramp, ramp);
      r.walk.advance(r.k, p.step);
      double slack = 0.0;
      if (!clear_with_margin(map, r.walk.x, r.walk.y, r.walk.c, r.walk.s, p.comfort, margin, slack)) {
        r.collided = true;
        r.free = r.walk.travelled - p.step;
        break;
      }
      r.least = std::min(r.least, slack);
      if (r.walk.travelled <= goal_along + 1e-9) r.end = {r.walk.x, r.walk.y};
      r.path_sum += path_distance(map, r.walk.x, r.walk.y);
      r.poses = step;
    }
  };
  for (int i = 0; i < n1; ++i) {
    const double k1 = n1 == 1 ? 0.0 : -k_max + 2.0 * k_max * i / (n1 - 1);
    Rollout first;
    first.k = k_now;
    first.least = p.comfort;
    advance(first, k1, switch_step);
    for (int j = 0; j < n2; ++j) {
      const double k2 = n2 == 1 ? k1 : -k_max + 2.0 * k_max * j / (n2 - 1);
      ++best.evaluated;
      Rollout r = first;
      advance(r, k2, steps);
      const double free = r.collided ? r.free : p.reach;
      // The fastest speed that keeps the time to collision and the braking distance.
      const double v = std::min({v_cap, free / std::max(p.time_to_collision, 1e-9), std::sqrt(2.0 * p.accel * free)});
      if (!(v >= p.min_speed) || !(free >= p.stop_distance)) continue;
      ++best.admissible;
      const double d_goal = goal_distance(map, r.end.x, r.end.y);
      const double d_path = r.poses > 0 ? r.path_sum / r.poses : path_distance(map, 0.0, 0.0);
      // Eq. 4.22 with distances through free space, plus two tie-breaks: toward the curvature
      // executed now (the wheels are not swung between shapes that score alike) and away from
      // obstacles closer than `comfort` (in a gap, the middle).
      const double cost = p.c_d_goal * d_goal + p.c_d_path * d_path + p.c_speed / (v + 1.0) +
                          p.c_steer * std::abs(k1 - k_now) + p.c_clearance * (p.comfort - r.least);
      if (cost < best.cost) {
        best.cost = cost;
        best.twist = {v, 0.0, v * k1};
        best.free_distance = free;
        best.curvature = k1;
        best.return_curvature = k2;
        best.found = true;
      }
      if (first.collided) {  // every return of a first arc that collides is the same shape
        best.evaluated += n2 - 1 - j;
        break;
      }
    }
  }
  best.limited = !best.found ? v_user > 0.0 : best.twist.vx < v_user - 1e-9;  // a forced stop holds it too
  if (!best.found) {
    best.twist = {};
    return best;
  }
  return best;
}


}  // namespace forceguide::reference
