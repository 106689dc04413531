// Tests of SharedControl (annex B): which twist passes, with maps from scenes ray-cast by hand
// (scan_support.hpp). Expectations from the documented behaviour: disabled, the user's twist
// passes untouched; enabled, a stale, missing or rejected scan stops forward motion; backward
// and in-place rotation (toward what the laser cannot see) are held to unseen_speed and
// unseen_yaw_rate; a motion toward an obstacle is scaled down by its time to collision T (the
// planner's time_free along it, itself checked against a brute force in test_local_planner.cpp)
// to T / time_to_collision of itself, so that at the scaled twist (the same path, slower) the
// brute-force footprint stays clear of every blocking cell for at least time_to_collision.
#include <gtest/gtest.h>

#include "scan_support.hpp"
#include "test_support.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/shared_control.hpp"

namespace {

using forceguide::LocalPlannerParams;
using forceguide::Mode;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::PushGoal;
using forceguide::ScanView;
using forceguide::SharedControl;
using forceguide::SharedControlOutput;
using forceguide::SharedControlParams;
using forceguide::Twist;
using forceguide::testing::blocking_cells;
using forceguide::testing::footprint_gap;
using forceguide::testing::ranges_of;
using forceguide::testing::ScanGeometry;
using forceguide::testing::Scene;
using forceguide::testing::twist_pose;
using forceguide::testing::view_of;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.01;
const double kInf = std::numeric_limits<double>::infinity();

SharedControlParams enabled() {
  SharedControlParams p;
  p.enabled = true;
  return p;
}

SharedControl make(const SharedControlParams& p) { return SharedControl(forceguide::azimut3_geometry(), OccupancyMapParams{}, LocalPlannerParams{}, p); }

void scan(OccupancyMap& map, const Scene& scene, double time) {
  const std::vector<double> r = ranges_of(scene, map.params());
  ASSERT_TRUE(map.update(view_of(r), time).accepted);
}

OccupancyMap free_space() {
  OccupancyMap map(OccupancyMapParams{});
  scan(map, Scene{}, 0.0);
  return map;
}

PushGoal straight_goal() {
  PushGoal g;
  g.rho = 1.5;
  g.point = {1.5, 0.0};
  g.arc_length = 1.5;
  return g;
}

bool has(const SharedControlOutput& out, std::uint32_t flag) { return (out.flags & flag) != 0; }

// Brute force: the footprint moving at constant `twist` stays clear (positive gap) of every
// blocking cell for t in [0, until], sampled every 0.01 s.
bool clear_along(const OccupancyMap& map, const Twist& twist, double until) {
  const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
  for (int k = 0; k * 0.01 <= until + 1e-9; ++k) {
    const forceguide::testing::Pose p = twist_pose(twist, k * 0.01);
    if (footprint_gap(map, blocking, p, 0.32, 0.32, 0.05) <= 0.0) return false;
  }
  return true;
}

}  // namespace

// Disabled (no laser on the platform): the user's twist passes exactly, in every mode, whatever
// the map and the scan's age, with no flag.
TEST(SharedControl, DisabledPassesUserTwistUnchanged) {
  SharedControl sc = make(SharedControlParams{});
  OccupancyMap rejected(OccupancyMapParams{});
  ASSERT_FALSE(rejected.update(ScanView{}, 0.0).accepted);
  const OccupancyMap open_map = free_space();
  for (const OccupancyMap* map : {static_cast<const OccupancyMap*>(&rejected), &open_map})
    for (Mode mode : {Mode::kForward, Mode::kLateral, Mode::kRotation})
      for (const Twist& user : {Twist{0.4, 0.0, 0.2}, Twist{-0.5, 0.0, 0.0}, Twist{0.0, 0.3, 0.0}, Twist{0.0, 0.0, 0.9}})
        for (double age : {0.0, 0.6, kInf}) {
          const SharedControlOutput& out = sc.step(mode, user, straight_goal(), *map, age, kDt);
          EXPECT_EQ(out.twist.vx, user.vx);
          EXPECT_EQ(out.twist.vy, user.vy);
          EXPECT_EQ(out.twist.wz, user.wz);
          EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
        }
}

