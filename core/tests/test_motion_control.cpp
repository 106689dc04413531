// Tests of MotionControl: coordinated steering from one ICR on the unit sphere. Checked at every
// tick, against geometry written here rather than the core's:
//   - concurrency: the axle lines of the four set points meet at one point (the 4x3 no-side-slip
//     matrix of rows [-sin b, cos b, A_x cos b + A_y sin b] has a zero singular value), and the
//     output twist is its null vector (no contact slides sideways);
//   - the wheel speeds are the rigid-body speeds of the contacts B_i = A_i + s_i a n_i along
//     their rolling directions, for the output twist, over r;
//   - rates: every set point moves by at most steer_rate dt, the ICR by at most icr_rate dt;
//   - no flip: no set point jumps (by ~pi) and no wheel reverses while the platform moves;
//   - the steering range.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "forceguide/motion_control.hpp"
#include "forceguide/supervisor.hpp"

namespace {

using forceguide::Geometry;
using forceguide::Icr;
using forceguide::kNumWheels;
using forceguide::Mode;
using forceguide::MotionControl;
using forceguide::MotionControlOutput;
using forceguide::MotionControlParams;
using forceguide::Twist;
using forceguide::WheelArray;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;
constexpr double kLengthScale = 0.2501;  // KinematicsParams' default icr_length_scale

// The unit vector of the sphere for a twist, by hand: (-vy, vx, wz L) normalised.
Icr sphere_point(const Twist& t) {
  const double x = -t.vy, y = t.vx, z = t.wz * kLengthScale;
  const double n = std::sqrt(x * x + y * y + z * z);
  return {x / n, y / n, z / n, n};
}

double sphere_angle(const Icr& a, const Icr& b) {
  const double d = std::clamp(a.x * b.x + a.y * b.y + a.z * b.z, -1.0, 1.0);
  return std::acos(d);
}

// Angles putting every axle through the planar ICR (x, y), in [-90, 90] deg (by hand).
WheelArray angles_for_icr(const Geometry& g, double x, double y) {
  WheelArray beta{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    double b = std::atan2(g.wheels[i].axis.x - x, -(g.wheels[i].axis.y - y));
    if (b > kPi / 2) b -= kPi;
    if (b < -kPi / 2) b += kPi;
    beta[i] = b;
  }
  return beta;
}

struct Checker {
  Geometry g;
  MotionControlParams p;
  bool has_previous = false;
  MotionControlOutput previous{};
  double max_icr_step = 0.0;

  // All per-tick invariants of a running output (wheel speeds may be zero).
  void check(const MotionControlOutput& o, const std::string& what) {
    const WheelArray& b = o.wheels.steer_angle;
    const double speed = std::hypot(o.twist.vx, o.twist.vy) + std::abs(o.twist.wz) * kLengthScale;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      ASSERT_TRUE(std::isfinite(b[i]) && std::isfinite(o.wheels.wheel_speed[i])) << what;
      EXPECT_GE(b[i], g.wheels[i].steer_min - 1e-12) << what << " wheel " << i;
      EXPECT_LE(b[i], g.wheels[i].steer_max + 1e-12) << what << " wheel " << i;
      // rigid-body contact speed for the output twist
      const forceguide::Vec2 c = forceguide::testing::contact_by_hand(g.wheels[i], b[i]);
      const double vx = o.twist.vx - o.twist.wz * c.y, vy = o.twist.vy + o.twist.wz * c.x;
      EXPECT_NEAR(o.wheels.wheel_speed[i] * g.wheel_radius, vx * std::cos(b[i]) + vy * std::sin(b[i]), 1e-9)
          << what << " wheel " << i;
      // no side slip of the contact
      EXPECT_NEAR(-vx * std::sin(b[i]) + vy * std::cos(b[i]), 0.0, 1e-9) << what << " wheel " << i;
    }
    if (!o.reconfiguring) {
      EXPECT_LT(forceguide::testing::axle_concurrency(g, b), 1e-6) << what;
    }
    if (has_previous) {
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        const double moved = std::abs(b[i] - previous.wheels.steer_angle[i]);
        EXPECT_LE(moved, p.steer_rate * kDt + 1e-9) << what << " wheel " << i;
        const double before = previous.wheels.wheel_speed[i], now = o.wheels.wheel_speed[i];
        if (speed > 1e-6 && std::abs(before) > 1e-3 && std::abs(now) > 1e-3) {
          EXPECT_GT(before * now, 0.0) << what << " wheel " << i << " reversed";
        }
      }
      if (!o.reconfiguring && !previous.reconfiguring) {
        const double step = sphere_angle(o.icr, previous.icr);
        EXPECT_LE(step, p.icr_rate * kDt + 1e-9) << what;
        max_icr_step = std::max(max_icr_step, step);
      }
    }
    previous = o;
    has_previous = true;
  }
};

