// Tests of SharedControl (annex B): which twist passes, with maps from scenes ray-cast by hand
// (scan_support.hpp). Expectations from the documented behaviour: disabled, the user's twist
// passes untouched; enabled, a stale, missing or rejected scan stops forward motion; a forward
// push in Mode 1 is the planner's twist (re-planned every planner_period and at every new scan,
// held in between but never faster than the user, the dynamic window built on the twist the
// wheels execute); backward and in-place rotation (toward what the laser cannot see) are held to
// unseen_speed and unseen_yaw_rate; a motion toward an obstacle is scaled down by its time to
// collision T (the planner's time_free along it, itself checked against a brute force in
// test_local_planner.cpp) to T / time_to_collision of itself, so that at the scaled twist (the
// same path, slower) the robot's real body stays clear of every blocking cell for at least
// time_to_collision. "Free space" is a scan of an empty scene by a laser that sees all round, so
// that every cell is known free (the default 270-degree laser leaves the rear unknown, which
// blocks).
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

using forceguide::LocalPlanner;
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
using forceguide::testing::body_gap;
using forceguide::testing::body_scene_gap;
using forceguide::testing::ranges_of;
using forceguide::testing::robot_body;
using forceguide::testing::RobotBody;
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

SharedControl make(const SharedControlParams& p) {
  return SharedControl(forceguide::azimut3_geometry(), OccupancyMapParams{}, LocalPlannerParams{}, p);
}

/// A laser that sees all round (361 beams from -180 to +180 degrees): every cell in view.
ScanGeometry all_round() {
  ScanGeometry g;
  g.angle_min = -kPi;
  g.count = 361;
  return g;
}

void scan(OccupancyMap& map, const Scene& scene, double time, const ScanGeometry& g = all_round()) {
  const std::vector<double> r = ranges_of(scene, map.params(), g);
  ASSERT_TRUE(map.update(view_of(r, g), time).accepted);
}

OccupancyMap free_space() {
  OccupancyMap map(OccupancyMapParams{});
  scan(map, Scene{}, 0.0);
  return map;
}

/// The goal rho ahead on the straight line, the path every 0.1 m to it. 2.5 m is PushIntent's
/// rho_max, where a firm push puts it (rho_g = C_rho_g F, 5 m per N).
PushGoal straight_goal(double rho = 2.5) {
  PushGoal g;
  g.rho = rho;
  g.point = {rho, 0.0};
  g.arc_length = rho;
  for (int i = 0; i * 0.1 <= rho + 1e-9; ++i) g.path[g.path_size++] = {0.1 * i, 0.0};
  return g;
}

bool has(const SharedControlOutput& out, std::uint32_t flag) { return (out.flags & flag) != 0; }

/// Brute force: the robot's real body (chassis rectangle and the wheels' swept discs) moving at
/// constant `twist` stays clear (positive gap) of every blocking cell for t in [0, until],
/// sampled every 0.01 s.
bool clear_along(const OccupancyMap& map, const Twist& twist, double until) {
  const LocalPlannerParams lp;
  const RobotBody body = robot_body(forceguide::azimut3_geometry(), lp.chassis_half_x, lp.chassis_half_y, lp.wheel_width);
  const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
  for (int k = 0; k * 0.01 <= until + 1e-9; ++k)
    if (body_gap(map, blocking, body, twist_pose(twist, k * 0.01), 0.05) <= 0.0) return false;
  return true;
}

/// The same against the scene's obstacles themselves (the map measures to their returns).
bool clear_of_scene(const Scene& scene, const Twist& twist, double until) {
  const LocalPlannerParams lp;
  const RobotBody body = robot_body(forceguide::azimut3_geometry(), lp.chassis_half_x, lp.chassis_half_y, lp.wheel_width);
  for (int k = 0; k * 0.01 <= until + 1e-9; ++k)
    if (body_scene_gap(scene, body, twist_pose(twist, k * 0.01)) <= 0.0) return false;
  return true;
}

