// Model / state / step: Controller::snapshot, restore and set_params.
//
// The properties, derived without the core:
//  - a snapshot taken at tick k and restored (into the same controller, or into a new one of
//    the same parameters) replays ticks k..N to the bit, whatever the workload did before k;
//  - a snapshot of other structural parameters is refused, naming the field, and so is a
//    set_params that changes one, or that is invalid: nothing changes then;
//  - a parameter changed by set_params acts from the next tick, the state kept: the virtual
//    velocity carries on from where it was along the closed form of the new mass-damper,
//    v(t) = F/D + (v0 - F/D) exp(-D t / M), the pose and the filters continue.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "forceguide/controller.hpp"
#include "forceguide/event_driver.hpp"
#include "scan_support.hpp"
#include "test_support.hpp"

namespace {

using forceguide::Command;
using forceguide::Controller;
using forceguide::ControllerParams;
using forceguide::ControllerState;
using forceguide::Frame;
using forceguide::kNumWheels;
using forceguide::Mode;
using forceguide::Twist;
using forceguide::Vec2;
using forceguide::WheelArray;
using forceguide::Wrench;
namespace ft = forceguide::testing;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;

// A platform that executes its commands exactly: the wheels are where they were told, rolling
// as told (plus the spin an offset contact makes as it swings), the chassis moves by the
// commanded twist (its pose integrated here, in closed form). The push is sensed through the
// compliance statics written out in test_support.hpp.
struct Plant {
  WheelArray steer{-kPi / 4.0, kPi / 4.0, -kPi / 4.0, kPi / 4.0};  // Mode 3, tangent
  WheelArray speed{};
  ft::Pose pose{};  // in the world

  Frame sense(const ControllerParams& p, const Wrench& push, int k) const {
    const WheelArray roll = ft::compliant_rolling_forces(p.geometry, steer, push, p.estimator.rho);
    Frame f;
    f.steer_torque = ft::torques_of_rolling(p.geometry, roll);
    for (std::size_t i = 0; i < kNumWheels; ++i)  // a live sensor's noise
      f.steer_torque[i] += 2e-3 * std::sin(0.37 * k + static_cast<double>(i));
    f.steer_angle = steer;
    f.wheel_speed = speed;
    return f;
  }
  void follow(const ControllerParams& p, const Command& c, double dt) {
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const double rate = std::remainder(c.wheels.steer_angle[i] - steer[i], 2.0 * kPi) / dt;
      const forceguide::WheelGeometry& w = p.geometry.wheels[i];
      speed[i] = c.wheels.wheel_speed[i] - w.arm_side * w.arm * rate / p.geometry.wheel_radius;
    }
    steer = c.wheels.steer_angle;
    const ft::Pose step = ft::twist_pose(c.twist, dt);
    const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
    pose = {pose.x + cy * step.x - sy * step.y, pose.y + sy * step.x + cy * step.y, pose.yaw + step.yaw};
  }
};

// A corridor 2.6 m wide with a post 2.5 m ahead, slightly left: the planner swerves.
ft::Scene world() {
  ft::Scene s;
  s.segments = {{{-3.0, 1.3}, {12.0, 1.3}}, {{-3.0, -1.3}, {12.0, -1.3}}, {{6.0, -1.3}, {6.0, -0.4}}};
  s.circles = {{{2.5, 0.25}, 0.2}};
  return s;
}

// The world as the robot at `pose` sees it.
ft::Scene seen_from(const ft::Scene& w, const ft::Pose& pose) {
  ft::Scene s;
  for (const ft::Circle& c : w.circles) s.circles.push_back({ft::into_frame(pose, c.centre), c.radius});
  for (const ft::Segment& g : w.segments) s.segments.push_back({ft::into_frame(pose, g.a), ft::into_frame(pose, g.b)});
  return s;
}

