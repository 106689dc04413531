// The optimised OccupancyMap against the reference, the map as it was before the speed-up
// (reference_occupancy_map.hpp): a simulation campaign runs on that behaviour, so every public
// output must be the same, bit for bit -- cell states, distance fields, boxes, statistics, the
// transform to the scan frame, the pose, clearances -- after every scan and every motion.
//
// Randomised runs of consecutive scans: scenes of segments and circles ray-cast from poses all
// around, with noise, invalid beams (NaN, +-inf, negative, zero, below min_range), readings at,
// just below and beyond max_range, blinded (all +inf) and empty scans, returns beyond the grid's
// edge, scan geometries that change, rejected scans, resets, non-finite and huge motions, times
// that repeat, jump or go back; the parameters are the defaults or drawn at random. Plus the
// benchmark's own workload (core/bench/workload.hpp). FORCEGUIDE_EQUIVALENCE_RUNS scales the
// number of runs (a long check before a release: 10 or more).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "forceguide/occupancy_map.hpp"
#include "reference_occupancy_map.hpp"
#include "scan_support.hpp"

namespace {

using forceguide::Box;
using forceguide::CellState;
using forceguide::OccupancyMap;
using forceguide::OccupancyMapParams;
using forceguide::ScanStats;
using forceguide::ScanView;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::testing::Scene;
using Reference = forceguide::reference::OccupancyMap;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_stats(const ScanStats& a, const ScanStats& b) {
  return a.beams == b.beams && a.valid == b.valid && a.invalid == b.invalid && a.returns == b.returns &&
         a.contradicted == b.contradicted && a.contradicts_memory == b.contradicts_memory &&
         a.accepted == b.accepted && std::strcmp(a.rejected_because, b.rejected_because) == 0;
}

/// The first difference between the two maps' public outputs, "" if none.
std::string difference(const OccupancyMap& map, const Reference& ref, std::mt19937& rng) {
  if (map.cells_per_side() != ref.cells_per_side() || !same_bits(map.origin(), ref.origin())) return "grid size";
  if (!same_bits(map.cells(), ref.cells())) return "cell states";
  if (!same_bits(map.distance_cells(), ref.distance_cells())) return "distance_cells";
  if (!same_bits(map.obstacle_distances(), ref.obstacle_distances())) return "obstacle_distances";
  for (std::size_t k = 0; k < map.cells().size(); ++k) {
    Box a, b;
    const bool has_a = map.obstacle_box(k, a), has_b = ref.obstacle_box(k, b);
    if (has_a != has_b || (has_a && !same_bits(a, b))) return "obstacle_box of cell " + std::to_string(k);
  }
  if (!same_stats(map.last_stats(), ref.last_stats())) return "last_stats";
  if (map.scan_count() != ref.scan_count()) return "scan_count";
  if (!same_bits(map.to_scan(), ref.to_scan())) return "to_scan";
  const Vec2 p = map.odom_position(), q = ref.odom_position();
  if (!same_bits(p.x, q.x) || !same_bits(p.y, q.y) || !same_bits(map.odom_yaw(), ref.odom_yaw())) return "odometry";
  const int n = map.cells_per_side();
  for (int iy = 0; iy < n; ++iy)  // cell() is cells()[index]: a few rows suffice
    for (int ix = 0; ix < n; ix += 7)
      if (map.cell(ix, iy) != ref.cell(ix, iy)) return "cell()";
  // Clearance: random points over the grid and beyond, cell centres and corners, non-finite.
  const double half = 0.5 * map.params().size, res = map.params().resolution;
  std::uniform_real_distribution<double> anywhere(-half - 0.5, half + 0.5);
  std::uniform_int_distribution<int> cell(-1, n);
  auto clearance_differs = [&](double x, double y) {
    return !same_bits(map.clearance(x, y), ref.clearance(x, y)) ||
           map.in_footprint(x, y, 0.05) != ref.in_footprint(x, y, 0.05);
  };
  for (int i = 0; i < 300; ++i) {
    const double x = anywhere(rng), y = anywhere(rng);
    if (clearance_differs(x, y)) return "clearance at a random point";
  }
  for (int i = 0; i < 100; ++i) {
    const double x = map.origin() + (cell(rng) + (i % 2 ? 0.5 : 0.0)) * res;
    const double y = map.origin() + (cell(rng) + (i % 3 ? 0.5 : 0.0)) * res;
    if (clearance_differs(x, y)) return "clearance at a cell centre or corner";
  }
  const double odd[] = {kNaN, kInf, -kInf, 1e300, -1e300, 0.0, -0.0};
  for (double x : odd)
    for (double y : odd)
      if (clearance_differs(x, y)) return "clearance at a non-finite or huge point";
  return "";
}

/// Parameters: the defaults, or drawn at random within what validate() accepts.
OccupancyMapParams random_params(std::mt19937& rng) {
  OccupancyMapParams p;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (u(rng) < 0.5) return p;
  auto pick = [&](std::initializer_list<double> values) {
    return *(values.begin() + static_cast<std::ptrdiff_t>(u(rng) * static_cast<double>(values.size()) * 0.999999));
  };
  p.resolution = pick({0.1, 0.1, 0.05, 0.07, 0.13, 0.2});
  p.size = pick({7.0, 7.0, 3.0, 5.3, 4.0});
  p.median_window = static_cast<int>(pick({5, 5, 1, 3, 7, 9, 31}));
  p.max_range = pick({5.6, 5.6, 2.0, 3.3, 8.0});
  p.inf_is_no_return = u(rng) < 0.3;
  p.min_range = pick({0.02, 0.0, 0.1, 0.3});
  p.memory_time = pick({30.0, 30.0, 0.0, 0.5, 2.0});
  p.suspect_time = std::min(p.memory_time, pick({1.0, 0.0, 0.3, 2.0}));
  p.suspect_cells = static_cast<int>(pick({3, 1, 2, 10}));
  p.free_memory_time = pick({10.0, 0.0, 0.4, 3.0});
  p.shadow_memory_time = pick({3.0, 0.0, 0.2, 1.0});
  p.initial_free_radius = std::min(0.5 * p.size, pick({0.6, 0.0, 0.3, 1.5}));
  p.laser_position = {pick({0.27, 0.0, -0.2, 0.5}), pick({0.0, 0.0, 0.1, -0.33})};
  p.laser_yaw = pick({0.0, 0.0, 0.3, -2.0, kPi});
  p.footprint_half_x = pick({0.32, 0.1, 0.5});
  p.footprint_half_y = pick({0.32, 0.2, 0.45});
  p.max_beams = static_cast<std::size_t>(pick({2048, 2048, 1100, 400}));
  p.clearance_cap = std::min(0.5 * p.size, pick({0.6, 0.6, 0.1, 0.35, 1.0, 1.7}));
  return p;
}

/// A scan's angles: the usual scanners, or drawn at random (any count within max_beams).
struct Geometry {
  std::size_t count = 1081;
  double angle_min = -0.75 * kPi, increment = 1.5 * kPi / 1080.0;
  double angle_max() const { return angle_min + static_cast<double>(count - 1) * increment; }
};

Geometry random_geometry(std::mt19937& rng, std::size_t max_beams) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Geometry g;
  const double pick = u(rng);
  if (pick < 0.4) {
    g = Geometry{};  // UTM-30LX: 1081 beams over 270 degrees
  } else if (pick < 0.55) {
    g = {683, -2.0 * kPi / 3.0, 4.0 * kPi / 3.0 / 682.0};  // 240 degrees
  } else if (pick < 0.65) {
    g = {720, -kPi, 2.0 * kPi / 720.0};  // all around
  } else if (pick < 0.7) {
    g = {1, u(rng) * 2.0 - 1.0, 0.01};
  } else {
    g.count = 2 + static_cast<std::size_t>(u(rng) * 1500.0);
    const double fov = 0.2 + u(rng) * 2.4 * kPi;  // up to beyond a full turn
    g.increment = fov / static_cast<double>(g.count - 1);
    g.angle_min = -0.5 * fov + (u(rng) - 0.5) * 2.0;
  }
  if (g.count > max_beams) g.count = max_beams;
  return g;
}

