#include "forceguide/push_intent.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kHalfPi = 1.5707963267948966;
constexpr double kPi = 3.14159265358979323846;

// |arc length| from P to a goal at distance rho and bearing gamma on the arc tangent to x:
// the chord-tangent angle is half the central angle, so the arc is rho * gamma / sin(gamma).
double arc_length_to(double rho, double gamma) {
  const double ratio = std::abs(gamma) < 1e-8 ? 1.0 : gamma / std::sin(gamma);
  return std::abs(rho) * ratio;
}
}  // namespace

void PushIntentParams::validate() const {
  // > 0, as Python's schema says: a zero or negative gain points the goal away from the push
  detail::require_positive(c_rho_g, "PushIntentParams.c_rho_g");
  detail::require_positive(c_gamma_g, "PushIntentParams.c_gamma_g");
  detail::require_non_negative(t_deadband, "PushIntentParams.t_deadband");
  detail::require_positive(rho_max, "PushIntentParams.rho_max");
  if (!(gamma_max > 0.0 && gamma_max <= kHalfPi + 1e-12))
    detail::fail("PushIntentParams.gamma_max", "in (0, pi/2]", gamma_max);
  detail::require_positive(path_spacing, "PushIntentParams.path_spacing");
  detail::require_non_negative(turn_torque, "PushIntentParams.turn_torque");
  detail::require_non_negative(deliberate_time, "PushIntentParams.deliberate_time");
  detail::require_positive(turn_time_constant, "PushIntentParams.turn_time_constant");
  detail::require_non_negative(reanchor_after, "PushIntentParams.reanchor_after");
  detail::require_non_negative(min_push_rho, "PushIntentParams.min_push_rho");
  detail::require_non_negative(reach_time_constant, "PushIntentParams.reach_time_constant");
  const double longest = arc_length_to(rho_max, gamma_max);
  if (std::ceil(longest / path_spacing) > static_cast<double>(kMaxPathPoints))
    detail::fail("PushIntentParams.path_spacing",
                 "large enough for the longest arc (rho_max, gamma_max) to fit in 128 points",
                 path_spacing);
}

PushIntent::PushIntent(const PushIntentParams& params) : params_(params) { params_.validate(); }

void PushIntent::reset() { state_ = {}; }

void PushIntent::step(const Wrench& wrench, std::uint32_t observable, const Pose& pose, bool forward,
                      double dt, PushGoal& out) {
  const PushIntentParams& p = params_;
  // An unobservable component is unknown: it pushes no goal anywhere (issue 11).
  const Wrench seen{(observable & 1u) ? wrench.fx : 0.0, (observable & 2u) ? wrench.fy : 0.0,
                    (observable & 4u) ? wrench.tz : 0.0};
  thesis_goal(seen, out);  // eqs. 4.20-4.21; the thesis's arc only where it is the answer
  const bool pushed = out.rho > p.min_push_rho;
  state_.idle = pushed ? 0.0 : state_.idle + dt;
  state_.deliberate = (std::abs(seen.tz) > p.turn_torque) ? state_.deliberate + dt : 0.0;
  const bool turning = state_.deliberate >= p.deliberate_time;
  if (!p.world_anchored || !forward || state_.idle > p.reanchor_after) {
    state_.active = false;
    thesis_path(out);
    return;
  }
  if (!pushed && !state_.active) {
    thesis_path(out);
    return;
  }
  const double rho = std::max(0.0, out.rho);
  if (!state_.active) {  // a new push: the intent is where the robot heads, from where it is
    state_.active = true;
    state_.origin = {pose.x, pose.y};
    set_heading(pose.yaw);
    state_.reach = rho;
  } else {
    const double tau = p.reach_time_constant;
    state_.reach = tau > 0.0 ? lag_toward(state_.reach, rho, reach_gain_(tau, dt)) : rho;
  }
  if (turning && out.gamma != 0.0) {
    // A deliberate torque turns the line about the robot's projection on it.
    const double c = state_.heading_cos, s = state_.heading_sin;
    const double along = (pose.x - state_.origin.x) * c + (pose.y - state_.origin.y) * s;
    state_.origin = {state_.origin.x + along * c, state_.origin.y + along * s};
    set_heading(wrap_angle(state_.heading + out.gamma * dt / p.turn_time_constant));
  }
  world_goal(pose, state_.reach, turning ? out.gamma : 0.0, out);
}

void PushIntent::set_heading(double heading) {
  state_.heading = heading;
  state_.heading_cos = std::cos(heading);
  state_.heading_sin = std::sin(heading);
}

