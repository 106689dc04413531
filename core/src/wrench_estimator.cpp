#include "forceguide/wrench_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "validation.hpp"

namespace forceguide {

void WrenchEstimatorParams::validate() const {
  detail::require_in_open_interval(torque_cutoff, 0.0, 1.0, "WrenchEstimatorParams.torque_cutoff");
  detail::require_positive(torque_ripple_db, "WrenchEstimatorParams.torque_ripple_db");
  detail::require_in_open_interval(accel_cutoff, 0.0, 1.0, "WrenchEstimatorParams.accel_cutoff");
  detail::require_positive(accel_ripple_db, "WrenchEstimatorParams.accel_ripple_db");
  detail::require_non_negative(c_acc, "WrenchEstimatorParams.c_acc");
  detail::require_non_negative(j_acc, "WrenchEstimatorParams.j_acc");
  detail::require_non_negative(steer_inertia, "WrenchEstimatorParams.steer_inertia");
  if (steer_inertia > 10.0)
    detail::fail("WrenchEstimatorParams.steer_inertia", "at most 10 kg m^2 (a wheel, not a vehicle)", steer_inertia);
  detail::require_positive(max_steer_accel, "WrenchEstimatorParams.max_steer_accel");
  detail::require_non_negative(slew_mass, "WrenchEstimatorParams.slew_mass");
  if (slew_mass > 1e4) detail::fail("WrenchEstimatorParams.slew_mass", "at most 10000 kg", slew_mass);
  detail::require_non_negative(slew_relaxation, "WrenchEstimatorParams.slew_relaxation");
  if (slew_relaxation > 10.0)
    detail::fail("WrenchEstimatorParams.slew_relaxation", "at most 10 s", slew_relaxation);
  detail::require_non_negative(t_dz, "WrenchEstimatorParams.t_dz");
  if (t_dz > 10.0) detail::fail("WrenchEstimatorParams.t_dz", "at most 10 N m (wider than any push's torque)", t_dz);
  if (!(t_dz_blend >= 0.0 && t_dz_blend <= 1.0))
    detail::fail("WrenchEstimatorParams.t_dz_blend", "in [0, 1] (a fraction of T_dz)", t_dz_blend);
  detail::require_positive(drive_time_constant, "WrenchEstimatorParams.drive_time_constant");
  detail::require_non_negative(speed_correction_hz, "WrenchEstimatorParams.speed_correction_hz");
  detail::require_non_negative(load_fight, "WrenchEstimatorParams.load_fight");
  if (load_fight > 10.0) detail::fail("WrenchEstimatorParams.load_fight", "at most 10 s/m", load_fight);
  detail::require_positive(push_height, "WrenchEstimatorParams.push_height");
  if (push_height > 10.0) detail::fail("WrenchEstimatorParams.push_height", "at most 10 m", push_height);
  detail::require_non_negative(inertia_height, "WrenchEstimatorParams.inertia_height");
  if (inertia_height > 10.0)
    detail::fail("WrenchEstimatorParams.inertia_height", "at most 10 m", inertia_height);
  detail::require_non_negative(creep_damping, "WrenchEstimatorParams.creep_damping");
  if (creep_damping > 1e6)
    detail::fail("WrenchEstimatorParams.creep_damping", "at most 1e6 N s/m", creep_damping);
  detail::require_positive(steer_stiffness, "WrenchEstimatorParams.steer_stiffness");
  detail::require_non_negative(rho, "WrenchEstimatorParams.rho");
  if (rho > 1e3) detail::fail("WrenchEstimatorParams.rho", "at most 1000", rho);
  detail::require_positive(force_noise, "WrenchEstimatorParams.force_noise");
  detail::require_positive(prior_force, "WrenchEstimatorParams.prior_force");
  detail::require_positive(prior_torque, "WrenchEstimatorParams.prior_torque");
  detail::require_in_open_interval(min_resolution, 0.0, 1.0, "WrenchEstimatorParams.min_resolution");
  detail::require_positive(model_tolerance, "WrenchEstimatorParams.model_tolerance");
  detail::require_non_negative(model_settle_time, "WrenchEstimatorParams.model_settle_time");

}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStaticsTolerance = 2e-3;  // [rad] G is recomputed when a wheel turned more
// [m/s] ... and the load fight when a wheel's rolling speed changed more (under 0.1 N of fight
// per wheel for a 30 N push)
constexpr double kSpeedTolerance = 2e-2;

// A symmetric 3x3 matrix, inverted by its adjugate (positive definite here: no pivoting needed).
struct Sym3 {
  double m[3][3] = {};
  /// relative: the determinant must exceed this times the cube of the trace (round-off of an
  /// exactly singular matrix); 0 accepts any non-zero finite determinant.
  bool invert(Sym3& out, double relative = 0.0) const {
    const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    // Singular to round-off, relative to the matrix's scale (a fixed bound would pass the
    // round-off determinant of an exactly singular matrix).
    const double scale = std::abs(m[0][0]) + std::abs(m[1][1]) + std::abs(m[2][2]);
    if (!std::isfinite(det) || !(std::abs(det) > std::max(1e-300, relative * scale * scale * scale))) return false;
    const double inv = 1.0 / det;
    out.m[0][0] = c00 * inv;
    out.m[0][1] = out.m[1][0] = c01 * inv;
    out.m[0][2] = out.m[2][0] = c02 * inv;
    out.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv;
    out.m[1][2] = out.m[2][1] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv;
    out.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv;
    return true;
  }
};

// Rows of wheel i in twist coordinates (vx, vy, wz): the contact's velocity along its rolling
// direction (a) and along its axle (l), for the contact B_i at steering angle beta.
void contact_rows(const WheelGeometry& wheel, double beta, double a[3], double l[3]) {
  const double c = std::cos(beta), s = std::sin(beta);
  const Vec2 b = contact_point(wheel, beta);
  a[0] = c;
  a[1] = s;
  a[2] = b.x * s - b.y * c;
  l[0] = -s;
  l[1] = c;
  l[2] = b.x * c + b.y * s;
}

// Moment balance of wheel i about its steering axis (eq. A.7 with our sign convention): the
// actuator's torque tau_i cancels the moment of the ground force at B_i, and only its rolling
// component f_i has an arm: tau_i = arm_side_i * L_arm_i * f_i.
double rolling_force_from_torque(const WheelGeometry& wheel, double torque) {
  return torque / (wheel.arm_side * wheel.arm);
}

double angle_step(double now, double before) { return wrap_angle(now - before); }

// Eq. 4.4: a dead zone (not a shift) against the harmonic drive's residual torques, its edge
// blended over (1 -+ blend) T_dz so that a torque near T_dz is not a step (blend 0: the thesis's).
double dead_zone(double torque, double threshold, double blend) {
  const double magnitude = std::abs(torque);
  const double low = (1.0 - blend) * threshold, high = (1.0 + blend) * threshold;
  if (!(magnitude > low)) return 0.0;  // NaN included
  if (magnitude >= high) return torque;
  const double x = (magnitude - low) / (high - low);
  return torque * x * x * (3.0 - 2.0 * x);
}


}  // namespace

