// C++ benchmark of one Controller tick; prints one JSON object. Not a test: figures only.
#include <cstdio>

#include "workload.hpp"

int main() {
  const forceguide::ControllerParams params;
  const double ns = forceguide::bench::median_step_ns(params, 5000, 41);
  int evaluated = 0;
  const double map_ns = forceguide::bench::median_map_update_ns(1081, 201);
  const double plan_ns = forceguide::bench::median_plan_ns(101, &evaluated);
  std::printf("{\"controller_tick_ns_cpp\": %.1f, \"map_update_1081_beams_ns\": %.1f, "
              "\"plan_ns\": %.1f, \"plan_candidates\": %d}\n", ns, map_ns, plan_ns, evaluated);
  return 0;
}
