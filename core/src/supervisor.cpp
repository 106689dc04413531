#include "forceguide/supervisor.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void SupervisorParams::validate() const {
  detail::require_positive(mode1_min_turn_radius, "SupervisorParams.mode1_min_turn_radius");
  detail::require_positive(mode2_min_turn_radius, "SupervisorParams.mode2_min_turn_radius");
  detail::require_positive(zero_speed, "SupervisorParams.zero_speed");
}

namespace {
std::size_t mode_index(Mode mode) { return static_cast<std::size_t>(mode) - 1; }

// The rolling direction of each wheel for a mode's nominal motion, in its steering range.
WheelArray default_orientation(const Geometry& geometry, Mode mode) {
  WheelArray steer{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry.wheels[i];
    double direction = 0.0;  // Mode 1: parallel to x
    if (mode == Mode::kLateral) direction = std::atan2(1.0, 0.0);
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
  for (Mode mode : {Mode::kForward, Mode::kLateral, Mode::kRotation})
    default_steer_[mode_index(mode)] = default_orientation(geometry, mode);
}

Twist Supervisor::constrain(Mode mode, const Twist& twist) const {
  Twist out;
  switch (mode) {
    case Mode::kForward: {  // ICR on the lateral axis, |y_icr| = |vx / wz| >= R1
      const double limit = std::abs(twist.vx) / params_.mode1_min_turn_radius;
      out = {twist.vx, 0.0, std::clamp(twist.wz, -limit, limit)};
      break;
    }
    case Mode::kLateral: {  // ICR on the longitudinal axis, |x_icr| = |vy / wz| >= R2
      const double limit = std::abs(twist.vy) / params_.mode2_min_turn_radius;
      out = {0.0, twist.vy, std::clamp(twist.wz, -limit, limit)};
      break;
    }
    case Mode::kRotation:  // ICR at the centre P
      out = {0.0, 0.0, twist.wz};
      break;
  }
  return out;
}

bool Supervisor::is_zero(const Twist& twist) const {
  return std::hypot(twist.vx, twist.vy) < params_.zero_speed && std::abs(twist.wz) < params_.zero_speed;
}

const WheelArray& Supervisor::default_steer(Mode mode) const { return default_steer_[mode_index(mode)]; }

}  // namespace forceguide
