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
  state_.icr = rest;
  state_.icr.eta = 0.0;
  state_.eta = state_.eta_inner = 0.0;
  state_.icr_velocity = {};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    bool flipped = false;  // a measured angle outside the range is brought back into it
    state_.steer[i] = limit_steer(geometry_.wheels[i], steer[i], steer[i], flipped);
  }
  state_.steer_rate = {};
  state_.configured = false;
  state_.reconfiguring = false;
  state_.reconfigure_to = rest;
  state_.out = {};
  state_.out.wheels.steer_angle = state_.steer;
  state_.out.icr = state_.icr;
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
  steer = steer_for(h, state_.steer);
  const double reach = params_.steer_rate * dt + kSlack;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    if (std::abs(steer[i] - state_.steer[i]) > reach) return false;  // too fast, or a flip
  return true;
}

bool MotionControl::concurrent_with(const Icr& h) const {
  // Each axle passes through h when the wheel's rolling direction u is parallel or opposed to
  // the velocity a of its steering axis, to 1e-6 rad: |u x a| <= 1e-6 |a| (limit_steer keeps
  // the one of the two nearer the set point). No atan2, as steer_for would need. Near a
  // steering limit the parallel angle may lie out of range: steer_for decides there.
  const Twist unit = twist_from_icr(Icr{h.x, h.y, h.z, 1.0}, kinematics_.icr_length_scale);
  const bool cached = has_direction_ && direction_steer_ == state_.steer;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    const double ax = unit.vx - unit.wz * wheel.axis.y, ay = unit.vy + unit.wz * wheel.axis.x;
    const double a2 = ax * ax + ay * ay;
    if (a2 < 1e-18) continue;  // the ICR is on A_i: any angle
    const Vec2 u = cached ? direction_[i] : rolling_direction(state_.steer[i]);
    const double cross = u.x * ay - u.y * ax;
    if (cross * cross > 1e-12 * a2) return false;
    if (state_.steer[i] - wheel.steer_min < 1e-6 || wheel.steer_max - state_.steer[i] < 1e-6) {
      bool flipped = false;
      if (std::abs(limit_steer(wheel, std::atan2(ay, ax), state_.steer[i], flipped) - state_.steer[i]) > 1e-6) return false;
    }
  }
  return true;
}

double MotionControl::speed_preserving(const Icr& goal, const Twist& target, double eta_goal) const {
  // While the ICR lags the target's, the speed along it is chosen so that P moves at the
  // target's speed (or turns at its rate, in place), not so that the sphere's norm matches:
  // that would overshoot the speed when the ICR is straighter than the target's.
  (void)goal;
  const double planar = norm(state_.icr.x, state_.icr.y);
  const double speed = norm(target.vx, target.vy);
  double eta = std::abs(eta_goal);
  if (speed > 1e-9 && planar > 1e-6) eta = speed / planar;
  else if (std::abs(state_.icr.z) > 1e-6) eta = std::abs(target.wz) * kinematics_.icr_length_scale / std::abs(state_.icr.z);
  return std::copysign(std::min(eta, 2.0 * std::abs(eta_goal) + 1e-9), eta_goal);
}

void MotionControl::halt() {
  state_.configured = false;
  state_.eta = state_.eta_inner = 0.0;
  state_.icr_velocity = {};
}

double MotionControl::smooth(double eta, double target, double dt) {
  // Two first-order lags of tau / 2 in cascade (critically damped): the acceleration stays
  // continuous, so a sudden change of target does not ring the chassis on its DEA springs
  // (~16 Hz), which the torques would read as a push.
  const double tau = 0.5 * params_.speed_time_constant;
  if (tau <= 0.0) return state_.eta_inner = target;
  const double gain = smooth_gain_(tau, dt);
  state_.eta_inner = lag_toward(state_.eta_inner, target, gain);
  return lag_toward(eta, state_.eta_inner, gain);
}

void MotionControl::start_reconfiguring(const Icr& to, const WheelArray& measured, double dt) {
  state_.reconfiguring = true;
  state_.reconfigure_to = to;
  reconfigure(to, measured, dt);
}

