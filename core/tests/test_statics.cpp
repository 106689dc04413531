// Tests of the compliance-aware statics f = G(beta, rho) w and of the Bayesian inversion that
// the WrenchEstimator makes of it (observability, resolution). Expectations are derived here:
//   - rho = 0 is the thesis's statics: the applied wrench is w = -A^T f (hand statics in
//     test_support.hpp: F = -sum f_i u_i, T = -sum f_i (B_i x u_i)_z);
//   - for rho > 0 the rolling forces come from a brute-force compliance solve written in
//     test_support.hpp (springs 1 along u_i and rho along n_i, stiffness assembled by probing,
//     equilibrium solved by Gaussian elimination), or from closed forms of symmetric cases.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <random>
#include <string>

#include "forceguide/supervisor.hpp"
#include "forceguide/wrench_estimator.hpp"

namespace {

using forceguide::Frame;
using forceguide::Geometry;
using forceguide::kNumWheels;
using forceguide::Mode;
using forceguide::Statics;
using forceguide::WheelArray;
using forceguide::Wrench;
using forceguide::WrenchEstimate;
using forceguide::WrenchEstimator;
using forceguide::WrenchEstimatorParams;
using forceguide::testing::compliant_rolling_forces;
using forceguide::testing::torques_of_rolling;
using forceguide::testing::wrench_balanced_by;

constexpr double kPi = 3.14159265358979323846;
constexpr double kL = 0.2501;    // L_diag
constexpr double kArm = 0.0903;  // L_arm
const WheelArray kTangent{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};
const WheelArray kParallelX{0.0, 0.0, 0.0, 0.0};

WheelArray apply(const Statics& s, const Wrench& w) {
  WheelArray f{};
  for (std::size_t i = 0; i < kNumWheels; ++i) f[i] = s.g[i][0] * w.fx + s.g[i][1] * w.fy + s.g[i][2] * w.tz;
  return f;
}

// The steering angles that put every axle through the planar ICR (x, y), by hand: the axle of
// wheel i is the line through A_i and the ICR, so the rolling direction is perpendicular to
// it; of beta and beta + pi the one in [-90, 90] deg.
WheelArray angles_for_icr(const Geometry& g, double x, double y) {
  WheelArray beta{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double dx = g.wheels[i].axis.x - x, dy = g.wheels[i].axis.y - y;
    double b = std::atan2(dx, -dy);  // (-dy, dx): perpendicular to the ray from the ICR
    if (b > kPi / 2) b -= kPi;
    if (b < -kPi / 2) b += kPi;
    beta[i] = b;
  }
  return beta;
}

// A settled estimate of constant steering torques at fixed angles, at rest.
WrenchEstimate settled(const Geometry& g, const WrenchEstimatorParams& p, const WheelArray& tau,
                       const WheelArray& beta) {
  WrenchEstimator est(g, p);
  Frame f;
  f.steer_torque = tau;
  f.steer_angle = beta;
  WrenchEstimate e;
  for (int n = 0; n < 1500; ++n) e = est.step(f, 1e-3);
  return e;
}

// A measurement far sharper than the prior: the posterior mean is then the exact inverse.
WrenchEstimatorParams sharp() {
  WrenchEstimatorParams p;
  p.force_noise = 1e-2;
  p.t_dz = 0.0;  // and no dead zone: the statics alone
  return p;
}

void expect_relative(const Wrench& got, const Wrench& want, double rel, const std::string& what) {
  const double scale = std::sqrt(want.fx * want.fx + want.fy * want.fy + want.tz * want.tz);
  EXPECT_NEAR(got.fx, want.fx, rel * scale) << what;
  EXPECT_NEAR(got.fy, want.fy, rel * scale) << what;
  EXPECT_NEAR(got.tz, want.tz, rel * scale) << what;
}

}  // namespace