Scene random_world_scene(std::mt19937& rng) {
  std::uniform_int_distribution<int> circles(0, 6), segments(0, 8);
  Scene s = forceguide::testing::random_scene(rng, circles(rng), segments(rng), 0.0, 5.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (u(rng) < 0.5) {  // a corridor or a room around the start
    const double w = 0.6 + 2.0 * u(rng), l = 2.0 + 8.0 * u(rng);
    s.segments.push_back({{-l, w}, {l, w}});
    s.segments.push_back({{-l, -w}, {l, -w}});
    if (u(rng) < 0.5) s.segments.push_back({{l * 0.5, -w}, {l * 0.5, w}});
  }
  return s;
}

/// The ranges a laser at `laser` (world frame: position, heading) measures in the world scene,
/// then corrupted: noise, and beams made invalid or put at the range's edges.
std::vector<double> random_ranges(std::mt19937& rng, const Scene& world, const OccupancyMapParams& p,
                                  const Geometry& g, double x, double y, double yaw) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> r(g.count);
  const double mode = u(rng);
  if (mode < 0.04) {  // blinded: all +inf
    std::fill(r.begin(), r.end(), kInf);
    return r;
  }
  if (mode < 0.06) {  // all invalid
    for (double& v : r) v = u(rng) < 0.5 ? kNaN : -1.0;
    return r;
  }
  if (mode < 0.1) {  // noise only, over the whole range and beyond
    for (double& v : r) v = u(rng) * 1.5 * p.max_range;
    return r;
  }
  const double lx = x + std::cos(yaw) * p.laser_position.x - std::sin(yaw) * p.laser_position.y;
  const double ly = y + std::sin(yaw) * p.laser_position.x + std::cos(yaw) * p.laser_position.y;
  const double sigma = u(rng) < 0.3 ? 0.0 : 0.02 * u(rng);
  const double corrupt = u(rng) < 0.3 ? 0.0 : 0.2 * u(rng);
  const double no_return = u(rng) < 0.5 ? 2.0 * p.max_range : (u(rng) < 0.5 ? kInf : p.max_range);
  for (std::size_t b = 0; b < g.count; ++b) {
    const double bearing = yaw + p.laser_yaw + g.angle_min + static_cast<double>(b) * g.increment;
    double v = world.cast({lx, ly}, bearing);
    v = v >= forceguide::testing::kNoReturn ? no_return : v + sigma * noise(rng);
    if (u(rng) < corrupt) {
      const double odd[] = {kNaN, kInf, -kInf, -0.5, 0.0, -0.0, p.min_range, std::nextafter(p.min_range, 0.0),
                            p.max_range, std::nextafter(p.max_range, 0.0), 2.0 * p.max_range, 1e300,
                            u(rng) * p.max_range, 0.5 * p.size * (1.0 + u(rng))};
      v = odd[static_cast<std::size_t>(u(rng) * 13.999)];
    }
    r[b] = v;
  }
  return r;
}