namespace {
struct ContactRows {
  double a[kNumWheels][3];
  double l[kNumWheels][3];
};

ContactRows rows_of(const Geometry& geometry, const WheelArray& steer_angle) {
  ContactRows rows;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    contact_rows(geometry.wheels[i], steer_angle[i], rows.a[i], rows.l[i]);
  return rows;
}

// G for the rows, with wheel i's lateral stiffness rho * lateral[i].
Statics statics_of(const ContactRows& rows, double rho, const WheelArray& weights) {
  // Quasi-statics of the chassis on four contacts of stiffness k (rolling) and rho k (axle):
  // a small displacement d (in twist coordinates) moves contact i by a_i.d along u_i and l_i.d
  // along n_i, the ground answers -k (a_i.d) and -rho k (l_i.d), and equilibrium with the
  // applied wrench w is S d = w / k, S = A^T A + rho L^T L. The rolling forces are
  // f = -k A d = -A S^-1 w = G w (k cancels).
  const auto& a = rows.a;
  const auto& l = rows.l;
  Sym3 rolling, lateral;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        rolling.m[r][c] += a[i][r] * a[i][c];
        lateral.m[r][c] += weights[i] * l[i][r] * l[i][c];
      }
  auto combine = [&](double k) {
    Sym3 s;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) s.m[r][c] = rolling.m[r][c] + k * lateral.m[r][c];
    return s;
  };
  auto g_of = [&](double k, Statics& g) {
    Sym3 inv;
    if (!combine(k).invert(inv, 1e-9)) return false;
    for (std::size_t i = 0; i < kNumWheels; ++i)
      for (int c = 0; c < 3; ++c)
        g.g[i][c] = -(a[i][0] * inv.m[0][c] + a[i][1] * inv.m[1][c] + a[i][2] * inv.m[2][c]);
    return true;
  };
  Statics out;
  if (g_of(rho, out)) return out;
  // rho ~ 0 with parallel wheels: S is (nearly) singular along the axles' common direction,
  // which no rolling force sees, yet G has a finite limit there (set by the lateral rows).
  // G is smooth in rho: evaluated at two small stiffnesses and extrapolated linearly to rho,
  // the truncation error is O(eps^2) and the round-off O(1e-16 / eps).
  const double trace_a = rolling.m[0][0] + rolling.m[1][1] + rolling.m[2][2];
  const double trace_l = lateral.m[0][0] + lateral.m[1][1] + lateral.m[2][2];
  if (!(trace_l > 0.0)) return Statics{};
  const double eps = 1e-5 * trace_a / trace_l;
  Statics g1, g2;
  if (!g_of(eps, g1) || !g_of(2.0 * eps, g2)) return Statics{};
  const double t = (rho - eps) / eps;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int c = 0; c < 3; ++c) out.g[i][c] = g1.g[i][c] + t * (g2.g[i][c] - g1.g[i][c]);
  return out;
}
}  // namespace

