// Tests of the applied-wrench estimator (thesis section 4.5.1). The expectations come from the
// statics of the wheels and the chassis, derived here (REP-103, wheel order FL, RL, RR, FR):
//   contact   B_i = A_i + s_i a (-sin b_i, cos b_i)      (s_i = arm_side, a = arm)
//   wheel i   tau_i + ((B_i - A_i) x F_gnd_i)_z = 0; with F_gnd_i = f_i u_i + l_i n_i only the
//             rolling component has a moment: tau_i = s_i a f_i (n x u = -1).
//   chassis   F_app = -sum f_i u_i,   T_app = -sum (B_i x f_i u_i)_z  (lateral forces ignored:
//             the thesis's statics, rho = 0; the compliance-aware G(beta, rho) the estimator
//             now uses by default is tested against a brute-force solve in test_statics.cpp).
// Test cases pick ground-truth rolling forces f_i, make the steering torques from the wheel
// statics, and compare the estimate with the wrench from the chassis statics. The chassis-level
// inertial compensation is checked against d'Alembert: a chassis of mass m = 4 C_acc / (r L_arm)
// and yaw inertia J accelerating by a takes the wrench (m a, J wz_dot) from the ground, which
// loads the contacts as an applied wrench -(m a, J wz_dot) would (rolling forces from the
// brute-force compliance solve of test_support.hpp).
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "forceguide/wrench_estimator.hpp"