// The test's own tools: the brute-force solve balances the wrench (sum of the spring forces
// equals -w), and the concurrency measure is ~0 (to the 1e-8 of a square root of round-off)
// for a real ICR and clearly not for random angles.
TEST(StaticsModel, BruteForceBalancesTheWrenchAndConcurrencyMeasureWorks) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> angle(-1.5, 1.5), load(-20.0, 20.0);
  for (int k = 0; k < 50; ++k) {
    WheelArray beta;
    for (double& b : beta) b = angle(rng);
    const Wrench w{load(rng), load(rng), 0.2 * load(rng)};
    bool ok = false;
    compliant_rolling_forces(g, beta, w, 2.0, &ok);
    EXPECT_TRUE(ok);
    // rho = 0 with non-parallel wheels: every wrench is carried by rolling forces alone.
    const WheelArray f0 = compliant_rolling_forces(g, beta, w, 0.0, &ok);
    ASSERT_TRUE(ok);
    const Wrench back = wrench_balanced_by(g, f0, beta);
    EXPECT_NEAR(back.fx, w.fx, 1e-9);
    EXPECT_NEAR(back.fy, w.fy, 1e-9);
    EXPECT_NEAR(back.tz, w.tz, 1e-9);
    EXPECT_GT(forceguide::testing::axle_concurrency(g, beta), 1e-4) << k;
  }
  EXPECT_LT(forceguide::testing::axle_concurrency(g, kTangent), 1e-7);
  EXPECT_LT(forceguide::testing::axle_concurrency(g, kParallelX), 1e-7);
  EXPECT_LT(forceguide::testing::axle_concurrency(g, angles_for_icr(g, 0.0, 0.5)), 1e-7);
  EXPECT_LT(forceguide::testing::axle_concurrency(g, angles_for_icr(g, 1.3, -0.4)), 1e-7);
}

// rho = 0 is the thesis's statics: for any angles where the rolling directions span the
// plane's wrenches, f = G w is balanced by the hand statics, w = -A^T f, and the thesis's
// wrench_from_steer_torques of the wheels' torques gives w back.
TEST(Statics, RhoZeroIsTheThesisStatics) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(2011);
  std::uniform_real_distribution<double> angle(-kPi / 2, kPi / 2), load(-25.0, 25.0);
  for (int k = 0; k < 200; ++k) {
    WheelArray beta;
    for (double& b : beta) b = angle(rng);
    if (k == 0) beta = kTangent;
    if (k == 1) beta = angles_for_icr(g, 0.0, 0.5);  // a Mode-1 turn
    if (k == 2) beta = angles_for_icr(g, -0.8, 0.0);  // a Mode-2 turn
    const Wrench w{load(rng), load(rng), 0.3 * load(rng)};
    const WheelArray f = apply(forceguide::statics_matrix(g, beta, 0.0), w);
    const Wrench back = wrench_balanced_by(g, f, beta);
    const std::string what = "case " + std::to_string(k);
    EXPECT_NEAR(back.fx, w.fx, 1e-8) << what;
    EXPECT_NEAR(back.fy, w.fy, 1e-8) << what;
    EXPECT_NEAR(back.tz, w.tz, 1e-8) << what;
    const Wrench thesis = forceguide::wrench_from_steer_torques(g, torques_of_rolling(g, f), beta);
    EXPECT_NEAR(thesis.fx, w.fx, 1e-8) << what;
    EXPECT_NEAR(thesis.fy, w.fy, 1e-8) << what;
    EXPECT_NEAR(thesis.tz, w.tz, 1e-8) << what;
  }
}

