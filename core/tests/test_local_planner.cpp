// Tests of the LocalPlanner (thesis section 4.5.5, eq. 4.22) against brute force written here
// and in scan_support.hpp: maps from scenes ray-cast by hand; the robot as its real body (the
// chassis rectangle of the params and, from the geometry, the disc each tyre sweeps about its
// steering axis), measured against every blocking cell's square (the outside of the grid
// blocking too) or against the scene's exact obstacles; the candidate shapes rebuilt from their
// documented definition; the wavefronts by a textbook Dijkstra on a priority queue.
//
// Bounds used below, derived from the map's documented clearance. The distance field is exact
// between cell centres; bilinear interpolation overstates a distance to a point set by at most
// (1 - 1/sqrt 2) / 2 = 0.146 res (at the middle of a cell next to the blocking one) and
// understates it by at most res / sqrt 2; clearance() subtracts res / sqrt 2, and a blocking
// square lies between res/2 and res/sqrt 2 nearer than its centre. Hence, with q a circle centre
// and d its exact distance to the nearest blocking square:
//   d - (sqrt 2 - 1/2) res <= clearance(q) <= d + 0.146 res.
// collides() must therefore report every pose whose body is within margin - 0.146 res of a
// blocking square (circles cover the body), and may report one only if the body is within
// margin + (sqrt 2 - 1/2) res + B, B being how far the covering circles bulge out of the body.
#include <gtest/gtest.h>

#include "scan_support.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "forceguide/geometry.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"

namespace {

using forceguide::CellState;
using forceguide::Footprint;
using forceguide::Geometry;
using forceguide::LocalPlanner;
using forceguide::LocalPlannerParams;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::Plan;
using forceguide::PushGoal;
using forceguide::ScanView;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::testing::blocking_cells;
using forceguide::testing::fine_scan;
using forceguide::testing::Truth;
using forceguide::testing::truth_of;
using forceguide::testing::body_gap;
using forceguide::testing::body_scene_gap;
using forceguide::testing::cell_centre;
using forceguide::testing::from_frame;
using forceguide::testing::point_rect_distance;
using forceguide::testing::Pose;
using forceguide::testing::random_scene;
using forceguide::testing::ranges_of;
using forceguide::testing::robot_body;
using forceguide::testing::RobotBody;
using forceguide::testing::ScanGeometry;
using forceguide::testing::Scene;
using forceguide::testing::scene_seen_from;
using forceguide::testing::twist_pose;
using forceguide::testing::view_of;

constexpr double kPi = 3.14159265358979323846;
constexpr double kOverstate = 0.1464466094067262;  // (1 - 1/sqrt 2) / 2: in cells, see above
const double kNaN = std::numeric_limits<double>::quiet_NaN();

RobotBody body_of(const Geometry& g, const LocalPlannerParams& p) {
  return robot_body(g, p.chassis_half_x, p.chassis_half_y, p.wheel_width);
}

void scan(OccupancyMap& map, const Scene& scene, double time = 0.0, const ScanGeometry& g = {}) {
  const std::vector<double> r = ranges_of(scene, map.params(), g);
  ASSERT_TRUE(map.update(view_of(r, g), time).accepted);
}

/// A laser that sees all round (361 beams from -180 to +180 degrees): every cell in view.
ScanGeometry all_round() {
  ScanGeometry g;
  g.angle_min = -kPi;
  g.count = 361;
  return g;
}

/// The goal `length` ahead on the straight line along x, the path every 0.1 m to it.
PushGoal straight_goal(double length) {
  PushGoal g;
  g.rho = length;
  g.point = {length, 0.0};
  g.arc_length = length;
  for (int i = 0; i * 0.1 <= length + 1e-9 && g.path_size < forceguide::kMaxPathPoints; ++i)
    g.path[g.path_size++] = {0.1 * i, 0.0};
  return g;
}

/// The goal at arc length `length` on the arc of curvature k from P tangent to x, path on it.
PushGoal arc_goal(double k, double length) {
  PushGoal g = straight_goal(length);
  g.curvature = k;
  auto at = [k](double s) {
    return std::abs(k) < 1e-12 ? Vec2{s, 0.0} : Vec2{std::sin(k * s) / k, (1.0 - std::cos(k * s)) / k};
  };
  g.point = at(length);
  g.rho = std::hypot(g.point.x, g.point.y);
  for (std::size_t i = 0; i < g.path_size; ++i) g.path[i] = at(0.1 * static_cast<double>(i));
  return g;
}

/// The goal at `point`, the path the straight segment from P to it every 0.1 m.
PushGoal point_goal(Vec2 point) {
  PushGoal g;
  g.point = point;
  g.rho = std::hypot(point.x, point.y);
  const int n = std::min(static_cast<int>(g.rho / 0.1), static_cast<int>(forceguide::kMaxPathPoints) - 1);
  for (int i = 0; i <= n; ++i) g.path[g.path_size++] = {point.x * i / std::max(n, 1), point.y * i / std::max(n, 1)};
  return g;
}

Pose compose(const Pose& a, const Pose& b) {
  const Vec2 p = from_frame(a, {b.x, b.y});
  return {p.x, p.y, a.yaw + b.yaw};
}

struct ShapePose {
  Pose pose;
  double s = 0.0;  // arc length from P
};

/// A candidate shape as documented: over each `step` of arc length the curvature moves toward
/// its target (k1 up to switch_distance, k2 after) by at most ramp_per_metre * step, starting
/// from the executed k_now, and the platform follows that curvature exactly (an arc in closed
/// form) over the step. Poses every step / sub, from P to reach.
std::vector<ShapePose> shape_poses(const LocalPlannerParams& p, double k_now, double k1, double k2,
                                   double ramp_per_metre, int sub) {
  const int steps = static_cast<int>(std::lround(p.reach / p.step));
  const int switch_step = static_cast<int>(std::lround(p.switch_distance / p.step));
  std::vector<ShapePose> out{{Pose{}, 0.0}};
  double k = k_now;
  Pose pose{};
  for (int i = 1; i <= steps; ++i) {
    const double target = i <= switch_step ? k1 : k2;
    k += std::clamp(target - k, -ramp_per_metre * p.step, ramp_per_metre * p.step);
    const Pose piece = twist_pose({1.0, 0.0, k}, p.step / sub);  // unit speed: time = arc length
    for (int j = 1; j <= sub; ++j) {
      pose = compose(pose, piece);
      out.push_back({pose, p.step * (i - 1 + static_cast<double>(j) / sub)});
    }
  }
  return out;
}

/// Arc length until the real body first touches a blocking cell along `shape` (its end if never).
double brute_free(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking, const RobotBody& body,
                  const std::vector<ShapePose>& shape) {
  for (const ShapePose& q : shape)
    if (body_gap(map, blocking, body, q.pose, 0.02) <= 0.0) return q.s;
  return shape.back().s;
}

/// Every candidate's (k1, k2), as the header documents the grid: curvature_samples k1 and
/// return_samples k2, each evenly over [-1/min_turn_radius, 1/min_turn_radius].
std::vector<std::pair<double, double>> candidate_curvatures(const LocalPlannerParams& p) {
  const double k_max = 1.0 / p.min_turn_radius;
  std::vector<std::pair<double, double>> out;
  for (int i = 0; i < p.curvature_samples; ++i)
    for (int j = 0; j < p.return_samples; ++j)
      out.push_back({-k_max + 2.0 * k_max * i / (p.curvature_samples - 1), -k_max + 2.0 * k_max * j / (p.return_samples - 1)});
  return out;
}

/// How far the covering circles reach out of the real body (body frame), by sampling their rims.
double circles_bulge(const Footprint& f, const RobotBody& body) {
  double bulge = 0.0;
  for (std::size_t k = 0; k < f.count; ++k)
    for (int a = 0; a < 720; ++a) {
      const double th = 2.0 * kPi * a / 720.0;
      const Vec2 q{f.centre[k].x + f.radius[k] * std::cos(th), f.centre[k].y + f.radius[k] * std::sin(th)};
      double d = point_rect_distance(q, body.hx, body.hy);
      for (std::size_t i = 0; i < forceguide::kNumWheels; ++i)
        d = std::min(d, std::max(0.0, std::hypot(q.x - body.axis[i].x, q.y - body.axis[i].y) - body.reach[i]));
      bulge = std::max(bulge, d);
    }
  return bulge;
}

bool covered(const Footprint& f, Vec2 q) {
  for (std::size_t k = 0; k < f.count; ++k)
    if (std::hypot(q.x - f.centre[k].x, q.y - f.centre[k].y) <= f.radius[k] + 1e-12) return true;
  return false;
}

// ------------------------------------------------------------------- closed-loop simulation
// A platform that executes the planner's command as the real one can: its speed follows the
// command at most at accel, its curvature at most at curvature_rate per second (MotionControl's
// ICR slew). Each tick it scans the scene from its true pose, plans with the twist it executes,
// and moves; within a tick speed and curvature change linearly, integrated in `kSub` constant
// twists (closed form), the map's odometry moved by the very same twists.
struct Drive {
  static constexpr int kSub = 10;
  const LocalPlannerParams& p;
  LocalPlanner& planner;
  OccupancyMap& map;
  const Scene& world;
  const RobotBody& body;
  Pose pose{};
  double v = 0.0, k = 0.0, time = 0.0;
  double least_gap = std::numeric_limits<double>::infinity();

