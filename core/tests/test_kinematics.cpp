// Tests of the kinematics (twist -> ICR -> wheel set points, and odometry back). For a rigid
// chassis moving with twist (vx, vy, wz) at P, a point X moves at (vx - wz X_y, vy + wz X_x).
// A wheel rolls without side slip when its contact B_i moves along its rolling direction u_i at
// |wheel_speed| * radius; then its axle line (through A_i and B_i) passes through the planar
// ICR (-vy/wz, vx/wz). Expectations below come from these facts, with B_i computed here.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "forceguide/kinematics.hpp"

namespace {

using forceguide::Geometry;
using forceguide::Icr;
using forceguide::Kinematics;
using forceguide::KinematicsParams;
using forceguide::kNumWheels;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::WheelArray;
using forceguide::WheelCommand;
using forceguide::WheelGeometry;

constexpr double kPi = 3.14159265358979323846;
constexpr double kL = 0.2501, kArm = 0.0903, kRadius = 0.08;

Vec2 contact(const WheelGeometry& w, double beta) {
  const double off = w.arm_side * w.arm;
  return {w.axis.x - off * std::sin(beta), w.axis.y + off * std::cos(beta)};
}

Vec2 point_velocity(const Twist& t, const Vec2& p) { return {t.vx - t.wz * p.y, t.vy + t.wz * p.x}; }

// Every wheel of the command rolls without slip under the twist, within its steering range.
void expect_rolls_without_slip(const Geometry& g, const Twist& t, const WheelCommand& cmd,
                               const std::string& what) {
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& w = g.wheels[i];
    const double beta = cmd.steer_angle[i];
    EXPECT_GE(beta, w.steer_min - 1e-12) << what << " wheel " << i;
    EXPECT_LE(beta, w.steer_max + 1e-12) << what << " wheel " << i;
    const Vec2 v = point_velocity(t, contact(w, beta));
    const double along = v.x * std::cos(beta) + v.y * std::sin(beta);
    const double across = -v.x * std::sin(beta) + v.y * std::cos(beta);
    EXPECT_NEAR(across, 0.0, 1e-9) << what << " wheel " << i << ": side slip";
    EXPECT_NEAR(cmd.wheel_speed[i] * g.wheel_radius, along, 1e-9) << what << " wheel " << i;
    EXPECT_NEAR(std::abs(cmd.wheel_speed[i]) * g.wheel_radius, std::hypot(v.x, v.y), 1e-9) << what;
    if (std::abs(t.wz) > 1e-6) {  // the axle line passes through the planar ICR
      const Vec2 icr{-t.vy / t.wz, t.vx / t.wz};
      const double dx = icr.x - w.axis.x, dy = icr.y - w.axis.y;
      const double dot = dx * std::cos(beta) + dy * std::sin(beta);
      EXPECT_NEAR(dot, 0.0, 1e-9 * std::max(1.0, std::hypot(dx, dy))) << what << " wheel " << i;
    }
  }
}

using forceguide::testing::expect_invalid;

}  // namespace

// `count` random twists from random current steering angles, with a fixed seed.
static void check_random_twists(const Geometry& g, unsigned seed, int count, double v_max, double w_max,
                         double steer_max) {
  const Kinematics kin(g, KinematicsParams{});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> v(-v_max, v_max), w(-w_max, w_max), steer(-steer_max, steer_max);
  for (int k = 0; k < count; ++k) {
    const Twist t{v(rng), v(rng), w(rng)};
    WheelArray current;
    for (double& c : current) c = steer(rng);
    const WheelCommand cmd = kin.to_wheels(t, current);
    expect_rolls_without_slip(g, t, cmd, "case " + std::to_string(k));
    const Twist back = kin.to_twist(cmd.steer_angle, cmd.wheel_speed);
    EXPECT_NEAR(back.vx, t.vx, 1e-9) << k;
    EXPECT_NEAR(back.vy, t.vy, 1e-9) << k;
    EXPECT_NEAR(back.wz, t.wz, 1e-9) << k;
  }
}

// Random twists (fixed seed): every wheel's axle passes through the ICR, its contact moves along
// its rolling direction at |wheel_speed| * radius, its angle stays in range; and odometry from
// those wheel states recovers the twist.
TEST(Kinematics, RandomTwistsRollWithoutSlipAndRoundTrip) {
  check_random_twists(forceguide::azimut3_geometry(), 42, 500, 0.6, 1.5, kPi / 2);
}