// The pushes of the workload: forward, a deliberate turn, a release, a push again.
Wrench push_at(int k) {
  const double t = k * kDt;
  if (t < 0.2) return {};
  if (t < 3.0) return {14.0, 0.0, t > 1.5 && t < 2.5 ? 1.5 : 0.0};
  if (t < 3.6) return {};
  return {12.0, 0.0, -0.5};
}

ControllerParams shared_on() {
  ControllerParams p;
  p.shared_control.enabled = true;
  return p;
}

// Every Command field that matters, and the scans' outcomes, as doubles in order.
struct Trace {
  std::vector<double> values;
  void add(double v) { values.push_back(v); }
  void add(const Twist& t) { add(t.vx), add(t.vy), add(t.wz); }
  void add(const Wrench& w) { add(w.fx), add(w.fy), add(w.tz); }
  void add(const WheelArray& a) {
    for (double v : a) add(v);
  }
  void add(const Command& c) {
    add(static_cast<double>(c.mode));
    add(c.twist), add(c.user_twist);
    add(c.icr.x), add(c.icr.y), add(c.icr.z), add(c.icr.eta);
    add(c.wheels.steer_angle), add(c.wheels.wheel_speed);
    add(c.estimate.wrench), add(c.estimate.std), add(c.estimate.resolution);
    add(static_cast<double>(c.estimate.observable)), add(c.estimate.residual);
    add(c.estimate.torque_filtered), add(c.estimate.torque_net), add(c.estimate.rolling_force);
    add(c.estimate.inertial_force), add(c.estimate.accel);
    add(c.wrench), add(static_cast<double>(c.wrench_observable));
    add(c.pose.x), add(c.pose.y), add(c.pose.yaw), add(c.odometry);
    add(c.goal.rho), add(c.goal.gamma), add(c.goal.point.x), add(c.goal.point.y);
    add(static_cast<double>(c.goal.active)), add(c.goal.goal_world.x), add(c.goal.goal_world.y);
    add(c.goal.heading), add(static_cast<double>(c.goal.path_size));
    for (std::size_t j = 0; j < c.goal.path_size; ++j) add(c.goal.path[j].x), add(c.goal.path[j].y);
    add(static_cast<double>(c.shared));
    add(c.plan.twist), add(static_cast<double>(c.plan.found)), add(c.plan.evaluated), add(c.plan.admissible);
    add(c.plan.cost), add(c.plan.free_distance), add(c.plan.curvature), add(c.plan.return_curvature);
    add(static_cast<double>(c.plan.limited));
    add(c.scan_age), add(static_cast<double>(c.faults)), add(static_cast<double>(c.fault_wheels));
    add(static_cast<double>(c.status)), add(c.odometry_residual);
  }
  void add(const forceguide::ScanStats& s) {
    add(static_cast<double>(s.valid)), add(static_cast<double>(s.returns));
    add(static_cast<double>(s.contradicted)), add(static_cast<double>(s.accepted));
  }
};

// Bit for bit (NaN, -0 and infinities included).
void expect_bitwise_equal(const Trace& a, const Trace& b, const std::string& what) {
  ASSERT_EQ(a.values.size(), b.values.size()) << what;
  std::size_t differing = 0, first = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, &a.values[i], sizeof x);
    std::memcpy(&y, &b.values[i], sizeof y);
    if (x != y && differing++ == 0) first = i;
  }
  EXPECT_EQ(differing, 0u) << what << ": first at value " << first << " (" << a.values[first] << " vs "
                           << b.values[first] << ")";
}

// What the workload went through, to show it exercised what it should.
struct Coverage {
  int planned = 0, found = 0, limited = 0, forward = 0, faulted = 0, accepted_scans = 0, moving = 0;
};

