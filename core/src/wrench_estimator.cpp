#include "forceguide/wrench_estimator.hpp"

#include <cmath>

#include "validation.hpp"

namespace forceguide {

void WrenchEstimatorParams::validate() const {
  detail::require_in_open_interval(torque_cutoff, 0.0, 1.0, "WrenchEstimatorParams.torque_cutoff");
  detail::require_positive(torque_ripple_db, "WrenchEstimatorParams.torque_ripple_db");
  detail::require_in_open_interval(accel_cutoff, 0.0, 1.0, "WrenchEstimatorParams.accel_cutoff");
  detail::require_positive(accel_ripple_db, "WrenchEstimatorParams.accel_ripple_db");
  detail::require_finite(c_acc, "WrenchEstimatorParams.c_acc");
  detail::require_non_negative(t_dz, "WrenchEstimatorParams.t_dz");
}

namespace {

// Applied wrench balancing the ground's rolling-direction forces f_i at the contacts B_i
// (eqs. 4.5-4.6 with 4.8-4.9 and A.1-A.15, re-derived in REP-103, see docs/physics.md):
//   F'_APP = -sum_i f_i u_i                      (eq. 4.16: thesis F'_APPy = fx, F'_APPx = -fy)
//   T'_APP = -sum_i f_i (B_i x u_i)_z            (eq. 4.17 with L_arm where the text prints D)
Wrench wrench_from_rolling_forces(const Geometry& geometry, const WheelArray& rolling_force,
                                  const WheelArray& steer_angle) {
  Wrench w;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const Vec2 u = rolling_direction(steer_angle[i]);
    const Vec2 b = contact_point(geometry.wheels[i], steer_angle[i]);
    w.fx -= rolling_force[i] * u.x;
    w.fy -= rolling_force[i] * u.y;
    w.tz -= rolling_force[i] * (b.x * u.y - b.y * u.x);
  }
  return w;
}

// Moment balance of wheel i about its steering axis (eq. A.7 with our sign convention): the
// actuator's torque tau_i cancels the moment of the ground force at B_i, and only its rolling
// component f_i has an arm: tau_i = arm_side_i * L_arm_i * f_i.
double rolling_force_from_torque(const WheelGeometry& wheel, double torque) {
  return torque / (wheel.arm_side * wheel.arm);
}

// Smallest signed change between two angles [rad].
double angle_step(double now, double before) { return std::remainder(now - before, 2.0 * 3.14159265358979323846); }

// Eq. 4.4: a dead zone (not a shift) against the harmonic drive's residual torques.
double dead_zone(double torque, double threshold) {
  return std::abs(torque) > threshold ? torque : 0.0;
}

}  // namespace

Wrench wrench_from_steer_torques(const Geometry& geometry, const WheelArray& steer_torque,
                                 const WheelArray& steer_angle) {
  WheelArray force{};
  for (std::size_t i = 0; i < kNumWheels; ++i)
    force[i] = rolling_force_from_torque(geometry.wheels[i], steer_torque[i]);
  return wrench_from_rolling_forces(geometry, force, steer_angle);
}

WrenchEstimator::WrenchEstimator(const Geometry& geometry, const WrenchEstimatorParams& params)
    : geometry_(geometry), params_(params) {
  geometry_.validate();
  params_.validate();
  const BiquadCoefficients torque =
      design_cheby1_lowpass(params_.torque_cutoff, params_.torque_ripple_db, true);  // eq. 4.2
  const BiquadCoefficients accel =
      design_lowpass(params_.accel_filter, params_.accel_cutoff, params_.accel_ripple_db);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    torque_filter_[i] = Biquad(torque);
    accel_filter_[i] = Biquad(accel);
  }
}

void WrenchEstimator::reset() {
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    torque_filter_[i].reset();
    accel_filter_[i].reset();
  }
  previous_speed_ = {};
  previous_steer_ = {};
  previous_rolling_ = {};
  has_previous_speed_ = false;
  skipped_time_ = 0.0;
  estimate_ = {};
}

void WrenchEstimator::skip(double dt) {
  if (std::isfinite(dt) && dt > 0.0) skipped_time_ += dt;
}

const WrenchEstimate& WrenchEstimator::step(const Frame& frame, double dt) {
  const double speed_dt = dt + skipped_time_;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    const double filtered = torque_filter_[i].step(frame.steer_torque[i]);  // eq. 4.2
    // The wheel's rolling speed that moves the platform: steering an offset wheel also spins it
    // (its contact moves by -arm_side * L_arm * beta_dot along u), which accelerates nothing
    // and must not enter eq. 4.3 as the platform's inertia.
    const double rolling = frame.wheel_speed[i] + wheel.arm_side * wheel.arm *
        (has_previous_speed_ ? angle_step(frame.steer_angle[i], previous_steer_[i]) / speed_dt : 0.0) /
        geometry_.wheel_radius;
    const double raw_accel = has_previous_speed_ ? (rolling - previous_rolling_[i]) / speed_dt : 0.0;
    previous_rolling_[i] = rolling;
    const double accel = accel_filter_[i].step(raw_accel);
    // Eq. 4.3. The thesis's C_acc carries the arm's side: accelerating the platform makes the
    // ground push the wheel along its rolling direction, a torque arm_side * L_arm * f_i.
    const double inertial = filtered - wheel.arm_side * params_.c_acc * accel;
    const double net = dead_zone(inertial, params_.t_dz);  // eq. 4.4
    estimate_.torque_filtered[i] = filtered;
    estimate_.wheel_accel[i] = accel;
    estimate_.torque_net[i] = net;
    estimate_.rolling_force[i] = rolling_force_from_torque(wheel, net);
  }
  previous_speed_ = frame.wheel_speed;
  previous_steer_ = frame.steer_angle;
  has_previous_speed_ = true;
  skipped_time_ = 0.0;
  estimate_.wrench = wrench_from_rolling_forces(geometry_, estimate_.rolling_force, frame.steer_angle);
  return estimate_;
}

}  // namespace forceguide