namespace {

using forceguide::Frame;
using forceguide::Geometry;
using forceguide::kNumWheels;
using forceguide::WheelArray;
using forceguide::Wrench;
using forceguide::WrenchEstimate;
using forceguide::WrenchEstimator;
using forceguide::WrenchEstimatorParams;
using forceguide::Twist;
using forceguide::WheelCommand;

constexpr double kPi = 3.14159265358979323846;
constexpr double kL = 0.2501;   // L_diag of AZIMUT-3
constexpr double kArm = 0.0903; // L_arm
constexpr double kSide[4] = {+1.0, +1.0, -1.0, -1.0};  // left wheels +1, right wheels -1

// Mode-3 wheel angles: rolling direction tangent to the circle through the axes, in [-90, 90].
const WheelArray kTangent{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};
const WheelArray kParallelX{0.0, 0.0, 0.0, 0.0};

// Steering torques of the wheel statics: tau_i = s_i a f_i.
WheelArray torques_from_rolling(const Geometry& g, const WheelArray& f) {
  WheelArray tau{};
  for (std::size_t i = 0; i < kNumWheels; ++i) tau[i] = g.wheels[i].arm_side * g.wheels[i].arm * f[i];
  return tau;
}

Wrench wrench_from_rolling(const Geometry& g, const WheelArray& f, const WheelArray& beta) {
  return forceguide::testing::wrench_balanced_by(g, f, beta);
}

void expect_wrench_near(const Wrench& got, const Wrench& want, double tol, const std::string& what = "") {
  EXPECT_NEAR(got.fx, want.fx, tol) << what;
  EXPECT_NEAR(got.fy, want.fy, tol) << what;
  EXPECT_NEAR(got.tz, want.tz, tol) << what;
}

Frame frame_of(const WheelArray& tau, const WheelArray& beta, const WheelArray& speed = {}) {
  Frame f;
  f.steer_torque = tau;
  f.steer_angle = beta;
  f.wheel_speed = speed;
  return f;
}

using forceguide::testing::expect_invalid;

// The thesis's estimator: rigid rolling-only statics (rho = 0) and a measurement far sharper
// than the prior, so that the Bayesian estimate is the plain inverse w = -A^T f. By design the
// defaults are now compliance-aware (rho = 2) with a prior that shrinks every estimate a little.
WrenchEstimatorParams thesis_params() {
  WrenchEstimatorParams p;
  p.rho = 0.0;
  p.load_fight = 0.0;
  p.creep_damping = 0.0;
  p.force_noise = 1e-4;
  p.t_dz_blend = 0.0;  // eq. 4.4's step
  return p;
}

using forceguide::testing::wheel_speeds_for;

// The sensed mass of the estimator's documented model: C_acc = L_arm r m / 4 per wheel.
double sensed_mass(const Geometry& g, const WrenchEstimatorParams& p) {
  return 4.0 * p.c_acc / (g.wheel_radius * g.wheels[0].arm);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The statics alone: wrench_from_steer_torques.

// A forward push F at P with parallel wheels: the ground holds it with f_i = -F/4 on each wheel,
// so tau = a F/4 (-1, -1, +1, +1): left and right wheels twist opposite ways. Estimate (F, 0, 0).
TEST(WrenchStatics, ForwardPushParallelWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = 12.0;
  const WheelArray tau{-kArm * F / 4, -kArm * F / 4, kArm * F / 4, kArm * F / 4};
  const Wrench w = forceguide::wrench_from_steer_torques(g, tau, kParallelX);
  expect_wrench_near(w, {F, 0.0, 0.0}, 1e-12);
}

// A backward pull is the same with every sign reversed.
TEST(WrenchStatics, BackwardPullParallelWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = -5.0;
  const WheelArray tau{-kArm * F / 4, -kArm * F / 4, kArm * F / 4, kArm * F / 4};
  expect_wrench_near(forceguide::wrench_from_steer_torques(g, tau, kParallelX), {F, 0.0, 0.0}, 1e-12);
}

// Wheels parallel to y (Mode 2): a push F along +y is held by f_i = -F/4; tau = s_i a (-F/4).
TEST(WrenchStatics, LateralPushWheelsAlongY) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = 7.0;
  const WheelArray beta{kPi / 2, kPi / 2, kPi / 2, kPi / 2};
  const WheelArray tau{-kArm * F / 4, -kArm * F / 4, kArm * F / 4, kArm * F / 4};
  expect_wrench_near(forceguide::wrench_from_steer_torques(g, tau, beta), {0.0, F, 0.0}, 1e-12);
}

// Tangent wheels (Mode 3): the contacts are radial, |PB_i| = L + a, and rolling forces
// f = g (1, 1, -1, -1) cancel as forces but all push clockwise on the ground side, so the
// applied couple is T = 4 g (L + a); tau_i = s_i a f_i = a g for every wheel. Four equal torques
// mean a pure couple, no force.
TEST(WrenchStatics, PureCoupleTangentWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const double T = 2.0;
  const double tau0 = kArm * T / (4.0 * (kL + kArm));
  const Wrench w = forceguide::wrench_from_steer_torques(g, {tau0, tau0, tau0, tau0}, kTangent);
  expect_wrench_near(w, {0.0, 0.0, T}, 1e-12);
}

// Tangent wheels, forward push F: sum u_i = (2 sqrt 2, 0), so f_i = -F / (2 sqrt 2) on every
// wheel; the moments of the four equal forces cancel. tau_i = -s_i a F / (2 sqrt 2).
TEST(WrenchStatics, ForwardPushTangentWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = 4.0;
  const double t = kArm * F / (2.0 * std::sqrt(2.0));
  const Wrench w = forceguide::wrench_from_steer_torques(g, {-t, -t, t, t}, kTangent);
  expect_wrench_near(w, {F, 0.0, 0.0}, 1e-12);
}

// Tangent wheels, lateral push F along +y: f = h (1, -1, 1, -1), h = F / (2 sqrt 2);
// tau = a h (1, -1, -1, 1). A distinct sign pattern from the forward push and the couple.
TEST(WrenchStatics, LateralPushTangentWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = 3.0;
  const double t = kArm * F / (2.0 * std::sqrt(2.0));
  const Wrench w = forceguide::wrench_from_steer_torques(g, {t, -t, -t, t}, kTangent);
  expect_wrench_near(w, {0.0, F, 0.0}, 1e-12);
}

// General case: random rolling forces and angles; the torques from the wheel statics must give
// back the wrench of the chassis statics.
TEST(WrenchStatics, RandomRollingForcesRecovered) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(20110);
  std::uniform_real_distribution<double> force(-20.0, 20.0), angle(-kPi / 2, kPi / 2);
  for (int k = 0; k < 200; ++k) {
    WheelArray f, beta;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      f[i] = force(rng);
      beta[i] = angle(rng);
    }
    expect_wrench_near(forceguide::wrench_from_steer_torques(g, torques_from_rolling(g, f), beta),
                       wrench_from_rolling(g, f, beta), 1e-10, "case " + std::to_string(k));
  }
}

// Mirror the situation left-right (y -> -y): wheel 0 <-> 3, 1 <-> 2, beta -> -beta, and the
// steering torques (pseudo-scalars about z) change sign. Then fx stays, fy and tz flip.
TEST(WrenchStatics, MirrorSymmetry) {
  const Geometry g = forceguide::azimut3_geometry();
  const std::size_t mirror[4] = {3, 2, 1, 0};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> torque(-2.0, 2.0), angle(-1.5, 1.5);
  for (int k = 0; k < 50; ++k) {
    WheelArray tau, beta, tau_m, beta_m;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      tau[i] = torque(rng);
      beta[i] = angle(rng);
    }
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      tau_m[mirror[i]] = -tau[i];
      beta_m[mirror[i]] = -beta[i];
    }
    const Wrench w = forceguide::wrench_from_steer_torques(g, tau, beta);
    const Wrench m = forceguide::wrench_from_steer_torques(g, tau_m, beta_m);
    EXPECT_NEAR(m.fx, w.fx, 1e-10);
    EXPECT_NEAR(m.fy, -w.fy, 1e-10);
    EXPECT_NEAR(m.tz, -w.tz, 1e-10);
  }
}

