// Tests of the Controller facade: the whole tick, closed around a quasi-static model of the
// platform written here. Each tick the "robot" reports:
//   - steering angles = the angles commanded on the previous tick (the wheels follow),
//   - wheel speeds    = the speeds commanded on the previous tick (the chassis moves with the
//     commanded twist), plus the spin an offset wheel makes as it steers,
//   - steering torques tau_i = s_i a f_i from the rolling forces f of the compliance statics
//     (brute-force solve of test_support.hpp, with the calibrated rho) of the user's push and of
//     d'Alembert's inertial load -(m a, J wz_dot) of the chassis's own acceleration (a with the
//     centripetal terms, m = 4 C_acc / (r L_arm)). Changed by design: the robot was rigid
//     (minimum-norm rolling forces, rho = 0) with a per-wheel inertial torque s_i C_acc phi_ddot_i;
//     the estimator now models the tyres' lateral compliance and a chassis-level inertia.
// Expectations are physical: a forward push from rest ends in Mode 1 moving forward at the speed
// of the virtual mass-damper, v(t) = F/D (1 - exp(-D t / M)), capped at v_max.
#include <gtest/gtest.h>

#include "scan_support.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "forceguide/controller.hpp"

namespace {

using forceguide::Command;
using forceguide::Controller;
using forceguide::ControllerParams;
using forceguide::Frame;
using forceguide::Geometry;
using forceguide::kNumWheels;
using forceguide::Mode;
using forceguide::Twist;
using forceguide::WheelArray;
using forceguide::Wrench;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;  // 1 kHz, the rate the cutoff 0.05 is meant for
const WheelArray kTangent{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};  // Mode 3, by hand

Wrench wrench_of(const Geometry& g, const WheelArray& f, const WheelArray& beta) {
  return forceguide::testing::wrench_balanced_by(g, f, beta);
}

using forceguide::testing::wheel_speeds_for;

// The Robot below has rigid rolling radii and steering that does not yield: its drives do not
// fight under a push's load transfer, nor its tyres creep under the DEAs' compliance, so the
// estimator is told so where a test compares speeds or angles to the percent.
ControllerParams rigid_drives() {
  ControllerParams p;
  p.estimator.load_fight = 0.0;
  p.estimator.creep_damping = 0.0;
  return p;
}

// The quasi-static robot around the controller.
struct Robot {
  Geometry g;
  double rho;
  double mass;     // the sensed (above-the-DEAs) mass [kg]
  double inertia;  // its yaw inertia [kg m^2]
  WheelArray steer;
  Twist twist{};           // the chassis's twist
  Twist previous_twist{};
  WheelArray speed{};      // the part of the wheel speed that moves the platform
  WheelArray coupling{};   // spin from steering: an offset contact rolls as it swings

  Robot(const ControllerParams& p, const WheelArray& initial_steer)
      : g(p.geometry),
        rho(p.estimator.rho),
        mass(4.0 * p.estimator.c_acc / (p.geometry.wheel_radius * p.geometry.wheels[0].arm)),
        inertia(p.estimator.j_acc),
        steer(initial_steer) {}

  // Two effects of steering that the simulated AZIMUT-3 shows (docs/physics.md), with its
  // measured constants: each DEA spends kSteerInertia beta_ddot turning its own wheel (the
  // statics of a reconfiguration at rest), and a rolling wheel whose heading turns is pushed
  // across its axle by rho kSlewMass v_i beta_dot_i, built up over kSlewRelaxation (fitted to
  // 96 % of MuJoCo's fight).
  static constexpr double kSteerInertia = 0.0131, kSlewMass = 40.0, kSlewRelaxation = 0.02;
  WheelArray steer_rate{}, steer_accel{}, across{};

  Frame sense(const Wrench& push, double dt) {
    // d'Alembert: the ground carries the push and the chassis's own inertial load.
    const double ax = (twist.vx - previous_twist.vx) / dt - twist.wz * twist.vy;
    const double ay = (twist.vy - previous_twist.vy) / dt + twist.wz * twist.vx;
    const double alpha = (twist.wz - previous_twist.wz) / dt;
    Wrench load{push.fx - mass * ax, push.fy - mass * ay, push.tz - inertia * alpha};
    for (std::size_t i = 0; i < kNumWheels; ++i) {  // the lateral pushes, as wrenches at P
      const forceguide::Vec2 b = forceguide::testing::contact_by_hand(g.wheels[i], steer[i]);
      const double c = std::cos(steer[i]), s = std::sin(steer[i]);
      const double rolling = c * (twist.vx - twist.wz * b.y) + s * (twist.vy + twist.wz * b.x);
      across[i] += (rho * kSlewMass * rolling * steer_rate[i] - across[i]) * dt / (kSlewRelaxation + dt);
      load.fx -= -s * across[i];  // along n = (-s, c), at B
      load.fy -= c * across[i];
      load.tz -= (b.x * c + b.y * s) * across[i];
    }
    const WheelArray roll = forceguide::testing::compliant_rolling_forces(g, steer, load, rho);
    Frame f;
    f.steer_torque = forceguide::testing::torques_of_rolling(g, roll);
    for (std::size_t i = 0; i < kNumWheels; ++i) f.steer_torque[i] += kSteerInertia * steer_accel[i];
    f.steer_angle = steer;
    for (std::size_t i = 0; i < kNumWheels; ++i) f.wheel_speed[i] = speed[i] + coupling[i];
    return f;
  }
  // The chassis reaches its commanded twist within a tick unless it takes more than
  // accel_limit [m/s^2 at P; the yaw at accel_limit / 0.34 m] (a real platform cannot brake at
  // 25 g). Changed by design: the limit was per wheel [rad/s^2]; the wheel speeds now stay
  // those of one rigid twist.
  double accel_limit = std::numeric_limits<double>::infinity();
  void follow(const Command& c) {
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double rate = std::remainder(c.wheels.steer_angle[i] - steer[i], 2.0 * kPi) / kDt;
      steer_accel[i] = (rate - steer_rate[i]) / kDt;
      steer_rate[i] = rate;
      // contact velocity -arm_side*L_arm*beta_dot along u
      coupling[i] = -g.wheels[i].arm_side * g.wheels[i].arm * rate / g.wheel_radius;
    }
    steer = c.wheels.steer_angle;
    previous_twist = twist;
    if (!std::isfinite(accel_limit)) {
      twist = c.twist;
      speed = c.wheels.wheel_speed;
      return;
    }
    const double step = accel_limit * kDt;
    const double dvx = c.twist.vx - twist.vx, dvy = c.twist.vy - twist.vy, dw = c.twist.wz - twist.wz;
    const double k = std::min(1.0, step / std::max(std::hypot(dvx, dvy), 1e-300));
    twist.vx += k * dvx;
    twist.vy += k * dvy;
    twist.wz += std::clamp(dw, -step / 0.34, step / 0.34);
    speed = wheel_speeds_for(g, twist, steer);
  }
  const Command& tick(Controller& controller, const Wrench& push, double dt = kDt) {
    const Command& c = controller.step(sense(push, dt), dt);
    follow(c);
    return c;
  }
};

double mass_damper(double F, double M, double D, double t) { return F / D * (1.0 - std::exp(-D * t / M)); }