  Plan tick(const Twist& user, double dt) {
    scan(map, scene_seen_from(world, pose), time);
    // The push's intent: the line y = 0 of the world, the goal 2 m ahead of the projection.
    PushGoal goal;
    const double ahead = pose.x + 2.0;
    goal.point = forceguide::testing::into_frame(pose, {ahead, 0.0});
    goal.rho = std::hypot(goal.point.x, goal.point.y);
    for (int i = 0; i <= 20; ++i) goal.path[goal.path_size++] = forceguide::testing::into_frame(pose, {pose.x + 0.1 * i, 0.0});
    const Plan plan = planner.plan(map, {v, 0.0, v * k}, user, goal);
    const double v_to = v + std::clamp(plan.twist.vx - v, -p.accel * dt, p.accel * dt);
    const double k_cmd = plan.twist.vx > 0.0 ? plan.twist.wz / plan.twist.vx : k;
    const double k_to = k + std::clamp(k_cmd - k, -p.curvature_rate * dt, p.curvature_rate * dt);
    for (int j = 0; j < kSub; ++j) {
      const double u = (j + 0.5) / kSub;
      const Twist twist{v + (v_to - v) * u, 0.0, (v + (v_to - v) * u) * (k + (k_to - k) * u)};
      pose = compose(pose, twist_pose(twist, dt / kSub));
      map.move(twist, dt / kSub);
      least_gap = std::min(least_gap, body_scene_gap(world, body, pose));
    }
    v = v_to;
    k = k_to;
    time += dt;
    return plan;
  }
};

// --------------------------------------------------------------- reference wavefront (Dijkstra)
// The wavefronts as documented (local_planner.hpp/.cpp): 8-connected over the grid, a step
// costing 10 (sideways) or 14 (diagonal) per 0.1 res [m] times the weight of the cell entered:
// 1 free, unknown_cost unknown, blocked_cost if its centre is nearer than `squeeze` to an
// obstacle's geometry (the boxes of the map's returns, OccupancyMap::obstacle_box), and
// squeeze_cost (or unknown_cost, if more and the cell is unknown) if nearer than
// `traversable`. Seeds: for the goal, every cell within 0.5 m of the goal at the rounded cost
// of its distance to it (local_planner.cpp's kSeedRadius); for the path, the free cells
// (weight 1) within 0.75 res of a path point at 0, or, if there are none, all the cells within
// 0.75 res of one. A textbook Dijkstra on a priority queue, costs in
// integers as the planner's, returned in metres (-1: unreached).
constexpr double kGoalSeedRadius = 0.5;

std::vector<double> reference_field(const OccupancyMap& map, const LocalPlannerParams& p, const PushGoal& goal,
                                    bool from_path) {
  const int n = map.cells_per_side();
  const double res = map.params().resolution;
  const auto at = [n](int ix, int iy) { return static_cast<std::size_t>(iy) * static_cast<std::size_t>(n) + static_cast<std::size_t>(ix); };
  std::vector<int> weight(static_cast<std::size_t>(n * n));
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) weight[at(ix, iy)] = map.cell(ix, iy) == CellState::kUnknown ? p.unknown_cost : 1;
  std::vector<forceguide::Box> boxes;  // the obstacles' geometry: the boxes of their returns
  for (std::size_t k = 0; k < weight.size(); ++k) {
    forceguide::Box box;
    if (map.obstacle_box(k, box)) boxes.push_back(box);
  }
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const Vec2 c = cell_centre(map, ix, iy);
      for (const forceguide::Box& b : boxes)
      {
        double nearest = std::numeric_limits<double>::infinity();
        for (const forceguide::Box& b : boxes)
          nearest = std::min(nearest, std::hypot(std::max({0.0, b.x0 - c.x, c.x - b.x1}),
                                                 std::max({0.0, b.y0 - c.y, c.y - b.y1})));
        if (nearest < p.squeeze - 1e-6)
          weight[at(ix, iy)] = p.blocked_cost;
        else if (nearest < p.traversable - 1e-6)
          weight[at(ix, iy)] = std::max(weight[at(ix, iy)], p.squeeze_cost);
      }
    }
  using Entry = std::pair<long, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  std::vector<long> best(weight.size(), std::numeric_limits<long>::max());
  auto seed = [&](bool free_only) {
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        const Vec2 c = cell_centre(map, ix, iy);
        long cost = -1;
        if (from_path) {
          for (std::size_t j = 0; j < goal.path_size && cost < 0; ++j)
            if (std::hypot(c.x - goal.path[j].x, c.y - goal.path[j].y) <= 0.75 * res) cost = 0;
          if (free_only && weight[at(ix, iy)] != 1) cost = -1;
        } else {
          const double d = std::hypot(c.x - goal.point.x, c.y - goal.point.y);
          if (d <= kGoalSeedRadius) cost = std::lround(10.0 * d / res);
        }
        if (cost >= 0 && cost < best[at(ix, iy)]) {
          best[at(ix, iy)] = cost;
          queue.push({cost, at(ix, iy)});
        }
      }
  };
  seed(from_path);
  if (from_path && queue.empty()) seed(false);
  std::vector<double> out(weight.size(), -1.0);
  while (!queue.empty()) {
    const auto [cost, k] = queue.top();
    queue.pop();
    if (out[k] >= 0.0) continue;
    out[k] = static_cast<double>(cost) * res / 10.0;
    const int ix = static_cast<int>(k % static_cast<std::size_t>(n)), iy = static_cast<int>(k / static_cast<std::size_t>(n));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int jx = ix + dx, jy = iy + dy;
        if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= n || jy >= n) continue;
        const std::size_t j = at(jx, jy);
        const long next = cost + (dx != 0 && dy != 0 ? 14 : 10) * weight[j];
        if (out[j] < 0.0 && next < best[j]) {
          best[j] = next;
          queue.push({next, j});
        }
      }
  }
  return out;
}

/// The planner's fields at every interior cell centre (the border ones have no bilinear
/// neighbourhood) against the reference; the first mismatches are reported. Where the reference
/// has no seed at all (a goal, or a whole path, off the grid) the documented straight-line
/// fallback is expected instead: to the goal, or to the nearest path point (0 with no path).
struct FieldCheck {
  int compared = 0, fallback = 0;
};
void check_fields(const LocalPlanner& planner, const OccupancyMap& map, const LocalPlannerParams& p,
                  const PushGoal& goal, FieldCheck& check, const std::string& what) {
  const int n = map.cells_per_side();
  for (bool from_path : {false, true}) {
    const std::vector<double> ref = reference_field(map, p, goal, from_path);
    const bool seeded = std::any_of(ref.begin(), ref.end(), [](double d) { return d >= 0.0; });
    int reported = 0;
    for (int iy = 1; iy + 1 < n; ++iy)
      for (int ix = 1; ix + 1 < n; ++ix) {
        const Vec2 c = cell_centre(map, ix, iy);
        const double got = from_path ? planner.path_distance(map, c.x, c.y) : planner.goal_distance(map, c.x, c.y);
        double want = ref[static_cast<std::size_t>(iy * n + ix)];
        if (!seeded) {
          want = std::hypot(c.x - goal.point.x, c.y - goal.point.y);
          if (from_path) {
            want = goal.path_size > 0 ? std::numeric_limits<double>::infinity() : 0.0;
            for (std::size_t j = 0; j < goal.path_size; ++j)
              want = std::min(want, std::hypot(c.x - goal.path[j].x, c.y - goal.path[j].y));
          }
        }
        if (!(std::abs(got - want) <= 1e-4 * std::max(1.0, want)) && reported++ < 3)
          ADD_FAILURE() << what << (from_path ? " path" : " goal") << " field at cell (" << ix << ", " << iy
                        << "): planner " << got << ", reference " << want;
        ++check.compared;
      }
    check.fallback += !seeded;
  }
}

}  // namespace

