// Tests of the InputMonitor: every frame is checked against physics (ranges, the fastest
// change each sensor's quantity can make) and against one common ICR before it may reach a
// filter. The frames are those of a platform cruising at 0.3 m/s, straight or in an R = 0.5 m
// turn, built here by hand (axles through the ICR, rigid-body contact speeds); thresholds are
// taken from the parameters, never hard-coded.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "forceguide/input_monitor.hpp"

namespace {

using forceguide::Frame;
using forceguide::Geometry;
using forceguide::InputCheck;
using forceguide::InputMonitor;
using forceguide::InputMonitorParams;
using forceguide::kNumWheels;
using forceguide::Twist;
using forceguide::WheelArray;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;

// A platform moving with `t`, its axles through the ICR (ICR_y = vx / wz; straight if wz = 0).
Frame cruising(const Geometry& g, const Twist& t) {
  Frame f;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const auto& a = g.wheels[i].axis;
    double b = std::atan2(t.vy + t.wz * a.x, t.vx - t.wz * a.y);  // direction of A_i's velocity
    if (b > kPi / 2) b -= kPi;
    if (b < -kPi / 2) b += kPi;
    f.steer_angle[i] = b;
    const forceguide::Vec2 c = forceguide::testing::contact_by_hand(g.wheels[i], b);
    const double vx = t.vx - t.wz * c.y, vy = t.vy + t.wz * c.x;
    f.wheel_speed[i] = (vx * std::cos(b) + vy * std::sin(b)) / g.wheel_radius;
    f.steer_torque[i] = 0.3 * (i % 2 == 0 ? 1.0 : -1.0);  // some steady load
  }
  return f;
}

const InputCheck& check(InputMonitor& m, const Frame& f, const WheelArray& model) {
  return m.check(f, model, WheelArray{}, true, kDt);
}

enum class Sensor { kAngle, kSpeed, kTorque };

double& reading(Frame& f, Sensor s, std::size_t i) {
  return s == Sensor::kAngle ? f.steer_angle[i] : s == Sensor::kSpeed ? f.wheel_speed[i] : f.steer_torque[i];
}

std::uint32_t bit_of(Sensor s) {
  return s == Sensor::kAngle ? forceguide::kInputAngleImplausible
         : s == Sensor::kSpeed ? forceguide::kInputSpeedImplausible
                               : forceguide::kInputTorqueImplausible;
}

const char* name_of(Sensor s) { return s == Sensor::kAngle ? "angle" : s == Sensor::kSpeed ? "speed" : "torque"; }

// The largest change of each reading a single frame may show (physics plus noise allowance).
double allowance(const InputMonitorParams& p, Sensor s) {
  return s == Sensor::kAngle ? p.steer_rate_max * kDt + p.angle_noise
         : s == Sensor::kSpeed ? p.wheel_accel_max * kDt + p.speed_noise
                               : p.torque_rate_max * kDt + p.torque_noise;
}

}  // namespace

// The test's frames are plausible: straight and turning, they fit one ICR exactly and pass.
TEST(InputMonitor, CruisingFramesPass) {
  const Geometry g = forceguide::azimut3_geometry();
  for (const Twist& t : {Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.6}, Twist{0.0, 0.0, 0.4}}) {
    InputMonitor m(g, forceguide::KinematicsParams{}, InputMonitorParams{});
    const Frame f = cruising(g, t);
    for (int n = 0; n < 100; ++n) {
      const InputCheck& c = check(m, f, f.steer_angle);
      ASSERT_EQ(c.faults, 0u) << n;
      EXPECT_FALSE(c.reject);
      EXPECT_LT(c.odometry_residual, 1e-9);
      EXPECT_NEAR(c.odometry.vx, t.vx, 1e-9);
      EXPECT_NEAR(c.odometry.wz, t.wz, 1e-9);
    }
  }
}

