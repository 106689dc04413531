// Tests of the supervisor (annex B, intelligent_walker_supervisor; fig. 4.2's constraints on the
// ICR): Mode 1 keeps the ICR on the lateral axis (vy = 0) at |y| = |vx / wz| >= R1, Mode 2 on the
// longitudinal axis (vx = 0) at |x| = |vy / wz| >= R2, Mode 3 at the centre (vx = vy = 0); and
// the default wheel orientation of each mode.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "forceguide/kinematics.hpp"
#include "forceguide/supervisor.hpp"

namespace {

using forceguide::Geometry;
using forceguide::kNumWheels;
using forceguide::Mode;
using forceguide::Supervisor;
using forceguide::SupervisorParams;
using forceguide::Twist;
using forceguide::WheelArray;

constexpr double kPi = 3.14159265358979323846;

SupervisorParams params() {
  SupervisorParams p;
  p.mode1_min_turn_radius = 0.5;
  p.mode2_min_turn_radius = 0.8;
  return p;
}

using forceguide::testing::expect_invalid;

}  // namespace

// Mode 1 (shopping cart): vy is removed; a turn tighter than R1 is opened to R1 keeping its
// direction; a wide turn passes untouched; no rotation in place (vx = 0 -> wz = 0).
TEST(Supervisor, Mode1ZeroesVyAndBoundsTheTurn) {
  const Supervisor s(forceguide::azimut3_geometry(), params());
  Twist t = s.constrain(Mode::kForward, {0.4, 0.3, 2.0});
  EXPECT_EQ(t.vx, 0.4);
  EXPECT_EQ(t.vy, 0.0);
  EXPECT_NEAR(t.wz, 0.4 / 0.5, 1e-15);
  t = s.constrain(Mode::kForward, {-0.4, 0.0, 2.0});  // reversing while turning CCW
  EXPECT_NEAR(t.wz, 0.8, 1e-15);
  t = s.constrain(Mode::kForward, {0.4, 0.0, -2.0});
  EXPECT_NEAR(t.wz, -0.8, 1e-15);
  t = s.constrain(Mode::kForward, {0.4, -0.1, 0.1});
  EXPECT_EQ(t.wz, 0.1);
  t = s.constrain(Mode::kForward, {0.0, 0.2, 1.0});
  EXPECT_EQ(t.wz, 0.0);
}

// Mode 2 (sideways cart): vx removed, |wz| <= |vy| / R2.
TEST(Supervisor, Mode2ZeroesVxAndBoundsTheTurn) {
  const Supervisor s(forceguide::azimut3_geometry(), params());
  Twist t = s.constrain(Mode::kLateral, {0.4, 0.3, 2.0});
  EXPECT_EQ(t.vx, 0.0);
  EXPECT_EQ(t.vy, 0.3);
  EXPECT_NEAR(t.wz, 0.3 / 0.8, 1e-15);
  t = s.constrain(Mode::kLateral, {0.4, -0.3, -0.1});
  EXPECT_EQ(t.wz, -0.1);
}

// Mode 3: rotation in place only.
TEST(Supervisor, Mode3ZeroesTranslation) {
  const Supervisor s(forceguide::azimut3_geometry(), params());
  const Twist t = s.constrain(Mode::kRotation, {0.4, 0.3, -0.7});
  EXPECT_EQ(t.vx, 0.0);
  EXPECT_EQ(t.vy, 0.0);
  EXPECT_EQ(t.wz, -0.7);
}

// For any twist, the constrained ICR lies where fig. 4.2 allows: Mode 1 on the y axis at
// |y| >= R1, Mode 2 on the x axis at |x| >= R2, Mode 3 at P.
TEST(Supervisor, ConstrainedIcrInTheAllowedRegion) {
  const SupervisorParams p = params();
  const Supervisor s(forceguide::azimut3_geometry(), p);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const Twist in{v(rng), v(rng), 4.0 * v(rng)};
    const Twist m1 = s.constrain(Mode::kForward, in);
    if (m1.wz != 0.0) {
      EXPECT_EQ(-m1.vy / m1.wz, 0.0);
      EXPECT_GE(std::abs(m1.vx / m1.wz), p.mode1_min_turn_radius * (1 - 1e-12));
    }
    const Twist m2 = s.constrain(Mode::kLateral, in);
    if (m2.wz != 0.0) {
      EXPECT_EQ(m2.vx / m2.wz, 0.0);
      EXPECT_GE(std::abs(m2.vy / m2.wz), p.mode2_min_turn_radius * (1 - 1e-12));
    }
    const Twist m3 = s.constrain(Mode::kRotation, in);
    EXPECT_EQ(m3.vx, 0.0);
    EXPECT_EQ(m3.vy, 0.0);
  }
}

