#include "forceguide/controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "validation.hpp"

namespace forceguide {

void ControllerOptions::validate() const {
  detail::require_positive(standstill_speed, "ControllerOptions.standstill_speed");
  detail::require_positive(standstill_yaw_rate, "ControllerOptions.standstill_yaw_rate");
  if (!(steer_tolerance > 0.0 && steer_tolerance <= 3.14159265358979323846))
    detail::fail("ControllerOptions.steer_tolerance", "in (0, pi]", steer_tolerance);
  detail::require_positive(steering_rate_limit, "ControllerOptions.steering_rate_limit");
}

void ControllerParams::validate() const {
  geometry.validate();
  estimator.validate();
  mode_selector.validate();
  motion_assistance.validate();
  push_intent.validate();
  kinematics.validate();
  supervisor.validate();
  occupancy_map.validate();
  local_planner.validate();
  shared_control.validate();
  options.validate();
}

namespace {
bool all_finite(const WheelArray& values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}
}  // namespace

Controller::Controller(const ControllerParams& params)
    : params_(params),
      estimator_(params.geometry, params.estimator),
      mode_selector_(params.mode_selector),
      motion_assistance_(params.motion_assistance),
      push_intent_(params.push_intent),
      kinematics_(params.geometry, params.kinematics),
      supervisor_(params.geometry, params.supervisor),
      map_(params.occupancy_map),
      shared_(params.occupancy_map, params.local_planner, params.shared_control) {
  params_.validate();
  reset();
}

void Controller::reset() {
  estimator_.reset();
  mode_selector_.reset();
  motion_assistance_.reset();
  map_.reset();
  shared_.reset();
  clock_ = 0.0;
  last_scan_time_ = 0.0;
  has_scan_ = false;
  has_previous_steer_ = false;
  held_wrench_ = {};
  command_ = Command{};
  command_.mode = mode_selector_.mode();
  command_.wheels.steer_angle = supervisor_.default_steer(command_.mode);
}

std::uint32_t Controller::check(const Frame& frame, double dt) const {
  std::uint32_t faults = kFaultNone;
  if (!all_finite(frame.steer_torque)) faults |= kFaultSteerTorque;
  if (!all_finite(frame.steer_angle)) faults |= kFaultSteerAngle;
  if (!all_finite(frame.wheel_speed)) faults |= kFaultWheelSpeed;
  if (!(std::isfinite(dt) && dt > 0.0)) faults |= kFaultDt;
  return faults;
}

void Controller::safe_stop(std::uint32_t faults) {
  // Hold the wheels where they were commanded, stop them, and forget the virtual velocity so
  // that the platform restarts from rest, as it really is, on the next good frame.
  motion_assistance_.reset();
  command_.faults = faults;
  command_.status = kStatusNone;
  command_.twist = {};
  command_.user_twist = {};
  command_.icr = icr_from_twist({}, params_.kinematics.icr_length_scale);
  command_.wheels.wheel_speed = {};
  command_.estimate = {};
  command_.wrench = {};
  command_.odometry = {};
}

bool Controller::at_standstill(const Twist& measured) const {
  const ControllerOptions& o = params_.options;
  auto still = [&o](const Twist& t) {
    return std::hypot(t.vx, t.vy) < o.standstill_speed && std::abs(t.wz) < o.standstill_yaw_rate;
  };
  return still(measured) && still(command_.twist);
}

const Command& Controller::step(const Frame& frame, double dt) { return tick(frame, dt, nullptr); }

const Command& Controller::step_with_wrench(const Frame& frame, const Wrench& wrench, double dt) {
  return tick(frame, dt, &wrench);
}

const ScanStats& Controller::update_scan(const ScanView& scan) {
  const ScanStats& stats = map_.update(scan, clock_);
  if (stats.accepted) {
    last_scan_time_ = clock_;
    has_scan_ = true;
  }
  return stats;
}

double Controller::scan_age() const {
  return has_scan_ ? clock_ - last_scan_time_ : std::numeric_limits<double>::infinity();
}

const Command& Controller::tick(const Frame& frame, double dt, const Wrench* external) {
  std::uint32_t faults = check(frame, dt);
  if (external != nullptr &&
      !(std::isfinite(external->fx) && std::isfinite(external->fy) && std::isfinite(external->tz)))
    faults |= kFaultWrench;
  if (faults != kFaultNone) {
    estimator_.skip(dt);
    if (!(faults & kFaultDt)) clock_ += dt;
    safe_stop(faults);
    return command_;
  }
  clock_ += dt;
  Command& c = command_;
  c.faults = kFaultNone;
  c.status = kStatusNone;
  c.estimate = estimator_.step(frame, dt);
  // The statics of eqs. 4.5-4.17 hold for wheels at rest about their steering axes; while one
  // turns fast its torque is the steering's own, so the last quasi-static wrench is held.
  double steering_rate = 0.0;
  if (has_previous_steer_)
    for (std::size_t i = 0; i < kNumWheels; ++i)
      steering_rate = std::max(steering_rate, std::abs(angle_difference(frame.steer_angle[i], previous_steer_[i])) / dt);
  previous_steer_ = frame.steer_angle;
  has_previous_steer_ = true;
  if (steering_rate > params_.options.steering_rate_limit) {
    c.status |= kStatusSteering;
  } else {
    held_wrench_ = c.estimate.wrench;
  }
  c.wrench = external != nullptr ? *external : held_wrench_;
  const Wrench& wrench = c.wrench;
  c.odometry = kinematics_.to_twist(frame.steer_angle, frame.wheel_speed);
  if (has_scan_) map_.move(c.odometry, dt);  // the map follows the measured motion
  const bool standstill = at_standstill(c.odometry);
  if (standstill) c.status |= kStatusStandstill;

  const Mode previous_mode = c.mode;
  c.mode = mode_selector_.step(wrench, standstill, dt);
  if (c.mode != previous_mode) motion_assistance_.reset();
  const double held_speed = motion_assistance_.speed(), held_yaw_rate = motion_assistance_.yaw_rate();
  c.user_twist = motion_assistance_.step(c.mode, wrench, dt);
  if (motion_assistance_.saturated()) c.status |= kStatusSaturated;
  push_intent_.compute(wrench, c.goal);

  c.twist = supervisor_.constrain(c.mode, c.user_twist);
  c.scan_age = scan_age();
  const SharedControlOutput& shared = shared_.step(c.mode, c.twist, c.goal, map_, c.scan_age, dt);
  c.twist = shared.twist;
  c.shared = shared.flags;
  c.plan = shared.plan;
  if (supervisor_.is_zero(c.twist)) {  // annex B: hold the mode's default wheel orientation
    c.twist = {};
    c.wheels.steer_angle = supervisor_.default_steer(c.mode);
    c.wheels.wheel_speed = {};
  } else {
    c.wheels = kinematics_.to_wheels(c.twist, frame.steer_angle);
  }

  // Moving while a wheel is still far from its set point would drag it sideways: hold the
  // motion, and the virtual velocity where it was (neither lost nor built up meanwhile), until
  // the wheels have turned.
  double misalignment = 0.0;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    misalignment = std::max(misalignment,
                            std::abs(angle_difference(frame.steer_angle[i], c.wheels.steer_angle[i])));
  if (misalignment > params_.options.steer_tolerance) {
    c.status |= kStatusAligning;
    motion_assistance_.set_state(held_speed, held_yaw_rate);
    c.twist = {};
    c.wheels.wheel_speed = {};
  }
  c.icr = icr_from_twist(c.twist, params_.kinematics.icr_length_scale);
  return c;
}

}  // namespace forceguide