/// Brings sc to cruise at `user` in free space (the dynamic window opens accel * window_time per
/// re-plan, so a few planner periods).
void cruise(SharedControl& sc, const Twist& user, const PushGoal& goal, const OccupancyMap& map) {
  for (int k = 0; k < 30; ++k) sc.step(Mode::kForward, user, goal, map, 0.1, kDt);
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
  cruise(sc, {0.4, 0.0, 0.0}, goal, map);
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

// The last scan rejected (every cell but the footprint's blocks), although an accepted one is
// recent: moving forward, the platform is stopped and flagged blocked at the very next tick (a
// new scan is re-planned at once, well within planner_period) and stays stopped; from rest it
// does not start; it does not rotate in place either.
TEST(SharedControl, RejectedScanStopsForwardMotionAtOnce) {
  const SharedControlParams p = enabled();
  const PushGoal goal = straight_goal();
  OccupancyMap map = free_space();
  SharedControl moving = make(p);
  cruise(moving, {0.4, 0.0, 0.0}, goal, map);
  ASSERT_GT(moving.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.1, kDt).twist.vx, 0.3);
  ASSERT_FALSE(map.update(ScanView{}, 0.2).accepted);
  const int held = static_cast<int>(std::ceil(p.planner_period / kDt - 1e-9));
  for (int k = 1; k <= 4 * held; ++k) {
    const SharedControlOutput& out = moving.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.05, kDt);
    EXPECT_LE(out.twist.vx, 0.0) << "tick " << k;
    EXPECT_EQ(out.twist.wz, 0.0) << "tick " << k;
    EXPECT_TRUE(has(out, forceguide::kSharedBlocked)) << "tick " << k;
  }
  SharedControl rest = make(p);
  for (int k = 0; k < 4 * held; ++k)
    EXPECT_LE(rest.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, map, 0.05, kDt).twist.vx, 0.0);
  const SharedControlOutput& spin = rest.step(Mode::kRotation, {0.0, 0.0, 0.3}, goal, map, 0.05, kDt);
  EXPECT_EQ(spin.twist.wz, 0.0);
  EXPECT_TRUE(has(spin, forceguide::kSharedBlocked));
}

// From rest, with no admissible shape (a rejected scan; a wall 0.13 m ahead of the wheels, so
// that every shape's first step overlaps its cell: see LocalPlanner.StopForcedByObstacles...),
// a forward push is a stop flagged blocked, the planner's answer (kSharedPlanner).
TEST(SharedControl, StoppedFromRestByObstacleIsFlaggedBlocked) {
  const PushGoal goal = straight_goal();
  OccupancyMap rejected(OccupancyMapParams{});
  ASSERT_FALSE(rejected.update(ScanView{}, 0.0).accepted);
  OccupancyMap wall(OccupancyMapParams{});
  Scene scene;
  scene.segments.push_back({{0.45, -5.0}, {0.45, 5.0}});
  scan(wall, scene, 0.0);
  for (const OccupancyMap* map : {static_cast<const OccupancyMap*>(&rejected), static_cast<const OccupancyMap*>(&wall)}) {
    SCOPED_TRACE(map == &rejected ? "rejected scan" : "wall");
    SharedControl sc = make(enabled());
    const SharedControlOutput& out = sc.step(Mode::kForward, {0.4, 0.0, 0.0}, goal, *map, 0.05, kDt);
    EXPECT_EQ(out.twist.vx, 0.0);
    EXPECT_EQ(out.twist.wz, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedBlocked)) << "flags " << out.flags;
    EXPECT_TRUE(has(out, forceguide::kSharedPlanner)) << "flags " << out.flags;
    // the stop is below the user's twist: limited too, as the plan says (both were clear once)
    EXPECT_TRUE(has(out, forceguide::kSharedLimited)) << "flags " << out.flags;
    EXPECT_FALSE(out.plan.found);
    EXPECT_TRUE(out.plan.limited);
  }
}

// In free space a forward push is the planner's twist (flag kSharedPlanner only), ramping up
// within the dynamic window: from rest the first command is the window's top, accel
// window_time (0.25 m/s, below the 0.4 m/s push: flagged limited), then the push itself,
// straight.
TEST(SharedControl, FreeSpaceForwardFollowsThePush) {
  const LocalPlannerParams lp;
  SharedControl sc = make(enabled());
  const OccupancyMap map = free_space();
  const Twist user{0.4, 0.0, 0.0};
  const SharedControlOutput& first = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(first.twist.vx, lp.accel * lp.window_time, 1e-12);
  EXPECT_EQ(first.twist.wz, 0.0);
  EXPECT_TRUE(has(first, forceguide::kSharedPlanner));
  EXPECT_TRUE(has(first, forceguide::kSharedLimited));
  cruise(sc, user, straight_goal(), map);
  const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_EQ(out.twist.vx, user.vx);
  EXPECT_EQ(out.twist.vy, 0.0);
  EXPECT_EQ(out.twist.wz, 0.0);
  EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedPlanner));
}

