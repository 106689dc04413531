#include "forceguide/local_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kSeedRadius = 0.5;  // [m] cells this close to the goal seed its wavefront (by distance)
// [m] inside the margin, what a motion "along" an obstacle may lose of its clearance (the
// shapes' poses are 0.1 m apart, a wall beside them is not exactly parallel)
constexpr double kAlongTolerance = 1e-3;

double clamp_curvature(double k, double limit) { return std::clamp(k, -limit, limit); }

// PathWalker's arc without its divisions (by the reciprocals instead): for the bounds, which
// need its poses only to within kQuickWalkError -- the two differ by roundings, a few 1e-16 m a
// step, and a shape has at most 2000 steps. Its series is kept while the curvature holds.
struct QuickWalker {
  double x = 0.0, y = 0.0, c = 1.0, s = 0.0;
  void advance(double k, double ds) {
    if (k != series_k_) series(k, ds);
    x += c * along_ - s * across_;
    y += s * along_ + c * across_;
    const double nc = c * cd_ - s * sd_;
    s = s * cd_ + c * sd_;
    c = nc;
    const double norm = 1.5 - 0.5 * (c * c + s * s);
    c *= norm;
    s *= norm;
  }

 private:
  void series(double k, double ds) {  // ds is the same for every step of a walk
    const double d = k * ds, d2 = d * d;
    const double sin_series = 1.0 - d2 * (1.0 / 6.0) + d2 * d2 * (1.0 / 120.0);
    along_ = ds * sin_series;
    across_ = ds * d * (0.5 - d2 * (1.0 / 24.0) + d2 * d2 * (1.0 / 720.0));
    cd_ = 1.0 - 0.5 * d2 + d2 * d2 * (1.0 / 24.0);
    sd_ = d * sin_series;
    series_k_ = k;
  }
  double series_k_ = std::numeric_limits<double>::quiet_NaN();
  double along_ = 0.0, across_ = 0.0, cd_ = 1.0, sd_ = 0.0;
};
constexpr double kQuickWalkError = 1e-9;  // [m]

// A cell centre (dx, dy) from a seed point: within `radius`, and (by_distance) its seed cost
// lround(10 d / res), as d = std::hypot(dx, dy) gives them. hypot is slow, and
// sqrt(dx^2 + dy^2) agrees with it to ~1e-15 relative: it decides wherever neither the radius
// nor a half cost unit lies within 1e-9 (1e-6 of a unit) of it, hypot decides the rest.
struct SeedDistance {
  bool within = false;
  std::int32_t cost = 0;
};
SeedDistance seed_distance(double dx, double dy, double radius, double res, bool by_distance) {
  const double q = dx * dx + dy * dy, r2 = radius * radius;
  if (!by_distance && std::abs(q - r2) > 1e-9 * r2) return {q < r2, 0};
  const double approx = std::sqrt(q), units = 10.0 * approx / res;
  if (std::abs(q - r2) <= 1e-9 * r2 || std::abs(units - std::floor(units) - 0.5) <= 1e-6) {
    const double d = std::hypot(dx, dy);
    return {!(d > radius), static_cast<std::int32_t>(std::lround(10.0 * d / res))};
  }
  return {!(approx > radius), static_cast<std::int32_t>(std::lround(units))};
}
}  // namespace

