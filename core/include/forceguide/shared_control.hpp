// SharedControl (annex B, shared_control node): the user's twist or the planner's.
//
// Mode 1 moving forward: the LocalPlanner's twist (it never exceeds the user's). Otherwise the
// user's twist passes, but never unchecked: motion toward space the forward laser cannot see
// (backward, rotation in place) is limited to a slow speed, and every motion is scaled down by
// its time to collision with what the map sees or remembers (as Nav2's collision monitor's
// APPROACH does), so that it slows smoothly and stops short. A stale, rejected or missing scan
// stops all motion but a slow retreat: unknown is never assumed free.
#pragma once

#include <cstdint>

#include "forceguide/geometry.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct SharedControlParams {
  bool enabled = false;        ///< off: the user's twist passes (no laser on the platform).
  double scan_timeout = 0.5;   ///< a scan older than this is stale [s] (ROS issue: 0.5 s).
  double planner_period = 0.05;  ///< re-plan interval [s]; in between the plan is held, capped by the user.
  double unseen_speed = 0.15;  ///< |v| limit toward unseen space (backward) [m/s] (not given).
  double unseen_yaw_rate = 0.3;  ///< |w| limit for rotation in place (the rear sweeps unseen space) [rad/s].
  double min_speed = 0.02;     ///< below this the planner's command is a stop [m/s].

  void validate() const;
};

enum SharedControlFlag : std::uint32_t {
  kSharedNone = 0,
  kSharedPlanner = 1u << 0,     ///< the planner's twist was used
  kSharedLimited = 1u << 1,     ///< the twist was reduced below the user's
  kSharedBlocked = 1u << 2,     ///< no admissible motion: stopped
  kSharedStaleScan = 1u << 3,   ///< no recent accepted scan: forward motion stopped
};

struct SharedControlOutput {
  Twist twist{};
  std::uint32_t flags = kSharedNone;
  Plan plan{};
};

/// What SharedControl carries from one tick to the next (a snapshot; its LocalPlanner's is the
/// planner's own): the plan held between re-plans, when and on which scan it was made, and the
/// twist the wheels execute.
struct SharedControlState {
  SharedControlOutput out{};        ///< the last output, with the plan held
  Twist executing{};
  double since_plan = 0.0;          ///< [s]
  bool has_plan = false;
  std::uint64_t planned_scan = 0;   ///< the map's scan the plan was made on
};

class SharedControl {
 public:
  SharedControl(const Geometry& geometry, const OccupancyMapParams& map, const LocalPlannerParams& planner,
                const SharedControlParams& params);

  /// `scan_age`: time since the last accepted scan [s] (infinity: none yet).
  const SharedControlOutput& step(Mode mode, const Twist& user, const PushGoal& goal,
                                  const OccupancyMap& map, double scan_age, double dt);
  void reset();
  const SharedControlState& state() const { return state_; }
  void restore(const SharedControlState& state) { state_ = state; }
  /// The planner's state: a copy of a planner with the same structural parameters.
  void restore_planner(const LocalPlanner& snapshot) { planner_.restore(snapshot); }
  /// The planner's parameters changed: its fields are computed again at the next plan.
  void forget_planner_fields() { planner_.forget_fields(); }

  const SharedControlParams& params() const { return params_; }
  const LocalPlanner& planner() const { return planner_; }
  /// The twist the wheels actually execute (MotionControl's), for the next plan's window.
  void executed(const Twist& twist) { state_.executing = twist; }

 private:
  Twist forward(const Twist& user, const PushGoal& goal, const OccupancyMap& map, double dt);
  Twist checked_user(Mode mode, const Twist& user, const OccupancyMap& map);

  SharedControlParams params_;
  LocalPlanner planner_;
  SharedControlState state_{};
};

}  // namespace forceguide