// Same outputs; `twist_tol` allows for the virtual velocity a fault resets (round-off sized).
void expect_same_command(const Command& a, const Command& b, const std::string& what,
                         double twist_tol = 0.0) {
  EXPECT_EQ(a.mode, b.mode) << what;
  EXPECT_EQ(a.faults, b.faults) << what;
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_NEAR(a.twist.vx, b.twist.vx, twist_tol) << what;
  EXPECT_NEAR(a.twist.vy, b.twist.vy, twist_tol) << what;
  EXPECT_NEAR(a.twist.wz, b.twist.wz, twist_tol) << what;
  EXPECT_NEAR(a.user_twist.vx, b.user_twist.vx, twist_tol) << what;
  EXPECT_NEAR(a.user_twist.wz, b.user_twist.wz, twist_tol) << what;
  EXPECT_EQ(a.estimate.wrench.fx, b.estimate.wrench.fx) << what;
  EXPECT_EQ(a.estimate.wrench.fy, b.estimate.wrench.fy) << what;
  EXPECT_EQ(a.estimate.wrench.tz, b.estimate.wrench.tz) << what;
  EXPECT_EQ(a.goal.rho, b.goal.rho) << what;
  EXPECT_EQ(a.goal.path_size, b.goal.path_size) << what;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_EQ(a.estimate.torque_filtered[i], b.estimate.torque_filtered[i]) << what;
    EXPECT_EQ(a.estimate.inertial_force[i], b.estimate.inertial_force[i]) << what;
    EXPECT_EQ(a.wheels.steer_angle[i], b.wheels.steer_angle[i]) << what;
    EXPECT_EQ(a.wheels.wheel_speed[i], b.wheels.wheel_speed[i]) << what;
  }
}

using forceguide::testing::expect_invalid;

}  // namespace

// The test model itself: the tangent and parallel configurations reproduce the closed forms of
// the compliance statics (forward push F: f_i = -F / (2 sqrt 2 (1 + rho)) on tangent wheels, the
// rest carried across the axles; -F/4 on parallel ones), and at rho = 0 the hand statics
// (changed by design: the robot was rigid, rho = 0 only).
TEST(ControllerModel, HandStatics) {
  const Geometry g = forceguide::azimut3_geometry();
  const double rho = ControllerParams{}.estimator.rho;
  const WheelArray ft = forceguide::testing::compliant_rolling_forces(g, kTangent, {3.0, 0.0, 0.0}, rho);
  const WheelArray fp = forceguide::testing::compliant_rolling_forces(g, {0, 0, 0, 0}, {3.0, 0.0, 0.0}, rho);
  const WheelArray f0 = forceguide::testing::compliant_rolling_forces(g, kTangent, {3.0, -1.0, 0.5}, 0.0);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(ft[i], -3.0 / (2.0 * std::sqrt(2.0) * (1.0 + rho)), 1e-9);
    EXPECT_NEAR(fp[i], -3.0 / 4.0, 1e-9);
  }
  const Wrench back = wrench_of(g, f0, kTangent);
  EXPECT_NEAR(back.fx, 3.0, 1e-9);
  EXPECT_NEAR(back.fy, -1.0, 1e-9);
  EXPECT_NEAR(back.tz, 0.5, 1e-9);
}

// Initial state: Mode 3 with the wheels tangent (ready to rotate), no motion, no fault.
TEST(Controller, InitialState) {
  const Controller c;
  EXPECT_EQ(c.last().mode, Mode::kRotation);
  EXPECT_EQ(c.mode_selector().mode(), Mode::kRotation);
  EXPECT_EQ(c.last().faults, 0u);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(c.last().wheels.steer_angle[i], kTangent[i], 1e-12);
    EXPECT_EQ(c.last().wheels.wheel_speed[i], 0.0);
  }
}

// A forward push of 3 N from rest: the tangent wheels sense it (a distinct pattern), the FSM
// goes to Mode 1 after c_dwell, the wheels turn to 0, and the platform moves forward at the
// mass-damper speed: 2 s after the wheels are aligned, v = F/D (1 - e^{-1.8}) = 0.278 m/s;
// held on, it approaches F/D = 0.333 m/s. No lateral motion, no turn.
// Changed by design: the wheels now reconfigure at rest on a trapezoid (steer_rate, steer_accel)
// while the virtual velocity is held, so the mass-damper starts once they are aligned,
// c_dwell + T after the push (T = d / steer_rate + steer_rate / steer_accel for the 45 deg
// turn d); and the executed twist follows the mass-damper's through MotionControl's smoothing,
// two lags of speed_time_constant / 2: a delay of speed_time_constant.
TEST(Controller, ForwardPushFromRestEndsInMode1AtMassDamperSpeed) {
  const ControllerParams p = rigid_drives();
  Controller controller(p);
  Robot robot(p, kTangent);
  const Wrench push{3.0, 0.0, 0.0};
  const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
  const forceguide::MotionControlParams& mc = p.motion_control;
  bool saw_standstill = false, aligning = false;
  int aligned_at = -1;
  for (int n = 0; n < 6000 && (aligned_at < 0 || n < aligned_at + 2000); ++n) {
    const Command& c = robot.tick(controller, push);
    ASSERT_EQ(c.faults, 0u);
    if (n == 0) saw_standstill = (c.status & forceguide::kStatusStandstill) != 0;
    if (c.status & forceguide::kStatusAligning) aligning = true;
    if (aligning && aligned_at < 0 && !(c.status & forceguide::kStatusAligning)) aligned_at = n;
    if (aligned_at < 0) {
      EXPECT_EQ(c.twist.vx, 0.0) << n;  // no motion before the wheels are there
    }
  }
  EXPECT_TRUE(saw_standstill);
  ASSERT_GT(aligned_at, 0);
  const double turn = kPi / 4;
  const double reconfigure = turn / mc.steer_rate + mc.steer_rate / mc.steer_accel;
  EXPECT_NEAR(aligned_at * kDt, p.mode_selector.c_dwell + reconfigure, 0.05);
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kForward);
  const double ideal = mass_damper(push.fx, M, D, 2.0);
  EXPECT_GT(c.user_twist.vx, 0.97 * ideal);
  EXPECT_LT(c.user_twist.vx, 1.01 * ideal);
  EXPECT_GT(c.twist.vx, 0.97 * mass_damper(push.fx, M, D, 2.0 - mc.speed_time_constant));
  EXPECT_LT(c.twist.vx, 1.01 * ideal);
  EXPECT_EQ(c.twist.vy, 0.0);
  EXPECT_NEAR(c.twist.wz, 0.0, 1e-6);
  EXPECT_NEAR(c.estimate.wrench.fx, push.fx, 0.01 * push.fx);  // inertia compensated
  EXPECT_NEAR(c.estimate.wrench.fy, 0.0, 1e-6);
  EXPECT_NEAR(c.odometry.vx, c.twist.vx, 1e-3);
  EXPECT_EQ(c.status & forceguide::kStatusStandstill, 0u);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(c.wheels.steer_angle[i], 0.0, 1e-6);  // Mode 1: parallel to x
    EXPECT_NEAR(c.wheels.wheel_speed[i] * p.geometry.wheel_radius, c.twist.vx, 1e-5);
  }
  EXPECT_GT(c.goal.rho, 0.0);  // the goal is ahead
  for (int n = 0; n < 8000; ++n) robot.tick(controller, push);  // 10 s after alignment
  EXPECT_NEAR(controller.last().twist.vx, push.fx / D, 0.01 * push.fx / D);
}

