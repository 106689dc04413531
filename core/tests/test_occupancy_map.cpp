// Tests of the OccupancyMap (thesis section 4.5.5, fig. 4.10) against scenes ray-cast by hand
// (scan_support.hpp). Default map: 10 cm cells, 50 x 50 cells centred on P (cell centres at
// -2.45 + 0.1 i), the laser at (0.27, 0) heading +x, footprint |x|, |y| <= 0.32 (the 6 x 6
// cells of centres within +-0.25), scans of 271 beams over +-135 degrees. Expectations:
//   - classification: nearer than the return along the beam that covers a cell -> free, at the
//     return -> occupied, beyond it or outside the field of view -> unknown, under the
//     footprint -> free (the oracle's bounds are derived in check_classification);
//   - memory: obstacles are kept in the odometry frame, so after a motion they sit at their
//     world position seen from the new pose (a constant twist moves the robot along the circle
//     (v sin(wt)/w, v (1 - cos wt)/w) and turns it by wt), until memory_time has passed;
//   - distance field: distance between cell centres to the nearest blocking cell (occupied,
//     unknown inside the field of view, or any unknown after a rejected scan; outside the grid
//     too), less half a cell's diagonal, exact up to clearance_cap.
#include <gtest/gtest.h>

#include "scan_support.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "forceguide/occupancy_map.hpp"

namespace {

using forceguide::CellState;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::ScanStats;
using forceguide::ScanView;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::testing::blocking_cells;
using forceguide::testing::cell_centre;
using forceguide::testing::fine_scan;
using forceguide::testing::fov_depth;
using forceguide::testing::into_frame;
using forceguide::testing::kNoReturn;
using forceguide::testing::laser_bearing;
using forceguide::testing::Pose;
using forceguide::testing::random_scene;
using forceguide::testing::ranges_of;
using forceguide::testing::ScanGeometry;
using forceguide::testing::Scene;
using forceguide::testing::twist_pose;
using forceguide::testing::view_of;

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfDiagonal = 0.70710678118654752;  // of a cell, in cells

const ScanStats& scan(OccupancyMap& map, const Scene& scene, double time, const ScanGeometry& g = {}) {
  const std::vector<double> r = ranges_of(scene, map.params(), g);
  return map.update(view_of(r, g), time);
}

CellState state_at(const OccupancyMap& map, double x, double y) {
  const double res = map.params().resolution;
  return map.cell(static_cast<int>(std::floor((x - map.origin()) / res)),
                  static_cast<int>(std::floor((y - map.origin()) / res)));
}

bool under_footprint(const OccupancyMapParams& p, Vec2 c) {
  return std::abs(c.x) <= p.footprint_half_x && std::abs(c.y) <= p.footprint_half_y;
}

struct Tally {
  int free = 0, band = 0, occupied = 0, shadow = 0, unseen = 0, footprint = 0;
};

// Checks every cell whose state the scene decides, and counts them. Bounds: the beam covering
// a cell is within half an increment of its bearing, and the median window around that beam
// within 2.5 increments, so the filtered range r lies between the least and the largest raw
// range of the beams within 2.5 increments (a no return counting as max_range). Then the
// centre at distance d from the laser is free if d < r_min - res/2 and, when all of those beams
// hit, unknown if d > r_max + res/2, and occupied (at the return) if r_max - res/2 < d <
// r_min + res/2. For free and unknown, cells within 0.15 m of an outline are left out (a return
// there marks its cell occupied whatever the beam covering it says), and so are cells within
// one increment of the field of view's edges. Occupied too: the cell holding a beam's return,
// wherever the median puts it between the least and largest raw range of its 5-beam window
// (checked when both ends of that stretch of the beam lie in one cell).
Tally check_classification(const OccupancyMap& map, const Scene& scene, const ScanGeometry& g) {
  const OccupancyMapParams& p = map.params();
  const std::vector<double> raw = ranges_of(scene, p, g);
  const double half = 0.5 * p.resolution, inc = g.increment;
  auto clamped = [&p](double r) { return std::min(r, p.max_range); };
  Tally t;
  const int n = map.cells_per_side();
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      const Vec2 c = cell_centre(map, ix, iy);
      const CellState s = map.cell(ix, iy);
      const std::string where = "cell (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ")";
      if (under_footprint(p, c)) {
        EXPECT_EQ(s, CellState::kFree) << where << " under the footprint";
        ++t.footprint;
        continue;
      }
      const double depth = fov_depth(p, g, c);
      const bool near_outline = scene.distance_to_outline(c) < 0.15;
      if (depth < -inc && !near_outline) {
        // Out of view: unknown, but for the disc taken as seen free at the first scan.
        const bool initial = std::hypot(c.x, c.y) <= p.initial_free_radius;
        EXPECT_EQ(s, initial ? CellState::kFree : CellState::kUnknown) << where << " outside the field of view";
        ++t.unseen;
        continue;
      }
      if (depth < inc) continue;
      const double bearing = laser_bearing(p, c);
      double r_min = kNoReturn, r_max = 0.0;
      for (std::size_t b = 0; b < g.count; ++b) {
        if (std::abs(g.bearing(b) - bearing) > 2.5 * inc + 1e-12) continue;
        r_min = std::min(r_min, clamped(raw[b]));
        r_max = std::max(r_max, clamped(raw[b]));
      }
      const double d = std::hypot(c.x - p.laser_position.x, c.y - p.laser_position.y);
      if (r_max < p.max_range && d > r_max - half + 1e-5 && d < r_min + half - 1e-5) {
        EXPECT_EQ(s, CellState::kOccupied) << where << " at the return " << r_min << " to " << r_max;
        ++t.band;
        continue;
      }
      if (near_outline) continue;
      if (d < r_min - half - 1e-6) {
        EXPECT_EQ(s, CellState::kFree) << where << " nearer than the return " << r_min;
        ++t.free;
      } else if (r_max < p.max_range && d > r_max + half + 1e-6) {
        EXPECT_EQ(s, CellState::kUnknown) << where << " beyond the return " << r_max;
        ++t.shadow;
      }
    }
  }
  auto locate = [&map, &p](double r, double a, int& ix, int& iy) {  // false within 1 mm of an edge
    const double x = p.laser_position.x + r * std::cos(a), y = p.laser_position.y + r * std::sin(a);
    const double fx = (x - map.origin()) / p.resolution, fy = (y - map.origin()) / p.resolution;
    ix = static_cast<int>(std::floor(fx));
    iy = static_cast<int>(std::floor(fy));
    return std::min({fx - ix, ix + 1 - fx, fy - iy, iy + 1 - fy}) * p.resolution > 1e-3;
  };
  for (std::size_t b = 2; b + 2 < g.count; ++b) {
    double lo = kNoReturn, hi = 0.0;
    for (std::size_t j = b - 2; j <= b + 2; ++j) {
      lo = std::min(lo, raw[j]);
      hi = std::max(hi, raw[j]);
    }
    if (!(hi < p.max_range)) continue;
    // The filtered return of beam b lies on its ray between ranges lo and hi: if both ends are
    // in one cell, that cell holds the return.
    const double a = p.laser_yaw + g.bearing(b);
    int ix = 0, iy = 0, jx = 0, jy = 0;
    if (!locate(lo, a, ix, iy) || !locate(hi, a, jx, jy) || ix != jx || iy != jy) continue;
    if (under_footprint(p, cell_centre(map, ix, iy))) continue;
    EXPECT_EQ(map.cell(ix, iy), CellState::kOccupied) << "return of beam " << b << " at range " << raw[b];
    ++t.occupied;
  }
  return t;
}