// Ticks k in [from, to) of the workload on `controller` and `plant`: a scan every 50 ms (the
// world seen from the plant's pose), a non-finite frame at 2.5 s and a torque glitch at 4.2 s.
void run(Controller& controller, Plant& plant, int from, int to, Trace& trace, Coverage* seen = nullptr) {
  const ControllerParams& p = controller.params();
  const ft::Scene w = world();
  const ft::ScanGeometry g;
  for (int k = from; k < to; ++k) {
    if (k % 50 == 0) {
      const std::vector<double> ranges = ft::ranges_of(seen_from(w, plant.pose), p.occupancy_map, g);
      const forceguide::ScanStats& stats = controller.update_scan(ft::view_of(ranges, g));
      trace.add(stats);
      if (seen != nullptr && stats.accepted) ++seen->accepted_scans;
    }
    Frame frame = plant.sense(p, push_at(k), k);
    if (k == 2500) frame.steer_torque[1] = std::numeric_limits<double>::quiet_NaN();
    if (k == 4200) frame.steer_torque[2] += 30.0;  // a jump no DEA makes: rejected
    const Command& c = controller.step(frame, kDt);
    trace.add(c);
    plant.follow(p, c, kDt);
    if (seen == nullptr) continue;
    if (c.shared & forceguide::kSharedPlanner) ++seen->planned;
    if (c.plan.found) ++seen->found;
    if (c.shared & forceguide::kSharedLimited) ++seen->limited;
    if (c.mode == Mode::kForward) ++seen->forward;
    if (c.faults != 0u) ++seen->faulted;
    if (c.twist.vx > 0.1) ++seen->moving;
  }
}

constexpr int kTicks = 6000;

}  // namespace

// Snapshot at several ticks of a workload that moves, plans around a post, faults and recovers;
// restored into the same controller and into a new one of the same parameters, ticks k..N
// replay to the bit. Taking a snapshot changes nothing either (the first run takes them).
TEST(ControllerState, SnapshotRestoreReplaysBitwise) {
  const ControllerParams p = shared_on();
  Controller controller(p);
  Plant plant;
  const std::vector<int> ks{0, 1, 777, 1490, 2500, 3301, 4200, 5123};
  std::vector<ControllerState> snapshots;
  std::vector<Plant> plants;
  std::vector<std::size_t> at;  // where tick k starts in the trace
  Trace trace;
  Coverage seen;
  int k = 0;
  for (int next : ks) {
    run(controller, plant, k, next, trace, &seen);
    snapshots.push_back(controller.snapshot());
    plants.push_back(plant);
    at.push_back(trace.values.size());
    k = next;
  }
  run(controller, plant, k, kTicks, trace, &seen);
  // The workload did what it is for: the planner ran and bent the motion, the platform moved in
  // Mode 1, scans were taken, faults came and went.
  EXPECT_GT(seen.planned, 1000);
  EXPECT_GT(seen.found, 1000);
  EXPECT_GT(seen.limited, 100);
  EXPECT_GT(seen.forward, 3000);
  EXPECT_GT(seen.moving, 1000);
  EXPECT_GT(seen.accepted_scans, 100);
  EXPECT_GT(seen.faulted, 0);
  EXPECT_LT(seen.faulted, 1000);
  EXPECT_GT(controller.last().pose.x, 0.5);

  for (std::size_t i = 0; i < ks.size(); ++i) {
    const Trace expected{std::vector<double>(trace.values.begin() + static_cast<std::ptrdiff_t>(at[i]), trace.values.end())};
    {
      Plant again = plants[i];
      controller.restore(snapshots[i]);
      Trace replay;
      run(controller, again, ks[i], kTicks, replay);
      expect_bitwise_equal(expected, replay, "the same controller from tick " + std::to_string(ks[i]));
    }
    {
      Controller fresh(p);
      Plant again = plants[i];
      fresh.restore(snapshots[i]);
      Trace replay;
      run(fresh, again, ks[i], kTicks, replay);
      expect_bitwise_equal(expected, replay, "a new controller from tick " + std::to_string(ks[i]));
    }
  }
}