// A stronger push (F/D = 0.67 m/s) is capped at v_max = 0.5 m/s, flagged as saturated.
TEST(Controller, StrongPushSaturatesAtVmax) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  for (int n = 0; n < 6000; ++n) robot.tick(controller, {6.0, 0.0, 0.0});
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kForward);
  EXPECT_NEAR(c.twist.vx, p.motion_assistance.v_max, 1e-12);
  EXPECT_NE(c.status & forceguide::kStatusSaturated, 0u);
}

// A lateral push from rest goes to Mode 2: wheels along Mode 2's axis e (90 deg - margin), the
// platform moves along e only (changed by design: along +y only, with wheels at 90 deg), at the
// mass-damper speed of the lateral force projected on e, 2 s after the wheels are aligned (the
// executed twist delayed by MotionControl's smoothing, as above).
TEST(Controller, LateralPushFromRestEndsInMode2) {
  const ControllerParams p = rigid_drives();
  Controller controller(p);
  Robot robot(p, kTangent);
  const Wrench push{0.0, 3.0, 0.0};
  const double m = p.supervisor.mode2_margin;
  bool aligning = false;
  int aligned_at = -1;
  for (int n = 0; n < 6000 && (aligned_at < 0 || n < aligned_at + 2000); ++n) {
    const Command& c = robot.tick(controller, push);
    if (c.status & forceguide::kStatusAligning) aligning = true;
    if (aligning && aligned_at < 0 && !(c.status & forceguide::kStatusAligning)) aligned_at = n;
  }
  ASSERT_GT(aligned_at, 0);
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kLateral);
  const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
  const double ideal = mass_damper(push.fy, M, D, 2.0) * std::cos(m);
  const double speed = std::hypot(c.twist.vx, c.twist.vy);
  EXPECT_GT(speed, 0.97 * mass_damper(push.fy, M, D, 2.0 - p.motion_control.speed_time_constant) * std::cos(m));
  EXPECT_LT(speed, 1.01 * ideal);
  EXPECT_GT(c.twist.vy, 0.0);
  EXPECT_NEAR(c.twist.vx / c.twist.vy, std::tan(m), 1e-9);  // along e = (sin m, cos m)
  // Changed by design (1e-6 before): the estimator removes the steering's own dynamics on
  // its model of the steering (the command through the drive's lag), this robot steers at
  // once; the difference leaves micro-radians.
  EXPECT_NEAR(c.twist.wz, 0.0, 2e-5);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(c.wheels.steer_angle[i], kPi / 2 - m, 2e-5);
  }
}

// A pure torque in Mode 3 (equal torques a T / (4 (L + a)) on the tangent wheels, no force)
// turns the platform in place: it stays in Mode 3, no translation, wz -> T / D_r
// (J/D_r = 0.17 s, so after 2 s wz = T/D_r (1 - e^{-12})), each contact rolling at wz (L + a).
TEST(Controller, TorqueInMode3RotatesInPlace) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  const double T = 3.0;  // T / D_r = 0.1 rad/s
  for (int n = 0; n < 2000; ++n) robot.tick(controller, {0.0, 0.0, T});
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kRotation);
  EXPECT_EQ(c.twist.vx, 0.0);
  EXPECT_EQ(c.twist.vy, 0.0);
  EXPECT_NEAR(c.twist.wz, T / p.motion_assistance.d_rtf, 0.01 * T / p.motion_assistance.d_rtf);
  EXPECT_NEAR(c.estimate.wrench.tz, T, 0.01 * T);
  const double radial = 0.2501 + 0.0903;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(c.wheels.steer_angle[i], kTangent[i], 1e-9);
    EXPECT_NEAR(std::abs(c.wheels.wheel_speed[i]) * p.geometry.wheel_radius, c.twist.wz * radial, 1e-9);
  }
  EXPECT_NEAR(c.odometry.wz, c.twist.wz, 1e-4);
}

// Released after a push, the platform coasts down along v0 e^{-D t/M} (the wheels' own
// deceleration is compensated, not read as a pull), stops, and after C_in of inactivity at
// standstill returns to Mode 3 with its wheels tangent again.
TEST(Controller, ReleaseCoastsDownAndReturnsToMode3) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  for (int n = 0; n < 3000; ++n) robot.tick(controller, {3.0, 0.0, 0.0});  // changed by design: 1 s more, for the reconfiguration
  const double v0 = controller.last().user_twist.vx;
  ASSERT_GT(v0, 0.2);
  for (int n = 0; n < 1000; ++n) robot.tick(controller, {});
  const double decay = std::exp(-p.motion_assistance.d_ttf * 1.0 / p.motion_assistance.m_ttf);
  // changed by design: the mass-damper's own twist decays so; the executed one follows it
  // through MotionControl's two lags of tau / 2, whose steady response to e^{-t/T} (T = M/D)
  // is e^{-t/T} / (1 - tau / (2 T))^2.
  EXPECT_NEAR(controller.last().user_twist.vx, v0 * decay, 0.03 * v0 * decay);
  const double T = p.motion_assistance.m_ttf / p.motion_assistance.d_ttf;
  const double lagged = v0 * decay / std::pow(1.0 - 0.5 * p.motion_control.speed_time_constant / T, 2);
  EXPECT_NEAR(controller.last().twist.vx, lagged, 0.03 * lagged);
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  for (int n = 0; n < 9000; ++n) robot.tick(controller, {});
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kRotation);
  EXPECT_EQ(c.twist.vx, 0.0);
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(c.wheels.steer_angle[i], kTangent[i], 1e-12);
  }
}

// Safety: if the wheels do not turn to their new set points (stuck at the Mode-3 angles), the
// platform must not drive on them (it would drag them sideways): motion held, "aligning".
TEST(Controller, NoMotionWhileWheelsMisaligned) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  for (int n = 0; n < 1000; ++n) {
    const Command& c = controller.step(robot.sense({3.0, 0.0, 0.0}, kDt), kDt);  // wheels never follow
    EXPECT_EQ(c.twist.vx, 0.0);
    EXPECT_EQ(c.twist.vy, 0.0);
    for (double w : c.wheels.wheel_speed) {
      EXPECT_EQ(w, 0.0);
    }
  }
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  EXPECT_NE(controller.last().status & forceguide::kStatusAligning, 0u);
}

