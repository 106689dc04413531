// The LocalPlanner's speed-up (issue 14, item 4) changes no plan: on thousands of random cases
// -- scenes of posts and walls at every distance (the robot against one), scans with narrow
// fields of view and invalid beams (unknown cells), moves between scans, goals on, off and at
// the edge of the grid, paths claiming more points than they hold, non-finite twists, random
// parameters -- the planner gives what the planner before the speed-up gave
// (reference_local_planner.hpp, kept verbatim), bit for bit: the chosen shape, its twist, cost
// and free distance, the counts and flags; so do the wavefront distances sampled anywhere,
// time_free and free_distance. A simulation campaign runs on these plans.
//
// FORCEGUIDE_EQUIVALENCE_SCENARIOS=<n> runs n scenarios instead of the default 500, from the
// seed FORCEGUIDE_EQUIVALENCE_FIRST_SEED (default 1000).
#include <gtest/gtest.h>

#include "reference_local_planner.hpp"
#include "scan_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "forceguide/geometry.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"

namespace {

using forceguide::Geometry;
using forceguide::LocalPlanner;
using forceguide::LocalPlannerParams;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::Plan;
using forceguide::PushGoal;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::reference::ReferencePlanner;
using forceguide::testing::Circle;
using forceguide::testing::random_scene;
using forceguide::testing::ranges_of;
using forceguide::testing::ScanGeometry;
using forceguide::testing::Scene;
using forceguide::testing::Segment;
using forceguide::testing::view_of;

constexpr double kPi = 3.14159265358979323846;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string describe(const Plan& p) {
  char text[320];
  std::snprintf(text, sizeof text,
                "{vx %.17g vy %.17g wz %.17g found %d evaluated %d admissible %d cost %.17g free %.17g k1 %.17g "
                "k2 %.17g limited %d}",
                p.twist.vx, p.twist.vy, p.twist.wz, p.found, p.evaluated, p.admissible, p.cost, p.free_distance,
                p.curvature, p.return_curvature, p.limited);
  return text;
}

bool same_plan(const Plan& a, const Plan& b) {
  return same_bits(a.twist.vx, b.twist.vx) && same_bits(a.twist.vy, b.twist.vy) && same_bits(a.twist.wz, b.twist.wz) &&
         a.found == b.found && a.evaluated == b.evaluated && a.admissible == b.admissible &&
         same_bits(a.cost, b.cost) && same_bits(a.free_distance, b.free_distance) &&
         same_bits(a.curvature, b.curvature) && same_bits(a.return_curvature, b.return_curvature) &&
         a.limited == b.limited;
}

/// The defaults, or (one scenario in three) parameters drawn across their valid ranges.
LocalPlannerParams random_params(std::mt19937& rng, const OccupancyMapParams& map) {
  LocalPlannerParams p;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (unit(rng) < 0.67) return p;
  auto between = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  p.curvature_samples = 1 + static_cast<int>(unit(rng) * 30.0);
  p.return_samples = 1 + static_cast<int>(unit(rng) * 12.0);
  p.reach = between(0.5, 2.5);
  p.switch_distance = between(0.05, 1.0) * p.reach;
  p.min_turn_radius = between(0.3, 1.5);
  p.step = std::min(between(0.04, 0.15), p.min_turn_radius / 4.0);
  p.accel = between(0.3, 2.0);
  p.window_time = between(0.1, 0.5);
  p.curvature_rate = between(0.5, 5.0);
  p.time_to_collision = between(0.0, 3.0);
  p.safety_margin = between(0.0, 0.1);
  p.wheel_width = between(0.0, 0.06);
  p.traversable = between(0.0, map.clearance_cap);
  p.squeeze = unit(rng) < 0.2 ? p.traversable : between(0.0, p.traversable);
  p.squeeze_cost = 1 + static_cast<int>(unit(rng) * 19.0);
  p.unknown_cost = 1 + static_cast<int>(unit(rng) * 19.0);
  const int lightest_blocked = std::max(p.unknown_cost, p.squeeze_cost);
  p.blocked_cost = lightest_blocked + static_cast<int>(unit(rng) * (200.0 - lightest_blocked));
  p.max_detour = between(0.0, 4.0);
  p.c_d_goal = between(0.0, 2.0);
  p.c_d_path = between(0.0, 2.0);
  p.c_speed = between(0.0, 1.0);
  p.c_steer = between(0.0, 1.0);
  p.c_clearance = between(0.0, 3.0);
  p.comfort = between(0.0, 0.5);
  p.min_speed = between(0.0, 0.2);
  p.stop_distance = between(0.0, 1.2);
  if (unit(rng) < 0.2) p.c_d_goal = p.c_d_path = 0.0;  // shapes that tie but for their speed
  return p;
}

/// Posts and walls at every distance from P, down to touching the footprint.
Scene random_obstacles(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int circles = static_cast<int>(unit(rng) * 9.0), segments = static_cast<int>(unit(rng) * 5.0);
  const double keep_out = 0.3 + 0.9 * unit(rng);
  // (the spread well beyond keep_out: random_scene draws until its obstacles fit)
  Scene s = random_scene(rng, circles, segments, keep_out, keep_out + 0.8 + 2.2 * unit(rng));
  const double shape = unit(rng);
  if (shape < 0.15) {  // a wall beside or ahead, near enough to be inside the margin
    const double d = 0.3 + 0.4 * unit(rng), a = 2.0 * kPi * unit(rng);
    const Vec2 n{std::cos(a), std::sin(a)}, t{-n.y, n.x};
    s.segments.push_back({{d * n.x - 3.0 * t.x, d * n.y - 3.0 * t.y}, {d * n.x + 3.0 * t.x, d * n.y + 3.0 * t.y}});
  } else if (shape < 0.3) {  // a corridor, maybe with a box in it (the benchmark's kind)
    const double half = 0.6 + 1.0 * unit(rng);
    s.segments.push_back({{-5.0, half}, {5.0, half}});
    s.segments.push_back({{-5.0, -half}, {5.0, -half}});
    if (unit(rng) < 0.7) s.circles.push_back(Circle{{0.8 + 1.5 * unit(rng), (unit(rng) - 0.5) * half}, 0.1 + 0.2 * unit(rng)});
  } else if (shape < 0.38) {  // a wall across, the goal behind it
    const double d = 0.6 + 1.5 * unit(rng);
    s.segments.push_back({{d, -5.0}, {d, 5.0}});
  }
  return s;
}

/// A scan's angles: the default 270 degrees, or a narrower field of view (unknown beside).
ScanGeometry random_scan_geometry(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  ScanGeometry g;
  if (unit(rng) < 0.3) {
    const double fov = (60.0 + 200.0 * unit(rng)) * kPi / 180.0;
    g.count = 31 + static_cast<std::size_t>(unit(rng) * 300.0);
    g.angle_min = -0.5 * fov + 0.3 * (unit(rng) - 0.5);
    g.increment = fov / static_cast<double>(g.count - 1);
  }
  return g;
}

/// A goal anywhere about P (now and then off the grid or on its edge), its path straight, on an
/// arc, empty, or claiming more points than it holds.
PushGoal random_goal(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  PushGoal g;
  const double pick = unit(rng);
  if (pick < 0.05) g.point = {12.0 * sym(rng), 12.0 * sym(rng)};
  else if (pick < 0.1) g.point = {3.45 * (unit(rng) < 0.5 ? -1.0 : 1.0), 3.4 * sym(rng)};
  else g.point = {0.2 + 3.0 * unit(rng), 2.5 * sym(rng)};
  g.rho = std::hypot(g.point.x, g.point.y);
  const double path = unit(rng);
  if (path < 0.1) return g;  // no path
  const double bend = path < 0.5 ? 0.0 : 1.2 * sym(rng);
  const int n = std::min(static_cast<int>(g.rho / 0.1), static_cast<int>(forceguide::kMaxPathPoints) - 1);
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / std::max(n, 1);
    const double side = bend * u * (1.0 - u) * g.rho;  // a bow to one side
    g.path[g.path_size++] = {g.point.x * u - side * g.point.y / std::max(g.rho, 1e-9),
                             g.point.y * u + side * g.point.x / std::max(g.rho, 1e-9)};
  }
  if (unit(rng) < 0.05) g.path_size = 1000;  // a caller's goal may lie
  return g;
}

