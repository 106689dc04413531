#include "forceguide/geometry.hpp"

#include <cmath>
#include <string>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

void Geometry::validate() const {
  detail::require_positive(wheel_radius, "Geometry.wheel_radius");
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = wheels[i];
    const std::string name = "Geometry.wheels[" + std::to_string(i) + "].";
    detail::require_finite(w.axis.x, name + "axis.x");
    detail::require_finite(w.axis.y, name + "axis.y");
    detail::require_positive(w.arm, name + "arm");
    if (w.arm_side != 1.0 && w.arm_side != -1.0) detail::fail(name + "arm_side", "+1 or -1", w.arm_side);
    detail::require_finite(w.steer_min, name + "steer_min");
    detail::require_finite(w.steer_max, name + "steer_max");
    // A range of at least pi is what lets every rolling direction be reached (beta or beta+pi).
    if (!(w.steer_max - w.steer_min >= kPi - 1e-9))
      detail::fail(name + "steer_max", "at least pi above steer_min", w.steer_max);
    if (w.steer_min < -2.0 * kPi || w.steer_max > 2.0 * kPi)
      detail::fail(name + "steer_min/steer_max", "within [-2 pi, 2 pi]", w.steer_min);
    if (std::hypot(w.axis.x, w.axis.y) > 10.0) detail::fail(name + "axis", "within 10 m of P", std::hypot(w.axis.x, w.axis.y));
    for (std::size_t j = 0; j < i; ++j) {  // four distinct wheels, not overlapping
      const double apart = std::hypot(w.axis.x - wheels[j].axis.x, w.axis.y - wheels[j].axis.y);
      if (!(apart >= 2.0 * wheel_radius))
        detail::fail(name + "axis", "at least two wheel radii from every other wheel's axis", apart);
    }
  }
}

Geometry square_geometry(double l_diag, const WheelArray& alpha, double arm, double wheel_radius,
                         double steer_min, double steer_max) {
  Geometry g;
  g.wheel_radius = wheel_radius;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    WheelGeometry& w = g.wheels[i];
    w.axis = {l_diag * std::cos(alpha[i]), l_diag * std::sin(alpha[i])};
    w.arm = arm;
    w.arm_side = w.axis.y >= 0.0 ? 1.0 : -1.0;  // contacts outboard, clear of the chassis
    w.steer_min = steer_min;
    w.steer_max = steer_max;
  }
  return g;
}

Geometry azimut3_geometry() {
  const WheelArray alpha{kPi / 4.0, 3.0 * kPi / 4.0, 5.0 * kPi / 4.0, 7.0 * kPi / 4.0};
  // L_arm = 0.0903 m: the printed 0.903 m is 3.6 times L_diag, which no AZIMUT wheel could be.
  return square_geometry(0.2501, alpha, 0.0903, 0.08, -kPi / 2.0, kPi / 2.0);
}

Vec2 contact_point(const WheelGeometry& wheel, double beta) {
  return contact_point(wheel, std::cos(beta), std::sin(beta));
}

}  // namespace forceguide