// A single-sample glitch of one sensor on one wheel (angle +-0.3 rad, wheel speed +-100 rad/s,
// torque +-50 N m, or 1e300 on any of them) is rejected with that sensor's fault bit and that
// wheel's bit only; the next normal frame is accepted, and nothing latches.
TEST(InputMonitor, SingleGlitchIsRejectedAndTheNextFrameAccepted) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame base = cruising(g, {0.3, 0.0, 0.6});
  const struct {
    Sensor sensor;
    double size;
  } glitches[] = {{Sensor::kAngle, 0.3},   {Sensor::kAngle, -0.3},   {Sensor::kAngle, 1e300},
                  {Sensor::kSpeed, 100.0}, {Sensor::kSpeed, -100.0}, {Sensor::kSpeed, 1e300},
                  {Sensor::kTorque, 50.0}, {Sensor::kTorque, -50.0}, {Sensor::kTorque, 1e300}};
  for (const auto& glitch : glitches) {
    ASSERT_GT(std::abs(glitch.size), allowance(p, glitch.sensor));  // the premise: no physics does that
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const std::string what = std::string(name_of(glitch.sensor)) + " " + std::to_string(glitch.size) + " wheel " + std::to_string(i);
      InputMonitor m(g, forceguide::KinematicsParams{}, p);
      for (int n = 0; n < 50; ++n) {
        ASSERT_EQ(check(m, base, base.steer_angle).faults, 0u);
      }
      Frame bad = base;
      reading(bad, glitch.sensor, i) += glitch.size;
      const InputCheck& c = check(m, bad, base.steer_angle);
      EXPECT_TRUE(c.reject) << what;
      EXPECT_EQ(c.faults, bit_of(glitch.sensor)) << what;
      EXPECT_EQ(c.wheels, 1u << i) << what;
      EXPECT_FALSE(c.latched) << what;
      const InputCheck& next = check(m, base, base.steer_angle);
      EXPECT_FALSE(next.reject) << what;
      EXPECT_EQ(next.faults, 0u) << what;
      EXPECT_EQ(next.wheels, 0u) << what;
      for (int n = 0; n < 300; ++n) {
        EXPECT_EQ(check(m, base, base.steer_angle).faults, 0u) << what;
      }
    }
  }
}

// A persistent step no physics makes (larger than the allowance over latch_time: the allowance
// grows with the time since the last accepted frame) is rejected frame after frame, latches once
// it has been rejected for latch_time, is then taken as the sensor's new level (it has been
// consistent for latch_time), and the latch clears after recovery_time of healthy frames.
// Timings to within a tick.
TEST(InputMonitor, PersistentStepLatchesThenClears) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame base = cruising(g, {0.3, 0.0, 0.0});
  const int latch = static_cast<int>(std::lround(p.latch_time / kDt));
  const int recover = static_cast<int>(std::lround(p.recovery_time / kDt));
  const struct {
    Sensor sensor;
    double size;
  } steps[] = {{Sensor::kSpeed, 10.0}, {Sensor::kAngle, 0.3}};
  for (const auto& step : steps) {
    const double rate = step.sensor == Sensor::kAngle ? p.steer_rate_max : p.wheel_accel_max;
    const double noise = step.sensor == Sensor::kAngle ? p.angle_noise : p.speed_noise;
    ASSERT_GT(std::abs(step.size), rate * (p.latch_time + 2 * kDt) + noise);  // the premise
    const std::string what = name_of(step.sensor);
    InputMonitor m(g, forceguide::KinematicsParams{}, p);
    for (int n = 0; n < 50; ++n) {
      ASSERT_EQ(check(m, base, base.steer_angle).faults, 0u);
    }
    Frame stepped = base;
    reading(stepped, step.sensor, 1) += step.size;
    if (step.sensor == Sensor::kSpeed) {  // a wheel speed off the ICR is also an odometry misfit:
      for (std::size_t i = 0; i < kNumWheels; ++i) stepped.wheel_speed[i] = base.wheel_speed[i] + step.size;
    }                                       // step all four, to a level one ICR still fits
    int latched_at = -1, accepted_at = -1, cleared_at = -1;
    for (int j = 0; j < latch + recover + 100; ++j) {
      const InputCheck& c = check(m, stepped, stepped.steer_angle);
      if (accepted_at < 0 && !c.reject) accepted_at = j;
      if (accepted_at < 0) {
        EXPECT_TRUE(c.reject) << what << " " << j;
        EXPECT_NE(c.faults & bit_of(step.sensor), 0u) << what << " " << j;
      } else {
        EXPECT_FALSE(c.reject) << what << " " << j;  // the new level, once accepted, stays
      }
      if (latched_at < 0 && c.latched) latched_at = j;
      if (latched_at >= 0 && cleared_at < 0 && !c.latched) cleared_at = j;
      if (c.latched) {
        EXPECT_NE(c.faults & forceguide::kInputLatched, 0u) << what << " " << j;
      }
    }
    // Rejected for frames 0 .. latch-1: latched on the latch-th rejected frame.
    EXPECT_NEAR(latched_at, latch - 1, 1) << what;
    EXPECT_NEAR(accepted_at, latch, 1) << what;
    EXPECT_NEAR(cleared_at, accepted_at + recover, 1) << what;
  }
}

