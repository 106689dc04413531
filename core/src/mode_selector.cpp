#include "forceguide/mode_selector.hpp"

#include <cmath>

#include "validation.hpp"

namespace forceguide {

void ModeSelectorParams::validate() const {
  detail::require_positive(c_tf, "ModeSelectorParams.c_tf");
  detail::require_positive(c_tt, "ModeSelectorParams.c_tt");
  detail::require_positive(c_in, "ModeSelectorParams.c_in");
  detail::require_non_negative(c_dwell, "ModeSelectorParams.c_dwell");
}

ModeSelector::ModeSelector(const ModeSelectorParams& params) : params_(params) { params_.validate(); }

void ModeSelector::reset() {
  mode_ = Mode::kRotation;
  inactive_time_ = 0.0;
  pushed_time_ = 0.0;
  pushed_fx_ = pushed_fy_ = 0.0;
}

Mode ModeSelector::step(const Wrench& wrench, bool standstill, double dt) {
  const double force = norm(wrench.fx, wrench.fy);
  const bool pushed = force > params_.c_tf;
  const bool perceived = pushed || std::abs(wrench.tz) > params_.c_tt;
  inactive_time_ = perceived ? 0.0 : inactive_time_ + dt;  // the thesis's counter c_in
  pushed_time_ = pushed ? pushed_time_ + dt : 0.0;
  pushed_fx_ = pushed ? pushed_fx_ + wrench.fx * dt : 0.0;
  pushed_fy_ = pushed ? pushed_fy_ + wrench.fy * dt : 0.0;

  if (!standstill) return mode_;  // fig. 4.7: the wheels re-orient only at rest
  if (mode_ == Mode::kRotation && pushed && pushed_time_ >= params_.c_dwell - 1e-12) {
    // The direction over the dwell, not the last tick's: at a push's onset near C_tf a tick's
    // estimate in Mode 3 is +-0.8 N in each component (a forward push once chose Mode 2).
    mode_ = std::abs(pushed_fx_) >= std::abs(pushed_fy_) ? Mode::kForward : Mode::kLateral;
  } else if (mode_ != Mode::kRotation && inactive_time_ >= params_.c_in) {
    mode_ = Mode::kRotation;
  }
  return mode_;
}

}  // namespace forceguide
