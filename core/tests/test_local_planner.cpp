// Tests of the LocalPlanner (thesis section 4.5.5, eq. 4.22) against brute force written here
// (scan_support.hpp): maps from scenes ray-cast by hand, the footprint as the exact rectangle
// |u| <= 0.32, |v| <= 0.32 at each pose, measured against every blocking cell's square (the
// outside of the grid blocking too), poses along an arc (v, w) in closed form
// (v sin(wt)/w, v (1 - cos wt)/w, wt).
//
// What collides() may answer, from the documented bounds: the footprint "closer than the
// margin" to a blocking cell collides, except that clearance() may overstate a distance by up
// to res/sqrt(2) (the margin is there to cover it), so every pose whose rectangle is within
// margin - res/sqrt(2) = 0.009 m of a blocking cell (an overlap above all) must collide. It is
// conservative: its nine covering circles bulge out by at most 0.05 m, and clearance() may
// understate by res/sqrt(2) (interpolation) plus res/sqrt(2) (half a cell's diagonal), so a
// pose it reports is within margin + 0.05 + res sqrt(2) = 0.27 m of a blocking cell.
#include <gtest/gtest.h>

#include "scan_support.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"

namespace {

using forceguide::LocalPlanner;
using forceguide::LocalPlannerParams;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::Plan;
using forceguide::PushGoal;
using forceguide::ScanView;
using forceguide::Twist;
using forceguide::testing::blocking_cells;
using forceguide::testing::footprint_gap;
using forceguide::testing::Pose;
using forceguide::testing::random_scene;
using forceguide::testing::ranges_of;
using forceguide::testing::ScanGeometry;
using forceguide::testing::Scene;
using forceguide::testing::twist_pose;
using forceguide::testing::view_of;

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalf = 0.32;  // the default footprint's half sides

void scan(OccupancyMap& map, const Scene& scene) {
  const std::vector<double> r = ranges_of(scene, map.params());
  ASSERT_TRUE(map.update(view_of(r), 0.0).accepted);
}

PushGoal goal_along(double curvature, double length) {
  PushGoal g;
  g.curvature = curvature;
  g.arc_length = length;
  g.rho = length;
  g.point = std::abs(curvature) < 1e-12
                ? forceguide::Vec2{length, 0.0}
                : forceguide::Vec2{std::sin(curvature * length) / curvature,
                                   (1.0 - std::cos(curvature * length)) / curvature};
  return g;
}

// Smallest gap between the footprint and the blocking cells over the arc (v, w) for t in
// [0, until], sampled every 0.01 s (finer than the planner's 0.1 s, and than its 0.025 m steps).
double gap_along(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, double v, double w,
                 double until) {
  double gap = 1.0;
  for (int k = 0; k * 0.01 <= until + 1e-9; ++k)
    gap = std::min(gap, footprint_gap(map, blocking, twist_pose({v, 0.0, w}, k * 0.01), kHalf, kHalf, 0.1));
  return gap;
}

}  // namespace

TEST(LocalPlanner, CollidesAgreesWithBruteForceFootprint) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  const double must = lp.safety_margin - mp.resolution / std::sqrt(2.0);
  const double may = lp.safety_margin + 0.05 + mp.resolution * std::sqrt(2.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(-1.5, 1.5), yaw(-kPi, kPi);
  int overlapping = 0, reported = 0, clear = 0;
  for (int trial = 0; trial < 4; ++trial) {
    OccupancyMap map(mp);
    scan(map, random_scene(rng, 6, 2, 0.7, 1.8));
    const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
    for (int k = 0; k < 500; ++k) {
      const Pose p{coord(rng), coord(rng), yaw(rng)};
      const double gap = footprint_gap(map, blocking, p, kHalf, kHalf, 0.5);
      const bool collides = planner.collides(map, p.x, p.y, p.yaw);
      const std::string pose = "pose (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " +
                               std::to_string(p.yaw) + ") gap " + std::to_string(gap);
      if (gap < must) {
        EXPECT_TRUE(collides) << pose;
      }
      if (collides) {
        EXPECT_LT(gap, may) << pose;
      }
      overlapping += gap == 0.0;
      reported += collides;
      clear += !collides;
    }
  }
  EXPECT_GT(overlapping, 200);
  EXPECT_GT(reported, 400);
  EXPECT_GT(clear, 400);
}

