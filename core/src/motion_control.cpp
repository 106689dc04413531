#include "forceguide/motion_control.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

namespace {
constexpr double kSlack = 1e-9;  // rate checks tolerate round-off
constexpr double kStopped = 1e-4;  // [m/s] on the sphere: below, a decaying speed is zero
constexpr int kBisections = 6;   // a blocked slew is located to 1/64 of a tick's step

double dot(const Icr& a, const Icr& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

}  // namespace

double icr_angle(const Icr& a, const Icr& b) {
  // atan2 of |a x b| and a.b: accurate for small and for large angles alike.
  const double cx = a.y * b.z - a.z * b.y, cy = a.z * b.x - a.x * b.z, cz = a.x * b.y - a.y * b.x;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot(a, b));
}

void MotionControlParams::validate() const {
  detail::require_positive(icr_rate, "MotionControlParams.icr_rate");
  detail::require_positive(icr_accel, "MotionControlParams.icr_accel");
  detail::require_positive(icr_brake, "MotionControlParams.icr_brake");
  detail::require_positive(steer_rate, "MotionControlParams.steer_rate");
  detail::require_positive(steer_accel, "MotionControlParams.steer_accel");
  detail::require_positive(decel, "MotionControlParams.decel");
  detail::require_non_negative(speed_time_constant, "MotionControlParams.speed_time_constant");
  detail::require_positive(aligned, "MotionControlParams.aligned");
  detail::require_positive(start_slew, "MotionControlParams.start_slew");
}

MotionControl::MotionControl(const Geometry& geometry, const KinematicsParams& kinematics,
                             const MotionControlParams& params)
    : geometry_(geometry), kinematics_(kinematics), params_(params) {
  geometry_.validate();
  kinematics_.validate();
  params_.validate();
  reset(WheelArray{}, Icr{});
}

void MotionControl::reset(const WheelArray& steer, const Icr& rest) {
  icr_ = rest;
  icr_.eta = 0.0;
  eta_ = eta_inner_ = 0.0;
  icr_velocity_ = {};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    bool flipped = false;  // a measured angle outside the range is brought back into it
    steer_[i] = limit_steer(geometry_.wheels[i], steer[i], steer[i], flipped);
  }
  steer_rate_ = {};
  configured_ = false;
  reconfiguring_ = false;
  reconfigure_to_ = rest;
  out_ = {};
  out_.wheels.steer_angle = steer_;
  out_.icr = icr_;
  has_direction_ = false;
}

WheelArray MotionControl::steer_for(const Icr& h, const WheelArray& current) const {
  const double scale = kinematics_.icr_length_scale;
  const Twist unit = twist_from_icr(Icr{h.x, h.y, h.z, 1.0}, scale);
  WheelArray out = current;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    // The axle through the ICR is perpendicular to the velocity of the steering axis A_i.
    const double ax = unit.vx - unit.wz * wheel.axis.y, ay = unit.vy + unit.wz * wheel.axis.x;
    if (ax * ax + ay * ay < 1e-18) continue;  // the ICR is on A_i: any angle, keep it
    bool flipped = false;
    out[i] = limit_steer(wheel, std::atan2(ay, ax), current[i], flipped);
  }
  return out;
}

bool MotionControl::follow(const Icr& h, WheelArray& steer, double dt) const {
  steer = steer_for(h, steer_);
  const double reach = params_.steer_rate * dt + kSlack;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    if (std::abs(steer[i] - steer_[i]) > reach) return false;  // too fast, or a flip
  return true;
}

