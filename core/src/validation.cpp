#include "validation.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace forceguide::detail {

void fail(const std::string& field, const std::string& requirement, double value) {
  std::ostringstream message;
  message << field << " must be " << requirement << " (got " << value << ")";
  throw std::invalid_argument(message.str());
}

void require_finite(double value, const std::string& field) {
  if (!std::isfinite(value)) fail(field, "finite", value);
}

void require_positive(double value, const std::string& field) {
  if (!(std::isfinite(value) && value > 0.0)) fail(field, "finite and > 0", value);
}

void require_non_negative(double value, const std::string& field) {
  if (!(std::isfinite(value) && value >= 0.0)) fail(field, "finite and >= 0", value);
}

void require_in_open_interval(double value, double low, double high, const std::string& field) {
  if (!(value > low && value < high)) {
    std::ostringstream requirement;
    requirement << "in (" << low << ", " << high << ")";
    fail(field, requirement.str(), value);
  }
}

}  // namespace forceguide::detail
