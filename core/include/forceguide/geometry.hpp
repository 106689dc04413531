// Geometry of the platform, shared by the estimator, the kinematics and the simulator model,
// so that they can never disagree.
#pragma once

#include <array>
#include <cmath>

#include "forceguide/types.hpp"

namespace forceguide {

/// One AZIMUT wheel. Its steering axis A_i is fixed on the chassis; its ground contact B_i is
/// offset from A_i by `arm` along the wheel axle, on the side `arm_side` (+1: to the left of the
/// rolling direction, -1: to the right). With a [-90, 90] deg range, +1 for the left wheels and
/// -1 for the right ones keeps every contact outboard of its axis, clear of the chassis.
struct WheelGeometry {
  Vec2 axis{};             ///< A_i in the robot frame [m].
  double arm = 0.0;        ///< L_arm, |A_i B_i| [m] (> 0).
  double arm_side = 1.0;   ///< +1 or -1, see above.
  double steer_min = 0.0;  ///< lower steering limit [rad].
  double steer_max = 0.0;  ///< upper steering limit [rad]; steer_max - steer_min >= pi.
};

struct Geometry {
  std::array<WheelGeometry, kNumWheels> wheels{};
  double wheel_radius = 0.0;  ///< [m] (> 0).

  /// Throws std::invalid_argument naming the first invalid field.
  void validate() const;
};

/// The AZIMUT-3 of the thesis: A_i on a square at L_diag = 0.2501 m (table 4.2), alpha_i =
/// 45, 135, 225, 315 deg, L_arm = 0.0903 m (the printed 0.903 m is a slipped decimal point: see
/// docs/physics.md), wheel radius 0.08 m, steering range [-90, 90] deg.
Geometry azimut3_geometry();

/// Geometry with axes at l_diag*(cos alpha_i, sin alpha_i) and one arm length for all wheels.
Geometry square_geometry(double l_diag, const WheelArray& alpha, double arm, double wheel_radius,
                         double steer_min, double steer_max);

/// Unit rolling direction u(beta) = (cos beta, sin beta).
inline Vec2 rolling_direction(double beta) { return {std::cos(beta), std::sin(beta)}; }
/// Ground contact B_i for a steering angle beta.
Vec2 contact_point(const WheelGeometry& wheel, double beta);
/// The same for a steering angle given by its cosine and sine (computed once per tick).
inline Vec2 contact_point(const WheelGeometry& wheel, double cos_beta, double sin_beta) {
  const double offset = wheel.arm_side * wheel.arm;  // along the axle n = (-sin b, cos b)
  return {wheel.axis.x - offset * sin_beta, wheel.axis.y + offset * cos_beta};
}

}  // namespace forceguide