// rho = 0 with the wheels parallel to x (Mode 1's rest): the rolling forces can carry fx and
// tz, and do so exactly; the lateral force has no rolling component at all.
TEST(Statics, RhoZeroParallelWheelsAlongX) {
  const Geometry g = forceguide::azimut3_geometry();
  const Statics s = forceguide::statics_matrix(g, kParallelX, 0.0);
  for (const Wrench& w : {Wrench{10.0, 0.0, 0.0}, Wrench{-4.0, 0.0, 2.5}, Wrench{0.0, 0.0, -1.0}}) {
    const WheelArray f = apply(s, w);
    const Wrench back = wrench_balanced_by(g, f, kParallelX);
    EXPECT_NEAR(back.fx, w.fx, 1e-9);
    EXPECT_NEAR(back.fy, 0.0, 1e-9);
    EXPECT_NEAR(back.tz, w.tz, 1e-9);
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(s.g[i][1], 0.0, 1e-12);
}

// The same for parallel wheels at any other common angle (Mode 2's 88 deg, or 0.3 rad): the
// wrenches the rolling forces can carry are (F cos b, F sin b, T); G at rho = 0 must give
// rolling forces that balance them (the singular A^T A must not pass for invertible: its
// round-off determinant once gave all zeros at 88 deg and ~1e15 at exactly 90 deg).
TEST(Statics, RhoZeroParallelWheelsAtAnyAngle) {
  const Geometry g = forceguide::azimut3_geometry();
  for (double b : {0.3, -1.1, kPi / 2 - 0.03490658503988659, kPi / 2}) {
    const WheelArray beta{b, b, b, b};
    const Statics s = forceguide::statics_matrix(g, beta, 0.0);
    for (const Wrench& w : {Wrench{10.0 * std::cos(b), 10.0 * std::sin(b), 0.0},
                            Wrench{-3.0 * std::cos(b), -3.0 * std::sin(b), 1.5}, Wrench{0.0, 0.0, 2.0}}) {
      const WheelArray f = apply(s, w);
      const Wrench back = wrench_balanced_by(g, f, beta);
      EXPECT_NEAR(back.fx, w.fx, 1e-6) << b;
      EXPECT_NEAR(back.fy, w.fy, 1e-6) << b;
      EXPECT_NEAR(back.tz, w.tz, 1e-6) << b;
    }
  }
}

// G against the brute-force compliance solve, for random angles, the modes' configurations
// and stiffness ratios from nearly rigid tyres to nearly rigid axles.
TEST(Statics, MatchesBruteForceComplianceSolve) {
  const Geometry g = forceguide::azimut3_geometry();
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> angle(-kPi / 2, kPi / 2), load(-25.0, 25.0);
  for (double rho : {0.05, 0.5, 2.0, 10.0, 200.0}) {
    for (int k = 0; k < 60; ++k) {
      WheelArray beta;
      for (double& b : beta) b = angle(rng);
      if (k == 0) beta = sup.default_steer(Mode::kForward);
      if (k == 1) beta = sup.default_steer(Mode::kLateral);
      if (k == 2) beta = sup.default_steer(Mode::kRotation);
      if (k == 3) beta = angles_for_icr(g, 0.0, -0.5);
      const Wrench w{load(rng), load(rng), 0.3 * load(rng)};
      bool ok = false;
      const WheelArray want = compliant_rolling_forces(g, beta, w, rho, &ok);
      ASSERT_TRUE(ok);
      const WheelArray got = apply(forceguide::statics_matrix(g, beta, rho), w);
      for (std::size_t i = 0; i < kNumWheels; ++i)
        EXPECT_NEAR(got[i], want[i], 1e-9 * (1.0 + std::abs(want[i]))) << "rho " << rho << " case " << k << " wheel " << i;
    }
  }
}

// Closed forms of symmetric cases. Tangent wheels (Mode 3): the contacts are radial and so
// are the axles; a rotation about P moves each contact along its rolling direction only, so a
// couple T is carried by rolling forces alone, f = T / (4 (L + a)) (1, 1, -1, -1), whatever
// rho. A forward push F translates the chassis by d (no turn, by symmetry): each contact
// springs back by d (cos^2 + rho sin^2) = d (1 + rho) / 2 along x, so d = F / (2 (1 + rho)) and
// the rolling forces are -cos 45 d = -F / (2 sqrt 2 (1 + rho)) (the thesis's -F / (2 sqrt 2) at
// rho = 0). Parallel wheels: a forward push is carried by the rolling forces alone, -F / 4.
TEST(Statics, ClosedFormsOfSymmetricCases) {
  const Geometry g = forceguide::azimut3_geometry();
  for (double rho : {0.0, 0.3, 2.0, 40.0}) {
    const Statics t = forceguide::statics_matrix(g, kTangent, rho);
    const WheelArray couple = apply(t, {0.0, 0.0, 2.0});
    const WheelArray push = apply(t, {6.0, 0.0, 0.0});
    const double side[4] = {1.0, 1.0, -1.0, -1.0};
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(couple[i], side[i] * 2.0 / (4.0 * (kL + kArm)), 1e-12) << rho;
      EXPECT_NEAR(push[i], -6.0 / (2.0 * std::sqrt(2.0) * (1.0 + rho)), 1e-12) << rho;
    }
    const WheelArray forward = apply(forceguide::statics_matrix(g, kParallelX, rho), {8.0, 0.0, 0.0});
    for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(forward[i], -2.0, 1e-12) << rho;
  }
}