// The same on an irregular geometry with a wider steering range and unequal arm sides.
TEST(Kinematics, RandomTwistsIrregularGeometry) {
  Geometry g = forceguide::square_geometry(0.4, {0.3, 2.0, 3.5, 5.0}, 0.07, 0.1, -2.5, 2.5);
  g.wheels[1].arm_side = -1.0;
  check_random_twists(g, 1234, 300, 1.0, 2.0, 2.5);
}

// Forward translation: all wheels at 0, speed v / r. Reversing does not swing the wheels round
// (pi is out of range): they stay at 0 and spin backwards.
TEST(Kinematics, PureTranslationX) {
  const Kinematics kin(forceguide::azimut3_geometry(), KinematicsParams{});
  for (double vx : {0.4, -0.3}) {
    const WheelCommand cmd = kin.to_wheels(Twist{vx, 0.0, 0.0}, WheelArray{0.1, -0.1, 0.2, 0.0});
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(cmd.steer_angle[i], 0.0, 1e-12);
      EXPECT_NEAR(cmd.wheel_speed[i], vx / kRadius, 1e-12);
    }
  }
}

// Sideways translation: rolling directions along y (pi/2 or -pi/2 with the speed's sign
// flipped), contact speed |vy|.
TEST(Kinematics, PureTranslationY) {
  const Kinematics kin(forceguide::azimut3_geometry(), KinematicsParams{});
  const double vy = 0.25;
  const WheelCommand cmd = kin.to_wheels(Twist{0.0, vy, 0.0}, WheelArray{1.4, 1.4, -1.4, -1.4});
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(std::cos(cmd.steer_angle[i]), 0.0, 1e-12);
    EXPECT_NEAR(cmd.wheel_speed[i] * kRadius * std::sin(cmd.steer_angle[i]), vy, 1e-12);
  }
  // Closest to the current angle: +pi/2 for wheels at 1.4, -pi/2 (flipped) for wheels at -1.4.
  EXPECT_NEAR(cmd.steer_angle[0], kPi / 2, 1e-12);
  EXPECT_NEAR(cmd.steer_angle[2], -kPi / 2, 1e-12);
  EXPECT_NEAR(cmd.wheel_speed[2], -vy / kRadius, 1e-12);
}

// Rotation in place: every rolling direction tangent to the circle through the axes
// (u_i . A_i = 0), the contacts radial at |PB_i| = L + a, so |wheel_speed| r = |wz| (L + a).
TEST(Kinematics, PureRotation) {
  const Geometry g = forceguide::azimut3_geometry();
  const Kinematics kin(g, KinematicsParams{});
  const double wz = 0.8;
  const WheelCommand cmd = kin.to_wheels(Twist{0.0, 0.0, wz}, WheelArray{});
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double b = cmd.steer_angle[i];
    EXPECT_NEAR(g.wheels[i].axis.x * std::cos(b) + g.wheels[i].axis.y * std::sin(b), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(b), kPi / 4, 1e-12);
    EXPECT_NEAR(std::abs(cmd.wheel_speed[i]) * kRadius, wz * (kL + kArm), 1e-12);
  }
  expect_rolls_without_slip(g, Twist{0.0, 0.0, wz}, cmd, "rotation");
}

// A zero twist leaves every wheel where it is, stopped.
TEST(Kinematics, ZeroTwistKeepsCurrentAngles) {
  const Kinematics kin(forceguide::azimut3_geometry(), KinematicsParams{});
  const WheelArray current{0.3, -1.2, 0.0, 1.5};
  const WheelCommand cmd = kin.to_wheels(Twist{}, current);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_EQ(cmd.steer_angle[i], current[i]);
    EXPECT_EQ(cmd.wheel_speed[i], 0.0);
  }
}