// Brute force over the whole grid: distance in cells from cell (ix, iy)'s centre to the
// nearest blocking cell's centre, the cells just outside the grid counting as blocking.
double brute_distance_cells(int n, const std::vector<std::uint8_t>& blocking, int ix, int iy) {
  int best = std::min({ix + 1, iy + 1, n - ix, n - iy});
  best *= best;
  for (int jy = 0; jy < n; ++jy)
    for (int jx = 0; jx < n; ++jx)
      if (blocking[static_cast<std::size_t>(jy * n + jx)])
        best = std::min(best, (jx - ix) * (jx - ix) + (jy - iy) * (jy - iy));
  return std::sqrt(static_cast<double>(best));
}

// clearance() at every interior cell centre and the raw distance field against the brute force:
// exact (float precision) while the distance is within clearance_cap, never above it, at
// least the cap beyond.
void check_distance_field(const OccupancyMap& map, const std::vector<std::uint8_t>& blocking) {
  const OccupancyMapParams& p = map.params();
  const int n = map.cells_per_side();
  const double cap_cells = p.clearance_cap / p.resolution;
  int exact = 0, capped = 0;
  for (int iy = 1; iy + 1 < n; ++iy) {
    for (int ix = 1; ix + 1 < n; ++ix) {
      const double d = brute_distance_cells(n, blocking, ix, iy);
      const Vec2 c = cell_centre(map, ix, iy);
      const double field = map.distance_cells()[static_cast<std::size_t>(iy * n + ix)];
      const double clearance = map.clearance(c.x, c.y);
      const double expected = std::max(0.0, (d - kHalfDiagonal) * p.resolution);
      if (d <= cap_cells + 1e-9) {
        ASSERT_NEAR(field, d, 1e-5) << "cell " << ix << ", " << iy;
        ASSERT_NEAR(clearance, expected, 1e-6) << "cell " << ix << ", " << iy;
        ++exact;
      } else {
        ASSERT_LE(field, d + 1e-5) << "cell " << ix << ", " << iy;
        ASSERT_GE(field, cap_cells - 1e-5) << "cell " << ix << ", " << iy;
        ASSERT_LE(clearance, expected + 1e-6) << "cell " << ix << ", " << iy;
        ASSERT_GE(clearance, p.clearance_cap - kHalfDiagonal * p.resolution - 1e-6) << "cell " << ix << ", " << iy;
        ++capped;
      }
    }
  }
  EXPECT_GT(exact, 100);
}

std::size_t count_state(const OccupancyMap& map, CellState s) {
  return static_cast<std::size_t>(std::count(map.cells().begin(), map.cells().end(), s));
}

}  // namespace