MotionControl make(const Geometry& g, const MotionControlParams& p, Mode mode, WheelArray* start = nullptr) {
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc(g, forceguide::KinematicsParams{}, p);
  mc.reset(sup.default_steer(mode), sup.rest_icr(mode));
  if (start != nullptr) *start = sup.default_steer(mode);
  return mc;
}

bool still(const Twist& t) { return std::hypot(t.vx, t.vy) < 0.02 && std::abs(t.wz) < 0.05; }

}  // namespace

// Moving straight at 0.3 m/s, the target becomes an R = 0.5 m turn to the left, then the same
// turn to the right: the ICR slews on the sphere (at icr_rate at most), every tick's set points
// keep their axles concurrent, no wheel flips or reverses, and at the end the twist and the
// angles are the target's (axles through (0, +-0.5) by hand).
TEST(MotionControl, SlewBetweenTurnsKeepsTheAxlesConcurrent) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  Checker check{g, p};
  WheelArray measured = sup.default_steer(Mode::kForward);
  const Twist straight{0.3, 0.0, 0.0}, left{0.3, 0.0, 0.6}, right{0.3, 0.0, -0.6};
  const struct {
    Twist target;
    int ticks;
    double icr_x, icr_y;
  } legs[] = {{straight, 1000, 0.0, 1e9}, {left, 2500, 0.0, 0.5}, {right, 3500, 0.0, -0.5}};
  for (const auto& leg : legs) {
    check.max_icr_step = 0.0;
    bool limited = false;
    for (int n = 0; n < leg.ticks; ++n) {
      const MotionControlOutput& o =
          mc.step(leg.target, sup.rest_icr(Mode::kForward), false, still(check.previous.twist), measured, kDt);
      check.check(o, "leg icr_y " + std::to_string(leg.icr_y) + " tick " + std::to_string(n));
      EXPECT_FALSE(o.reconfiguring);  // moving: the ICR slews, the wheels never reconfigure
      limited = limited || o.limited;
      measured = o.wheels.steer_angle;
      if (::testing::Test::HasFailure()) return;
    }
    const MotionControlOutput& o = mc.last();
    EXPECT_NEAR(o.twist.vx, leg.target.vx, 1e-6);
    EXPECT_NEAR(o.twist.vy, leg.target.vy, 1e-6);
    EXPECT_NEAR(o.twist.wz, leg.target.wz, 1e-6);
    EXPECT_FALSE(o.limited);
    EXPECT_TRUE(limited);
    const WheelArray want = leg.icr_y > 1e8 ? WheelArray{} : angles_for_icr(g, leg.icr_x, leg.icr_y);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(o.wheels.steer_angle[i], want[i], 1e-6) << i;
    }
    // The ICR travelled at the rate limit (it slewed, it did not jump), except on the first leg.
    const Icr start = sphere_point(straight), end = sphere_point(leg.target);
    if (sphere_angle(start, end) > 0.1) {
      EXPECT_GT(check.max_icr_step, 0.99 * p.icr_rate * kDt);
    }
  }
}