void MotionControl::reconfigure(const Icr& rest, const WheelArray& measured, double dt) {
  // At rest the wheels may turn independently: nothing rolls, so nothing can fight. It ends
  // when the wheels themselves are there: moving earlier would make them fight as they settle.
  // Each set point follows a trapezoid (rate and acceleration bounded) that lands on its target.
  const WheelArray target = steer_for(rest, state_.steer);
  const MotionControlParams& p = params_;
  bool there = true;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double error = target[i] - state_.steer[i];
    double rate = std::copysign(std::min(p.steer_rate, std::sqrt(2.0 * p.steer_accel * std::abs(error))), error);
    rate = std::clamp(rate, state_.steer_rate[i] - p.steer_accel * dt, state_.steer_rate[i] + p.steer_accel * dt);
    if (std::abs(rate) * dt >= std::abs(error)) {
      state_.steer[i] = target[i];  // lands on it
    } else {
      state_.steer[i] += rate * dt;
    }
    if (std::abs(target[i] - state_.steer[i]) > 1e-12 ||
        std::abs(angle_difference(measured[i], target[i])) > params_.aligned)
      there = false;
  }
  state_.eta = state_.eta_inner = 0.0;
  state_.icr_velocity = {};
  if (there) {
    state_.steer = target;
    state_.icr = rest;
    state_.icr.eta = 0.0;
    state_.reconfiguring = false;
    state_.configured = true;  // the next target is reached by slewing: motion starts from here
  }
}

void MotionControl::run(const Icr& target, double eta_target, double dt) {
  const MotionControlParams& p = params_;
  const double angle = icr_angle(state_.icr, target);
  // The ICR's slew is a velocity on the sphere (tangent at state_.icr). Toward the target it turns to
  // it at once, its speed continuous; when the target moves behind it (a turn given up midway)
  // it brakes through zero at icr_brake first, rather than reversing in one tick (which sent
  // every steering set point from +0.4 to -0.4 rad/s in 40 ms: the wheels fell behind and
  // fought by 30 N).
  const double h[3] = {state_.icr.x, state_.icr.y, state_.icr.z};
  const double g[3] = {target.x, target.y, target.z};
  const double along = g[0] * h[0] + g[1] * h[1] + g[2] * h[2];
  double toward[3] = {g[0] - along * h[0], g[1] - along * h[1], g[2] - along * h[2]};
  const double norm = std::sqrt(toward[0] * toward[0] + toward[1] * toward[1] + toward[2] * toward[2]);
  // Accelerate to icr_rate toward the target, braking in time to land on it.
  const double wanted = std::min(p.icr_rate, std::sqrt(2.0 * p.icr_accel * angle));
  const double now = icr_speed();
  const double ahead = toward[0] * state_.icr_velocity[0] + toward[1] * state_.icr_velocity[1] + toward[2] * state_.icr_velocity[2];
  const double allowed = p.icr_accel * dt;
  if (ahead >= 0.0 || now <= allowed) {
    // Toward the target (or sideways): the slew turns to it at once, its speed continuous.
    const double speed = std::min(wanted, now + allowed);
    for (int k = 0; k < 3; ++k) state_.icr_velocity[k] = norm > 1e-12 ? toward[k] / norm * speed : 0.0;
  } else {
    // The target is behind: brake along the current slew first (icr_brake), then turn to it.
    const double brake = std::min(now, p.icr_brake * dt);
    for (int k = 0; k < 3; ++k) state_.icr_velocity[k] *= (now - brake) / now;
  }
  const double speed = icr_speed();
  bool moved = speed * dt <= 0.0;
  WheelArray steer{};
  if (!moved && angle <= speed * dt) {  // the target is within this tick's step: land on it
    if (follow(target, steer, dt)) {
      state_.icr = target;
      state_.steer = steer;
      state_.icr_velocity = {};
      moved = true;
    }
  }
  double step = speed * dt;
  for (int k = 0; k <= kBisections && !moved; ++k, step *= 0.5) {
    // Along the great circle of the velocity: h cos(s) + v_hat sin(s), the velocity carried along.
    const double c = std::cos(step), s = std::sin(step);
    Icr next{c * h[0] + s * state_.icr_velocity[0] / speed, c * h[1] + s * state_.icr_velocity[1] / speed,
             c * h[2] + s * state_.icr_velocity[2] / speed, 0.0};
    const double n = std::sqrt(dot(next, next));
    next.x /= n;
    next.y /= n;
    next.z /= n;
    if (follow(next, steer, dt)) {
      state_.icr = next;
      state_.steer = steer;
      for (int j = 0; j < 3; ++j) state_.icr_velocity[j] = c * state_.icr_velocity[j] - s * speed * h[j];
      moved = true;
    }
  }
  const bool blocked = !moved;
  if (blocked) state_.icr_velocity = {};
  // Speed along the ICR: the target's, unless the ICR cannot follow it; then brake to a stop
  // (reconfiguring at rest takes over).
  if (blocked) {
    const double brake = p.decel * dt;
    state_.eta = std::abs(state_.eta) <= brake ? 0.0 : state_.eta - std::copysign(brake, state_.eta);
    state_.eta_inner = state_.eta;
  } else {
    state_.eta = smooth(state_.eta, eta_target, dt);
  }
  // The set points for the (possibly unchanged) ICR: rate-limited, continuous.
  if (!blocked) return;
  WheelArray hold{};
  if (follow(state_.icr, hold, dt)) state_.steer = hold;
}