// A wall across the view 1.28 m ahead of the laser (x = 1.55, the middle of a cell column):
// nearer cells free, the wall's column occupied, the cells beyond it and those behind the
// laser (outside +-135 degrees) unknown, the footprint free. Hand cases first, then every cell.
TEST(OccupancyMap, WallAheadFreeBeforeOccupiedAtUnknownBeyond) {
  OccupancyMap map(OccupancyMapParams{});
  Scene wall;
  wall.segments.push_back({{1.55, -5.0}, {1.55, 5.0}});
  const ScanStats& stats = scan(map, wall, 0.0);
  ASSERT_TRUE(stats.accepted);
  EXPECT_EQ(stats.beams, 271u);
  EXPECT_EQ(stats.invalid, 0u);
  EXPECT_EQ(state_at(map, 1.05, 0.05), CellState::kFree);
  EXPECT_EQ(state_at(map, 1.55, 0.05), CellState::kOccupied);
  EXPECT_EQ(state_at(map, 1.55, -1.05), CellState::kOccupied);
  EXPECT_EQ(state_at(map, 2.05, 0.05), CellState::kUnknown);    // shadow
  EXPECT_EQ(state_at(map, -1.05, 0.05), CellState::kUnknown);   // bearing 178 deg: not seen
  EXPECT_EQ(state_at(map, -0.55, 1.55), CellState::kFree);      // bearing 118 deg, no return
  EXPECT_EQ(state_at(map, 0.05, 0.05), CellState::kFree);       // footprint
  const Tally t = check_classification(map, wall, {});
  EXPECT_GT(t.free, 800);
  EXPECT_GT(t.shadow, 300);
  EXPECT_GT(t.unseen, 50);
  EXPECT_GT(t.occupied, 40);
  EXPECT_GT(t.band, 10);
  EXPECT_EQ(t.footprint, 36);
}

// One round obstacle: free around it, occupied on its near side, unknown in its shadow only.
TEST(OccupancyMap, SingleObstacleCastsAnUnknownShadow) {
  OccupancyMap map(OccupancyMapParams{});
  Scene post;
  post.circles.push_back({{1.2, 0.6}, 0.25});
  ASSERT_TRUE(scan(map, post, 0.0).accepted);
  // The shadow is the cone behind the post: (2.35, 1.35) is within 0.01 m of the laser's ray
  // through its centre, y = 0.6 / 0.93 (x - 0.27); (2.35, -0.45) is 12 degrees off to the right.
  EXPECT_EQ(state_at(map, 2.35, 1.35), CellState::kUnknown);
  EXPECT_EQ(state_at(map, 2.35, -0.45), CellState::kFree);
  const Tally t = check_classification(map, post, {});
  EXPECT_GT(t.free, 1500);
  EXPECT_GT(t.shadow, 40);
  EXPECT_GT(t.unseen, 50);
  EXPECT_GT(t.occupied, 5);
}

// The same with the laser offset and turned in the robot frame: the classification follows the
// laser's own position and heading, the footprint stays centred on P.
TEST(OccupancyMap, ClassificationFollowsTheLaserMount) {
  OccupancyMapParams p;
  p.laser_position = {0.1, 0.15};
  p.laser_yaw = 0.4;
  OccupancyMap map(p);
  Scene scene;
  scene.circles.push_back({{1.2, 0.6}, 0.25});
  scene.segments.push_back({{-1.0, 1.9}, {1.5, 1.9}});
  scene.segments.push_back({{1.0, -2.2}, {2.2, -1.0}});  // at 45 degrees to the cells
  ASSERT_TRUE(scan(map, scene, 0.0).accepted);
  const Tally t = check_classification(map, scene, {});
  EXPECT_GT(t.free, 1000);
  EXPECT_GT(t.shadow, 40);
  EXPECT_GT(t.unseen, 50);
  EXPECT_GT(t.occupied, 5);
  EXPECT_EQ(t.footprint, 36);
}

// Returns from the robot's own body (inside the footprint) leave the footprint free.
TEST(OccupancyMap, FootprintIsFreeEvenWithReturnsInside) {
  OccupancyMap map(OccupancyMapParams{});
  Scene body;
  body.segments.push_back({{-0.3, 0.25}, {0.3, 0.25}});
  const ScanStats& stats = scan(map, body, 0.0);
  ASSERT_TRUE(stats.accepted);
  ASSERT_GT(stats.returns, 10u);
  const int n = map.cells_per_side();
  int inside = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix)
      if (under_footprint(map.params(), cell_centre(map, ix, iy))) {
        EXPECT_EQ(map.cell(ix, iy), CellState::kFree);
        ++inside;
      }
  EXPECT_EQ(inside, 36);
}

// move() integrates a constant twist exactly: 40 steps of (0.5, 0, 0.1) over 0.1 s end on the
// circle (v sin(wt)/w, v (1 - cos wt)/w) turned by wt = 0.4 rad; a lateral twist likewise.
TEST(OccupancyMap, MoveIntegratesTheTwistExactly) {
  OccupancyMap map(OccupancyMapParams{});
  for (int k = 0; k < 40; ++k) map.move({0.5, 0.0, 0.1}, 0.1);
  EXPECT_NEAR(map.odom_yaw(), 0.4, 1e-12);
  EXPECT_NEAR(map.odom_position().x, 5.0 * std::sin(0.4), 1e-12);
  EXPECT_NEAR(map.odom_position().y, 5.0 * (1.0 - std::cos(0.4)), 1e-12);
  OccupancyMap side(OccupancyMapParams{});
  side.move({0.0, 0.3, -0.5}, 2.0);  // (vx s - vy (1-c), vx (1-c) + vy s) / w with th = -1
  EXPECT_NEAR(side.odom_yaw(), -1.0, 1e-12);
  EXPECT_NEAR(side.odom_position().x, -0.3 * (1.0 - std::cos(-1.0)) / -0.5, 1e-12);
  EXPECT_NEAR(side.odom_position().y, 0.3 * std::sin(-1.0) / -0.5, 1e-12);
}