// A turn given up midway: moving at 0.3 m/s, the ICR slews toward an R = 0.5 m turn, and after
// 0.3 s the target is straight again, behind the slew. The slew brakes through zero at
// icr_brake before it comes back: every steering set point's rate changes by at most what the
// brake allows per tick (bounded by hand: a wheel's rate is at most 2 x the ICR's here), never
// reversing in one tick (as it did: a jump of about twice the rate), and the ICR's speed falls
// by icr_brake dt per tick until it turns.
TEST(MotionControl, AReversedSlewBrakesThroughZero) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  WheelArray measured = sup.default_steer(Mode::kForward), rate{};
  const Twist straight{0.3, 0.0, 0.0}, left{0.3, 0.0, 0.6};
  double worst_change = 0.0, peak_rate = 0.0, speed_before = 0.0;
  int braking_ticks = 0;
  bool reversing = false;
  for (int n = 0; n < 3000; ++n) {
    const Twist& target = n < 1000 ? straight : n < 1300 ? left : straight;
    const WheelArray before = mc.last().wheels.steer_angle;
    const MotionControlOutput& o = mc.step(target, sup.rest_icr(Mode::kForward), false, false, measured, kDt);
    measured = o.wheels.steer_angle;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double r = (o.wheels.steer_angle[i] - before[i]) / kDt;
      if (n > 1000) worst_change = std::max(worst_change, std::abs(r - rate[i]));
      peak_rate = std::max(peak_rate, std::abs(r));
      rate[i] = r;
    }
    if (n == 1300) reversing = true;  // the first tick with the target behind the slew
    if (reversing && speed_before > p.icr_brake * kDt) {
      EXPECT_NEAR(speed_before - mc.icr_speed(), p.icr_brake * kDt, 1e-9) << n;
      ++braking_ticks;
    } else if (reversing) {
      reversing = false;  // stopped: from here it slews toward the target
    }
    speed_before = mc.icr_speed();
  }
  EXPECT_GT(braking_ticks, 10);
  EXPECT_GT(peak_rate, 0.2);  // the wheels did steer fast
  EXPECT_LT(worst_change, 2.0 * std::max(p.icr_brake, p.icr_accel) * kDt + 1e-9);
  EXPECT_NEAR(mc.last().twist.wz, 0.0, 1e-6);  // and it lands straight
}

// The speed along the ICR follows the target's through two cascaded lags of tau / 2 (tau =
// speed_time_constant): from rest along the rest ICR, s(t) = S (1 - (1 + t / T) e^{-t / T}),
// T = tau / 2. halt() zeroes it at once.
TEST(MotionControl, SpeedFollowsTwoCascadedLagsAndHaltStops) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  WheelArray measured = sup.default_steer(Mode::kForward);
  const double S = 0.4, T = 0.5 * p.speed_time_constant;
  double worst = 0.0;
  for (int n = 1; n <= 600; ++n) {
    const MotionControlOutput& o = mc.step({S, 0.0, 0.0}, sup.rest_icr(Mode::kForward), false, n == 1, measured, kDt);
    const double t = n * kDt;
    worst = std::max(worst, std::abs(o.twist.vx - S * (1.0 - (1.0 + t / T) * std::exp(-t / T))));
    EXPECT_EQ(o.twist.vy, 0.0);
    measured = o.wheels.steer_angle;
  }
  EXPECT_LT(worst, 0.01 * S);  // the discrete cascade against the continuous one: O(dt / T)
  mc.halt();
  EXPECT_EQ(mc.icr_speed(), 0.0);
  const MotionControlOutput& o = mc.step({S, 0.0, 0.0}, sup.rest_icr(Mode::kForward), false, false, measured, kDt);
  EXPECT_LT(o.twist.vx, 0.02 * S);  // restarted from zero: one tick of the cascade
  // A zero target stops along the current ICR, through the same smoothing.
  for (int n = 0; n < 1000; ++n) mc.step({S, 0.0, 0.0}, sup.rest_icr(Mode::kForward), false, false, measured, kDt);
  for (int n = 0; n < 1000; ++n) mc.step({}, sup.rest_icr(Mode::kForward), true, false, measured, kDt);
  EXPECT_EQ(mc.last().twist.vx, 0.0);
}

