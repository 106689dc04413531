// Tests of the virtual mass-damper (thesis section 4.5.3, eqs. 4.18-4.19). For a constant force
// F from rest, M dv/dt + D v = F has the closed form v(t) = F/D (1 - exp(-D t / M)), and
// v(t) = F t / M when D = 0; the rotation is the same with J, D_r and the torque. Under a
// zero-order hold those are exact at every sample, whatever dt.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "forceguide/motion_assistance.hpp"

namespace {

using forceguide::Mode;
using forceguide::MotionAssistance;
using forceguide::MotionAssistanceParams;
using forceguide::MotionAssistanceState;
using forceguide::Twist;
using forceguide::Wrench;

// Thesis table 4.2 values, limits raised where a test must stay unsaturated.
MotionAssistanceParams unsaturated() {
  MotionAssistanceParams p;  // M = 10 kg, D = 9 kg/s, J = 5 kg m^2, D_r = 30 kg m^2/s
  p.v_max = 100.0;
  p.w_max = 100.0;
  return p;
}

double closed_form(double F, double M, double D, double t) {
  return D == 0.0 ? F * t / M : F / D * (1.0 - std::exp(-D * t / M));
}

using forceguide::testing::expect_invalid;

}  // namespace

// The step response equals the closed form at every sample, for dt from 1 ms to 100 s (M/D is
// 1.1 s): an exact discretisation is stable and never overshoots F/D, however coarse dt is.
TEST(MotionAssistance, StepResponseMatchesClosedFormForAnyDt) {
  const MotionAssistanceParams p = unsaturated();
  const double F = 3.0, T = 1.2;
  for (double dt : {1e-3, 1e-2, 0.1, 0.5, 3.0, 10.0, 100.0}) {
    MotionAssistance m(p);
    const int n_steps = std::max(5, static_cast<int>(std::ceil(8.0 / dt)));
    for (int n = 1; n <= n_steps; ++n) {
      const Twist t = m.step(Mode::kForward, {F, 0.0, T}, dt);
      const double v = closed_form(F, p.m_ttf, p.d_ttf, n * dt);
      const double w = closed_form(T, p.j_rtf, p.d_rtf, n * dt);
      ASSERT_NEAR(t.vx, v, 1e-12 + 1e-10 * v) << "dt " << dt << " n " << n;
      ASSERT_NEAR(t.wz, w, 1e-12 + 1e-10 * w) << "dt " << dt << " n " << n;
      ASSERT_LE(t.vx, F / p.d_ttf * (1.0 + 1e-12));  // no overshoot
      ASSERT_LE(t.wz, T / p.d_rtf * (1.0 + 1e-12));
      EXPECT_DOUBLE_EQ(m.speed(), t.vx);
      EXPECT_DOUBLE_EQ(m.yaw_rate(), t.wz);
    }
  }
}

// The free function is the same exact step: from x0, x(dt) = u/d + (x0 - u/d) exp(-d dt/m).
TEST(MotionAssistance, FirstOrderStepClosedForm) {
  EXPECT_NEAR(forceguide::first_order_step(0.7, 2.0, 4.0, 3.0, 0.25),
              2.0 / 3.0 + (0.7 - 2.0 / 3.0) * std::exp(-3.0 * 0.25 / 4.0), 1e-15);
  EXPECT_NEAR(forceguide::first_order_step(-1.0, 0.0, 2.0, 1.0, 1.0), -std::exp(-0.5), 1e-15);
  EXPECT_NEAR(forceguide::first_order_step(0.5, 2.0, 4.0, 0.0, 3.0), 0.5 + 2.0 * 3.0 / 4.0, 1e-15);
  // Tiny damping: continuous with the pure-mass limit (no 0/0 blow-up).
  EXPECT_NEAR(forceguide::first_order_step(0.0, 1.0, 10.0, 1e-15, 1.0), 0.1, 1e-12);
}

// With vanishing damping the platform is a pure mass: v = F t / M, w = T t / J (no damping at
// all is invalid: a push would never stop).
TEST(MotionAssistance, VanishingDampingIsPureMass) {
  MotionAssistanceParams p = unsaturated();
  p.d_ttf = 1e-15;
  p.d_rtf = 1e-15;
  MotionAssistance m(p);
  const double F = 1.0, T = 0.3, dt = 0.01;
  for (int n = 1; n <= 200; ++n) {
    const Twist t = m.step(Mode::kForward, {F, 0.0, T}, dt);
    ASSERT_NEAR(t.vx, F * n * dt / p.m_ttf, 1e-12);
    ASSERT_NEAR(t.wz, T * n * dt / p.j_rtf, 1e-12);
  }
}

