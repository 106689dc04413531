// Kinematics (the thesis's twist_to_icr node and motion control, after Clavien et al. 2010):
// twist -> ICR on the unit sphere -> steering angle and wheel speed of each AZIMUT wheel, and
// back from measured wheel states to a twist (odometry).
#pragma once

#include "forceguide/geometry.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

/// The ICR as a point of the unit sphere: the homogeneous ICR (-vy, vx, wz * length_scale)
/// normalised, with the twist's magnitude `eta` beside it. A pure translation is a point of the
/// equator (z = 0) instead of a point at infinity, so no twist is singular.
struct Icr {
  double x = 0.0, y = 0.0, z = 1.0;  ///< unit vector; (0, 0, 1) is the centre P.
  double eta = 0.0;                  ///< |(vx, vy, wz * length_scale)| [m/s].

  /// The planar ICR (x, y) * length_scale / z; false for a translation (z ~ 0).
  bool planar(double length_scale, Vec2& out) const;
};

struct KinematicsParams {
  double icr_length_scale = 0.2501;  ///< makes wz commensurable with vx, vy on the sphere [m].
  double min_contact_speed = 1e-6;   ///< below this a wheel keeps its angle [m/s].

  void validate() const;
};

Icr icr_from_twist(const Twist& twist, double length_scale);
Twist twist_from_icr(const Icr& icr, double length_scale);

/// The steering angle equivalent to `beta` (beta or beta +- pi) inside [steer_min, steer_max]
/// that is closest to `current`; `flipped` tells whether the wheel speed changes sign.
double limit_steer(const WheelGeometry& wheel, double beta, double current, bool& flipped);

/// Signed smallest difference a - b, wrapped to [-pi, pi].
double angle_difference(double a, double b);

class Kinematics {
 public:
  Kinematics(const Geometry& geometry, const KinematicsParams& params);

  /// Wheel set points realising `twist`. The axle of wheel i must pass through the ICR; since
  /// the contact offset lies along the axle, its direction is that of the velocity of A_i and
  /// its speed that of B_i. Where a wheel's direction is undefined (zero twist, ICR on A_i) it
  /// keeps `current_steer`.
  WheelCommand to_wheels(const Twist& twist, const WheelArray& current_steer) const;
  WheelCommand to_wheels(const Icr& icr, const WheelArray& current_steer) const;

  /// Least-squares twist from measured steering angles and wheel speeds: each wheel gives its
  /// rolling speed and a no-side-slip condition at its contact B_i (8 equations, 3 unknowns).
  Twist to_twist(const WheelArray& steer_angle, const WheelArray& wheel_speed) const;
  /// The same from the angles' cosines and sines (a caller that needs them too computes them once).
  Twist to_twist(const WheelArray& cos_steer, const WheelArray& sin_steer, const WheelArray& wheel_speed) const;

  const Geometry& geometry() const { return geometry_; }
  const KinematicsParams& params() const { return params_; }

 private:
  Geometry geometry_;
  KinematicsParams params_;
};

}  // namespace forceguide