// The planner's circles cover the real robot: every sampled point of the chassis rectangle
// (outline and inside) and of each tyre at every steering angle of its range (its top-view
// rectangle: radius r along the rolling direction, width w across, centred on the contact
// L_arm from the steering axis), and of the whole disc a tyre sweeps. And the two shortcuts the
// collision check takes hold: every circle lies within `outer` of P, and the disc of radius
// `inner` about P lies inside the chassis. For the AZIMUT-3 and for a made-up platform with a
// longer arm, bigger tyres and an oblong chassis, so that nothing holds by the defaults' luck.
TEST(LocalPlanner, FootprintCirclesCoverTheChassisAndTheSweptWheels) {
  const forceguide::WheelArray alpha{0.6, kPi - 0.6, kPi + 0.6, -0.6};
  LocalPlannerParams oblong;
  oblong.chassis_half_x = 0.35;
  oblong.chassis_half_y = 0.2;
  oblong.wheel_width = 0.07;
  struct Case {
    Geometry g;
    LocalPlannerParams p;
  };
  for (const Case& c : {Case{forceguide::azimut3_geometry(), LocalPlannerParams{}},
                        Case{forceguide::square_geometry(0.38, alpha, 0.13, 0.11, -kPi / 2.0, kPi / 2.0), oblong}}) {
    const Footprint f = forceguide::robot_footprint(c.g, c.p);
    ASSERT_GT(f.count, 0u);
    ASSERT_LE(f.count, Footprint::kMaxCircles);
    const double hx = c.p.chassis_half_x, hy = c.p.chassis_half_y;
    int points = 0;
    for (int i = 0; i <= 60; ++i)
      for (int j = 0; j <= 60; ++j) {
        const Vec2 q{-hx + 2.0 * hx * i / 60.0, -hy + 2.0 * hy * j / 60.0};
        EXPECT_TRUE(covered(f, q)) << "chassis point (" << q.x << ", " << q.y << ")";
        ++points;
      }
    for (const forceguide::WheelGeometry& w : c.g.wheels) {
      const double half_width = 0.5 * c.p.wheel_width, r = c.g.wheel_radius;
      for (int a = 0; a <= 90; ++a) {  // the tyre at each steering angle of its range
        const double beta = w.steer_min + (w.steer_max - w.steer_min) * a / 90.0;
        const Vec2 u{std::cos(beta), std::sin(beta)}, n{-std::sin(beta), std::cos(beta)};
        const Vec2 b = forceguide::testing::contact_by_hand(w, beta);
        for (int i = 0; i <= 10; ++i)
          for (int j = 0; j <= 4; ++j) {
            const double along = -r + 2.0 * r * i / 10.0, across = -half_width + 2.0 * half_width * j / 4.0;
            const Vec2 q{b.x + along * u.x + across * n.x, b.y + along * u.y + across * n.y};
            EXPECT_TRUE(covered(f, q)) << "tyre point (" << q.x << ", " << q.y << ") at steering " << beta;
            ++points;
          }
      }
      const double swept = std::hypot(w.arm + half_width, r);  // the tyre's farthest corner from A_i
      for (int a = 0; a < 360; ++a)
        for (double frac : {0.5, 1.0}) {
          const double th = 2.0 * kPi * a / 360.0;
          const Vec2 q{w.axis.x + frac * swept * std::cos(th), w.axis.y + frac * swept * std::sin(th)};
          EXPECT_TRUE(covered(f, q)) << "swept-disc point (" << q.x << ", " << q.y << ")";
          ++points;
        }
    }
    EXPECT_GT(points, 5000);
    for (std::size_t k = 0; k < f.count; ++k)
      EXPECT_LE(std::hypot(f.centre[k].x, f.centre[k].y) + f.radius[k], f.outer + 1e-12) << "circle " << k;
    EXPECT_GT(f.inner, 0.0);
    EXPECT_LE(f.inner, std::min(hx, hy) + 1e-12);
  }
}

// collides() against the brute-force body at random poses on random maps: a body within
// margin - 0.146 res - 1.2 cm of what it must not touch (the scene's obstacles themselves, and
// the unknown cells the map blocks whole; overlapping them above all) must collide -- the 1.2 cm
// the beam spacing at 2.7 m, where a silhouette's last return may fall short of the real edge;
// a pose reported must have its body within margin + (sqrt 2 - 1/2) res + B of a blocking cell
// (the map's geometry lies in its non-free cells). Both sides are exercised (many overlapping,
// many reported, many clear).
TEST(LocalPlanner, CollidesAgreesWithTheRealBody) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  const RobotBody body = body_of(geometry, lp);
  const double bulge = circles_bulge(planner.footprint(), body);
  const double must = lp.safety_margin - kOverstate * mp.resolution - 0.012;
  const double may = lp.safety_margin + (std::sqrt(2.0) - 0.5) * mp.resolution + bulge + 1e-3;
  ASSERT_GT(must, 0.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(-1.5, 1.5), yaw(-kPi, kPi);
  int overlapping = 0, reported = 0, clear = 0;
  const ScanGeometry g = fine_scan();
  for (int trial = 0; trial < 4; ++trial) {
    OccupancyMap map(mp);
    const Scene scene = random_scene(rng, 6, 2, 0.7, 1.8);
    const std::vector<double> ranges = ranges_of(scene, mp, g);
    ASSERT_TRUE(map.update(view_of(ranges, g), 0.0).accepted);
    const std::vector<std::uint8_t> blocking = blocking_cells(map, g, true);
    const Truth truth = truth_of(map, scene, g, ranges);
    for (int k = 0; k < 500; ++k) {
      const Pose q{coord(rng), coord(rng), yaw(rng)};
      const double gap = body_gap(map, blocking, body, q, 0.5);
      const double true_gap = truth.gap(body, q, 0.5);
      const bool collides = planner.collides(map, q.x, q.y, q.yaw);
      SCOPED_TRACE("pose (" + std::to_string(q.x) + ", " + std::to_string(q.y) + ", " + std::to_string(q.yaw) +
                   ") gap " + std::to_string(gap) + " true gap " + std::to_string(true_gap));
      if (true_gap < must) {
        EXPECT_TRUE(collides);
      }
      if (collides) {
        EXPECT_LT(gap, may);
      }
      overlapping += true_gap == 0.0;
      reported += collides;
      clear += !collides;
    }
  }
  EXPECT_GT(overlapping, 200);
  EXPECT_GT(reported, 400);
  EXPECT_GT(clear, 300);
}