// A snapshot is plain data: a copy restores as the original does, and restoring one snapshot
// twice gives the same run twice (restore() leaves the snapshot as it was).
TEST(ControllerState, CopiedSnapshotsRestoreAlike) {
  const ControllerParams p = shared_on();
  Controller controller(p);
  Plant plant;
  Trace before;
  run(controller, plant, 0, 1700, before);
  const ControllerState original = controller.snapshot();
  const ControllerState copy = original;  // NOLINT(performance-unnecessary-copy-initialization)
  const Plant at = plant;
  Trace a, b, c;
  Plant pa = at, pb = at, pc = at;
  controller.restore(original);
  run(controller, pa, 1700, 3000, a);
  controller.restore(copy);
  run(controller, pb, 1700, 3000, b);
  controller.restore(original);
  run(controller, pc, 1700, 3000, c);
  expect_bitwise_equal(a, b, "the copy");
  expect_bitwise_equal(a, c, "the original again");
}

// set_params with the parameters the controller has is no change at all.
TEST(ControllerState, SetParamsToTheSameParametersChangesNothing) {
  const ControllerParams p = shared_on();
  Controller a(p), b(p);
  Plant pa, pb;
  Trace ta, tb;
  run(a, pa, 0, 2100, ta);
  run(b, pb, 0, 2100, tb);
  b.set_params(p);
  Trace ra, rb;
  run(a, pa, 2100, kTicks, ra);
  run(b, pb, 2100, kTicks, rb);
  expect_bitwise_equal(ra, rb, "after set_params(same)");
}

// Another structural parameter: the snapshot is refused, naming the field, and the controller
// goes on as if nothing had been tried.
TEST(ControllerState, RestoreRefusesOtherStructuralParameters) {
  const ControllerParams p = shared_on();
  Controller source(p);
  Plant plant;
  Trace ignored;
  run(source, plant, 0, 500, ignored);
  const ControllerState snapshot = source.snapshot();

  struct Change {
    const char* field;
    void (*apply)(ControllerParams&);
  };
  const Change changes[] = {
      {"OccupancyMapParams.resolution", [](ControllerParams& q) { q.occupancy_map.resolution = 0.05; }},
      {"OccupancyMapParams.max_beams", [](ControllerParams& q) { q.occupancy_map.max_beams = 1024; }},
      {"Geometry.wheel_radius", [](ControllerParams& q) { q.geometry.wheel_radius *= 1.1; }},
      {"LocalPlannerParams.curvature_samples", [](ControllerParams& q) { q.local_planner.curvature_samples = 11; }},
      {"WrenchEstimatorParams.torque_cutoff", [](ControllerParams& q) { q.estimator.torque_cutoff = 0.1; }},
      {"KinematicsParams.icr_length_scale", [](ControllerParams& q) { q.kinematics.icr_length_scale = 0.3; }},
  };
  for (const Change& change : changes) {
    ControllerParams other = p;
    change.apply(other);
    Controller target(other), twin(other);
    Plant pt, pw;
    Trace tt, tw;
    run(target, pt, 0, 300, tt);
    run(twin, pw, 0, 300, tw);
    ft::expect_invalid([&] { target.restore(snapshot); }, change.field);
    ft::expect_invalid([&] { target.restore(snapshot); }, "structural");
    Trace rt, rw;
    run(target, pt, 300, 900, rt);
    run(twin, pw, 300, 900, rw);
    expect_bitwise_equal(rt, rw, std::string("after the refused restore (") + change.field + ")");
  }
}