// ICR on the steering axis A_0: wheel 0's axis does not move, so any angle is consistent and it
// keeps its own; but its contact, L_arm from the axis, swings round A_0 at wz L_arm along u_0:
// v_B0 = wz z x (B0 - A0) = -s_0 a wz u_0, so wheel_speed_0 r = -s_0 a wz (no scrubbing).
TEST(Kinematics, IcrOnASteeringAxis) {
  const Geometry g = forceguide::azimut3_geometry();
  const Kinematics kin(g, KinematicsParams{});
  const double wz = 0.5;
  const Vec2 a0 = g.wheels[0].axis;
  const Twist t{wz * a0.y, -wz * a0.x, wz};  // v(A0) = 0
  const WheelArray current{0.3, 0.0, 0.0, 0.0};
  const WheelCommand cmd = kin.to_wheels(t, current);
  EXPECT_EQ(cmd.steer_angle[0], 0.3);
  EXPECT_NEAR(cmd.wheel_speed[0] * kRadius, -g.wheels[0].arm_side * kArm * wz, 1e-12);
  expect_rolls_without_slip(g, t, cmd, "ICR on A0");
}

// Steering continuity: of the two equivalent angles (beta, beta +- pi) inside the range, the one
// nearer the current angle is chosen, and the wheel speed changes sign with it.
TEST(Kinematics, ChoosesTheEquivalentAngleNearestTheCurrentOne) {
  const Kinematics kin(forceguide::azimut3_geometry(), KinematicsParams{});
  // Direction of motion at 80 deg: candidates 80 deg and -100 deg (out of range) -> 80 deg only.
  const Twist t{0.3 * std::cos(1.4), 0.3 * std::sin(1.4), 0.0};
  const WheelCommand cmd = kin.to_wheels(t, WheelArray{-1.5, -1.5, -1.5, -1.5});
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(cmd.steer_angle[i], 1.4, 1e-12);
    EXPECT_NEAR(cmd.wheel_speed[i], 0.3 / kRadius, 1e-12);
  }
  // Motion at 100 deg: 100 deg is out of range, so the wheels roll backwards at -80 deg.
  const Twist t2{0.3 * std::cos(1.75), 0.3 * std::sin(1.75), 0.0};
  const WheelCommand cmd2 = kin.to_wheels(t2, WheelArray{1.5, 1.5, 1.5, 1.5});
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(cmd2.steer_angle[i], 1.75 - kPi, 1e-12);
    EXPECT_NEAR(cmd2.wheel_speed[i], -0.3 / kRadius, 1e-12);
  }
}

// limit_steer: the representative of beta (mod pi) in range nearest `current`, with the flip.
TEST(Kinematics, LimitSteer) {
  const WheelGeometry w = forceguide::azimut3_geometry().wheels[0];  // [-pi/2, pi/2]
  bool flipped = true;
  EXPECT_NEAR(forceguide::limit_steer(w, 0.5, 0.0, flipped), 0.5, 1e-12);
  EXPECT_FALSE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(w, 2.0, 0.0, flipped), 2.0 - kPi, 1e-12);
  EXPECT_TRUE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(w, -2.5, 0.0, flipped), -2.5 + kPi, 1e-12);
  EXPECT_TRUE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(w, 0.5 + 2 * kPi, 0.0, flipped), 0.5, 1e-12);
  EXPECT_FALSE(flipped);
  // At the edge both +pi/2 and -pi/2 are in range: the nearer to current wins.
  EXPECT_NEAR(forceguide::limit_steer(w, kPi / 2, 1.4, flipped), kPi / 2, 1e-12);
  EXPECT_FALSE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(w, kPi / 2, -1.4, flipped), -kPi / 2, 1e-12);
  EXPECT_TRUE(flipped);
  // A wider range [-3, 3]: the steering cannot pass through its stops, so "nearest" is measured
  // within the range. beta = -2.5 from 2.9: -2.5 is 5.4 rad away, -2.5 + pi = 0.64 only 2.26.
  WheelGeometry wide = w;
  wide.steer_min = -3.0;
  wide.steer_max = 3.0;
  EXPECT_NEAR(forceguide::limit_steer(wide, -2.5, 2.9, flipped), -2.5 + kPi, 1e-12);
  EXPECT_TRUE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(wide, 2.8, -2.9, flipped), 2.8 - kPi, 1e-12);
  EXPECT_TRUE(flipped);
  EXPECT_NEAR(forceguide::limit_steer(wide, 2.8, 2.0, flipped), 2.8, 1e-12);
  EXPECT_FALSE(flipped);
}

