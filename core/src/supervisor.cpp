#include "forceguide/supervisor.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void SupervisorParams::validate() const {
  detail::require_positive(mode1_min_turn_radius, "SupervisorParams.mode1_min_turn_radius");
  detail::require_positive(mode2_min_turn_radius, "SupervisorParams.mode2_min_turn_radius");
  detail::require_positive(zero_speed, "SupervisorParams.zero_speed");
  if (!(mode2_margin >= 0.0 && mode2_margin < 3.14159265358979323846 / 12.0))
    detail::fail("SupervisorParams.mode2_margin", "in [0, 15 deg)", mode2_margin);
}

namespace {
std::size_t mode_index(Mode mode) { return static_cast<std::size_t>(mode) - 1; }

// The rolling direction of each wheel for a mode's nominal motion, in its steering range.
WheelArray default_orientation(const Geometry& geometry, Mode mode, double lateral) {
  WheelArray steer{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry.wheels[i];
    double direction = 0.0;  // Mode 1: parallel to x
    if (mode == Mode::kLateral) direction = lateral;
    if (mode == Mode::kRotation) direction = std::atan2(wheel.axis.x, -wheel.axis.y);  // tangent
    bool flipped = false;
    steer[i] = limit_steer(wheel, direction, 0.0, flipped);
  }
  return steer;
}
}  // namespace

Supervisor::Supervisor(const Geometry& geometry, const SupervisorParams& params) : params_(params) {
  geometry.validate();
  params_.validate();
  const double lateral = 1.5707963267948966 - params_.mode2_margin;
  lateral_axis_ = {std::cos(lateral), std::sin(lateral)};
  for (Mode mode : {Mode::kForward, Mode::kLateral, Mode::kRotation})
    default_steer_[mode_index(mode)] = default_orientation(geometry, mode, lateral);
  // The homogeneous ICR (-vy, vx, wz L) of each rest motion, normalised.
  rest_icr_[mode_index(Mode::kForward)] = {0.0, 1.0, 0.0, 0.0};
  rest_icr_[mode_index(Mode::kLateral)] = {-lateral_axis_.y, lateral_axis_.x, 0.0, 0.0};
  rest_icr_[mode_index(Mode::kRotation)] = {0.0, 0.0, 1.0, 0.0};
}

Twist Supervisor::constrain(Mode mode, const Twist& twist) const {
  Twist out;
  switch (mode) {
    case Mode::kForward: {  // ICR on the lateral axis, |y_icr| = |vx / wz| >= R1
      const double limit = std::abs(twist.vx) / params_.mode1_min_turn_radius;
      out = {twist.vx, 0.0, std::clamp(twist.wz, -limit, limit)};
      break;
    }
    case Mode::kLateral: {  // ICR on the line through P across Mode 2's axis, at >= R2
      const double speed = twist.vx * lateral_axis_.x + twist.vy * lateral_axis_.y;
      const double limit = std::abs(speed) / params_.mode2_min_turn_radius;
      out = {speed * lateral_axis_.x, speed * lateral_axis_.y, std::clamp(twist.wz, -limit, limit)};
      break;
    }
    case Mode::kRotation:  // ICR at the centre P
      out = {0.0, 0.0, twist.wz};
      break;
  }
  return out;
}

bool Supervisor::is_zero(const Twist& twist) const {
  return norm(twist.vx, twist.vy) < params_.zero_speed && std::abs(twist.wz) < params_.zero_speed;
}

const WheelArray& Supervisor::default_steer(Mode mode) const { return default_steer_[mode_index(mode)]; }

const Icr& Supervisor::rest_icr(Mode mode) const { return rest_icr_[mode_index(mode)]; }

}  // namespace forceguide