// time_free() against the brute force along arcs: the footprint is clear of every blocking cell
// for the whole time it reports (sound), and no later than the first rolled-out pose (every
// 0.1 s) whose rectangle overlaps one. And it is the time of the last pose before the first
// that collides() reports, at the closed-form poses every sim_dt (the documented "until the
// footprint first collides", taken conservatively).
TEST(LocalPlanner, TimeFreeIsSoundAlongArcs) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  std::mt19937 rng(8);
  int limited = 0;
  for (int trial = 0; trial < 3; ++trial) {
    OccupancyMap map(mp);
    scan(map, random_scene(rng, 6, 2, 0.7, 1.6));
    const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
    for (double v : {0.1, 0.3, 0.5}) {
      for (double w = -1.0; w <= 1.0 + 1e-9; w += 0.25) {
        const double t_free = planner.time_free(map, Twist{v, 0.0, w});
        SCOPED_TRACE("v " + std::to_string(v) + " w " + std::to_string(w) + " time_free " + std::to_string(t_free));
        EXPECT_GT(gap_along(map, blocking, v, w, t_free), 0.0);
        for (int k = 1; k * lp.sim_dt <= lp.horizon + 1e-9; ++k) {
          if (footprint_gap(map, blocking, twist_pose({v, 0.0, w}, k * lp.sim_dt), kHalf, kHalf, 0.1) == 0.0) {
            EXPECT_LE(t_free, (k - 1) * lp.sim_dt + 1e-9);
            break;
          }
        }
        double first = lp.horizon;
        for (int k = 1; k * lp.sim_dt <= lp.horizon + 1e-9; ++k) {
          const Pose q = twist_pose({v, 0.0, w}, k * lp.sim_dt);
          if (planner.collides(map, q.x, q.y, q.yaw)) {
            first = (k - 1) * lp.sim_dt;
            break;
          }
        }
        EXPECT_NEAR(t_free, first, 1e-9);
        limited += t_free < lp.horizon;
      }
    }
  }
  EXPECT_GT(limited, 20);
}

// Soundness of plan(): for random maps, executing speeds, pushes and goals, the returned twist
// never exceeds the push, keeps Mode 1's turn radius, and its arc is clear of every blocking
// cell by the brute force for at least time_to_collision.
TEST(LocalPlanner, PlannedArcIsFreeForTimeToCollision) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  int moving = 0, slowed = 0;
  for (int trial = 0; trial < 4; ++trial) {
    OccupancyMap map(mp);
    scan(map, random_scene(rng, 7, 2, 0.7, 1.6));
    const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
    for (int k = 0; k < 40; ++k) {
      const Twist current{0.5 * unit(rng), 0.0, 0.5 * sym(rng)};
      const Twist user{0.1 + 0.4 * unit(rng), 0.0, 0.8 * sym(rng)};
      const Plan plan = planner.plan(map, current, user, goal_along(1.5 * sym(rng), 0.5 + 1.5 * unit(rng)));
      const double v = plan.twist.vx, w = plan.twist.wz;
      SCOPED_TRACE("plan v " + std::to_string(v) + " w " + std::to_string(w));
      if (!plan.found) {
        EXPECT_EQ(v, 0.0);
        EXPECT_EQ(w, 0.0);
        continue;
      }
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, user.vx + 1e-12);
      EXPECT_LE(std::abs(w), v / lp.min_turn_radius + 1e-12);
      EXPECT_EQ(plan.twist.vy, 0.0);
      if (v > 0.0) {
        EXPECT_GT(gap_along(map, blocking, v, w, lp.time_to_collision), 0.0);
        ++moving;
        slowed += plan.limited;
      }
    }
  }
  EXPECT_GT(moving, 60);
  EXPECT_GT(slowed, 5);
}