Statics statics_matrix(const Geometry& geometry, const WheelArray& steer_angle, double rho) {
  return statics_of(rows_of(geometry, steer_angle), rho, WheelArray{1.0, 1.0, 1.0, 1.0});
}

namespace {
// How a horizontal push (fx, fy) at `height` above the floor changes the contacts' normal
// loads: the chassis is rigid on four equal vertical springs, so dN_i = n0 + n1 x_i + n2 y_i
// (B_i = (x_i, y_i), from the contact rows) with sum dN_i = 0, sum dN_i x_i = height fx,
// sum dN_i y_i = height fy. Returns false for contacts on one line (no valid geometry has them).
bool load_transfer(const double a[kNumWheels][3], const double l[kNumWheels][3], double height,
                   double out[kNumWheels][2]) {
  double m[kNumWheels][3];
  Sym3 mtm;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    // B_i from its rows (a = (c, s, x s - y c), l = (-s, c, x c + y s)): no trigonometry
    m[i][0] = 1.0;
    m[i][1] = a[i][2] * a[i][1] + l[i][2] * a[i][0];
    m[i][2] = l[i][2] * a[i][1] - a[i][2] * a[i][0];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mtm.m[r][c] += m[i][r] * m[i][c];
  }
  Sym3 inv;
  if (!mtm.invert(inv, 1e-9)) return false;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int k = 0; k < 2; ++k)
      out[i][k] = height * (m[i][0] * inv.m[0][k + 1] + m[i][1] * inv.m[1][k + 1] + m[i][2] * inv.m[2][k + 1]);
  return true;
}

// Not in the thesis. A loaded tyre rolls on a smaller radius, so at rolling speed s_i wheel i
// would go slower by load_fight s_i dN_i / k than its drive's set point: a prescribed
// mismatch delta_i along u_i that the velocity servos (stiffness k) and the contacts' creep
// share as they share a push. With the chassis displaced by d: f = k (delta - A d) and
// S d = A^T delta, so the rolling forces of the fight are k (I - A S^-1 A^T) delta =
// (I + G A^T) k delta (docs/physics.md). Linear in the push through dN: G' = G + F. The parts
// that depend on the angles alone (the projection I + G A^T and dN per unit push) are kept.
LoadFightBasis load_fight_basis(const double a[kNumWheels][3], const double l[kNumWheels][3], const Statics& g,
                                double height) {
  LoadFightBasis basis;
  basis.valid = load_transfer(a, l, height, basis.transfer);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (std::size_t j = 0; j < kNumWheels; ++j)
      basis.project[i][j] = (i == j ? 1.0 : 0.0) + g.g[i][0] * a[j][0] + g.g[i][1] * a[j][1] + g.g[i][2] * a[j][2];
  return basis;
}