Twist random_twist(std::mt19937& rng, double vx_lo, double vx_hi) {
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  Twist t{vx_lo + (vx_hi - vx_lo) * unit(rng), 0.0, 1.5 * sym(rng)};
  const double odd = unit(rng);
  if (odd < 0.03) t.vx = kNaN;
  else if (odd < 0.06) t.wz = kNaN;
  else if (odd < 0.12) t.wz = 0.0;
  else if (odd < 0.16) t.vx = 0.0;
  return t;
}

struct Tally {
  long plans = 0, found = 0, stops = 0, samples = 0;
  std::set<std::pair<double, double>> chosen;  // (k1, k2) of the plans found
};

/// One scenario: a scene, a few scans with moves between them, a plan per step (the planner's
/// state -- its margin, its fields -- carried from plan to plan as in a run), each compared.
void run_scenario(std::uint32_t seed, Tally& tally) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  OccupancyMapParams mp;
  if (unit(rng) < 0.15) mp.size = 4.0 + 3.0 * unit(rng);
  const LocalPlannerParams lp = random_params(rng, mp);
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  ReferencePlanner reference(geometry, mp, lp);
  OccupancyMap map(mp);
  const Scene scene = random_obstacles(rng);
  const ScanGeometry g = random_scan_geometry(rng);
  PushGoal goal = random_goal(rng);
  const std::string where = "scenario seed " + std::to_string(seed);
  for (int step = 0; step < 8; ++step) {
    if (step == 0 || unit(rng) < 0.6) {  // a new scan (the same scene: the map's memory moves with the robot)
      std::vector<double> r = ranges_of(scene, mp, g);
      if (unit(rng) < 0.25) {
        const auto first = static_cast<std::size_t>(unit(rng) * static_cast<double>(r.size()));
        for (std::size_t b = first; b < std::min(r.size(), first + 1 + r.size() / 6); ++b) r[b] = kNaN;
      }
      map.update(view_of(r, g), 0.1 * step);
    }
    if (unit(rng) < 0.5) map.move({0.3 * unit(rng), 0.05 * sym(rng), 0.4 * sym(rng)}, 0.1);
    if (unit(rng) < 0.3) goal = random_goal(rng);
    if (unit(rng) < 0.05) {
      planner.reset();
      reference.reset();
    }
    const Twist current = random_twist(rng, -0.1, 0.9), user = random_twist(rng, -0.1, 1.1);
    const Plan got = planner.plan(map, current, user, goal);
    const Plan want = reference.plan(map, current, user, goal);
    ++tally.plans;
    ASSERT_TRUE(same_plan(got, want)) << where << " step " << step << "\n got  " << describe(got) << "\n want "
                                      << describe(want);
    if (got.found) {
      ++tally.found;
      tally.chosen.insert({got.curvature, got.return_curvature});
    } else {
      ++tally.stops;
    }
    for (int k = 0; k < 6; ++k) {  // the fields, anywhere (on, near and off the grid)
      const double x = 4.0 * sym(rng), y = 4.0 * sym(rng);
      ASSERT_TRUE(same_bits(planner.goal_distance(map, x, y), reference.goal_distance(map, x, y))) << where;
      ASSERT_TRUE(same_bits(planner.path_distance(map, x, y), reference.path_distance(map, x, y))) << where;
      ++tally.samples;
    }
    const Twist probe{0.6 * sym(rng), 0.3 * sym(rng), 1.5 * sym(rng)};
    ASSERT_TRUE(same_bits(planner.time_free(map, probe), reference.time_free(map, probe))) << where;
    const double k = 3.0 * sym(rng), reach = 3.0 * unit(rng);
    ASSERT_TRUE(same_bits(planner.free_distance(map, k, reach), reference.free_distance(map, k, reach))) << where;
  }
}

