// ModeSelector (thesis section 4.5.2, fig. 4.7): the finite-state machine choosing the
// locomotion mode from the applied wrench.
#pragma once

#include "forceguide/types.hpp"

namespace forceguide {

struct ModeSelectorParams {
  double c_tf = 1.5;  ///< C_tf: force that leaves Mode 3 [N] (table 4.2).
  double c_tt = 0.4;  ///< torque below which no torque is "perceived" for inactivity [N m]
                      ///< (thesis: not given; about C_tf times L_diag).
  double c_in = 2.0;  ///< C_in: inactivity period before returning to Mode 3 [s] (not given).
  /// From Mode 3 the force must stay above C_tf this long before its direction picks the mode
  /// [s] (not given): at a push's onset the four torques cross the dead zone (eq. 4.4) one by
  /// one, and the first ticks' direction is the order they crossed in, not the push's.
  double c_dwell = 0.08;

  void validate() const;
};

/// What ModeSelector carries from one tick to the next (a snapshot): the mode and its counters.
struct ModeSelectorState {
  Mode mode = Mode::kRotation;
  double inactive_time = 0.0;  ///< the thesis's counter c_in [s]
  double pushed_time = 0.0;    ///< how long the force has been above C_tf [s]
  double pushed_fx = 0.0, pushed_fy = 0.0;  ///< the force integrated over that time [N s]
};

class ModeSelector {
 public:
  explicit ModeSelector(const ModeSelectorParams& params);

  /// Starts in Mode 3. From Mode 3, a force above C_tf for c_dwell selects Mode 1 or Mode 2 by
  /// the force's direction over that dwell (|mean fx| >= |mean fy|: Mode 1);
  /// after C_in seconds without a perceived force or torque the machine returns to Mode 3.
  /// Every change waits for `standstill` (the wheels must stop to re-orient).
  Mode step(const Wrench& wrench, bool standstill, double dt);
  void reset();  ///< restore({}): Mode 3, no push
  const ModeSelectorState& state() const { return state_; }
  void restore(const ModeSelectorState& state) { state_ = state; }

  Mode mode() const { return state_.mode; }
  double inactive_time() const { return state_.inactive_time; }  ///< c_in of the thesis [s].
  const ModeSelectorParams& params() const { return params_; }

 private:
  ModeSelectorParams params_;
  ModeSelectorState state_{};
};

}  // namespace forceguide