// (Once a bug, see LocalPlanner.FreeSpacePassesAGentlePush: a straight gentle push was answered with wz != 0.)
TEST(SharedControl, FreeSpaceForwardFollowsAGentlePush) {
  SharedControl sc = make(enabled());
  const OccupancyMap map = free_space();
  const Twist user{0.4, 0.0, 0.0};
  cruise(sc, user, straight_goal(1.5), map);
  const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(1.5), map, 0.1, kDt);
  EXPECT_EQ(out.twist.vx, user.vx);
  EXPECT_EQ(out.twist.wz, 0.0);
  EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedPlanner));
}

// The plan is held between re-plans and refreshed at once by a new scan. From rest in free
// space the first plan is the dynamic window's top (0.25 m/s); the next tick (0.01 s, within
// planner_period) holds it although a new plan, built on 0.25 m/s, would allow the whole push;
// a user slowing to 0.1 m/s is followed at once (the held plan capped by the user). Then a new
// scan showing a wall 0.13 m ahead of the wheels stops the platform at the very next tick,
// flagged blocked.
TEST(SharedControl, HoldsThePlanAndReplansOnANewScan) {
  const LocalPlannerParams lp;
  const SharedControlParams p = enabled();
  ASSERT_GT(p.planner_period, 2.0 * kDt);
  SharedControl sc = make(p);
  OccupancyMap map = free_space();
  const Twist user{0.4, 0.0, 0.0};
  const SharedControlOutput& first = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  ASSERT_NEAR(first.twist.vx, lp.accel * lp.window_time, 1e-12);
  const SharedControlOutput& held = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(held.twist.vx, lp.accel * lp.window_time, 1e-12);
  const SharedControlOutput& slower = sc.step(Mode::kForward, {0.1, 0.0, 0.0}, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(slower.twist.vx, 0.1, 1e-12);
  EXPECT_EQ(slower.twist.wz, 0.0);
  for (int k = 0; k < 10; ++k) sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt).twist.vx, user.vx, 1e-12);
  Scene wall;
  wall.segments.push_back({{0.45, -5.0}, {0.45, 5.0}});
  scan(map, wall, 0.1);
  const SharedControlOutput& after = sc.step(Mode::kForward, user, straight_goal(), map, 0.0, kDt);
  EXPECT_EQ(after.twist.vx, 0.0);
  EXPECT_TRUE(has(after, forceguide::kSharedBlocked));
}

// executed() feeds the twist the wheels actually execute into the next plan's dynamic window:
// cruising at 0.4 m/s, the wheels report 0.05 m/s (they lag, or slipped); at the next re-plan
// the command is at most 0.05 + accel window_time = 0.30 m/s, exactly that in free space, and
// not the 0.4 m/s that the previous command would allow.
TEST(SharedControl, ExecutedTwistSetsTheDynamicWindow) {
  const LocalPlannerParams lp;
  SharedControl sc = make(enabled());
  OccupancyMap map = free_space();
  const Twist user{0.4, 0.0, 0.0};
  cruise(sc, user, straight_goal(), map);
  ASSERT_EQ(sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt).twist.vx, user.vx);
  sc.executed({0.05, 0.0, 0.0});
  scan(map, Scene{}, 0.1);  // a new scan: re-planned at this tick
  const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(), map, 0.0, kDt);
  EXPECT_NEAR(out.twist.vx, 0.05 + lp.accel * lp.window_time, 1e-12);
  EXPECT_EQ(out.twist.wz, 0.0);
  EXPECT_TRUE(has(out, forceguide::kSharedLimited));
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