// The Bayesian estimate inverts G: with a measurement much sharper than the prior, the
// estimator given the steering torques of f = G w (brute-force compliance, the estimator's own
// rho) recovers w to 1e-3 in Mode 3 and in a Mode-1 turn (R = 0.5 m, ICR on the left).
TEST(BayesianEstimate, RecoversTheWrenchInMode3AndInAMode1Turn) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p = sharp();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> load(-20.0, 20.0);
  for (const WheelArray& beta : {kTangent, angles_for_icr(g, 0.0, 0.5), angles_for_icr(g, 0.0, -0.8)}) {
    for (int k = 0; k < 6; ++k) {
      const Wrench w{load(rng), load(rng), 0.2 * load(rng)};
      const WheelArray f = compliant_rolling_forces(g, beta, w, p.rho);
      const WrenchEstimate e = settled(g, p, torques_of_rolling(g, f), beta);
      EXPECT_EQ(e.observable, static_cast<std::uint32_t>(forceguide::kAxesAll));
      expect_relative(e.wrench, w, 1e-3, "beta[0] " + std::to_string(beta[0]) + " case " + std::to_string(k));
      for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(e.rolling_force[i], f[i], 1e-6);
      EXPECT_LT(e.residual, 1e-4);  // f = G w exactly: nothing left unexplained
    }
  }
}

// Mode 1's rest (wheels parallel to x), default parameters: no rolling force sees a lateral
// push, so fy is unobservable (bit clear, value 0, resolution 0, the prior's std), while fx
// and tz are observable. A push with a lateral part gives fx and tz, never a guessed fy.
TEST(BayesianEstimate, Mode1ParallelWheelsDoNotObserveFy) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  const WheelArray beta = sup.default_steer(Mode::kForward);
  const Wrench w{6.0, 9.0, 1.2};
  const WheelArray f = compliant_rolling_forces(g, beta, w, p.rho);
  const WrenchEstimate e = settled(g, p, torques_of_rolling(g, f), beta);
  EXPECT_EQ(e.observable & forceguide::kAxisFy, 0u);
  EXPECT_NE(e.observable & forceguide::kAxisFx, 0u);
  EXPECT_NE(e.observable & forceguide::kAxisTz, 0u);
  EXPECT_EQ(e.wrench.fy, 0.0);
  EXPECT_NEAR(e.resolution.fy, 0.0, 1e-9);
  EXPECT_NEAR(e.std.fy, p.prior_force, 1e-6);
  // fx, tz: the prior shrinks them by its weight (< 1 %), nothing else.
  EXPECT_NEAR(e.wrench.fx, w.fx, 0.01 * std::abs(w.fx));
  EXPECT_NEAR(e.wrench.tz, w.tz, 0.02 * std::abs(w.tz));
  EXPECT_GE(e.resolution.fx, p.min_resolution);
  EXPECT_GE(e.resolution.tz, p.min_resolution);
}