// set_params: an invalid set is refused naming the field, one that changes a structural
// parameter too; neither changes anything.
TEST(ControllerState, SetParamsRefusesInvalidOrStructuralChanges) {
  const ControllerParams p = shared_on();
  Controller a(p), twin(p);
  Plant pa, pw;
  Trace ta, tw;
  run(a, pa, 0, 1200, ta);
  run(twin, pw, 0, 1200, tw);

  ControllerParams invalid = p;
  invalid.motion_assistance.d_ttf = -1.0;
  ft::expect_invalid([&] { a.set_params(invalid); }, "MotionAssistanceParams.d_ttf");
  ControllerParams mismatched = p;  // each valid alone, not together
  mismatched.monitor.statics_residual_jolt_max = 1.0;
  ft::expect_invalid([&] { a.set_params(mismatched); }, "InputMonitorParams.statics_residual_jolt_max");
  ControllerParams structural = p;
  structural.occupancy_map.size = 6.0;
  ft::expect_invalid([&] { a.set_params(structural); }, "OccupancyMapParams.size");
  ControllerParams both = structural;  // invalid and structural: validation comes first
  both.motion_assistance.m_ttf = 0.0;
  ft::expect_invalid([&] { a.set_params(both); }, "MotionAssistanceParams.m_ttf");
  EXPECT_EQ(a.params().motion_assistance.d_ttf, p.motion_assistance.d_ttf);
  EXPECT_EQ(a.params().occupancy_map.size, p.occupancy_map.size);

  Trace ra, rw;
  run(a, pa, 1200, kTicks, ra);
  run(twin, pw, 1200, kTicks, rw);
  expect_bitwise_equal(ra, rw, "after the refused set_params");
}

// A new mass-damper (m_ttf, d_ttf) from the next tick on, the state kept. Driven by a measured
// wrench (step_with_wrench) so that the force is exactly F: the platform reaches Mode 1, its
// wheels align, the virtual velocity rises to v0; then set_params. From there the exact
// response of M v' + D v = F from v0 is v(t) = F/D + (v0 - F/D) exp(-D t / M) (the thesis's
// eq. 4.18 in the time domain): each later tick's user twist follows it, not the old one, and
// not one restarted from rest. The pose, the clock, the mode, the filters carry on.
TEST(ControllerState, SetParamsActsFromTheNextTickKeepingTheState) {
  ControllerParams p;
  p.motion_assistance.m_ttf = 10.0;
  p.motion_assistance.d_ttf = 9.0;
  Controller controller(p);
  Plant plant;
  const Wrench push{3.0, 0.0, 0.0};
  const Frame quiet{};  // the wrench comes from elsewhere: torques of nothing
  auto tick = [&](int k) -> const Command& {
    Frame f = plant.sense(p, {}, k);
    f.steer_torque = quiet.steer_torque;
    const Command& c = controller.step_with_wrench(f, push, kDt);
    plant.follow(p, c, kDt);
    return c;
  };
  int k = 0;
  int moving_since = -1;
  for (; k < 8000 && (moving_since < 0 || k < moving_since + 1500); ++k) {
    const Command& c = tick(k);
    ASSERT_EQ(c.faults, 0u) << k;
    if (moving_since < 0 && c.mode == Mode::kForward && !(c.status & forceguide::kStatusAligning)) moving_since = k;
  }
  ASSERT_GE(moving_since, 0);
  const Command before = controller.last();
  const double v0 = before.user_twist.vx;
  ASSERT_GT(v0, 0.1);  // well under way ...
  ASSERT_LT(v0, 0.95 * push.fx / p.motion_assistance.d_ttf);  // ... and not yet at its old speed
  const auto filters_before = controller.estimator().state().torque_filter;
  const double clock_before = controller.clock();

  ControllerParams retuned = p;
  retuned.motion_assistance.m_ttf = 6.0;
  retuned.motion_assistance.d_ttf = 15.0;  // F/D = 0.2 m/s: the platform now slows toward it
  controller.set_params(retuned);
  EXPECT_EQ(controller.params().motion_assistance.d_ttf, 15.0);
  EXPECT_EQ(controller.last().user_twist.vx, v0);  // the last command stands
  EXPECT_EQ(controller.clock(), clock_before);
  for (std::size_t i = 0; i < kNumWheels; ++i) {  // the filters were not reset
    EXPECT_EQ(controller.estimator().state().torque_filter[i].z1, filters_before[i].z1);
    EXPECT_EQ(controller.estimator().state().torque_filter[i].z2, filters_before[i].z2);
  }
  EXPECT_EQ(controller.motion_assistance().speed(), v0);

  const double M = 6.0, D = 15.0, F = push.fx;
  double x = before.pose.x;
  for (int n = 1; n <= 1000; ++n, ++k) {
    const Command& c = tick(k);
    ASSERT_EQ(c.faults, 0u) << n;
    ASSERT_EQ(c.status & forceguide::kStatusAligning, 0u) << n;
    ASSERT_EQ(c.mode, Mode::kForward) << n;
    const double t = n * kDt;
    const double expected = F / D + (v0 - F / D) * std::exp(-D * t / M);
    EXPECT_NEAR(c.user_twist.vx, expected, 1e-12 + 1e-9 * expected) << n;
    // The pose goes on from where it was, by what the wheels did this tick.
    EXPECT_GT(c.pose.x, x) << n;
    EXPECT_LT(c.pose.x - x, 0.6 * kDt) << n;
    x = c.pose.x;
  }
  EXPECT_NEAR(controller.clock(), clock_before + 1000 * kDt, 1e-9);
  // The old mass-damper would still be rising toward F / 9 = 0.33 m/s; the new one slows
  // toward 0.2 m/s.
  const double old_model = F / 9.0 + (v0 - F / 9.0) * std::exp(-9.0 * 1.0 / 10.0);
  EXPECT_LT(controller.last().user_twist.vx, v0);
  EXPECT_GT(old_model - controller.last().user_twist.vx, 0.05);
}