bool MotionControl::concurrent_with(const Icr& h) const {
  // Each axle passes through h when the wheel's rolling direction u is parallel or opposed to
  // the velocity a of its steering axis, to 1e-6 rad: |u x a| <= 1e-6 |a| (limit_steer keeps
  // the one of the two nearer the set point). No atan2, as steer_for would need. Near a
  // steering limit the parallel angle may lie out of range: steer_for decides there.
  const Twist unit = twist_from_icr(Icr{h.x, h.y, h.z, 1.0}, kinematics_.icr_length_scale);
  const bool cached = has_direction_ && direction_steer_ == steer_;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    const double ax = unit.vx - unit.wz * wheel.axis.y, ay = unit.vy + unit.wz * wheel.axis.x;
    const double a2 = ax * ax + ay * ay;
    if (a2 < 1e-18) continue;  // the ICR is on A_i: any angle
    const Vec2 u = cached ? direction_[i] : rolling_direction(steer_[i]);
    const double cross = u.x * ay - u.y * ax;
    if (cross * cross > 1e-12 * a2) return false;
    if (steer_[i] - wheel.steer_min < 1e-6 || wheel.steer_max - steer_[i] < 1e-6) {
      bool flipped = false;
      if (std::abs(limit_steer(wheel, std::atan2(ay, ax), steer_[i], flipped) - steer_[i]) > 1e-6) return false;
    }
  }
  return true;
}

double MotionControl::speed_preserving(const Icr& goal, const Twist& target, double eta_goal) const {
  // While the ICR lags the target's, the speed along it is chosen so that P moves at the
  // target's speed (or turns at its rate, in place), not so that the sphere's norm matches:
  // that would overshoot the speed when the ICR is straighter than the target's.
  (void)goal;
  const double planar = norm(icr_.x, icr_.y);
  const double speed = norm(target.vx, target.vy);
  double eta = std::abs(eta_goal);
  if (speed > 1e-9 && planar > 1e-6) eta = speed / planar;
  else if (std::abs(icr_.z) > 1e-6) eta = std::abs(target.wz) * kinematics_.icr_length_scale / std::abs(icr_.z);
  return std::copysign(std::min(eta, 2.0 * std::abs(eta_goal) + 1e-9), eta_goal);
}

void MotionControl::halt() {
  configured_ = false;
  eta_ = eta_inner_ = 0.0;
  icr_velocity_ = {};
}

double MotionControl::smooth(double eta, double target, double dt) {
  // Two first-order lags of tau / 2 in cascade (critically damped): the acceleration stays
  // continuous, so a sudden change of target does not ring the chassis on its DEA springs
  // (~16 Hz), which the torques would read as a push.
  const double tau = 0.5 * params_.speed_time_constant;
  if (tau <= 0.0) return eta_inner_ = target;
  const double gain = smooth_gain_(tau, dt);
  eta_inner_ = lag_toward(eta_inner_, target, gain);
  return lag_toward(eta, eta_inner_, gain);
}

void MotionControl::start_reconfiguring(const Icr& to, const WheelArray& measured, double dt) {
  reconfiguring_ = true;
  reconfigure_to_ = to;
  reconfigure(to, measured, dt);
}

void MotionControl::reconfigure(const Icr& rest, const WheelArray& measured, double dt) {
  // At rest the wheels may turn independently: nothing rolls, so nothing can fight. It ends
  // when the wheels themselves are there: moving earlier would make them fight as they settle.
  // Each set point follows a trapezoid (rate and acceleration bounded) that lands on its target.
  const WheelArray target = steer_for(rest, steer_);
  const MotionControlParams& p = params_;
  bool there = true;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double error = target[i] - steer_[i];
    double rate = std::copysign(std::min(p.steer_rate, std::sqrt(2.0 * p.steer_accel * std::abs(error))), error);
    rate = std::clamp(rate, steer_rate_[i] - p.steer_accel * dt, steer_rate_[i] + p.steer_accel * dt);
    if (std::abs(rate) * dt >= std::abs(error)) {
      steer_[i] = target[i];  // lands on it
    } else {
      steer_[i] += rate * dt;
    }
    if (std::abs(target[i] - steer_[i]) > 1e-12 ||
        std::abs(angle_difference(measured[i], target[i])) > params_.aligned)
      there = false;
  }
  eta_ = eta_inner_ = 0.0;
  icr_velocity_ = {};
  if (there) {
    steer_ = target;
    icr_ = rest;
    icr_.eta = 0.0;
    reconfiguring_ = false;
    configured_ = true;  // the next target is reached by slewing: motion starts from here
  }
}

