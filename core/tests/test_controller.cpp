// Tests of the Controller facade: the whole tick, closed around a quasi-static model of the
// platform written here. Each tick the "robot" reports:
//   - steering angles = the angles commanded on the previous tick (the wheels follow),
//   - wheel speeds    = the speeds commanded on the previous tick,
//   - steering torques from the statics of the user's push for those angles: ground rolling
//     forces f with F_app = -sum f_i u_i, T_app = -sum (B_i x f_i u_i)_z (minimum-norm solution),
//     tau_i = s_i a f_i, plus the inertial torque s_i C_acc phi_ddot_i of the wheels' own
//     acceleration (phi_ddot from the reported speeds).
// Expectations are physical: a forward push from rest ends in Mode 1 moving forward at the speed
// of the virtual mass-damper, v(t) = F/D (1 - exp(-D t / M)), capped at v_max.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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
using forceguide::WheelArray;
using forceguide::Wrench;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;  // 1 kHz, the rate the cutoff 0.05 is meant for
const WheelArray kTangent{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};  // Mode 3, by hand

Wrench wrench_of(const Geometry& g, const WheelArray& f, const WheelArray& beta) {
  return forceguide::testing::wrench_balanced_by(g, f, beta);
}

// Minimum-norm rolling forces balancing `push` at angles beta: f = M^T (M M^T + eps)^-1 w.
WheelArray rolling_forces(const Geometry& g, const WheelArray& beta, const Wrench& push) {
  double col[kNumWheels][3];
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(beta[i]), s = std::sin(beta[i]);
    const double off = g.wheels[i].arm_side * g.wheels[i].arm;
    const double bx = g.wheels[i].axis.x - off * s, by = g.wheels[i].axis.y + off * c;
    col[i][0] = -c;
    col[i][1] = -s;
    col[i][2] = -(bx * s - by * c);
  }
  double n[3][4] = {};  // augmented [M M^T + eps I | w]
  const double rhs[3] = {push.fx, push.fy, push.tz};
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b)
      for (std::size_t i = 0; i < kNumWheels; ++i) n[a][b] += col[i][a] * col[i][b];
    n[a][a] += 1e-13;
    n[a][3] = rhs[a];
  }
  for (int p = 0; p < 3; ++p) {  // Gauss-Jordan with partial pivoting
    int best = p;
    for (int r = p + 1; r < 3; ++r)
      if (std::abs(n[r][p]) > std::abs(n[best][p])) best = r;
    for (int k = 0; k < 4; ++k) std::swap(n[p][k], n[best][k]);
    for (int r = 0; r < 3; ++r) {
      if (r == p) continue;
      const double m = n[r][p] / n[p][p];
      for (int k = p; k < 4; ++k) n[r][k] -= m * n[p][k];
    }
  }
  WheelArray f{};
  for (std::size_t i = 0; i < kNumWheels; ++i)
    for (int a = 0; a < 3; ++a) f[i] += col[i][a] * n[a][3] / n[a][a];
  const Wrench check = wrench_of(g, f, beta);
  if (std::abs(check.fx - push.fx) + std::abs(check.fy - push.fy) + std::abs(check.tz - push.tz) > 1e-9)
    ADD_FAILURE() << "test model: push not balanced by rolling forces at these angles";
  return f;
}

// The quasi-static robot around the controller.
struct Robot {
  Geometry g;
  double c_acc;
  WheelArray steer;
  WheelArray speed{};           // the part of the wheel speed that moves the platform
  WheelArray previous_speed{};
  WheelArray coupling{};        // spin from steering: an offset contact rolls as it swings

  Robot(const ControllerParams& p, const WheelArray& initial_steer)
      : g(p.geometry), c_acc(p.estimator.c_acc), steer(initial_steer) {}

  Frame sense(const Wrench& push, double dt) const {
    Frame f;
    const WheelArray roll = rolling_forces(g, steer, push);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double accel = (speed[i] - previous_speed[i]) / dt;
      const double side = g.wheels[i].arm_side;
      f.steer_torque[i] = side * g.wheels[i].arm * roll[i] + side * c_acc * accel;
    }
    f.steer_angle = steer;
    for (std::size_t i = 0; i < kNumWheels; ++i) f.wheel_speed[i] = speed[i] + coupling[i];
    return f;
  }
  // The wheels reach their commanded speed within a tick unless it takes more than
  // accel_limit [rad/s^2] (a real platform cannot brake at 25 g).
  double accel_limit = std::numeric_limits<double>::infinity();
  void follow(const Command& c) {
    for (std::size_t i = 0; i < kNumWheels; ++i)  // contact velocity -arm_side*L_arm*beta_dot along u
      coupling[i] = -g.wheels[i].arm_side * g.wheels[i].arm *
                    std::remainder(c.wheels.steer_angle[i] - steer[i], 2.0 * 3.14159265358979323846) /
                    (kDt * g.wheel_radius);
    steer = c.wheels.steer_angle;
    previous_speed = speed;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double step = accel_limit * kDt;
      speed[i] = std::min(std::max(c.wheels.wheel_speed[i], speed[i] - step), speed[i] + step);
    }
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