TEST(LocalPlannerEquivalence, PlansAreThoseOfThePlannerBeforeTheSpeedUp) {
  long scenarios = 500, first = 1000;  // 4000 plans
  if (const char* env = std::getenv("FORCEGUIDE_EQUIVALENCE_SCENARIOS")) scenarios = std::atol(env);
  if (const char* env = std::getenv("FORCEGUIDE_EQUIVALENCE_FIRST_SEED")) first = std::atol(env);
  Tally tally;
  for (long s = 0; s < scenarios; ++s) {
    run_scenario(static_cast<std::uint32_t>(first + s), tally);
    if (::testing::Test::HasFatalFailure()) return;
    if (scenarios > 500 && (s + 1) % 100 == 0) std::printf("[ equivalence ] %ld scenarios\n", s + 1), std::fflush(stdout);
  }
  std::printf("[ equivalence ] %ld plans (%ld found, %ld stops, %zu distinct shapes chosen), %ld field samples\n",
              tally.plans, tally.found, tally.stops, tally.chosen.size(), tally.samples);
  // Not vacuous: the cases reach plans of every kind.
  EXPECT_EQ(tally.plans, 8 * scenarios);
  EXPECT_GT(tally.found, tally.plans / 4);
  EXPECT_GT(tally.stops, tally.plans / 20);
  EXPECT_GT(static_cast<long>(tally.chosen.size()), std::min<long>(100, scenarios / 5));
}

}  // namespace