void add_load_fight(const LoadFightBasis& basis, const WheelArray& rolling_speed, double load_fight, Statics& g) {
  if (!(load_fight > 0.0) || !basis.valid) return;
  double source[kNumWheels][2];  // k delta per unit of fx and fy: the loaded wheel lags
  for (std::size_t j = 0; j < kNumWheels; ++j) {
    const double s = std::isfinite(rolling_speed[j]) ? rolling_speed[j] : 0.0;
    for (int k = 0; k < 2; ++k) source[j][k] = -load_fight * s * basis.transfer[j][k];
  }
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (std::size_t j = 0; j < kNumWheels; ++j)
      for (int k = 0; k < 2; ++k) g.g[i][k] += basis.project[i][j] * source[j][k];
}
}  // namespace

Statics push_statics_matrix(const Geometry& geometry, const WheelArray& steer_angle,
                            const WheelArray& rolling_speed, double rho, double load_fight, double height) {
  const ContactRows rows = rows_of(geometry, steer_angle);
  Statics out = statics_of(rows, rho, WheelArray{1.0, 1.0, 1.0, 1.0});
  add_load_fight(load_fight_basis(rows.a, rows.l, out, height), rolling_speed, load_fight, out);
  return out;
}

Wrench wrench_from_steer_torques(const Geometry& geometry, const WheelArray& steer_torque,
                                 const WheelArray& steer_angle) {
  // F'_APP = -sum_i f_i u_i (eq. 4.16: thesis F'_APPy = fx, F'_APPx = -fy);
  // T'_APP = -sum_i f_i (B_i x u_i)_z (eq. 4.17 with L_arm where the text prints D).
  Wrench w;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double f = rolling_force_from_torque(geometry.wheels[i], steer_torque[i]);
    double a[3], l[3];
    contact_rows(geometry.wheels[i], steer_angle[i], a, l);
    w.fx -= f * a[0];
    w.fy -= f * a[1];
    w.tz -= f * a[2];
  }
  return w;
}

WrenchEstimator::WrenchEstimator(const Geometry& geometry, const WrenchEstimatorParams& params)
    : geometry_(geometry), params_(params), odometry_(geometry, KinematicsParams{}) {
  geometry_.validate();
  params_.validate();
  torque_coefficients_ = design_cheby1_lowpass(params_.torque_cutoff, params_.torque_ripple_db, true);  // eq. 4.2
  accel_coefficients_ = design_lowpass(params_.accel_filter, params_.accel_cutoff, params_.accel_ripple_db);
  // The sensed mass: C_acc = L_arm r m / 4 per wheel (docs/physics.md), with the mean arm.
  double arm = 0.0;
  for (const WheelGeometry& w : geometry_.wheels) arm += w.arm / static_cast<double>(kNumWheels);
  mass_ = 4.0 * params_.c_acc / (geometry_.wheel_radius * arm);
}

void WrenchEstimator::reset() { restore(WrenchEstimatorState{}); }

void WrenchEstimator::restore(const WrenchEstimatorState& state) {
  state_ = state;
  rolling_speed_ = {};
  if (!state_.has_statics) return;
  solve_angles();  // what update_statics solved for these angles and speeds, to the bit
  solve_push();
}

void WrenchEstimator::skip(const WheelCommand& executing, const Twist& twist, double dt) {
  if (state_.started && std::isfinite(dt) && dt > 0.0) advance_models(nullptr, executing, twist, nullptr, dt);
}