// From rest toward a far ICR (an R = 0.5 m turn from the wheels straight): the wheels
// reconfigure first, each set point on a trapezoid within steer_rate and steer_accel, and the
// output twist stays zero until the measured angles are within `aligned` of the turn's (fed
// back from the set points through a slow first-order lag of 60 ms, so that they trail them);
// then the platform moves along the turn with its axles concurrent.
TEST(MotionControl, FromRestTowardAFarIcrWaitsForTheWheels) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  Checker check{g, p};
  WheelArray measured = sup.default_steer(Mode::kForward);
  const WheelArray want = angles_for_icr(g, 0.0, 0.5);
  const Twist turn{0.3, 0.0, 0.6};
  ASSERT_GT(sphere_angle(sphere_point({1.0, 0.0, 0.0}), sphere_point(turn)), p.start_slew);
  bool was_aligned = false, reconfigured = false;
  int moved_at = -1;
  for (int n = 0; n < 3000; ++n) {
    bool aligned = true;  // the measured angles this tick's step is given
    for (std::size_t i = 0; i < kNumWheels; ++i) aligned = aligned && std::abs(measured[i] - want[i]) <= p.aligned;
    was_aligned = was_aligned || aligned;
    const MotionControlOutput& o =
        mc.step(turn, sup.rest_icr(Mode::kForward), false, still(check.previous.twist), measured, kDt);
    check.check(o, "tick " + std::to_string(n));
    reconfigured = reconfigured || o.reconfiguring;
    if (!was_aligned) {
      EXPECT_EQ(o.twist.vx, 0.0) << n;
      EXPECT_EQ(o.twist.wz, 0.0) << n;
      for (double s : o.wheels.wheel_speed) {
        EXPECT_EQ(s, 0.0) << n;
      }
    }
    if (moved_at < 0 && o.twist.vx > 0.0) moved_at = n;
    for (std::size_t i = 0; i < kNumWheels; ++i)
      measured[i] += -std::expm1(-kDt / 0.06) * (o.wheels.steer_angle[i] - measured[i]);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_TRUE(reconfigured);
  ASSERT_GT(moved_at, 0);
  EXPECT_NEAR(mc.last().twist.vx, turn.vx, 1e-3);
  EXPECT_NEAR(mc.last().twist.wz, turn.wz, 2e-3);
}

// The reconfiguration's set points follow trapezoids: rate within steer_rate, rate changes
// within steer_accel dt, and each lands on its target; the longest turn takes d / v + v / a
// (d = the largest angle to turn, v = steer_rate, a = steer_accel). The landing tick itself
// may stop from the discrete braking's last rate (a few hundredths of a rad/s).
TEST(MotionControl, ReconfigurationIsATrapezoidPerWheel) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  WheelArray measured = sup.default_steer(Mode::kForward);
  const Twist spin{0.0, 0.0, 0.5};  // Mode 3's rotation: the tangent angles, 45 deg away
  WheelArray before = measured, rate{};
  int done_at = -1;
  for (int n = 0; n < 3000 && done_at < 0; ++n) {
    const MotionControlOutput& o = mc.step(spin, sup.rest_icr(Mode::kForward), false, true, measured, kDt);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double r = (o.wheels.steer_angle[i] - before[i]) / kDt;
      EXPECT_LE(std::abs(r), p.steer_rate + 1e-6) << n;
      const bool landed = o.wheels.steer_angle[i] == sup.default_steer(Mode::kRotation)[i] && r != rate[i] &&
                          before[i] != o.wheels.steer_angle[i];
      EXPECT_LE(std::abs(r - rate[i]), landed ? 0.1 : p.steer_accel * kDt + 1e-6) << n << " wheel " << i;
      rate[i] = r;
    }
    before = o.wheels.steer_angle;
    measured = o.wheels.steer_angle;  // ideal wheels
    if (!o.reconfiguring) done_at = n;
  }
  ASSERT_GT(done_at, 0);
  const double d = kPi / 4, v = p.steer_rate, a = p.steer_accel;
  EXPECT_NEAR(done_at * kDt, d / v + v / a, 0.02);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    EXPECT_NEAR(mc.last().wheels.steer_angle[i], sup.default_steer(Mode::kRotation)[i], 1e-12);
}

