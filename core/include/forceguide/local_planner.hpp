// LocalPlanner (thesis section 4.5.5, eq. 4.22): the Dynamic Window Approach adapted to Mode 1.
//
// Samples a translational speed v >= 0 and a rotational speed inside the dynamic window (the
// speeds reachable within window_time at the acceleration limits, capped by MotionAssistance's
// twist), rolls each (v, w) out as an arc over the horizon, rejects the arcs whose footprint
// would touch an occupied or unknown cell too soon (before time_to_collision, or within the
// braking distance), and scores the rest with
//     C = C_d_goal * d_goal + C_d_path * d_path + C_speed / (v + 1)            (eq. 4.22)
// d_goal: from the arc's end to the goal g; d_path: mean distance of the arc's poses to the
// push path (the circle arc of PushIntent). The best arc's (v, w) is the command.
#pragma once

#include <cstddef>

#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct LocalPlannerParams {
  int v_samples = 20;            ///< translational samples (thesis: not given; 20 x 31 = 620 arcs).
  int w_samples = 31;            ///< rotational samples (not given).
  double horizon = 2.0;          ///< roll-out time [s] (not given).
  double sim_dt = 0.1;           ///< between rolled-out poses [s] (one map cell at 1 m/s).
  double accel = 1.0;            ///< translational acceleration and braking limit [m/s^2].
  double yaw_accel = 2.0;        ///< rotational acceleration limit [rad/s^2].
  double window_time = 0.25;     ///< the dynamic window spans this much acceleration [s].
  double w_correction = 0.5;     ///< rotation the planner may add to the user's [rad/s].
  double min_turn_radius = 0.5;  ///< Mode 1: |w| <= v / this, as the Supervisor [m].
  double time_to_collision = 1.5;  ///< an arc must be free at least this long [s].
  double safety_margin = 0.08;   ///< footprint inflation; covers the map's cell sampling [m].
  double c_d_goal = 0.8;         ///< table 4.2.
  double c_d_path = 0.6;         ///< table 4.2.
  double c_speed = 0.1;          ///< table 4.2.

  void validate() const;
};

struct Plan {
  Twist twist{};               ///< the command (vx, 0, wz)
  bool found = false;          ///< false: no admissible arc in the window, the command is a stop
  int evaluated = 0;           ///< arcs rolled out
  int admissible = 0;          ///< arcs kept
  double cost = 0.0;           ///< of the best arc
  double time_free = 0.0;      ///< of the best arc: until its first collision, or the horizon [s]
  bool limited = false;        ///< obstacles hold the speed below the window's top
};

class LocalPlanner {
 public:
  LocalPlanner(const OccupancyMapParams& footprint, const LocalPlannerParams& params);

  /// `current`: the twist being executed; `user`: MotionAssistance's (after the Supervisor),
  /// whose vx > 0 caps the window; `goal`: PushIntent's goal and path.
  Plan plan(const OccupancyMap& map, const Twist& current, const Twist& user, const PushGoal& goal) const;

  /// True if the footprint at robot-frame pose (x, y, yaw) is closer than the margin to an
  /// occupied or unknown cell.
  bool collides(const OccupancyMap& map, double x, double y, double yaw) const;
  /// Time along the arc (v, w) until the footprint first collides, up to the horizon [s].
  double time_free(const OccupancyMap& map, double v, double w) const;
  /// Distance along the arc of `curvature` until the footprint first collides, up to `reach` [m].
  double free_distance(const OccupancyMap& map, double curvature, double reach) const;

  const LocalPlannerParams& params() const { return params_; }

 private:
  bool collides_at(const OccupancyMap& map, double x, double y, double cos_yaw, double sin_yaw) const;

  LocalPlannerParams params_;
  // The footprint rectangle as nine covering circles (centres in the robot frame, one radius),
  // and its circumscribed and inscribed circles about P.
  Vec2 circles_[9];
  double circle_radius_ = 0.0, outer_radius_ = 0.0, inner_radius_ = 0.0;
};

/// Distance from a robot-frame point to the push path: the arc from P of curvature k and length L.
double distance_to_arc(double x, double y, double curvature, double length);

}  // namespace forceguide
