// Supervisor (annex B, intelligent_walker_supervisor): keeps the ICR on the line of the current
// mode and holds the mode's default wheel orientation when the twist is zero.
#pragma once

#include "forceguide/geometry.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct SupervisorParams {
  /// Mode 1 keeps the ICR on the lateral axis at |y| >= this (outside the chassis, in the
  /// triangular regions of fig. 4.2) [m] (thesis: not given).
  double mode1_min_turn_radius = 0.5;
  /// Mode 2: the ICR on the longitudinal axis at |x| >= this [m] (thesis: not given).
  double mode2_min_turn_radius = 0.5;
  /// Mode 2's wheels point this far inside the steering range's end (90 deg) [rad]: on the
  /// hinge limit the joint stop, not the DEA, takes part of the steering moment (the simulated
  /// fy gain was 0.72-0.83 there, 1.02 at 89 deg). Mode 2 then moves along 90 deg - margin:
  /// its axis is tilted by the margin (2 deg: a 3.5 % forward component) (not given).
  double mode2_margin = 0.03490658503988659;
  /// |v| [m/s] and |wz| [rad/s] below which the twist is zero and the wheels hold the mode's
  /// default orientation: a deadband, so that a vanishing twist cannot swing the steering
  /// set points (the ICR of a tiny twist can lie anywhere) (not given).
  double zero_speed = 0.005;

  void validate() const;
};

class Supervisor {
 public:
  Supervisor(const Geometry& geometry, const SupervisorParams& params);

  /// Mode 1: vy = 0, |wz| <= |vx| / R1. Mode 2: the translation along Mode 2's axis (the
  /// projection of (vx, vy) on it), |wz| <= speed / R2. Mode 3: vx = vy = 0.
  Twist constrain(Mode mode, const Twist& twist) const;
  bool is_zero(const Twist& twist) const;
  /// Mode 1 parallel to x, Mode 2 parallel to y, Mode 3 tangent to the circle through the axes;
  /// each inside its wheel's steering range.
  const WheelArray& default_steer(Mode mode) const;
  /// The ICR of the mode's rest configuration (default_steer's): straight ahead, along Mode 2's
  /// axis, or the centre P.
  const Icr& rest_icr(Mode mode) const;
  /// Mode 2's axis of translation: (cos, sin) of 90 deg - mode2_margin.
  Vec2 lateral_axis() const { return lateral_axis_; }

  const SupervisorParams& params() const { return params_; }

 private:
  SupervisorParams params_;
  std::array<WheelArray, 3> default_steer_{};
  std::array<Icr, 3> rest_icr_{};
  Vec2 lateral_axis_{};
};

}  // namespace forceguide