void LocalPlannerParams::validate() const {
  if (curvature_samples < 1 || curvature_samples > 201)
    detail::fail("LocalPlannerParams.curvature_samples", "in [1, 201]", curvature_samples);
  if (return_samples < 1 || return_samples > 51)
    detail::fail("LocalPlannerParams.return_samples", "in [1, 51]", return_samples);
  detail::require_positive(switch_distance, "LocalPlannerParams.switch_distance");
  detail::require_positive(reach, "LocalPlannerParams.reach");
  if (switch_distance > reach) detail::fail("LocalPlannerParams.switch_distance", "at most reach", switch_distance);
  detail::require_positive(step, "LocalPlannerParams.step");
  if (reach / step > 2000.0) detail::fail("LocalPlannerParams.step", "at least reach / 2000", step);
  detail::require_positive(horizon, "LocalPlannerParams.horizon");
  detail::require_positive(sim_dt, "LocalPlannerParams.sim_dt");
  if (horizon / sim_dt > 1000.0) detail::fail("LocalPlannerParams.sim_dt", "at least horizon / 1000", sim_dt);
  detail::require_positive(accel, "LocalPlannerParams.accel");
  detail::require_positive(window_time, "LocalPlannerParams.window_time");
  detail::require_positive(min_turn_radius, "LocalPlannerParams.min_turn_radius");
  if (step / min_turn_radius > 0.25)  // the walker's arc series stays exact to ~1e-7
    detail::fail("LocalPlannerParams.step", "at most min_turn_radius / 4", step);
  detail::require_positive(curvature_rate, "LocalPlannerParams.curvature_rate");
  detail::require_non_negative(time_to_collision, "LocalPlannerParams.time_to_collision");
  detail::require_non_negative(safety_margin, "LocalPlannerParams.safety_margin");
  detail::require_positive(chassis_half_x, "LocalPlannerParams.chassis_half_x");
  detail::require_positive(chassis_half_y, "LocalPlannerParams.chassis_half_y");
  detail::require_non_negative(wheel_width, "LocalPlannerParams.wheel_width");
  detail::require_non_negative(traversable, "LocalPlannerParams.traversable");
  if (!(squeeze >= 0.0 && squeeze <= traversable))
    detail::fail("LocalPlannerParams.squeeze", "in [0, traversable]", squeeze);
  detail::require_non_negative(c_d_goal, "LocalPlannerParams.c_d_goal");
  detail::require_non_negative(c_d_path, "LocalPlannerParams.c_d_path");
  detail::require_non_negative(c_speed, "LocalPlannerParams.c_speed");
  detail::require_non_negative(c_steer, "LocalPlannerParams.c_steer");
  detail::require_non_negative(c_clearance, "LocalPlannerParams.c_clearance");
  if (unknown_cost < 1 || unknown_cost > 20) detail::fail("LocalPlannerParams.unknown_cost", "in [1, 20]", unknown_cost);
  if (squeeze_cost < 1 || squeeze_cost > 20) detail::fail("LocalPlannerParams.squeeze_cost", "in [1, 20]", squeeze_cost);
  if (blocked_cost < std::max(unknown_cost, squeeze_cost) || blocked_cost > 200)
    detail::fail("LocalPlannerParams.blocked_cost", "in [max(unknown_cost, squeeze_cost), 200]", blocked_cost);
  detail::require_non_negative(comfort, "LocalPlannerParams.comfort");
  detail::require_non_negative(max_detour, "LocalPlannerParams.max_detour");
  detail::require_non_negative(stop_distance, "LocalPlannerParams.stop_distance");
  detail::require_non_negative(min_speed, "LocalPlannerParams.min_speed");
}

void LocalPlannerParams::validate_with(const OccupancyMapParams& map) const {
  validate();
  if (traversable > map.clearance_cap)  // the map's distances to obstacles end there
    detail::fail("LocalPlannerParams.traversable", "at most OccupancyMapParams.clearance_cap", traversable);
}