// (Once a bug: with a 0.45 m initial disc the real body stood inside the margin of the unknown beyond it, and every rotation in place, lateral move and retreat was blocked at the first scan; the disc is 0.6 m.)
TEST(SharedControl, RotationInPlacePassesAfterTheFirstScanInTheOpen) {
  const SharedControlParams p = enabled();
  const LocalPlannerParams lp;
  OccupancyMap map(OccupancyMapParams{});
  scan(map, Scene{}, 0.0, ScanGeometry{});
  const forceguide::Geometry g = forceguide::azimut3_geometry();
  for (const forceguide::WheelGeometry& w : g.wheels)  // the body's reach from P, under the disc
    ASSERT_LT(std::hypot(w.axis.x, w.axis.y) + std::hypot(w.arm + 0.5 * lp.wheel_width, g.wheel_radius),
              map.params().initial_free_radius);
  ASSERT_TRUE(clear_along(map, {0.0, 0.0, 1.0}, 2.0 * kPi));  // turning in place it stays clear
  SharedControl sc = make(p);
  const SharedControlOutput& spin = sc.step(Mode::kRotation, {0.0, 0.0, -1.0}, straight_goal(), map, 0.1, kDt);
  EXPECT_NEAR(spin.twist.wz, -p.unseen_yaw_rate, 1e-12);
  EXPECT_FALSE(has(spin, forceguide::kSharedBlocked));
}

