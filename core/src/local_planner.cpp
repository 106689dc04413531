#include "forceguide/local_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kTieBreak = 0.01;  // cost per rad/s away from the user's rotation
}  // namespace

void LocalPlannerParams::validate() const {
  if (v_samples < 2 || v_samples > 200) detail::fail("LocalPlannerParams.v_samples", "in [2, 200]", v_samples);
  if (w_samples < 1 || w_samples > 201) detail::fail("LocalPlannerParams.w_samples", "in [1, 201]", w_samples);
  detail::require_positive(horizon, "LocalPlannerParams.horizon");
  detail::require_positive(sim_dt, "LocalPlannerParams.sim_dt");
  if (horizon / sim_dt > 1000.0) detail::fail("LocalPlannerParams.sim_dt", "at least horizon / 1000", sim_dt);
  detail::require_positive(accel, "LocalPlannerParams.accel");
  detail::require_positive(yaw_accel, "LocalPlannerParams.yaw_accel");
  detail::require_positive(window_time, "LocalPlannerParams.window_time");
  detail::require_non_negative(w_correction, "LocalPlannerParams.w_correction");
  detail::require_positive(min_turn_radius, "LocalPlannerParams.min_turn_radius");
  detail::require_non_negative(time_to_collision, "LocalPlannerParams.time_to_collision");
  if (time_to_collision > horizon)
    detail::fail("LocalPlannerParams.time_to_collision", "at most the horizon", time_to_collision);
  detail::require_non_negative(safety_margin, "LocalPlannerParams.safety_margin");
  detail::require_non_negative(c_d_goal, "LocalPlannerParams.c_d_goal");
  detail::require_non_negative(c_d_path, "LocalPlannerParams.c_d_path");
  detail::require_non_negative(c_speed, "LocalPlannerParams.c_speed");
}

LocalPlanner::LocalPlanner(const OccupancyMapParams& footprint, const LocalPlannerParams& params)
    : params_(params) {
  footprint.validate();
  params_.validate();
  // Nine circles, one per cell of a 3 x 3 division of the footprint rectangle, each through its
  // cell's corners: their union covers the rectangle and bulges out by at most 0.05 m. Two more
  // circles about P decide most poses with one look-up: the circumscribed one (all clear) and
  // the inscribed one (certainly touching).
  const double hx = footprint.footprint_half_x, hy = footprint.footprint_half_y;
  int k = 0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) circles_[k++] = {i * 2.0 * hx / 3.0, j * 2.0 * hy / 3.0};
  circle_radius_ = std::hypot(hx / 3.0, hy / 3.0);
  outer_radius_ = std::hypot(hx, hy);
  inner_radius_ = std::min(hx, hy);
}

bool LocalPlanner::collides(const OccupancyMap& map, double x, double y, double yaw) const {
  return collides_at(map, x, y, std::cos(yaw), std::sin(yaw));
}

bool LocalPlanner::collides_at(const OccupancyMap& map, double x, double y, double c, double s) const {
  const double margin = params_.safety_margin;
  const double around = map.clearance(x, y);
  if (around >= outer_radius_ + margin) return false;
  if (around < inner_radius_ + margin) return true;
  const double needed = circle_radius_ + margin;
  for (const Vec2& p : circles_)
    if (map.clearance(x + c * p.x - s * p.y, y + s * p.x + c * p.y) < needed) return true;
  return false;
}

namespace {
// Poses every dt along the arc (v, w) from the origin heading +x, heading kept as (cos, sin)
// and advanced by a rotation: one sine and cosine per arc instead of two per pose.
class ArcWalker {
 public:
  ArcWalker(double v, double w, double dt) : v_(v), w_(w), dt_(dt), c_(std::cos(w * dt)), s_(std::sin(w * dt)) {}
  void next() {
    const double c = cos_ * c_ - sin_ * s_;
    sin_ = sin_ * c_ + cos_ * s_;
    cos_ = c;
    t_ += dt_;
    const double yaw = w_ * t_;
    if (std::abs(yaw) < 1e-6) {
      x_ = v_ * t_ * (1.0 - yaw * yaw / 6.0);
      y_ = 0.5 * v_ * t_ * yaw;
    } else {  // (1 - cos) as sin^2 / (1 + cos) while cos > 0: no cancellation
      x_ = v_ * sin_ / w_;
      y_ = v_ * (cos_ > 0.0 ? sin_ * sin_ / (1.0 + cos_) : 1.0 - cos_) / w_;
    }
  }
  double x() const { return x_; }
  double y() const { return y_; }
  double cos() const { return cos_; }
  double sin() const { return sin_; }
  double t() const { return t_; }

 private:
  double v_, w_, dt_, c_, s_;
  double cos_ = 1.0, sin_ = 0.0, t_ = 0.0, x_ = 0.0, y_ = 0.0;
};
}  // namespace

double LocalPlanner::time_free(const OccupancyMap& map, double v, double w) const {
  const int steps = static_cast<int>(std::ceil(params_.horizon / params_.sim_dt - 1e-9));
  ArcWalker arc(v, w, params_.sim_dt);
  for (int k = 1; k <= steps; ++k) {
    arc.next();
    if (collides_at(map, arc.x(), arc.y(), arc.cos(), arc.sin())) return (k - 1) * params_.sim_dt;
  }
  return steps * params_.sim_dt;
}

double LocalPlanner::free_distance(const OccupancyMap& map, double curvature, double reach) const {
  // Along the arc in steps of a quarter cell: fine enough that the speed derived from it is smooth.
  const double step = 0.25 * map.params().resolution;
  ArcWalker arc(1.0, curvature, step);
  for (double travelled = 0.0; travelled < reach;) {
    arc.next();
    if (collides_at(map, arc.x(), arc.y(), arc.cos(), arc.sin())) return travelled;
    travelled += step;
  }
  return reach;
}

