// Tests of the platform geometry: the AZIMUT-3 layout in REP-103 (x forward, y left, wheel order
// 0 front-left, 1 rear-left, 2 rear-right, 3 front-right), the contact point B_i offset from the
// steering axis A_i along the axle n = (-sin b, cos b), and the validation of the fields.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "forceguide/geometry.hpp"

namespace {

using forceguide::Geometry;
using forceguide::kNumWheels;
using forceguide::Vec2;
using forceguide::WheelGeometry;

constexpr double kPi = 3.14159265358979323846;

void expect_invalid(const Geometry& g, const std::string& field) {
  try {
    g.validate();
    ADD_FAILURE() << "no exception; expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace

// The thesis's platform: axes on a square at L_diag = 0.2501 m, one per quadrant in the
// documented order, L_arm = 0.0903 m, radius 0.08 m, steering range [-90, 90] deg.
TEST(Azimut3Geometry, LayoutFollowsTheWheelOrder) {
  const Geometry g = forceguide::azimut3_geometry();
  EXPECT_NO_THROW(g.validate());
  const double d = 0.2501 / std::sqrt(2.0);
  const double sx[4] = {+1, -1, -1, +1};  // front, rear, rear, front
  const double sy[4] = {+1, +1, -1, -1};  // left, left, right, right
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = g.wheels[i];
    EXPECT_NEAR(w.axis.x, sx[i] * d, 1e-12) << "wheel " << i;
    EXPECT_NEAR(w.axis.y, sy[i] * d, 1e-12) << "wheel " << i;
    EXPECT_NEAR(std::hypot(w.axis.x, w.axis.y), 0.2501, 1e-12);
    EXPECT_DOUBLE_EQ(w.arm, 0.0903);
    EXPECT_NEAR(w.steer_min, -kPi / 2.0, 1e-12);
    EXPECT_NEAR(w.steer_max, kPi / 2.0, 1e-12);
    // Contacts outboard: left wheels offset to the left of their rolling direction.
    EXPECT_EQ(w.arm_side, sy[i]);
  }
  EXPECT_DOUBLE_EQ(g.wheel_radius, 0.08);
}

// The chassis is symmetric left-right: wheel 0 mirrors wheel 3 and wheel 1 mirrors wheel 2,
// with the arm on the mirrored side (the premise of the estimator's mirror-symmetry test).
TEST(Azimut3Geometry, MirrorSymmetric) {
  const Geometry g = forceguide::azimut3_geometry();
  const std::size_t mirror[4] = {3, 2, 1, 0};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& a = g.wheels[i];
    const WheelGeometry& b = g.wheels[mirror[i]];
    EXPECT_NEAR(a.axis.x, b.axis.x, 1e-15);
    EXPECT_NEAR(a.axis.y, -b.axis.y, 1e-15);
    EXPECT_EQ(a.arm_side, -b.arm_side);
  }
}

// u(beta) is the unit vector at angle beta from +x, counter-clockwise.
TEST(RollingDirection, UnitVectorAtBeta) {
  const Vec2 u0 = forceguide::rolling_direction(0.0);
  EXPECT_DOUBLE_EQ(u0.x, 1.0);
  EXPECT_DOUBLE_EQ(u0.y, 0.0);
  const Vec2 u90 = forceguide::rolling_direction(kPi / 2.0);
  EXPECT_NEAR(u90.x, 0.0, 1e-15);
  EXPECT_NEAR(u90.y, 1.0, 1e-15);
  const Vec2 u = forceguide::rolling_direction(-0.7);
  EXPECT_NEAR(u.x * u.x + u.y * u.y, 1.0, 1e-15);
  EXPECT_LT(u.y, 0.0);
}

// B_i is at distance L_arm from A_i, on the axle (perpendicular to the rolling direction), on
// the arm's side: (u x (B - A))_z = arm_side * arm.
TEST(ContactPoint, OnTheAxleAtArmLengthOnTheArmSide) {
  const Geometry g = forceguide::azimut3_geometry();
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = g.wheels[i];
    for (double beta = -kPi / 2.0; beta <= kPi / 2.0 + 1e-12; beta += kPi / 12.0) {
      const Vec2 b = forceguide::contact_point(w, beta);
      const double dx = b.x - w.axis.x, dy = b.y - w.axis.y;
      EXPECT_NEAR(std::hypot(dx, dy), w.arm, 1e-12);
      EXPECT_NEAR(dx * std::cos(beta) + dy * std::sin(beta), 0.0, 1e-12);
      EXPECT_NEAR(std::cos(beta) * dy - std::sin(beta) * dx, w.arm_side * w.arm, 1e-12);
    }
  }
}

