// forceguide_fuzz: hostile inputs for the core, built with ASan+UBSan in CI (`make test`) and
// run long as a command (`make fuzz`, FUZZ_INPUTS=N). No libFuzzer here (GCC has none): a
// structured random fuzzer whose inputs are what a failing robot and a hostile caller send --
// finite values of every magnitude, NaN, +-inf, denormals, single jumps, stuck values; dt of
// every sign and size; scans of random geometry and ranges; resets; plans and clearance queries
// with hostile twists and points; the event driver's stamps of every kind (the int64 extremes
// too). Every output is checked: the command must be finite and
// within the supervisor's limits, whatever came in. A sanitizer report, a crash, a hang (each
// call must return) or a failed check exits non-zero, printing the seed and the input count.
//
//   forceguide_fuzz [inputs = 100000] [seed = 1]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include "forceguide/controller.hpp"
#include "forceguide/event_driver.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"

namespace {

using namespace forceguide;

struct Hostile {
  std::mt19937_64 rng;
  explicit Hostile(std::uint64_t seed) : rng(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }

  /// A value around `typical`, mostly plausible, sometimes of any magnitude or not a number.
  double value(double typical) {
    switch (pick(12)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return (chance(0.5) ? 1.0 : -1.0) * std::pow(10.0, uniform(-320.0, 308.0));
      case 4: return (chance(0.5) ? 1.0 : -1.0) * std::numeric_limits<double>::max();
      case 5: return std::numeric_limits<double>::denorm_min();
      default: return uniform(-typical, typical);
    }
  }
  double dt() {
    switch (pick(10)) {
      case 0: return value(1.0);
      case 1: return -1e-3;
      case 2: return 0.0;
      case 3: return uniform(0.0, 0.2);
      default: return 1e-3;
    }
  }
};

[[noreturn]] void fail(const char* what, std::uint64_t seed, long n) {
  std::fprintf(stderr, "forceguide_fuzz: %s (seed %llu, input %ld)\n", what,
               static_cast<unsigned long long>(seed), n);
  std::exit(1);
}

bool finite(const Twist& t) { return std::isfinite(t.vx) && std::isfinite(t.vy) && std::isfinite(t.wz); }

void check_command(const Command& c, const ControllerParams& p, std::uint64_t seed, long n) {
  if (!finite(c.twist) || !finite(c.user_twist)) fail("a non-finite twist", seed, n);
  for (std::size_t i = 0; i < kNumWheels; ++i)
    if (!std::isfinite(c.wheels.steer_angle[i]) || !std::isfinite(c.wheels.wheel_speed[i]))
      fail("a non-finite wheel command", seed, n);
  const double v = std::hypot(c.twist.vx, c.twist.vy);
  if (v > p.motion_assistance.v_max * (1.0 + 1e-9) + 1e-12) fail("a speed above v_max", seed, n);
  if (std::abs(c.twist.wz) > p.motion_assistance.w_max * (1.0 + 1e-9) + 1e-12) fail("a yaw rate above w_max", seed, n);
  if (!std::isfinite(c.estimate.wrench.fx) || !std::isfinite(c.estimate.wrench.fy) || !std::isfinite(c.estimate.wrench.tz))
    fail("a non-finite estimate", seed, n);
}

// A scan: mostly a plausible corridor, sometimes a hostile geometry or hostile ranges.
ScanView scan_of(Hostile& h, std::vector<double>& ranges) {
  const std::size_t count = h.chance(0.05) ? static_cast<std::size_t>(h.pick(4000)) : 683;
  ranges.assign(count, 0.0);
  for (double& r : ranges) r = h.chance(0.9) ? h.uniform(0.01, 8.0) : h.value(10.0);
  ScanView s;
  s.ranges = ranges.empty() ? nullptr : ranges.data();
  s.count = ranges.size();
  s.angle_min = h.chance(0.95) ? -2.0944 : h.value(4.0);
  s.angle_increment = h.chance(0.95) ? 4.1888 / 682.0 : h.value(0.01);
  s.angle_max = h.chance(0.95) ? s.angle_min + s.angle_increment * static_cast<double>(count > 0 ? count - 1 : 0)
                               : h.value(4.0);
  return s;
}

void fuzz_controller(Hostile& h, long inputs, std::uint64_t seed, long& n) {
  ControllerParams p;
  p.shared_control.enabled = true;
  Controller controller(p);
  Frame frame;
  std::vector<double> ranges;
  for (long k = 0; k < inputs; ++k, ++n) {
    if (h.chance(0.02)) controller.update_scan(scan_of(h, ranges));
    if (h.chance(0.0005)) controller.reset();
    // a plausible frame, then a few of its values made hostile (or stuck: left as they were)
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      if (h.chance(0.9)) frame.steer_torque[i] = h.uniform(-2.0, 2.0);
      if (h.chance(0.9)) frame.steer_angle[i] = h.uniform(-3.2, 3.2);
      if (h.chance(0.9)) frame.wheel_speed[i] = h.uniform(-6.0, 6.0);
      if (h.chance(0.01)) frame.steer_torque[i] = h.value(60.0);
      if (h.chance(0.01)) frame.steer_angle[i] = h.value(7.0);
      if (h.chance(0.01)) frame.wheel_speed[i] = h.value(40.0);
    }
    const double dt = h.dt();
    switch (h.pick(20)) {
      case 0: check_command(controller.step_with_wrench(frame, {h.value(50.0), h.value(50.0), h.value(10.0)}, dt), p, seed, n); break;
      // open loop: the platform executes the given twist, through MotionControl's own limits
      case 1: check_command(controller.drive(frame, static_cast<Mode>(1 + h.pick(3)), {h.value(1.0), h.value(1.0), h.value(2.0)}, dt), p, seed, n); break;
      default: check_command(controller.step(frame, dt), p, seed, n); break;
    }
  }
}