// A NaN torque: zero twist, stopped wheels, the fault flag. The filters are untouched, so the
// following good frames give exactly what a controller that never saw the bad frame gives.
// (At rest in Mode 3 with a sub-threshold push loading the filters, so the only state the fault
// resets, the virtual velocity, is zero up to round-off.)
TEST(Controller, NanTorqueFaultsAndLeavesNoTrace) {
  ControllerParams p;
  // Changed by design: with the tyres' lateral compliance (rho = 2) a sub-C_tf push on tangent
  // wheels makes rolling forces a third of the rigid model's, torques below T_dz = 0.02 N m;
  // a lower dead zone lets the push load the filters, as the test needs.
  p.estimator.t_dz = 0.005;
  Controller a(p), b(p);
  Robot robot(p, kTangent);
  std::vector<Frame> good;
  for (int n = 0; n < 600; ++n) {
    Frame f = robot.sense({1.0 + 0.15 * std::sin(0.01 * n), 0.05, 0.0}, kDt);  // |F| < C_tf, |tau| > T_dz
    good.push_back(f);
  }
  for (int n = 0; n < 300; ++n) {
    a.step(good[n], kDt);
    b.step(good[n], kDt);
  }
  Frame bad = good[300];
  bad.steer_torque[2] = std::numeric_limits<double>::quiet_NaN();
  const Command& c = a.step(bad, kDt);
  EXPECT_NE(c.faults & forceguide::kFaultSteerTorque, 0u);
  EXPECT_EQ(c.twist.vx, 0.0);
  EXPECT_EQ(c.twist.vy, 0.0);
  EXPECT_EQ(c.twist.wz, 0.0);
  for (double w : c.wheels.wheel_speed) {
    EXPECT_EQ(w, 0.0);
  }
  for (int n = 300; n < 600; ++n) {
    const Command& ca = a.step(good[n], kDt);
    const Command& cb = b.step(good[n], kDt);
    ASSERT_EQ(ca.faults, 0u);
    ASSERT_TRUE(std::isfinite(ca.estimate.wrench.fx));
    expect_same_command(ca, cb, "frame " + std::to_string(n), 1e-15);
    if (::testing::Test::HasFailure()) break;
  }
  // Still sensing. Changed by design: the Bayesian estimate of a component the others do not
  // couple to (Mode 3's fx, by symmetry) is the push times its resolution (the prior's shrinkage).
  EXPECT_NEAR(a.last().estimate.wrench.fx, a.last().estimate.resolution.fx * (1.0 + 0.15 * std::sin(0.01 * 599)), 0.01);
}

// A fault while moving: safe stop (zero twist, stopped wheels, virtual speed forgotten), then
// the next good frames are processed normally: no fault, finite, and the push moves it again
// from rest, never ahead of the mass-damper response from rest, F/D (1 - e^{-D t/M}), by more
// than 1 cm/s, and never backward. Changed: the platform is the ideal one (it stops within the
// tick); the original premise, wheels braking at 1 m/s^2, is the disabled test below.
TEST(Controller, FaultWhileMovingStopsThenRecovers) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  const Wrench push{3.0, 0.0, 0.0};
  for (int n = 0; n < 3000; ++n) robot.tick(controller, push);  // changed by design: 1.5 s more, for the reconfiguration
  ASSERT_GT(controller.last().twist.vx, 0.2);
  Frame bad = robot.sense(push, kDt);
  bad.wheel_speed[0] = std::numeric_limits<double>::infinity();
  const Command& c = controller.step(bad, kDt);
  EXPECT_NE(c.faults & forceguide::kFaultWheelSpeed, 0u);
  EXPECT_EQ(c.twist.vx, 0.0);
  for (double w : c.wheels.wheel_speed) {
    EXPECT_EQ(w, 0.0);
  }
  EXPECT_EQ(controller.motion_assistance().speed(), 0.0);
  robot.follow(c);
  const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
  for (int n = 1; n <= 1000; ++n) {
    const Command& g = robot.tick(controller, push);
    // The ideal stop itself (3.5 rad/s within a tick, 25 g) is implausible to the monitor until
    // the gap since the last accepted frame allows it: rejected frames for a few ticks, no latch.
    if (n > 40) {
      ASSERT_EQ(g.faults, 0u) << n;
    }
    ASSERT_EQ(g.faults & ~static_cast<std::uint32_t>(forceguide::kFaultWheelSpeedImplausible |
                                                      forceguide::kFaultSteerTorqueImplausible),
              0u) << n;
    ASSERT_TRUE(std::isfinite(g.twist.vx) && std::isfinite(g.estimate.wrench.fx)) << n;
    ASSERT_LE(g.twist.vx, mass_damper(push.fx, M, D, n * kDt) + 0.01) << "lurch at tick " << n;
    ASSERT_GE(g.twist.vx, -0.01) << "backward at tick " << n;
  }
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  // changed by design: the restart waits for the monitor to accept the stopped wheels (within
  // latch_time), the estimate is not acted on until model_settle_time after the platform
  // does what it is told again, and the executed twist lags the mass-damper by
  // speed_time_constant
  const double late = p.monitor.latch_time + p.estimator.model_settle_time + p.motion_control.speed_time_constant;
  EXPECT_GT(controller.last().twist.vx, 0.97 * mass_damper(push.fx, M, D, 1.0 - late));
}

// The same on wheels that brake at 1 m/s^2 (the platform cannot stop at 25 g), and with nobody
// pushing after the fault: the platform must come to rest and stay there, and with the push
// restart forward only. The estimator's chassis model follows the command (zero at once) while
// the platform still rolls, so eq. 4.3 subtracts hundreds of newtons of phantom deceleration.
TEST(Controller, FaultWhileMovingOnBrakingWheelsStaysSafe) {
  for (double after : {3.0, 0.0}) {
    const ControllerParams p;
    Controller controller(p);
    Robot robot(p, kTangent);
    robot.accel_limit = 1.0;  // m/s^2 at P
    const Wrench push{3.0, 0.0, 0.0};
    for (int n = 0; n < 3000; ++n) robot.tick(controller, push);
    ASSERT_GT(controller.last().twist.vx, 0.2);
    Frame bad = robot.sense(push, kDt);
    bad.wheel_speed[0] = std::numeric_limits<double>::infinity();
    robot.follow(controller.step(bad, kDt));
    const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
    double backward = 0.0, lurch = -1.0, phantom = 0.0, moving = 0.0;
    for (int n = 1; n <= 3000; ++n) {
      const Command& g = robot.tick(controller, {after, 0.0, 0.0});
      ASSERT_TRUE(std::isfinite(g.twist.vx) && std::isfinite(g.estimate.wrench.fx)) << n;
      backward = std::min(backward, g.twist.vx);
      lurch = std::max(lurch, g.twist.vx - mass_damper(after, M, D, n * kDt));
      phantom = std::max(phantom, std::abs(g.wrench.fx) - after);
      if (n > 500) moving = std::max(moving, std::abs(g.twist.vx));
    }
    EXPECT_GE(backward, -0.01) << "push " << after;
    EXPECT_LE(lurch, 0.01) << "push " << after;
    EXPECT_LT(phantom, p.mode_selector.c_tf) << "push " << after;
    if (after == 0.0) {
      EXPECT_LT(moving, 0.02) << "nobody pushing, 0.5 s after the stop";
    }
  }
}

// Every kind of bad input raises its own flag: non-finite angle, speed, torque, and dt <= 0 or
// non-finite; each gives a zero twist.
TEST(Controller, FaultFlags) {
  const ControllerParams p;
  Controller c(p);
  Frame ok;
  ok.steer_angle = kTangent;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(c.step(ok, kDt).faults, 0u);
  for (double dt : {0.0, -1e-3, nan, inf}) {
    const Command& r = c.step(ok, dt);
    EXPECT_EQ(r.faults, static_cast<std::uint32_t>(forceguide::kFaultDt)) << dt;
    EXPECT_EQ(r.twist.wz, 0.0);
  }
  Frame f = ok;
  f.steer_angle[1] = nan;
  EXPECT_EQ(c.step(f, kDt).faults, static_cast<std::uint32_t>(forceguide::kFaultSteerAngle));
  f = ok;
  f.wheel_speed[3] = -inf;
  EXPECT_EQ(c.step(f, kDt).faults, static_cast<std::uint32_t>(forceguide::kFaultWheelSpeed));
  f = ok;
  f.steer_torque[0] = inf;
  f.steer_angle[0] = nan;
  EXPECT_EQ(c.step(f, 0.0).faults,
            static_cast<std::uint32_t>(forceguide::kFaultSteerTorque | forceguide::kFaultSteerAngle |
                                       forceguide::kFaultDt));
  EXPECT_EQ(c.step(ok, kDt).faults, 0u);  // cleared by the next good frame
}

