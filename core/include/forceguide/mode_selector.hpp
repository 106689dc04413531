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

class ModeSelector {
 public:
  explicit ModeSelector(const ModeSelectorParams& params);

  /// Starts in Mode 3. From Mode 3, a force above C_tf for c_dwell selects Mode 1 or Mode 2 by
  /// the force's direction over that dwell (|mean fx| >= |mean fy|: Mode 1);
  /// after C_in seconds without a perceived force or torque the machine returns to Mode 3.
  /// Every change waits for `standstill` (the wheels must stop to re-orient).
  Mode step(const Wrench& wrench, bool standstill, double dt);
  void reset();

  Mode mode() const { return mode_; }
  double inactive_time() const { return inactive_time_; }  ///< c_in of the thesis [s].
  const ModeSelectorParams& params() const { return params_; }

 private:
  ModeSelectorParams params_;
  Mode mode_ = Mode::kRotation;
  double inactive_time_ = 0.0;
  double pushed_time_ = 0.0;  ///< how long the force has been above C_tf [s]
  double pushed_fx_ = 0.0, pushed_fy_ = 0.0;  ///< the force integrated over that time [N s]
};

}  // namespace forceguide