int runs_factor() {
  const char* v = std::getenv("FORCEGUIDE_EQUIVALENCE_RUNS");
  return v != nullptr && std::atoi(v) > 0 ? std::atoi(v) : 1;
}

/// `runs` runs of `steps` scans each from `seed`; returns the number of states compared.
std::size_t check_random_runs(unsigned seed, int runs, int steps) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t compared = 0;
  for (int run = 0; run < runs; ++run) {
    const OccupancyMapParams p = random_params(rng);
    OccupancyMap map(p);
    Reference ref(p);
    Scene world = random_world_scene(rng);
    Geometry g = random_geometry(rng, p.max_beams);
    double time = u(rng) * 100.0, x = 0.0, y = 0.0, yaw = (u(rng) - 0.5) * 2.0 * kPi;
    // The map's pose starts at 0 in its odometry frame; the scene is cast from (x, y, yaw).
    const Twist cruise{(u(rng) - 0.3) * 1.2, (u(rng) - 0.5) * 0.6, (u(rng) - 0.5) * 2.0};
    auto check = [&](const char* after, int step) {
      ++compared;
      const std::string d = difference(map, ref, rng);
      if (!d.empty()) {
        ADD_FAILURE() << "seed " << seed << " run " << run << " step " << step << " after " << after << ": " << d;
        return false;
      }
      return true;
    };
    if (!check("construction", -1)) return compared;
    for (int step = 0; step < steps; ++step) {
      // A motion (usually the run's cruise, with jitter; now and then odd).
      Twist t{cruise.vx + 0.2 * (u(rng) - 0.5), cruise.vy + 0.1 * (u(rng) - 0.5), cruise.wz + 0.5 * (u(rng) - 0.5)};
      double dt = 0.1;
      const double odd = u(rng);
      if (odd < 0.01) t.vx = kNaN;
      else if (odd < 0.015) dt = 1e7;
      else if (odd < 0.03) dt = 0.0;
      else if (odd < 0.05) t.wz = 20.0 * (u(rng) - 0.5);
      map.move(t, dt);
      ref.move(t, dt);
      if (std::isfinite(t.vx) && dt < 1e6) {
        const forceguide::Pose m = forceguide::twist_motion(t, dt);
        x += std::cos(yaw) * m.x - std::sin(yaw) * m.y;
        y += std::sin(yaw) * m.x + std::cos(yaw) * m.y;
        yaw += m.yaw;
      }
      if (!check("move", step)) return compared;
      // The time (mostly a tenth of a second on).
      const double when = u(rng);
      time += when < 0.02 ? 0.0 : when < 0.04 ? -0.5 : when < 0.06 ? 40.0 : when < 0.1 ? 3.0 * u(rng) : 0.1;
      const double scan_time = u(rng) < 0.01 ? kNaN : time;
      if (u(rng) < 0.05) g = random_geometry(rng, p.max_beams);
      if (u(rng) < 0.03) world = random_world_scene(rng);
      std::vector<double> r = random_ranges(rng, world, p, g, x, y, yaw);
      ScanView scan{r.data(), r.size(), g.angle_min, g.angle_max(), g.increment};
      const double bad = u(rng);  // a scan the map rejects as a whole
      if (bad < 0.01) scan.ranges = nullptr;
      else if (bad < 0.02) scan.count = 0;
      else if (bad < 0.025) scan.angle_increment = -scan.angle_increment;
      else if (bad < 0.03) scan.angle_max += 3.0 * scan.angle_increment;
      else if (bad < 0.035) scan.angle_min = kNaN;
      std::vector<double> too_many;
      if (bad > 0.995) {
        too_many.assign(p.max_beams + 1, 1.0);
        scan = {too_many.data(), too_many.size(), 0.0, 0.001 * static_cast<double>(p.max_beams), 0.001};
      }
      map.update(scan, scan_time);
      ref.update(scan, scan_time);
      if (!check("update", step)) return compared;
      if (u(rng) < 0.01) {
        map.reset();
        ref.reset();
        x = y = 0.0;
        if (!check("reset", step)) return compared;
      }
    }
  }
  return compared;
}