// A long strong push saturates at v_max (and w_max) without winding up: the moment the push
// stops, the speed decays from v_max along the free response v_max exp(-D t / M).
TEST(MotionAssistance, SaturationWithoutWindUp) {
  const MotionAssistanceParams p;  // v_max = 0.5 m/s, w_max = 1 rad/s
  MotionAssistance m(p);
  const double dt = 0.01;
  Twist t;
  for (int n = 0; n < 2000; ++n) t = m.step(Mode::kForward, {20.0, 0.0, 50.0}, dt);  // F/D = 2.2 m/s
  EXPECT_DOUBLE_EQ(t.vx, p.v_max);
  EXPECT_DOUBLE_EQ(t.wz, p.w_max);
  EXPECT_TRUE(m.saturated());
  for (int n = 1; n <= 50; ++n) {
    t = m.step(Mode::kForward, {}, dt);
    ASSERT_NEAR(t.vx, p.v_max * std::exp(-p.d_ttf * n * dt / p.m_ttf), 1e-12) << n;
    ASSERT_NEAR(t.wz, p.w_max * std::exp(-p.d_rtf * n * dt / p.j_rtf), 1e-12) << n;
    EXPECT_FALSE(m.saturated());
  }
}

// Saturation is symmetric: pulling backwards saturates at -v_max, turning clockwise at -w_max.
TEST(MotionAssistance, SaturationBackwards) {
  const MotionAssistanceParams p;
  MotionAssistance m(p);
  Twist t;
  for (int n = 0; n < 500; ++n) t = m.step(Mode::kForward, {-30.0, 0.0, -60.0}, 0.02);
  EXPECT_DOUBLE_EQ(t.vx, -p.v_max);
  EXPECT_DOUBLE_EQ(t.wz, -p.w_max);
  t = m.step(Mode::kForward, {}, 0.02);
  EXPECT_GT(t.vx, -p.v_max);  // decays at once
  EXPECT_LT(t.vx, 0.0);
}

// Below the limits the response is not flagged as saturated.
TEST(MotionAssistance, NotSaturatedBelowLimits) {
  MotionAssistance m(MotionAssistanceParams{});
  for (int n = 0; n < 1000; ++n) m.step(Mode::kForward, {3.0, 0.0, 10.0}, 0.01);  // 0.33 m/s, 0.33 rad/s
  EXPECT_FALSE(m.saturated());
}

// The mode picks the axis (thesis 4.5.3): Mode 1 vx from fx, Mode 2 vy from fy, Mode 3 neither;
// the rotation from tz in every mode (the Supervisor bounds it afterwards).
TEST(MotionAssistance, ModeSelectsTheAxis) {
  const MotionAssistanceParams p = unsaturated();
  const Wrench w{4.0, -2.0, 0.6};
  const double dt = 0.3;
  const double v_x = closed_form(4.0, p.m_ttf, p.d_ttf, dt);
  const double v_y = closed_form(-2.0, p.m_ttf, p.d_ttf, dt);
  const double w_z = closed_form(0.6, p.j_rtf, p.d_rtf, dt);
  {
    MotionAssistance m(p);
    const Twist t = m.step(Mode::kForward, w, dt);
    EXPECT_NEAR(t.vx, v_x, 1e-12);
    EXPECT_EQ(t.vy, 0.0);
    EXPECT_NEAR(t.wz, w_z, 1e-12);
  }
  {
    MotionAssistance m(p);
    const Twist t = m.step(Mode::kLateral, w, dt);
    EXPECT_EQ(t.vx, 0.0);
    EXPECT_NEAR(t.vy, v_y, 1e-12);
    EXPECT_NEAR(t.wz, w_z, 1e-12);
  }
  {
    MotionAssistance m(p);
    const Twist t = m.step(Mode::kRotation, w, dt);
    EXPECT_EQ(t.vx, 0.0);
    EXPECT_EQ(t.vy, 0.0);
    EXPECT_NEAR(t.wz, w_z, 1e-12);
  }
}