// An obstacle seen ahead at t = 0 is remembered in the odometry frame: after the robot has
// driven past it (4 s of (0.5, 0, 0.1)), it lies behind, outside the field of view, and a scan
// that sees nothing still has it occupied where its returns are seen from the new pose (within
// a cell's diagonal: the memory is kept per world cell), and nothing else; a scan after
// memory_time has forgotten it.
TEST(OccupancyMap, MemoryKeepsObstacleAtItsWorldPositionThenForgets) {
  OccupancyMap map(OccupancyMapParams{});
  Scene post;
  post.circles.push_back({{1.0, 0.6}, 0.1});
  const ScanGeometry g;
  const std::vector<double> raw = ranges_of(post, map.params(), g);
  ASSERT_TRUE(map.update(view_of(raw, g), 0.0).accepted);
  std::vector<Vec2> returns;  // robot frame at t = 0 = odometry frame
  for (std::size_t b = 0; b < g.count; ++b)
    if (raw[b] < map.params().max_range)
      returns.push_back({0.27 + raw[b] * std::cos(g.bearing(b)), raw[b] * std::sin(g.bearing(b))});
  ASSERT_GT(returns.size(), 10u);
  for (int k = 0; k < 40; ++k) map.move({0.5, 0.0, 0.1}, 0.1);
  const Pose now{5.0 * std::sin(0.4), 5.0 * (1.0 - std::cos(0.4)), 0.4};
  std::vector<Vec2> seen_from_now;
  for (const Vec2& q : returns) {
    seen_from_now.push_back(into_frame(now, q));
    ASSERT_LT(fov_depth(map.params(), g, seen_from_now.back()), -0.1) << "the scenario: behind the laser";
  }
  const std::vector<double> nothing(g.count, kNoReturn);
  ASSERT_TRUE(map.update(view_of(nothing, g), 4.0).accepted);
  const double reach = std::sqrt(2.0) * map.params().resolution + 0.01;
  auto nearest = [&map](Vec2 q) {
    double best = kNoReturn;
    for (int iy = 0; iy < map.cells_per_side(); ++iy)
      for (int ix = 0; ix < map.cells_per_side(); ++ix)
        if (map.cell(ix, iy) == CellState::kOccupied) {
          const Vec2 c = cell_centre(map, ix, iy);
          best = std::min(best, std::hypot(c.x - q.x, c.y - q.y));
        }
    return best;
  };
  for (const Vec2& q : seen_from_now) EXPECT_LT(nearest(q), reach) << "return at (" << q.x << ", " << q.y << ")";
  for (int iy = 0; iy < map.cells_per_side(); ++iy)
    for (int ix = 0; ix < map.cells_per_side(); ++ix) {
      if (map.cell(ix, iy) != CellState::kOccupied) continue;
      const Vec2 c = cell_centre(map, ix, iy);
      double best = kNoReturn;
      for (const Vec2& q : seen_from_now) best = std::min(best, std::hypot(c.x - q.x, c.y - q.y));
      EXPECT_LT(best, reach) << "occupied cell (" << c.x << ", " << c.y << ") is no remembered return";
    }
  EXPECT_GE(count_state(map, CellState::kOccupied), 2u);  // one return kept per world cell
  ASSERT_TRUE(map.update(view_of(nothing, g), map.params().memory_time + 0.5).accepted);
  EXPECT_EQ(count_state(map, CellState::kOccupied), 0u);
}

// A remembered obstacle that a later scan sees through (its cells now free) is forgotten: turned
// round so that its place is behind, the map no longer has it; without that scan it would.
TEST(OccupancyMap, MemorySeenThroughIsForgotten) {
  for (bool seen_through : {true, false}) {
    OccupancyMap map(OccupancyMapParams{});
    Scene post;
    post.circles.push_back({{1.0, 0.3}, 0.1});
    ASSERT_TRUE(scan(map, post, 0.0).accepted);
    ASSERT_GT(count_state(map, CellState::kOccupied), 0u);
    if (seen_through) {
      Scene wall_beyond;  // it has gone: the beams through its place return from a wall behind
      wall_beyond.segments.push_back({{2.5, -2.5}, {2.5, 2.5}});
      const std::size_t wall_cells = [&] {
        OccupancyMap fresh(OccupancyMapParams{});
        scan(fresh, wall_beyond, 0.0);
        return count_state(fresh, CellState::kOccupied);
      }();
      const ScanStats& s = scan(map, wall_beyond, 0.5);
      ASSERT_TRUE(s.accepted);
      EXPECT_EQ(s.contradicted, 0u);
      EXPECT_FALSE(s.suspect());
      EXPECT_EQ(count_state(map, CellState::kOccupied), wall_cells);  // the wall alone
    }
    map.move({0.0, 0.0, kPi / 2.0}, 2.0);  // half a turn in place: its place is now behind
    ASSERT_TRUE(scan(map, Scene{}, 2.5).accepted);
    // the post's place, half a turn later: (1.0, 0.3) -> (-1.0, -0.3), within its 0.1 m radius
    int post_cells = 0;
    for (double dx : {-0.05, 0.0, 0.05})
      for (double dy : {-0.05, 0.0, 0.05})
        post_cells += state_at(map, -1.0 + dx, -0.3 + dy) == CellState::kOccupied ? 1 : 0;
    if (seen_through) EXPECT_EQ(post_cells, 0);
    else EXPECT_GT(post_cells, 0);
  }
}

