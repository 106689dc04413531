// Shared plain types of the forceguide core.
//
// Frame convention (ROS REP-103): origin P at the chassis centre, x forward, y left, z up.
// The thesis writes forces with y forward and x to the right (its F'_APPy drives V_x); the
// mapping into REP-103 is made once, in wrench_estimator.cpp (thesis F'_APPy = fx,
// F'_APPx = -fy), and derived in docs/physics.md.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace forceguide {

/// An angle wrapped to [-pi, pi] (std::remainder's result), at the cost of a comparison when it
/// is already there -- the common case, and std::remainder is slow on the control step's path.
inline double wrap_angle(double a) {
  constexpr double kTwoPi = 6.283185307179586476925;
  if (a >= -kTwoPi / 2 && a <= kTwoPi / 2) return a;
  return std::remainder(a, kTwoPi);
}

/// Euclidean norms of bounded physical quantities on the control step. libm's hypot guards
/// against overflow at ~15 times the cost; here every argument is a checked reading or a
/// bounded model value, and an overflow would give +inf, which every caller reads as "large".
inline double norm(double x, double y) { return std::sqrt(x * x + y * y); }
inline double norm(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

/// Number of steerable wheels on AZIMUT-3. Every array of four follows the documented order:
/// 0 front-left, 1 rear-left, 2 rear-right, 3 front-right.
inline constexpr std::size_t kNumWheels = 4;

using WheelArray = std::array<double, kNumWheels>;

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

/// Pose of P in the odometry frame: position [m] and heading [rad].
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/// Planar twist of the chassis at P, in the robot frame [m/s, m/s, rad/s].
struct Twist {
  double vx = 0.0;
  double vy = 0.0;
  double wz = 0.0;
};

/// Where a constant twist carries the robot in `t` [s], in the frame it starts from: the exact
/// arc (the one integration of the odometry, the map's motion and the planner's roll-outs).
inline Pose twist_motion(const Twist& twist, double t) {
  const double dtheta = twist.wz * t;
  double fx = t, fy = 0.0;  // sin(dtheta) / wz and (1 - cos(dtheta)) / wz, well conditioned
  if (std::abs(dtheta) > 1e-9) {
    fx = std::sin(dtheta) / twist.wz;
    fy = (1.0 - std::cos(dtheta)) / twist.wz;
  }
  return {twist.vx * fx - twist.vy * fy, twist.vx * fy + twist.vy * fx, dtheta};
}

/// Planar wrench applied by the user, reduced to P, in the robot frame [N, N, N m].
struct Wrench {
  double fx = 0.0;
  double fy = 0.0;
  double tz = 0.0;
};

/// Locomotion modes of AZIMUT-3 (thesis section 4.4, fig. 4.2).
enum class Mode : std::uint8_t {
  kForward = 1,   ///< Mode 1: ICR on the lateral axis, moves like a shopping cart (vx, wz).
  kLateral = 2,   ///< Mode 2: ICR on the longitudinal axis, moves sideways (vy, wz).
  kRotation = 3,  ///< Mode 3: ICR at the centre, rotates in place (wz).
};

/// One sample of the wheel states, as the DEAs and wheel encoders give them.
struct Frame {
  WheelArray steer_torque{};  ///< T'_{0->i}: torque of the steering actuator on wheel i about +z [N m].
  WheelArray steer_angle{};   ///< beta_i: rolling direction of wheel i from +x, CCW [rad].
  WheelArray wheel_speed{};   ///< phi_dot_i: wheel angular speed, positive rolls along beta_i [rad/s].
};

/// Per-wheel set points sent to the motion control.
struct WheelCommand {
  WheelArray steer_angle{};  ///< [rad], always inside the wheel's steering range.
  WheelArray wheel_speed{};  ///< [rad/s].
};

}  // namespace forceguide