// A heavier virtual mass responds more slowly to the same push, to the same final speed F/D.
TEST(MotionAssistance, HigherMassIsSlower) {
  MotionAssistanceParams light = unsaturated(), heavy = unsaturated();
  heavy.m_ttf = 2.0 * light.m_ttf;
  MotionAssistance a(light), b(heavy);
  double va = 0, vb = 0;
  for (int n = 0; n < 100; ++n) {  // 1 s
    va = a.step(Mode::kForward, {3.0, 0, 0}, 0.01).vx;
    vb = b.step(Mode::kForward, {3.0, 0, 0}, 0.01).vx;
    ASSERT_LT(vb, va);
  }
  EXPECT_GT(vb, 0.0);
  for (int n = 0; n < 5000; ++n) {  // 50 s more: both at F/D
    va = a.step(Mode::kForward, {3.0, 0, 0}, 0.01).vx;
    vb = b.step(Mode::kForward, {3.0, 0, 0}, 0.01).vx;
  }
  EXPECT_NEAR(va, 3.0 / light.d_ttf, 1e-9);
  EXPECT_NEAR(vb, 3.0 / heavy.d_ttf, 1e-9);
}

// reset() returns to rest: the next step is the first step of the closed form again.
TEST(MotionAssistance, Reset) {
  const MotionAssistanceParams p = unsaturated();
  MotionAssistance m(p);
  for (int n = 0; n < 100; ++n) m.step(Mode::kForward, {5.0, 0, 1.0}, 0.01);
  m.reset();
  EXPECT_EQ(m.speed(), 0.0);
  EXPECT_EQ(m.yaw_rate(), 0.0);
  EXPECT_FALSE(m.saturated());
  EXPECT_NEAR(m.step(Mode::kForward, {5.0, 0, 0}, 0.01).vx, closed_form(5.0, p.m_ttf, p.d_ttf, 0.01), 1e-15);
}

// Each invalid parameter is rejected, and the message names it (zero damping is allowed).
// propose() leaves the state as it was until commit(): a proposal not committed (a tick whose
// motion was held back) is no step at all; step() is propose() then commit(); a snapshot
// restored gives back the same future.
TEST(MotionAssistance, AProposalIsTheStateOnlyOnceCommitted) {
  const MotionAssistanceParams p;
  MotionAssistance a(p);
  const Wrench push{5.0, 0.0, 1.0};
  for (int n = 0; n < 100; ++n) a.step(Mode::kForward, push, 1e-3);
  const MotionAssistanceState before = a.state();
  const Twist proposed = a.propose(Mode::kForward, push, 1e-3);
  EXPECT_GT(proposed.vx, before.speed);
  EXPECT_EQ(a.state().speed, before.speed);
  EXPECT_EQ(a.state().yaw_rate, before.yaw_rate);
  a.commit();
  EXPECT_EQ(a.state().speed, proposed.vx);
  EXPECT_EQ(a.state().yaw_rate, proposed.wz);
  a.commit();  // nothing proposed since: nothing changes
  EXPECT_EQ(a.state().speed, proposed.vx);
  MotionAssistance b(p);
  b.restore(before);
  const Twist again = b.step(Mode::kForward, push, 1e-3);
  EXPECT_EQ(again.vx, proposed.vx);
  EXPECT_EQ(again.wz, proposed.wz);
}

TEST(MotionAssistance, InvalidParamsThrowNamingTheField) {
  auto with = [](auto change) {
    return [change] {
      MotionAssistanceParams p;
      change(p);
      MotionAssistance m(p);
    };
  };
  expect_invalid(with([](MotionAssistanceParams& p) { p.m_ttf = -10.0; }), "m_ttf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.m_ttf = 0.0; }), "m_ttf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.d_ttf = -1.0; }), "d_ttf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.j_rtf = 0.0; }), "j_rtf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.d_rtf = -30.0; }), "d_rtf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.v_max = 0.0; }), "v_max");
  expect_invalid(with([](MotionAssistanceParams& p) { p.w_max = std::nan(""); }), "w_max");
  expect_invalid(with([](MotionAssistanceParams& p) { p.d_ttf = 0.0; }), "d_ttf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.d_rtf = 0.0; }), "d_rtf");
  expect_invalid(with([](MotionAssistanceParams& p) { p.v_max = 1e300; }), "v_max");

}
