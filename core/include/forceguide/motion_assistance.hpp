// MotionAssistance (thesis section 4.5.3, eqs. 4.18-4.19): the platform behaves as a virtual
// mass-damper in translation and an inertia-damper in rotation.
#pragma once

#include "forceguide/filters.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct MotionAssistanceParams {
  double m_ttf = 10.0;  ///< M_TTF, virtual mass [kg] (table 4.2).
  double d_ttf = 9.0;   ///< D_TTF, translational damping [kg/s] (table 4.2).
  double j_rtf = 5.0;   ///< J_RTF, virtual inertia [kg m^2] (table 4.2).
  double d_rtf = 30.0;  ///< D_RTF, rotational damping [kg m^2/s] (table 4.2).
  double v_max = 0.5;   ///< Vymax, translational speed limit [m/s] (table 4.2).
  double w_max = 1.0;   ///< rotational speed limit [rad/s] (thesis: not given).

  void validate() const;
};

/// The virtual velocity: all MotionAssistance carries from one tick to the next (a snapshot).
struct MotionAssistanceState {
  double speed = 0.0;     ///< along the mode's axis [m/s]
  double yaw_rate = 0.0;  ///< [rad/s]
};

class MotionAssistance {
 public:
  explicit MotionAssistance(const MotionAssistanceParams& params);

  /// Exact zero-order-hold discretisation of V/F = 1/(M s + D) and W/T = 1/(J s + D_r): stable
  /// and exact for any dt > 0, also with D = 0. Mode 1 drives vx from fx, Mode 2 vy from fy,
  /// Mode 3 only rotates; the rotation from tz is computed in every mode (the Supervisor keeps
  /// the ICR on the mode's line). Speeds saturate at v_max and w_max, with the state clamped so
  /// that a long push does not wind up.
  /// step() is propose() then commit().
  Twist step(Mode mode, const Wrench& wrench, double dt);
  /// The twist of the next state, which becomes the state at commit(): the Controller commits
  /// at the end of a tick whose motion went ahead, and a tick held back (the wheels still
  /// turning) leaves the virtual velocity where it was, neither lost nor built up.
  Twist propose(Mode mode, const Wrench& wrench, double dt);
  void commit();
  void reset();
  const MotionAssistanceState& state() const { return state_; }
  void restore(const MotionAssistanceState& state);

  double speed() const { return state_.speed; }        ///< along the mode's axis [m/s]
  double yaw_rate() const { return state_.yaw_rate; }  ///< [rad/s]
  bool saturated() const { return saturated_; }        ///< the last proposal hit a limit
  const MotionAssistanceParams& params() const { return params_; }

 private:
  MotionAssistanceParams params_;
  MotionAssistanceState state_{};
  MotionAssistanceState next_{};
  bool proposed_ = false;  ///< next_ awaits commit()
  bool saturated_ = false;
  LagGain speed_gain_, yaw_gain_;  ///< eqs. 4.18-4.19's exact steps for the last tick length

  static double lag(double x, double u, double m, double d, double dt, LagGain& gain);
};

/// One exact ZOH step of x' = (u - d x) / m over dt.
double first_order_step(double x, double u, double m, double d, double dt);

}  // namespace forceguide