void WrenchEstimator::advance_models(const Frame* frame, const WheelCommand& executing, const Twist& twist,
                                     const Twist* odometry, double dt) {
  // frame, odometry: the accepted sample (nullptr: a rejected one; the models then run on the
  // command alone). The models follow what the platform was told to do, through the drive's
  // lag: noise-free, and checked against the measurement rather than driven by it.
  const double tau = params_.drive_time_constant;
  if (!state_.started) {
    state_.steer_model = frame->steer_angle;
    state_.steer_model_rate = {};
    state_.twist_model = *odometry;
  }
  const double steer_gain = steer_gain_(tau, dt);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    // The steering set points reach the wheels through the lag; the model's rate is the
    // steering-coupled spin of the offset wheel (its contact moves by -arm_side L_arm beta_dot
    // along u), which the odometry removes. The measured angle is not differentiated: an
    // encoder differentiated turns its noise into speed.
    const double before = state_.steer_model[i], rate_before = state_.steer_model_rate[i];
    const double target = before + angle_step(executing.steer_angle[i], before);
    state_.steer_model[i] = wrap_angle(lag_toward(before, target, steer_gain));
    state_.steer_model_rate[i] = state_.started ? angle_step(state_.steer_model[i], before) / dt : 0.0;
    // Bounded, and never a NaN (a first frame's absurd angle makes an infinite rate once): the
    // filters below must not hold one.
    const double bound = params_.max_steer_accel, accel = (state_.steer_model_rate[i] - rate_before) / dt;
    state_.steer_model_accel[i] = state_.started && std::isfinite(accel) ? std::clamp(accel, -bound, bound) : 0.0;
  }
  // The chassis: the executed twist through the lag, corrected toward the odometry at
  // speed_correction_hz; its rate of change is the acceleration of eq. 4.3.
  const double k = odometry != nullptr ? 2.0 * kPi * params_.speed_correction_hz : 0.0;
  const double rate = 1.0 / tau + k;
  const Twist before = state_.twist_model;
  const double twist_gain = twist_gain_(1.0 / rate, dt);
  auto follow = [&](double model, double command, double measured) {
    const double goal = (command / tau + k * measured) / rate;
    return lag_toward(model, goal, twist_gain);
  };
  const Twist measured = odometry != nullptr ? *odometry : before;
  state_.twist_model = {follow(before.vx, twist.vx, measured.vx), follow(before.vy, twist.vy, measured.vy),
                  follow(before.wz, twist.wz, measured.wz)};
  // The model holds only while the platform does what it was told. When it does not (a safe
  // stop on wheels that brake at their own rate, a stalled or slipping wheel), the model would
  // invent an acceleration, and eq. 4.3 a push: the model follows the odometry instead, adds
  // no acceleration (a re-synchronisation is no motion), and the estimate is flagged (the
  // Controller does not act on it) until the platform does what it is told again.
  if (odometry != nullptr) {
    const double off = std::max(norm(state_.twist_model.vx - measured.vx, state_.twist_model.vy - measured.vy),
                                std::abs(state_.twist_model.wz - measured.wz) * kinematics_scale_);
    const bool off_model = off > params_.model_tolerance || state_.expect_mismatch;
    state_.expect_mismatch = false;
    if (off_model) {
      state_.mismatch_left = params_.model_settle_time + dt;
      state_.twist_model = measured;
    }
    state_.mismatch_left = std::max(0.0, state_.mismatch_left - dt);
    state_.model_mismatch = off_model || state_.mismatch_left > 0.0;
  }
  state_.accel_raw = state_.started && !state_.model_mismatch
                   ? Twist{(state_.twist_model.vx - before.vx) / dt, (state_.twist_model.vy - before.vy) / dt,
                           (state_.twist_model.wz - before.wz) / dt}
                   : Twist{};
  state_.started = true;
}