// For fixed wheel angles the statics are linear in the torques: superposition and scaling.
TEST(WrenchStatics, Linearity) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> torque(-2.0, 2.0), angle(-1.5, 1.5);
  for (int k = 0; k < 50; ++k) {
    WheelArray t1, t2, sum, beta;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      t1[i] = torque(rng);
      t2[i] = torque(rng);
      beta[i] = angle(rng);
    }
    const double a = -1.7, b = 2.3;
    for (std::size_t i = 0; i < kNumWheels; ++i) sum[i] = a * t1[i] + b * t2[i];
    const Wrench w1 = forceguide::wrench_from_steer_torques(g, t1, beta);
    const Wrench w2 = forceguide::wrench_from_steer_torques(g, t2, beta);
    const Wrench ws = forceguide::wrench_from_steer_torques(g, sum, beta);
    expect_wrench_near(ws, {a * w1.fx + b * w2.fx, a * w1.fy + b * w2.fy, a * w1.tz + b * w2.tz}, 1e-10);
  }
}

// With all wheels parallel to x, every rolling force is along x: no torque pattern whatsoever
// can report a lateral force (a lateral push is carried by tyre friction, tau = 0: invisible).
// Likewise wheels along y never report fx.
TEST(WrenchStatics, LateralForceInvisibleWithParallelWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> torque(-3.0, 3.0);
  for (int k = 0; k < 50; ++k) {
    WheelArray tau;
    for (double& t : tau) t = torque(rng);
    EXPECT_NEAR(forceguide::wrench_from_steer_torques(g, tau, kParallelX).fy, 0.0, 1e-12);
    EXPECT_NEAR(forceguide::wrench_from_steer_torques(g, tau, {kPi / 2, kPi / 2, kPi / 2, kPi / 2}).fx,
                0.0, 1e-12);
  }
  // A pure lateral push with parallel wheels: f_i = 0, all tau = 0, nothing estimated.
  expect_wrench_near(forceguide::wrench_from_steer_torques(g, {0, 0, 0, 0}, kParallelX), {0, 0, 0}, 0.0);
}

// Forward push at an offset point (y = +0.3 m, on the left) with parallel wheels: a force F and a
// couple -0.3 F about P. Rolling forces: front/rear equal, left/right unequal:
// sum f = -F and sum f_i B_iy = T (from T = sum f_i B_iy for u = +x).
TEST(WrenchStatics, OffCentrePushGivesForceAndTorque) {
  const Geometry g = forceguide::azimut3_geometry();
  const double F = 10.0, T = -0.3 * F;
  const double y = kL / std::sqrt(2.0) + kArm;  // |B_iy| with beta = 0
  // fL + fR = -F/2, y (fL - fR) = T/2  (two wheels per side)
  const double fl = (-F / 2 + T / (2 * y)) / 2, fr = (-F / 2 - T / (2 * y)) / 2;
  const WheelArray f{fl, fl, fr, fr};
  const Wrench w = forceguide::wrench_from_steer_torques(g, torques_from_rolling(g, f), kParallelX);
  expect_wrench_near(w, {F, 0.0, T}, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// The estimator: filters, inertial compensation, dead zone, statics.

// A constant torque passes the (DC-normalised) Chebyshev filter unchanged once settled, and the
// settled estimate is the statics of that torque (the push of ForwardPushParallelWheels).
TEST(WrenchEstimator, ConstantTorqueConvergesToInput) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator est(g, thesis_params());  // changed by design: the thesis's statics asked for explicitly
  const double F = 12.0;
  const WheelArray tau{-kArm * F / 4, -kArm * F / 4, kArm * F / 4, kArm * F / 4};
  WrenchEstimate e;
  for (int n = 0; n < 1500; ++n) e = est.step(frame_of(tau, kParallelX), 1e-3);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(e.torque_filtered[i], tau[i], 1e-9);
    EXPECT_NEAR(e.torque_net[i], tau[i], 1e-9);
    EXPECT_NEAR(e.rolling_force[i], -F / 4, 1e-8);
  }
  expect_wrench_near(e.wrench, {F, 0.0, 0.0}, 1e-8);
  EXPECT_NEAR(est.last().wrench.fx, F, 1e-8);  // last() holds the latest estimate
}

// The filter low-passes: on the first sample a step is far from through (the group delay is
// about 6 samples), and an alternating +-1 N m (Nyquist) input is rejected.
TEST(WrenchEstimator, FilterDelaysStepsAndRejectsNoise) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;
  p.t_dz = 0.0;
  WrenchEstimator est(g, p);
  const WheelArray tau{1.0, 1.0, 1.0, 1.0};
  const WrenchEstimate& first = est.step(frame_of(tau, kTangent), 1e-3);
  EXPECT_LT(std::abs(first.torque_filtered[0]), 0.1);
  est.reset();
  double peak = 0.0;
  for (int n = 0; n < 1000; ++n) {
    const double s = (n % 2 == 0) ? 1.0 : -1.0;
    const WrenchEstimate& e = est.step(frame_of({s, s, s, s}, kTangent), 1e-3);
    if (n > 400) peak = std::max(peak, std::abs(e.torque_filtered[0]));
  }
  EXPECT_LT(peak, 1e-6);
}