// time_free() along constant twists: the real body is clear of what it must not touch (Truth) for
// the whole time it reports (sampled every 0.01 s), which is no later than the first pose of the
// sim_dt grid whose body touches it, and is the time of the last sim_dt pose before the first that
// collides() reports (the documented "until the footprint first collides", conservatively).
TEST(LocalPlanner, TimeFreeIsSoundAlongArcs) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  const RobotBody body = body_of(geometry, lp);
  std::mt19937 rng(8);
  int limited = 0;
  for (int trial = 0; trial < 3; ++trial) {
    OccupancyMap map(mp);
    const Scene scene = random_scene(rng, 8, 2, 0.6, 1.4);
    const ScanGeometry g = fine_scan();
    const std::vector<double> ranges = ranges_of(scene, mp, g);
    ASSERT_TRUE(map.update(view_of(ranges, g), 0.0).accepted);
    const Truth truth = truth_of(map, scene, g, ranges);
    for (double v : {0.1, 0.3, 0.5}) {
      for (double w = -1.0; w <= 1.0 + 1e-9; w += 0.25) {
        const Twist twist{v, 0.0, w};
        const double t_free = planner.time_free(map, twist);
        SCOPED_TRACE("v " + std::to_string(v) + " w " + std::to_string(w) + " time_free " + std::to_string(t_free));
        double least = 1.0;
        for (int k = 0; k * 0.01 <= t_free + 1e-9; ++k)
          least = std::min(least, truth.gap(body, twist_pose(twist, k * 0.01), 0.1));
        EXPECT_GT(least, 0.0);
        double first = lp.horizon;
        for (int k = 1; k * lp.sim_dt <= lp.horizon + 1e-9; ++k) {
          const Pose q = twist_pose(twist, k * lp.sim_dt);
          if (truth.gap(body, q, 0.1) == 0.0) {
            EXPECT_LE(t_free, (k - 1) * lp.sim_dt + 1e-9);
            break;
          }
        }
        for (int k = 1; k * lp.sim_dt <= lp.horizon + 1e-9; ++k) {
          const Pose q = twist_pose(twist, k * lp.sim_dt);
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

// Soundness of plan() on random maps (obstacles, and in half of them a wedge of invalid beams:
// unknown space in view), for random executed twists (0.2 to 0.6 m/s, any curvature of Mode 1),
// pushes and goals, with the default time_to_collision and, in a third of the maps, without one
// and with gentler brakes (0.2 m/s^2), where the braking limit alone holds the speed. The chosen shape, rebuilt from its definition (k_now from the executed
// twist, then k1 and k2, ramped at curvature_rate / v_now per metre: the ICR slew at the speed
// being executed), keeps the real body clear of what it must not touch (Truth), sampled every cm,
// for the whole free distance the plan claims. Its speed is the documented one and obeys the
// physics: never above the push or the dynamic window, stopping within the free distance at
// accel (v^2 <= 2 a d) and leaving time_to_collision before it (v ttc <= d); the command is
// Mode 1's (vy = 0, wz = v k1 within the turn radius). No admissible shape: a stop.
TEST(LocalPlanner, PlannedShapeIsFreeForItsFreeDistance) {
  const OccupancyMapParams mp;
  const LocalPlannerParams defaults;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlannerParams braking_only = defaults;  // no time_to_collision, gentle brakes: braking binds
  braking_only.time_to_collision = 0.0;
  braking_only.accel = 0.2;
  LocalPlanner default_planner(geometry, mp, defaults), braking_planner(geometry, mp, braking_only);
  const RobotBody body = body_of(geometry, defaults);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  int moving = 0, short_claims = 0, limited = 0, braking_bound = 0;
  double least = 1.0;
  for (int trial = 0; trial < 30; ++trial) {
    OccupancyMap map(mp);
    const Scene scene = random_scene(rng, 8, 2, 0.6, 2.0);
    const ScanGeometry g = fine_scan();  // 4 beams per degree
    std::vector<double> r = ranges_of(scene, mp, g);
    if (trial % 2 == 1) {  // invalid beams: a wedge of unknown cells in view
      const auto first = static_cast<std::size_t>(unit(rng) * 240.0), width = 5 + static_cast<std::size_t>(unit(rng) * 30.0);
      for (std::size_t b = 4 * first; b < std::min(r.size(), 4 * (first + width)); ++b) r[b] = kNaN;
    }
    ASSERT_TRUE(map.update(view_of(r, g), 0.0).accepted);
    const Truth truth = truth_of(map, scene, g, r);
    const LocalPlannerParams& lp = trial % 3 == 2 ? braking_only : defaults;
    LocalPlanner& planner = trial % 3 == 2 ? braking_planner : default_planner;
    for (int k = 0; k < 20; ++k) {
      const double v_now = 0.2 + 0.4 * unit(rng), k_now = 2.0 * sym(rng);
      const Twist current{v_now, 0.0, v_now * k_now};
      const Twist user{0.05 + 0.55 * unit(rng), 0.0, 0.0};
      const Plan plan = planner.plan(map, current, user, point_goal({2.0 * sym(rng), 2.0 * sym(rng)}));
      const double v = plan.twist.vx;
      SCOPED_TRACE("trial " + std::to_string(trial) + " k_now " + std::to_string(k_now) + " v " + std::to_string(v) +
                   " k1 " + std::to_string(plan.curvature) + " k2 " + std::to_string(plan.return_curvature) +
                   " free " + std::to_string(plan.free_distance));
      if (!plan.found) {
        EXPECT_EQ(v, 0.0);
        EXPECT_EQ(plan.twist.wz, 0.0);
        EXPECT_TRUE(plan.limited);  // a forced stop holds the speed below the user's
        continue;
      }
      const double d = plan.free_distance;
      EXPECT_GE(d, 0.0);
      EXPECT_LE(d, lp.reach + 1e-12);
      EXPECT_GE(v, lp.min_speed);
      EXPECT_LE(v, user.vx + 1e-12);
      EXPECT_LE(v, v_now + lp.accel * lp.window_time + 1e-12);
      EXPECT_LE(v * lp.time_to_collision, d + 1e-12);
      EXPECT_LE(v * v, 2.0 * lp.accel * d + 1e-12);
      const double by_time = lp.time_to_collision > 0.0 ? d / lp.time_to_collision : user.vx;
      EXPECT_NEAR(v, std::min({user.vx, v_now + lp.accel * lp.window_time, by_time, std::sqrt(2.0 * lp.accel * d)}),
                  1e-12);  // the fastest that does
      braking_bound += v * v > 0.999 * 2.0 * lp.accel * d;
      EXPECT_EQ(plan.twist.vy, 0.0);
      EXPECT_LE(std::abs(plan.curvature), 1.0 / lp.min_turn_radius + 1e-12);
      EXPECT_NEAR(plan.twist.wz, v * plan.curvature, 1e-12);
      const std::vector<ShapePose> shape =
          shape_poses(lp, k_now, plan.curvature, plan.return_curvature, lp.curvature_rate / v_now, 10);
      double gap = 1.0;
      for (const ShapePose& q : shape)
        if (q.s <= d + 1e-9) gap = std::min(gap, truth.gap(body, q.pose, 0.1));
      EXPECT_GT(gap, 0.0);
      least = std::min(least, gap);
      ++moving;
      short_claims += d < lp.reach;
      limited += plan.limited;
    }
  }
  EXPECT_GT(moving, 300);
  EXPECT_GT(short_claims, 100);
  EXPECT_GT(limited, 100);
  EXPECT_GT(braking_bound, 10);  // the braking limit did bind
  RecordProperty("least_gap_mm", static_cast<int>(1000.0 * least));
}

// The shapes start from the curvature executed now and change it no faster than the ICR can
// slew (curvature_rate per second, curvature_rate / v per metre at speed v). Turning hard left
// (k = 2/m at 0.5 m/s: 4/m per metre) beside a wall on the left, no shape can straighten before
// the body reaches the wall: by the brute force over every candidate rebuilt with that ramp, the
// longest free distance is short, while the straight line itself (which a platform that could
// change its curvature at once would take) is free to the reach. The plan must claim no more
// than the ramp allows, and slow down accordingly. Driving straight instead, the same wall does
// not hold the push.
TEST(LocalPlanner, ShapesRespectTheCurvatureRamp) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  const RobotBody body = body_of(geometry, lp);
  OccupancyMap map(mp);
  Scene scene;
  scene.segments.push_back({{-0.2, 0.55}, {3.0, 0.55}});
  scan(map, scene);
  const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
  const double v_now = 0.5, k_now = 1.0 / lp.min_turn_radius;
  double ramped = 0.0;
  for (const auto& [k1, k2] : candidate_curvatures(lp))
    ramped = std::max(ramped, brute_free(map, blocking, body, shape_poses(lp, k_now, k1, k2, lp.curvature_rate / v_now, 10)));
  const double straight = brute_free(map, blocking, body, shape_poses(lp, 0.0, 0.0, 0.0, 0.0, 10));
  ASSERT_LT(ramped, 0.6 * lp.reach);  // the premise: the ramp is what holds the robot
  ASSERT_NEAR(straight, lp.reach, 1e-9);
  const Twist user{0.5, 0.0, 0.0};
  const Plan turning = planner.plan(map, {v_now, 0.0, v_now * k_now}, user, straight_goal(1.5));
  ASSERT_TRUE(turning.found);
  EXPECT_LE(turning.free_distance, ramped);
  EXPECT_TRUE(turning.limited);
  EXPECT_LE(turning.twist.vx * lp.time_to_collision, ramped + 1e-12);
  const Plan going_straight = planner.plan(map, user, user, straight_goal(2.5));
  ASSERT_TRUE(going_straight.found);
  EXPECT_NEAR(going_straight.twist.vx, user.vx, 1e-12);
  EXPECT_FALSE(going_straight.limited);
}

// A wall across the way, approached at 0.5 m/s by a platform that brakes at accel (closed loop,
// see Drive): the planned speed falls (never rises) as the wall nears, through intermediate
// speeds rather than a last-moment stop, and reaches zero before contact. At every tick the
// platform can still stop short of the wall (v^2 <= 2 accel gap, the gap measured exactly to the
// real wall), as can the commanded speed, which also leaves time_to_collision. It comes to rest
// without touching, no farther than the planner's conservatism from the wall: one step of the
// shapes, one cell (the wall's cell may start a cell short of it) and the collision bound above.
// Also with time_to_collision = 0, where the braking limit sqrt(2 accel d) alone holds the speed
// (then the stop is a full braking one, and all the rest must still hold).
TEST(LocalPlanner, WallAheadSlowsThenStopsBeforeContact) {
  const OccupancyMapParams mp;
  const Geometry geometry = forceguide::azimut3_geometry();
  for (double ttc : {1.5, 0.0}) {
    SCOPED_TRACE("time_to_collision " + std::to_string(ttc));
    LocalPlannerParams lp;
    lp.time_to_collision = ttc;
    LocalPlanner planner(geometry, mp, lp);
    OccupancyMap map(mp);
    const RobotBody body = body_of(geometry, lp);
    Scene world;
    world.segments.push_back({{2.6, -10.0}, {2.6, 10.0}});
    Drive drive{lp, planner, map, world, body};
    drive.v = 0.5;
    const Twist user{0.5, 0.0, 0.0};
    const double dt = 0.05;
    double previous = user.vx;
    bool intermediate = false, stopped = false;
    for (int tick = 0; tick < 200; ++tick) {
      const double gap = body_scene_gap(world, body, drive.pose);
      ASSERT_GT(gap, 0.0);
      EXPECT_LE(drive.v * drive.v, 2.0 * lp.accel * gap) << "tick " << tick;
      const Plan plan = drive.tick(user, dt);
      const double v = plan.found ? plan.twist.vx : 0.0;
      SCOPED_TRACE("tick " + std::to_string(tick) + " gap " + std::to_string(gap) + " v " + std::to_string(v));
      EXPECT_LE(v, previous + 1e-9);
      EXPECT_LE(v * v, 2.0 * lp.accel * gap);
      EXPECT_LE(v * v, 2.0 * lp.accel * plan.free_distance + 1e-12);  // it stops within what it claims
      EXPECT_LE(v * lp.time_to_collision, gap);
      intermediate = intermediate || (v > 0.1 && v < 0.4);
      previous = v;
      if (v == 0.0 && drive.v == 0.0) {
        stopped = true;
        break;
      }
    }
    if (ttc > 0.0) {
      EXPECT_TRUE(intermediate);  // without it, a braking stop from near full speed
    }
    ASSERT_TRUE(stopped);
    EXPECT_GT(drive.least_gap, 0.0);
    const double bound = lp.step + mp.resolution + lp.safety_margin + (std::sqrt(2.0) - 0.5) * mp.resolution +
                         circles_bulge(planner.footprint(), body);
    EXPECT_LT(body_scene_gap(world, body, drive.pose), bound);
  }
}

// Free space, every cell known free (a laser that sees all round, nothing in range): the plan is
// the push. A straight push toward a goal at or beyond the reach gives exactly the push, straight
// (wz = 0), unlimited, with every candidate admissible; from rest, the same direction at the
// dynamic window's top, accel window_time. A turning push is followed in speed, in sense, and in
// curvature to within one sample of the candidates' grid.
TEST(LocalPlanner, FreeSpacePassesThePush) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  scan(map, Scene{}, 0.0, all_round());
  for (CellState c : map.cells()) ASSERT_EQ(c, CellState::kFree);
  const Twist user{0.4, 0.0, 0.0};
  for (double length : {lp.reach, 2.5}) {
    SCOPED_TRACE("goal " + std::to_string(length) + " m ahead");
    const Plan plan = planner.plan(map, user, user, straight_goal(length));
    ASSERT_TRUE(plan.found);
    EXPECT_EQ(plan.twist.vx, user.vx);
    EXPECT_EQ(plan.twist.vy, 0.0);
    EXPECT_EQ(plan.twist.wz, 0.0);
    EXPECT_FALSE(plan.limited);
    EXPECT_EQ(plan.evaluated, lp.curvature_samples * lp.return_samples);
    EXPECT_EQ(plan.admissible, plan.evaluated);
    EXPECT_EQ(plan.free_distance, lp.reach);
    const Plan start = planner.plan(map, Twist{}, user, straight_goal(length));
    ASSERT_TRUE(start.found);
    EXPECT_NEAR(start.twist.vx, lp.accel * lp.window_time, 1e-12);
    EXPECT_EQ(start.twist.wz, 0.0);
  }
  const double spacing = 2.0 / lp.min_turn_radius / (lp.curvature_samples - 1);
  for (double k : {1.0, -1.0, 0.4, 2.0}) {
    SCOPED_TRACE("push curvature " + std::to_string(k));
    const Twist turn{0.4, 0.0, 0.4 * k};
    const Plan plan = planner.plan(map, turn, turn, arc_goal(k, lp.reach));
    ASSERT_TRUE(plan.found);
    EXPECT_EQ(plan.twist.vx, turn.vx);
    EXPECT_GT(plan.twist.wz * k, 0.0);
    EXPECT_LE(std::abs(plan.twist.wz / plan.twist.vx - k), spacing + 1e-9);
  }
}

// (Once a bug: with the goal nearer than `reach`, d_goal was scored at the end of the 2 m shape, and a swerve that curled back onto the goal beat the shape that follows the push.)
TEST(LocalPlanner, FreeSpacePassesAGentlePush) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  scan(map, Scene{}, 0.0, all_round());
  const double spacing = 2.0 / lp.min_turn_radius / (lp.curvature_samples - 1);
  for (double length : {1.0, 1.5}) {
    for (double k : {0.0, 0.4, 1.0}) {
      SCOPED_TRACE("goal at " + std::to_string(length) + " m on curvature " + std::to_string(k));
      const Twist user{0.4, 0.0, 0.4 * k};
      const Plan plan = planner.plan(map, user, user, arc_goal(k, length));
      ASSERT_TRUE(plan.found);
      EXPECT_EQ(plan.twist.vx, user.vx);
      EXPECT_LE(std::abs(plan.curvature - k), k == 0.0 ? 1e-12 : spacing + 1e-9);
    }
  }
}

// A post on the centre line, a wall on one side leaving too narrow a gap there (0.4 m for a
// 0.63 m wide body), room on the other: the closed loop (see Drive) in both mirror images.
struct PassRun {
  double least_gap = 0.0, slowest_command = 1.0, slowest_motion = 1.0, excursion = 0.0, wrong_way = 0.0, end_x = 0.0;
  int stop_commands = 0;
};
PassRun pass_the_post(double side, double post_x, double post_r) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  const RobotBody body = body_of(geometry, lp);
  LocalPlanner planner(geometry, mp, lp);
  OccupancyMap map(mp);
  Scene world;
  world.circles.push_back({{post_x, 0.0}, post_r});
  world.segments.push_back({{-1.0, -0.6 * side}, {6.0, -0.6 * side}});
  Drive drive{lp, planner, map, world, body};
  drive.v = 0.5;
  PassRun run;
  for (int tick = 0; tick < 160; ++tick) {
    const Plan plan = drive.tick({0.5, 0.0, 0.0}, 0.05);
    const double v = plan.found ? plan.twist.vx : 0.0;
    run.slowest_command = std::min(run.slowest_command, v);
    run.stop_commands += v == 0.0;
    run.slowest_motion = std::min(run.slowest_motion, drive.v);
    run.excursion = std::max(run.excursion, side * drive.pose.y);
    run.wrong_way = std::max(run.wrong_way, -side * drive.pose.y);
  }
  run.least_gap = drive.least_gap;
  run.end_x = drive.pose.x;
  return run;
}

