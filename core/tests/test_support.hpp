// Helpers shared by the GoogleTest files.
#pragma once

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace forceguide::testing {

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
