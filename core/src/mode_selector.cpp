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

void ModeSelector::reset() { state_ = {}; }

Mode ModeSelector::step(const Wrench& wrench, bool standstill, double dt) {
  const double force = norm(wrench.fx, wrench.fy);
  const bool pushed = force > params_.c_tf;
  const bool perceived = pushed || std::abs(wrench.tz) > params_.c_tt;
  state_.inactive_time = perceived ? 0.0 : state_.inactive_time + dt;  // the thesis's counter c_in
  state_.pushed_time = pushed ? state_.pushed_time + dt : 0.0;
  state_.pushed_fx = pushed ? state_.pushed_fx + wrench.fx * dt : 0.0;
  state_.pushed_fy = pushed ? state_.pushed_fy + wrench.fy * dt : 0.0;

  if (!standstill) return state_.mode;  // fig. 4.7: the wheels re-orient only at rest
  if (state_.mode == Mode::kRotation && pushed && state_.pushed_time >= params_.c_dwell - 1e-12) {
    // The direction over the dwell, not the last tick's: at a push's onset near C_tf a tick's
    // estimate in Mode 3 is +-0.8 N in each component (a forward push once chose Mode 2).
    state_.mode = std::abs(state_.pushed_fx) >= std::abs(state_.pushed_fy) ? Mode::kForward : Mode::kLateral;
  } else if (state_.mode != Mode::kRotation && state_.inactive_time >= params_.c_in) {
    state_.mode = Mode::kRotation;
  }
  return state_.mode;
}

}  // namespace forceguide