void MotionControl::restore(const MotionControlState& state) {
  state_ = state;
  has_direction_ = false;  // the directions follow from the set points again
}

const MotionControlOutput& MotionControl::step(const Twist& target, const Icr& rest, bool zero_target,
                                               bool standstill, const WheelArray& measured, double dt) {
  const double scale = kinematics_.icr_length_scale;
  const WheelArray before = state_.steer;
  if (state_.reconfiguring) {
    reconfigure(state_.reconfigure_to, measured, dt);
  } else if (zero_target && state_.eta != 0.0) {
    state_.configured = false;
    // Stop along the current ICR (smoothly: the twist was only just above the deadband).
    state_.eta = smooth(state_.eta, 0.0, dt);
    if (std::abs(state_.eta) < kStopped) state_.eta = 0.0;
    state_.icr_velocity = {};
  } else if (zero_target) {
    // At rest, take the mode's rest configuration (annex B).
    state_.configured = false;
    state_.icr_velocity = {};
    const WheelArray home = steer_for(rest, state_.steer);
    bool home_now = icr_angle(state_.icr, rest) < 1e-9;
    for (std::size_t i = 0; i < kNumWheels; ++i)
      home_now = home_now && std::abs(home[i] - state_.steer[i]) <= params_.aligned;
    if (standstill && !home_now) start_reconfiguring(rest, measured, dt);
  } else {
    Icr goal = icr_from_twist(target, scale);
    double eta_goal = goal.eta;
    if (dot(goal, state_.icr) < 0.0) {  // the same ICR line, driven the other way
      goal = {-goal.x, -goal.y, -goal.z, goal.eta};
      eta_goal = -eta_goal;
    }
    // From rest toward a distant ICR: turn the wheels first (slewing while moving would drive
    // along every ICR in between).
    // Only once per start: a target that keeps moving while the wheels turn (a planner's choice
    // at walking pace) must not keep the platform reconfiguring forever.
    if (std::abs(state_.eta) >= kStopped) state_.configured = false;
    // Set points that are not the current ICR's (the wheels as found at a reset) are made so
    // at rest first: no motion on axles that do not meet.
    const bool concurrent = concurrent_with(state_.icr);
    if (!concurrent && std::abs(state_.eta) < kStopped && standstill) {
      start_reconfiguring(icr_angle(state_.icr, goal) > params_.start_slew ? goal : state_.icr, measured, dt);
    } else if (!state_.configured && std::abs(state_.eta) < kStopped && standstill && icr_angle(state_.icr, goal) > params_.start_slew) {
      start_reconfiguring(goal, measured, dt);
    } else {
      run(goal, speed_preserving(goal, target, eta_goal), dt);
      // Held at the edge of the wheels' range with the target out of reach: at rest, the
      // wheels reconfigure for it (the motion waits, as after a mode change).
      if (!state_.configured && icr_speed() == 0.0 && std::abs(state_.eta) < kStopped && standstill &&
          icr_angle(state_.icr, goal) > 1e-6)
        start_reconfiguring(goal, measured, dt);
    }
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) state_.steer_rate[i] = (state_.steer[i] - before[i]) / dt;
  output();
  const Twist& done = state_.out.twist;
  state_.out.limited = !zero_target && std::abs(done.vx - target.vx) + std::abs(done.vy - target.vy) +
                                         std::abs(done.wz - target.wz) * scale > 1e-6;
  return state_.out;
}

void MotionControl::output() {
  const double scale = kinematics_.icr_length_scale;
  Icr signed_icr = state_.icr;
  signed_icr.eta = state_.eta;
  state_.out.twist = state_.eta == 0.0 ? Twist{} : twist_from_icr(signed_icr, scale);
  state_.out.icr = state_.icr;
  state_.out.icr.eta = std::abs(state_.eta);
  state_.out.reconfiguring = state_.reconfiguring;
  state_.out.wheels.steer_angle = state_.steer;
  if (!(has_direction_ && direction_steer_ == state_.steer)) {  // the wheels steered since: new directions
    for (std::size_t i = 0; i < kNumWheels; ++i) direction_[i] = rolling_direction(state_.steer[i]);
    direction_steer_ = state_.steer;
    has_direction_ = true;
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    // The contact B_i lies on the axle through the ICR: its velocity is along u(beta).
    const Vec2& u = direction_[i];
    const Vec2 b = contact_point(geometry_.wheels[i], u.x, u.y);
    const double bx = state_.out.twist.vx - state_.out.twist.wz * b.y, by = state_.out.twist.vy + state_.out.twist.wz * b.x;
    state_.out.wheels.wheel_speed[i] = (bx * u.x + by * u.y) / geometry_.wheel_radius;
  }
}

}  // namespace forceguide