// A torque reading stuck beyond the sensor's full scale is rejected as long as it lasts (no
// re-anchoring on an impossible value), latches after latch_time, and the latch clears
// recovery_time after the sensor reads normally again.
TEST(InputMonitor, StuckOutOfRangeLatchesUntilHealthy) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame base = cruising(g, {0.3, 0.0, 0.0});
  const int latch = static_cast<int>(std::lround(p.latch_time / kDt));
  const int recover = static_cast<int>(std::lround(p.recovery_time / kDt));
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  for (int n = 0; n < 50; ++n) {
    ASSERT_EQ(check(m, base, base.steer_angle).faults, 0u);
  }
  Frame stuck = base;
  stuck.steer_torque[0] = 1.2 * p.torque_max;
  for (int j = 0; j < 500; ++j) {
    const InputCheck& c = check(m, stuck, stuck.steer_angle);
    EXPECT_TRUE(c.reject) << j;
    EXPECT_NE(c.faults & forceguide::kInputTorqueImplausible, 0u) << j;
    EXPECT_EQ(c.wheels, 1u) << j;
    if (j < latch - 2) {
      EXPECT_FALSE(c.latched) << j;
    }
    if (j > latch) {
      EXPECT_TRUE(c.latched) << j;
    }
  }
  for (int j = 0; j < recover + 10; ++j) {
    const InputCheck& c = check(m, base, base.steer_angle);
    EXPECT_FALSE(c.reject) << j;
    if (j < recover - 2) {
      EXPECT_TRUE(c.latched) << j;
    }
    if (j > recover + 1) {
      EXPECT_FALSE(c.latched) << j;
      EXPECT_EQ(c.faults, 0u) << j;
    }
  }
}

// A step the allowance covers within latch_time (a torque step of 5 N m against torque_rate_max
// times the gap) is rejected only until the gap makes it plausible, and never latches.
TEST(InputMonitor, SmallStepIsAcceptedOnceThePhysicsAllowsIt) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame base = cruising(g, {0.3, 0.0, 0.0});
  const double size = 5.0;
  ASSERT_GT(size, p.torque_rate_max * kDt + p.torque_noise);
  ASSERT_LT(size, p.torque_rate_max * (p.latch_time - 2 * kDt) + p.torque_noise);
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  for (int n = 0; n < 50; ++n) {
    ASSERT_EQ(check(m, base, base.steer_angle).faults, 0u);
  }
  Frame stepped = base;
  stepped.steer_torque[2] += size;
  int accepted_at = -1;
  for (int j = 0; j < 200; ++j) {
    const InputCheck& c = check(m, stepped, stepped.steer_angle);
    EXPECT_FALSE(c.latched) << j;
    if (accepted_at < 0 && !c.reject) accepted_at = j;
    if (accepted_at >= 0) {
      EXPECT_FALSE(c.reject) << j;
    }
  }
  // accepted on the first frame whose gap to the last accepted one, (j + 1) dt, allows it
  const double gap = (size - p.torque_noise) / p.torque_rate_max;
  EXPECT_NEAR(accepted_at, std::ceil(gap / kDt) - 1, 1);
}

// White noise of 1 mrad on the angles and 0.05 rad/s on the wheel speeds (and 0.02 N m on the
// torques) is never rejected over 10 s, straight or turning: far inside the allowances.
TEST(InputMonitor, SensorNoiseIsNeverRejected) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  std::mt19937 rng(20260101);
  std::normal_distribution<double> angle(0.0, 1e-3), speed(0.0, 0.05), torque(0.0, 0.02);
  for (const Twist& t : {Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.6}}) {
    InputMonitor m(g, forceguide::KinematicsParams{}, p);
    const Frame base = cruising(g, t);
    int rejected = 0;
    for (int n = 0; n < 10000; ++n) {
      Frame f = base;
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        f.steer_angle[i] += angle(rng);
        f.wheel_speed[i] += speed(rng);
        f.steer_torque[i] += torque(rng);
      }
      const InputCheck& c = check(m, f, base.steer_angle);
      if (c.reject || c.faults != 0u) ++rejected;
      EXPECT_LT(c.odometry_residual, 0.25 * p.odometry_residual_max);
    }
    EXPECT_EQ(rejected, 0) << t.wz;
  }
}