// Eq. 4.4 is a dead zone, not a shift: |tau| < T_dz gives exactly 0; above, tau passes whole.
TEST(WrenchEstimator, DeadZone) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p = thesis_params();  // changed by design: t_dz = 0.02 N m, thesis statics
  {
    WrenchEstimator est(g, p);
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) e = est.step(frame_of({0.019, -0.019, 0.019, 0.015}, kTangent), 1e-3);
    for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_EQ(e.torque_net[i], 0.0) << i;
    expect_wrench_near(e.wrench, {0, 0, 0}, 0.0);
  }
  {
    WrenchEstimator est(g, p);
    const double t = 0.021;
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) e = est.step(frame_of({t, t, t, t}, kTangent), 1e-3);
    for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(e.torque_net[i], t, 1e-9);
    // four equal torques on tangent wheels: the pure couple 4 (L + a) tau / a
    expect_wrench_near(e.wrench, {0.0, 0.0, 4.0 * (kL + kArm) * t / kArm}, 1e-7);
  }
}

// Eq. 4.4 with its edge blended (t_dz_blend b): zero up to (1 - b) T_dz, whole from (1 + b) T_dz,
// and in between the torque times the smoothstep x^2 (3 - 2x), x = (|tau| - (1 - b) T_dz) / (2 b T_dz):
// continuous where the thesis's step jumps by T_dz.
TEST(WrenchEstimator, DeadZoneEdgeIsBlended) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p = thesis_params();
  p.t_dz_blend = 0.5;  // T_dz = 0.02: zero below 0.01 N m, whole above 0.03 N m
  auto settled = [&](double t) {
    WrenchEstimator est(g, p);
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) e = est.step(frame_of({t, -t, t, -t}, kTangent), 1e-3);
    return e.torque_net;
  };
  const WheelArray below = settled(0.0099), above = settled(0.0301), inside = settled(0.019);
  const double x = (0.019 - 0.01) / 0.02;  // 0.45
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    EXPECT_EQ(below[i], 0.0) << i;
    EXPECT_NEAR(above[i], sign * 0.0301, 1e-9) << i;
    EXPECT_NEAR(inside[i], sign * 0.019 * x * x * (3.0 - 2.0 * x), 1e-9) << i;  // 0.42525 of it
  }
  // No step anywhere: across the edge the net torque grows by less than the torque does.
  double previous = 0.0;
  for (double t = 0.008; t <= 0.032; t += 0.0005) {
    const double net = settled(t)[0];
    EXPECT_GE(net, previous - 1e-12) << t;
    // slope s + |tau| s' / (2 b T_dz) <= 1 + 0.032 * 1.5 / 0.02 = 3.4 (the step: 40 over 0.5 mN m)
    EXPECT_LE(net - previous, 3.4 * 0.0005 + 1e-9) << t;
    previous = net;
  }
}

// Inertial compensation (eq. 4.3). Accelerating the platform on its own, with nobody pushing,
// the ground pushes each wheel along its rolling direction; by the wheel statics that torque is
// s_i * C_acc * phi_ddot_i (C_acc lumps L_arm and the effective mass, so it carries the arm's
// side exactly as the push does). With C_acc matching, a steady acceleration ramp reads as no
// wrench once the filters settle; without compensation it reads as a large backward pull.
// (Chassis-level now: the chassis accelerates at a = r phi_ddot along x, the sensed mass
// m = 4 C_acc / (r L_arm) needs m a from the ground, shared equally by the parallel wheels:
// m a / 4 = C_acc phi_ddot / L_arm on each, whatever rho: the same torque as the thesis's.)
TEST(WrenchEstimator, InertialCompensationCancelsSelfAcceleration) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;  // c_acc = 5.87e-2
  p.load_fight = 0.0;       // the torques below are rigid drives' (no fight under load transfer)
  p.creep_damping = 0.0;    // and steering that does not yield
  const double alpha = 20.0;      // rad/s^2, all wheels, rolling forward
  const double dt = 1e-3;
  WheelArray tau{};
  for (std::size_t i = 0; i < kNumWheels; ++i) tau[i] = kSide[i] * p.c_acc * alpha;

  WrenchEstimator est(g, p);
  WrenchEstimatorParams no_comp = thesis_params();
  no_comp.c_acc = 0.0;
  WrenchEstimator raw(g, no_comp);
  WrenchEstimate e, r;
  for (int n = 0; n < 1500; ++n) {
    WheelArray speed;
    speed.fill(alpha * dt * n);
    e = est.step(frame_of(tau, kParallelX, speed), dt);
    r = raw.step(frame_of(tau, kParallelX, speed), dt);
  }
  // changed by design: the acceleration is the chassis's at P (r phi_ddot), not each wheel's
  EXPECT_NEAR(e.accel.vx, alpha * g.wheel_radius, 1e-6);
  EXPECT_NEAR(e.accel.vy, 0.0, 1e-9);
  EXPECT_NEAR(e.accel.wz, 0.0, 1e-9);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(e.inertial_force[i], p.c_acc * alpha / kArm, 1e-5) << i;
    EXPECT_EQ(e.torque_net[i], 0.0) << i;  // residual inside the dead zone
  }
  expect_wrench_near(e.wrench, {0, 0, 0}, 1e-9);
  // Without compensation: f_i = C_acc alpha / a on every wheel, F_app = -4 C_acc alpha / a.
  expect_wrench_near(r.wrench, {-4.0 * p.c_acc * alpha / kArm, 0.0, 0.0}, 1e-6);
}