// The platform goes around on the free side (its lateral excursion is to that side, at least the
// post's radius plus the chassis half width, never toward the wall) instead of stopping in front,
// keeps moving (it never brakes below half the push: a block of more than a few ticks would
// bring it to rest), never touches anything (exact distances to the scene), and is past the post
// at the end.
TEST(LocalPlanner, ObstacleOnTheCentreLineIsPassedOnTheFreeSide) {
  const LocalPlannerParams lp;
  for (double side : {1.0, -1.0}) {
    SCOPED_TRACE(side > 0.0 ? "free to the left" : "free to the right");
    const double post_x = 1.5, post_r = 0.2;
    const PassRun run = pass_the_post(side, post_x, post_r);
    EXPECT_GT(run.least_gap, 0.0);
    EXPECT_GE(run.slowest_motion, 0.25);
    EXPECT_GE(run.excursion, post_r + lp.chassis_half_y);
    EXPECT_LT(run.wrong_way, 0.05);
    EXPECT_GT(run.end_x, post_x + 1.0);
  }
}

// BUG (known limitation, issue 12's closing note): the map's clearance is conservative by up to
// ~0.14 m near a return (the return's cell centre may lie 7 cm nearer than the return, and half a
// diagonal is subtracted again), so passing the post, where the real front-right wheel is 0.22 m
// clear and 0.19 m after a 5 cm step, every shape but the hardest turn away collides at its first
// half-step by the map: one stop command at 0.45 m/s (tick 29: pose 0.71, +-0.18, +-0.58 rad),
// recovered at the next tick. Fix: refine clearances near returns with the returns' own points.
TEST(LocalPlanner, DISABLED_ObstacleOnTheCentreLineIsPassedWithoutAStopCommand) {
  const LocalPlannerParams lp;
  for (double side : {1.0, -1.0}) {
    SCOPED_TRACE(side > 0.0 ? "free to the left" : "free to the right");
    const PassRun run = pass_the_post(side, 1.5, 0.2);
    EXPECT_EQ(run.stop_commands, 0);
    EXPECT_GT(run.slowest_command, lp.min_speed);
  }
}