// Backing toward an obstacle the laser saw before the robot turned round (now behind it,
// outside the field of view, kept by the map's memory 0.23 m behind the wheels): the retreat is
// scaled down to T / time_to_collision of itself, stays straight, and at the scaled twist the
// real body stays clear for time_to_collision by the brute force, while at the push itself it
// would touch within the horizon. Without the obstacle the same retreat passes.
TEST(SharedControl, BackwardTowardRememberedObstacleIsScaledDown) {
  const LocalPlannerParams lp;
  const Twist user{-0.15, 0.0, 0.0};
  for (bool obstacle : {true, false}) {
    OccupancyMap map(OccupancyMapParams{});
    Scene scene;
    if (obstacle) scene.segments.push_back({{0.55, -0.3}, {0.55, 0.3}});
    scan(map, scene, 0.0, ScanGeometry{});  // the 270-degree laser: what is behind stays unseen
    map.move({0.0, 0.0, kPi / 2.0}, 2.0);   // half a turn in place
    scan(map, Scene{}, 2.0, ScanGeometry{});
    SharedControl sc = make(enabled());
    const SharedControlOutput& out = sc.step(Mode::kForward, user, straight_goal(), map, 0.1, kDt);
    SCOPED_TRACE(obstacle ? "obstacle behind" : "nothing behind");
    if (!obstacle) {
      EXPECT_EQ(out.twist.vx, user.vx);
      EXPECT_EQ(out.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
      continue;
    }
    LocalPlanner planner(forceguide::azimut3_geometry(), OccupancyMapParams{}, lp);
    const double scale = planner.time_free(map, user) / lp.time_to_collision;
    ASSERT_GT(scale, 0.0);
    ASSERT_LT(scale, 1.0);
    EXPECT_NEAR(out.twist.vx, scale * user.vx, 1e-12);
    EXPECT_EQ(out.twist.wz, 0.0);
    EXPECT_TRUE(has(out, forceguide::kSharedLimited));
    EXPECT_TRUE(clear_along(map, out.twist, lp.time_to_collision));
    EXPECT_FALSE(clear_along(map, user, lp.horizon));
  }
}

/// A post of radius 0.03 m at `distance` from P and `bearing_deg`, in a map that has seen it.
Scene post_seen(OccupancyMap& map, double distance, double bearing_deg) {
  Scene scene;
  const double bearing = bearing_deg * kPi / 180.0;
  scene.circles.push_back({{distance * std::cos(bearing), distance * std::sin(bearing)}, 0.03});
  scan(map, scene, 0.0);
  return scene;
}

/// Rotating the other way, at unseen_yaw_rate: it passes, and the body is clear along it.
void expect_away_passes(SharedControl& sc, const OccupancyMap& map, const Scene& scene) {
  const SharedControlParams& p = sc.params();
  const Twist away_push{0.0, 0.0, -p.unseen_yaw_rate};
  const SharedControlOutput& away = sc.step(Mode::kRotation, away_push, straight_goal(), map, 0.1, kDt);
  EXPECT_EQ(away.twist.wz, -p.unseen_yaw_rate);
  EXPECT_EQ(away.flags, static_cast<std::uint32_t>(forceguide::kSharedNone));
  EXPECT_TRUE(clear_of_scene(scene, away_push, sc.planner().params().horizon));
}

// Rotating in place toward a post by the front-left wheel (0.45 m from P, 70 degrees: 0.08 m
// from its swept disc now, 0.03 m when the wheel's axis turns to the post, within the margin):
// the rotation is scaled down to T / time_to_collision of itself, keeps its sense, and at the
// scaled rate the real body stays clear for time_to_collision; the other way (the post then
// recedes from the front-left wheel, and the rear-left wheel does not reach it within the
// horizon at unseen_yaw_rate) it passes, and the body is clear along it.
TEST(SharedControl, RotationTowardObstacleIsScaledDown) {
  const SharedControlParams p = enabled();
  const LocalPlannerParams lp;
  OccupancyMap map(OccupancyMapParams{});
  const Scene scene = post_seen(map, 0.45, 70.0);
  SharedControl sc = make(p);
  const Twist toward_push{0.0, 0.0, p.unseen_yaw_rate};
  const SharedControlOutput& toward = sc.step(Mode::kRotation, toward_push, straight_goal(), map, 0.1, kDt);
  LocalPlanner planner(forceguide::azimut3_geometry(), OccupancyMapParams{}, lp);
  const double scale = planner.time_free(map, toward_push) / lp.time_to_collision;
  ASSERT_GT(scale, 0.0);
  ASSERT_LT(scale, 1.0);
  EXPECT_NEAR(toward.twist.wz, scale * p.unseen_yaw_rate, 1e-12);
  EXPECT_EQ(toward.twist.vx, 0.0);
  EXPECT_TRUE(has(toward, forceguide::kSharedLimited));
  EXPECT_TRUE(clear_of_scene(scene, toward.twist, lp.time_to_collision));
  expect_away_passes(sc, map, scene);
}

// Already within the margin of a post (0.437 m from P, 60 degrees: 0.04 m from the front-left
// wheel's swept disc, whose axis is at 45 degrees, 0.25 m; 0.021 m when the axis turns to the
// post; the margin is 0.05 m): rotating toward it is refused --
// inside the margin no motion brings the body closer, not even by a little at a time (it used
// to be allowed 2 cm at every plan: stop-and-go pushes crept 4 cm into the margin) -- and
// pushing again and again does not wear the refusal down; the other way passes.
TEST(SharedControl, InsideTheMarginNothingMovesCloser) {
  const SharedControlParams p = enabled();
  OccupancyMap map(OccupancyMapParams{});
  const Scene scene = post_seen(map, 0.437, 60.0);
  SharedControl sc = make(p);
  const Twist toward_push{0.0, 0.0, p.unseen_yaw_rate};
  for (int n = 0; n < 50; ++n) {
    const SharedControlOutput& toward = sc.step(Mode::kRotation, toward_push, straight_goal(), map, 0.1, kDt);
    ASSERT_EQ(toward.twist.wz, 0.0) << n;
    EXPECT_TRUE(has(toward, forceguide::kSharedBlocked)) << n;
  }
  expect_away_passes(sc, map, scene);
}

// Each invalid parameter is rejected at construction naming the field (validate()'s names).
TEST(SharedControl, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      SharedControlParams p;
      change(p);
      SharedControl sc(forceguide::azimut3_geometry(), OccupancyMapParams{}, LocalPlannerParams{}, p);
    };
  };
  expect_invalid(with([](SharedControlParams& p) { p.scan_timeout = 0.0; }), "SharedControlParams.scan_timeout");
  expect_invalid(with([](SharedControlParams& p) { p.planner_period = -1.0; }), "SharedControlParams.planner_period");
  expect_invalid(with([](SharedControlParams& p) { p.unseen_speed = -0.1; }), "SharedControlParams.unseen_speed");
  expect_invalid(with([](SharedControlParams& p) { p.unseen_yaw_rate = -0.1; }), "SharedControlParams.unseen_yaw_rate");
  expect_invalid(with([](SharedControlParams& p) { p.min_speed = -0.1; }), "SharedControlParams.min_speed");
  // The planner's own parameters are checked by the planner it builds.
  expect_invalid([] {
    LocalPlannerParams lp;
    lp.reach = 0.0;
    SharedControl sc(forceguide::azimut3_geometry(), OccupancyMapParams{}, lp, enabled());
  }, "LocalPlannerParams.reach");
}