// The yaw acceleration too (changed by design, was per-wheel accelerations on tangent wheels:
// four independent wheel accelerations are no motion of a rigid chassis). Tangent wheels, the
// platform spun up at a constant yaw acceleration with a push on top: the torques are those of
// the push plus those of -(0, 0, J wz_dot) (d'Alembert), and the compensated estimate is the
// push alone; uncompensated, the spin-up reads as a couple -J wz_dot.
TEST(WrenchEstimator, InertialCompensationWithPush) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;
  p.force_noise = 1e-2;  // a measurement sharper than the prior: the estimate is the inverse of G
  p.t_dz = 0.0;          // and no dead zone, so that the push's small rolling forces pass whole
  p.load_fight = 0.0;    // the contacts below are G's alone: rigid drives,
  p.creep_damping = 0.0;  // steering that does not yield
  const double yaw_accel = 1.5;  // rad/s^2
  const double dt = 1e-3;
  const Wrench push{-2.0, 3.0, 0.7};
  const WheelArray f_push = forceguide::testing::compliant_rolling_forces(g, kTangent, push, p.rho);
  const WheelArray f_inertial =
      forceguide::testing::compliant_rolling_forces(g, kTangent, {0.0, 0.0, -p.j_acc * yaw_accel}, p.rho);
  WheelArray f_total;
  for (std::size_t i = 0; i < kNumWheels; ++i) f_total[i] = f_push[i] + f_inertial[i];
  const WheelArray tau = torques_from_rolling(g, f_total);
  WrenchEstimatorParams no_comp = p;
  no_comp.j_acc = 0.0;
  WrenchEstimator est(g, p), raw(g, no_comp);
  WrenchEstimate e, r;
  for (int n = 0; n < 1500; ++n) {
    const Twist spin{0.0, 0.0, yaw_accel * dt * n};
    const Frame f = frame_of(tau, kTangent, wheel_speeds_for(g, spin, kTangent));
    e = est.step(f, dt);
    r = raw.step(f, dt);
  }
  EXPECT_NEAR(e.accel.wz, yaw_accel, 1e-6);
  expect_wrench_near(e.wrench, push, 1e-4);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(e.rolling_force[i], f_push[i], 1e-6);
    EXPECT_NEAR(e.inertial_force[i], f_inertial[i], 1e-6);
  }
  expect_wrench_near(r.wrench, {push.fx, push.fy, push.tz - p.j_acc * yaw_accel}, 1e-4);
}

// In a steady turn nothing speeds up, but the chassis accelerates toward the ICR (a = wz x v:
// ay = wz vx for a Mode-1 turn): the tyres carry m wz vx toward the ICR, which the contacts feel
// as an outward pull. Compensated, a steady turn with nobody pushing reads as no wrench;
// uncompensated, as the centrifugal pull (0, -m wz vx, 0).
TEST(WrenchEstimator, CentripetalAccelerationOfASteadyTurnIsCompensated) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;
  p.force_noise = 1e-2;  // the inverse of G, with no dead zone (most of a lateral force is
  p.t_dz = 0.0;          // carried across the axles: its rolling forces are small)
  p.load_fight = 0.0;    // the contacts below are G's alone: rigid drives,
  p.creep_damping = 0.0;  // steering that does not yield
  const double dt = 1e-3;
  const Twist turn{0.3, 0.0, 0.6};  // R = 0.5 m, ICR at (0, 0.5)
  WheelArray beta{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {  // axles through the ICR, by hand
    const double dx = g.wheels[i].axis.x, dy = g.wheels[i].axis.y - 0.5;
    beta[i] = std::atan2(dx, -dy);
  }
  const double m = sensed_mass(g, p);
  const Wrench centripetal{0.0, m * turn.wz * turn.vx, 0.0};
  const WheelArray f = forceguide::testing::compliant_rolling_forces(
      g, beta, {-centripetal.fx, -centripetal.fy, -centripetal.tz}, p.rho);
  const Frame frame = frame_of(torques_from_rolling(g, f), beta, wheel_speeds_for(g, turn, beta));
  WrenchEstimatorParams no_comp = p;
  no_comp.c_acc = 0.0;
  no_comp.j_acc = 0.0;
  WrenchEstimator est(g, p), raw(g, no_comp);
  WrenchEstimate e, r;
  for (int n = 0; n < 1500; ++n) {
    e = est.step(frame, dt);
    r = raw.step(frame, dt);
  }
  EXPECT_NEAR(e.accel.vx, 0.0, 1e-6);
  EXPECT_NEAR(e.accel.vy, turn.wz * turn.vx, 1e-6);
  EXPECT_NEAR(e.accel.wz, 0.0, 1e-6);
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(e.inertial_force[i], f[i], 1e-5) << i;
  expect_wrench_near(e.wrench, {0.0, 0.0, 0.0}, 1e-3);
  expect_wrench_near(r.wrench, {0.0, -centripetal.fy, 0.0}, 1e-3 * centripetal.fy);
}