void MotionControl::run(const Icr& target, double eta_target, double dt) {
  const MotionControlParams& p = params_;
  const double angle = icr_angle(icr_, target);
  // The ICR's slew is a velocity on the sphere (tangent at icr_). Toward the target it turns to
  // it at once, its speed continuous; when the target moves behind it (a turn given up midway)
  // it brakes through zero at icr_brake first, rather than reversing in one tick (which sent
  // every steering set point from +0.4 to -0.4 rad/s in 40 ms: the wheels fell behind and
  // fought by 30 N).
  const double h[3] = {icr_.x, icr_.y, icr_.z};
  const double g[3] = {target.x, target.y, target.z};
  const double along = g[0] * h[0] + g[1] * h[1] + g[2] * h[2];
  double toward[3] = {g[0] - along * h[0], g[1] - along * h[1], g[2] - along * h[2]};
  const double norm = std::sqrt(toward[0] * toward[0] + toward[1] * toward[1] + toward[2] * toward[2]);
  // Accelerate to icr_rate toward the target, braking in time to land on it.
  const double wanted = std::min(p.icr_rate, std::sqrt(2.0 * p.icr_accel * angle));
  const double now = icr_speed();
  const double ahead = toward[0] * icr_velocity_[0] + toward[1] * icr_velocity_[1] + toward[2] * icr_velocity_[2];
  const double allowed = p.icr_accel * dt;
  if (ahead >= 0.0 || now <= allowed) {
    // Toward the target (or sideways): the slew turns to it at once, its speed continuous.
    const double speed = std::min(wanted, now + allowed);
    for (int k = 0; k < 3; ++k) icr_velocity_[k] = norm > 1e-12 ? toward[k] / norm * speed : 0.0;
  } else {
    // The target is behind: brake along the current slew first (icr_brake), then turn to it.
    const double brake = std::min(now, p.icr_brake * dt);
    for (int k = 0; k < 3; ++k) icr_velocity_[k] *= (now - brake) / now;
  }
  const double speed = icr_speed();
  bool moved = speed * dt <= 0.0;
  WheelArray steer{};
  if (!moved && angle <= speed * dt) {  // the target is within this tick's step: land on it
    if (follow(target, steer, dt)) {
      icr_ = target;
      steer_ = steer;
      icr_velocity_ = {};
      moved = true;
    }
  }
  double step = speed * dt;
  for (int k = 0; k <= kBisections && !moved; ++k, step *= 0.5) {
    // Along the great circle of the velocity: h cos(s) + v_hat sin(s), the velocity carried along.
    const double c = std::cos(step), s = std::sin(step);
    Icr next{c * h[0] + s * icr_velocity_[0] / speed, c * h[1] + s * icr_velocity_[1] / speed,
             c * h[2] + s * icr_velocity_[2] / speed, 0.0};
    const double n = std::sqrt(dot(next, next));
    next.x /= n;
    next.y /= n;
    next.z /= n;
    if (follow(next, steer, dt)) {
      icr_ = next;
      steer_ = steer;
      for (int j = 0; j < 3; ++j) icr_velocity_[j] = c * icr_velocity_[j] - s * speed * h[j];
      moved = true;
    }
  }
  const bool blocked = !moved;
  if (blocked) icr_velocity_ = {};
  // Speed along the ICR: the target's, unless the ICR cannot follow it; then brake to a stop
  // (reconfiguring at rest takes over).
  if (blocked) {
    const double brake = p.decel * dt;
    eta_ = std::abs(eta_) <= brake ? 0.0 : eta_ - std::copysign(brake, eta_);
    eta_inner_ = eta_;
  } else {
    eta_ = smooth(eta_, eta_target, dt);
  }
  // The set points for the (possibly unchanged) ICR: rate-limited, continuous.
  if (!blocked) return;
  WheelArray hold{};
  if (follow(icr_, hold, dt)) steer_ = hold;
}