// The EventDriver's state -- scans waiting for their slot, the time reference -- snapshots and
// restores with the Controller's: replaying the same events from there gives the same Commands
// and the same applied scans.
TEST(ControllerState, EventDriverSnapshotReplaysBitwise) {
  const ControllerParams p = shared_on();
  Controller controller(p);
  forceguide::EventDriverParams dp;
  dp.scan_delay = 0.03;
  forceguide::EventDriver driver(controller, dp);
  Plant plant;
  const ft::Scene w = world();
  const ft::ScanGeometry g;
  // The events of ticks [from, to) through driver d: a scan every 40 ms, stamped in 1 ms steps.
  auto events = [&](forceguide::EventDriver& d, Plant& pl, int from, int to, Trace& trace) {
    for (int k = from; k < to; ++k) {
      const std::int64_t stamp = 1'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
      if (k % 40 == 0) {
        const std::vector<double> ranges = ft::ranges_of(seen_from(w, pl.pose), p.occupancy_map, g);
        d.push_scan(stamp, d.slot(stamp), ft::view_of(ranges, g));
      }
      const Command& cmd = d.joint_state(stamp, pl.sense(p, push_at(k), k), 1e-3);
      trace.add(cmd);
      trace.add(d.last_dt());
      trace.add(static_cast<double>(d.waiting()));
      for (std::size_t i = 0; i < d.applied_count(); ++i) trace.add(d.applied(i).stats);
      pl.follow(p, cmd, kDt);
    }
  };
  Trace head;
  events(driver, plant, 0, 1815, head);
  ASSERT_GT(driver.waiting(), 0u);  // a scan waits for its slot at the snapshot
  const ControllerState cs = controller.snapshot();
  const forceguide::EventDriverState ds = driver.state();
  const Plant at = plant;
  Trace expected;
  events(driver, plant, 1815, 3500, expected);

  Controller fresh(p);
  forceguide::EventDriver fresh_driver(fresh, dp);
  fresh.restore(cs);
  fresh_driver.restore(ds);
  Plant again = at;
  Trace replay;
  events(fresh_driver, again, 1815, 3500, replay);
  expect_bitwise_equal(expected, replay, "a new controller and driver");

  forceguide::EventDriverParams other = dp;
  other.scan_capacity = 4;
  forceguide::EventDriver small(fresh, other);
  ft::expect_invalid([&] { small.restore(ds); }, "EventDriverParams.scan_capacity");
}
