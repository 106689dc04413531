// Tests of the push intent (thesis section 4.5.4, eqs. 4.20-4.21, fig. 4.8). The goal is at
// rho = C_rho_g fx, gamma = C_gamma_g tz (clamped), g = rho (cos gamma, sin gamma). The arc from
// P tangent to x through g is a circle centred at (0, 1/k); |g - (0, 1/k)| = 1/|k| gives
// k = 2 sin(gamma) / rho, and the tangent-chord angle gamma is half the central angle, so the
// arc length is rho gamma / sin(gamma). A point at arc length s is (sin(ks)/k, (1 - cos ks)/k).
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "forceguide/push_intent.hpp"

namespace {

using forceguide::PushGoal;
using forceguide::PushIntent;
using forceguide::PushIntentParams;
using forceguide::Vec2;
using forceguide::Wrench;

constexpr double kPi = 3.14159265358979323846;

// Eq. 4.21 as printed (gamma = C_gamma_g * T): the tests of the arc set the torque deadband
// aside; TorqueDeadband below checks it.
PushGoal compute(PushIntentParams p, const Wrench& w) {
  p.t_deadband = 0.0;
  PushGoal g;
  PushIntent(p).compute(w, g);
  return g;
}

// Signed arc length from P of a point on the circle of curvature k (inverse of the arc point).
double arc_coordinate(double k, const Vec2& q) {
  if (k == 0.0) return q.x;
  return std::atan2(k * q.x, 1.0 - k * q.y) / k;
}

using forceguide::testing::expect_invalid;

// Checks every geometric property of a goal and its path against the closed forms.
void check_goal(const PushIntentParams& p, const Wrench& w) {
  const PushGoal g = compute(p, w);
  const double rho = std::clamp(p.c_rho_g * w.fx, -p.rho_max, p.rho_max);
  const double gamma = std::clamp(p.c_gamma_g * w.tz, -p.gamma_max, p.gamma_max);
  SCOPED_TRACE("fx " + std::to_string(w.fx) + " tz " + std::to_string(w.tz));
  EXPECT_NEAR(g.rho, rho, 1e-15);
  EXPECT_NEAR(g.gamma, gamma, 1e-15);
  EXPECT_NEAR(g.point.x, rho * std::cos(gamma), 1e-12);
  EXPECT_NEAR(g.point.y, rho * std::sin(gamma), 1e-12);
  if (rho == 0.0) {
    EXPECT_EQ(g.path_size, 0u);
    return;
  }
  const double k = 2.0 * std::sin(gamma) / rho;
  const double length = std::abs(gamma) < 1e-12 ? std::abs(rho) : std::abs(rho * gamma / std::sin(gamma));
  EXPECT_NEAR(g.curvature, k, 1e-12);
  EXPECT_NEAR(std::abs(g.arc_length), length, 1e-12);

  // Path: ceil(length / spacing) points, each path_spacing further along the arc (the first one
  // path_spacing from P), the last one exactly g; all on the circle; moving the way rho points.
  const std::size_t n = static_cast<std::size_t>(std::ceil(length / p.path_spacing - 1e-9));
  ASSERT_EQ(g.path_size, n);
  EXPECT_EQ(g.path[n - 1].x, g.point.x);
  EXPECT_EQ(g.path[n - 1].y, g.point.y);
  const double sign = rho > 0 ? 1.0 : -1.0;
  Vec2 previous{0.0, 0.0};
  for (std::size_t j = 0; j < n; ++j) {
    const Vec2& q = g.path[j];
    if (k != 0.0) {
      EXPECT_NEAR(std::hypot(q.x, q.y - 1.0 / k), 1.0 / std::abs(k), 1e-9) << "point " << j;
    } else {
      EXPECT_NEAR(q.y, 0.0, 1e-15) << "point " << j;
    }
    const double s = (j + 1 < n) ? static_cast<double>(j + 1) * p.path_spacing : length;
    EXPECT_NEAR(arc_coordinate(k, q), sign * s, 1e-9) << "point " << j;
    const double ds = s - static_cast<double>(j) * p.path_spacing;
    const double chord = k == 0.0 ? ds : 2.0 / std::abs(k) * std::sin(std::abs(k) * ds / 2.0);
    EXPECT_NEAR(std::hypot(q.x - previous.x, q.y - previous.y), chord, 1e-9) << "point " << j;
    EXPECT_GT(sign * q.x, -1e-12) << "a goal ahead (behind) stays ahead (behind) within a half circle";
    previous = q;
  }
}

}  // namespace

