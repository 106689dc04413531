// PushIntent (thesis section 4.5.4, eqs. 4.20-4.21, fig. 4.8): where the person wants to go.
//
// The thesis puts the goal g = rho (cos gamma, sin gamma) in the robot frame, recomputed every
// tick. Then any deviation of the platform (rounding an obstacle) turns the goal with it, and
// after the deviation it points at the wall. Here the intent lives in the odometry frame: a
// sustained forward push anchors an intent line (a point and a heading, the robot's when the
// push began) and re-anchors the goal ahead on it as the robot progresses: the goal is the
// robot's projection on the line plus rho_g (eq. 4.20) along it, turned by gamma_g (eq. 4.21)
// relative to the line's heading, not the robot's -- and only for a deliberate torque:
// observable, beyond turn_torque, sustained for deliberate_time. Such a torque also rotates the
// line itself (toward the bearing gamma_g, at gamma_g / turn_time_constant); a passing torque,
// the platform's own deviation or the estimate's noise do not move the goal off the line. After
// reanchor_after without a push the intent is forgotten and the next push anchors a new one.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "forceguide/filters.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

/// Capacity of the path; the params are validated so that the longest path fits.
inline constexpr std::size_t kMaxPathPoints = 128;

struct PushIntentParams {
  double c_rho_g = 5.0;       ///< C_rho_g of eq. 4.20 [m/N] (table 4.2).
  double c_gamma_g = 3.0;     ///< C_gamma_g of eq. 4.21 [rad/(N m)] (table 4.2).
  /// Torque below this is not an intent to turn [N m] (not given; = ModeSelector's C_tt, the
  /// torque the FSM does not perceive): eq. 4.21 is applied to the torque beyond it, so that
  /// the estimate's noise cannot swing the goal by C_gamma_g = 3 rad per N m.
  double t_deadband = 0.4;
  double rho_max = 3.4;       ///< |rho_g| limit [m]: the goal stays inside the 7 m local map (not given).
  double gamma_max = 1.5707963267948966;  ///< |gamma_g| limit [rad].
  double path_spacing = 0.1;  ///< distance between path points [m] (not given).
  /// Anchor the intent in the odometry frame (false: the thesis's robot-frame goal and arc).
  bool world_anchored = true;
  /// A torque beyond turn_torque [N m] for deliberate_time [s] is deliberate: only then does
  /// eq. 4.21 turn the goal and the intent line (not given: twice C_tt; an unsteady hand's
  /// torque of 0.3 N m rms rarely stays beyond it for half a second).
  double turn_torque = 0.8;
  double deliberate_time = 0.5;
  /// A deliberate torque turns the line toward the bearing gamma_g at gamma_g / this [s].
  double turn_time_constant = 2.0;
  /// No push (rho_g below min_push_rho) this long [s]: the intent is forgotten.
  double reanchor_after = 1.0;
  double min_push_rho = 0.05;  ///< [m]: rho_g below this is no push (C_rho_g x 1 cN).
  /// The world goal's distance ahead follows rho_g through a lag of this [s] (not given): an
  /// intent is slow, and a single low sample of the estimate (a steering transient) must not
  /// pull the goal back beside the robot.
  double reach_time_constant = 0.5;

  void validate() const;
};

struct PushGoal {
  double rho = 0.0;        ///< distance from P to the goal [m], signed: negative behind the robot.
  double gamma = 0.0;      ///< bearing of the goal from the heading [rad], positive to the left.
  Vec2 point{};            ///< the goal in the robot frame [m].
  double curvature = 0.0;  ///< of the thesis's arc through P tangent to x and through g [1/m].
  double arc_length = 0.0; ///< along that arc from P to g [m].
  /// Points every path_spacing to the goal, robot frame: the thesis's arc, or (world anchored)
  /// the intent line from the robot's projection on it to the goal.
  std::array<Vec2, kMaxPathPoints> path{};
  std::size_t path_size = 0;
  // The world-anchored intent (odometry frame); active is false for the thesis's goal.
  bool active = false;
  Vec2 goal_world{};       ///< the goal [m].
  Vec2 anchor_world{};     ///< the robot's projection on the intent line [m].
  double heading = 0.0;    ///< the intent line's heading [rad].
};

/// What PushIntent carries from one tick to the next (a snapshot): the world-anchored intent
/// line and the times that make a torque deliberate or the intent forgotten.
struct PushIntentState {
  bool active = false;
  Vec2 origin{};           ///< a point of the intent line (odometry frame)
  double heading = 0.0;    ///< its heading
  double heading_cos = 1.0, heading_sin = 0.0;  ///< of heading, kept with it (set_heading)
  double deliberate = 0.0;  ///< how long the torque has been beyond the deadband [s]
  double idle = 0.0;        ///< how long nobody has pushed [s]
  double reach = 0.0;       ///< the lagged rho_g of the world goal [m]
};

class PushIntent {
 public:
  explicit PushIntent(const PushIntentParams& params);

  /// Stateless: the thesis's goal from the forward force and the torque, and the arc to it.
  void compute(const Wrench& wrench, PushGoal& out) const;
  /// One tick: `observable` (WrenchAxis bits) says which components of `wrench` are known;
  /// `pose` is the robot's in the odometry frame; `forward`: the platform moves in Mode 1
  /// (anchoring applies then; otherwise the thesis's goal, and the intent is forgotten).
  void step(const Wrench& wrench, std::uint32_t observable, const Pose& pose, bool forward,
            double dt, PushGoal& out);
  void reset();  ///< restore({}): no intent
  const PushIntentState& state() const { return state_; }
  void restore(const PushIntentState& state) { state_ = state; }

  const PushIntentParams& params() const { return params_; }
  bool active() const { return state_.active; }

 private:
  void set_heading(double heading);
  void world_goal(const Pose& pose, double rho, double gamma, PushGoal& out) const;
  void thesis_goal(const Wrench& wrench, PushGoal& out) const;  ///< eqs. 4.20-4.21, no path
  void thesis_path(PushGoal& out) const;                         ///< the arc through P to it

  PushIntentParams params_;
  PushIntentState state_{};
  LagGain reach_gain_;     ///< the reach's lag, its exact step for the last tick length
};

/// Point at arc length s along the circle through the origin tangent to +x with curvature k
/// (straight line when k = 0), well conditioned for small k.
Vec2 arc_point(double curvature, double s);

/// points[j-1] = arc_point(curvature, j * step) for j = 1..count, at the cost of one sin/cos.
void fill_arc(double curvature, double step, std::size_t count, Vec2* points);

}  // namespace forceguide
