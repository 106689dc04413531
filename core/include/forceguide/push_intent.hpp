// PushIntent (thesis section 4.5.4, eqs. 4.20-4.21, fig. 4.8): where the person wants to go.
#pragma once

#include <array>
#include <cstddef>

#include "forceguide/types.hpp"

namespace forceguide {

/// Capacity of the path; the params are validated so that the longest arc fits.
inline constexpr std::size_t kMaxPathPoints = 128;

struct PushIntentParams {
  double c_rho_g = 5.0;       ///< C_rho_g of eq. 4.20 [m/N] (table 4.2).
  double c_gamma_g = 3.0;     ///< C_gamma_g of eq. 4.21 [rad/(N m)] (table 4.2).
  /// Torque below this is not an intent to turn [N m] (not given; = ModeSelector's C_tt, the
  /// torque the FSM does not perceive): eq. 4.21 is applied to the torque beyond it, so that
  /// the estimate's noise cannot swing the goal by C_gamma_g = 3 rad per N m.
  double t_deadband = 0.4;
  double rho_max = 2.5;       ///< |rho_g| limit [m]: the goal stays inside the local map (not given).
  double gamma_max = 1.5707963267948966;  ///< |gamma_g| limit [rad]: at pi/2 the arc is a half circle.
  double path_spacing = 0.1;  ///< distance between path points along the arc [m] (not given).

  void validate() const;
};

struct PushGoal {
  double rho = 0.0;        ///< rho_g [m], signed: negative behind the robot.
  double gamma = 0.0;      ///< gamma_g [rad], positive to the left.
  Vec2 point{};            ///< g = rho (cos gamma, sin gamma) in the robot frame [m].
  double curvature = 0.0;  ///< of the arc through P tangent to x and through g [1/m].
  double arc_length = 0.0; ///< along the arc from P to g [m].
  std::array<Vec2, kMaxPathPoints> path{};  ///< points every path_spacing, the last one is g.
  std::size_t path_size = 0;
};

class PushIntent {
 public:
  explicit PushIntent(const PushIntentParams& params);

  /// Stateless: the goal from the forward force and the torque, and the arc to it.
  void compute(const Wrench& wrench, PushGoal& out) const;
  const PushIntentParams& params() const { return params_; }

 private:
  PushIntentParams params_;
};

/// Point at arc length s along the circle through the origin tangent to +x with curvature k
/// (straight line when k = 0), well conditioned for small k.
Vec2 arc_point(double curvature, double s);

/// points[j-1] = arc_point(curvature, j * step) for j = 1..count, at the cost of one sin/cos.
void fill_arc(double curvature, double step, std::size_t count, Vec2* points);

}  // namespace forceguide