// Eqs. 4.20-4.21 inside the clamps: rho = 5 m/N * 0.2 N = 1 m, gamma = 3 rad/(N m) * 0.1 N m.
TEST(PushIntent, GoalFromForceAndTorque) {
  const PushGoal g = compute(PushIntentParams{}, {0.2, 0.0, 0.1});
  EXPECT_NEAR(g.rho, 1.0, 1e-15);
  EXPECT_NEAR(g.gamma, 0.3, 1e-15);
  EXPECT_NEAR(g.point.x, std::cos(0.3), 1e-15);
  EXPECT_NEAR(g.point.y, std::sin(0.3), 1e-15);
  // Only the forward force counts (the thesis's F'_APPy is our fx): a lateral force is ignored.
  const PushGoal h = compute(PushIntentParams{}, {0.2, 5.0, 0.1});
  EXPECT_EQ(h.rho, g.rho);
  EXPECT_EQ(h.point.y, g.point.y);
}

// The goal stays in the local map: |rho| <= rho_max, |gamma| <= gamma_max.
TEST(PushIntent, Clamps) {
  const PushIntentParams p;
  EXPECT_DOUBLE_EQ(compute(p, {100.0, 0, 0}).rho, p.rho_max);
  EXPECT_DOUBLE_EQ(compute(p, {-100.0, 0, 0}).rho, -p.rho_max);
  EXPECT_DOUBLE_EQ(compute(p, {1.0, 0, 10.0}).gamma, p.gamma_max);
  EXPECT_DOUBLE_EQ(compute(p, {1.0, 0, -10.0}).gamma, -p.gamma_max);
}

// Hand case: rho = 1, gamma = pi/6 -> k = 2 sin(pi/6) = 1 (centre (0, 1), radius 1), arc length
// pi/6 / (1/2) = pi/3 (central angle 2 gamma = 60 deg), goal (cos 30, sin 30).
TEST(PushIntent, HandCaseUnitCircle) {
  PushIntentParams p;
  p.c_rho_g = 1.0;
  p.c_gamma_g = 1.0;
  const PushGoal g = compute(p, {1.0, 0.0, kPi / 6.0});
  EXPECT_NEAR(g.curvature, 1.0, 1e-12);
  EXPECT_NEAR(g.arc_length, kPi / 3.0, 1e-12);
  EXPECT_NEAR(std::hypot(g.point.x, g.point.y - 1.0), 1.0, 1e-12);
  EXPECT_EQ(g.path_size, 11u);  // ceil(1.0472 / 0.1)
}

// At gamma_max = pi/2 the arc is a half circle: the goal (0, rho) directly to the side, arc
// length pi rho / 2.
TEST(PushIntent, HalfCircleAtGammaMax) {
  const PushIntentParams p;
  const PushGoal g = compute(p, {0.5, 0.0, 1.0});  // rho = 2.5 (clamped), gamma = pi/2 (clamped)
  EXPECT_NEAR(g.point.x, 0.0, 1e-12);
  EXPECT_NEAR(g.point.y, 2.5, 1e-12);
  EXPECT_NEAR(g.curvature, 2.0 / 2.5, 1e-12);
  EXPECT_NEAR(g.arc_length, kPi * 2.5 / 2.0, 1e-12);
  check_goal(p, {0.5, 0.0, 1.0});
}

// No torque: a straight path along x, points every path_spacing, the last one at rho.
TEST(PushIntent, StraightLineForZeroTorque) {
  const PushIntentParams p;
  const PushGoal g = compute(p, {0.3, 0.0, 0.0});  // rho = 1.5 m
  EXPECT_EQ(g.curvature, 0.0);
  EXPECT_NEAR(g.arc_length, 1.5, 1e-12);
  ASSERT_EQ(g.path_size, 15u);
  for (std::size_t j = 0; j < g.path_size; ++j) {
    EXPECT_NEAR(g.path[j].x, 0.1 * static_cast<double>(j + 1), 1e-12);
    EXPECT_EQ(g.path[j].y, 0.0);
  }
  check_goal(p, {0.3, 0.0, 0.0});
}