// reset() restores the initial state: the same inputs then give the same outputs as a fresh
// controller, tick for tick.
TEST(Controller, ResetRestoresInitialState) {
  const ControllerParams p;
  Controller used(p);
  {
    Robot robot(p, kTangent);
    for (int n = 0; n < 1500; ++n) robot.tick(used, {4.0, 0.0, 0.3});
    ASSERT_EQ(used.last().mode, Mode::kForward);
  }
  used.reset();
  Controller fresh(p);
  expect_same_command(used.last(), fresh.last(), "after reset");
  EXPECT_EQ(used.mode_selector().mode(), Mode::kRotation);
  EXPECT_EQ(used.motion_assistance().speed(), 0.0);
  Robot ra(p, kTangent), rb(p, kTangent);
  for (int n = 0; n < 800; ++n) {
    const Command& a = ra.tick(used, {3.0, 0.0, 0.2});
    const Command& b = rb.tick(fresh, {3.0, 0.0, 0.2});
    expect_same_command(a, b, "tick " + std::to_string(n));
    if (::testing::Test::HasFailure()) break;
  }
}

// drive(): the open-loop tick drives the platform along the given twist in the given mode,
// whatever the push: from Mode 3's rest the mode changes at once, the wheels reconfigure at rest
// (flagged), and the platform then moves along the (Mode-1-admissible, R = 2 m) twist, which it
// reaches through MotionControl's smoothing (flagged ICR-limited meanwhile); the monitor and
// the estimator still run, and the axles stay concurrent whenever it moves.
TEST(Controller, DriveIsAnOpenLoopTick) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);  // with the spin of the offset wheels as they reconfigure
  const Twist target{0.2, 0.0, 0.1};
  bool reconfiguring = false, limited = false;
  for (int n = 0; n < 3000; ++n) {
    const Command& c = controller.drive(robot.sense({}, kDt), Mode::kForward, target, kDt);
    ASSERT_EQ(c.faults, 0u) << n;
    EXPECT_EQ(c.mode, Mode::kForward);
    EXPECT_EQ(c.user_twist.vx, target.vx);
    EXPECT_EQ(c.user_twist.wz, target.wz);
    reconfiguring = reconfiguring || (c.status & forceguide::kStatusReconfiguring) != 0u;
    limited = limited || (c.status & forceguide::kStatusIcrLimited) != 0u;
    if (c.twist.vx != 0.0 || c.twist.wz != 0.0) {
      EXPECT_LT(forceguide::testing::axle_concurrency(p.geometry, c.wheels.steer_angle), 1e-6) << n;
    }
    robot.follow(c);
  }
  EXPECT_TRUE(reconfiguring);
  EXPECT_TRUE(limited);
  const Command& c = controller.last();
  EXPECT_NEAR(c.twist.vx, target.vx, 1e-4);
  EXPECT_NEAR(c.twist.vy, 0.0, 1e-12);
  EXPECT_NEAR(c.twist.wz, target.wz, 1e-4);
  EXPECT_EQ(c.status & forceguide::kStatusIcrLimited, 0u);
  EXPECT_NEAR(c.odometry.vx, c.twist.vx, 1e-3);
}

// Nobody pushing, the platform driven straight, into a turn at R = 0.5 m and out of it, on a
// plant whose tyres fight while the ICR moves and whose DEAs turn their own wheels (the Robot
// above, with the simulated AZIMUT-3's constants): the estimate reads no push, because the
// estimator removes both. Without the two compensations the same drive reads a push of newtons
// (the fight), so the test sees what they do.
TEST(Controller, ATurnWithNobodyPushingReadsNoPush) {
  auto worst = [](const ControllerParams& p) {
    Controller controller(p);
    Robot robot(p, kTangent);
    double fx = 0.0, tz = 0.0;
    for (int n = 0; n < 7000; ++n) {
      const Twist target = n < 3000 ? Twist{0.3, 0.0, 0.0} : n < 5000 ? Twist{0.3, 0.0, 0.6} : Twist{0.3, 0.0, 0.0};
      const Command& c = controller.drive(robot.sense({}, kDt), Mode::kForward, target, kDt);
      if (n > 2000) {  // rolling
        fx = std::max(fx, std::abs(c.wrench.fx));
        tz = std::max(tz, std::abs(c.wrench.tz));
      }
      robot.follow(c);
    }
    return std::make_pair(fx, tz);
  };
  const ControllerParams p;
  const auto [fx, tz] = worst(p);
  EXPECT_LT(fx, 0.6);
  EXPECT_LT(tz, 0.25);  // [N m] the yaw inertia, compensated on the model of the drive (5 ms), not the robot
  ControllerParams thesis = p;
  thesis.estimator.slew_mass = 0.0;
  thesis.estimator.steer_inertia = 0.0;
  const auto [fx0, tz0] = worst(thesis);
  EXPECT_GT(fx0, 5.0);  // measured 11.7 N, and 7 N m (with them: 0.46 N, 0.16 N m)
  EXPECT_GT(tz0, 2.0);
}

// Each invalid parameter, in any component, is rejected at construction naming the field.
TEST(Controller, InvalidParamsThrowNamingTheField) {
  auto with = [](auto change) {
    return [change] {
      ControllerParams p;
      change(p);
      Controller c(p);
    };
  };
  expect_invalid(with([](ControllerParams& p) { p.motion_assistance.m_ttf = -10.0; }), "m_ttf");
  expect_invalid(with([](ControllerParams& p) { p.geometry.wheels[0].arm = 0.0; }), "arm");
  expect_invalid(with([](ControllerParams& p) { p.estimator.torque_cutoff = 1.0; }), "torque_cutoff");
  expect_invalid(with([](ControllerParams& p) { p.estimator.steer_inertia = -0.01; }), "steer_inertia");
  expect_invalid(with([](ControllerParams& p) { p.estimator.max_steer_accel = 0.0; }), "max_steer_accel");
  expect_invalid(with([](ControllerParams& p) { p.estimator.slew_mass = -1.0; }), "slew_mass");
  expect_invalid(with([](ControllerParams& p) { p.estimator.slew_relaxation = -0.01; }), "slew_relaxation");
  expect_invalid(with([](ControllerParams& p) { p.motion_control.icr_brake = 0.0; }), "icr_brake");
  expect_invalid(with([](ControllerParams& p) { p.options.consistency_jerk = 0.0; }), "consistency_jerk");
  expect_invalid(with([](ControllerParams& p) { p.mode_selector.c_tf = 0.0; }), "c_tf");
  expect_invalid(with([](ControllerParams& p) { p.push_intent.path_spacing = -0.1; }), "path_spacing");
  expect_invalid(with([](ControllerParams& p) { p.kinematics.icr_length_scale = 0.0; }), "icr_length_scale");
  expect_invalid(with([](ControllerParams& p) { p.supervisor.mode1_min_turn_radius = 0.0; }),
                 "mode1_min_turn_radius");
  expect_invalid(with([](ControllerParams& p) { p.options.standstill_speed = 0.0; }), "standstill_speed");
  expect_invalid(with([](ControllerParams& p) { p.options.standstill_yaw_rate = -1.0; }), "standstill_yaw_rate");
  expect_invalid(with([](ControllerParams& p) { p.options.steer_tolerance = 0.0; }), "steer_tolerance");
  expect_invalid(with([](ControllerParams& p) { p.options.steer_tolerance = 4.0; }), "steer_tolerance");
  expect_invalid(with([](ControllerParams& p) { p.options.consistency_residual = 0.0; }), "consistency_residual");
  expect_invalid(with([](ControllerParams& p) { p.options.consistency_angle = -0.1; }), "consistency_angle");
  expect_invalid(with([](ControllerParams& p) { p.options.consistency_icr_rate = 0.0; }), "consistency_icr_rate");
  expect_invalid(with([](ControllerParams& p) { p.options.settle_time = -0.1; }), "settle_time");
  expect_invalid(with([](ControllerParams& p) { p.options.hold_time = -1.0; }), "hold_time");
  expect_invalid(with([](ControllerParams& p) { p.motion_control.steer_rate = 0.0; }), "steer_rate");
  expect_invalid(with([](ControllerParams& p) { p.monitor.latch_time = 0.0; }), "latch_time");
  expect_invalid(with([](ControllerParams& p) { p.estimator.rho = -1.0; }), "rho");
  expect_invalid(with([](ControllerParams& p) { p.supervisor.mode2_margin = 1.0; }), "mode2_margin");
  expect_invalid(with([](ControllerParams& p) { p.mode_selector.c_dwell = -1.0; }), "c_dwell");
  ControllerParams p;
  EXPECT_NO_THROW(p.validate());
  p.options.steer_tolerance = -1.0;
  expect_invalid([&p] { p.validate(); }, "steer_tolerance");
}

