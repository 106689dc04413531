// Tests of the mode FSM (thesis section 4.5.2, fig. 4.7): Mode 3 at start; a force above C_tf
// selects Mode 1 (along x) or Mode 2 (along y); back to Mode 3 after C_in seconds without a
// perceived force or torque; every change only at standstill, since the wheels must stop to
// re-orient (section 4.4).
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "forceguide/mode_selector.hpp"

namespace {

using forceguide::Mode;
using forceguide::ModeSelector;
using forceguide::ModeSelectorParams;
using forceguide::Wrench;

// dt = 1/8 s is exact in binary, so elapsed times are exact multiples of it.
constexpr double kDt = 0.125;

ModeSelectorParams params() {
  ModeSelectorParams p;
  p.c_tf = 1.5;
  p.c_tt = 0.4;
  p.c_in = 2.0;
  return p;
}

using forceguide::testing::expect_invalid;

}  // namespace

// At initialisation the platform is in Mode 3 (fig. 4.7).
TEST(ModeSelector, StartsInMode3) {
  ModeSelector s(params());
  EXPECT_EQ(s.mode(), Mode::kRotation);
  EXPECT_EQ(s.inactive_time(), 0.0);
}

// A force above C_tf along x at standstill selects Mode 1; pulling backwards is along x too.
TEST(ModeSelector, ForceAlongXSelectsMode1) {
  for (double fx : {1.6, -1.6, 10.0}) {
    ModeSelector s(params());
    EXPECT_EQ(s.step({fx, 0.2, 0.0}, true, kDt), Mode::kForward) << fx;
    EXPECT_EQ(s.mode(), Mode::kForward);
  }
}

// A force above C_tf along y at standstill selects Mode 2.
TEST(ModeSelector, ForceAlongYSelectsMode2) {
  for (double fy : {1.6, -3.0}) {
    ModeSelector s(params());
    EXPECT_EQ(s.step({0.3, fy, 0.0}, true, kDt), Mode::kLateral) << fy;
  }
}

// A force below C_tf changes nothing, however long it lasts; a torque alone does not leave
// Mode 3 either (rotation is Mode 3's own motion).
TEST(ModeSelector, SubThresholdForceChangesNothing) {
  ModeSelector s(params());
  for (int n = 0; n < 100; ++n) {
    EXPECT_EQ(s.step({1.4, 0.0, 0.0}, true, kDt), Mode::kRotation);
    EXPECT_EQ(s.step({0.0, -1.4, 0.0}, true, kDt), Mode::kRotation);
    EXPECT_EQ(s.step({0.0, 0.0, 3.0}, true, kDt), Mode::kRotation);
  }
}

// Mode changes wait for standstill: a push above C_tf while the platform still moves leaves
// Mode 3 untouched; the same push once stopped selects Mode 1.
TEST(ModeSelector, NoChangeWhileMoving) {
  ModeSelector s(params());
  for (int n = 0; n < 20; ++n) EXPECT_EQ(s.step({5.0, 0.0, 0.0}, false, kDt), Mode::kRotation);
  EXPECT_EQ(s.step({5.0, 0.0, 0.0}, true, kDt), Mode::kForward);
}

// Back to Mode 3 after C_in seconds of inactivity at standstill, not before.
TEST(ModeSelector, ReturnsToMode3AfterCinOfInactivity) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  // 15 steps = 1.875 s < C_in = 2 s: still Mode 1.
  for (int n = 0; n < 15; ++n) EXPECT_EQ(s.step({}, true, kDt), Mode::kForward) << n;
  EXPECT_DOUBLE_EQ(s.inactive_time(), 15 * kDt);
  // Two more steps: 2.125 s > C_in: Mode 3.
  s.step({}, true, kDt);
  EXPECT_EQ(s.step({}, true, kDt), Mode::kRotation);
}

// The same from Mode 2.
TEST(ModeSelector, Mode2ReturnsToMode3) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({0.0, -3.0, 0.0}, true, kDt), Mode::kLateral);
  for (int n = 0; n < 15; ++n) EXPECT_EQ(s.step({}, true, kDt), Mode::kLateral);
  s.step({}, true, kDt);
  EXPECT_EQ(s.step({}, true, kDt), Mode::kRotation);
}

// Inactivity is "no force AND no torque": a perceived torque (above c_tt) or force keeps the
// counter at zero, so a user turning a Mode-1 platform is never dropped into Mode 3.
TEST(ModeSelector, PerceivedTorqueOrForceResetsInactivity) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  for (int n = 0; n < 12; ++n) s.step({}, true, kDt);     // 1.5 s inactive
  s.step({0.0, 0.0, 0.5}, true, kDt);                       // torque perceived
  EXPECT_EQ(s.inactive_time(), 0.0);
  for (int n = 0; n < 12; ++n) EXPECT_EQ(s.step({}, true, kDt), Mode::kForward);
  s.step({2.0, 0.0, 0.0}, true, kDt);                       // force perceived
  EXPECT_EQ(s.inactive_time(), 0.0);
  for (int n = 0; n < 12; ++n) EXPECT_EQ(s.step({}, true, kDt), Mode::kForward);
}

// Sub-threshold efforts are not "perceived": they do not hold the platform in Mode 1.
TEST(ModeSelector, SubThresholdEffortsCountAsInactivity) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  for (int n = 0; n < 17; ++n) s.step({1.0, 0.5, 0.3}, true, kDt);  // |F| = 1.12 < 1.5, |T| < 0.4
  EXPECT_EQ(s.mode(), Mode::kRotation);
}

