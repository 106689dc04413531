// C++ benchmark of one Controller tick; prints one JSON object. Not a test: figures only.
#include <cstdio>

#include "workload.hpp"

int main() {
  const forceguide::ControllerParams params;
  const double ns = forceguide::bench::median_step_ns(params, 5000, 41);
  std::printf("{\"controller_tick_ns_cpp\": %.1f, \"ticks\": 5000, \"repeats\": 41}\n", ns);
  return 0;
}