// Unknown space is never assumed free. A map that has never had a scan, one whose last scan was
// rejected (empty, or every beam invalid), is unknown all round (but under the robot): pushed
// from rest or while moving, the plan is a stop with no admissible shape. A scan whose beams
// within 40 degrees of straight ahead are invalid leaves unknown cells in view where the robot
// would go (beyond the disc taken as seen free at the first scan): one step along any arc of
// Mode 1 would put the real body on one of them (brute force), so the plan is a stop too,
// moving or not.
TEST(LocalPlanner, UnknownSpaceIsNeverAssumedFree) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  const RobotBody body = body_of(geometry, lp);
  const Twist push{0.4, 0.0, 0.0};
  OccupancyMap never(mp);
  OccupancyMap empty(mp);
  ASSERT_FALSE(empty.update(ScanView{}, 0.0).accepted);
  OccupancyMap invalid(mp);
  const std::vector<double> nan_ranges(ScanGeometry{}.count, kNaN);
  ASSERT_FALSE(invalid.update(view_of(nan_ranges), 0.0).accepted);
  for (const OccupancyMap* map : {&never, &empty, &invalid}) {
    for (const Twist& current : {Twist{}, push}) {
      const Plan plan = planner.plan(*map, current, push, straight_goal(1.5));
      EXPECT_FALSE(plan.found);
      EXPECT_EQ(plan.admissible, 0);
      EXPECT_EQ(plan.twist.vx, 0.0);
      EXPECT_EQ(plan.twist.wz, 0.0);
    }
  }
  OccupancyMap wedge(mp);
  std::vector<double> r(ScanGeometry{}.count, forceguide::testing::kNoReturn);
  for (std::size_t b = 0; b < r.size(); ++b)
    if (std::abs(ScanGeometry{}.bearing(b)) <= 40.0 * kPi / 180.0 + 1e-9) r[b] = kNaN;
  ASSERT_TRUE(wedge.update(view_of(r), 0.0).accepted);
  // Again once the initial disc's trust in view (shadow_memory_time) has run out.
  ASSERT_TRUE(wedge.update(view_of(r), mp.shadow_memory_time + 1.0).accepted);
  const std::vector<std::uint8_t> blocking = blocking_cells(wedge, ScanGeometry{}, true);
  ASSERT_EQ(wedge.cell(wedge.cells_per_side() / 2 + 5, wedge.cells_per_side() / 2), CellState::kUnknown);
  ASSERT_GT(body_gap(wedge, blocking, body, Pose{}, 0.5), 0.0);  // clear where it stands
  for (double k = -1.0 / lp.min_turn_radius; k <= 1.0 / lp.min_turn_radius + 1e-9; k += 0.05)
    ASSERT_EQ(body_gap(wedge, blocking, body, twist_pose({1.0, 0.0, k}, lp.step), 0.5), 0.0) << "curvature " << k;
  for (const Twist& current : {Twist{}, push}) {
    const Plan plan = planner.plan(wedge, current, push, straight_goal(1.5));
    EXPECT_FALSE(plan.found);
    EXPECT_EQ(plan.twist.vx, 0.0);
    EXPECT_EQ(plan.twist.wz, 0.0);
  }
}

// From rest, a wall 0.13 m ahead of the wheels: every candidate's first rolled-out pose, one
// step ahead whatever its curvature, already overlaps the wall's cell (checked by the brute
// force on constant arcs over the whole curvature range), so every free distance is zero and no
// speed above min_speed leaves it: no admissible shape, and the command is a stop (which
// SharedControl flags as blocked; see its tests).
TEST(LocalPlanner, StopForcedByObstaclesFindsNoShape) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  LocalPlanner planner(geometry, mp, lp);
  const RobotBody body = body_of(geometry, lp);
  OccupancyMap map(mp);
  Scene wall;
  wall.segments.push_back({{0.45, -5.0}, {0.45, 5.0}});
  scan(map, wall);
  const std::vector<std::uint8_t> blocking = blocking_cells(map, ScanGeometry{}, true);
  ASSERT_GT(body_gap(map, blocking, body, Pose{}, 0.5), 0.0);  // clear where it stands
  for (double k = -1.0 / lp.min_turn_radius; k <= 1.0 / lp.min_turn_radius + 1e-9; k += 0.05)
    ASSERT_EQ(body_gap(map, blocking, body, twist_pose({1.0, 0.0, k}, lp.step), 0.5), 0.0) << "curvature " << k;
  const Plan plan = planner.plan(map, Twist{}, Twist{0.4, 0.0, 0.0}, straight_goal(1.5));
  EXPECT_FALSE(plan.found);
  EXPECT_EQ(plan.evaluated, lp.curvature_samples * lp.return_samples);
  EXPECT_EQ(plan.admissible, 0);
  EXPECT_EQ(plan.twist.vx, 0.0);
  EXPECT_EQ(plan.twist.wz, 0.0);
}

// The wavefronts against the reference Dijkstra above, on random small maps (3 m, 30 x 30
// cells: obstacles, their shadows and the unseen rear unknown, in half of them a wedge of
// invalid beams), for unknown_cost 1, 3 and 5, blocked_cost 10 and 50, traversable 0.2 and
// 0.3 m, squeeze 0.1 m less or none (whole cells, where "within" is unambiguous): the goal and
// path distances at every cell centre are the reference's shortest ways -- one step a free
// cell, unknown_cost an unknown one, squeeze_cost a tight one, blocked_cost one within squeeze
// of an occupied cell.
TEST(LocalPlanner, WavefrontMatchesAReferenceDijkstra) {
  OccupancyMapParams mp;
  mp.size = 3.0;
  const Geometry geometry = forceguide::azimut3_geometry();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  FieldCheck check;
  int trial = 0;
  for (int unknown_cost : {1, 3, 5})
    for (int blocked_cost : {10, 50})
      for (double traversable : {0.2, 0.3})
        for (int k = 0; k < 3; ++k, ++trial) {
          LocalPlannerParams lp;
          lp.unknown_cost = unknown_cost;
          lp.blocked_cost = blocked_cost;
          lp.traversable = traversable;
          lp.squeeze = k == 1 ? traversable : traversable - 0.1;  // a tight band, or none
          lp.squeeze_cost = k == 2 ? 5 : 2;
          lp.blocked_cost = std::max(blocked_cost, std::max(unknown_cost, lp.squeeze_cost));
          LocalPlanner planner(geometry, mp, lp);
          OccupancyMap map(mp);
          std::vector<double> r = ranges_of(random_scene(rng, 5, 2, 0.55, 1.4), mp);
          if (trial % 2 == 1) {
            const auto first = static_cast<std::size_t>(unit(rng) * 240.0);
            for (std::size_t b = first; b < std::min(r.size(), first + 25); ++b) r[b] = kNaN;
          }
          ASSERT_TRUE(map.update(view_of(r), 0.0).accepted);
          const PushGoal goal = point_goal({1.3 * sym(rng), 1.3 * sym(rng)});
          planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, goal);
          check_fields(planner, map, lp, goal, check,
                       "trial " + std::to_string(trial) + " unknown_cost " + std::to_string(unknown_cost) +
                           " blocked_cost " + std::to_string(blocked_cost));
        }
  EXPECT_GT(check.compared, 40000);
  EXPECT_EQ(check.fallback, 0);
}

