// The benchmark workload shared by the C++ benchmark executable and the Python module
// forceguide._bench (python/bindings/bench_bindings.cpp): a person pushes forward, turns,
// releases, while the wheels follow the commands, so every branch of a realistic tick runs
// (filters, FSM, kinematics, odometry).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "forceguide/controller.hpp"

namespace forceguide::bench {

/// Frames of a synthetic push; the measured angles follow the previous command (aligned wheels).
inline std::vector<Frame> push_frames(const ControllerParams& params, std::size_t count, double dt) {
  Controller controller(params);
  std::vector<Frame> frames(count);
  Frame frame;
  frame.steer_angle = controller.supervisor().default_steer(Mode::kRotation);
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double push = t < 0.2 ? 0.0 : 12.0;        // N forward
    const double turn = t < 1.0 ? 0.0 : 2.0;          // N m
    const Wrench wrench{push, 0.0, turn};
    // Torques the push makes on parallel-ish wheels: rolling forces shared equally.
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      const WheelGeometry& w = params.geometry.wheels[i];
      const double f = -(wrench.fx * std::cos(frame.steer_angle[i])) / 4.0 +
                       wrench.tz * (w.axis.y >= 0.0 ? 1.0 : -1.0) / 2.0;
      frame.steer_torque[i] = w.arm_side * w.arm * f + 1e-3 * std::sin(0.37 * static_cast<double>(k) + static_cast<double>(i));
    }
    frames[k] = frame;
    const Command& c = controller.step(frame, dt);
    frame.steer_angle = c.wheels.steer_angle;
    frame.wheel_speed = c.wheels.wheel_speed;
  }
  return frames;
}

/// Median over `repeats` passes of the mean time of one Controller::step [ns].
inline double median_step_ns(const ControllerParams& params, std::size_t ticks, std::size_t repeats) {
  const double dt = 1e-3;
  const std::vector<Frame> frames = push_frames(params, ticks, dt);
  Controller controller(params);
  std::vector<double> per_tick;
  per_tick.reserve(repeats);
  volatile double sink = 0.0;  // keeps the optimiser from discarding the work
  for (std::size_t r = 0; r < repeats; ++r) {
    controller.reset();
    const auto start = std::chrono::steady_clock::now();
    for (const Frame& f : frames) sink = sink + controller.step(f, dt).twist.vx;
    const auto stop = std::chrono::steady_clock::now();
    per_tick.push_back(std::chrono::duration<double, std::nano>(stop - start).count() /
                       static_cast<double>(frames.size()));
  }
  std::nth_element(per_tick.begin(), per_tick.begin() + static_cast<std::ptrdiff_t>(repeats / 2), per_tick.end());
  return per_tick[repeats / 2];
}

}  // namespace forceguide::bench

namespace forceguide::bench {

/// A scan of a corridor 2.64 m wide with a box 1.5 m ahead, from a laser at the robot's front
/// (beams over `fov` centred ahead; a reading of twice max_range where nothing is within it).
inline std::vector<double> corridor_scan(std::size_t beams, double fov, double max_range) {
  std::vector<double> ranges(beams);
  for (std::size_t b = 0; b < beams; ++b) {
    const double a = -0.5 * fov + fov * static_cast<double>(b) / static_cast<double>(beams - 1);
    const double c = std::cos(a), s = std::sin(a);
    double r = std::numeric_limits<double>::infinity();
    if (std::abs(s) > 1e-9) r = std::min(r, 1.32 / std::abs(s));                   // side walls
    if (c > 1e-9) {                                                                 // box face at x = 1.5
      const double t = 1.5 / c, y = t * s;
      if (std::abs(y - 0.3) < 0.2) r = std::min(r, t);
    }
    ranges[b] = r < max_range ? r : 2.0 * max_range;  // no return: a reading beyond the range
  }
  return ranges;
}

inline double median_of(std::vector<double>& samples) {
  std::nth_element(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(samples.size() / 2), samples.end());
  return samples[samples.size() / 2];
}

/// Median time of one OccupancyMap::update from a `beams`-beam scan [ns].
inline double median_map_update_ns(std::size_t beams, std::size_t repeats) {
  OccupancyMapParams params;
  OccupancyMap map(params);
  const double fov = 270.0 * 3.14159265358979323846 / 180.0;  // a 1081-beam scanner (UTM-30LX)
  const std::vector<double> ranges = corridor_scan(beams, fov, params.max_range);
  const ScanView scan{ranges.data(), beams, -0.5 * fov, 0.5 * fov, fov / static_cast<double>(beams - 1)};
  map.update(scan, 0.0);  // builds the polar table once, as the first scan of a run does
  std::vector<double> samples;
  for (std::size_t r = 0; r < repeats; ++r) {
    map.move({0.3, 0.0, 0.0}, 0.1);  // straight on: the walls of the fixed scan stay where they were seen
    const auto start = std::chrono::steady_clock::now();
    map.update(scan, 0.1 * static_cast<double>(r + 1));
    samples.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count());
  }
  return median_of(samples);
}

/// Median time of one full LocalPlanner::plan [ns]: the wavefront fields of a new scan and
/// every shape (21 x 9 = 189 by default), on the corridor map, moving at 0.4 m/s with a goal
/// 2.5 m ahead and slightly left.
inline double median_plan_ns(std::size_t repeats, int* evaluated = nullptr) {
  OccupancyMapParams map_params;
  OccupancyMap map(map_params);
  const double fov = 240.0 * 3.14159265358979323846 / 180.0;
  const std::vector<double> ranges = corridor_scan(683, fov, map_params.max_range);
  map.update({ranges.data(), ranges.size(), -0.5 * fov, 0.5 * fov, fov / 682.0}, 0.0);
  LocalPlanner planner(azimut3_geometry(), map_params, LocalPlannerParams{});
  PushIntent intent{PushIntentParams{}};
  PushGoal goal;
  intent.compute({3.0, 0.0, 0.05}, goal);
  const Twist current{0.4, 0.0, 0.0}, user{0.5, 0.0, 0.05};
  std::vector<double> samples;
  volatile double sink = 0.0;
  const ScanView scan{ranges.data(), ranges.size(), -0.5 * fov, 0.5 * fov, fov / 682.0};
  for (std::size_t r = 0; r < repeats; ++r) {
    map.update(scan, 0.0);  // a new scan: the plan recomputes its wavefronts
    const auto start = std::chrono::steady_clock::now();
    const Plan plan = planner.plan(map, current, user, goal);
    samples.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count());
    sink = sink + plan.twist.vx;
    if (evaluated != nullptr) *evaluated = plan.evaluated;
  }
  return median_of(samples);
}

}  // namespace forceguide::bench
