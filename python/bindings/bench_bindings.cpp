// nanobind bindings of the core's benchmark workload (core/bench/workload.hpp): module
// forceguide._bench, kept out of forceguide._core so that the library a controller imports
// carries no benchmark code. `forceguide bench` is its one user.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>

#include "forceguide/controller.hpp"
#include "workload.hpp"

namespace nb = nanobind;
using namespace nb::literals;
namespace fg = forceguide;

namespace {

using Matrix = nb::ndarray<nb::numpy, double, nb::ndim<2>>;

/// The workload's frames as (count, 12) rows: torques, angles, speeds.
Matrix frames_as_rows(const fg::ControllerParams& params, std::size_t count, double dt) {
  const auto frames = fg::bench::push_frames(params, count, dt);
  double* data = new double[12 * count]();
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  for (std::size_t k = 0; k < count; ++k)
    for (std::size_t i = 0; i < fg::kNumWheels; ++i) {
      data[12 * k + i] = frames[k].steer_torque[i];
      data[12 * k + 4 + i] = frames[k].steer_angle[i];
      data[12 * k + 8 + i] = frames[k].wheel_speed[i];
    }
  return Matrix(data, {count, 12}, owner);
}

}  // namespace

NB_MODULE(_bench, m) {
  m.doc() = "The forceguide core's benchmark workload, timed in C++ (forceguide bench).";
  // ControllerParams is forceguide._core's type: imported first so that nanobind knows it.
  nb::module_::import_("forceguide._core");
  m.def("controller_ns", &fg::bench::median_step_ns, "params"_a, "ticks"_a = 5000, "repeats"_a = 41,
        "Median time of one Controller.step in C++ [ns] over `repeats` passes of `ticks` ticks.");
  m.def("map_update_ns", &fg::bench::median_map_update_ns, "beams"_a = 1081, "repeats"_a = 201,
        "Median time of one OccupancyMap.update from a corridor scan [ns].");
  m.def("plan_ns", [](std::size_t repeats) {
          int evaluated = 0;
          const double ns = fg::bench::median_plan_ns(repeats, &evaluated);
          return nb::make_tuple(ns, evaluated);
        }, "repeats"_a = 101, "Median time of one LocalPlanner.plan [ns] and the arcs it evaluates.");
  m.def("frames", &frames_as_rows, "params"_a, "count"_a, "dt"_a,
        "The benchmark workload as (count, 12) rows: torques, angles, speeds.");
}