// A step that would need a wheel to flip is refused. Moving straight in Mode 1's configuration
// toward a rotation in place, the ICR slews along the y axis toward P; when it comes level with
// the left wheels' axes (y = 0.177 m) their rolling directions reach 90 deg, the end of their
// range, and going on would need them to jump to -90 deg. They do not: no set point ever jumps,
// the platform brakes to a stop along the ICR it holds, then the wheels reconfigure at rest and
// it rotates as asked.
TEST(MotionControl, AStepNeedingAFlipIsRefused) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc = make(g, p, Mode::kForward);
  Checker check{g, p};
  WheelArray measured = sup.default_steer(Mode::kForward);
  for (int n = 0; n < 1000; ++n) {
    const MotionControlOutput& o = mc.step({0.3, 0.0, 0.0}, sup.rest_icr(Mode::kForward), false, false, measured, kDt);
    measured = o.wheels.steer_angle;
  }
  check.previous = mc.last();
  check.has_previous = true;
  const Twist spin{0.0, 0.0, 0.5};
  bool stopped = false, reconfigured = false;
  for (int n = 0; n < 8000; ++n) {
    const MotionControlOutput& o = mc.step(spin, sup.rest_icr(Mode::kForward), false, still(check.previous.twist), measured, kDt);
    check.check(o, "tick " + std::to_string(n));
    if (o.reconfiguring) {
      reconfigured = true;
      EXPECT_EQ(o.twist.vx, 0.0);
      EXPECT_EQ(o.twist.wz, 0.0);
    }
    stopped = stopped || (o.twist.vx == 0.0 && o.twist.wz == 0.0);
    if (!stopped) {
      EXPECT_GT(o.twist.vx, 0.0) << n;  // forward until stopped: never reversed
    }
    measured = o.wheels.steer_angle;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_TRUE(stopped);
  EXPECT_TRUE(reconfigured);
  const MotionControlOutput& o = mc.last();
  EXPECT_NEAR(o.twist.vx, 0.0, 1e-12);
  EXPECT_NEAR(o.twist.vy, 0.0, 1e-12);
  EXPECT_NEAR(o.twist.wz, spin.wz, 1e-6);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    EXPECT_NEAR(o.wheels.steer_angle[i], sup.default_steer(Mode::kRotation)[i], 1e-9) << i;
}

// Started from wheels slightly off the rest configuration (within `aligned`: no
// reconfiguration is due), the first motion must still come from the one ICR: every moving
// tick's set points concurrent, no contact sliding.
// (Once a bug: run() left the set points as reset() took them while the ICR did not move, so the platform rotated on non-concurrent wheels.)
TEST(MotionControl, MotionFromAnOffStartIsConcurrent) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc(g, forceguide::KinematicsParams{}, p);
  WheelArray measured = sup.default_steer(Mode::kRotation);
  measured[1] += 0.5 * p.aligned;
  mc.reset(measured, sup.rest_icr(Mode::kRotation));
  Checker check{g, p};
  for (int n = 0; n < 1000; ++n) {
    const MotionControlOutput& o = mc.step({0.0, 0.0, 0.5}, sup.rest_icr(Mode::kRotation), false, n == 0, measured, kDt);
    check.check(o, "tick " + std::to_string(n));  // concurrency and no side slip included
    measured = o.wheels.steer_angle;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_NEAR(mc.last().twist.wz, 0.5, 1e-3);
}

// A zero target at rest takes the mode's rest configuration (annex B), through a
// reconfiguration when the wheels are elsewhere; at rest in it, nothing moves.
TEST(MotionControl, ZeroTargetAtRestTakesTheRestConfiguration) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControlParams p;
  const forceguide::Supervisor sup(g, forceguide::SupervisorParams{});
  MotionControl mc(g, forceguide::KinematicsParams{}, p);
  WheelArray measured{0.3, -0.2, 0.1, 0.0};
  mc.reset(measured, sup.rest_icr(Mode::kRotation));
  for (int n = 0; n < 2000; ++n) {
    const MotionControlOutput& o = mc.step({}, sup.rest_icr(Mode::kRotation), true, true, measured, kDt);
    EXPECT_EQ(o.twist.vx, 0.0);
    EXPECT_EQ(o.twist.wz, 0.0);
    measured = o.wheels.steer_angle;
  }
  for (std::size_t i = 0; i < kNumWheels; ++i)
    EXPECT_NEAR(mc.last().wheels.steer_angle[i], sup.default_steer(Mode::kRotation)[i], 1e-12);
  EXPECT_FALSE(mc.last().reconfiguring);
  EXPECT_LT(forceguide::testing::axle_concurrency(g, mc.last().wheels.steer_angle), 1e-7);
}

