// WrenchEstimator (thesis section 4.5.1): the planar force and torque a person applies to the
// chassis, from the torque sensed on each wheel's steering actuator (DEA).
//
// Per wheel: Chebyshev low-pass (eq. 4.2) -> inertial compensation (eq. 4.3) -> dead zone
// (eq. 4.4) -> rolling-direction force at the contact -> applied wrench by statics (eqs. 4.5-4.17,
// re-derived in docs/physics.md for a general per-wheel geometry).
#pragma once

#include "forceguide/filters.hpp"
#include "forceguide/geometry.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct WrenchEstimatorParams {
  double torque_cutoff = 0.05;     ///< eq. 4.2 cutoff, normalised to Nyquist (thesis: 0.05).
  double torque_ripple_db = 0.5;   ///< eq. 4.2 Chebyshev pass-band ripple [dB] (thesis: not given).
  FilterKind accel_filter = FilterKind::kChebyshev1;  ///< low-pass on the differentiated speed.
  double accel_cutoff = 0.05;      ///< normalised to Nyquist; equal to the torque filter's so the
                                   ///< compensation of eq. 4.3 subtracts signals of equal delay.
  double accel_ripple_db = 0.5;    ///< [dB], used when accel_filter is Chebyshev.
  double c_acc = 5.87e-2;          ///< C_acc of eq. 4.3 [kg m^2] (table 4.2).
  double t_dz = 2e-2;              ///< T_dz of eq. 4.4 [N m] (table 4.2).

  /// Throws std::invalid_argument naming the first invalid field.
  void validate() const;
};

/// What one estimator step produces; all arrays follow the wheel order.
struct WrenchEstimate {
  Wrench wrench{};                ///< F'_APP (fx, fy) and T'_APP (tz), reduced to P [N, N, N m].
  WheelArray torque_filtered{};   ///< T_{0->i-chebychev}, eq. 4.2 [N m].
  WheelArray wheel_accel{};       ///< filtered phi_ddot_i [rad/s^2].
  WheelArray torque_net{};        ///< T_{0->i} after eqs. 4.3-4.4 [N m].
  WheelArray rolling_force{};     ///< ground force on wheel i along its rolling direction [N].
};

/// The statics alone (eqs. 4.5-4.17): the wrench balanced by per-wheel steering torques, under
/// the thesis's assumption that only rolling-direction ground forces are sensed. Linear in torque.
Wrench wrench_from_steer_torques(const Geometry& geometry, const WheelArray& steer_torque,
                                 const WheelArray& steer_angle);

class WrenchEstimator {
 public:
  /// Validates both arguments (std::invalid_argument) and designs the filters.
  WrenchEstimator(const Geometry& geometry, const WrenchEstimatorParams& params);

  /// One sample. Inputs must be finite and dt > 0 (the caller validates: this never throws).
  /// The filters are discrete: they assume samples at the rate their cutoff was chosen for;
  /// dt only scales the differentiation of the wheel speed.
  const WrenchEstimate& step(const Frame& frame, double dt);
  void reset();
  /// A sample was rejected: the next step differentiates the wheel speed over the whole gap
  /// (dt of the rejected sample added, when it is a valid duration). Filters are untouched.
  void skip(double dt);

  const Geometry& geometry() const { return geometry_; }
  const WrenchEstimatorParams& params() const { return params_; }
  const WrenchEstimate& last() const { return estimate_; }

 private:
  Geometry geometry_;
  WrenchEstimatorParams params_;
  // State.
  std::array<Biquad, kNumWheels> torque_filter_{};
  std::array<Biquad, kNumWheels> accel_filter_{};
  WheelArray previous_speed_{};
  WheelArray previous_steer_{};
  WheelArray previous_rolling_{};  ///< wheel speed less the steering-coupled spin [rad/s]
  bool has_previous_speed_ = false;
  double skipped_time_ = 0.0;  ///< time of rejected samples since previous_speed_ [s]
  WrenchEstimate estimate_{};
};

}  // namespace forceguide
