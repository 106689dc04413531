#include "forceguide/input_monitor.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void InputMonitorParams::validate() const {
  detail::require_positive(torque_max, "InputMonitorParams.torque_max");
  detail::require_positive(torque_rate_max, "InputMonitorParams.torque_rate_max");
  detail::require_non_negative(torque_noise, "InputMonitorParams.torque_noise");
  detail::require_positive(steer_rate_max, "InputMonitorParams.steer_rate_max");
  detail::require_non_negative(angle_noise, "InputMonitorParams.angle_noise");
  detail::require_positive(wheel_speed_max, "InputMonitorParams.wheel_speed_max");
  detail::require_positive(wheel_accel_max, "InputMonitorParams.wheel_accel_max");
  detail::require_non_negative(speed_noise, "InputMonitorParams.speed_noise");
  detail::require_positive(odometry_residual_max, "InputMonitorParams.odometry_residual_max");
  detail::require_positive(steer_track_max, "InputMonitorParams.steer_track_max");
  detail::require_positive(latch_time, "InputMonitorParams.latch_time");
  detail::require_positive(recovery_time, "InputMonitorParams.recovery_time");
  detail::require_non_negative(torque_stuck_time, "InputMonitorParams.torque_stuck_time");
  detail::require_positive(statics_residual_max, "InputMonitorParams.statics_residual_max");
  detail::require_positive(statics_residual_time, "InputMonitorParams.statics_residual_time");
  detail::require_non_negative(statics_ring_time, "InputMonitorParams.statics_ring_time");
  if (!(statics_residual_jolt_max >= statics_residual_max))
    detail::fail("InputMonitorParams.statics_residual_jolt_max", "at least statics_residual_max", statics_residual_jolt_max);
}

namespace {
constexpr double kPi = 3.14159265358979323846;
}

InputMonitor::InputMonitor(const Geometry& geometry, const KinematicsParams& kinematics,
                           const InputMonitorParams& params)
    : geometry_(geometry), kinematics_(geometry, kinematics), params_(params) {
  params_.validate();
  reset();
}

void InputMonitor::reset() {
  accepted_ = previous_ = {};
  has_accepted_ = has_previous_ = false;
  consistent_time_ = 0.0;
  since_accepted_ = 0.0;
  bad_time_ = off_track_time_ = good_time_ = 0.0;
  stuck_time_ = {};
  residual_time_ = bad_time_before_ = 0.0;
  ring_time_ = 0.0;
  latched_ = false;
  latched_faults_ = kInputNone;
  out_ = {};
}

double InputMonitor::odometry_residual(const Frame& frame, const WheelArray& steer_model_rate,
                                       Twist& twist) const {
  // The contact's rolling speed is the wheel's plus the spin the steering itself causes.
  WheelArray rolling{}, cos_steer{}, sin_steer{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = geometry_.wheels[i];
    rolling[i] = frame.wheel_speed[i] + w.arm_side * w.arm * steer_model_rate[i] / geometry_.wheel_radius;
    cos_steer[i] = std::cos(frame.steer_angle[i]);
    sin_steer[i] = std::sin(frame.steer_angle[i]);
  }
  const Twist t = kinematics_.to_twist(cos_steer, sin_steer, rolling);
  twist = t;
  double sum = 0.0;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = cos_steer[i], s = sin_steer[i];
    const Vec2 b = contact_point(geometry_.wheels[i], c, s);
    const double vx = t.vx - t.wz * b.y, vy = t.vy + t.wz * b.x;  // the contact, rigidly
    const double along = vx * c + vy * s - geometry_.wheel_radius * rolling[i];
    const double across = -vx * s + vy * c;
    sum += along * along + across * across;
  }
  return std::sqrt(sum / (2.0 * kNumWheels));
}

void InputMonitor::update_latch(bool bad, double dt) {
  const InputMonitorParams& p = params_;
  // Leaky: a sensor bad most of the time latches even when good frames come in between (a
  // stalled wheel alternates implausible and accepted frames); a glitch decays away.
  bad_time_before_ = bad_time_;
  bad_time_ = bad ? bad_time_ + dt : std::max(0.0, bad_time_ - dt);
  const bool stuck = (out_.faults & kInputTorqueStuck) != 0;
  if (bad_time_ >= p.latch_time - 1e-12 || off_track_time_ >= p.latch_time - 1e-12 || stuck) {
    if (!latched_) latched_faults_ = kInputNone;
    latched_ = true;
    latched_faults_ |= out_.faults;
  }
  good_time_ = (bad || off_track_time_ > 0.0 || stuck || residual_time_ > 0.0) ? 0.0 : good_time_ + dt;
  if (latched_ && good_time_ >= p.recovery_time - 1e-12) {
    latched_ = false;
    latched_faults_ = kInputNone;
  }
  out_.latched = latched_;
  if (latched_) out_.faults |= kInputLatched | latched_faults_;
}

const InputCheck& InputMonitor::reject_non_finite(std::uint32_t faults, double dt) {
  out_ = {};
  out_.faults = faults;
  out_.reject = true;
  const double step = (std::isfinite(dt) && dt > 0.0) ? dt : 0.0;
  since_accepted_ += step;
  update_latch(true, step);
  return out_;
}