// Wheel speeds no rigid motion gives: parallel wheels, the front ones rolling forward at s and
// the rear ones backward. The best twist is zero (the pattern is orthogonal to every rigid
// motion of parallel wheels) and each of the four rolling equations misses by r s: rms over the
// 8 equations r s / sqrt(2). Above odometry_residual_max it is kInputOdometry and rejected;
// below, it passes.
TEST(InputMonitor, WheelSpeedsThatFitNoIcrRaiseOdometry) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  for (double s : {3.0, 1.5, 0.5}) {
    InputMonitor m(g, forceguide::KinematicsParams{}, p);
    Frame f;  // wheels at 0; wheel order FL, RL, RR, FR
    f.wheel_speed = {s, -s, -s, s};
    const InputCheck& c = check(m, f, f.steer_angle);  // the first frame: no jump to check
    const double residual = g.wheel_radius * s / std::sqrt(2.0);
    if (residual > p.odometry_residual_max) {
      EXPECT_EQ(c.faults, static_cast<std::uint32_t>(forceguide::kInputOdometry)) << s;
      EXPECT_TRUE(c.reject) << s;
    } else {
      EXPECT_EQ(c.faults, 0u) << s;
      EXPECT_FALSE(c.reject) << s;
    }
    EXPECT_NEAR(c.odometry_residual, residual, 1e-9) << s;
    EXPECT_NEAR(c.odometry.vx, 0.0, 1e-12);
    EXPECT_NEAR(c.odometry.wz, 0.0, 1e-12);
  }
  // The same speeds reached gradually (within wheel_accel_max) are rejected as soon as the misfit
  // exceeds the limit, and it latches after latch_time.
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  bool flagged = false, latched = false;
  for (int n = 0; n <= 1000; ++n) {
    const double s = 3.0 * n / 1000.0;  // 3 rad/s^2
    Frame f;
    f.wheel_speed = {s, -s, -s, s};
    const InputCheck& c = check(m, f, f.steer_angle);
    const bool over = g.wheel_radius * s / std::sqrt(2.0) > p.odometry_residual_max * (1 + 1e-9);
    const bool under = g.wheel_radius * s / std::sqrt(2.0) < p.odometry_residual_max * (1 - 1e-9);
    if (under) {
      EXPECT_FALSE(c.reject) << n;
    }
    if (over) {
      EXPECT_NE(c.faults & forceguide::kInputOdometry, 0u) << n;
    }
    flagged = flagged || over;
    latched = latched || c.latched;
  }
  EXPECT_TRUE(flagged);
  EXPECT_TRUE(latched);
}

// A wheel that does not follow its set point (the measured angle off the model of the commanded
// one by more than steer_track_max) is flagged kInputSteerTracking after latch_time and latches,
// but its frames are not rejected: the readings themselves are plausible.
TEST(InputMonitor, WheelOffItsSetPointLatchesSteerTracking) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  const Frame f = cruising(g, {0.0, 0.0, 0.0});
  WheelArray model = f.steer_angle;
  model[3] += p.steer_track_max + 0.1;
  bool tracking = false;
  for (int n = 0; n < 100; ++n) {
    const InputCheck& c = check(m, f, model);
    EXPECT_FALSE(c.reject) << n;
    EXPECT_NE(c.wheels & (1u << 3), 0u) << n;
    if ((n + 1) * kDt < p.latch_time - 1.5 * kDt) {
      EXPECT_EQ(c.faults, 0u) << n;
    }
    if ((n + 1) * kDt > p.latch_time + 1.5 * kDt) {
      EXPECT_NE(c.faults & forceguide::kInputSteerTracking, 0u) << n;
      EXPECT_TRUE(c.latched) << n;
    }
    tracking = tracking || (c.faults & forceguide::kInputSteerTracking) != 0u;
  }
  EXPECT_TRUE(tracking);
  // model_valid = false (no model yet): no tracking check at all.
  InputMonitor fresh(g, forceguide::KinematicsParams{}, p);
  for (int n = 0; n < 100; ++n) {
    EXPECT_EQ(fresh.check(f, model, WheelArray{}, false, kDt).faults, 0u);
  }
}