// Mode 2 (wheels at 90 deg - margin, and exactly at 90 deg): fx is not observable. With all
// wheels parallel to u = (cos b, sin b) the rolling forces see only the push's component along
// u, w.u; the equal priors split it along u, so the reported fy is (w.u) u_y.
TEST(BayesianEstimate, Mode2DoesNotObserveFx) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  for (const WheelArray& beta : {sup.default_steer(Mode::kLateral), WheelArray{kPi / 2, kPi / 2, kPi / 2, kPi / 2}}) {
    const Wrench w{7.0, -5.0, 0.8};
    const WheelArray f = compliant_rolling_forces(g, beta, w, p.rho);
    const WrenchEstimate e = settled(g, p, torques_of_rolling(g, f), beta);
    EXPECT_EQ(e.observable & forceguide::kAxisFx, 0u) << beta[0];
    EXPECT_EQ(e.wrench.fx, 0.0) << beta[0];
    EXPECT_LT(e.resolution.fx, p.min_resolution) << beta[0];
    EXPECT_NE(e.observable & forceguide::kAxisFy, 0u) << beta[0];
    EXPECT_NE(e.observable & forceguide::kAxisTz, 0u) << beta[0];
    const double along = w.fx * std::cos(beta[0]) + w.fy * std::sin(beta[0]);
    EXPECT_NEAR(e.wrench.fy, along * std::sin(beta[0]), 0.01 * std::abs(along)) << beta[0];
  }
}

// Mode 3 (tangent wheels), default parameters: all three components are observable.
TEST(BayesianEstimate, Mode3ObservesEverything) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p;
  const Wrench w{-12.0, 9.0, -3.0};  // every rolling force well out of the dead zone
  const WheelArray f = compliant_rolling_forces(g, kTangent, w, p.rho);
  const WrenchEstimate e = settled(g, p, torques_of_rolling(g, f), kTangent);
  EXPECT_EQ(e.observable, static_cast<std::uint32_t>(forceguide::kAxesAll));
  for (double r : {e.resolution.fx, e.resolution.fy, e.resolution.tz}) EXPECT_GE(r, p.min_resolution);
  expect_relative(e.wrench, w, 0.05, "mode 3");
  for (double s : {e.std.fx, e.std.fy, e.std.tz}) {
    EXPECT_GT(s, 0.0);
    EXPECT_LT(s, p.prior_force);
  }
}

// Rolling forces that no wrench explains (a pattern outside G's range, e.g. the wheels
// fighting each other) show up in the residual, not in the wrench: in Mode 3 the pattern
// (1, -1, -1, 1) of tangent wheels is orthogonal to the couple (1, 1, -1, -1) and to
// the pushes' patterns (1, 1, 1, 1), (1, -1, 1, -1) (at any rho, by the closed forms' symmetry).
TEST(BayesianEstimate, InternalForcesGoToTheResidual) {
  const Geometry g = forceguide::azimut3_geometry();
  const WrenchEstimatorParams p = sharp();
  const double h = 5.0;
  const WheelArray f{h, -h, -h, h};
  const WrenchEstimate e = settled(g, p, torques_of_rolling(g, f), kTangent);
  EXPECT_NEAR(e.wrench.fx, 0.0, 1e-6);
  EXPECT_NEAR(e.wrench.fy, 0.0, 1e-6);
  EXPECT_NEAR(e.wrench.tz, 0.0, 1e-6);
  EXPECT_NEAR(e.residual, h, 1e-6);  // rms of (h, -h, -h, h)
}