// ---------------------------------------------------------------------------------------------
// Robustness to sensor faults and noise, nobody pushing, on the ideal platform: the measured
// angles are the commanded set points, the wheel speeds the commanded ones, the torques what
// the test injects (zero, or a glitch).

namespace {

struct IdealPlatform {
  WheelArray steer;
  WheelArray speed{};
  explicit IdealPlatform(const WheelArray& initial) : steer(initial) {}
  Frame sense(const WheelArray& torque = {}) const {
    Frame f;
    f.steer_torque = torque;
    f.steer_angle = steer;
    f.wheel_speed = speed;
    return f;
  }
  void follow(const Command& c) {
    steer = c.wheels.steer_angle;
    speed = c.wheels.wheel_speed;
  }
};

bool finite(double v) { return std::isfinite(v); }
bool finite(const Twist& t) { return finite(t.vx) && finite(t.vy) && finite(t.wz); }
bool finite(const Wrench& w) { return finite(w.fx) && finite(w.fy) && finite(w.tz); }
bool finite(const WheelArray& a) { return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); }); }

// Every number a Command carries.
::testing::AssertionResult command_is_finite(const Command& c) {
  const forceguide::WrenchEstimate& e = c.estimate;
  const struct {
    const char* name;
    bool ok;
  } fields[] = {
      {"twist", finite(c.twist)},
      {"user_twist", finite(c.user_twist)},
      {"icr", finite(c.icr.x) && finite(c.icr.y) && finite(c.icr.z) && finite(c.icr.eta)},
      {"wheels", finite(c.wheels.steer_angle) && finite(c.wheels.wheel_speed)},
      {"estimate.wrench/std/resolution", finite(e.wrench) && finite(e.std) && finite(e.resolution) && finite(e.residual)},
      {"estimate.arrays", finite(e.torque_filtered) && finite(e.inertial_force) && finite(e.torque_net) &&
                              finite(e.rolling_force)},
      {"estimate.accel", finite(e.accel)},
      {"wrench", finite(c.wrench)},
      {"odometry", finite(c.odometry) && finite(c.odometry_residual)},
      {"goal", finite(c.goal.rho) && finite(c.goal.gamma) && finite(c.goal.point.x) && finite(c.goal.point.y) &&
                   finite(c.goal.curvature) && finite(c.goal.arc_length)},
      {"plan", finite(c.plan.twist) && finite(c.plan.cost)},
  };
  for (const auto& f : fields)
    if (!f.ok) return ::testing::AssertionFailure() << "non-finite " << f.name;
  for (std::size_t k = 0; k < c.goal.path_size && k < c.goal.path.size(); ++k)
    if (!finite(c.goal.path[k].x) || !finite(c.goal.path[k].y)) return ::testing::AssertionFailure() << "non-finite goal.path";
  return ::testing::AssertionSuccess();
}

// The set points' axles meet at one point (test_support's smallest singular value of the
// no-side-slip matrix), and the commanded twist slides no contact sideways.
::testing::AssertionResult axles_concurrent(const Geometry& g, const Command& c) {
  const double s = forceguide::testing::axle_concurrency(g, c.wheels.steer_angle);
  if (!(s < 1e-6)) return ::testing::AssertionFailure() << "axles not concurrent: " << s;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double b = c.wheels.steer_angle[i];
    const auto& a = g.wheels[i].axis;
    const double slip = -(c.twist.vx - c.twist.wz * a.y) * std::sin(b) + (c.twist.vy + c.twist.wz * a.x) * std::cos(b);
    if (!(std::abs(slip) < 1e-9)) return ::testing::AssertionFailure() << "wheel " << i << " slides " << slip;
  }
  return ::testing::AssertionSuccess();
}

enum class Sensor { kAngle, kSpeed, kTorque };

// Whether the monitor must find a reading changed by `size` (to `value`) in one tick implausible:
// a jump beyond the physics' rate times dt plus the noise allowance, or out of range.
bool implausible(const forceguide::InputMonitorParams& m, Sensor s, double size, double value) {
  switch (s) {
    case Sensor::kAngle:
      return std::abs(size) > m.steer_rate_max * kDt + m.angle_noise || std::abs(value) > 4.0 * kPi;
    case Sensor::kSpeed:
      return std::abs(size) > m.wheel_accel_max * kDt + m.speed_noise || std::abs(value) > m.wheel_speed_max;
    case Sensor::kTorque:
      return std::abs(size) > m.torque_rate_max * kDt + m.torque_noise || std::abs(value) > m.torque_max;
  }
  return false;
}

}  // namespace

