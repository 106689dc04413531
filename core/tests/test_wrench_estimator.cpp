// Tests of the applied-wrench estimator (thesis section 4.5.1). The expectations come from the
// statics of the wheels and the chassis, derived here (REP-103, wheel order FL, RL, RR, FR):
//   contact   B_i = A_i + s_i a (-sin b_i, cos b_i)      (s_i = arm_side, a = arm)
//   wheel i   tau_i + ((B_i - A_i) x F_gnd_i)_z = 0; with F_gnd_i = f_i u_i + l_i n_i only the
//             rolling component has a moment: tau_i = s_i a f_i (n x u = -1).
//   chassis   F_app = -sum f_i u_i,   T_app = -sum (B_i x f_i u_i)_z  (lateral forces ignored).
// Test cases pick ground-truth rolling forces f_i, make the steering torques from the wheel
// statics, and compare the estimate with the wrench from the chassis statics.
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
  WrenchEstimator est(g, WrenchEstimatorParams{});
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
  WrenchEstimatorParams p;  // t_dz = 0.02 N m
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

// Inertial compensation (eq. 4.3). Accelerating the platform on its own, with nobody pushing,
// the ground pushes each wheel along its rolling direction; by the wheel statics that torque is
// s_i * C_acc * phi_ddot_i (C_acc lumps L_arm and the effective mass, so it carries the arm's
// side exactly as the push does). With C_acc matching, a steady acceleration ramp reads as no
// wrench once the filters settle; without compensation it reads as a large backward pull.
TEST(WrenchEstimator, InertialCompensationCancelsSelfAcceleration) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p;  // c_acc = 5.87e-2
  const double alpha = 20.0;      // rad/s^2, all wheels, rolling forward
  const double dt = 1e-3;
  WheelArray tau{};
  for (std::size_t i = 0; i < kNumWheels; ++i) tau[i] = kSide[i] * p.c_acc * alpha;

  WrenchEstimator est(g, p);
  WrenchEstimatorParams no_comp = p;
  no_comp.c_acc = 0.0;
  WrenchEstimator raw(g, no_comp);
  WrenchEstimate e, r;
  for (int n = 0; n < 1500; ++n) {
    WheelArray speed;
    speed.fill(alpha * dt * n);
    e = est.step(frame_of(tau, kParallelX, speed), dt);
    r = raw.step(frame_of(tau, kParallelX, speed), dt);
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(e.wheel_accel[i], alpha, 1e-6) << i;
    EXPECT_EQ(e.torque_net[i], 0.0) << i;  // residual inside the dead zone
  }
  expect_wrench_near(e.wrench, {0, 0, 0}, 1e-9);
  // Without compensation: f_i = C_acc alpha / a on every wheel, F_app = -4 C_acc alpha / a.
  expect_wrench_near(r.wrench, {-4.0 * p.c_acc * alpha / kArm, 0.0, 0.0}, 1e-6);
}

// The same with a real push on top: the compensated estimate is the push alone (superposition
// of the push statics and the inertial torques), on tangent wheels with unequal accelerations.
TEST(WrenchEstimator, InertialCompensationWithPush) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p;
  const WheelArray alpha{4.0, -3.0, 6.0, -1.5};
  const double dt = 1e-3;
  const WheelArray f{-1.0, 2.0, -3.0, 0.5};  // ground-truth rolling forces of some push
  const WheelArray push = torques_from_rolling(g, f);
  WheelArray tau;
  for (std::size_t i = 0; i < kNumWheels; ++i) tau[i] = push[i] + kSide[i] * p.c_acc * alpha[i];
  WrenchEstimator est(g, p);
  WrenchEstimate e;
  for (int n = 0; n < 1500; ++n) {
    WheelArray speed;
    for (std::size_t i = 0; i < kNumWheels; ++i) speed[i] = 1.0 + alpha[i] * dt * n;
    e = est.step(frame_of(tau, kTangent, speed), dt);
  }
  expect_wrench_near(e.wrench, wrench_from_rolling(g, f, kTangent), 1e-7);
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(e.rolling_force[i], f[i], 1e-7);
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
    EXPECT_NEAR(e.wheel_accel[2], -2.5, 1e-6) << dt;
  }
}

// skip(dt) (after a rejected frame) differentiates the wheel speed over the whole gap: a steady
// speed ramp keeps its acceleration, with no spike (dt alone) and no dip (a zero input).
TEST(WrenchEstimator, SkipDifferentiatesAcrossTheGap) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator a(g, WrenchEstimatorParams{});
  const double dt = 1e-3;
  auto speed_at = [dt](int n) { WheelArray s; s.fill(3.0 * dt * n); return s; };
  for (int n = 0; n < 500; ++n) a.step(frame_of({0.5, 0.5, 0.5, 0.5}, kTangent, speed_at(n)), dt);
  ASSERT_NEAR(a.last().wheel_accel[0], 3.0, 1e-6);
  a.skip(dt);       // sample 500 rejected
  a.skip(-1.0);     // an invalid dt adds nothing
  const WrenchEstimate ea = a.step(frame_of({0.5, 0.5, 0.5, 0.5}, kTangent, speed_at(501)), dt);
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(ea.wheel_accel[i], 3.0, 1e-6);
}

// reset() restores the initial state: the same input sequence then gives the same outputs as a
// freshly constructed estimator.
TEST(WrenchEstimator, ResetRestoresInitialState) {
  const Geometry g = forceguide::azimut3_geometry();
  WrenchEstimator used(g, WrenchEstimatorParams{});
  for (int n = 0; n < 300; ++n) used.step(frame_of({1.0, -0.5, 0.3, 2.0}, kTangent, {3, 2, 1, n * 0.01}), 1e-3);
  used.reset();
  WrenchEstimator fresh(g, WrenchEstimatorParams{});
  for (int n = 0; n < 100; ++n) {
    const Frame fr = frame_of({0.2 * n, -0.1, 0.05, 0.4}, kParallelX, {0.01 * n, 0, 0, 0});
    const WrenchEstimate a = used.step(fr, 1e-3);
    const WrenchEstimate b = fresh.step(fr, 1e-3);
    EXPECT_EQ(a.wrench.fx, b.wrench.fx);
    EXPECT_EQ(a.wrench.fy, b.wrench.fy);
    EXPECT_EQ(a.wrench.tz, b.wrench.tz);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_EQ(a.torque_filtered[i], b.torque_filtered[i]);
      EXPECT_EQ(a.wheel_accel[i], b.wheel_accel[i]);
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
  expect_invalid(with([](WrenchEstimatorParams& p) { p.t_dz = -0.01; }), "t_dz");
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
  const double dt = 1e-3;
  for (int n = 0; n < 400; ++n) {
    const double t = n * dt, rate = 2.0 * std::sin(6.0 * t);  // steering back and forth
    WheelArray beta{}, spin{};
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      beta[i] = (1.0 - std::cos(6.0 * t)) / 3.0;  // the integral of rate
      spin[i] = -g.wheels[i].arm_side * g.wheels[i].arm * rate / g.wheel_radius;
    }
    const WrenchEstimate e = est.step(frame_of({}, beta, spin), dt);
    // Uncorrected, the spin's derivative would read up to 12 L_arm / r = 13.5 rad/s^2; what is
    // left is the finite difference's half-sample offset (< 1 %), once past the first samples
    // (the first difference has no predecessor).
    if (n < 30) continue;
    for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(e.wheel_accel[i], 0.0, 0.135) << n;
  }
}