// A wall straight ahead, 5 cm nearer at each call (the executing twist is the previous plan):
// the speed falls as the wall nears (over each cell of 0.1 m; between two calls it may wiggle
// up by less than one step of the sampled speeds, 2 accel window_time / (v_samples - 1)), never
// lets the front reach the wall within time_to_collision, and at the wall the planner stops (no
// admissible arc, or v = 0). Far from it (2.2 m) the push passes.
TEST(LocalPlanner, WallAheadSlowsThenStops) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  const Twist user{0.5, 0.0, 0.0};
  const PushGoal goal = goal_along(0.0, 1.5);
  const double wiggle = 0.02;  // the chosen shape may change from call to call
  Twist current = user;
  std::vector<double> speeds;
  Plan plan;
  for (double d = 2.2; d > 0.45 - 1e-9; d -= 0.05) {
    OccupancyMap map(mp);
    Scene wall;
    wall.segments.push_back({{d, -5.0}, {d, 5.0}});
    scan(map, wall);
    plan = planner.plan(map, current, user, goal);
    const double v = plan.found ? plan.twist.vx : 0.0;
    SCOPED_TRACE("wall at " + std::to_string(d) + ", v " + std::to_string(v));
    if (speeds.empty()) {
      EXPECT_NEAR(v, user.vx, 1e-12);
    } else {
      EXPECT_LE(v, speeds.back() + wiggle);
    }
    if (speeds.size() >= 2) {
      EXPECT_LE(v, speeds[speeds.size() - 2] + 1e-9);
    }
    EXPECT_LE(v * lp.time_to_collision, d - kHalf);
    EXPECT_NEAR(plan.twist.wz, 0.0, 1e-12);
    speeds.push_back(v);
    current = plan.twist;
  }
  EXPECT_TRUE(std::any_of(speeds.begin(), speeds.end(), [](double v) { return v > 0.05 && v < 0.45; }));
  EXPECT_TRUE(!plan.found || plan.twist.vx == 0.0);
}

// In free space the plan is the push: the user's speed, every arc admissible, not limited.
TEST(LocalPlanner, FreeSpaceReturnsUserSpeed) {
  const OccupancyMapParams mp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, LocalPlannerParams{});
  OccupancyMap map(mp);
  scan(map, Scene{});
  for (const Twist& user : {Twist{0.4, 0.0, 0.0}, Twist{0.3, 0.0, 0.3}}) {
    const Plan plan = planner.plan(map, user, user, goal_along(user.wz / user.vx, 1.5));
    EXPECT_TRUE(plan.found);
    EXPECT_NEAR(plan.twist.vx, user.vx, 1e-12);
    EXPECT_FALSE(plan.limited);
    EXPECT_EQ(plan.admissible, plan.evaluated);
    EXPECT_EQ(plan.evaluated, 20 * 31);
  }
}

// Boxed in (a rejected scan: every unknown cell blocks) while moving: no arc of the window
// (v >= 0.15 m/s) is admissible, the command is a stop.
TEST(LocalPlanner, BoxedInWhileMovingFindsNoArc) {
  const OccupancyMapParams mp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, LocalPlannerParams{});
  OccupancyMap map(mp);
  ASSERT_FALSE(map.update(ScanView{}, 0.0).accepted);
  const Twist moving{0.4, 0.0, 0.0};
  const Plan plan = planner.plan(map, moving, moving, goal_along(0.0, 1.5));
  EXPECT_FALSE(plan.found);
  EXPECT_EQ(plan.admissible, 0);
  EXPECT_EQ(plan.twist.vx, 0.0);
  EXPECT_EQ(plan.twist.wz, 0.0);
  EXPECT_TRUE(planner.collides(map, 0.05, 0.0, 0.0));
}

// BUG (reported, not fixed): when obstacles leave only the v = 0 arc (every arc with v > 0
// collides at once; here a wall 0.13 m ahead of the front, from rest), Plan.limited stays false
// although obstacles hold the speed below the window's top; SharedControl then omits kSharedBlocked.
TEST(LocalPlanner, DISABLED_StopForcedByObstaclesIsLimited) {
  const OccupancyMapParams mp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, LocalPlannerParams{});
  OccupancyMap map(mp);
  Scene wall;
  wall.segments.push_back({{0.45, -5.0}, {0.45, 5.0}});
  scan(map, wall);
  const Plan plan = planner.plan(map, Twist{}, Twist{0.4, 0.0, 0.0}, goal_along(0.0, 1.5));
  ASSERT_TRUE(plan.found);
  EXPECT_EQ(plan.twist.vx, 0.0);
  EXPECT_TRUE(plan.limited);
}

// Each invalid parameter is rejected at construction naming the field.
TEST(LocalPlanner, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      LocalPlannerParams p;
      change(p);
      LocalPlanner planner(forceguide::azimut3_geometry(), OccupancyMapParams{}, p);
    };
  };
  expect_invalid(with([](LocalPlannerParams& p) { p.curvature_samples = 0; }), "curvature_samples");
  expect_invalid(with([](LocalPlannerParams& p) { p.sim_dt = 0.0; }), "sim_dt");
  expect_invalid(with([](LocalPlannerParams& p) { p.time_to_collision = 3.0; }), "time_to_collision");
  expect_invalid(with([](LocalPlannerParams& p) { p.safety_margin = -0.01; }), "safety_margin");
}