// A scan older than scan_timeout (0.6 s > 0.5 s), even of free space: no forward push, lateral
// push or rotation moves the platform; only a retreat at most unseen_speed remains. With a
// fresh scan again the push moves it.
TEST(SharedControl, StaleScanStopsForwardMotion) {
  const SharedControlParams p = enabled();
  SharedControl sc = make(p);
  const OccupancyMap map = free_space();
  const PushGoal goal = straight_goal();
  for (int k = 0; k < 20; ++k) sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt);
  ASSERT_GT(sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt).twist.vx, 0.3);
  struct Case {
    Mode mode;
    Twist user;
  };
  for (const Case& c : {Case{Mode::kForward, {0.4, 0.0, 0.1}}, Case{Mode::kLateral, {0.0, 0.3, 0.0}},
                        Case{Mode::kRotation, {0.0, 0.0, 0.3}}}) {
    const SharedControlOutput& out = sc.step(c.mode, c.user, goal, map, 0.6, kDt);
    EXPECT_LE(out.twist.vx, 0.0);
    EXPECT_EQ(out.twist.vy, 0.0);
    EXPECT_EQ(out.twist.wz, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedStaleScan));
    EXPECT_TRUE(has(out, forceguide::kSharedLimited));
  }
  const SharedControlOutput& back = sc.step(Mode::kForward, {-0.4, 0.0, 0.0}, goal, map, 0.6, kDt);
  EXPECT_LT(back.twist.vx, 0.0);
  EXPECT_GE(back.twist.vx, -p.unseen_speed);
  EXPECT_TRUE(has(back, forceguide::kSharedStaleScan));
  const SharedControlOutput& fresh = sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt);
  EXPECT_GT(fresh.twist.vx, 0.0);
  EXPECT_FALSE(has(fresh, forceguide::kSharedStaleScan));
}

// No scan yet (scan_age infinite, or not a number): the same stop as a stale scan.
TEST(SharedControl, NoScanYetStopsForwardMotion) {
  for (double age : {kInf, std::numeric_limits<double>::quiet_NaN()}) {
    SharedControl sc = make(enabled());
    const OccupancyMap map = free_space();
    const SharedControlOutput& out = sc.step(Mode::kForward, {0.4, 0.0, 0.2}, straight_goal(), map, age, kDt);
    EXPECT_EQ(out.twist.vx, 0.0) << "scan_age " << age;
    EXPECT_EQ(out.twist.wz, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedStaleScan));
    const SharedControlOutput& spin = sc.step(Mode::kRotation, {0.0, 0.0, 0.3}, straight_goal(), map, age, kDt);
    EXPECT_EQ(spin.twist.wz, 0.0);
  }
}

// The last scan rejected (so every unknown cell blocks), although an accepted one is recent:
// moving forward, the platform is stopped, flagged blocked, at the next re-plan (the plan is
// held for planner_period, 5 ticks here) and stays stopped; from rest it does not start, and
// it does not rotate in place either.
TEST(SharedControl, RejectedScanStopsForwardMotion) {
  const SharedControlParams p = enabled();
  const PushGoal goal = straight_goal();
  OccupancyMap map = free_space();
  SharedControl moving = make(p);
  for (int k = 0; k < 20; ++k) moving.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt);
  ASSERT_GT(moving.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt).twist.vx, 0.3);
  ASSERT_FALSE(map.update(ScanView{}, 0.2).accepted);
  const int held = static_cast<int>(std::ceil(p.planner_period / kDt - 1e-9));
  bool blocked = false;
  for (int k = 1; k <= 4 * held; ++k) {
    const SharedControlOutput& out = moving.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.05, kDt);
    if (k >= held) {
      EXPECT_LE(out.twist.vx, 0.0) << "tick " << k;
      EXPECT_EQ(out.twist.wz, 0.0) << "tick " << k;
    }
    if (k == held) blocked = has(out, forceguide::kSharedBlocked);
  }
  EXPECT_TRUE(blocked);
  SharedControl rest = make(p);
  for (int k = 0; k < 4 * held; ++k)
    EXPECT_LE(rest.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.05, kDt).twist.vx, 0.0);
  const SharedControlOutput& spin = rest.step(Mode::kRotation, {0.0, 0.0, 0.3}, goal, map, 0.05, kDt);
  EXPECT_EQ(spin.twist.wz, 0.0);
  EXPECT_TRUE(has(spin, forceguide::kSharedBlocked));
}