// The largest costs the defaults meet (a goal behind a wall across the whole default map, its
// band crossed at blocked_cost 50; unknown_cost at its largest valid value, 20, on random maps):
// the fields are still the exact shortest ways, not the bound the bucket queue falls back to
// past its last bucket.
TEST(LocalPlanner, WavefrontIsExactForTheLargestCosts) {
  const OccupancyMapParams mp;
  const Geometry geometry = forceguide::azimut3_geometry();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> sym(-1.0, 1.0);
  FieldCheck check;
  {
    LocalPlannerParams lp;
    lp.max_detour = 1e9;  // the field itself is checked, not the detour's fallback
    LocalPlanner planner(geometry, mp, lp);
    OccupancyMap map(mp);
    Scene wall;
    wall.segments.push_back({{1.0, -5.0}, {1.0, 5.0}});
    scan(map, wall);
    const PushGoal behind = point_goal({2.0, 0.3});
    planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, behind);
    check_fields(planner, map, lp, behind, check, "wall");
    const std::vector<double> ref = reference_field(map, lp, behind, false);
    const int h = map.cells_per_side() / 2;
    EXPECT_GT(ref[static_cast<std::size_t>(h * map.cells_per_side() + h)], 10.0);  // the band's price
  }
  for (int k = 0; k < 6; ++k) {
    LocalPlannerParams lp;
    lp.unknown_cost = 20;
    lp.max_detour = 1e9;
    LocalPlanner planner(geometry, mp, lp);
    OccupancyMap map(mp);
    scan(map, random_scene(rng, 8, 2, 0.6, 2.2));
    const PushGoal goal = point_goal({2.0 * sym(rng), 2.0 * sym(rng)});
    planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, goal);
    check_fields(planner, map, lp, goal, check, "map " + std::to_string(k));
  }
  EXPECT_GT(check.compared, 30000);
  EXPECT_EQ(check.fallback, 0);
}

// The least half width of the robot in any heading: the wheels' swept discs about their
// steering axes (annex A: the contact point turns about A_i at L_arm, the tyre's half width
// further out and its radius along the rolling direction) or the chassis, with the wheels along
// x (Mode 1), computed here from the geometry.
double half_width_over_the_wheels(const Geometry& g, const LocalPlannerParams& p) {
  double half = p.chassis_half_y;
  for (const auto& w : g.wheels) half = std::max(half, std::abs(w.axis.y) + std::hypot(w.arm + 0.5 * p.wheel_width, g.wheel_radius));
  return half;
}

// A wall across at x = 1.2 m with a doorway centred on a cell boundary (y = 0.1 m: the grid,
// centred on P, has cell centres at 0.05 and 0.15): the goal behind it, 3.4 m ahead. A doorway
// the robot's width and the 5 cm margin pass with 1 cm more a side is a way: the fields lead
// through it (the goal distance at P is the wavefront's, longer than the straight line by the
// premiums of its tight and unknown cells, not the straight-line fallback). One narrower than
// the robot over its wheels is no way: the fields fall back to straight lines and the plan
// slows and stops in front. (Until session 7 the first was shut too: every cell centre within
// 0.35 m of the jambs blocked, and no centre of the doorway lies 0.35 m from both.)
TEST(LocalPlanner, ADoorwayWithACentimetreToSpareIsAWayAndANarrowerOneIsNot) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  const Geometry geometry = forceguide::azimut3_geometry();
  const double half = half_width_over_the_wheels(geometry, lp);
  const double fits = 2.0 * (half + lp.safety_margin + 0.01), narrow = 2.0 * half - 0.01;
  for (double width : {fits, narrow}) {
    SCOPED_TRACE("doorway " + std::to_string(width) + " m wide");
    LocalPlanner planner(geometry, mp, lp);
    OccupancyMap map(mp);
    Scene wall;
    wall.segments.push_back({{1.2, -5.0}, {1.2, 0.1 - 0.5 * width}});
    wall.segments.push_back({{1.2, 0.1 + 0.5 * width}, {1.2, 5.0}});
    scan(map, wall, 0.0, forceguide::testing::fine_scan());
    const PushGoal goal = point_goal({3.4, 0.1});
    planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, goal);
    const double straight = std::hypot(3.4, 0.1), at_p = planner.goal_distance(map, 0.0, 0.0);
    if (width == fits) {
      EXPECT_GT(at_p, straight + 0.05);  // the field's, with its premiums
      EXPECT_LT(at_p, straight + 5.0);   // no obstacle band crossed (one costs 2 x 0.29 m x 50)
    } else {
      EXPECT_EQ(at_p, straight);  // the straight-line fallback
    }
  }
}

// A goal 1.5 m deep in a post's shadow: the way around the post is 0.5 m longer than the straight
// line (around it at the post's radius plus traversable and a cell: 2 legs), well within
// max_detour, so the fields lead around it. The unknown cells of the shadow that the way crosses
// are a premium, not a detour. (Until session 7 the detour was the field's cost, those cells at
// 3x: here more than 1.5 m, and the planner scored the shapes by straight lines, swerving too late:
// 16 of the 19 random corridors it failed, `forceguide sim corridor --random 200`.)
TEST(LocalPlanner, AGoalInAnObstaclesShadowIsReachedAroundItNotCountedAsADetour) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  Scene post;
  const double post_x = 0.9, post_r = 0.35, goal_x = 3.4;
  post.circles.push_back({{post_x, 0.0}, post_r});
  scan(map, post, 0.0, forceguide::testing::fine_scan());
  const double aside = post_r + lp.traversable + 0.1;
  const double around = std::hypot(post_x, aside) + std::hypot(goal_x - post_x, aside);
  ASSERT_LT(around - goal_x, lp.max_detour - 0.5);
  // The shadow is wider than the goal's seeds there: the way crosses unknown cells.
  ASSERT_GT(goal_x * std::tan(std::asin(post_r / post_x)), 0.5 + 0.5);
  planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, point_goal({goal_x, 0.0}));
  EXPECT_GT(planner.goal_distance(map, 0.0, 0.0), goal_x + 0.05);  // the field's, not the fallback
  // ... and the field leads around: beside the post it is lower than in front of it.
  EXPECT_LT(planner.goal_distance(map, post_x, aside), planner.goal_distance(map, post_x - post_r - 0.2, 0.0));
}

// A wall across 1 m ahead whose end is 1.6 m aside: the way round its end is longer than the
// straight line by more than max_detour (its geometry, from the end's position), so the push does
// not mean it: the fields fall back to straight lines (the thesis's answer: stop in front).
TEST(LocalPlanner, AWayRoundAWallsFarEndIsADetourThePushDoesNotMean) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  Scene wall;
  const double wall_x = 1.0, end_y = 1.6, goal_x = 3.4;
  wall.segments.push_back({{wall_x, -5.0}, {wall_x, end_y}});
  scan(map, wall, 0.0, forceguide::testing::fine_scan());
  const double round = std::hypot(wall_x, end_y + lp.squeeze) + std::hypot(goal_x - wall_x, end_y + lp.squeeze);
  ASSERT_GT(round - goal_x, lp.max_detour);  // the shortest way round, for P's centre
  planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, point_goal({goal_x, 0.0}));
  EXPECT_EQ(planner.goal_distance(map, 0.0, 0.0), goal_x);
}

