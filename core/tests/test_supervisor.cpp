// Tests of the supervisor (annex B, intelligent_walker_supervisor; fig. 4.2's constraints on the
// ICR): Mode 1 keeps the ICR on the lateral axis (vy = 0) at |y| = |vx / wz| >= R1, Mode 2 on the
// line through P across Mode 2's axis of translation (90 deg - mode2_margin from x; with a zero
// margin the longitudinal axis, vx = 0) at >= R2, Mode 3 at the centre (vx = vy = 0); and the
// default wheel orientation and rest ICR of each mode.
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

// Mode 2 (sideways cart) with a zero margin: vx removed, |wz| <= |vy| / R2.
TEST(Supervisor, Mode2ZeroesVxAndBoundsTheTurn) {
  SupervisorParams p = params();
  p.mode2_margin = 0.0;  // changed by design: the default Mode 2 axis is now tilted (next test)
  const Supervisor s(forceguide::azimut3_geometry(), p);
  Twist t = s.constrain(Mode::kLateral, {0.4, 0.3, 2.0});
  EXPECT_NEAR(t.vx, 0.0, 1e-16);  // changed by design: cos(90 deg) in the projection is 6e-17
  EXPECT_NEAR(t.vy, 0.3, 1e-15);
  EXPECT_NEAR(t.wz, 0.3 / 0.8, 1e-15);
  t = s.constrain(Mode::kLateral, {0.4, -0.3, -0.1});
  EXPECT_EQ(t.wz, -0.1);
}

// Mode 2 with the default margin (2 deg): the translation is projected on the axis
// e = (cos(90 deg - m), sin(90 deg - m)) = (sin m, cos m), speed s = v . e, twist s e, and
// |wz| <= |s| / R2.
TEST(Supervisor, Mode2ProjectsOnItsTiltedAxis) {
  const SupervisorParams p = params();
  const double m = p.mode2_margin;
  ASSERT_NEAR(m, 2.0 * kPi / 180.0, 1e-12);
  const Supervisor s(forceguide::azimut3_geometry(), p);
  EXPECT_NEAR(s.lateral_axis().x, std::sin(m), 1e-15);
  EXPECT_NEAR(s.lateral_axis().y, std::cos(m), 1e-15);
  const double speed = 0.4 * std::sin(m) + 0.3 * std::cos(m);
  Twist t = s.constrain(Mode::kLateral, {0.4, 0.3, 2.0});
  EXPECT_NEAR(t.vx, speed * std::sin(m), 1e-15);
  EXPECT_NEAR(t.vy, speed * std::cos(m), 1e-15);
  EXPECT_NEAR(t.wz, speed / 0.8, 1e-15);
  // A pure lateral request keeps its speed along the axis, up to cos m, with a small forward part.
  t = s.constrain(Mode::kLateral, {0.0, 0.5, 0.0});
  EXPECT_NEAR(std::hypot(t.vx, t.vy), 0.5 * std::cos(m), 1e-15);
  EXPECT_NEAR(t.vx / t.vy, std::tan(m), 1e-12);
  // A forward request perpendicular to the axis gives nothing.
  t = s.constrain(Mode::kLateral, {std::cos(m), -std::sin(m), 0.3});
  EXPECT_NEAR(t.vx, 0.0, 1e-15);
  EXPECT_NEAR(t.vy, 0.0, 1e-15);
  EXPECT_NEAR(t.wz, 0.0, 1e-15);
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
// |y| >= R1, Mode 2 on the line across its axis e at >= R2 (changed by design: on the x axis
// only for a zero margin), Mode 3 at P. The ICR of (vx, vy, wz) is (-vy, vx) / wz.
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
      const double ix = -m2.vy / m2.wz, iy = m2.vx / m2.wz;
      EXPECT_NEAR(ix * s.lateral_axis().x + iy * s.lateral_axis().y, 0.0, 1e-12 * std::hypot(ix, iy));
      EXPECT_GE(std::hypot(ix, iy), p.mode2_min_turn_radius * (1 - 1e-12));
    }
    EXPECT_NEAR(m2.vx * s.lateral_axis().y - m2.vy * s.lateral_axis().x, 0.0, 1e-15);  // along e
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