std::uint32_t InputMonitor::jumps(const Frame& frame, const Frame& reference, double gap,
                                  std::uint32_t& wheels) const {
  const InputMonitorParams& p = params_;
  std::uint32_t faults = kInputNone;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double turned = std::abs(wrap_angle(frame.steer_angle[i] - reference.steer_angle[i]));
    const bool angle = turned > p.steer_rate_max * gap + p.angle_noise;
    const bool speed = std::abs(frame.wheel_speed[i] - reference.wheel_speed[i]) > p.wheel_accel_max * gap + p.speed_noise;
    const bool torque = std::abs(frame.steer_torque[i] - reference.steer_torque[i]) > p.torque_rate_max * gap + p.torque_noise;
    if (angle) faults |= kInputAngleImplausible;
    if (speed) faults |= kInputSpeedImplausible;
    if (torque) faults |= kInputTorqueImplausible;
    if (angle || speed || torque) wheels |= 1u << i;
  }
  return faults;
}

void InputMonitor::stuck_torques(const Frame& frame, double dt) {
  // A value repeated exactly while another wheel's changed: the sensor has stopped (its noise
  // has gone). All four unchanged (a noise-free source at rest) says nothing either way.
  if (!(params_.torque_stuck_time > 0.0) || !has_previous_) return;
  bool changed[kNumWheels];
  bool any = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    changed[i] = frame.steer_torque[i] != previous_.steer_torque[i];
    any = any || changed[i];
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (changed[i]) stuck_time_[i] = 0.0;
    else if (any) stuck_time_[i] += dt;
    if (stuck_time_[i] >= params_.torque_stuck_time - 1e-12) {
      out_.faults |= kInputTorqueStuck;
      out_.wheels |= 1u << i;
    }
  }
}

const InputCheck& InputMonitor::check_statics(double residual, bool jolted, double dt) {
  const InputMonitorParams& p = params_;
  const bool over = residual > p.statics_residual_max;
  ring_time_ = over ? ring_time_ + dt : std::max(0.0, ring_time_ - dt);
  // A jolt's misfit stays below statics_residual_jolt_max and is over within statics_ring_time;
  // once a misfit beyond either has started the count (a stalled wheel's, 60 N and ringing; a
  // biased sensor's under a platform that keeps jolting), what follows is judged by the usual
  // bound.
  const bool misfit = jolted && residual_time_ == 0.0
                          ? residual > p.statics_residual_jolt_max || ring_time_ > p.statics_ring_time
                          : over;
  residual_time_ = misfit ? residual_time_ + dt : std::max(0.0, residual_time_ - dt);
  // One sensor's failure seen both ways -- frames rejected, and the accepted ones between them
  // misfitting the statics (a stalled wheel alternates the two) -- is one failure: a misfitting
  // frame does not count the rejected time down, and the two times together latch.
  if (misfit) bad_time_ = bad_time_before_;
  if (residual_time_ + bad_time_ >= p.statics_residual_time - 1e-12) {
    if (!latched_) latched_faults_ = kInputNone;
    latched_ = true;
    latched_faults_ |= kInputTorqueResidual;
    good_time_ = 0.0;
  }
  if (residual_time_ > 0.0) good_time_ = 0.0;
  out_.latched = latched_;
  if (latched_) out_.faults |= kInputLatched | latched_faults_;
  return out_;
}

const InputCheck& InputMonitor::check(const Frame& frame, const WheelArray& steer_model,
                                      const WheelArray& steer_model_rate, bool model_valid, double dt) {
  const InputMonitorParams& p = params_;
  out_ = {};
  bool off_track = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const bool torque = !(std::abs(frame.steer_torque[i]) <= p.torque_max);
    const bool speed = !(std::abs(frame.wheel_speed[i]) <= p.wheel_speed_max);
    const bool angle = !(std::abs(frame.steer_angle[i]) <= 4.0 * kPi);
    if (torque) out_.faults |= kInputTorqueImplausible;
    if (speed) out_.faults |= kInputSpeedImplausible;
    if (angle) out_.faults |= kInputAngleImplausible;
    if (torque || speed || angle) out_.wheels |= 1u << i;
    if (model_valid && std::abs(wrap_angle(frame.steer_angle[i] - steer_model[i])) > p.steer_track_max) {
      off_track = true;
      out_.wheels |= 1u << i;
    }
  }
  stuck_torques(frame, dt);
  // Jumps against the last accepted frame. A new level that the raw signal then holds
  // consistently for latch_time is accepted as the sensor's (after a latched stop): a single
  // glitch is rejected, a real step is not rejected forever.
  std::uint32_t previous_wheels = 0;
  const bool raw_jump = has_previous_ && jumps(frame, previous_, dt, previous_wheels) != kInputNone;
  consistent_time_ = raw_jump ? 0.0 : consistent_time_ + dt;
  if (has_accepted_) {
    std::uint32_t wheels = 0;
    const std::uint32_t faults = jumps(frame, accepted_, since_accepted_ + dt, wheels);
    if (faults != kInputNone && consistent_time_ < p.latch_time - 1e-12) {
      out_.faults |= faults;
      out_.wheels |= wheels;
    }
  }
  previous_ = frame;
  has_previous_ = true;
  if (out_.faults == kInputNone) {
    out_.odometry_residual = odometry_residual(frame, steer_model_rate, out_.odometry);
    if (!(out_.odometry_residual <= p.odometry_residual_max)) out_.faults |= kInputOdometry;
  }
  off_track_time_ = off_track ? off_track_time_ + dt : 0.0;
  if (off_track_time_ > 0.0 && off_track_time_ >= p.latch_time - 1e-12) out_.faults |= kInputSteerTracking;
  out_.reject = out_.faults != kInputNone && out_.faults != kInputSteerTracking;
  if (out_.reject) {
    since_accepted_ += dt;
  } else {
    accepted_ = frame;
    has_accepted_ = true;
    since_accepted_ = 0.0;
  }
  update_latch(out_.reject, dt);
  return out_;
}

}  // namespace forceguide