// A single-sample glitch of one sensor (steering angle +-0.3 and +-0.05 rad, wheel speed
// +-100 rad/s, torque +-5 and +-50 N m, 1.7e308 on any; NaN and infinities too) at rest in
// Mode 3 with nobody pushing: a fault flag on the glitch tick (the sensor's bit, the wheel's
// bit), none after, and over the following 3 s |v| <= 0.02 m/s and |w| <= 0.02 rad/s, every
// Command finite, the set points' axles concurrent, still in Mode 3.
TEST(ControllerRobustness, SingleSampleGlitchNobodyPushing) {
  const ControllerParams p;
  const Geometry& g = p.geometry;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const struct {
    Sensor sensor;
    double size;
  } glitches[] = {{Sensor::kAngle, 0.3},    {Sensor::kAngle, -0.3},  {Sensor::kAngle, 0.05},
                  {Sensor::kAngle, -0.05},  {Sensor::kAngle, 1.7e308}, {Sensor::kAngle, nan},
                  {Sensor::kSpeed, 100.0},  {Sensor::kSpeed, -100.0}, {Sensor::kSpeed, 1.7e308},
                  {Sensor::kSpeed, -inf},   {Sensor::kTorque, 5.0},   {Sensor::kTorque, -5.0},
                  {Sensor::kTorque, 50.0},  {Sensor::kTorque, -50.0}, {Sensor::kTorque, 1.7e308},
                  {Sensor::kTorque, inf}};
  const std::uint32_t implausible_bit[] = {forceguide::kFaultSteerAngleImplausible,
                                           forceguide::kFaultWheelSpeedImplausible,
                                           forceguide::kFaultSteerTorqueImplausible};
  const std::uint32_t non_finite_bit[] = {forceguide::kFaultSteerAngle, forceguide::kFaultWheelSpeed,
                                          forceguide::kFaultSteerTorque};
  for (const auto& glitch : glitches) {
    for (std::size_t wheel = 0; wheel < kNumWheels; ++wheel) {
      const int s = static_cast<int>(glitch.sensor);
      const std::string what = "sensor " + std::to_string(s) + " size " + std::to_string(glitch.size) +
                               " wheel " + std::to_string(wheel);
      Controller controller(p);
      IdealPlatform robot(kTangent);
      for (int n = 0; n < 300; ++n) robot.follow(controller.step(robot.sense(), kDt));
      ASSERT_EQ(controller.last().faults, 0u) << what;
      Frame bad = robot.sense();
      double& reading = glitch.sensor == Sensor::kAngle   ? bad.steer_angle[wheel]
                        : glitch.sensor == Sensor::kSpeed ? bad.wheel_speed[wheel]
                                                          : bad.steer_torque[wheel];
      reading += glitch.size;
      const Command& c = controller.step(bad, kDt);
      if (!std::isfinite(reading)) {
        EXPECT_NE(c.faults & non_finite_bit[s], 0u) << what;
      } else if (implausible(p.monitor, glitch.sensor, glitch.size, reading)) {
        EXPECT_NE(c.faults & implausible_bit[s], 0u) << what;
        EXPECT_NE(c.fault_wheels & (1u << wheel), 0u) << what;
      }
      EXPECT_TRUE(command_is_finite(c)) << what;
      robot.follow(c);
      double worst_v = 0.0, worst_w = 0.0;
      for (int n = 0; n < 3000; ++n) {
        const Command& d = controller.step(robot.sense(), kDt);
        ASSERT_TRUE(command_is_finite(d)) << what << " tick " << n;
        EXPECT_EQ(d.faults, 0u) << what << " tick " << n;
        EXPECT_TRUE(axles_concurrent(g, d)) << what << " tick " << n;
        worst_v = std::max(worst_v, std::hypot(d.twist.vx, d.twist.vy));
        worst_w = std::max(worst_w, std::abs(d.twist.wz));
        robot.follow(d);
        if (::testing::Test::HasFailure()) return;
      }
      EXPECT_LE(worst_v, 0.02) << what;
      EXPECT_LE(worst_w, 0.02) << what;
      EXPECT_EQ(controller.last().mode, Mode::kRotation) << what;
    }
  }
}

// Encoder noise, nobody pushing: 1 mrad on every steering angle and 0.05 rad/s on every wheel
// speed (seeded white noise) for 10 s, at rest in Mode 3: no fault, |v|, |w| <= 0.02, every
// Command finite, the axles concurrent. (The first frame is noise-free: MotionControl starts
// from the first frame's angles, see SetPointsAreConcurrentFromAnyStart.)
TEST(ControllerRobustness, EncoderNoiseNobodyPushing) {
  const ControllerParams p;
  Controller controller(p);
  IdealPlatform robot(kTangent);
  std::mt19937 rng(4242);
  std::normal_distribution<double> angle(0.0, 1e-3), speed(0.0, 0.05);
  double worst_v = 0.0, worst_w = 0.0;
  int faults = 0;
  for (int n = 0; n < 10000; ++n) {
    Frame f = robot.sense();
    for (std::size_t i = 0; i < kNumWheels && n > 0; ++i) {
      f.steer_angle[i] += angle(rng);
      f.wheel_speed[i] += speed(rng);
    }
    const Command& c = controller.step(f, kDt);
    ASSERT_TRUE(command_is_finite(c)) << n;
    ASSERT_TRUE(axles_concurrent(p.geometry, c)) << n;
    if (c.faults != 0u) ++faults;
    worst_v = std::max(worst_v, std::hypot(c.twist.vx, c.twist.vy));
    worst_w = std::max(worst_w, std::abs(c.twist.wz));
    robot.follow(c);
  }
  EXPECT_EQ(faults, 0);
  EXPECT_LE(worst_v, 0.02);
  EXPECT_LE(worst_w, 0.02);
  EXPECT_EQ(controller.last().mode, Mode::kRotation);
}

// The set points' axles must meet at one point whenever a wheel is driven, wherever the wheels
// start: here within `aligned` of the tangent configuration (an encoder's offset, noise, or
// after a latched stop, which restarts MotionControl from the measured angles), at rest and
// then rotating under a pure torque in Mode 3. At rest (no wheel driven) the set points may
// stay at the measured angles: nothing slides.
TEST(ControllerRobustness, SetPointsAreConcurrentFromAnyStart) {
  const ControllerParams p;
  const WheelArray offsets[] = {{0.0, 0.01, 0.0, 0.0}, {0.004, -0.012, 0.008, -0.003}, {0.0, 0.019, 0.0, 0.0}};
  for (const WheelArray& offset : offsets) {
    WheelArray start = kTangent;
    for (std::size_t i = 0; i < kNumWheels; ++i) start[i] += offset[i];
    Controller controller(p);
    Robot robot(p, start);
    int bad_moving = 0;
    for (int n = 0; n < 3000; ++n) {
      const Command& c = robot.tick(controller, n < 500 ? Wrench{} : Wrench{0.0, 0.0, 3.0});
      if (axles_concurrent(p.geometry, c)) continue;
      bool driven = false;
      for (double w : c.wheels.wheel_speed) driven = driven || w != 0.0;
      if (driven) ++bad_moving;
    }
    EXPECT_GT(std::abs(controller.last().twist.wz), 0.05);  // it does rotate
    EXPECT_EQ(bad_moving, 0) << "offset[1] " << offset[1];
  }
}

// A Controller with shared control on, the quasi-static robot around it, and a laser that sees
// open space (`open`) or is blinded (`blind`: every beam +inf).
struct LaserRig {
  ControllerParams p = shared_on();
  Controller controller{p};
  Robot robot{p, kTangent};
  forceguide::testing::ScanGeometry g;
  std::vector<double> open = std::vector<double>(g.count, forceguide::testing::kNoReturn);
  std::vector<double> blind = std::vector<double>(g.count, std::numeric_limits<double>::infinity());

  static ControllerParams shared_on() {
    ControllerParams params;
    params.shared_control.enabled = true;
    return params;
  }
  void scan(const std::vector<double>& ranges) { controller.update_scan(forceguide::testing::view_of(ranges, g)); }
};