void WrenchEstimator::update_statics(const WheelArray& steer_angle) {
  // G depends on the steering angles only: recomputed when a wheel has turned by more than
  // kStaticsTolerance (G changes by ~1e-3 relative per mrad); the push's G' also on the
  // rolling speeds (the load fight), recomputed when one changed by more than kSpeedTolerance.
  const WrenchEstimatorParams& p = params_;
  double turned = 0.0;
  if (state_.has_statics)
    for (std::size_t i = 0; i < kNumWheels; ++i)
      turned = std::max(turned, std::abs(steer_angle[i] - state_.statics_steer[i]));
  const bool new_angles = !state_.has_statics || turned > kStaticsTolerance;
  if (new_angles) {
    state_.statics_steer = steer_angle;
    solve_angles();
  }
  // The contacts' rolling speeds of the model's twist (noise-free, as for eq. 4.3): the load
  // fight's, the slew's and the compliance steer's.
  const Twist& v = state_.twist_model;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double* a = rolling_rows_[i];
    rolling_speed_[i] = a[0] * v.vx + a[1] * v.vy + a[2] * v.wz;
  }
  WheelArray speed{};
  double sped = 0.0;
  if (p.load_fight > 0.0) {
    speed = rolling_speed_;
    for (std::size_t i = 0; i < kNumWheels; ++i) sped = std::max(sped, std::abs(speed[i] - state_.statics_speed[i]));
  }
  if (state_.has_statics && !new_angles && !(sped > kSpeedTolerance)) return;
  state_.has_statics = true;
  state_.statics_speed = speed;
  solve_push();
}

void WrenchEstimator::solve_angles() {
  const ContactRows rows = rows_of(geometry_, state_.statics_steer);
  statics_ = statics_of(rows, params_.rho, WheelArray{1.0, 1.0, 1.0, 1.0});
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int r = 0; r < 3; ++r) {
      rolling_rows_[i][r] = rows.a[i][r];
      axle_rows_[i][r] = rows.l[i][r];
    }
  fight_basis_.valid = false;  // recomputed when the wheels roll
}

void WrenchEstimator::solve_push() {
  const WrenchEstimatorParams& p = params_;
  const WheelArray& speed = state_.statics_speed;  // all 0 without a load fight
  bool rolling = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) rolling = rolling || speed[i] != 0.0;
  push_statics_ = statics_;
  if (rolling) {
    if (!fight_basis_.valid) fight_basis_ = load_fight_basis(rolling_rows_, axle_rows_, statics_, p.push_height);
    add_load_fight(fight_basis_, speed, p.load_fight, push_statics_);
  }
  const Statics& st = push_statics_;
  // Bayesian least squares of f = G w + noise (noise std force_noise per wheel) with the prior
  // w ~ N(0, diag(prior_force^2, prior_force^2, prior_torque^2)): posterior covariance
  // P = (G^T G / s^2 + Lambda^-1)^-1 and mean E f, E = P G^T / s^2. A direction the rolling
  // forces do not see keeps its prior variance (resolution 0) and its mean shrinks to 0.
  const double noise2 = p.force_noise * p.force_noise;
  const double prior[3] = {p.prior_force * p.prior_force, p.prior_force * p.prior_force,
                           p.prior_torque * p.prior_torque};
  Sym3 info;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) info.m[r][c] += st.g[i][r] * st.g[i][c] / noise2;
  for (int r = 0; r < 3; ++r) info.m[r][r] += 1.0 / prior[r];
  Sym3 cov;
  if (!info.invert(cov)) {  // cannot happen with a positive prior; stay silent rather than guess
    for (int r = 0; r < 3; ++r) {
      for (std::size_t i = 0; i < kNumWheels; ++i) gain_[r][i] = 0.0;
      std_[r] = std::sqrt(prior[r]);
      resolution_[r] = 0.0;
    }
    return;
  }
  for (int r = 0; r < 3; ++r) {
    for (std::size_t i = 0; i < kNumWheels; ++i)
      gain_[r][i] = (cov.m[r][0] * st.g[i][0] + cov.m[r][1] * st.g[i][1] + cov.m[r][2] * st.g[i][2]) / noise2;
    std_[r] = std::sqrt(cov.m[r][r]);
    resolution_[r] = 1.0 - cov.m[r][r] / prior[r];
  }
}

