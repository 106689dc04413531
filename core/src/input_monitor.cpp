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

void InputMonitor::reset() { state_ = {}; }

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
  state_.bad_time_before = state_.bad_time;
  state_.bad_time = bad ? state_.bad_time + dt : std::max(0.0, state_.bad_time - dt);
  const bool stuck = (state_.out.faults & kInputTorqueStuck) != 0;
  if (state_.bad_time >= p.latch_time - 1e-12 || state_.off_track_time >= p.latch_time - 1e-12 || stuck) {
    if (!state_.latched) state_.latched_faults = kInputNone;
    state_.latched = true;
    state_.latched_faults |= state_.out.faults;
  }
  state_.good_time = (bad || state_.off_track_time > 0.0 || stuck || state_.residual_time > 0.0) ? 0.0 : state_.good_time + dt;
  if (state_.latched && state_.good_time >= p.recovery_time - 1e-12) {
    state_.latched = false;
    state_.latched_faults = kInputNone;
  }
  state_.out.latched = state_.latched;
  if (state_.latched) state_.out.faults |= kInputLatched | state_.latched_faults;
}

const InputCheck& InputMonitor::reject_non_finite(std::uint32_t faults, double dt) {
  state_.out = {};
  state_.out.faults = faults;
  state_.out.reject = true;
  const double step = (std::isfinite(dt) && dt > 0.0) ? dt : 0.0;
  state_.since_accepted += step;
  update_latch(true, step);
  return state_.out;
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
  if (!(params_.torque_stuck_time > 0.0) || !state_.has_previous) return;
  bool changed[kNumWheels];
  bool any = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    changed[i] = frame.steer_torque[i] != state_.previous.steer_torque[i];
    any = any || changed[i];
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (changed[i]) state_.stuck_time[i] = 0.0;
    else if (any) state_.stuck_time[i] += dt;
    if (state_.stuck_time[i] >= params_.torque_stuck_time - 1e-12) {
      state_.out.faults |= kInputTorqueStuck;
      state_.out.wheels |= 1u << i;
    }
  }
}

const InputCheck& InputMonitor::check_statics(double residual, bool jolted, double dt) {
  const InputMonitorParams& p = params_;
  const bool over = residual > p.statics_residual_max;
  state_.ring_time = over ? state_.ring_time + dt : std::max(0.0, state_.ring_time - dt);
  // A jolt's misfit stays below statics_residual_jolt_max and is over within statics_ring_time;
  // once a misfit beyond either has started the count (a stalled wheel's, 60 N and ringing; a
  // biased sensor's under a platform that keeps jolting), what follows is judged by the usual
  // bound.
  const bool misfit = jolted && state_.residual_time == 0.0
                          ? residual > p.statics_residual_jolt_max || state_.ring_time > p.statics_ring_time
                          : over;
  state_.residual_time = misfit ? state_.residual_time + dt : std::max(0.0, state_.residual_time - dt);
  // One sensor's failure seen both ways -- frames rejected, and the accepted ones between them
  // misfitting the statics (a stalled wheel alternates the two) -- is one failure: a misfitting
  // frame does not count the rejected time down, and the two times together latch.
  if (misfit) state_.bad_time = state_.bad_time_before;
  if (state_.residual_time + state_.bad_time >= p.statics_residual_time - 1e-12) {
    if (!state_.latched) state_.latched_faults = kInputNone;
    state_.latched = true;
    state_.latched_faults |= kInputTorqueResidual;
    state_.good_time = 0.0;
  }
  if (state_.residual_time > 0.0) state_.good_time = 0.0;
  state_.out.latched = state_.latched;
  if (state_.latched) state_.out.faults |= kInputLatched | state_.latched_faults;
  return state_.out;
}

const InputCheck& InputMonitor::check(const Frame& frame, const WheelArray& steer_model,
                                      const WheelArray& steer_model_rate, bool model_valid, double dt) {
  const InputMonitorParams& p = params_;
  state_.out = {};
  bool off_track = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const bool torque = !(std::abs(frame.steer_torque[i]) <= p.torque_max);
    const bool speed = !(std::abs(frame.wheel_speed[i]) <= p.wheel_speed_max);
    const bool angle = !(std::abs(frame.steer_angle[i]) <= 4.0 * kPi);
    if (torque) state_.out.faults |= kInputTorqueImplausible;
    if (speed) state_.out.faults |= kInputSpeedImplausible;
    if (angle) state_.out.faults |= kInputAngleImplausible;
    if (torque || speed || angle) state_.out.wheels |= 1u << i;
    if (model_valid && std::abs(wrap_angle(frame.steer_angle[i] - steer_model[i])) > p.steer_track_max) {
      off_track = true;
      state_.out.wheels |= 1u << i;
    }
  }
  stuck_torques(frame, dt);
  // Jumps against the last accepted frame. A new level that the raw signal then holds
  // consistently for latch_time is accepted as the sensor's (after a latched stop): a single
  // glitch is rejected, a real step is not rejected forever.
  std::uint32_t previous_wheels = 0;
  const bool raw_jump = state_.has_previous && jumps(frame, state_.previous, dt, previous_wheels) != kInputNone;
  state_.consistent_time = raw_jump ? 0.0 : state_.consistent_time + dt;
  if (state_.has_accepted) {
    std::uint32_t wheels = 0;
    const std::uint32_t faults = jumps(frame, state_.accepted, state_.since_accepted + dt, wheels);
    if (faults != kInputNone && state_.consistent_time < p.latch_time - 1e-12) {
      state_.out.faults |= faults;
      state_.out.wheels |= wheels;
    }
  }
  state_.previous = frame;
  state_.has_previous = true;
  if (state_.out.faults == kInputNone) {
    state_.out.odometry_residual = odometry_residual(frame, steer_model_rate, state_.out.odometry);
    if (!(state_.out.odometry_residual <= p.odometry_residual_max)) state_.out.faults |= kInputOdometry;
  }
  state_.off_track_time = off_track ? state_.off_track_time + dt : 0.0;
  if (state_.off_track_time > 0.0 && state_.off_track_time >= p.latch_time - 1e-12) state_.out.faults |= kInputSteerTracking;
  state_.out.reject = state_.out.faults != kInputNone && state_.out.faults != kInputSteerTracking;
  if (state_.out.reject) {
    state_.since_accepted += dt;
  } else {
    state_.accepted = frame;
    state_.has_accepted = true;
    state_.since_accepted = 0.0;
  }
  update_latch(state_.out.reject, dt);
  return state_.out;
}

}  // namespace forceguide
