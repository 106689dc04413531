// Helpers shared by the GoogleTest files.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "forceguide/geometry.hpp"
#include "forceguide/types.hpp"

namespace forceguide::testing {

/// The wrench balanced by ground rolling forces f_i at the contacts B_i (hand statics, written
/// out here rather than taken from the core): F = -sum f_i u_i, T = -sum f_i (B_i x u_i)_z.
inline Wrench wrench_balanced_by(const Geometry& g, const WheelArray& f, const WheelArray& beta) {
  Wrench w;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(beta[i]), s = std::sin(beta[i]);
    const double off = g.wheels[i].arm_side * g.wheels[i].arm;
    const double bx = g.wheels[i].axis.x - off * s, by = g.wheels[i].axis.y + off * c;
    w.fx -= f[i] * c;
    w.fy -= f[i] * s;
    w.tz -= f[i] * (bx * s - by * c);
  }
  return w;
}

/// `make()` must throw std::invalid_argument whose message names `field`.
template <class F>
void expect_invalid(F&& make, const std::string& field) {
  try {
    make();
    ADD_FAILURE() << "no exception; expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace forceguide::testing