void WrenchEstimator::solve_statics() {
  const WrenchEstimatorParams& p = params_;
  const Statics& st = push_statics_;
  double w[3];
  for (int r = 0; r < 3; ++r) {
    w[r] = 0.0;
    for (std::size_t i = 0; i < kNumWheels; ++i) w[r] += gain_[r][i] * state_.estimate.rolling_force[i];
  }
  double misfit = 0.0;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double e = state_.estimate.rolling_force[i] - (st.g[i][0] * w[0] + st.g[i][1] * w[1] + st.g[i][2] * w[2]);
    state_.estimate.misfit[i] = e;
    misfit += e * e;
  }
  state_.estimate.residual = std::sqrt(misfit / kNumWheels);
  std::uint32_t seen = kAxisNone;
  double reported[3];
  for (int r = 0; r < 3; ++r) {
    const bool ok = resolution_[r] >= p.min_resolution;
    if (ok) seen |= 1u << r;
    reported[r] = ok ? w[r] : 0.0;  // unknown, never a guess
  }
  state_.estimate.wrench = {reported[0], reported[1], reported[2]};
  state_.estimate.std = {std_[0], std_[1], std_[2]};
  state_.estimate.resolution = {resolution_[0], resolution_[1], resolution_[2]};
  state_.estimate.observable = seen;
}

const WrenchEstimate& WrenchEstimator::step(const Frame& frame, double dt) {
  // No command known: the models follow the measurement itself.
  WheelCommand follow;
  follow.steer_angle = frame.steer_angle;
  follow.wheel_speed = frame.wheel_speed;
  const Twist odometry = odometry_of(frame);
  return step(frame, follow, odometry, odometry, dt);
}

Wrench WrenchEstimator::slew_wrench(double dt) {
  // Not in the thesis. While the ICR moves, each rolling wheel's heading turns (beta_dot_i) and
  // its tyre is pushed across its axle by k v_i beta_dot_i; the contacts balance those pushes
  // among themselves through the same compliances as a push, so the rolling forces they make
  // are G of the wrench rho k L^T (v beta_dot), and it is subtracted with the inertial wrench
  // (docs/physics.md: 98 % of the fight in every simulated ICR change, at one k).
  double source[3] = {0.0, 0.0, 0.0};
  const double scale = params_.rho * params_.slew_mass;
  if (scale > 0.0) {
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double push = scale * rolling_speed_[i] * state_.steer_model_rate[i];
      for (int r = 0; r < 3; ++r) source[r] += axle_rows_[i][r] * push;
    }
    // A model that jumped (a first frame's absurd angle) is no fight: nothing enters the filters.
    if (!(std::isfinite(source[0]) && std::isfinite(source[1]) && std::isfinite(source[2])))
      source[0] = source[1] = source[2] = 0.0;
  }
  // The tyres' forces build up behind the heading (their relaxation), then reach the sensors.
  const double gain = slew_gain_(params_.slew_relaxation, dt);
  for (int r = 0; r < 3; ++r) state_.slew_source[r] = lag_toward(state_.slew_source[r], source[r], gain);
  const BiquadCoefficients& c = accel_coefficients_;
  std::array<BiquadState, 3>& filter = state_.slew_filter;
  const std::array<double, 3>& lagged = state_.slew_source;
  const Wrench out{biquad_step(c, filter[0], lagged[0]), biquad_step(c, filter[1], lagged[1]),
                   biquad_step(c, filter[2], lagged[2])};
  if (std::isfinite(out.fx) && std::isfinite(out.fy) && std::isfinite(out.tz)) return out;
  state_.slew_filter = {};  // an overflow restarts the filters, never stays
  state_.slew_source = {};
  return {};
}

Wrench WrenchEstimator::creep_wrench(const WheelArray& torque) const {
  // Not in the thesis. Each DEA yields to the moment it carries: wheel i heads off its set point
  // by -tau_i / K, and rolling at s_i its tyre slides across its axle at s_i tau_i / K, which the
  // floor resists by creep_damping times that. The contacts balance those pushes among
  // themselves as they balance a push, so the rolling forces they make are G of their wrench,
  // subtracted like the slew's (docs/physics.md: a lateral push in Mode 2 read as a couple).
  const double scale = params_.creep_damping / params_.steer_stiffness;
  if (!(scale > 0.0)) return {};
  double source[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double push = scale * rolling_speed_[i] * torque[i];
    for (int r = 0; r < 3; ++r) source[r] += axle_rows_[i][r] * push;
  }
  const Wrench out{source[0], source[1], source[2]};
  return std::isfinite(out.fx) && std::isfinite(out.fy) && std::isfinite(out.tz) ? out : Wrench{};
}