// The event driver: stamps in line, jittered, repeated, far ahead or behind, the int64 extremes;
// gaps of every size; scans with every slot. The command must stay finite and within limits.
void fuzz_event_driver(Hostile& h, long inputs, std::uint64_t seed, long& n) {
  ControllerParams p;
  p.shared_control.enabled = true;
  Controller controller(p);
  EventDriverParams dp;
  dp.scan_delay = 0.005;
  EventDriver driver(controller, dp);
  Frame frame;
  std::vector<double> ranges;
  std::int64_t stamp = 0;
  auto hostile_stamp = [&h, &stamp]() -> std::int64_t {
    switch (h.pick(40)) {
      case 0: return std::numeric_limits<std::int64_t>::max();
      case 1: return std::numeric_limits<std::int64_t>::min();
      case 2: return stamp;  // repeated
      case 3: return stamp - 1'000'000;  // behind
      case 4: return stamp + 1'000'000'000'000LL;  // 1000 s ahead
      case 5: return static_cast<std::int64_t>(h.uniform(-9e18, 9e18));
      default: return stamp += 1'000'000 + (h.chance(0.1) ? h.pick(400'000) - 200'000 : 0);
    }
  };
  for (long k = 0; k < inputs; ++k, ++n) {
    if (h.chance(0.02)) {
      const std::int64_t s = hostile_stamp();
      driver.push_scan(s, h.chance(0.9) ? driver.slot(s) : hostile_stamp(), scan_of(h, ranges));
    }
    if (h.chance(0.0005)) driver.reset();
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      frame.steer_torque[i] = h.chance(0.99) ? h.uniform(-2.0, 2.0) : h.value(60.0);
      frame.steer_angle[i] = h.chance(0.99) ? h.uniform(-3.2, 3.2) : h.value(7.0);
      frame.wheel_speed[i] = h.chance(0.99) ? h.uniform(-6.0, 6.0) : h.value(40.0);
    }
    const double gap = h.chance(0.95) ? 1e-3 : h.value(0.1);
    check_command(driver.joint_state(hostile_stamp(), frame, gap), p, seed, n);
    if (!std::isfinite(driver.last_dt()) && driver.restarted()) fail("a restart with a non-finite dt", seed, n);
  }
}

void fuzz_planner(Hostile& h, long inputs, std::uint64_t seed, long& n) {
  const ControllerParams p;
  OccupancyMap map(p.occupancy_map);
  LocalPlanner planner(p.geometry, p.occupancy_map, p.local_planner);
  std::vector<double> ranges;
  double time = 0.0;
  for (long k = 0; k < inputs; ++k, ++n) {
    switch (h.pick(6)) {
      case 0: time += h.chance(0.9) ? 0.1 : h.value(1e3); map.update(scan_of(h, ranges), time); break;
      case 1: map.move({h.value(1.0), h.value(1.0), h.value(2.0)}, h.dt()); break;
      case 2: {
        const double c = map.clearance(h.value(3.0), h.value(3.0));
        if (!(c >= 0.0) || !std::isfinite(c)) fail("a clearance that is not a finite distance", seed, n);
        break;
      }
      case 3: {
        const double d = planner.free_distance(map, h.value(3.0), h.value(3.0));
        if (!(d >= 0.0) || !std::isfinite(d)) fail("a free distance that is not a finite distance", seed, n);
        break;
      }
      default: {
        PushGoal goal;
        goal.rho = h.value(3.0);
        goal.gamma = h.value(2.0);
        goal.point = {h.value(3.0), h.value(3.0)};
        goal.curvature = h.value(2.0);
        goal.arc_length = h.value(3.0);
        goal.path_size = static_cast<std::size_t>(h.pick(static_cast<int>(kMaxPathPoints) + 20));  // even beyond
        for (Vec2& q : goal.path) q = {h.value(3.0), h.value(3.0)};
        goal.active = h.chance(0.5);
        goal.goal_world = {h.value(3.0), h.value(3.0)};
        goal.anchor_world = {h.value(3.0), h.value(3.0)};
        goal.heading = h.value(4.0);
        const Plan plan = planner.plan(map, {h.value(1.0), h.value(1.0), h.value(2.0)},
                                       {h.value(1.0), h.value(1.0), h.value(2.0)}, goal);
        if (!finite(plan.twist)) fail("a non-finite plan", seed, n);
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const long inputs = argc > 1 ? std::atol(argv[1]) : 100000;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  if (inputs <= 0) {
    std::fprintf(stderr, "usage: forceguide_fuzz [inputs > 0] [seed]\n");
    return 2;
  }
  Hostile h(seed);
  long n = 0;
  fuzz_controller(h, inputs - inputs / 5 - inputs / 10, seed, n);
  fuzz_event_driver(h, inputs / 10, seed, n);
  fuzz_planner(h, inputs / 5, seed, n);
  std::printf("forceguide_fuzz: %ld inputs, seed %llu: no crash, no UB report, every output finite and within limits\n",
              n, static_cast<unsigned long long>(seed));
  return 0;
}