// Default orientations: Mode 1 all along x (0), Mode 2 all along its axis (90 deg - margin:
// changed by design, was +-pi/2), Mode 3 tangent to the circle through the axes (u_i . A_i = 0),
// each inside its wheel's steering range.
TEST(Supervisor, DefaultOrientations) {
  const Geometry g = forceguide::azimut3_geometry();
  const Supervisor s(g, params());
  const WheelArray& m1 = s.default_steer(Mode::kForward);
  const WheelArray& m2 = s.default_steer(Mode::kLateral);
  const WheelArray& m3 = s.default_steer(Mode::kRotation);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const auto& w = g.wheels[i];
    EXPECT_NEAR(m1[i], 0.0, 1e-12) << i;
    EXPECT_NEAR(m2[i], kPi / 2 - params().mode2_margin, 1e-12) << i;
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
  } cases[] = {{Mode::kForward, {0.3, 0, 0}},
               {Mode::kLateral, {0.3 * s.lateral_axis().x, 0.3 * s.lateral_axis().y, 0}},  // changed by design: along Mode 2's axis
               {Mode::kRotation, {0, 0, 0.5}}};
  for (const auto& c : cases) {
    const WheelArray& d = s.default_steer(c.mode);
    const forceguide::WheelCommand cmd = kin.to_wheels(c.twist, d);
    for (std::size_t i = 0; i < kNumWheels; ++i)
      EXPECT_NEAR(std::sin(cmd.steer_angle[i] - d[i]), 0.0, 1e-12) << static_cast<int>(c.mode) << " " << i;
  }
}

// rest_icr: the ICR of each mode's rest motion on the unit sphere, (-vy, vx, wz L) normalised:
// straight ahead (0, 1, 0), along Mode 2's axis e (-e_y, e_x, 0), the centre (0, 0, 1); and the
// default orientation puts every axle through it (the velocity of A_i for the rest motion is
// along the wheel's rolling direction).
TEST(Supervisor, RestIcrOfEachMode) {
  const Geometry g = forceguide::azimut3_geometry();
  const Supervisor s(g, params());
  const double m = params().mode2_margin;
  const forceguide::Icr& i1 = s.rest_icr(Mode::kForward);
  const forceguide::Icr& i2 = s.rest_icr(Mode::kLateral);
  const forceguide::Icr& i3 = s.rest_icr(Mode::kRotation);
  EXPECT_NEAR(i1.x, 0.0, 1e-15);
  EXPECT_NEAR(i1.y, 1.0, 1e-15);
  EXPECT_NEAR(i1.z, 0.0, 1e-15);
  EXPECT_NEAR(i2.x, -std::cos(m), 1e-15);
  EXPECT_NEAR(i2.y, std::sin(m), 1e-15);
  EXPECT_NEAR(i2.z, 0.0, 1e-15);
  EXPECT_NEAR(i3.x, 0.0, 1e-15);
  EXPECT_NEAR(i3.y, 0.0, 1e-15);
  EXPECT_NEAR(i3.z, 1.0, 1e-15);
  const struct {
    Mode mode;
    Twist motion;
  } cases[] = {{Mode::kForward, {1.0, 0.0, 0.0}}, {Mode::kLateral, {std::sin(m), std::cos(m), 0.0}},
               {Mode::kRotation, {0.0, 0.0, 1.0}}};
  for (const auto& c : cases) {
    const WheelArray& d = s.default_steer(c.mode);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const auto& a = g.wheels[i].axis;
      const double vx = c.motion.vx - c.motion.wz * a.y, vy = c.motion.vy + c.motion.wz * a.x;
      EXPECT_NEAR(-std::sin(d[i]) * vx + std::cos(d[i]) * vy, 0.0, 1e-12) << static_cast<int>(c.mode) << " " << i;
    }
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
  expect_invalid(with([](SupervisorParams& p) { p.mode2_margin = -0.01; }), "mode2_margin");
  expect_invalid(with([](SupervisorParams& p) { p.mode2_margin = 0.3; }), "mode2_margin");
  Geometry bad = g;
  bad.wheels[3].arm_side = 0.0;
  expect_invalid([&bad] { Supervisor s(bad, SupervisorParams{}); }, "arm_side");
}