// BUG (reported, not fixed): after a rejected scan the plan made on the previous map is still
// held for up to planner_period, so forward motion goes on instead of stopping at once.
TEST(SharedControl, DISABLED_RejectedScanStopsForwardMotionAtOnce) {
  const PushGoal goal = straight_goal();
  OccupancyMap map = free_space();
  SharedControl sc = make(enabled());
  for (int k = 0; k < 21; ++k) sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt);
  ASSERT_FALSE(map.update(ScanView{}, 0.2).accepted);
  const SharedControlOutput& out = sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.05, kDt);
  EXPECT_LE(out.twist.vx, 0.0);
}

// BUG (reported, not fixed): when every arc with v > 0 collides at once (a rejected scan, an
// obstacle within the margin), a forward push from rest gives a stop without kSharedBlocked:
// the v = 0 arc is "admissible" and Plan.limited is only set when v > 0.
TEST(SharedControl, DISABLED_StoppedFromRestByObstacleIsFlaggedBlocked) {
  const PushGoal goal = straight_goal();
  OccupancyMap rejected(OccupancyMapParams{});
  ASSERT_FALSE(rejected.update(ScanView{}, 0.0).accepted);
  OccupancyMap wall(OccupancyMapParams{});
  Scene scene;
  scene.segments.push_back({{0.45, -5.0}, {0.45, 5.0}});  // 0.13 m ahead of the front
  scan(wall, scene, 0.0);
  for (const OccupancyMap* map : {static_cast<const OccupancyMap*>(&rejected), static_cast<const OccupancyMap*>(&wall)}) {
    SCOPED_TRACE(map == &rejected ? "rejected scan" : "wall");
    SharedControl sc = make(enabled());
    const SharedControlOutput& out = sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, *map, 0.05, kDt);
    EXPECT_EQ(out.twist.vx, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedBlocked)) << "flags " << out.flags;
  }
}

// In free space a forward push is the planner's twist, ramping up within the dynamic window
// (at most accel * window_time = 0.25 m/s from rest) to the push itself.
TEST(SharedControl, FreeSpaceForwardFollowsThePush) {
  SharedControl sc = make(enabled());
  const OccupancyMap map = free_space();
  const Twist user{0.4, 0.0, 0.0};
  const SharedControlOutput& first = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_GT(first.twist.vx, 0.0);
  EXPECT_LE(first.twist.vx, 0.25 + 1e-12);
  EXPECT_TRUE(has(first, forceguide::kSharedPlanner));
  for (int k = 0; k < 50; ++k) sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(out.twist.vx, user.vx, 1e-9);
  EXPECT_NEAR(out.twist.wz, 0.0, 1e-12);
  EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedPlanner));
}