// Non-finite frames (found by the caller) count as rejected: latch_time of them latches, and
// recovery_time of good frames clears it.
TEST(InputMonitor, NonFiniteFramesLatchAndRecover) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  const Frame f = cruising(g, {0.3, 0.0, 0.0});
  for (int n = 0; n < 20; ++n) check(m, f, f.steer_angle);
  const int latch = static_cast<int>(std::lround(p.latch_time / kDt));
  const int recover = static_cast<int>(std::lround(p.recovery_time / kDt));
  for (int n = 0; n < latch + 1; ++n) {
    const InputCheck& c = m.reject_non_finite(forceguide::kInputSpeedNonFinite, kDt);
    EXPECT_TRUE(c.reject);
    EXPECT_NE(c.faults & forceguide::kInputSpeedNonFinite, 0u);
    if (n < latch - 2) {
      EXPECT_FALSE(c.latched) << n;
    }
  }
  EXPECT_TRUE(m.last().latched);
  for (int n = 0; n < recover - 2; ++n) {
    EXPECT_TRUE(check(m, f, f.steer_angle).latched) << n;
  }
  for (int n = 0; n < 3; ++n) check(m, f, f.steer_angle);
  EXPECT_FALSE(m.last().latched);
  EXPECT_EQ(m.last().faults, 0u);
  // reset() forgets everything.
  for (int n = 0; n < latch + 1; ++n) m.reject_non_finite(forceguide::kInputTorqueNonFinite, kDt);
  ASSERT_TRUE(m.last().latched);
  m.reset();
  EXPECT_FALSE(m.last().latched);
  EXPECT_EQ(check(m, f, f.steer_angle).faults, 0u);
}

// A statics residual above statics_residual_max latches kInputTorqueResidual after
// statics_residual_time of it; the same residual while the chassis rings after a jolt is below
// the jolt's bound and latches nothing; a stalled wheel's residual is beyond even that bound.
TEST(InputMonitor, StaticsResidualLatchesUnlessAJoltExplainsIt) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame f = cruising(g, {0.3, 0.0, 0.0});
  const int sustained = static_cast<int>(std::lround(p.statics_residual_time / kDt));
  const double jerked = 0.5 * (p.statics_residual_max + p.statics_residual_jolt_max);
  const int ring = static_cast<int>(std::lround(p.statics_ring_time / kDt));
  for (const bool jolted : {false, true}) {
    InputMonitor m(g, forceguide::KinematicsParams{}, p);
    for (int n = 0; n < 20; ++n) check(m, f, f.steer_angle);
    for (int n = 0; n < (jolted ? ring : 4 * sustained); ++n) {  // a jolt's rings this long at most
      check(m, f, f.steer_angle);
      const InputCheck& c = m.check_statics(jerked, jolted, kDt);
      if (!jolted && n < sustained - 2) {
        EXPECT_FALSE(c.latched) << n;
      }
    }
    EXPECT_EQ(m.last().latched, !jolted);
    EXPECT_EQ((m.last().faults & forceguide::kInputTorqueResidual) != 0, !jolted);
  }
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  for (int n = 0; n < sustained + 2; ++n) {
    check(m, f, f.steer_angle);
    m.check_statics(2.0 * p.statics_residual_jolt_max, true, kDt);
  }
  EXPECT_NE(m.last().faults & forceguide::kInputTorqueResidual, 0u);
}

// While the chassis rings, a misfit between the two bounds is a jolt's for statics_ring_time at
// most (a jerked handle: 80 ms) and latches nothing; held longer -- a biased sensor under a
// platform that keeps jolting -- it latches once statics_residual_time more has passed.
TEST(InputMonitor, AMisfitOutlastingTheRingingLatchesWhileJolted) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  const Frame f = cruising(g, {0.3, 0.0, 0.0});
  const double between = 0.5 * (p.statics_residual_max + p.statics_residual_jolt_max);
  const int ring = static_cast<int>(std::lround(p.statics_ring_time / kDt));
  const int sustained = static_cast<int>(std::lround(p.statics_residual_time / kDt));
  {  // a burst as long as the ringing, then the statics agree again: no fault
    InputMonitor m(g, forceguide::KinematicsParams{}, p);
    for (int n = 0; n < ring + 4 * sustained; ++n) {
      check(m, f, f.steer_angle);
      m.check_statics(n < ring ? between : 0.2, true, kDt);
      ASSERT_FALSE(m.last().latched) << n;
    }
  }
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  int n = 0;
  for (; n < 10 * (ring + sustained) && !m.last().latched; ++n) {
    check(m, f, f.steer_angle);
    m.check_statics(between, true, kDt);
  }
  EXPECT_TRUE(m.last().latched);
  EXPECT_GT(n, ring);
  EXPECT_LE(n, ring + sustained + 2);
  EXPECT_NE(m.last().faults & forceguide::kInputTorqueResidual, 0u);
}