// A laser that goes blind must not erase what it saw a moment ago: a post seen at t = 0, then
// scans in which every beam finds nothing (a covered laser that reports "no return"). Within
// suspect_time the post is kept and the scan is suspect (it erases more than suspect_cells);
// once the post is older than suspect_time, a no-return scan forgets it and is trusted again.
TEST(OccupancyMap, RecentObstacleErasedByNoReturnBeamsIsKeptAndTheScanSuspect) {
  OccupancyMap map(OccupancyMapParams{});
  const OccupancyMapParams& p = map.params();
  Scene post;
  post.circles.push_back({{1.5, 0.0}, 0.2});
  ASSERT_TRUE(scan(map, post, 0.0).accepted);
  const std::size_t seen = count_state(map, CellState::kOccupied);
  ASSERT_GE(seen, static_cast<std::size_t>(p.suspect_cells));
  const ScanStats& blind = scan(map, Scene{}, 0.5 * p.suspect_time);
  EXPECT_TRUE(blind.accepted);
  EXPECT_GE(blind.contradicted, static_cast<std::size_t>(p.suspect_cells));
  EXPECT_TRUE(blind.contradicts_memory);
  EXPECT_TRUE(blind.suspect());
  EXPECT_EQ(count_state(map, CellState::kOccupied), blind.contradicted);  // the post's cells, kept
  EXPECT_EQ(state_at(map, 1.35, 0.0), CellState::kOccupied);              // its near face
  const ScanStats& later = scan(map, Scene{}, 1.01 * p.suspect_time + 0.01);
  EXPECT_EQ(later.contradicted, 0u);
  EXPECT_FALSE(later.suspect());
  EXPECT_EQ(count_state(map, CellState::kOccupied), 0u);
}

// +inf is "no return" only when the driver says so (REP-117 lasers): by default a scan of +inf
// beams is a blind laser -- no valid beam, rejected, every cell but the footprint blocks. With
// inf_is_no_return the same scan is open space, exactly as a scan of readings beyond the range.
TEST(OccupancyMap, InfinityIsNoReturnOnlyWhenTheDriverSaysSo) {
  const ScanGeometry g;
  const std::vector<double> inf(g.count, std::numeric_limits<double>::infinity());
  OccupancyMap strict(OccupancyMapParams{});
  const ScanStats& s = strict.update(view_of(inf, g), 0.0);
  EXPECT_FALSE(s.accepted);
  EXPECT_EQ(s.invalid, g.count);
  EXPECT_EQ(s.valid, 0u);
  EXPECT_EQ(state_at(strict, 2.0, 0.0), CellState::kUnknown);
  OccupancyMapParams rep117;
  rep117.inf_is_no_return = true;
  OccupancyMap trusting(rep117), beyond(OccupancyMapParams{});
  EXPECT_TRUE(trusting.update(view_of(inf, g), 0.0).accepted);
  EXPECT_EQ(trusting.last_stats().valid, g.count);
  scan(beyond, Scene{}, 0.0, g);
  EXPECT_EQ(trusting.cells(), beyond.cells());
  EXPECT_EQ(state_at(trusting, 2.0, 0.0), CellState::kFree);
}

// Space out of view is free only where a scan saw it free, for free_memory_time: an empty
// scene scanned at t = 0, then a quarter turn in place. At t = 2 s the out-of-view cells the
// first scan saw free are free (each cell rotated back into the first scan's frame in closed
// form, where the laser covered it); cells it never saw (behind the robot at t = 0, outside the
// initial disc) block. After free_memory_time they all block.
TEST(OccupancyMap, OutOfViewSpaceIsFreeOnlyWhereRecentlySeenFree) {
  OccupancyMap map(OccupancyMapParams{});
  const OccupancyMapParams& p = map.params();
  const ScanGeometry g;
  ASSERT_TRUE(scan(map, Scene{}, 0.0, g).accepted);
  map.move({0.0, 0.0, kPi / 4.0}, 2.0);
  ASSERT_TRUE(scan(map, Scene{}, 2.0, g).accepted);
  int remembered = 0, never_seen = 0;
  const int n = map.cells_per_side();
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const Vec2 c = cell_centre(map, ix, iy);
      if (under_footprint(p, c) || fov_depth(p, g, c) > -2.0 * g.increment) continue;  // in view now
      if (std::hypot(c.x, c.y) <= p.initial_free_radius + p.resolution) continue;
      const Vec2 then{-c.y, c.x};  // the cell in the first scan's frame (turned by pi/2 about P)
      const double depth_then = fov_depth(p, g, then);
      const double reach_then = std::hypot(then.x - p.laser_position.x, then.y - p.laser_position.y);
      if (depth_then > 2.0 * g.increment && reach_then < p.max_range - p.resolution) {
        EXPECT_EQ(map.cell(ix, iy), CellState::kFree) << c.x << ", " << c.y << " was seen free";
        ++remembered;
      } else if (depth_then < -2.0 * g.increment) {
        EXPECT_EQ(map.cell(ix, iy), CellState::kUnknown) << c.x << ", " << c.y << " was never seen";
        EXPECT_EQ(map.clearance(c.x, c.y), 0.0);
        ++never_seen;
      }
    }
  EXPECT_GT(remembered, 100);
  EXPECT_GT(never_seen, 20);
  map.move({0.0, 0.0, 0.0}, 1.0);
  ASSERT_TRUE(scan(map, Scene{}, 2.0 + p.free_memory_time + 0.1, g).accepted);
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const Vec2 c = cell_centre(map, ix, iy);
      if (under_footprint(p, c) || fov_depth(p, g, c) > -2.0 * g.increment) continue;
      ASSERT_EQ(map.cell(ix, iy), CellState::kUnknown) << c.x << ", " << c.y << " forgotten";
    }
}