// No seed for a wavefront (the goal, or the whole path, off the grid): the distances fall back
// to straight lines, to the goal and to the nearest path point (0 with no path at all), as
// documented.
TEST(LocalPlanner, GoalOffTheGridFallsBackToStraightLines) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  std::mt19937 rng(2);
  scan(map, random_scene(rng, 6, 2, 0.7, 2.0));
  PushGoal far;
  far.point = {10.0, -3.0};
  for (int i = 0; i < 5; ++i) far.path[far.path_size++] = {6.0 + i, -3.0};
  planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, far);
  FieldCheck check;
  check_fields(planner, map, lp, far, check, "off the grid");
  EXPECT_EQ(check.fallback, 2);
  PushGoal no_path;
  no_path.point = {-9.0, 0.0};
  planner.plan(map, Twist{0.3, 0.0, 0.0}, Twist{0.3, 0.0, 0.0}, no_path);
  EXPECT_NEAR(planner.goal_distance(map, 0.5, 0.5), std::hypot(9.5, 0.5), 1e-12);
  EXPECT_EQ(planner.path_distance(map, 0.5, 0.5), 0.0);
}

// Each invalid parameter is rejected at construction, naming the field (validate()'s names).
TEST(LocalPlanner, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      LocalPlannerParams p;
      change(p);
      LocalPlanner planner(forceguide::azimut3_geometry(), OccupancyMapParams{}, p);
    };
  };
  expect_invalid(with([](LocalPlannerParams& p) { p.curvature_samples = 0; }), "LocalPlannerParams.curvature_samples");
  expect_invalid(with([](LocalPlannerParams& p) { p.curvature_samples = 202; }), "LocalPlannerParams.curvature_samples");
  expect_invalid(with([](LocalPlannerParams& p) { p.return_samples = 0; }), "LocalPlannerParams.return_samples");
  expect_invalid(with([](LocalPlannerParams& p) { p.return_samples = 52; }), "LocalPlannerParams.return_samples");
  expect_invalid(with([](LocalPlannerParams& p) { p.switch_distance = 0.0; }), "LocalPlannerParams.switch_distance");
  expect_invalid(with([](LocalPlannerParams& p) { p.switch_distance = 2.5; }), "LocalPlannerParams.switch_distance");
  expect_invalid(with([](LocalPlannerParams& p) { p.reach = -1.0; }), "LocalPlannerParams.reach");
  expect_invalid(with([](LocalPlannerParams& p) { p.step = 0.0; }), "LocalPlannerParams.step");
  expect_invalid(with([](LocalPlannerParams& p) { p.step = 0.0005; }), "LocalPlannerParams.step");  // > 2000 poses
  expect_invalid(with([](LocalPlannerParams& p) { p.step = 0.2; }), "LocalPlannerParams.step");  // > r_min / 4
  expect_invalid(with([](LocalPlannerParams& p) { p.horizon = 0.0; }), "LocalPlannerParams.horizon");
  expect_invalid(with([](LocalPlannerParams& p) { p.sim_dt = 0.0; }), "LocalPlannerParams.sim_dt");
  expect_invalid(with([](LocalPlannerParams& p) { p.sim_dt = 0.001; }), "LocalPlannerParams.sim_dt");
  expect_invalid(with([](LocalPlannerParams& p) { p.accel = 0.0; }), "LocalPlannerParams.accel");
  expect_invalid(with([](LocalPlannerParams& p) { p.window_time = -0.1; }), "LocalPlannerParams.window_time");
  expect_invalid(with([](LocalPlannerParams& p) { p.min_turn_radius = 0.0; }), "LocalPlannerParams.min_turn_radius");
  expect_invalid(with([](LocalPlannerParams& p) { p.curvature_rate = 0.0; }), "LocalPlannerParams.curvature_rate");
  expect_invalid(with([](LocalPlannerParams& p) { p.time_to_collision = -0.1; }), "LocalPlannerParams.time_to_collision");
  expect_invalid(with([](LocalPlannerParams& p) { p.safety_margin = -0.01; }), "LocalPlannerParams.safety_margin");
  expect_invalid(with([](LocalPlannerParams& p) { p.chassis_half_x = 0.0; }), "LocalPlannerParams.chassis_half_x");
  expect_invalid(with([](LocalPlannerParams& p) { p.chassis_half_y = -0.2; }), "LocalPlannerParams.chassis_half_y");
  expect_invalid(with([](LocalPlannerParams& p) { p.wheel_width = -0.01; }), "LocalPlannerParams.wheel_width");
  expect_invalid(with([](LocalPlannerParams& p) { p.traversable = -0.1; }), "LocalPlannerParams.traversable");
  expect_invalid(with([](LocalPlannerParams& p) { p.traversable = 0.61; }), "LocalPlannerParams.traversable");  // > clearance_cap
  expect_invalid(with([](LocalPlannerParams& p) { p.squeeze = -0.01; }), "LocalPlannerParams.squeeze");
  expect_invalid(with([](LocalPlannerParams& p) { p.squeeze = 0.36; }), "LocalPlannerParams.squeeze");  // > traversable
  expect_invalid(with([](LocalPlannerParams& p) { p.squeeze_cost = 0; }), "LocalPlannerParams.squeeze_cost");
  expect_invalid(with([](LocalPlannerParams& p) { p.squeeze_cost = 21; }), "LocalPlannerParams.squeeze_cost");
  expect_invalid(with([](LocalPlannerParams& p) { p.unknown_cost = 0; }), "LocalPlannerParams.unknown_cost");
  expect_invalid(with([](LocalPlannerParams& p) { p.unknown_cost = 21; }), "LocalPlannerParams.unknown_cost");
  expect_invalid(with([](LocalPlannerParams& p) { p.blocked_cost = 2; }), "LocalPlannerParams.blocked_cost");  // < unknown_cost
  expect_invalid(with([](LocalPlannerParams& p) { p.blocked_cost = 201; }), "LocalPlannerParams.blocked_cost");
  expect_invalid(with([](LocalPlannerParams& p) { p.max_detour = -0.1; }), "LocalPlannerParams.max_detour");
  expect_invalid(with([](LocalPlannerParams& p) { p.stop_distance = -0.1; }), "LocalPlannerParams.stop_distance");
  expect_invalid(with([](LocalPlannerParams& p) { p.c_d_goal = -1.0; }), "LocalPlannerParams.c_d_goal");
  expect_invalid(with([](LocalPlannerParams& p) { p.c_d_path = -1.0; }), "LocalPlannerParams.c_d_path");
  expect_invalid(with([](LocalPlannerParams& p) { p.c_speed = -1.0; }), "LocalPlannerParams.c_speed");
  expect_invalid(with([](LocalPlannerParams& p) { p.c_steer = -1.0; }), "LocalPlannerParams.c_steer");
  expect_invalid(with([](LocalPlannerParams& p) { p.c_clearance = -1.0; }), "LocalPlannerParams.c_clearance");
  expect_invalid(with([](LocalPlannerParams& p) { p.comfort = -0.1; }), "LocalPlannerParams.comfort");
  expect_invalid(with([](LocalPlannerParams& p) { p.min_speed = -0.1; }), "LocalPlannerParams.min_speed");
  expect_invalid(with([](LocalPlannerParams& p) { p.accel = kNaN; }), "LocalPlannerParams.accel");
}

// A goal whose path_size claims more points than a PushGoal holds (a caller's, not the
// intent's): the planner reads no further than the array (the fuzzer found the read past its
// end, which ASan reports), and plans as for the path it does hold.
TEST(LocalPlanner, AGoalClaimingMorePathPointsThanItHoldsIsReadWithinBounds) {
  const OccupancyMapParams mp;
  const LocalPlannerParams lp;
  LocalPlanner planner(forceguide::azimut3_geometry(), mp, lp);
  OccupancyMap map(mp);
  scan(map, Scene{}, 0.0, all_round());
  const Twist user{0.4, 0.0, 0.0};
  forceguide::PushGoal goal = straight_goal(2.5);
  forceguide::PushGoal lying = goal;
  lying.path_size = forceguide::kMaxPathPoints + 7;
  for (std::size_t j = goal.path_size; j < forceguide::kMaxPathPoints; ++j) lying.path[j] = goal.path[goal.path_size - 1];
  const Plan a = planner.plan(map, user, user, lying);
  EXPECT_TRUE(a.found);
  EXPECT_EQ(a.twist.vx, user.vx);
}