// A stalled wheel seen both ways: frames rejected (its speed jumps) and, between them, accepted
// frames whose statics misfit by 60 N while the chassis rings (jolted). One failure: it latches
// within statics_residual_time, the misfitting frames counting the rejected time up, not down.
TEST(InputMonitor, RejectedAndMisfittingFramesLatchTogether) {
  const Geometry g = forceguide::azimut3_geometry();
  const InputMonitorParams p;
  InputMonitor m(g, forceguide::KinematicsParams{}, p);
  const Frame good = cruising(g, {0.3, 0.0, 0.0});
  for (int n = 0; n < 20; ++n) {
    check(m, good, good.steer_angle);
    m.check_statics(0.2, false, kDt);
  }
  Frame stalled = good;
  stalled.wheel_speed[0] = 0.0;  // a jump of 3.75 rad/s in a tick: no drive does that
  int n = 0;
  const int allowed = static_cast<int>(std::lround(p.statics_residual_time / kDt)) + 2;
  for (; n < 10 * allowed && !m.last().latched; ++n) {
    const bool rejected_tick = n % 5 < 3;  // three rejected, two accepted, again
    const InputCheck& c = check(m, rejected_tick ? stalled : good, good.steer_angle);
    ASSERT_EQ(c.reject, rejected_tick) << n;
    if (!c.reject) m.check_statics(60.0, true, kDt);
  }
  EXPECT_TRUE(m.last().latched);
  EXPECT_LE(n, allowed);
  EXPECT_NE(m.last().faults & forceguide::kInputTorqueResidual, 0u);
}

// Each invalid parameter is rejected at construction, naming the field.
TEST(InputMonitor, InvalidParamsThrowNamingTheField) {
  const Geometry g = forceguide::azimut3_geometry();
  auto with = [&g](auto change) {
    return [g, change] {
      InputMonitorParams p;
      change(p);
      InputMonitor m(g, forceguide::KinematicsParams{}, p);
    };
  };
  using forceguide::testing::expect_invalid;
  expect_invalid(with([](InputMonitorParams& p) { p.torque_max = 0.0; }), "torque_max");
  expect_invalid(with([](InputMonitorParams& p) { p.torque_rate_max = -1.0; }), "torque_rate_max");
  expect_invalid(with([](InputMonitorParams& p) { p.torque_noise = -0.1; }), "torque_noise");
  expect_invalid(with([](InputMonitorParams& p) { p.steer_rate_max = 0.0; }), "steer_rate_max");
  expect_invalid(with([](InputMonitorParams& p) { p.angle_noise = std::nan(""); }), "angle_noise");
  expect_invalid(with([](InputMonitorParams& p) { p.wheel_speed_max = 0.0; }), "wheel_speed_max");
  expect_invalid(with([](InputMonitorParams& p) { p.wheel_accel_max = 0.0; }), "wheel_accel_max");
  expect_invalid(with([](InputMonitorParams& p) { p.speed_noise = -1.0; }), "speed_noise");
  expect_invalid(with([](InputMonitorParams& p) { p.odometry_residual_max = 0.0; }), "odometry_residual_max");
  expect_invalid(with([](InputMonitorParams& p) { p.steer_track_max = 0.0; }), "steer_track_max");
  expect_invalid(with([](InputMonitorParams& p) { p.latch_time = 0.0; }), "latch_time");
  expect_invalid(with([](InputMonitorParams& p) { p.statics_ring_time = -0.01; }), "statics_ring_time");
  expect_invalid(with([](InputMonitorParams& p) { p.recovery_time = -0.2; }), "recovery_time");
  expect_invalid(with([](InputMonitorParams& p) { p.statics_residual_jolt_max = 1.0; }), "statics_residual_jolt_max");
  EXPECT_NO_THROW(InputMonitorParams{}.validate());
}