// The first scan takes the disc the robot turns in within as seen free (it was placed there):
// every out-of-view cell centre within initial_free_radius is free, none beyond; a second
// scan does not add it again (after a reset it does).
TEST(OccupancyMap, InitialDiscIsFreeAtTheFirstScanOnly) {
  OccupancyMap map(OccupancyMapParams{});
  const OccupancyMapParams& p = map.params();
  const ScanGeometry g;
  auto check = [&](bool disc_expected) {
    int inside = 0;
    for (int iy = 0; iy < map.cells_per_side(); ++iy)
      for (int ix = 0; ix < map.cells_per_side(); ++ix) {
        const Vec2 c = cell_centre(map, ix, iy);
        if (under_footprint(p, c) || fov_depth(p, g, c) > -2.0 * g.increment) continue;
        const bool in_disc = std::hypot(c.x, c.y) <= p.initial_free_radius;
        const CellState want = in_disc && disc_expected ? CellState::kFree : CellState::kUnknown;
        EXPECT_EQ(map.cell(ix, iy), want) << c.x << ", " << c.y;
        inside += in_disc ? 1 : 0;
      }
    EXPECT_GT(inside, 4);
  };
  ASSERT_TRUE(scan(map, Scene{}, 0.0, g).accepted);
  check(true);
  map.move({0.0, 0.0, kPi / 2.0}, 2.0);  // the disc's out-of-view cells now lie in view ...
  map.move({0.0, 0.0, kPi / 2.0}, 2.0);  // ... and back: a full turn
  ASSERT_TRUE(scan(map, Scene{}, p.free_memory_time + 5.0, g).accepted);  // the disc forgotten
  check(false);
  map.reset();
  ASSERT_TRUE(scan(map, Scene{}, 0.0, g).accepted);
  check(true);
}

// The median filter over 5 beams removes a return on a single beam (a spike 1 m ahead in front
// of a wall 1.78 m away): its cell stays free; without the filter it is occupied.
TEST(OccupancyMap, MedianFilterRemovesSingleBeamSpike) {
  for (int window : {5, 1}) {
    OccupancyMapParams p;
    p.median_window = window;
    OccupancyMap map(p);
    Scene wall;
    wall.segments.push_back({{2.05, -5.0}, {2.05, 5.0}});
    const ScanGeometry g;
    std::vector<double> r = ranges_of(wall, p, g);
    const std::size_t spike = 138;  // 3 degrees: the spike at (1.2686, 0.0523), mid-cell
    ASSERT_NEAR(g.bearing(spike), 3.0 * kPi / 180.0, 1e-12);
    r[spike] = 1.0;
    ASSERT_TRUE(map.update(view_of(r, g), 0.0).accepted);
    EXPECT_EQ(state_at(map, 0.27 + std::cos(g.bearing(spike)), std::sin(g.bearing(spike))),
              window == 5 ? CellState::kFree : CellState::kOccupied)
        << "median_window " << window;
    EXPECT_EQ(state_at(map, 2.05, 0.05), CellState::kOccupied);  // the wall is kept
    // the geometry keeps the spike whatever the filter: a raw return is a surface point
    EXPECT_LT(map.clearance(0.27 + std::cos(g.bearing(spike)), std::sin(g.bearing(spike))), 0.01);
  }
}

// An object three beams wide survives the filter (the median keeps a run of 3 of 5).
TEST(OccupancyMap, MedianFilterKeepsThreeBeamObject) {
  OccupancyMap map(OccupancyMapParams{});
  const ScanGeometry g;
  std::vector<double> r(g.count, kNoReturn);
  for (std::size_t b = 137; b <= 139; ++b) r[b] = 1.0;
  ASSERT_TRUE(map.update(view_of(r, g), 0.0).accepted);
  EXPECT_EQ(state_at(map, 0.27 + std::cos(g.bearing(138)), std::sin(g.bearing(138))), CellState::kOccupied);
}

// A scan rejected as a whole (empty, null, beam count inconsistent with the angles, a bad
// increment, no valid beam) leaves every cell but the footprint unknown, and all of them block:
// clearance 0 at every cell centre outside the footprint, behind the robot too (outside the field
// of view, where after the accepted scan the clearance was the cap), and at P the distance to
// the footprint's edge: 0.3 m from the nearest centre, less half a diagonal.
TEST(OccupancyMap, RejectedScanMakesEveryUnknownCellBlock) {
  const ScanGeometry g;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> free_space(g.count, kNoReturn);
  struct Bad {
    const char* what;
    std::vector<double> ranges;
    ScanView view;
  };
  std::vector<Bad> bad;
  bad.push_back({"empty", {}, {}});
  bad.push_back({"null ranges", {}, view_of(free_space, g)});
  bad.back().view.ranges = nullptr;
  bad.push_back({"count vs angles", free_space, {}});
  bad.push_back({"zero increment", free_space, {}});
  for (double r : {nan, 0.0, -1.0, 0.01, -kNoReturn}) bad.push_back({"all invalid", std::vector<double>(g.count, r), {}});
  for (std::size_t k = 2; k < bad.size(); ++k) bad[k].view = view_of(bad[k].ranges, g);
  bad[2].view.angle_max = g.angle_min + 200.0 * g.increment;
  bad[3].view.angle_increment = 0.0;
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.what);
    OccupancyMap map(OccupancyMapParams{});
    ASSERT_TRUE(map.update(view_of(free_space, g), 0.0).accepted);
    EXPECT_EQ(map.clearance(-1.05, 0.05), 0.0);  // out of view, never seen: blocking
    EXPECT_GT(map.clearance(1.05, 0.05), 0.5);
    const ScanStats& stats = map.update(b.view, 0.1);
    EXPECT_FALSE(stats.accepted);
    EXPECT_NE(std::string(stats.rejected_because), "");
    const int n = map.cells_per_side();
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        const Vec2 c = cell_centre(map, ix, iy);
        if (under_footprint(map.params(), c)) continue;
        ASSERT_EQ(map.cell(ix, iy), CellState::kUnknown);
        ASSERT_EQ(map.clearance(c.x, c.y), 0.0) << "cell " << ix << ", " << iy;
      }
    EXPECT_EQ(count_state(map, CellState::kFree), 36u);
    EXPECT_NEAR(map.clearance(0.0, 0.0), 0.3 - 0.05 * std::sqrt(2.0), 1e-6);
  }
}