// Toward unseen space, in free space: backward at most unseen_speed (turning at most
// unseen_speed / min_turn_radius), rotation in place at most unseen_yaw_rate, flagged limited;
// within those limits the twist passes.
TEST(SharedControl, BackwardAndRotationHeldToUnseenSpeeds) {
  const SharedControlParams p = enabled();
  SharedControl sc = make(p);
  const OccupancyMap map = free_space();
  const SharedControlOutput& back = sc.step(Mode::kForward, {-0.4, 0.0, 0.5}, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(back.twist.vx, -p.unseen_speed, 1e-12);
  EXPECT_NEAR(back.twist.wz, p.unseen_speed / LocalPlannerParams{}.min_turn_radius, 1e-12);
  EXPECT_TRUE(has(back, forceguide::kSharedLimited));
  const SharedControlOutput& spin = sc.step(Mode::kRotation, {0.0, 0.0, -1.0}, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(spin.twist.wz, -p.unseen_yaw_rate, 1e-12);
  EXPECT_TRUE(has(spin, forceguide::kSharedLimited));
  const SharedControlOutput& slow = sc.step(Mode::kForward, {-0.1, 0.0, 0.0}, straight_goal(), map, 0.1, kDt);
  EXPECT_EQ(slow.twist.vx, -0.1);
  EXPECT_EQ(slow.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
}

// Backing toward an obstacle the laser saw before the robot turned round (now behind it,
// outside the field of view, kept by the map's memory 0.28 m behind the rear): the retreat is
// scaled down, stays straight, and at the scaled twist the footprint stays clear for
// time_to_collision by the brute force. Without the obstacle the same retreat passes.
TEST(SharedControl, BackwardTowardRememberedObstacleIsScaledDown) {
  const LocalPlannerParams lp;
  const Twist user{-0.15, 0.0, 0.0};
  for (bool obstacle : {true, false}) {
    OccupancyMap map(OccupancyMapParams{});
    Scene scene;
    if (obstacle) scene.segments.push_back({{0.65, -0.3}, {0.65, 0.3}});
    scan(map, scene, 0.0);
    map.move({0.0, 0.0, kPi / 2.0}, 2.0);  // half a turn in place
    scan(map, Scene{}, 2.0);
    SharedControl sc = make(enabled());
    const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
    SCOPED_TRACE(obstacle ? "obstacle behind" : "nothing behind");
    if (!obstacle) {
      EXPECT_EQ(out.twist.vx, user.vx);
      EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
      continue;
    }
    const double scale = sc.planner().time_free(map, user) / lp.time_to_collision;
    ASSERT_GT(scale, 0.0);
    ASSERT_LT(scale, 1.0);
    EXPECT_NEAR(out.twist.vx, scale * user.vx, 1e-12);
    EXPECT_EQ(out.twist.wz, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedLimited));
    EXPECT_TRUE(clear_along(map, out.twist, lp.time_to_collision));
    EXPECT_FALSE(clear_along(map, user, lp.horizon));  // the push itself would touch it
  }
}

// Rotating in place toward a post by the front-left corner (0.58 m from P, 25 degrees ahead of
// the corner's bearing): the rotation is scaled down and keeps its sense; the other way (the
// nearest corner 65 degrees away, beyond the horizon at unseen_yaw_rate) it passes.
TEST(SharedControl, RotationTowardObstacleIsScaledDown) {
  const SharedControlParams p = enabled();
  const LocalPlannerParams lp;
  OccupancyMap map(OccupancyMapParams{});
  Scene scene;
  scene.circles.push_back({{0.2, 0.6}, 0.05});
  scan(map, scene, 0.0);
  SharedControl sc = make(p);
  const SharedControlOutput& toward = sc.step(Mode::kRotation, {0.0, 0.0, p.unseen_yaw_rate}, straight_goal(), map, 0.1, kDt);
  const double scale = sc.planner().time_free(map, Twist{0.0, 0.0, p.unseen_yaw_rate}) / lp.time_to_collision;
  ASSERT_GT(scale, 0.0);
  ASSERT_LT(scale, 1.0);
  EXPECT_NEAR(toward.twist.wz, scale * p.unseen_yaw_rate, 1e-12);
  EXPECT_EQ(toward.twist.vx, 0.0);
  EXPECT_TRUE(has(toward, forceguide::kSharedLimited));
  EXPECT_TRUE(clear_along(map, toward.twist, lp.time_to_collision));
  const SharedControlOutput& away = sc.step(Mode::kRotation, {0.0, 0.0, -p.unseen_yaw_rate}, straight_goal(), map, 0.1, kDt);
  EXPECT_EQ(away.twist.wz, -p.unseen_yaw_rate);
  EXPECT_EQ(away.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
}

// Each invalid parameter is rejected at construction naming the field.
TEST(SharedControl, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      SharedControlParams p;
      change(p);
      SharedControl sc(forceguide::azimut3_geometry(), OccupancyMapParams{}, LocalPlannerParams{}, p);
    };
  };
  expect_invalid(with([](SharedControlParams& p) { p.scan_timeout = 0.0; }), "scan_timeout");
  expect_invalid(with([](SharedControlParams& p) { p.planner_period = -1.0; }), "planner_period");
  expect_invalid(with([](SharedControlParams& p) { p.unseen_speed = -0.1; }), "unseen_speed");
}