// angle_difference is the signed shortest rotation from b to a, in [-pi, pi].
TEST(Kinematics, AngleDifference) {
  EXPECT_NEAR(forceguide::angle_difference(0.5, 0.2), 0.3, 1e-15);
  EXPECT_NEAR(forceguide::angle_difference(3.0, -3.0), 6.0 - 2 * kPi, 1e-12);
  EXPECT_NEAR(forceguide::angle_difference(-3.0, 3.0), 2 * kPi - 6.0, 1e-12);
  EXPECT_NEAR(forceguide::angle_difference(0.1 + 4 * kPi, 0.0), 0.1, 1e-12);
}

// The ICR on the unit sphere: a pure translation lies on the equator (z = 0), a pure CCW
// rotation is the centre (0, 0, 1), the point is a unit vector, eta the twist's magnitude.
TEST(Icr, SpherePoints) {
  const double ls = 0.2501;
  const Icr tr = forceguide::icr_from_twist(Twist{0.3, -0.4, 0.0}, ls);
  EXPECT_EQ(tr.z, 0.0);
  EXPECT_NEAR(tr.eta, 0.5, 1e-15);
  EXPECT_NEAR(tr.x, 0.8, 1e-15);   // -vy / eta
  EXPECT_NEAR(tr.y, 0.6, 1e-15);   // vx / eta
  Vec2 planar;
  EXPECT_FALSE(tr.planar(ls, planar));
  const Icr rot = forceguide::icr_from_twist(Twist{0.0, 0.0, 0.7}, ls);
  EXPECT_NEAR(rot.x, 0.0, 1e-15);
  EXPECT_NEAR(rot.y, 0.0, 1e-15);
  EXPECT_NEAR(rot.z, 1.0, 1e-15);
  EXPECT_NEAR(rot.eta, 0.7 * ls, 1e-15);
  ASSERT_TRUE(rot.planar(ls, planar));
  EXPECT_NEAR(planar.x, 0.0, 1e-15);
  EXPECT_NEAR(planar.y, 0.0, 1e-15);
}

// The sphere point projects to the planar ICR (-vy/wz, vx/wz), and twist_from_icr inverts
// icr_from_twist for any twist, including translations and large rotations.
TEST(Icr, PlanarProjectionAndRoundTrip) {
  const double ls = 0.2501;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    Twist t{v(rng), v(rng), 3.0 * v(rng)};
    if (k % 10 == 0) t.wz = 0.0;
    if (k % 10 == 1) t.vx = t.vy = 0.0;
    const Icr icr = forceguide::icr_from_twist(t, ls);
    EXPECT_NEAR(icr.x * icr.x + icr.y * icr.y + icr.z * icr.z, 1.0, 1e-12);
    EXPECT_NEAR(icr.eta, std::sqrt(t.vx * t.vx + t.vy * t.vy + t.wz * t.wz * ls * ls), 1e-12);
    Vec2 p;
    if (t.wz != 0.0) {
      ASSERT_TRUE(icr.planar(ls, p));
      EXPECT_NEAR(p.x, -t.vy / t.wz, 1e-9 * std::max(1.0, std::abs(p.x)));
      EXPECT_NEAR(p.y, t.vx / t.wz, 1e-9 * std::max(1.0, std::abs(p.y)));
    } else {
      EXPECT_FALSE(icr.planar(ls, p));
    }
    const Twist back = forceguide::twist_from_icr(icr, ls);
    EXPECT_NEAR(back.vx, t.vx, 1e-12);
    EXPECT_NEAR(back.vy, t.vy, 1e-12);
    EXPECT_NEAR(back.wz, t.wz, 1e-12);
  }
  const Twist zero = forceguide::twist_from_icr(forceguide::icr_from_twist(Twist{}, ls), ls);
  EXPECT_EQ(zero.vx, 0.0);
  EXPECT_EQ(zero.vy, 0.0);
  EXPECT_EQ(zero.wz, 0.0);
}

// Commanding through the sphere is the same as commanding the twist.
TEST(Kinematics, ToWheelsFromIcrEqualsFromTwist) {
  const Geometry g = forceguide::azimut3_geometry();
  const Kinematics kin(g, KinematicsParams{});
  const Twist t{0.2, -0.1, 0.6};
  const WheelArray current{0.1, 0.2, -0.3, 0.4};
  const WheelCommand a = kin.to_wheels(t, current);
  const WheelCommand b = kin.to_wheels(forceguide::icr_from_twist(t, KinematicsParams{}.icr_length_scale), current);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(a.steer_angle[i], b.steer_angle[i], 1e-12);
    EXPECT_NEAR(a.wheel_speed[i], b.wheel_speed[i], 1e-12);
  }
}

