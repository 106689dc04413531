// Parameter checks shared by the components' validate(): each throws std::invalid_argument
// with a message naming the field and the offending value.
#pragma once

#include <string>

namespace forceguide::detail {

[[noreturn]] void fail(const std::string& field, const std::string& requirement, double value);
void require_finite(double value, const std::string& field);
void require_positive(double value, const std::string& field);
void require_non_negative(double value, const std::string& field);
void require_in_open_interval(double value, double low, double high, const std::string& field);

}  // namespace forceguide::detail