// The field of distances to the cells that block whole, against a brute force over the whole
// grid: scans of open space (every unknown cell blocks whole: outside the view or beyond the
// range; no return, so no box), a random motion between two, and in the last trials a rejected
// scan (every cell but the footprint's unknown).
TEST(OccupancyMap, ClearanceAtCellCentresMatchesBruteForce) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> speed(-0.6, 0.6), turn(-1.5, 1.5);
  const ScanGeometry g;
  for (int trial = 0; trial < 6; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    OccupancyMap map(OccupancyMapParams{});
    ASSERT_TRUE(scan(map, Scene{}, 0.0, g).accepted);
    map.move({speed(rng), 0.5 * speed(rng), turn(rng)}, 1.0);
    ASSERT_TRUE(scan(map, Scene{}, 1.0, g).accepted);
    const bool reject = trial >= 4;
    if (reject) {
      ASSERT_FALSE(map.update(ScanView{}, 1.1).accepted);
    }
    int ambiguous = 0;
    const std::vector<std::uint8_t> blocking = blocking_cells(map, g, !reject, &ambiguous);
    ASSERT_EQ(ambiguous, 0);
    check_distance_field(map, blocking);
  }
}

// Distance from q to the nearest point the laser did not see (outside the field of view, beyond
// the return of the beam nearest its bearing, or beyond the range), sampled every `step` within
// `reach` of q; the footprint and the disc seen free at the first scan excepted, as documented.
double unseen_distance(const OccupancyMap& map, const ScanGeometry& g, const std::vector<double>& ranges, Vec2 q,
                       double reach, double step) {
  const OccupancyMapParams& p = map.params();
  const double half_side = 0.5 * map.cells_per_side() * p.resolution;
  double best = reach;
  const int steps = static_cast<int>(std::ceil(reach / step));
  for (int iy = -steps; iy <= steps; ++iy)
    for (int ix = -steps; ix <= steps; ++ix) {  // q itself first among them
      const double dx = ix * step, dy = iy * step;
      const double d = std::hypot(dx, dy);
      if (d >= best) continue;
      const Vec2 s{q.x + dx, q.y + dy};
      if (std::abs(s.x) >= half_side || std::abs(s.y) >= half_side) {  // the outside blocks
        best = d;
        continue;
      }
      if (std::hypot(s.x, s.y) <= p.initial_free_radius || under_footprint(p, s)) continue;
      const double rho = std::hypot(s.x - p.laser_position.x, s.y - p.laser_position.y);
      const long b = std::lround((laser_bearing(p, s) - g.angle_min) / g.increment);
      const bool seen = b >= 0 && b < static_cast<long>(g.count) &&
                        rho < std::min(ranges[static_cast<std::size_t>(b)], p.max_range);
      if (!seen) best = d;
    }
  return best;
}

// What the planner is kept from must be at least as near as clearance() says: for random scenes
// and points the laser saw, the clearance never exceeds the distance to the scene's obstacles
// themselves or to the nearest point the laser did not see (sampled every cm; 2 cm for the
// sampling and the beam spacing at the scenes' range), and it is 0 outside the grid. (Inside the
// shadow just behind a return it is the distance to the returns and rays that bound the shadow,
// which a body can only reach through them.)
TEST(OccupancyMap, ClearanceNeverExceedsTheDistanceToWhatIsSolidOrUnseen) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-2.6, 2.6);
  const ScanGeometry g = fine_scan();
  const OccupancyMapParams p;
  int near = 0;
  for (int trial = 0; trial < 3; ++trial) {
    OccupancyMap map(p);
    const Scene scene = random_scene(rng, 6, 2, 0.6, 2.0);
    const std::vector<double> ranges = ranges_of(scene, p, g);
    ASSERT_TRUE(map.update(view_of(ranges, g), 0.0).accepted);
    const double half_side = 0.5 * map.cells_per_side() * p.resolution;
    for (int k = 0; k < 150; ++k) {
      const Vec2 q{coord(rng), coord(rng)};
      const double c = map.clearance(q.x, q.y);
      if (std::abs(q.x) >= half_side || std::abs(q.y) >= half_side) {
        ASSERT_EQ(c, 0.0) << q.x << ", " << q.y;
        continue;
      }
      const double solid = scene.distance_to_outline(q);
      const double bound = std::min(solid, unseen_distance(map, g, ranges, q, std::min(solid, 0.7), 0.01));
      if (bound == 0.0) continue;  // unseen itself: the shadow just behind a return is bounded
      ASSERT_LE(c, bound + 0.02) << q.x << ", " << q.y << " solid " << solid;
      ASSERT_GE(c, 0.0);
      near += bound < 0.4;
    }
  }
  EXPECT_GT(near, 100);
}