// dt only scales the differentiation: the same speed ramp sampled with another dt gives the
// same physical acceleration.
TEST(WrenchEstimator, AccelerationScalesWithDt) {
  const Geometry g = forceguide::azimut3_geometry();
  for (double dt : {1e-3, 1e-2}) {
    WrenchEstimator est(g, WrenchEstimatorParams{});
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) {
      WheelArray speed;
      speed.fill(-2.5 * dt * n);
      e = est.step(frame_of({}, kParallelX, speed), dt);
    }
    EXPECT_NEAR(e.accel.vx, -2.5 * g.wheel_radius, 1e-6) << dt;  // changed by design: the chassis's
  }
}

// skip() (after a rejected frame) advances the models on the executed command alone: a steady
// ramp of the commanded twist keeps its acceleration across the gap, with no spike (dt alone)
// and no dip (a zero input). Changed by design: skip(dt) differentiated the wheel speed over the
// gap; the models now follow the command, which needs no measurement.
TEST(WrenchEstimator, SkipDifferentiatesAcrossTheGap) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator a(g, WrenchEstimatorParams{});
  const double dt = 1e-3, ramp = 0.25;  // m/s^2
  auto twist_at = [dt, ramp](int n) { return Twist{ramp * dt * n, 0.0, 0.0}; };
  auto command_at = [&](int n) {
    WheelCommand c;
    c.steer_angle = kParallelX;
    c.wheel_speed = wheel_speeds_for(g, twist_at(n), kParallelX);
    return c;
  };
  auto frame_at = [&](int n) { return frame_of({0.5, 0.5, -0.5, -0.5}, kParallelX, command_at(n).wheel_speed); };
  for (int n = 0; n < 500; ++n) a.step(frame_at(n), command_at(n), twist_at(n), twist_at(n), dt);
  ASSERT_NEAR(a.last().accel.vx, ramp, 1e-6);
  a.skip(command_at(500), twist_at(500), dt);  // sample 500 rejected
  a.skip(command_at(500), twist_at(500), -1.0);  // an invalid dt adds nothing
  a.skip(command_at(500), twist_at(500), std::nan(""));
  for (int n = 501; n < 520; ++n) {
    const WrenchEstimate ea = a.step(frame_at(n), command_at(n), twist_at(n), twist_at(n), dt);
    EXPECT_NEAR(ea.accel.vx, ramp, 0.01 * ramp) << n;
  }
}

// reset() restores the initial state: the same input sequence then gives the same outputs as a
// freshly constructed estimator.
TEST(WrenchEstimator, ResetRestoresInitialState) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator used(g, WrenchEstimatorParams{});
  for (int n = 0; n < 300; ++n) used.step(frame_of({1.0, -0.5, 0.3, 2.0}, kTangent, {3, 2, 1, n * 0.01}), 1e-3);
  used.reset();
  EXPECT_FALSE(used.started());
  WrenchEstimator fresh(g, WrenchEstimatorParams{});
  for (int n = 0; n < 100; ++n) {
    const Frame fr = frame_of({0.2 * n, -0.1, 0.05, 0.4}, kParallelX, {0.01 * n, 0, 0, 0});
    const WrenchEstimate a = used.step(fr, 1e-3);
    const WrenchEstimate b = fresh.step(fr, 1e-3);
    EXPECT_EQ(a.wrench.fx, b.wrench.fx);
    EXPECT_EQ(a.wrench.fy, b.wrench.fy);
    EXPECT_EQ(a.wrench.tz, b.wrench.tz);
    EXPECT_EQ(a.observable, b.observable);
    EXPECT_EQ(a.accel.vx, b.accel.vx);  // changed by design: the chassis acceleration replaces wheel_accel
    EXPECT_EQ(a.accel.vy, b.accel.vy);
    EXPECT_EQ(a.accel.wz, b.accel.wz);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_EQ(a.torque_filtered[i], b.torque_filtered[i]);
      EXPECT_EQ(a.inertial_force[i], b.inertial_force[i]);
    }
  }
}