void PushIntent::world_goal(const Pose& pose, double rho, double gamma, PushGoal& out) const {
  const PushIntentParams& p = params_;
  const double c = state_.heading_cos, s = state_.heading_sin;
  // The robot's projection on the intent line, then the goal rho_g ahead of it, turned by
  // gamma_g from the line's heading (eq. 4.21 relative to the intent, not to the robot).
  const double along = (pose.x - state_.origin.x) * c + (pose.y - state_.origin.y) * s;
  const Vec2 anchor{state_.origin.x + along * c, state_.origin.y + along * s};
  const Vec2 bearing = gamma == 0.0 ? Vec2{c, s} : Vec2{std::cos(state_.heading + gamma), std::sin(state_.heading + gamma)};
  const Vec2 goal{anchor.x + rho * bearing.x, anchor.y + rho * bearing.y};
  out.active = true;
  out.anchor_world = anchor;
  out.goal_world = goal;
  out.heading = state_.heading;
  // Into the robot frame, for the planner.
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  auto to_robot = [&](const Vec2& w) {
    const double dx = w.x - pose.x, dy = w.y - pose.y;
    return Vec2{cy * dx + sy * dy, -sy * dx + cy * dy};
  };
  out.point = to_robot(goal);
  out.rho = norm(out.point.x, out.point.y);
  out.gamma = out.rho > 0.0 ? std::atan2(out.point.y, out.point.x) : 0.0;
  // The path: the segment from the anchor to the goal, every path_spacing.
  const Vec2 start = to_robot(anchor);
  const double length = norm(out.point.x - start.x, out.point.y - start.y);
  const auto count = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(length / p.path_spacing - 1e-9)) + 1, 1, kMaxPathPoints);
  const double fraction = count == 1 ? 0.0 : 1.0 / static_cast<double>(count - 1);
  const double dx = out.point.x - start.x, dy = out.point.y - start.y;
  for (std::size_t j = 0; j + 1 < count; ++j) {
    const double f = static_cast<double>(j) * fraction;
    out.path[j] = {start.x + f * dx, start.y + f * dy};
  }
  out.path[count - 1] = {start.x + dx, start.y + dy};  // f = 1: ends on the goal exactly
  out.path_size = count;
}

Vec2 arc_point(double curvature, double s) {
  const double phi = curvature * s;
  if (std::abs(phi) < 1e-6) {  // series of sin(phi)/k and (1 - cos(phi))/k
    return {s * (1.0 - phi * phi / 6.0), 0.5 * phi * s * (1.0 - phi * phi / 12.0)};
  }
  const double half_sine = std::sin(0.5 * phi);  // 1 - cos(phi) = 2 sin^2(phi/2), without cancellation
  return {std::sin(phi) / curvature, 2.0 * half_sine * half_sine / curvature};
}

void PushIntent::compute(const Wrench& wrench, PushGoal& out) const {
  thesis_goal(wrench, out);
  thesis_path(out);
}

void PushIntent::thesis_goal(const Wrench& wrench, PushGoal& out) const {
  const PushIntentParams& p = params_;
  out.active = false;
  out.rho = std::clamp(p.c_rho_g * wrench.fx, -p.rho_max, p.rho_max);            // eq. 4.20
  const double intent = std::copysign(std::max(0.0, std::abs(wrench.tz) - p.t_deadband), wrench.tz);
  out.gamma = std::clamp(p.c_gamma_g * intent, -p.gamma_max, p.gamma_max);       // eq. 4.21
  out.point = {out.rho * std::cos(out.gamma), out.rho * std::sin(out.gamma)};
  // The circle through P tangent to the heading and through g (the ICR on the lateral axis,
  // reachable in Mode 1): centre (0, 1/k) with k = 2 sin(gamma) / rho.
  out.curvature = out.rho == 0.0 ? 0.0 : 2.0 * std::sin(out.gamma) / out.rho;
  out.arc_length = arc_length_to(out.rho, out.gamma);
  out.path_size = 0;
}

void PushIntent::thesis_path(PushGoal& out) const {
  const PushIntentParams& p = params_;
  // A goal closer than a hair of the spacing (round-off of a zero force) has no path.
  if (out.arc_length < 1e-9 * p.path_spacing) return;
  const double step = out.rho < 0.0 ? -p.path_spacing : p.path_spacing;
  const auto count = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(out.arc_length / p.path_spacing - 1e-9)), 1, kMaxPathPoints);
  fill_arc(out.curvature, step, count, out.path.data());
  out.path_size = count;
  out.path[count - 1] = out.point;  // the goal itself, exactly (the last step may be shorter)
}

void fill_arc(double curvature, double step, std::size_t count, Vec2* points) {
  const double dphi = curvature * step;
  if (std::abs(dphi * static_cast<double>(count)) < 1e-3) {  // nearly straight: the series is exact enough
    for (std::size_t j = 1; j <= count; ++j) points[j - 1] = arc_point(curvature, step * static_cast<double>(j));
    return;
  }
  // Rotate (cos phi, sin phi) by dphi at each point: one sine and cosine for the whole path.
  const double c = std::cos(dphi), s = std::sin(dphi);
  double cos_phi = 1.0, sin_phi = 0.0;
  for (std::size_t j = 1; j <= count; ++j) {
    const double next_cos = cos_phi * c - sin_phi * s;
    sin_phi = sin_phi * c + cos_phi * s;
    cos_phi = next_cos;
    // 1 - cos(phi) = sin^2(phi) / (1 + cos(phi)) avoids the cancellation for small phi.
    const double versine = cos_phi > 0.0 ? sin_phi * sin_phi / (1.0 + cos_phi) : 1.0 - cos_phi;
    points[j - 1] = {sin_phi / curvature, versine / curvature};
  }
}

}  // namespace forceguide