// No forward force: the goal is P itself and there is no path.
TEST(PushIntent, NoForceNoPath) {
  const PushGoal g = compute(PushIntentParams{}, {0.0, 3.0, 0.2});
  EXPECT_EQ(g.rho, 0.0);
  EXPECT_EQ(g.point.x, 0.0);
  EXPECT_EQ(g.point.y, 0.0);
  EXPECT_EQ(g.path_size, 0u);
}

// Over a grid of forces and torques (both signs, inside and beyond the clamps), every path
// point lies on the circle through P tangent to x, spaced path_spacing along the arc, ending
// at g.
TEST(PushIntent, PathOnTheArcForAGridOfEfforts) {
  PushIntentParams p;
  for (double fx : {-0.6, -0.23, -0.05, 0.011, 0.07, 0.19, 0.5, 3.0}) {
    for (double tz : {-1.0, -0.31, -0.1, -1e-4, 0.0, 1e-9, 0.02, 0.2, 0.5, 2.0}) check_goal(p, {fx, 0.0, tz});
  }
  p.rho_max = 2.5;  // ceil(3.927 / 0.037) = 107 points
  p.path_spacing = 0.037;
  for (double fx : {-0.4, 0.13, 0.45}) {
    for (double tz : {-0.4, 0.05, 0.3}) check_goal(p, {fx, 0.0, tz});
  }
}

// A round-off sized forward force (|rho| far below path_spacing, as the estimator gives in
// Mode 2 where fx is ~1e-17 N) is a goal practically at P: at most one path point, g itself,
// and the goal's own fields intact (arc length rho gamma / sin gamma, curvature 2 sin(gamma)/rho).
TEST(PushIntent, RoundOffForceGivesAtMostTheGoal) {
  for (double fx : {1e-15, -3e-17, 1e-12}) {
    const PushGoal g = compute(PushIntentParams{}, {fx, 2.0, 0.1});
    const double rho = 5.0 * fx, gamma = 0.3;
    ASSERT_LE(g.path_size, 1u) << fx;
    if (g.path_size == 1) {
      EXPECT_EQ(g.path[0].x, g.point.x);
      EXPECT_EQ(g.path[0].y, g.point.y);
    }
    EXPECT_NEAR(g.arc_length, std::abs(rho) * gamma / std::sin(gamma), 1e-3 * std::abs(rho)) << fx;
    EXPECT_NEAR(g.curvature, 2.0 * std::sin(gamma) / rho, 1e-9 * std::abs(2.0 * std::sin(gamma) / rho)) << fx;
  }
}

// Pushing backwards with a counter-clockwise torque: the goal is behind and to the right, as a
// Mode-1 platform reversing with wz > 0 moves (ICR at (0, vx/wz), on the right).
TEST(PushIntent, BackwardGoal) {
  const PushGoal g = compute(PushIntentParams{}, {-0.2, 0.0, 0.1});
  EXPECT_LT(g.point.x, 0.0);
  EXPECT_LT(g.point.y, 0.0);
  EXPECT_LT(g.curvature, 0.0);
  for (std::size_t j = 0; j < g.path_size; ++j) EXPECT_LE(g.path[j].x, 0.0);
}

// arc_point is the circle of curvature k through P tangent to x, and the straight line for k = 0.
TEST(ArcPoint, ClosedForm) {
  for (double k : {-2.0, -0.5, 0.3, 1.0, 4.0}) {
    for (double s : {-1.0, -0.2, 0.1, 0.7, 1.5}) {
      const Vec2 q = forceguide::arc_point(k, s);
      EXPECT_NEAR(q.x, std::sin(k * s) / k, 1e-14);
      EXPECT_NEAR(q.y, (1.0 - std::cos(k * s)) / k, 1e-14);
    }
  }
  const Vec2 line = forceguide::arc_point(0.0, 1.3);
  EXPECT_EQ(line.x, 1.3);
  EXPECT_EQ(line.y, 0.0);
}