// The test model itself: the tangent and parallel configurations reproduce the hand statics
// (forward push F: f_i = -F/(2 sqrt 2) on tangent wheels, -F/4 on parallel ones).
TEST(ControllerModel, HandStatics) {
  const Geometry g = forceguide::azimut3_geometry();
  const WheelArray ft = rolling_forces(g, kTangent, {3.0, 0.0, 0.0});
  const WheelArray fp = rolling_forces(g, {0, 0, 0, 0}, {3.0, 0.0, 0.0});
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    EXPECT_NEAR(ft[i], -3.0 / (2.0 * std::sqrt(2.0)), 1e-9);
    EXPECT_NEAR(fp[i], -3.0 / 4.0, 1e-9);
  }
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

// A forward push of 3 N held for 2 s from rest: the tangent wheels sense it (a distinct
// pattern), the FSM goes to Mode 1, the wheels turn to 0, and the platform moves forward at
// the mass-damper speed v(2 s) = F/D (1 - e^{-1.8}) = 0.278 m/s (the ~10 ms of filtering and
// re-orientation cost < 1%); held on, it approaches F/D = 0.333 m/s. No lateral motion, no turn.
TEST(Controller, ForwardPushFromRestEndsInMode1AtMassDamperSpeed) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  const Wrench push{3.0, 0.0, 0.0};
  const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
  bool saw_standstill = false;
  for (int n = 0; n < 2000; ++n) {
    const Command& c = robot.tick(controller, push);
    ASSERT_EQ(c.faults, 0u);
    if (n == 0) saw_standstill = (c.status & forceguide::kStatusStandstill) != 0;
  }
  EXPECT_TRUE(saw_standstill);
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kForward);
  const double ideal = mass_damper(push.fx, M, D, 2.0);
  EXPECT_GT(c.twist.vx, 0.97 * ideal);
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
  for (int n = 0; n < 8000; ++n) robot.tick(controller, push);  // 10 s in all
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

// A lateral push from rest goes to Mode 2: wheels along y, the platform moves along +y only.
TEST(Controller, LateralPushFromRestEndsInMode2) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  const Wrench push{0.0, 3.0, 0.0};
  for (int n = 0; n < 2000; ++n) robot.tick(controller, push);
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kLateral);
  const double ideal = mass_damper(push.fy, p.motion_assistance.m_ttf, p.motion_assistance.d_ttf, 2.0);
  EXPECT_GT(c.twist.vy, 0.97 * ideal);
  EXPECT_LT(c.twist.vy, 1.01 * ideal);
  EXPECT_EQ(c.twist.vx, 0.0);
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(std::cos(c.wheels.steer_angle[i]), 0.0, 1e-6);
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
  for (int n = 0; n < 2000; ++n) robot.tick(controller, {3.0, 0.0, 0.0});
  const double v0 = controller.last().twist.vx;
  ASSERT_GT(v0, 0.2);
  for (int n = 0; n < 1000; ++n) robot.tick(controller, {});
  const double decay = std::exp(-p.motion_assistance.d_ttf * 1.0 / p.motion_assistance.m_ttf);
  EXPECT_NEAR(controller.last().twist.vx, v0 * decay, 0.03 * v0 * decay);
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  for (int n = 0; n < 9000; ++n) robot.tick(controller, {});
  const Command& c = controller.last();
  EXPECT_EQ(c.mode, Mode::kRotation);
  EXPECT_EQ(c.twist.vx, 0.0);
  for (std::size_t i = 0; i < kNumWheels; ++i) EXPECT_NEAR(c.wheels.steer_angle[i], kTangent[i], 1e-12);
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
    for (double w : c.wheels.wheel_speed) EXPECT_EQ(w, 0.0);
  }
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  EXPECT_NE(controller.last().status & forceguide::kStatusAligning, 0u);
}