TEST(OccupancyMapEquivalence, RandomRunsMatchTheReference) {
  // 120 runs of 40 scans each, then, after each, a motion: ~9,600 states compared.
  const std::size_t compared = check_random_runs(14, 120 * runs_factor(), 40);
  EXPECT_GE(compared, static_cast<std::size_t>(9000));
}

TEST(OccupancyMapEquivalence, LongRunsMatchTheReference) {
  // Long runs: the memories fill, roll over the world and expire (the defaults remember 30 s).
  const std::size_t compared = check_random_runs(1404, 4 * runs_factor(), 400);
  EXPECT_GE(compared, static_cast<std::size_t>(3000));
}

TEST(OccupancyMapEquivalence, BenchmarkWorkloadMatchesTheReference) {
  // core/bench/workload.hpp: a corridor scan of 1081 beams, the robot driving straight on.
  const OccupancyMapParams p;
  OccupancyMap map(p);
  Reference ref(p);
  const std::size_t beams = 1081;
  const double fov = 270.0 * kPi / 180.0;
  std::vector<double> ranges(beams);
  for (std::size_t b = 0; b < beams; ++b) {
    const double a = -0.5 * fov + fov * static_cast<double>(b) / static_cast<double>(beams - 1);
    const double c = std::cos(a), s = std::sin(a);
    double r = kInf;
    if (std::abs(s) > 1e-9) r = std::min(r, 1.32 / std::abs(s));
    if (c > 1e-9 && std::abs(1.5 / c * s - 0.3) < 0.2) r = std::min(r, 1.5 / c);
    ranges[b] = r < p.max_range ? r : 2.0 * p.max_range;
  }
  const ScanView scan{ranges.data(), beams, -0.5 * fov, 0.5 * fov, fov / static_cast<double>(beams - 1)};
  std::mt19937 rng(7);
  for (int r = 0; r <= 400; ++r) {
    map.update(scan, 0.1 * r);
    ref.update(scan, 0.1 * r);
    ASSERT_EQ(difference(map, ref, rng), "") << "scan " << r;
    map.move({0.3, 0.0, 0.0}, 0.1);
    ref.move({0.3, 0.0, 0.0}, 0.1);
  }
}

}  // namespace