// While moving the platform never leaves Mode 1, even after a long inactivity; once stopped
// (and inactive long enough) it returns to Mode 3.
TEST(ModeSelector, NoReturnWhileMoving) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  for (int n = 0; n < 80; ++n) EXPECT_EQ(s.step({}, false, kDt), Mode::kForward);  // 10 s coasting
  for (int n = 0; n < 17; ++n) s.step({}, true, kDt);
  EXPECT_EQ(s.mode(), Mode::kRotation);
}

// Fig. 4.7: Modes 1 and 2 are reached from Mode 3 only; a lateral push in Mode 1 does not jump
// to Mode 2 (it keeps the platform active instead).
TEST(ModeSelector, NoDirectSwitchBetweenMode1AndMode2) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  for (int n = 0; n < 40; ++n) EXPECT_EQ(s.step({0.0, 4.0, 0.0}, true, kDt), Mode::kForward);
}

// After returning to Mode 3, a new push in another direction selects the other mode.
TEST(ModeSelector, FullCycle) {
  ModeSelector s(params());
  ASSERT_EQ(s.step({3.0, 0.0, 0.0}, true, kDt), Mode::kForward);
  for (int n = 0; n < 17; ++n) s.step({}, true, kDt);
  ASSERT_EQ(s.mode(), Mode::kRotation);
  EXPECT_EQ(s.step({0.0, 2.0, 0.0}, true, kDt), Mode::kLateral);
}

// reset() restores Mode 3 and a zero counter.
TEST(ModeSelector, Reset) {
  ModeSelector s(params());
  s.step({0.0, 3.0, 0.0}, true, kDt);
  s.step({}, true, kDt);
  ASSERT_EQ(s.mode(), Mode::kLateral);
  s.reset();
  EXPECT_EQ(s.mode(), Mode::kRotation);
  EXPECT_EQ(s.inactive_time(), 0.0);
}

// c_dwell: from Mode 3 the force must stay above C_tf for c_dwell before its direction picks
// the mode (at 1 kHz: 80 ticks of 1 ms for the default 0.08 s); the direction is the force's
// over the whole dwell, neither the onset's nor the last tick's, and an interruption starts the
// dwell again.
TEST(ModeSelector, DwellBeforeLeavingMode3) {
  const double dt = 1.0 / 1024.0;  // exact in binary
  ModeSelectorParams p = params();
  p.c_dwell = 80.0 * dt;
  {
    ModeSelector s(p);
    // The onset looked lateral (the torques crossing the dead zone one by one), the rest of the
    // dwell is forward: Mode 1.
    for (int n = 1; n < 20; ++n) EXPECT_EQ(s.step({0.0, 3.0, 0.0}, true, dt), Mode::kRotation) << n;
    for (int n = 20; n < 80; ++n) EXPECT_EQ(s.step({3.0, 0.5, 0.0}, true, dt), Mode::kRotation) << n;
    EXPECT_EQ(s.step({3.0, 0.5, 0.0}, true, dt), Mode::kForward);
  }
  {
    // A forward push near C_tf whose estimate swings by +-0.8 N a tick in each component, the
    // last tick of the dwell pointing sideways (changed by design: that tick chose Mode 2; a
    // simulated person pushing a 5 m path forward then drove it sideways, 1.2 m off).
    ModeSelector s(p);
    for (int n = 1; n < 80; ++n) s.step({2.5 + (n % 2 ? 0.8 : -0.8), n % 2 ? -0.8 : 0.8, 0.0}, true, dt);
    EXPECT_EQ(s.step({1.4, -1.5, 0.0}, true, dt), Mode::kForward);
  }
  {
    ModeSelector s(p);
    for (int n = 0; n < 60; ++n) s.step({3.0, 0.0, 0.0}, true, dt);
    s.step({1.0, 0.0, 0.0}, true, dt);  // below C_tf once: the dwell restarts
    for (int n = 1; n < 80; ++n) EXPECT_EQ(s.step({3.0, 0.0, 0.0}, true, dt), Mode::kRotation) << n;
    EXPECT_EQ(s.step({3.0, 0.0, 0.0}, true, dt), Mode::kForward);
  }
  {
    // Pushed through the dwell while moving: the mode follows as soon as the platform stops.
    ModeSelector s(p);
    for (int n = 0; n < 200; ++n) EXPECT_EQ(s.step({0.0, -3.0, 0.0}, false, dt), Mode::kRotation);
    EXPECT_EQ(s.step({0.0, -3.0, 0.0}, true, dt), Mode::kLateral);
  }
  {
    // c_dwell = 0: the thesis's immediate choice.
    p.c_dwell = 0.0;
    ModeSelector s(p);
    EXPECT_EQ(s.step({0.0, 3.0, 0.0}, true, dt), Mode::kLateral);
  }
}

// Each invalid parameter is rejected, and the message names it.
TEST(ModeSelector, InvalidParamsThrowNamingTheField) {
  auto with = [](auto change) {
    return [change] {
      ModeSelectorParams p;
      change(p);
      ModeSelector s(p);
    };
  };
  expect_invalid(with([](ModeSelectorParams& p) { p.c_tf = 0.0; }), "c_tf");
  expect_invalid(with([](ModeSelectorParams& p) { p.c_tf = -1.5; }), "c_tf");
  expect_invalid(with([](ModeSelectorParams& p) { p.c_tt = -0.4; }), "c_tt");
  expect_invalid(with([](ModeSelectorParams& p) { p.c_in = 0.0; }), "c_in");
  expect_invalid(with([](ModeSelectorParams& p) { p.c_in = std::nan(""); }), "c_in");
  expect_invalid(with([](ModeSelectorParams& p) { p.c_dwell = -0.01; }), "c_dwell");
}