// Each invalid parameter is rejected at construction, and the message names it.
TEST(WrenchEstimator, InvalidParamsThrowNamingTheField) {
  const Geometry g = forceguide::azimut3_geometry();
  auto with = [&g](auto change) {
    return [g, change] {
      WrenchEstimatorParams p;
      change(p);
      WrenchEstimator e(g, p);
    };
  };
  expect_invalid(with([](WrenchEstimatorParams& p) { p.torque_cutoff = 1.0; }), "torque_cutoff");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.torque_cutoff = 0.0; }), "torque_cutoff");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.torque_ripple_db = 0.0; }), "torque_ripple_db");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.accel_cutoff = 1.2; }), "accel_cutoff");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.accel_ripple_db = -0.5; }), "accel_ripple_db");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.c_acc = std::nan(""); }), "c_acc");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.j_acc = -1.0; }), "j_acc");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.t_dz = -0.01; }), "t_dz");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.drive_time_constant = 0.0; }), "drive_time_constant");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.speed_correction_hz = -1.0; }), "speed_correction_hz");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.rho = -0.1; }), "rho");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.rho = 2e3; }), "rho");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.force_noise = 0.0; }), "force_noise");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.prior_force = -30.0; }), "prior_force");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.prior_torque = 0.0; }), "prior_torque");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.min_resolution = 1.0; }), "min_resolution");
  expect_invalid(with([](WrenchEstimatorParams& p) { p.min_resolution = 0.0; }), "min_resolution");
  // An unphysical geometry is rejected too: a zero arm cannot turn torque into force.
  Geometry bad = g;
  bad.wheels[1].arm = 0.0;
  expect_invalid([&bad] { WrenchEstimator e(bad, WrenchEstimatorParams{}); }, "arm");
  WrenchEstimatorParams ok;
  EXPECT_NO_THROW(ok.validate());
}

// Steering an offset wheel rolls its contact around the axis: a wheel spinning exactly with that
// coupling (-arm_side * L_arm * beta_dot / r) accelerates no platform, so eq. 4.3 sees no
// acceleration even though the steering rate and the spin change.
TEST(WrenchEstimator, SteeringCoupledSpinIsNotPlatformAcceleration) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator est(g, WrenchEstimatorParams{});
  WrenchEstimator naive(g, WrenchEstimatorParams{});
  const double dt = 1e-3;
  double worst_v = 0.0, worst_w = 0.0, naive_w = 0.0;
  for (int n = 0; n < 400; ++n) {
    const double t = n * dt, rate = 2.0 * std::sin(6.0 * t);  // steering back and forth
    WheelArray beta{}, spin{};
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      beta[i] = (1.0 - std::cos(6.0 * t)) / 3.0;  // the integral of rate
      spin[i] = -g.wheels[i].arm_side * g.wheels[i].arm * rate / g.wheel_radius;
    }
    const WrenchEstimate e = est.step(frame_of({}, beta, spin), dt);
    // The same spin seen by wheels that do not steer: it is then a real yaw of the chassis.
    const WrenchEstimate u = naive.step(frame_of({}, kParallelX, spin), dt);
    // changed by design: the chassis acceleration (it was each wheel's phi_ddot), and the
    // coupling is removed with the model's steering rate, which lags the real one by the
    // drive's time constant tau (plus a sample): what is left is about omega (tau + dt) of the
    // uncorrected reading, once past the start-up of the models.
    if (n < 150) continue;
    worst_v = std::max({worst_v, std::abs(e.accel.vx), std::abs(e.accel.vy)});
    worst_w = std::max(worst_w, std::abs(e.accel.wz));
    naive_w = std::max(naive_w, std::abs(u.accel.wz));
  }
  ASSERT_GT(naive_w, 1.0);  // the uncorrected spin would read as rad/s^2 of yaw
  const double lag = 6.0 * (WrenchEstimatorParams{}.drive_time_constant + dt);
  EXPECT_LT(worst_w, 1.5 * lag * naive_w);
  EXPECT_LT(worst_v, 1e-9);  // all four wheels alike: no translation at all
}

