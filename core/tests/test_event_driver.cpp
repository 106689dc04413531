// Tests of the EventDriver: the policy of event_driver.hpp, stated there, checked event by
// event against stamps chosen by hand (dt = stamp differences in ns, the slots of the scans,
// the out-of-line stamps, the silences).
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "forceguide/event_driver.hpp"

namespace {

using forceguide::Command;
using forceguide::Controller;
using forceguide::ControllerParams;
using forceguide::EventDriver;
using forceguide::EventDriverParams;
using forceguide::Frame;
using forceguide::ScanView;

constexpr std::int64_t kMs = 1'000'000;  // [ns]

EventDriverParams params() {
  EventDriverParams p;
  p.scan_delay = 0.002;
  p.silence = 0.1;
  p.nominal_dt = 1e-3;
  p.scan_capacity = 3;
  return p;
}

struct Rig {
  ControllerParams cp{};
  Controller controller{cp};
  EventDriver driver{controller, params()};
  Frame frame{};
  std::vector<double> ranges = std::vector<double>(181, 2.0);
  ScanView scan() const { return {ranges.data(), ranges.size(), -1.5707963267948966, 1.5707963267948966, 3.141592653589793 / 180.0}; }
  const Command& tick(std::int64_t stamp, double gap = 1e-3) { return driver.joint_state(stamp, frame, gap); }
};

// The first joint state restarts from rest with the nominal dt; then dt is the stamps' step.
TEST(EventDriver, DtIsTheStampDifferenceAfterARestartAtTheNominalDt) {
  Rig r;
  r.tick(5 * kMs, 1e9);
  EXPECT_TRUE(r.driver.restarted());
  EXPECT_DOUBLE_EQ(r.driver.last_dt(), 1e-3);
  r.tick(7 * kMs);
  EXPECT_FALSE(r.driver.restarted());
  EXPECT_DOUBLE_EQ(r.driver.last_dt(), 2e-3);
  EXPECT_NEAR(r.controller.clock(), 3e-3, 1e-15);
}

// A scan goes in before the first joint state stamped at or after stamp + scan_delay, in
// arrival order; the ones behind it wait with it.
TEST(EventDriver, AScanGoesInAtItsSlot) {
  Rig r;
  r.tick(0, 1e9);
  ASSERT_TRUE(r.driver.push_scan(1 * kMs, r.driver.slot(1 * kMs), r.scan()));
  ASSERT_TRUE(r.driver.push_scan(2 * kMs, r.driver.slot(2 * kMs), r.scan()));
  r.tick(2 * kMs);  // slot 3 ms: not yet
  EXPECT_EQ(r.driver.applied_count(), 0u);
  r.tick(3 * kMs);
  ASSERT_EQ(r.driver.applied_count(), 1u);
  EXPECT_EQ(r.driver.applied(0).stamp, 1 * kMs);
  EXPECT_TRUE(r.driver.applied(0).stats.accepted);
  EXPECT_EQ(r.driver.waiting(), 1u);
  r.tick(5 * kMs);
  ASSERT_EQ(r.driver.applied_count(), 1u);
  EXPECT_EQ(r.driver.applied(0).stamp, 2 * kMs);
  EXPECT_EQ(r.driver.waiting(), 0u);
  // a recording's own slot (where the live graph applied it) is honoured as given
  ASSERT_TRUE(r.driver.push_scan(4 * kMs, 9 * kMs, r.scan()));
  r.tick(8 * kMs);
  EXPECT_EQ(r.driver.applied_count(), 0u);
  r.tick(9 * kMs);
  EXPECT_EQ(r.driver.applied_count(), 1u);
}

// Beyond scan_capacity the oldest waiting scan is dropped (and said so); a scan with more
// beams than the map holds goes in at its slot all the same, for the map to reject.
TEST(EventDriver, AFullQueueDropsTheOldestScan) {
  Rig r;
  r.tick(0, 1e9);
  for (int k = 1; k <= 3; ++k) ASSERT_TRUE(r.driver.push_scan(k * kMs, 100 * kMs, r.scan()));
  EXPECT_FALSE(r.driver.push_scan(4 * kMs, 100 * kMs, r.scan()));
  EXPECT_EQ(r.driver.waiting(), 3u);
  std::vector<double> huge(r.cp.occupancy_map.max_beams + 1, 2.0);
  EXPECT_FALSE(r.driver.push_scan(5 * kMs, 100 * kMs, {huge.data(), huge.size(), -1.0, 1.0, 2.0 / static_cast<double>(huge.size() - 1)}));
  r.tick(100 * kMs, 0.0);  // a 100 ms step (max_dt: a long tick): every scan whose slot has come
  ASSERT_EQ(r.driver.applied_count(), 3u);
  EXPECT_EQ(r.driver.applied(0).stamp, 3 * kMs);
  EXPECT_EQ(r.driver.applied(1).stamp, 4 * kMs);
  EXPECT_EQ(r.driver.applied(2).stamp, 5 * kMs);
  EXPECT_FALSE(r.driver.applied(2).stats.accepted);  // the huge one, rejected by the map
  EXPECT_NE(std::string(r.driver.applied(2).stats.rejected_because).find("max_beams"), std::string::npos);
}

// One stamp far ahead is the Controller's kFaultDt and leaves the time reference alone: the
// next message on the old clock steps normally. Two in a row on a new clock: a restart there.
TEST(EventDriver, AStampOutOfLineIsAFaultUntilTheClockHasMovedForGood) {
  Rig r;
  r.tick(0, 1e9);
  r.tick(1 * kMs);
  const std::int64_t ahead = 1000'000 * kMs;  // 1000 s
  EXPECT_NE(r.tick(ahead).faults & forceguide::kFaultDt, 0u);
  EXPECT_FALSE(r.driver.restarted());
  EXPECT_EQ(r.tick(2 * kMs).faults & forceguide::kFaultDt, 0u);
  EXPECT_DOUBLE_EQ(r.driver.last_dt(), 1e-3);
  EXPECT_NE(r.tick(ahead).faults & forceguide::kFaultDt, 0u);  // a stray again ...
  r.tick(ahead + 1 * kMs);                                     // ... and one that follows it
  EXPECT_TRUE(r.driver.restarted());
  EXPECT_DOUBLE_EQ(r.driver.last_dt(), 1e-3);
  r.tick(ahead + 2 * kMs);
  EXPECT_FALSE(r.driver.restarted());
  EXPECT_DOUBLE_EQ(r.driver.last_dt(), 1e-3);
  // a stamp that repeats the last one is out of line too (dt = 0)
  EXPECT_NE(r.tick(ahead + 2 * kMs).faults & forceguide::kFaultDt, 0u);
}

// A silence longer than `silence` (by the caller's clock, whatever the stamps say) restarts
// the Controller from rest with the nominal dt; a NaN gap counts as one.
TEST(EventDriver, ASilenceRestartsFromRest) {
  Rig r;
  r.tick(0, 1e9);
  r.tick(1 * kMs);
  const double clock = r.controller.clock();
  r.tick(2 * kMs, 0.15);
  EXPECT_TRUE(r.driver.restarted());
  EXPECT_DOUBLE_EQ(r.controller.clock(), 1e-3);  // reset, then one nominal tick
  EXPECT_LT(r.controller.clock(), clock + 1e-3);
  r.tick(3 * kMs, std::nan(""));
  EXPECT_TRUE(r.driver.restarted());
  r.tick(4 * kMs);
  EXPECT_FALSE(r.driver.restarted());
}

// Stamps from anywhere (a driver's garbage, a fuzzer): the extremes of int64 are stray stamps
// (kFaultDt), never an overflow, and a scan's slot saturates.
TEST(EventDriver, ExtremeStampsAreOutOfLineNotOverflows) {
  Rig r;
  const std::int64_t lo = std::numeric_limits<std::int64_t>::min(), hi = std::numeric_limits<std::int64_t>::max();
  r.tick(0, 1e9);
  EXPECT_NE(r.tick(hi).faults & forceguide::kFaultDt, 0u);
  EXPECT_NE(r.tick(lo).faults & forceguide::kFaultDt, 0u);  // after the stray hi: lo - hi overflows
  EXPECT_EQ(r.tick(1 * kMs).faults & forceguide::kFaultDt, 0u);  // the old clock again
  EXPECT_EQ(r.driver.slot(hi), hi);
  EXPECT_TRUE(r.driver.push_scan(hi, r.driver.slot(hi), r.scan()));
  r.tick(2 * kMs);
  EXPECT_EQ(r.driver.applied_count(), 0u);  // its slot never comes
}

TEST(EventDriver, InvalidParamsThrowNamingTheField) {
  using forceguide::testing::expect_invalid;
  auto with = [](auto change) {
    return [change] {
      EventDriverParams p;
      change(p);
      p.validate();
    };
  };
  expect_invalid(with([](EventDriverParams& p) { p.scan_delay = -1e-3; }), "EventDriverParams.scan_delay");
  expect_invalid(with([](EventDriverParams& p) { p.silence = 0.0; }), "EventDriverParams.silence");
  expect_invalid(with([](EventDriverParams& p) { p.nominal_dt = std::nan(""); }), "EventDriverParams.nominal_dt");
  expect_invalid(with([](EventDriverParams& p) { p.scan_capacity = 0; }), "EventDriverParams.scan_capacity");
  EXPECT_NO_THROW(EventDriverParams{}.validate());
}

}  // namespace