// Odometry hand cases: all wheels at 0 rolling at w gives the pure translation w r. With the
// left wheels faster than the right ones, the left side moves faster (v = vx - wz y), which is a
// right turn (wz < 0), at the mean speed by symmetry.
TEST(Kinematics, OdometryHandCase) {
  const Kinematics kin(forceguide::azimut3_geometry(), KinematicsParams{});
  const Twist t = kin.to_twist(WheelArray{0, 0, 0, 0}, WheelArray{2.5, 2.5, 2.5, 2.5});
  EXPECT_NEAR(t.vx, 2.5 * kRadius, 1e-12);
  EXPECT_NEAR(t.vy, 0.0, 1e-12);
  EXPECT_NEAR(t.wz, 0.0, 1e-12);
  const Twist turn = kin.to_twist(WheelArray{0, 0, 0, 0}, WheelArray{3.0, 3.0, 2.0, 2.0});
  EXPECT_LT(turn.wz, 0.0);
  EXPECT_NEAR(turn.vx, 2.5 * kRadius, 1e-12);  // symmetric: the mean
}

// Odometry is the least-squares twist of the 8 rows (rolling speed, no side slip): at the
// answer the residual is orthogonal to every row's column, i.e. the gradient of the squared
// residual, summed here row by row from the rows themselves, vanishes -- for any angles and
// speeds, consistent or not, and for the two entry points (angles, or their cosines and sines).
TEST(Kinematics, OdometryIsTheLeastSquaresTwistOfTheEightRows) {
  const Geometry g = forceguide::azimut3_geometry();
  const Kinematics kin(g, KinematicsParams{});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.5, 1.5), speed(-8.0, 8.0);
  for (int trial = 0; trial < 200; ++trial) {
    WheelArray beta{}, phi{}, c{}, s{};
    for (std::size_t i = 0; i < 4; ++i) {
      beta[i] = angle(rng);
      phi[i] = speed(rng);
      c[i] = std::cos(beta[i]);
      s[i] = std::sin(beta[i]);
    }
    const Twist t = kin.to_twist(beta, phi);
    const Twist same = kin.to_twist(c, s, phi);
    EXPECT_EQ(t.vx, same.vx);
    EXPECT_EQ(t.wz, same.wz);
    double gradient[3] = {0.0, 0.0, 0.0};
    for (std::size_t i = 0; i < 4; ++i) {
      const forceguide::WheelGeometry& w = g.wheels[i];
      const double bx = w.axis.x - w.arm_side * w.arm * s[i], by = w.axis.y + w.arm_side * w.arm * c[i];
      const double rolling[3] = {c[i], s[i], bx * s[i] - by * c[i]};
      const double lateral[3] = {-s[i], c[i], bx * c[i] + by * s[i]};
      const double e_roll = rolling[0] * t.vx + rolling[1] * t.vy + rolling[2] * t.wz - g.wheel_radius * phi[i];
      const double e_lat = lateral[0] * t.vx + lateral[1] * t.vy + lateral[2] * t.wz;
      for (int k = 0; k < 3; ++k) gradient[k] += rolling[k] * e_roll + lateral[k] * e_lat;
    }
    for (double d : gradient) EXPECT_NEAR(d, 0.0, 1e-12);
  }
}

// Invalid parameters and geometries are rejected, naming the field.
TEST(Kinematics, InvalidParamsThrowNamingTheField) {
  const Geometry g = forceguide::azimut3_geometry();
  auto with = [&g](auto change) {
    return [g, change] {
      KinematicsParams p;
      change(p);
      Kinematics k(g, p);
    };
  };
  expect_invalid(with([](KinematicsParams& p) { p.icr_length_scale = 0.0; }), "icr_length_scale");
  expect_invalid(with([](KinematicsParams& p) { p.min_contact_speed = -1e-6; }), "min_contact_speed");
  Geometry bad = g;
  bad.wheel_radius = 0.0;
  expect_invalid([&bad] { Kinematics k(bad, KinematicsParams{}); }, "wheel_radius");
}