Footprint robot_footprint(const Geometry& geometry, const LocalPlannerParams& p) {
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

LocalPlanner::LocalPlanner(const Geometry& geometry, const OccupancyMapParams& map,
                           const LocalPlannerParams& params)
    : params_(params) {
  geometry.validate();
  map.validate();
  params_.validate_with(map);
  footprint_ = robot_footprint(geometry, params_);
  margin_floor_ = params_.safety_margin;
  const auto n = static_cast<std::size_t>(std::ceil(map.size / map.resolution - 1e-9));
  // Dial's circular buckets: every queued cost lies within the largest step (or the seeds'
  // spread, at the start) of the cost being settled.
  const auto heaviest =
      static_cast<std::size_t>(std::max({1, params_.unknown_cost, params_.squeeze_cost, params_.blocked_cost}));
  const auto seeds = static_cast<std::size_t>(std::ceil(10.0 * kSeedRadius / map.resolution)) + 1;
  const std::size_t buckets = std::max<std::size_t>(14 * heaviest, seeds) + 1;
  const std::size_t padded = (n + 2) * (n + 2);
  traversable_.assign(padded, 0);
  goal_wave_.allocate(padded, static_cast<std::int32_t>(n + 2), buckets);
  path_wave_.allocate(padded, static_cast<std::int32_t>(n + 2), buckets);
  first_arcs_.assign(static_cast<std::size_t>(params_.curvature_samples), Rollout{});
  poses_.assign(static_cast<std::size_t>(std::ceil(params_.reach / params_.step - 1e-9)) + 1, Vec2{});
  bounds_.assign(static_cast<std::size_t>(params_.curvature_samples * params_.return_samples), ShapeBound{});
}

bool LocalPlanner::collides(const OccupancyMap& map, double x, double y, double yaw) const {
  return collides_at(map, x, y, std::cos(yaw), std::sin(yaw));
}

bool LocalPlanner::collides_at(const OccupancyMap& map, double x, double y, double c, double s) const {
  double ignored = 0.0;
  return !clear_with_margin(map, x, y, c, s, 0.0, params_.safety_margin, ignored);
}

bool LocalPlanner::clear_with_margin(const OccupancyMap& map, double x, double y, double c, double s,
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

double LocalPlanner::free_distance(const OccupancyMap& map, double curvature, double reach) const {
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

double LocalPlanner::update_margin(const OccupancyMap& map) {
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

void LocalPlanner::reset() {
  margin_floor_ = params_.safety_margin;
  fields_valid_ = false;
}

double LocalPlanner::time_free(const OccupancyMap& map, const Twist& twist) {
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

void LocalPlanner::seed_wavefront(const OccupancyMap& map, Wavefront& wave, bool from_path, const PushGoal& goal) {
  // From the goal's neighbourhood (by distance), or from the path's free cells (all of them
  // where it lies wholly in obstacles); settled on demand (Wavefront::distance).
  const int n = map.cells_per_side(), m = n + 2;  // m: the padded grid's side
  const double res = map.params().resolution, o = map.origin();
  const auto to_scan = map.to_scan();  // cos, sin, x, y: robot frame now -> frame of the scan
  auto scan_point = [&](const Vec2& v) {
    return Vec2{to_scan[0] * v.x - to_scan[1] * v.y + to_scan[2], to_scan[1] * v.x + to_scan[0] * v.y + to_scan[3]};
  };
  wave.restart(static_cast<float>(res / 10.0));
  auto seed_near = [&](const Vec2& p, double radius, bool by_distance, bool free_only = false) {
    const int r = static_cast<int>(std::ceil(radius / res));
    const double fx = std::floor((p.x - o) / res), fy = std::floor((p.y - o) / res);
    if (!(std::abs(fx) < 1e6 && std::abs(fy) < 1e6)) return;  // far outside the grid (or NaN)
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    for (int iy = std::max(0, cy - r); iy <= std::min(n - 1, cy + r); ++iy)
      for (int ix = std::max(0, cx - r); ix <= std::min(n - 1, cx + r); ++ix) {
        const SeedDistance d = seed_distance(o + (ix + 0.5) * res - p.x, o + (iy + 0.5) * res - p.y, radius, res, by_distance);
        const int k = (iy + 1) * m + ix + 1;
        if (!d.within || (free_only && traversable_[static_cast<std::size_t>(k)] != 1)) continue;
        wave.seed(k, by_distance ? d.cost : 0);
      }
  };
  if (from_path) {
    const std::size_t points = std::min<std::size_t>(goal.path_size, kMaxPathPoints);  // a caller's goal may lie
    for (std::size_t j = 0; j < points; ++j) seed_near(scan_point(goal.path[j]), 0.75 * res, false, true);
    if (!wave.seeded())
      for (std::size_t j = 0; j < points; ++j) seed_near(scan_point(goal.path[j]), 0.75 * res, false, false);
  } else {
    seed_near(scan_point(goal.point), kSeedRadius, true);
  }
}

void LocalPlanner::update_fields(const OccupancyMap& map, const PushGoal& goal) {
  // Once per scan (and again if the goal moves by more than a cell in the scan's frame).
  const double res = map.params().resolution;
  const auto t = map.to_scan();
  const Vec2 g{t[0] * goal.point.x - t[1] * goal.point.y + t[2], t[1] * goal.point.x + t[0] * goal.point.y + t[3]};
  if (fields_valid_ && fields_scan_ == map.scan_count() &&
      std::hypot(g.x - fields_goal_.x, g.y - fields_goal_.y) < res)
    return;
  fields_scan_ = map.scan_count();
  fields_goal_ = g;
  // Where P can be: not within `squeeze` of an occupied (seen or remembered) cell; such cells
  // are crossed only at blocked_cost a step, the last resort of a goal behind obstacles. Within
  // `traversable`, P fits only with little to spare: such tight cells cost squeeze_cost a step
  // (at least as much as an unknown one where they are unknown), so that a way keeps clear of
  // obstacles where it can and still passes a gap that leaves 5 cm a side. Unknown cells cost
  // unknown_cost a step: a way through what has been seen is preferred to one through a
  // shadow, where something may hide (the footprint check, which treats unknown as blocking,
  // stays the safety).
  // The distance is the map's, from each cell centre to the nearest obstacle box.
  const std::vector<CellState>& cells = map.cells();
  const std::vector<float>& obstacle = map.obstacle_distances();
  const auto unknown = static_cast<std::uint8_t>(params_.unknown_cost);
  const auto tight = static_cast<std::uint8_t>(params_.squeeze_cost);
  const auto blocked = static_cast<std::uint8_t>(params_.blocked_cost);
  const auto near = static_cast<float>(params_.traversable);
  const auto nearest = static_cast<float>(params_.squeeze);
  const auto n = static_cast<std::size_t>(map.cells_per_side());
  for (std::size_t iy = 0; iy < n; ++iy) {  // a row at a time, without branches: vectorised
    std::uint8_t* const row = traversable_.data() + (iy + 1) * (n + 2) + 1;
    const float* const near_row = obstacle.data() + iy * n;
    const CellState* const state_row = cells.data() + iy * n;
    for (std::size_t ix = 0; ix < n; ++ix) {
      const std::uint8_t seen = state_row[ix] == CellState::kUnknown ? unknown : std::uint8_t{1};
      const std::uint8_t close = near_row[ix] < near ? std::max(seen, tight) : seen;
      row[ix] = near_row[ix] < nearest ? blocked : close;
    }
  }
  seed_wavefront(map, goal_wave_, false, goal);
  seed_wavefront(map, path_wave_, true, goal);
  fields_valid_ = true;
  // No free way from P to the goal that the push can mean (off the grid, or a detour around a
  // wall across): the distances fall back to straight lines, and stopping in front is the
  // right answer.
  const double through = sample(map, goal_wave_, 0.0, 0.0);
  goal_reached_ = through < 0.5 * Wavefront::kUnreached &&
                  way_length(map, goal_wave_) - std::hypot(goal.point.x, goal.point.y) <= params_.max_detour;
  path_reached_ = sample(map, path_wave_, 0.0, 0.0) < 0.5 * Wavefront::kUnreached;
}

double LocalPlanner::sample(const OccupancyMap& map, Wavefront& wave, double x_now, double y_now) const {
  const auto t = map.to_scan();
  const double x = t[0] * x_now - t[1] * y_now + t[2], y = t[1] * x_now + t[0] * y_now + t[3];
  const int n = map.cells_per_side();
  const double res = map.params().resolution, o = map.origin();
  const double gx = (x - o) / res - 0.5, gy = (y - o) / res - 0.5;
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n - 1.0 && gy < n - 1.0)) return Wavefront::kUnreached;
  const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
  const double ux = gx - ix, uy = gy - iy;
  const std::int32_t k = (iy + 1) * (n + 2) + ix + 1, up = n + 2;  // on the padded grid
  const double f00 = wave.distance(k, traversable_), f10 = wave.distance(k + 1, traversable_);
  const double f01 = wave.distance(k + up, traversable_), f11 = wave.distance(k + up + 1, traversable_);
  return (1.0 - uy) * ((1.0 - ux) * f00 + ux * f10) + uy * ((1.0 - ux) * f01 + ux * f11);
}

double LocalPlanner::way_length(const OccupancyMap& map, const Wavefront& wave) const {
  // As sample() at P (whose four cells it has settled), of the ways' lengths: each step into a
  // cell lighter than blocked_cost counted once (Wavefront::way_cost).
  const auto t = map.to_scan();
  const int n = map.cells_per_side();
  const double res = map.params().resolution, o = map.origin();
  const double gx = (t[2] - o) / res - 0.5, gy = (t[3] - o) / res - 0.5;
  if (!(gx >= 0.0 && gy >= 0.0 && gx < n - 1.0 && gy < n - 1.0)) return Wavefront::kUnreached;
  const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
  const double ux = gx - ix, uy = gy - iy;
  const std::int32_t k = (iy + 1) * (n + 2) + ix + 1, up = n + 2;
  const auto counted = static_cast<std::uint8_t>(params_.blocked_cost);
  const double f00 = wave.way_cost(k, traversable_, counted), f10 = wave.way_cost(k + 1, traversable_, counted);
  const double f01 = wave.way_cost(k + up, traversable_, counted), f11 = wave.way_cost(k + up + 1, traversable_, counted);
  return (1.0 - uy) * ((1.0 - ux) * f00 + ux * f10) + uy * ((1.0 - ux) * f01 + ux * f11);
}

double LocalPlanner::goal_distance(const OccupancyMap& map, double x, double y) const {
  if (!goal_reached_) return std::hypot(x - goal_point_.x, y - goal_point_.y);
  return sample(map, goal_wave_, x, y);
}

double LocalPlanner::path_distance(const OccupancyMap& map, double x, double y) const {
  if (!path_reached_) {  // the nearest path point, as the crow flies
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < path_size_; ++j) best = std::min(best, std::hypot(x - path_[j].x, y - path_[j].y));
    return path_size_ > 0 ? best : 0.0;
  }
  return sample(map, path_wave_, x, y);
}

// ------------------------------------------------------------------------------ the plan

// A shape's cost from below, from its geometry alone, before it is rolled out against the
// map: best first, the shapes whose bound cannot beat the best found so far are never rolled
// out. The choice is the one of rolling out all (the first shape of the least cost, in the
// order i n2 + j), as each bound is below its shape's cost by the same floating-point sums:
//  - d_goal: the goal wavefront costs at least 10 per cell step (14 per diagonal): over a
//    distance D from its seeds' centre it is at least 0.98995 D less half a cost unit (the
//    seeds' rounding), and bilinear sampling keeps that (the distance is convex); the shape
//    ends at one of its poses within goal_along, or where its first arc ends;
//  - d_path: the mean over its poses of non-negative distances, at least the first arc's sum
//    over all the steps;
//  - the speed at most v_cap; the least clearance at most the first arc's;
//  - admissible: the speed and free distance only grow with the first collision's distance,
//    so a shape admissible should it collide at its first return step is admissible (and one
//    whose v_cap is below min_speed is not).
Plan LocalPlanner::plan(const OccupancyMap& map, const Twist& current, const Twist& user, const PushGoal& goal) {
  const LocalPlannerParams& p = params_;
  Plan best;
  best.cost = std::numeric_limits<double>::infinity();
  const double v_user = std::isfinite(user.vx) ? std::max(0.0, user.vx) : 0.0;
  const double v_now = std::isfinite(current.vx) ? std::max(0.0, current.vx) : 0.0;
  Window w;
  w.v_cap = std::min(v_user, v_now + p.accel * p.window_time);
  if (!(w.v_cap > 0.0)) {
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
  w.margin = update_margin(map);
  w.k_max = 1.0 / p.min_turn_radius;
  w.k_now = (v_now > 1e-3 && std::isfinite(current.wz)) ? clamp_curvature(current.wz / v_now, w.k_max) : 0.0;
  // How fast the curvature can change per metre: MotionControl slews the ICR in time.
  w.ramp = p.curvature_rate / std::max(v_now, 0.2) * p.step;
  w.steps = static_cast<int>(std::ceil(p.reach / p.step - 1e-9));
  // A goal nearer than the reach is scored where a shape has come as far as the goal: at the
  // shape's end a swerve that curls back onto the goal would beat the one that follows the push.
  w.goal_along = std::max(p.step, std::hypot(goal.point.x, goal.point.y));
  w.switch_step = static_cast<int>(std::ceil(p.switch_distance / p.step - 1e-9));
  const int n1 = p.curvature_samples, n2 = p.return_samples;
  best.evaluated = n1 * n2;  // every shape: those not rolled out cannot be chosen
  Choice chosen{best.cost, std::numeric_limits<std::int32_t>::max()};
  // The goal the distances are to: the goal wavefront's seeds' centre (in the scan's frame,
  // brought to the robot frame now), or the goal itself where the distances are straight lines.
  w.goal = goal_point_;
  w.goal_slack = 1e-6;  // [m] for the roundings
  if (goal_reached_) {
    const auto t = map.to_scan();
    const Vec2 d{fields_goal_.x - t[2], fields_goal_.y - t[3]};
    w.goal = {t[0] * d.x + t[1] * d.y, -t[1] * d.x + t[0] * d.y};
    w.goal_slack += 0.05 * map.params().resolution;  // half a cost unit: the seeds' rounding
  }
  // A speed below min_speed is all the shapes could have: none is admissible.
  const int rolled = w.v_cap >= p.min_speed ? n1 : 0;
  std::size_t bounded = 0;
  for (int i = 0; i < rolled; ++i) {
    // A shape's first arc (to switch_distance) is shared by its n2 returns: rolled out once.
    Rollout& first = first_arcs_[static_cast<std::size_t>(i)];
    first = Rollout{};
    first.k = w.k_now;
    first.least = p.comfort;
    roll(map, w, first, k1_of(w, i), w.switch_step);
    if (first.collided) {  // every return of a first arc that collides is the same shape
      if (admissible(w, first.free)) ++best.admissible;
      consider(map, w, first, k1_of(w, i), k2_of(w, i, 0), i * n2, best, chosen);
      continue;
    }
    bounded = bound_returns(w, first, i, bounded, best.admissible);
  }
  roll_out_best_first(map, w, bounded, best, chosen);
  best.limited = !best.found ? v_user > 0.0 : best.twist.vx < v_user - 1e-9;  // a forced stop holds it too
  if (!best.found) {
    best.twist = {};
    return best;
  }
  return best;
}

void LocalPlanner::roll_out_best_first(const OccupancyMap& map, const Window& w, std::size_t bounded, Plan& best,
                                       Choice& chosen) {
  // A heap of the bounds, the least on top (of equal ones the first shape), popped until the
  // least bound left cannot beat the best cost.
  const int n2 = params_.return_samples;
  auto later = [](const ShapeBound& a, const ShapeBound& b) { return a.cost > b.cost || (a.cost == b.cost && a.shape > b.shape); };
  const auto heap_begin = bounds_.begin();
  auto heap_end = bounds_.begin() + static_cast<std::ptrdiff_t>(bounded);
  std::make_heap(heap_begin, heap_end, later);
  while (heap_begin != heap_end) {
    std::pop_heap(heap_begin, heap_end, later);
    const ShapeBound& b = *--heap_end;
    if (b.cost > chosen.cost) break;  // and so is every bound after it
    if (b.admissible_known && !chosen.beaten_by(b.cost, b.shape)) continue;
    const int i = b.shape / n2, j = b.shape % n2;
    Rollout r = first_arcs_[static_cast<std::size_t>(i)];
    if (b.admissible_known) {
      roll_return(map, w, r, k1_of(w, i), k2_of(w, i, j), b, chosen);
      if (r.abandoned) continue;
    } else {  // to the end: it may count
      roll(map, w, r, k2_of(w, i, j), w.steps);
      if (admissible(w, r.collided ? r.free : params_.reach)) ++best.admissible;
    }
    consider(map, w, r, k1_of(w, i), k2_of(w, i, j), b.shape, best, chosen);
  }
}

void LocalPlanner::roll_return(const OccupancyMap& map, const Window& w, Rollout& r, double k1, double k2,
                               const ShapeBound& bound, const Choice& chosen) {
  // As roll, in two passes: the poses against the map first, then, if the cost with all but
  // its path term exact can still beat the best, the path distances of the poses (in the same
  // order, to the same sum). Abandoned where it cannot.
  const LocalPlannerParams& p = params_;
  const int from = r.poses + 1;
  const double first_path_sum = r.path_sum;
  for (int step = from; step <= w.steps; ++step) {
    double slack = 0.0;
    if (!advance_clear(map, w, r, k2, slack)) break;
    if (slack < r.least && !chosen.beaten_by(bound.but_clearance + p.c_clearance * (p.comfort - slack), bound.shape)) {
      r.abandoned = true;  // its least clearance is at most slack from here on
      return;
    }
    r.least = std::min(r.least, slack);
    if (r.walk.travelled <= w.goal_along + 1e-9) r.end = {r.walk.x, r.walk.y};
    poses_[static_cast<std::size_t>(step)] = {r.walk.x, r.walk.y};
    r.poses = step;
  }
  const double free = r.collided ? r.free : p.reach;
  const double v = speed(w, free);
  const double d_goal = goal_distance(map, r.end.x, r.end.y);
  const double d_path = first_path_sum / r.poses;  // at most: the path distances are not negative
  const double cost = p.c_d_goal * d_goal + p.c_d_path * d_path + p.c_speed / (v + 1.0) + p.c_steer * std::abs(k1 - w.k_now) +
                      p.c_clearance * (p.comfort - r.least);
  if (!chosen.beaten_by(cost, bound.shape)) {
    r.abandoned = true;
    return;
  }
  for (int step = from; step <= r.poses; ++step) {
    const Vec2& at = poses_[static_cast<std::size_t>(step)];
    r.path_sum += path_distance(map, at.x, at.y);
  }
}

double LocalPlanner::k1_of(const Window& w, int i) const {
  const int n1 = params_.curvature_samples;
  return n1 == 1 ? 0.0 : -w.k_max + 2.0 * w.k_max * i / (n1 - 1);
}

double LocalPlanner::k2_of(const Window& w, int i, int j) const {
  const int n2 = params_.return_samples;
  return n2 == 1 ? k1_of(w, i) : -w.k_max + 2.0 * w.k_max * j / (n2 - 1);
}

bool LocalPlanner::advance_clear(const OccupancyMap& map, const Window& w, Rollout& r, double target,
                                 double& slack) const {
  // One step of a roll-out: the curvature ramps toward target, the pose advances, the footprint
  // is checked; where it hits, the roll-out ends one step short.
  const LocalPlannerParams& p = params_;
  r.k += std::clamp(target - r.k, -w.ramp, w.ramp);
  r.walk.advance(r.k, p.step);
  if (clear_with_margin(map, r.walk.x, r.walk.y, r.walk.c, r.walk.s, p.comfort, w.margin, slack)) return true;
  r.collided = true;
  r.free = r.walk.travelled - p.step;
  return false;
}

void LocalPlanner::roll(const OccupancyMap& map, const Window& w, Rollout& r, double target, int steps_to) const {
  for (int step = r.poses + 1; step <= steps_to && !r.collided; ++step) {
    double slack = 0.0;
    if (!advance_clear(map, w, r, target, slack)) break;
    r.least = std::min(r.least, slack);
    if (r.walk.travelled <= w.goal_along + 1e-9) r.end = {r.walk.x, r.walk.y};
    r.path_sum += path_distance(map, r.walk.x, r.walk.y);
    r.poses = step;
  }
}

double LocalPlanner::speed(const Window& w, double free) const {
  // The fastest speed that keeps the time to collision and the braking distance.
  const LocalPlannerParams& p = params_;
  return std::min({w.v_cap, free / std::max(p.time_to_collision, 1e-9), std::sqrt(2.0 * p.accel * free)});
}

bool LocalPlanner::admissible(const Window& w, double free) const {
  return speed(w, free) >= params_.min_speed && free >= params_.stop_distance;
}

double LocalPlanner::shape_cost(const OccupancyMap& map, const Window& w, const Rollout& r, double k1, double v) const {
  // Eq. 4.22 with distances through free space, plus two tie-breaks: toward the curvature
  // executed now (the wheels are not swung between shapes that score alike) and away from
  // obstacles closer than `comfort` (in a gap, the middle).
  const LocalPlannerParams& p = params_;
  const double d_goal = goal_distance(map, r.end.x, r.end.y);
  const double d_path = r.poses > 0 ? r.path_sum / r.poses : path_distance(map, 0.0, 0.0);
  return p.c_d_goal * d_goal + p.c_d_path * d_path + p.c_speed / (v + 1.0) + p.c_steer * std::abs(k1 - w.k_now) +
         p.c_clearance * (p.comfort - r.least);
}

std::size_t LocalPlanner::bound_returns(const Window& w, const Rollout& first, int i, std::size_t bounded,
                                       int& admissible_count) {
  // The n2 returns of first arc i, walked side by side: their poses are independent, and the
  // processor overlaps them. They all travel the same distance each step.
  const LocalPlannerParams& p = params_;
  const int n2 = p.return_samples;
  const double k1 = k1_of(w, i);
  const bool admissible_known =
      admissible(w, p.reach) && (w.steps <= w.switch_step || admissible(w, (first.walk.travelled + p.step) - p.step));
  if (!admissible_known) {  // rolled out whatever their cost: they may count
    for (int j = 0; j < n2; ++j) bounds_[bounded++] = {-std::numeric_limits<double>::infinity(), i * n2 + j, false};
    return bounded;
  }
  admissible_count += n2;
  auto d2 = [&](double x, double y) { return (x - w.goal.x) * (x - w.goal.x) + (y - w.goal.y) * (y - w.goal.y); };
  std::array<QuickWalker, kMaxReturnSamples> walk;
  std::array<double, kMaxReturnSamples> k, k2, nearest;
  for (int j = 0; j < n2; ++j) {
    QuickWalker& at = walk[static_cast<std::size_t>(j)];
    at = QuickWalker{};
    at.x = first.walk.x;
    at.y = first.walk.y;
    at.c = first.walk.c;
    at.s = first.walk.s;
    k[static_cast<std::size_t>(j)] = first.k;
    k2[static_cast<std::size_t>(j)] = k2_of(w, i, j);
    nearest[static_cast<std::size_t>(j)] = d2(first.end.x, first.end.y);  // the end, if the return collides at once
  }
  double travelled = first.walk.travelled;  // as each walker's
  for (int step = first.poses + 1; step <= w.steps; ++step) {
    travelled += p.step;
    if (travelled > w.goal_along + 1e-9) break;
    for (std::size_t j = 0; j < static_cast<std::size_t>(n2); ++j) {
      k[j] += std::clamp(k2[j] - k[j], -w.ramp, w.ramp);
      walk[j].advance(k[j], p.step);
      nearest[j] = std::min(nearest[j], d2(walk[j].x, walk[j].y));
    }
  }
  const double d_path = first.path_sum / w.steps;
  for (int j = 0; j < n2; ++j) {
    const double nearest_pose = std::sqrt(nearest[static_cast<std::size_t>(j)]) - kQuickWalkError;
    const double d_goal = std::max(0.0, 0.9899 * nearest_pose - w.goal_slack);
    const double but_clearance =
        p.c_d_goal * d_goal + p.c_d_path * d_path + p.c_speed / (w.v_cap + 1.0) + p.c_steer * std::abs(k1 - w.k_now);
    double cost = but_clearance + p.c_clearance * (p.comfort - first.least);
    if (std::isnan(cost)) cost = -std::numeric_limits<double>::infinity();  // rolled out, as all were
    bounds_[bounded++] = {cost, i * n2 + j, true, but_clearance};
  }
  return bounded;
}

void LocalPlanner::consider(const OccupancyMap& map, const Window& w, const Rollout& r, double k1, double k2,
                            std::int32_t shape, Plan& best, Choice& chosen) const {
  const double free = r.collided ? r.free : params_.reach;
  const double v = speed(w, free);
  if (!(v >= params_.min_speed) || !(free >= params_.stop_distance)) return;
  const double cost = shape_cost(map, w, r, k1, v);
  // The least cost, and of equal ones the first shape (the order they were once rolled out in).
  if (!(cost < std::numeric_limits<double>::infinity() && chosen.beaten_by(cost, shape))) return;
  chosen = {cost, shape};
  best.cost = cost;
  best.twist = {v, 0.0, v * k1};
  best.free_distance = free;
  best.curvature = k1;
  best.return_curvature = k2;
  best.found = true;
}

void LocalPlanner::restore(const LocalPlanner& snapshot) {
  const LocalPlannerParams params = params_;
  const Footprint footprint = footprint_;
  *this = snapshot;  // the buffers keep their capacity: the next plan allocates nothing
  params_ = params;
  footprint_ = footprint;
}

}  // namespace forceguide
