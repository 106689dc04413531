// No allocation inside a control step, also after a restore: restoring a snapshot copies into
// the buffers the controller allocated at construction (a vector copied into one of the same
// size keeps its storage), so the ticks and scans after it allocate nothing. Counted by this
// test binary's own global operator new.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "forceguide/controller.hpp"
#include "scan_support.hpp"
#include "test_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using forceguide::Command;
using forceguide::Controller;
using forceguide::ControllerParams;
using forceguide::Frame;
using forceguide::kNumWheels;
namespace ft = forceguide::testing;

constexpr double kDt = 1e-3;
constexpr double kPi = 3.14159265358979323846;

}  // namespace

// A forward push on wheels that follow their commands exactly, a laser that sees a wall 3 m ahead
// (its ranges made before counting: the test's own vectors are not the controller's).
TEST(NoAllocation, TicksAndScansAfterARestoreAllocateNothing) {
  ControllerParams p;
  p.shared_control.enabled = true;
  Controller controller(p);
  ft::Scene wall;
  wall.segments = {{{3.0, -3.0}, {3.0, 3.0}}};
  const ft::ScanGeometry g;
  const std::vector<double> ranges = ft::ranges_of(wall, p.occupancy_map, g);
  const forceguide::ScanView scan = ft::view_of(ranges, g);
  forceguide::WheelArray steer{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};
  forceguide::WheelArray speed{};
  auto run = [&](int from, int to) {
    for (int k = from; k < to; ++k) {
      if (k % 50 == 0) controller.update_scan(scan);
      const forceguide::Wrench push{k < 200 ? 0.0 : 12.0, 0.0, 0.0};
      Frame f;
      f.steer_torque = ft::torques_of_rolling(p.geometry, ft::compliant_rolling_forces(p.geometry, steer, push, p.estimator.rho));
      for (std::size_t i = 0; i < kNumWheels; ++i) f.steer_torque[i] += 2e-3 * std::sin(0.37 * k + static_cast<double>(i));
      f.steer_angle = steer;
      f.wheel_speed = speed;
      const Command& c = controller.step(f, kDt);
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        const double rate = (c.wheels.steer_angle[i] - steer[i]) / kDt;
        const forceguide::WheelGeometry& w = p.geometry.wheels[i];
        speed[i] = c.wheels.wheel_speed[i] - w.arm_side * w.arm * rate / p.geometry.wheel_radius;
      }
      steer = c.wheels.steer_angle;
    }
  };
  run(0, 2000);
  const long at_snapshot = g_allocations.load();
  const forceguide::ControllerState snapshot = controller.snapshot();
  EXPECT_GT(g_allocations.load() - at_snapshot, 0) << "a snapshot allocates (the map's copy): the count counts";
  const forceguide::WheelArray steer_then = steer, speed_then = speed;
  run(2000, 3000);
  ASSERT_GT(controller.last().twist.vx, 0.05);  // moving: the planner runs

  const long before = g_allocations.load();
  run(3000, 3500);
  EXPECT_EQ(g_allocations.load() - before, 0) << "ticks and scans";

  const long at_restore = g_allocations.load();
  controller.restore(snapshot);
  steer = steer_then;
  speed = speed_then;
  run(2000, 3500);
  EXPECT_EQ(g_allocations.load() - at_restore, 0) << "a restore and the ticks and scans after it";

  Controller fresh(p);
  const long into_fresh = g_allocations.load();
  fresh.restore(snapshot);
  EXPECT_EQ(g_allocations.load() - into_fresh, 0) << "a restore into a new controller";
}