// Well conditioned for small curvature: the lateral offset y = 2 sin^2(k s / 2) / k (written
// without the cancellation of 1 - cos) is reproduced to near machine precision, relative, over
// k s from 1e-12 to 1e-1. The naive (1 - cos(k s)) / k loses about 1e-16 / (k s)^2 of relative
// accuracy (about 1e-4 at k s = 1e-6, where the series branch stops).
TEST(ArcPoint, WellConditionedForSmallCurvature) {
  const double s = 2.0;
  double worst_y = 0.0, worst_phi = 0.0, worst_x = 0.0;
  for (double phi = 1e-12; phi < 0.2; phi *= 1.3) {
    const double k = phi / s;
    const double half = std::sin(phi / 2.0);
    const double y = 2.0 * half * half / k;
    const Vec2 q = forceguide::arc_point(k, s);
    const double err_y = std::abs(q.y - y) / y;
    if (err_y > worst_y) {
      worst_y = err_y;
      worst_phi = phi;
    }
    worst_x = std::max(worst_x, std::abs(q.x - std::sin(phi) / k) / s);
  }
  EXPECT_LT(worst_y, 1e-10) << "worst relative error of y at k s = " << worst_phi;
  EXPECT_LT(worst_x, 1e-13);
}

// Each invalid parameter is rejected, and the message names it; so is a spacing too fine for the
// longest arc (rho_max at gamma_max, 3.93 m) to fit in kMaxPathPoints = 128 points.
TEST(PushIntent, InvalidParamsThrowNamingTheField) {
  auto with = [](auto change) {
    return [change] {
      PushIntentParams p;
      p.rho_max = 2.5;  // the point counts below are for a 2.5 m reach
      change(p);
      PushIntent intent(p);
    };
  };
  expect_invalid(with([](PushIntentParams& p) { p.c_rho_g = std::nan(""); }), "c_rho_g");
  expect_invalid(with([](PushIntentParams& p) { p.c_rho_g = 0.0; }), "c_rho_g");  // as Python's schema
  expect_invalid(with([](PushIntentParams& p) { p.c_gamma_g = std::numeric_limits<double>::infinity(); }),
                 "c_gamma_g");
  expect_invalid(with([](PushIntentParams& p) { p.rho_max = 0.0; }), "rho_max");
  expect_invalid(with([](PushIntentParams& p) { p.gamma_max = 0.0; }), "gamma_max");
  expect_invalid(with([](PushIntentParams& p) { p.gamma_max = 2.0; }), "gamma_max");
  expect_invalid(with([](PushIntentParams& p) { p.path_spacing = 0.0; }), "path_spacing");
  expect_invalid(with([](PushIntentParams& p) { p.path_spacing = 0.01; }), "path_spacing");  // 393 points
  PushIntentParams fits;
  fits.rho_max = 2.5;
  fits.path_spacing = 0.031;  // ceil(3.927 / 0.031) = 127 points
  EXPECT_NO_THROW(PushIntent{fits});
}

// Torque below the deadband (the FSM's C_tt) is no intent to turn; beyond it eq. 4.21 applies to
// the excess, so the goal is continuous in the torque.
TEST(PushIntent, TorqueDeadband) {
  PushIntentParams p;  // t_deadband = 0.4 N m
  PushGoal g;
  PushIntent(p).compute({1.0, 0.0, 0.39}, g);
  EXPECT_EQ(g.gamma, 0.0);
  PushIntent(p).compute({1.0, 0.0, -0.3}, g);
  EXPECT_EQ(g.gamma, 0.0);
  PushIntent(p).compute({1.0, 0.0, 0.5}, g);
  EXPECT_NEAR(g.gamma, p.c_gamma_g * (0.5 - p.t_deadband), 1e-12);
  PushIntent(p).compute({1.0, 0.0, -0.45}, g);
  EXPECT_NEAR(g.gamma, -p.c_gamma_g * (0.45 - p.t_deadband), 1e-12);
}
