// The benchmark workload shared by the C++ benchmark executable and the Python bindings'
// `bench_controller`: a person pushes forward, turns, releases, while the wheels follow the
// commands, so every branch of a realistic tick runs (filters, FSM, kinematics, odometry).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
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
