#include "forceguide/shared_control.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void SharedControlParams::validate() const {
  detail::require_positive(scan_timeout, "SharedControlParams.scan_timeout");
  detail::require_positive(planner_period, "SharedControlParams.planner_period");
  detail::require_non_negative(unseen_speed, "SharedControlParams.unseen_speed");
  detail::require_non_negative(unseen_yaw_rate, "SharedControlParams.unseen_yaw_rate");
  detail::require_non_negative(min_speed, "SharedControlParams.min_speed");
}

SharedControl::SharedControl(const Geometry& geometry, const OccupancyMapParams& map,
                             const LocalPlannerParams& planner, const SharedControlParams& params)
    : params_(params), planner_(geometry, map, planner) {
  params_.validate();
}

void SharedControl::reset() {
  state_ = {};
  planner_.reset();
}

namespace {
double limit(double value, double bound, std::uint32_t& flags) {
  if (std::abs(value) <= bound) return value;
  flags |= kSharedLimited;
  return std::copysign(bound, value);
}
}  // namespace

Twist SharedControl::forward(const Twist& user, const PushGoal& goal, const OccupancyMap& map, double dt) {
  // Re-plan every planner_period and at every new scan (a rejected one blocks at once); in
  // between hold the plan, but never faster than the user.
  state_.since_plan += dt;
  if (!state_.has_plan || state_.since_plan >= params_.planner_period || map.scan_count() != state_.planned_scan) {
    state_.out.plan = planner_.plan(map, state_.executing, user, goal);
    state_.since_plan = 0.0;
    state_.has_plan = true;
    state_.planned_scan = map.scan_count();
  }
  state_.out.flags |= kSharedPlanner;
  Twist twist = state_.out.plan.twist;
  // Blocked: no admissible arc, or obstacles hold the speed below min_speed (a gentle push that
  // is itself slower than min_speed is not a block: the platform is just starting).
  if (!state_.out.plan.found || (state_.out.plan.limited && twist.vx < params_.min_speed)) {
    state_.out.flags |= kSharedBlocked | kSharedLimited;  // stopped below the user's twist
    return {};
  }
  if (twist.vx > user.vx) {  // the user slowed since the plan: follow them down
    const double scale = std::max(0.0, user.vx) / twist.vx;
    twist.vx *= scale;
    twist.wz *= scale;
  }
  if (twist.vx < user.vx - 1e-9 || std::abs(twist.wz - user.wz) > 1e-9) state_.out.flags |= kSharedLimited;
  return twist;
}

Twist SharedControl::checked_user(Mode mode, const Twist& user, const OccupancyMap& map) {
  const LocalPlannerParams& p = planner_.params();
  Twist twist = user;
  if (mode == Mode::kForward && twist.vx < 0.0) {  // backward: toward what the laser cannot see
    twist.vx = limit(twist.vx, params_.unseen_speed, state_.out.flags);
    twist.wz = limit(twist.wz, std::abs(twist.vx) / p.min_turn_radius, state_.out.flags);
  }
  if (mode == Mode::kRotation)  // in place, the rear corners sweep unseen space
    twist.wz = limit(twist.wz, params_.unseen_yaw_rate, state_.out.flags);
  // Time-to-collision scaling along the motion: what is seen or remembered slows it smoothly.
  const double t_free = planner_.time_free(map, twist);
  if (t_free < p.horizon && t_free < p.time_to_collision) {
    const double scale = t_free / p.time_to_collision;
    twist = {twist.vx * scale, twist.vy * scale, twist.wz * scale};
    state_.out.flags |= kSharedLimited;
    if (norm(twist.vx, twist.vy) < params_.min_speed && std::abs(twist.wz) < params_.min_speed) {
      twist = {};
      state_.out.flags |= kSharedBlocked;
    }
  }
  return twist;
}

const SharedControlOutput& SharedControl::step(Mode mode, const Twist& user, const PushGoal& goal,
                                               const OccupancyMap& map, double scan_age, double dt) {
  state_.out.flags = kSharedNone;
  if (!params_.enabled) {
    state_.out.twist = user;
    state_.executing = user;
    return state_.out;
  }
  Twist twist;
  if (!(scan_age <= params_.scan_timeout)) {
    // No recent scan: nothing ahead can be proven free. Only a slow retreat remains.
    state_.out.flags |= kSharedStaleScan;
    twist = {mode == Mode::kForward ? std::clamp(user.vx, -params_.unseen_speed, 0.0) : 0.0, 0.0, 0.0};
    if (twist.vx != user.vx || user.vy != 0.0 || user.wz != 0.0) state_.out.flags |= kSharedLimited;
    state_.has_plan = false;
  } else if (mode == Mode::kForward && user.vx > 0.0) {
    twist = forward(user, goal, map, dt);
  } else {
    twist = checked_user(mode, user, map);
    state_.has_plan = false;
  }
  state_.out.twist = twist;
  state_.executing = twist;
  return state_.out;
}

}  // namespace forceguide