// A NaN torque: zero twist, stopped wheels, the fault flag. The filters are untouched, so the
// following good frames give exactly what a controller that never saw the bad frame gives.
// (At rest in Mode 3 with a sub-threshold push loading the filters, so the only state the fault
// resets, the virtual velocity, is zero up to round-off.)
TEST(Controller, NanTorqueFaultsAndLeavesNoTrace) {
  const ControllerParams p;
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
  for (double w : c.wheels.wheel_speed) EXPECT_EQ(w, 0.0);
  for (int n = 300; n < 600; ++n) {
    const Command& ca = a.step(good[n], kDt);
    const Command& cb = b.step(good[n], kDt);
    ASSERT_EQ(ca.faults, 0u);
    ASSERT_TRUE(std::isfinite(ca.estimate.wrench.fx));
    expect_same_command(ca, cb, "frame " + std::to_string(n), 1e-15);
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_NEAR(a.last().estimate.wrench.fx, 1.0 + 0.15 * std::sin(0.01 * 599), 0.02);  // still sensing
}

// A fault while moving: safe stop (zero twist, stopped wheels, virtual speed forgotten), then
// the next good frames are processed normally: no fault, finite, and the push moves it again
// from rest. The wheels brake at 1 m/s^2 (12.5 rad/s^2): their deceleration is compensated, so
// the restart does not lurch ahead of the mass-damper response from rest, F/D (1 - e^{-D t/M}),
// by more than 1 cm/s.
TEST(Controller, FaultWhileMovingStopsThenRecovers) {
  const ControllerParams p;
  Controller controller(p);
  Robot robot(p, kTangent);
  robot.accel_limit = 1.0 / p.geometry.wheel_radius;
  const Wrench push{3.0, 0.0, 0.0};
  for (int n = 0; n < 1500; ++n) robot.tick(controller, push);
  ASSERT_GT(controller.last().twist.vx, 0.2);
  Frame bad = robot.sense(push, kDt);
  bad.wheel_speed[0] = std::numeric_limits<double>::infinity();
  const Command& c = controller.step(bad, kDt);
  EXPECT_NE(c.faults & forceguide::kFaultWheelSpeed, 0u);
  EXPECT_EQ(c.twist.vx, 0.0);
  for (double w : c.wheels.wheel_speed) EXPECT_EQ(w, 0.0);
  EXPECT_EQ(controller.motion_assistance().speed(), 0.0);
  robot.follow(c);
  const double M = p.motion_assistance.m_ttf, D = p.motion_assistance.d_ttf;
  for (int n = 1; n <= 1000; ++n) {
    const Command& g = robot.tick(controller, push);
    ASSERT_EQ(g.faults, 0u) << n;
    ASSERT_TRUE(std::isfinite(g.twist.vx) && std::isfinite(g.estimate.wrench.fx)) << n;
    ASSERT_LE(g.twist.vx, mass_damper(push.fx, M, D, n * kDt) + 0.01) << "lurch at tick " << n;
  }
  EXPECT_EQ(controller.last().mode, Mode::kForward);
  EXPECT_GT(controller.last().twist.vx, 0.9 * mass_damper(push.fx, M, D, 1.0));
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
  expect_invalid(with([](ControllerParams& p) { p.mode_selector.c_tf = 0.0; }), "c_tf");
  expect_invalid(with([](ControllerParams& p) { p.push_intent.path_spacing = -0.1; }), "path_spacing");
  expect_invalid(with([](ControllerParams& p) { p.kinematics.icr_length_scale = 0.0; }), "icr_length_scale");
  expect_invalid(with([](ControllerParams& p) { p.supervisor.mode1_min_turn_radius = 0.0; }),
                 "mode1_min_turn_radius");
  expect_invalid(with([](ControllerParams& p) { p.options.standstill_speed = 0.0; }), "standstill_speed");
  expect_invalid(with([](ControllerParams& p) { p.options.standstill_yaw_rate = -1.0; }), "standstill_yaw_rate");
  expect_invalid(with([](ControllerParams& p) { p.options.steer_tolerance = 0.0; }), "steer_tolerance");
  expect_invalid(with([](ControllerParams& p) { p.options.steer_tolerance = 4.0; }), "steer_tolerance");
  ControllerParams p;
  EXPECT_NO_THROW(p.validate());
  p.options.steer_tolerance = -1.0;
  expect_invalid([&p] { p.validate(); }, "steer_tolerance");
}