// steer_for puts every axle through the ICR h: the velocity of A_i for h's unit twist is along
// the wheel's rolling direction; each angle in range and the closest of beta, beta +- pi.
TEST(MotionControl, SteerForPutsEveryAxleThroughTheIcr) {
  const Geometry g = forceguide::azimut3_geometry();
  const MotionControl mc(g, forceguide::KinematicsParams{}, MotionControlParams{});
  for (const Twist& t : {Twist{0.3, 0.0, 0.6}, Twist{0.0, 0.2, -0.3}, Twist{-0.2, 0.1, 0.05}, Twist{0.0, 0.0, 1.0}}) {
    const WheelArray b = mc.steer_for(sphere_point(t), WheelArray{});
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const auto& a = g.wheels[i].axis;
      const double vx = t.vx - t.wz * a.y, vy = t.vy + t.wz * a.x;
      EXPECT_NEAR(-vx * std::sin(b[i]) + vy * std::cos(b[i]), 0.0, 1e-12) << i;
      EXPECT_GE(b[i], g.wheels[i].steer_min - 1e-12);
      EXPECT_LE(b[i], g.wheels[i].steer_max + 1e-12);
    }
    EXPECT_LT(forceguide::testing::axle_concurrency(g, b), 1e-7);
  }
  // The ICR of the unit twist (0, 0, 1) is P: the tangent angles.
  const WheelArray tangent = mc.steer_for({0.0, 0.0, 1.0, 0.0}, WheelArray{});
  const double want[4] = {-kPi / 4, kPi / 4, -kPi / 4, kPi / 4};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(tangent[i], want[i], 1e-12);
  }
}

// icr_angle is the angle between unit vectors, accurate near 0 and near pi.
TEST(MotionControl, IcrAngle) {
  EXPECT_NEAR(forceguide::icr_angle({1, 0, 0, 0}, {0, 1, 0, 0}), kPi / 2, 1e-15);
  EXPECT_NEAR(forceguide::icr_angle({1, 0, 0, 0}, {-1, 0, 0, 0}), kPi, 1e-15);
  const double e = 1e-9;
  EXPECT_NEAR(forceguide::icr_angle({1, 0, 0, 0}, {std::cos(e), std::sin(e), 0, 0}), e, 1e-20);
}

// Each invalid parameter is rejected at construction, naming the field.
TEST(MotionControl, InvalidParamsThrowNamingTheField) {
  const Geometry g = forceguide::azimut3_geometry();
  auto with = [&g](auto change) {
    return [g, change] {
      MotionControlParams p;
      change(p);
      MotionControl mc(g, forceguide::KinematicsParams{}, p);
    };
  };
  using forceguide::testing::expect_invalid;
  expect_invalid(with([](MotionControlParams& p) { p.icr_rate = 0.0; }), "icr_rate");
  expect_invalid(with([](MotionControlParams& p) { p.icr_accel = -1.0; }), "icr_accel");
  expect_invalid(with([](MotionControlParams& p) { p.steer_rate = 0.0; }), "steer_rate");
  expect_invalid(with([](MotionControlParams& p) { p.steer_accel = std::nan(""); }), "steer_accel");
  expect_invalid(with([](MotionControlParams& p) { p.decel = 0.0; }), "decel");
  expect_invalid(with([](MotionControlParams& p) { p.speed_time_constant = -0.1; }), "speed_time_constant");
  expect_invalid(with([](MotionControlParams& p) { p.aligned = 0.0; }), "aligned");
  expect_invalid(with([](MotionControlParams& p) { p.start_slew = 0.0; }), "start_slew");
  EXPECT_NO_THROW(MotionControlParams{}.validate());
}