Twist WrenchEstimator::odometry_of(const Frame& frame) const {
  WheelArray rolling{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = geometry_.wheels[i];
    rolling[i] = frame.wheel_speed[i] + w.arm_side * w.arm * state_.steer_model_rate[i] / geometry_.wheel_radius;
  }
  return odometry_.to_twist(frame.steer_angle, rolling);
}

const WrenchEstimate& WrenchEstimator::step(const Frame& frame, const WheelCommand& executing, const Twist& twist,
                                            const Twist& odometry, double dt) {
  advance_models(&frame, executing, twist, &odometry, dt);
  // The chassis's acceleration at P in the robot frame (a rotating frame: the centripetal
  // terms), filtered like the torques so that eq. 4.3 subtracts signals of equal delay.
  const BiquadCoefficients& c = accel_coefficients_;
  std::array<BiquadState, 3>& filter = state_.accel_filter;
  const Twist& raw = state_.accel_raw;
  Twist a{biquad_step(c, filter[0], raw.vx), biquad_step(c, filter[1], raw.vy), biquad_step(c, filter[2], raw.wz)};
  if (!(std::isfinite(a.vx) && std::isfinite(a.vy) && std::isfinite(a.wz))) {
    // The caller checks the inputs' range; should a value still overflow a filter, it restarts
    // rather than hold an infinity (or a NaN) forever.
    state_.accel_filter = {};
    state_.twist_model = odometry;
    a = {};
  }
  const Twist& v = state_.twist_model;
  state_.estimate.accel = {a.vx - v.wz * v.vy, a.vy + v.wz * v.vx, a.wz};
  update_statics(frame.steer_angle);
  const Statics& st = statics_;
  state_.estimate.slew_wrench = slew_wrench(dt);
  WheelArray filtered{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    filtered[i] = biquad_step(torque_coefficients_, state_.torque_filter[i], frame.steer_torque[i]);  // eq. 4.2
    if (!std::isfinite(filtered[i])) {
      state_.torque_filter[i] = {};
      filtered[i] = 0.0;
    }
  }
  state_.estimate.creep_wrench = creep_wrench(filtered);
  const Wrench& slew = state_.estimate.slew_wrench;
  const Wrench& creep = state_.estimate.creep_wrench;
  const double inertia[3] = {mass_ * state_.estimate.accel.vx + slew.fx + creep.fx,
                             mass_ * state_.estimate.accel.vy + slew.fy + creep.fy,
                             params_.j_acc * state_.estimate.accel.wz + slew.tz + creep.tz};
  // The sensed mass accelerated at inertia_height loads the wheels as a push there would: the
  // drives' load fight of G' (linear in the height) for its M a, on top of G's share.
  const double lever = params_.inertia_height / params_.push_height;
  const double pushed[2] = {lever * mass_ * state_.estimate.accel.vx, lever * mass_ * state_.estimate.accel.vy};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& wheel = geometry_.wheels[i];
    // Not in the thesis: the DEA also turns the wheel itself, and I beta_ddot of its torque is
    // no ground force (0.065 N m, a 0.7 N push per wheel, as a reconfiguration at rest starts).
    const double steering =
        params_.steer_inertia * biquad_step(c, state_.steer_accel_filter[i], state_.steer_model_accel[i]);
    state_.estimate.steer_inertial[i] = steering;
    // Eq. 4.3: accelerating the chassis by a takes the wrench M a from the ground, which the
    // contacts share as they share a push: G (-M a) of it along the rolling directions.
    const double* fight = push_statics_.g[i];
    const double inertial = -(st.g[i][0] * inertia[0] + st.g[i][1] * inertia[1] + st.g[i][2] * inertia[2]) -
                            ((fight[0] - st.g[i][0]) * pushed[0] + (fight[1] - st.g[i][1]) * pushed[1]);
    const double net = dead_zone(filtered[i] - steering - wheel.arm_side * wheel.arm * inertial, params_.t_dz, params_.t_dz_blend);  // eq. 4.4
    state_.estimate.torque_filtered[i] = filtered[i];
    state_.estimate.inertial_force[i] = inertial;
    state_.estimate.torque_net[i] = net;
    state_.estimate.rolling_force[i] = rolling_force_from_torque(wheel, net);
  }
  solve_statics();
  return state_.estimate;
}

}  // namespace forceguide