// A laser that goes blind while the platform is pushed forward in the open (shared control on):
// every scan from then on is +inf, which by default is no valid beam. Each tick after the first
// blind scan names the laser (kFaultLaser) and is a safe stop (a zero command at once; the
// wheels brake at their own rate), and the first good scan clears the fault and lets the push
// drive again.
TEST(ControllerRobustness, BlindLaserIsAFaultThatStopsThePlatformAndClears) {
  LaserRig rig;
  Controller& controller = rig.controller;
  const Wrench push{10.0, 0.0, 0.0};
  auto run = [&](const std::vector<double>& ranges, double seconds, auto&& each) {
    for (int n = 0; n < static_cast<int>(std::lround(seconds / kDt)); ++n) {
      if (n % 100 == 0) rig.scan(ranges);
      each(rig.robot.tick(controller, push), n * kDt);
    }
  };
  const std::vector<double>& open = rig.open;
  const std::vector<double>& blind = rig.blind;
  run(open, 4.0, [](const Command& c, double) { ASSERT_EQ(c.faults, 0u); });
  const double cruising = controller.last().twist.vx;
  ASSERT_GT(cruising, 0.2);
  double stopped_after = -1.0;
  run(blind, 1.5, [&](const Command& c, double t) {
    EXPECT_NE(c.faults & forceguide::kFaultLaser, 0u) << t;
    if (stopped_after < 0.0 && c.twist.vx <= 0.0) stopped_after = t;
  });
  ASSERT_GE(stopped_after, 0.0);
  EXPECT_EQ(stopped_after, 0.0);  // the first tick after the blind scan
  EXPECT_LE(controller.last().twist.vx, 0.0);
  run(open, 3.0, [](const Command& c, double t) { ASSERT_EQ(c.faults & forceguide::kFaultLaser, 0u) << t; });
  EXPECT_GT(controller.last().twist.vx, 0.2);  // the push drives again
}

// One step with an absurd dt (1e17 s once froze the clock: 1e17 + 1e-3 == 1e17, so a scan never
// grew stale) is a gap: a kFaultDt stop, the clock keeps its tick resolution, and the last scan
// is stale from then on, until a new one arrives.
TEST(ControllerRobustness, AHugeDtIsAGapThatMakesTheLastScanStale) {
  LaserRig rig;
  const ControllerParams& p = rig.p;
  Controller& controller = rig.controller;
  Robot& robot = rig.robot;
  rig.scan(rig.open);
  for (int n = 0; n < 100; ++n) robot.tick(controller, {});
  EXPECT_NEAR(controller.last().scan_age, 0.1, 1e-9);
  for (double dt : {1e17, p.options.max_dt * 1.01, std::numeric_limits<double>::quiet_NaN()}) {
    const double clock = controller.clock();
    const Command& gap = controller.step(robot.sense({}, kDt), dt);
    EXPECT_NE(gap.faults & forceguide::kFaultDt, 0u) << dt;
    EXPECT_EQ(controller.clock(), clock) << dt;
    const Command& next = robot.tick(controller, {});
    EXPECT_EQ(next.faults, forceguide::kFaultLaser) << dt;  // the stale scan, and nothing else
    EXPECT_EQ(next.twist.vx, 0.0) << dt;
    EXPECT_EQ(next.scan_age, std::numeric_limits<double>::infinity()) << dt;
    EXPECT_NE(next.shared & forceguide::kSharedStaleScan, 0u) << dt;
    EXPECT_NEAR(controller.clock(), clock + kDt, 1e-12) << dt;
    rig.scan(rig.open);
    EXPECT_NEAR(robot.tick(controller, {}).scan_age, kDt, 1e-9) << dt;
    EXPECT_EQ(controller.last().shared & forceguide::kSharedStaleScan, 0u) << dt;
    EXPECT_EQ(controller.last().faults, 0u) << dt;
    for (int n = 0; n < 10; ++n) robot.tick(controller, {});
  }
  const double clock = controller.clock();  // max_dt itself is a (long) tick, not a gap
  EXPECT_EQ(controller.step(robot.sense({}, kDt), p.options.max_dt).faults & forceguide::kFaultDt, 0u);
  EXPECT_NEAR(controller.clock(), clock + p.options.max_dt, 1e-12);
}

// Torque sensors that lie while the platform is pushed forward (noisy sensors, 0.01 N m): one
// held at its last value is a stuck sensor within torque_stuck_time (its noise has gone while
// the others' has not); a 1 N m bias on one is a statics residual no wrench explains. Both are
// detectable faults, so both stop the platform within 100 ms (issue 13's bound from fault to a
// zero command), at once (a safe stop), and clear once the sensor is healthy again; the push
// then drives again.
TEST(ControllerRobustness, StuckOrBiasedTorqueSensorIsNamedAndStops) {
  for (const bool stuck : {true, false}) {
    const ControllerParams p;
    Controller controller(p);
    Robot robot(p, kTangent);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> noise(-0.01, 0.01);
    const Wrench push{10.0, 0.0, 0.0};
    double held = 0.0;
    auto tick = [&](bool faulty) -> const Command& {
      Frame f = robot.sense(push, kDt);
      for (double& t : f.steer_torque) t += noise(rng);
      if (faulty && stuck) f.steer_torque[2] = held;
      if (faulty && !stuck) f.steer_torque[0] += 1.0;
      held = f.steer_torque[2];
      const Command& c = controller.step(f, kDt);
      robot.follow(c);
      return c;
    };
    for (int n = 0; n < 4000; ++n) ASSERT_EQ(tick(false).faults, 0u) << n;
    ASSERT_GT(controller.last().twist.vx, 0.2);
    const std::uint32_t named = stuck ? forceguide::kFaultSteerTorqueStuck : forceguide::kFaultSteerTorqueResidual;
    const double allowed = 0.1;
    double found = -1.0;
    for (int n = 0; n < 2000; ++n) {
      const Command& c = tick(true);
      if (found < 0.0 && (c.faults & named)) {
        found = n * kDt;
        EXPECT_EQ(c.twist.vx, 0.0);  // a safe stop
      }
    }
    ASSERT_GE(found, 0.0) << stuck;
    EXPECT_LE(found, allowed) << stuck;
    EXPECT_EQ(controller.last().twist.vx, 0.0) << stuck;
    EXPECT_NE(controller.last().faults & named, 0u) << stuck;  // stays stopped while it lies
    for (int n = 0; n < 6000; ++n) tick(false);
    EXPECT_EQ(controller.last().faults, 0u) << stuck;
    EXPECT_GT(controller.last().twist.vx, 0.2) << stuck;  // the push drives again
  }
}

// drive() with a twist that is not a number (the fuzzer found it echoed as the user twist): a
// safe stop named kFaultTwist, and the next good call drives normally.
TEST(ControllerRobustness, NonFiniteOpenLoopTwistIsAFault) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  const double inf = std::numeric_limits<double>::infinity();
  for (const Twist& bad : {Twist{0.1, inf, 0.0}, Twist{std::nan(""), 0.0, 0.0}, Twist{0.0, 0.0, -inf}}) {
    const Command& c = controller.drive(robot.sense({}, kDt), Mode::kRotation, bad, kDt);
    EXPECT_NE(c.faults & forceguide::kFaultTwist, 0u);
    EXPECT_EQ(c.twist.vx, 0.0);
    EXPECT_EQ(c.user_twist.vx, 0.0);
    EXPECT_EQ(c.user_twist.vy, 0.0);
    EXPECT_EQ(c.user_twist.wz, 0.0);
  }
  const Command& good = controller.drive(robot.sense({}, kDt), Mode::kRotation, {0.0, 0.0, 0.2}, kDt);
  EXPECT_EQ(good.faults & forceguide::kFaultTwist, 0u);
}
