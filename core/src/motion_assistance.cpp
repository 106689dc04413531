#include "forceguide/motion_assistance.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void MotionAssistanceParams::validate() const {
  detail::require_positive(m_ttf, "MotionAssistanceParams.m_ttf");
  detail::require_positive(d_ttf, "MotionAssistanceParams.d_ttf");  // undamped, a push never stops
  detail::require_positive(j_rtf, "MotionAssistanceParams.j_rtf");
  detail::require_positive(d_rtf, "MotionAssistanceParams.d_rtf");
  detail::require_positive(v_max, "MotionAssistanceParams.v_max");
  if (v_max > 100.0) detail::fail("MotionAssistanceParams.v_max", "at most 100 m/s (beyond any platform)", v_max);
  detail::require_positive(w_max, "MotionAssistanceParams.w_max");
  if (w_max > 100.0) detail::fail("MotionAssistanceParams.w_max", "at most 100 rad/s", w_max);
}

double first_order_step(double x, double u, double m, double d, double dt) {
  if (d == 0.0) return x + u * dt / m;  // pure mass: the limit of the expression below
  // x(t+dt) = e^{-d dt/m} x + (1 - e^{-d dt/m}) u / d, exact under a zero-order hold on u.
  const double decay = std::exp(-d * dt / m);
  const double gain = -std::expm1(-d * dt / m) / d;
  return decay * x + gain * u;
}

double MotionAssistance::lag(double x, double u, double m, double d, double dt, LagGain& gain) {
  if (d == 0.0) return first_order_step(x, u, m, d, dt);
  const double g = gain(m / d, dt);  // first_order_step with its exponentials remembered
  return (1.0 - g) * x + g * u / d;
}

MotionAssistance::MotionAssistance(const MotionAssistanceParams& params) : params_(params) {
  params_.validate();
}

void MotionAssistance::reset() {
  state_ = next_ = {};
  proposed_ = false;
  saturated_ = false;
}

void MotionAssistance::restore(const MotionAssistanceState& state) {
  state_ = state;
  proposed_ = false;
}

void MotionAssistance::commit() {
  if (proposed_) state_ = next_;
  proposed_ = false;
}

Twist MotionAssistance::step(Mode mode, const Wrench& wrench, double dt) {
  const Twist twist = propose(mode, wrench, dt);
  commit();
  return twist;
}

namespace {
double saturate(double value, double limit, bool& saturated) {
  if (std::abs(value) <= limit) return value;
  saturated = true;
  return std::copysign(limit, value);
}
}  // namespace

Twist MotionAssistance::propose(Mode mode, const Wrench& wrench, double dt) {
  const MotionAssistanceParams& p = params_;
  saturated_ = false;
  // Eq. 4.18 along the mode's axis (Mode 1: thesis F'_APPy, our fx; Mode 2: the lateral force).
  const double force = mode == Mode::kForward ? wrench.fx : mode == Mode::kLateral ? wrench.fy : 0.0;
  double speed = mode == Mode::kRotation ? 0.0 : lag(state_.speed, force, p.m_ttf, p.d_ttf, dt, speed_gain_);
  double yaw_rate = lag(state_.yaw_rate, wrench.tz, p.j_rtf, p.d_rtf, dt, yaw_gain_);  // eq. 4.19
  // Clamping the state itself is the anti-windup: released at the limit, it decays at once.
  speed = saturate(speed, p.v_max, saturated_);
  yaw_rate = saturate(yaw_rate, p.w_max, saturated_);
  next_ = {speed, yaw_rate};
  proposed_ = true;

  Twist twist;
  if (mode == Mode::kForward) twist.vx = speed;
  if (mode == Mode::kLateral) twist.vy = speed;
  twist.wz = yaw_rate;
  return twist;
}

}  // namespace forceguide