// Where the laser sees everything, the clearance is the distance to the surfaces it saw, to a
// centimetre: a corridor 1.8 m wide and a box across it 1.5 m ahead, seen with 1081 beams,
// asked at points in front of the box (every 5 cm), up to 0.3 m from the nearest surface.
TEST(OccupancyMap, ClearanceIsTheDistanceToTheSurfacesSeen) {
  Scene scene;
  scene.segments.push_back({{-3.0, 0.9}, {3.0, 0.9}});
  scene.segments.push_back({{-3.0, -0.9}, {3.0, -0.9}});
  scene.segments.push_back({{1.5, -0.2}, {1.5, 0.3}});  // the box: front face, then the others
  scene.segments.push_back({{1.5, 0.3}, {1.9, 0.3}});
  scene.segments.push_back({{1.9, 0.3}, {1.9, -0.2}});
  scene.segments.push_back({{1.9, -0.2}, {1.5, -0.2}});
  const ScanGeometry g = fine_scan();
  OccupancyMap map(OccupancyMapParams{});
  ASSERT_TRUE(map.update(view_of(ranges_of(scene, map.params(), g), g), 0.0).accepted);
  int checked = 0;
  double worst = 0.0;
  for (double x = 0.45; x <= 1.4 + 1e-9; x += 0.05)
    for (double y = -0.75; y <= 0.75 + 1e-9; y += 0.05) {
      const double d = scene.distance_to_outline({x, y});
      if (d > 0.3) continue;
      const double c = map.clearance(x, y);
      worst = std::max(worst, std::abs(c - d));
      ASSERT_NEAR(c, d, 0.01) << x << ", " << y;
      ++checked;
    }
  EXPECT_GT(checked, 150);
  // the 10 cm cells alone were up to 12 cm nearer (a range band of half a cell, half a diagonal)
  EXPECT_LT(worst, 0.01);
}

// After move() the clearance is asked in the robot frame of now: it is the clearance the map
// had, before the motion, at the same physical point.
TEST(OccupancyMap, ClearanceFollowsTheRobotBetweenScans) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coord(-1.5, 1.5);
  OccupancyMap map(OccupancyMapParams{});
  ASSERT_TRUE(scan(map, random_scene(rng, 6, 1, 0.6, 2.0), 0.0).accepted);
  const OccupancyMap before = map;
  const Twist tw{0.4, 0.1, 0.6};
  map.move(tw, 0.3);
  map.move(tw, 0.2);
  const Pose now = twist_pose(tw, 0.5);  // robot now, in the frame of the scan
  for (int k = 0; k < 500; ++k) {
    const Vec2 q{coord(rng), coord(rng)};  // frame of now
    const double c = std::cos(now.yaw), s = std::sin(now.yaw);
    const Vec2 then{now.x + c * q.x - s * q.y, now.y + s * q.x + c * q.y};
    ASSERT_NEAR(map.clearance(q.x, q.y), before.clearance(then.x, then.y), 1e-9);
  }
}

// Far outside the grid (or NaN) clearance() is 0, and it must test that on the doubles before
// any conversion to int (an out-of-range conversion is undefined behaviour; once seen with
// -fsanitize=float-cast-overflow, which GCC's -fsanitize=undefined does not include).
TEST(OccupancyMap, ClearanceFarOutsideTheGridIsZero) {
  const OccupancyMap map(OccupancyMapParams{});
  EXPECT_EQ(map.clearance(1e12, 0.0), 0.0);
  EXPECT_EQ(map.clearance(0.0, -1e300), 0.0);
  EXPECT_EQ(map.clearance(std::numeric_limits<double>::quiet_NaN(), 0.0), 0.0);
}

// Each invalid parameter is rejected at construction naming the field.
TEST(OccupancyMap, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      OccupancyMapParams p;
      change(p);
      OccupancyMap m(p);
    };
  };
  expect_invalid(with([](OccupancyMapParams& p) { p.resolution = 0.0; }), "resolution");
  expect_invalid(with([](OccupancyMapParams& p) { p.median_window = 4; }), "median_window");
  expect_invalid(with([](OccupancyMapParams& p) { p.min_range = 6.0; }), "min_range");
  expect_invalid(with([](OccupancyMapParams& p) { p.clearance_cap = 0.6 * p.size; }), "clearance_cap");
  expect_invalid(with([](OccupancyMapParams& p) { p.max_beams = 0; }), "max_beams");
}

// A motion that is not a number, or one that would carry the pose to where cell indices
// overflow int (a NaN or 1e300 odometry), leaves a map that knows nothing -- every cell but the
// footprint blocks, the initial free disc is not granted again -- and never a NaN cast to int
// (UBSan watches); a scan stamped with a non-finite time is rejected.
TEST(OccupancyMap, ANonFiniteOrHugeMotionForgetsEverything) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Twist& bad : {Twist{nan, 0.0, 0.0}, Twist{1e300, 0.0, 1e300}, Twist{0.0, 2e6, 0.0}}) {
    OccupancyMap map(OccupancyMapParams{});
    ASSERT_TRUE(scan(map, Scene{}, 0.0).accepted);
    ASSERT_EQ(state_at(map, 1.0, 0.0), CellState::kFree);
    map.move(bad, 1.0);
    EXPECT_EQ(map.clearance(1.0, 0.0), 0.0);
    Scene post;
    post.circles.push_back({{1.5, 0.0}, 0.2});
    ASSERT_TRUE(scan(map, post, 1.0).accepted);
    EXPECT_EQ(state_at(map, -0.2, 0.0), CellState::kFree);      // the footprint
    EXPECT_EQ(state_at(map, -0.4, 0.35), CellState::kUnknown);  // out of view: no initial disc again
    EXPECT_FALSE(scan(map, post, nan).accepted);
    EXPECT_FALSE(scan(map, post, std::numeric_limits<double>::infinity()).accepted);
  }
}