// Hand values: wheel 0 (front-left, arm to the left) at beta = 0 has its contact straight to
// the left of A_0; at beta = pi/2 (rolling along +y) straight behind it (left of +y is -x).
TEST(ContactPoint, HandValues) {
  const Geometry g = forceguide::azimut3_geometry();
  const double d = 0.2501 / std::sqrt(2.0);
  Vec2 b = forceguide::contact_point(g.wheels[0], 0.0);
  EXPECT_NEAR(b.x, d, 1e-12);
  EXPECT_NEAR(b.y, d + 0.0903, 1e-12);
  b = forceguide::contact_point(g.wheels[0], kPi / 2.0);
  EXPECT_NEAR(b.x, d - 0.0903, 1e-12);
  EXPECT_NEAR(b.y, d, 1e-12);
  // Wheel 2 (rear-right, arm to the right): at beta = 0 its contact is to the right of A_2.
  b = forceguide::contact_point(g.wheels[2], 0.0);
  EXPECT_NEAR(b.x, -d, 1e-12);
  EXPECT_NEAR(b.y, -d - 0.0903, 1e-12);
}

// Over the whole steering range every contact stays outboard (never under the chassis):
// left wheels have B_y >= A_y, right wheels B_y <= A_y.
TEST(ContactPoint, OutboardOverTheSteeringRange) {
  const Geometry g = forceguide::azimut3_geometry();
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = g.wheels[i];
    for (int k = 0; k <= 36; ++k) {
      const double beta = w.steer_min + (w.steer_max - w.steer_min) * k / 36.0;
      const Vec2 b = forceguide::contact_point(w, beta);
      if (w.axis.y > 0) EXPECT_GE(b.y, w.axis.y - 1e-12) << i << " " << beta;
      else EXPECT_LE(b.y, w.axis.y + 1e-12) << i << " " << beta;
    }
  }
}

// square_geometry puts A_i at l_diag (cos alpha_i, sin alpha_i).
TEST(SquareGeometry, AxesOnTheCircle) {
  const forceguide::WheelArray alpha{0.5, 2.5, 3.8, 5.5};
  const Geometry g = forceguide::square_geometry(0.3, alpha, 0.05, 0.1, -2.0, 2.0);
  EXPECT_NO_THROW(g.validate());
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(g.wheels[i].axis.x, 0.3 * std::cos(alpha[i]), 1e-15);
    EXPECT_NEAR(g.wheels[i].axis.y, 0.3 * std::sin(alpha[i]), 1e-15);
    EXPECT_DOUBLE_EQ(g.wheels[i].arm, 0.05);
    EXPECT_DOUBLE_EQ(g.wheels[i].steer_min, -2.0);
    EXPECT_DOUBLE_EQ(g.wheels[i].steer_max, 2.0);
  }
  EXPECT_DOUBLE_EQ(g.wheel_radius, 0.1);
}

// Each unphysical field is rejected, and the message names it.
TEST(GeometryValidate, InvalidFieldsThrowNamingTheField) {
  const Geometry good = forceguide::azimut3_geometry();
  Geometry g = good;
  g.wheel_radius = 0.0;
  expect_invalid(g, "wheel_radius");
  g = good;
  g.wheel_radius = -0.08;
  expect_invalid(g, "wheel_radius");
  g = good;
  g.wheels[2].arm = 0.0;  // zero arm: no moment, the torque cannot be inverted
  expect_invalid(g, "arm");
  g = good;
  g.wheels[1].arm = -0.09;
  expect_invalid(g, "arm");
  g = good;
  g.wheels[3].arm_side = 0.5;
  expect_invalid(g, "arm_side");
  g = good;
  g.wheels[0].steer_max = 1.0;  // range 1 + pi/2 < pi: some rolling directions unreachable
  expect_invalid(g, "steer");
  g = good;
  g.wheels[0].axis.x = std::nan("");
  expect_invalid(g, "axis");
  g = good;
  g.wheels[0].arm = std::numeric_limits<double>::infinity();
  expect_invalid(g, "arm");
}

// Four wheels that are one (all at the same place: four equal alpha_deg) or a platform 2000 km
// across are not a geometry: named, with the reason.
TEST(Geometry, WheelsMustBeDistinctAndNearP) {
  forceguide::Geometry same = forceguide::azimut3_geometry();
  for (auto& w : same.wheels) w.axis = same.wheels[0].axis;
  EXPECT_THROW(same.validate(), std::invalid_argument);
  forceguide::Geometry huge = forceguide::azimut3_geometry();
  huge.wheels[2].axis = {1e6, 0.0};
  EXPECT_THROW(huge.validate(), std::invalid_argument);
  EXPECT_NO_THROW(forceguide::azimut3_geometry().validate());
}