// is_zero: below zero_speed in both translation and rotation.
TEST(Supervisor, IsZero) {
  const Supervisor s(forceguide::azimut3_geometry(), params());
  const double z = params().zero_speed;
  EXPECT_TRUE(s.is_zero({}));
  EXPECT_TRUE(s.is_zero({0.5 * z, -0.5 * z, 0.5 * z}));
  EXPECT_FALSE(s.is_zero({2 * z, 0.0, 0.0}));
  EXPECT_FALSE(s.is_zero({0.0, 0.0, -2 * z}));
}

// Default orientations: Mode 1 all along x (0), Mode 2 all along y (+-pi/2), Mode 3 tangent to
// the circle through the axes (u_i . A_i = 0), each inside its wheel's steering range.
TEST(Supervisor, DefaultOrientations) {
  const Geometry g = forceguide::azimut3_geometry();
  const Supervisor s(g, params());
  const WheelArray& m1 = s.default_steer(Mode::kForward);
  const WheelArray& m2 = s.default_steer(Mode::kLateral);
  const WheelArray& m3 = s.default_steer(Mode::kRotation);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const auto& w = g.wheels[i];
    EXPECT_NEAR(m1[i], 0.0, 1e-12) << i;
    EXPECT_NEAR(std::abs(m2[i]), kPi / 2, 1e-12) << i;
    EXPECT_NEAR(w.axis.x * std::cos(m3[i]) + w.axis.y * std::sin(m3[i]), 0.0, 1e-12) << i;
    for (double b : {m1[i], m2[i], m3[i]}) {
      EXPECT_GE(b, w.steer_min - 1e-12) << i;
      EXPECT_LE(b, w.steer_max + 1e-12) << i;
    }
  }
  // In the [-90, 90] deg range the tangent directions are -45, 45, -45, 45 deg.
  EXPECT_NEAR(m3[0], -kPi / 4, 1e-12);
  EXPECT_NEAR(m3[1], kPi / 4, 1e-12);
  EXPECT_NEAR(m3[2], -kPi / 4, 1e-12);
  EXPECT_NEAR(m3[3], kPi / 4, 1e-12);
}

// The defaults are the orientations the motion of each mode needs: the kinematics of a pure
// translation along x, along y and of a rotation give the same rolling lines (mod pi).
TEST(Supervisor, DefaultsMatchTheModesMotion) {
  const Geometry g = forceguide::azimut3_geometry();
  const Supervisor s(g, params());
  const forceguide::Kinematics kin(g, forceguide::KinematicsParams{});
  const struct {
    Mode mode;
    Twist twist;
  } cases[] = {{Mode::kForward, {0.3, 0, 0}}, {Mode::kLateral, {0, 0.3, 0}}, {Mode::kRotation, {0, 0, 0.5}}};
  for (const auto& c : cases) {
    const WheelArray& d = s.default_steer(c.mode);
    const forceguide::WheelCommand cmd = kin.to_wheels(c.twist, d);
    for (std::size_t i = 0; i < kNumWheels; ++i)
      EXPECT_NEAR(std::sin(cmd.steer_angle[i] - d[i]), 0.0, 1e-12) << static_cast<int>(c.mode) << " " << i;
  }
}

// Invalid parameters are rejected, naming the field.
TEST(Supervisor, InvalidParamsThrowNamingTheField) {
  const Geometry g = forceguide::azimut3_geometry();
  auto with = [&g](auto change) {
    return [g, change] {
      SupervisorParams p;
      change(p);
      Supervisor s(g, p);
    };
  };
  expect_invalid(with([](SupervisorParams& p) { p.mode1_min_turn_radius = 0.0; }), "mode1_min_turn_radius");
  expect_invalid(with([](SupervisorParams& p) { p.mode2_min_turn_radius = -0.5; }), "mode2_min_turn_radius");
  expect_invalid(with([](SupervisorParams& p) { p.zero_speed = std::nan(""); }), "zero_speed");
  Geometry bad = g;
  bad.wheels[3].arm_side = 0.0;
  expect_invalid([&bad] { Supervisor s(bad, SupervisorParams{}); }, "arm_side");
}