const MotionControlOutput& MotionControl::step(const Twist& target, const Icr& rest, bool zero_target,
                                               bool standstill, const WheelArray& measured, double dt) {
  const double scale = kinematics_.icr_length_scale;
  const WheelArray before = steer_;
  if (reconfiguring_) {
    reconfigure(reconfigure_to_, measured, dt);
  } else if (zero_target && eta_ != 0.0) {
    configured_ = false;
    // Stop along the current ICR (smoothly: the twist was only just above the deadband).
    eta_ = smooth(eta_, 0.0, dt);
    if (std::abs(eta_) < kStopped) eta_ = 0.0;
    icr_velocity_ = {};
  } else if (zero_target) {
    // At rest, take the mode's rest configuration (annex B).
    configured_ = false;
    icr_velocity_ = {};
    const WheelArray home = steer_for(rest, steer_);
    bool home_now = icr_angle(icr_, rest) < 1e-9;
    for (std::size_t i = 0; i < kNumWheels; ++i)
      home_now = home_now && std::abs(home[i] - steer_[i]) <= params_.aligned;
    if (standstill && !home_now) start_reconfiguring(rest, measured, dt);
  } else {
    Icr goal = icr_from_twist(target, scale);
    double eta_goal = goal.eta;
    if (dot(goal, icr_) < 0.0) {  // the same ICR line, driven the other way
      goal = {-goal.x, -goal.y, -goal.z, goal.eta};
      eta_goal = -eta_goal;
    }
    // From rest toward a distant ICR: turn the wheels first (slewing while moving would drive
    // along every ICR in between).
    // Only once per start: a target that keeps moving while the wheels turn (a planner's choice
    // at walking pace) must not keep the platform reconfiguring forever.
    if (std::abs(eta_) >= kStopped) configured_ = false;
    // Set points that are not the current ICR's (the wheels as found at a reset) are made so
    // at rest first: no motion on axles that do not meet.
    const bool concurrent = concurrent_with(icr_);
    if (!concurrent && std::abs(eta_) < kStopped && standstill) {
      start_reconfiguring(icr_angle(icr_, goal) > params_.start_slew ? goal : icr_, measured, dt);
    } else if (!configured_ && std::abs(eta_) < kStopped && standstill && icr_angle(icr_, goal) > params_.start_slew) {
      start_reconfiguring(goal, measured, dt);
    } else {
      run(goal, speed_preserving(goal, target, eta_goal), dt);
      // Held at the edge of the wheels' range with the target out of reach: at rest, the
      // wheels reconfigure for it (the motion waits, as after a mode change).
      if (!configured_ && icr_speed() == 0.0 && std::abs(eta_) < kStopped && standstill &&
          icr_angle(icr_, goal) > 1e-6)
        start_reconfiguring(goal, measured, dt);
    }
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) steer_rate_[i] = (steer_[i] - before[i]) / dt;
  output();
  const Twist& done = out_.twist;
  out_.limited = !zero_target && std::abs(done.vx - target.vx) + std::abs(done.vy - target.vy) +
                                         std::abs(done.wz - target.wz) * scale > 1e-6;
  return out_;
}

void MotionControl::output() {
  const double scale = kinematics_.icr_length_scale;
  Icr signed_icr = icr_;
  signed_icr.eta = eta_;
  out_.twist = eta_ == 0.0 ? Twist{} : twist_from_icr(signed_icr, scale);
  out_.icr = icr_;
  out_.icr.eta = std::abs(eta_);
  out_.reconfiguring = reconfiguring_;
  out_.wheels.steer_angle = steer_;
  if (!(has_direction_ && direction_steer_ == steer_)) {  // the wheels steered since: new directions
    for (std::size_t i = 0; i < kNumWheels; ++i) direction_[i] = rolling_direction(steer_[i]);
    direction_steer_ = steer_;
    has_direction_ = true;
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    // The contact B_i lies on the axle through the ICR: its velocity is along u(beta).
    const Vec2& u = direction_[i];
    const Vec2 b = contact_point(geometry_.wheels[i], u.x, u.y);
    const double bx = out_.twist.vx - out_.twist.wz * b.y, by = out_.twist.vy + out_.twist.wz * b.x;
    out_.wheels.wheel_speed[i] = (bx * u.x + by * u.y) / geometry_.wheel_radius;
  }
}

}  // namespace forceguide