// The drives' load fight (not in the thesis), by hand on AZIMUT-3 with the wheels along x, all
// rolling at s: the contacts are the rectangle (+-a, +-b). A forward push fx at height H
// loads the front and unloads the rear, dN_i = H fx x_i / (4 a^2); each wheel lags by
// c s dN_i, a pattern (+, -, -, +) that neither a drive force common to all (fx) nor a yaw
// (+-y) can absorb: the drives carry it whole, G'_fx = G_fx - c s H x_i / (4 a^2). A lateral
// push loads left against right, dN_i = H fy y_i / (4 b^2): a yaw pattern, which the chassis
// follows but the tyres' creep across the axles resists, so the drives keep the share
// rho 4a^2 / (4b^2 + rho 4a^2) of it (S = diag(4, 4 rho, 4b^2 + rho 4a^2) in these
// coordinates). A couple loads no wheel (G'_tz = G_tz). At rest, or with c = 0, G' = G.
TEST(Statics, PushStaticsAddTheDrivesLoadFight) {
  const Geometry g = forceguide::azimut3_geometry();
  const WheelArray beta{0.0, 0.0, 0.0, 0.0};
  const double rho = 2.0, c = 0.08, height = 0.85, s = 0.4;
  const WheelArray speed{s, s, s, s};
  const Statics plain = forceguide::statics_matrix(g, beta, rho);
  const Statics push = forceguide::push_statics_matrix(g, beta, speed, rho, c, height);
  double a2 = 0.0, b2 = 0.0;  // 4 a^2 and 4 b^2: sums over the contacts
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double y = g.wheels[i].axis.y + g.wheels[i].arm_side * g.wheels[i].arm;
    a2 += g.wheels[i].axis.x * g.wheels[i].axis.x;
    b2 += y * y;
  }
  const double kept = rho * a2 / (b2 + rho * a2);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double x = g.wheels[i].axis.x, y = g.wheels[i].axis.y + g.wheels[i].arm_side * g.wheels[i].arm;
    EXPECT_NEAR(push.g[i][0], plain.g[i][0] - c * s * height * x / a2, 1e-12) << i;
    EXPECT_NEAR(push.g[i][1], plain.g[i][1] - kept * c * s * height * y / b2, 1e-12) << i;
    EXPECT_NEAR(push.g[i][2], plain.g[i][2], 1e-12) << i;
  }
  const Statics rest = forceguide::push_statics_matrix(g, beta, WheelArray{}, rho, c, height);
  const Statics rigid = forceguide::push_statics_matrix(g, beta, speed, rho, 0.0, height);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(rest.g[i][k], plain.g[i][k]);
      EXPECT_EQ(rigid.g[i][k], plain.g[i][k]);
    }
}

// A couple loads no wheel, and wheels at rest do not fight: for any angles and speeds, the tz
// column of G' is G's, and with the speeds zero all of G' is G.
TEST(Statics, LoadFightNeedsLoadTransferAndSpeed) {
  const Geometry g = forceguide::azimut3_geometry();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), v(-1.0, 1.0);
  for (int n = 0; n < 50; ++n) {
    WheelArray beta, speed;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      beta[i] = angle(rng);
      speed[i] = v(rng);
    }
    const Statics plain = forceguide::statics_matrix(g, beta, 0.5);
    const Statics push = forceguide::push_statics_matrix(g, beta, speed, 0.5, 0.1, 0.85);
    const Statics rest = forceguide::push_statics_matrix(g, beta, WheelArray{}, 0.5, 0.1, 0.85);
    double moved = 0.0;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(push.g[i][2], plain.g[i][2], 1e-12) << n;
      moved += std::abs(push.g[i][0] - plain.g[i][0]) + std::abs(push.g[i][1] - plain.g[i][1]);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(rest.g[i][k], plain.g[i][k], 1e-15) << n;
    }
    EXPECT_GT(moved, 0.0) << n;  // at speed, a push's load transfer does make the drives fight
  }
}