double distance_to_arc(double x, double y, double curvature, double length) {
  if (std::abs(curvature) * length < 1e-9) {  // a segment from P along +x
    const double u = std::clamp(x, 0.0, length);
    return std::hypot(x - u, y);
  }
  const double r = 1.0 / std::abs(curvature);
  const double side = curvature > 0.0 ? 1.0 : -1.0;
  const double cy = side * r;  // centre (0, cy)
  // Angular span from the start (P - centre = (0, -cy)) to the end, in the travel direction;
  // the sector test uses cross products (the span is at most pi: gamma <= pi/2).
  const double span = std::abs(curvature) * length;
  const double sx = 0.0, sy = -cy;                                     // start vector
  const double ex = r * std::sin(span), ey = -cy * std::cos(span);     // end vector
  const double px = x, py = y - cy;
  const double cross_start = side * (sx * py - sy * px);
  const double cross_end = side * (px * ey - py * ex);
  if (cross_start >= 0.0 && cross_end >= 0.0) return std::abs(std::hypot(px, py) - r);
  return std::min(std::hypot(x, y), std::hypot(px - ex, py - ey));
}

Plan LocalPlanner::plan(const OccupancyMap& map, const Twist& current, const Twist& user,
                        const PushGoal& goal) const {
  const LocalPlannerParams& p = params_;
  Plan best;
  best.cost = std::numeric_limits<double>::infinity();
  const double v_user = std::max(0.0, user.vx);
  // The dynamic window, never faster than the user pushes.
  const double v_lo = std::min(std::max(0.0, current.vx - p.accel * p.window_time), v_user);
  const double v_hi = std::min(current.vx + p.accel * p.window_time, v_user);
  double w_lo = std::max(user.wz - p.w_correction, current.wz - p.yaw_accel * p.window_time);
  double w_hi = std::min(user.wz + p.w_correction, current.wz + p.yaw_accel * p.window_time);
  if (w_lo > w_hi) w_lo = w_hi = std::clamp(user.wz, current.wz - p.yaw_accel * p.window_time,
                                            current.wz + p.yaw_accel * p.window_time);
  const int steps = static_cast<int>(std::ceil(p.horizon / p.sim_dt - 1e-9));
  for (int i = 0; i < p.v_samples; ++i) {
    const double v = v_lo + (v_hi - v_lo) * i / (p.v_samples - 1);
    const double w_limit = v / p.min_turn_radius;  // Mode 1: the ICR stays on the lateral axis, far enough
    for (int j = 0; j < p.w_samples; ++j) {
      const double w_sample = p.w_samples == 1 ? 0.5 * (w_lo + w_hi) : w_lo + (w_hi - w_lo) * j / (p.w_samples - 1);
      const double w = std::clamp(w_sample, -w_limit, w_limit);
      ++best.evaluated;
      // Roll out: a collision before time_to_collision rejects the arc at once; otherwise the
      // first collision (if any) bounds the speed by the braking distance, and the poses score it.
      double path_sum = 0.0, t_free = -1.0;
      bool rejected = false;
      ArcWalker arc(v, w, p.sim_dt);
      for (int k = 1; k <= steps; ++k) {
        arc.next();
        if (t_free < 0.0 && v > 0.0 && collides_at(map, arc.x(), arc.y(), arc.cos(), arc.sin())) {
          t_free = (k - 1) * p.sim_dt;
          if (t_free < p.time_to_collision || v * v > 2.0 * p.accel * v * t_free) {
            rejected = true;
            break;
          }
        }
        path_sum += distance_to_arc(arc.x(), arc.y(), goal.curvature, goal.arc_length);
      }
      if (rejected) continue;
      if (t_free < 0.0) t_free = steps * p.sim_dt;
      ++best.admissible;
      const Vec2 end{arc.x(), arc.y()};
      const double d_goal = std::hypot(end.x - goal.point.x, end.y - goal.point.y);
      // Eq. 4.22, plus a tie-break the thesis does not need to state: among arcs that score
      // alike (at low speed they all end near P), the one closest to the user's own rotation, so
      // that the wheels are not swung from one extreme curvature to the other.
      const double cost = p.c_d_goal * d_goal + p.c_d_path * path_sum / steps + p.c_speed / (v + 1.0) +
                          kTieBreak * std::abs(w - user.wz);
      if (cost < best.cost) {
        best.cost = cost;
        best.twist = {v, 0.0, w};
        best.time_free = t_free;
        best.found = true;
      }
    }
  }
  if (!best.found) {
    best.twist = {};
    return best;
  }
  // The sampled speeds are a grid; along the chosen curvature, take the fastest speed in the
  // window that keeps the time to collision and the braking distance (continuous, so that the
  // approach to an obstacle is a smooth slowdown rather than a staircase).
  if (best.twist.vx > 0.0) {
    const double curvature = best.twist.wz / best.twist.vx;
    const double reach = v_hi * p.horizon;
    const double d_free = free_distance(map, curvature, reach);
    double v = v_hi;
    if (d_free < reach) v = std::min(v, std::min(d_free / std::max(p.time_to_collision, 1e-9),
                                                 std::sqrt(2.0 * p.accel * d_free)));
    v = std::max(v, best.twist.vx);  // never below the admissible sample
    best.limited = v < v_hi - 1e-9;
    best.twist = {v, 0.0, curvature * v};
  }
  return best;
}

}  // namespace forceguide