// A noisy wheel-speed measurement does not become acceleration noise: the models follow the
// executed command and the odometry corrects them slowly (speed_correction_hz), so a constant
// commanded twist with 0.05 rad/s of speed noise reads as nearly no acceleration, where
// differencing the measurement would read metres per second squared.
TEST(WrenchEstimator, SpeedNoiseIsNotAcceleration) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator est(g, WrenchEstimatorParams{});
  const double dt = 1e-3;
  const Twist cruise{0.3, 0.0, 0.0};
  WheelCommand command;
  command.steer_angle = kParallelX;
  command.wheel_speed = wheel_speeds_for(g, cruise, kParallelX);
  std::mt19937 rng(123);
  std::normal_distribution<double> noise(0.0, 0.05);
  double worst = 0.0;
  for (int n = 0; n < 3000; ++n) {
    Frame f = frame_of({}, kParallelX, command.wheel_speed);
    for (double& s : f.wheel_speed) s += noise(rng);
    const Twist measured{g.wheel_radius * (f.wheel_speed[0] + f.wheel_speed[1] + f.wheel_speed[2] + f.wheel_speed[3]) / 4.0,
                         0.0, 0.0};
    const WrenchEstimate& e = est.step(f, command, cruise, measured, dt);
    if (n > 500) worst = std::max(worst, std::abs(e.accel.vx));
  }
  // Differencing: 0.05 rad/s * r * sqrt(2 / 4) / dt = 2.8 m/s^2 rms.
  EXPECT_LT(worst, 0.05);
}

// The compliance steer (not in the thesis), by hand: wheels along x rolling at v, each DEA
// holding a torque tau_i. The tyre of wheel i is pushed across its axle l_i = (0, 1, x_i) by
// b v tau_i / K, so the wrench of those pushes is (0, (b/K) v sum tau_i, (b/K) v sum x_i tau_i):
// what the estimator reports, and removes, once its filters have settled. Nothing at rest.
TEST(WrenchEstimator, ComplianceSteerWrenchByHand) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;
  const double v = 0.4, dt = 1e-3;
  const WheelArray tau{0.3, -0.1, 0.2, 0.05};
  WheelArray speed;
  speed.fill(v / g.wheel_radius);
  for (const double moving : {1.0, 0.0}) {
    WheelArray s = speed;
    for (double& x : s) x *= moving;
    WrenchEstimator est(g, p);
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) e = est.step(frame_of(tau, kParallelX, s), dt);
    const double scale = p.creep_damping / p.steer_stiffness * v * moving;
    double sum = 0.0, moment = 0.0;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      sum += tau[i];
      moment += g.wheels[i].axis.x * tau[i];  // the contact is A_i shifted along y
    }
    EXPECT_NEAR(e.creep_wrench.fx, 0.0, 1e-9);
    EXPECT_NEAR(e.creep_wrench.fy, scale * sum, 1e-6 * std::abs(scale * sum) + 1e-12);
    EXPECT_NEAR(e.creep_wrench.tz, scale * moment, 1e-6 * std::abs(scale * moment) + 1e-12);
  }
}

// The load fight of the platform's own acceleration (not in the thesis), by hand: wheels along
// x, the platform sped up at a. Its sensed mass m at inertia_height h loads the front wheels
// as a push -m a there would: dN_i = -h m a x_i / sum x^2, and the drives, rolling at s, fight
// by -c s dN_i, carried whole (the (+, -, -, +) pattern; PushStaticsAddTheDrivesLoadFight). The
// sensors read eq. 4.3's share of -m a plus that fight; the estimator reads no push. Told the
// mass acts at the floor (inertia_height 0), it reads the fight as one.
TEST(WrenchEstimator, OwnAccelerationLoadFightIsNoPush) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimatorParams p;
  p.creep_damping = 0.0;  // the torques below are those of steering that does not yield
  const double alpha = 10.0, dt = 1e-3;  // rad/s^2 on every wheel
  const double a = alpha * g.wheel_radius, m = sensed_mass(g, p);
  double sum_x2 = 0.0;
  for (const auto& w : g.wheels) sum_x2 += w.axis.x * w.axis.x;
  auto read = [&](double inertia_height) {
    WrenchEstimatorParams q = p;
    q.inertia_height = inertia_height;
    WrenchEstimator est(g, q);
    WrenchEstimate e;
    for (int n = 0; n < 1500; ++n) {
      WheelArray speed, tau;
      speed.fill(alpha * dt * n);
      const double s = speed[0] * g.wheel_radius;
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        const double fight = p.load_fight * s * p.inertia_height * m * a * g.wheels[i].axis.x / sum_x2;
        tau[i] = kSide[i] * p.c_acc * alpha + kSide[i] * kArm * fight;
      }
      e = est.step(frame_of(tau, kParallelX, speed), dt);
    }
    return e.wrench;
  };
  const Wrench told = read(p.inertia_height), floor = read(0.0);
  EXPECT_LT(std::abs(told.fx), 0.05);
  EXPECT_LT(std::abs(told.tz), 0.01);
  EXPECT_GT(std::abs(floor.fx), 10.0 * std::max(std::abs(told.fx), 0.02));
}
