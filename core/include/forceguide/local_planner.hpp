// LocalPlanner (thesis section 4.5.5, eq. 4.22): the Dynamic Window Approach for Mode 1, with
// costs through free space and candidates that can leave the straight line early enough.
//
// The thesis's DWA rolls out constant (v, w) arcs and scores their end by the straight-line
// distance to a goal. In front of an obstacle that makes slowing down straight the best choice
// to the very end: every arc that turns away ends farther from the goal, and by the time the
// straight one is refused the platform is too slow and too close for any arc to clear it.
// Here (docs/physics.md argues the design):
//  - Candidates are shapes, not speeds: a curvature profile that ramps from the curvature the
//    platform executes now to k1 (at the rate MotionControl's ICR slew allows), holds it to
//    switch_distance, ramps to k2 and holds it to reach (two arcs joined by ramps: a swerve and
//    a return). Each is rolled out over distance with the real footprint.
//  - Its speed follows from its free distance d (the first collision, or reach): the fastest
//    v <= the user's and the dynamic window's that still leaves time_to_collision and the
//    braking distance: v = min(v_user, v_now + accel window_time, d / ttc, sqrt(2 accel d)).
//  - Eq. 4.22 scores it: C = C_d_goal d_goal + C_d_path d_path + C_speed / (v + 1), with d_goal the
//    distance *through free cells* from the end of its free part to the goal, and d_path the
//    mean distance through free cells to the push path (wavefronts from the goal and from the
//    path, computed once per scan as ROS base_local_planner's map_grid does), plus a small
//    tie-break toward the curvature executed now.
//  - The footprint is the robot: the chassis rectangle and each wheel's swept circle (the
//    contact offset L_arm from the steering axis, the tyre's half width and radius), from the
//    geometry, plus safety_margin.
//  - The shapes are rolled out best first (plan, in local_planner.cpp): a bound of each one's
//    cost from its geometry and its first arc, and only those whose bound can beat the best
//    found are rolled out against the map; the wavefronts are settled only as far as the
//    distances read need (Wavefront). The plan is the one of rolling out every shape over
//    wavefronts of the whole grid, to the bit.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "forceguide/geometry.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/types.hpp"
#include "forceguide/wavefront.hpp"

namespace forceguide {

struct LocalPlannerParams {
  int curvature_samples = 21;    ///< k1 values over [-1/min_turn_radius, 1/min_turn_radius] (not given).
  int return_samples = 9;        ///< k2 values over the same range (not given): 21 x 9 = 189 shapes.
  /// Where the second arc begins [m] (not given). Known limit (issue 12, session 7): the plan
  /// executes a shape's first arc and re-plans, so a shape that holds its course to the switch
  /// and turns hard after it is a promise re-made at every plan -- in front of a box the
  /// platform held its course while the turn stayed 0.6 m ahead, until no turn could clear it.
  /// 0.4 m passed 77 of the 89 random corridors with 5 cm to spare instead of 73, but then the
  /// platform is turning in corridor layout 1 when test_faults biases a torque sensor at 3 s,
  /// and the statics residual names the fault in 0.295 s, not within 0.1 s (0.5 m: 0.193 s).
  double switch_distance = 0.6;
  double reach = 2.0;            ///< length of each shape [m] (not given): past a 0.4 m obstacle and back.
  double step = 0.1;             ///< between rolled-out poses [m] (a map cell; the footprint's circles are wider).
  double horizon = 2.0;          ///< kept for the time-to-collision scaling of SharedControl [s].
  double sim_dt = 0.1;           ///< its step [s].
  double accel = 1.0;            ///< translational acceleration and braking limit [m/s^2].
  double window_time = 0.25;     ///< the dynamic window spans this much acceleration [s].
  double min_turn_radius = 0.5;  ///< Mode 1: |k| <= 1 / this, as the Supervisor [m].
  double curvature_rate = 2.0;   ///< how fast the executed curvature can change [1/(m s)]:
                                 ///< MotionControl's ICR slew, icr_rate / L_c (0.5 / 0.25).
  double time_to_collision = 1.5;  ///< a shape must leave this much time before its collision [s].
  double safety_margin = 0.05;   ///< footprint inflation [m] (the map's clearance is already conservative by half a cell's diagonal).
  double chassis_half_x = 0.25;  ///< the chassis rectangle [m] (the wheels come from the geometry).
  double chassis_half_y = 0.25;
  double wheel_width = 0.04;     ///< tyre width [m] (its swept circle about the steering axis).
  /// P's cells at least this far from an obstacle's returns are free to cross [m] (not given):
  /// the footprint's half width over the wheels (0.287 m) and safety_margin, so that the way
  /// the wavefronts find is one the footprint check admits.
  double traversable = 0.35;
  /// ... and those nearer than this cannot hold P [m] (not given): the footprint's least half
  /// width (over the wheels' swept discs, 0.313 m) and safety_margin, less half a cell's diagonal
  /// (0.071 m), by which a cell's centre may be nearer an obstacle than the best point of the
  /// cell. Between squeeze and traversable a cell is *tight*: P fits there only with little to
  /// spare, and the wavefronts cross it at squeeze_cost. (Until issue 12's session 7 every cell
  /// within traversable was blocked: a gap with 5 cm to spare per side had no cell centre in
  /// its free band, and the fields saw no way through it until the platform was in front.)
  double squeeze = 0.29;
  int squeeze_cost = 3;          ///< a wavefront step into a tight cell costs this many (not given).
  int unknown_cost = 3;          ///< a wavefront step into an unknown cell costs this many (not given).
  /// ... and one into a cell closer than `squeeze` to an obstacle this many (not given):
  /// crossing is never the short way, yet a goal behind an obstacle still has a distance,
  /// set by the way around it (the least obstacle band to cross, where none is free).
  int blocked_cost = 50;
  /// A free way to the goal longer than the straight line by more than this [m] is not what the
  /// push means (not given): behind a wall across, its end 3 m aside, the thesis's answer stands
  /// -- slow down and stop in front -- and the distances fall back to straight lines. The way's
  /// length is its geometry, each step into an unknown or a tight cell counted once, into a
  /// blocked one blocked_cost times: the premium a shadow or a tight gap pays in the fields is
  /// a preference, not a detour. (Until session 7 it was the field's cost, unknown cells at 3x:
  /// a goal 1 m deep in an obstacle's shadow made a 2 m "detour", and the planner swerved by
  /// straight-line distances, too late, in 16 of the 19 random corridors it failed.)
  double max_detour = 1.5;
  double c_d_goal = 0.8;         ///< table 4.2.
  double c_d_path = 0.6;         ///< table 4.2.
  double c_speed = 0.1;          ///< table 4.2.
  double c_steer = 0.2;          ///< per 1/m away from the executed curvature (not given): the wheels
                                 ///< are not swung between shapes that score alike.
  /// Per metre of shortfall of a shape's least clearance below `comfort` (not given; ROS
  /// base_local_planner's occdist term in spirit): in a gap, the middle is preferred to a side.
  double c_clearance = 1.0;
  double comfort = 0.25;         ///< [m] beyond the footprint's own circles
  double min_speed = 0.02;       ///< a shape slower than this is not admissible [m/s].
  /// ... and so is one with less free distance than this [m] (not given): facing a wall the
  /// platform stops a map cell and a half before the margin instead of creeping the last cell at
  /// d / time_to_collision (0.07 m/s).
  double stop_distance = 0.15;

  void validate() const;
  /// validate(), and what must hold against the map the planner plans on.
  void validate_with(const OccupancyMapParams& map) const;
};

struct Plan {
  Twist twist{};               ///< the command (vx, 0, wz)
  bool found = false;          ///< false: no admissible shape, the command is a stop
  int evaluated = 0;           ///< shapes rolled out
  int admissible = 0;          ///< shapes kept
  double cost = 0.0;           ///< of the best shape
  double free_distance = 0.0;  ///< of the best shape: until its first collision, or reach [m]
  double curvature = 0.0;      ///< k1 of the best shape [1/m]
  double return_curvature = 0.0;  ///< k2 [1/m]
  bool limited = false;        ///< obstacles hold the speed below the user's
};

/// The footprint as circles (robot frame), and the circles about P that decide most poses.
struct Footprint {
  static constexpr std::size_t kMaxCircles = 16;
  Vec2 centre[kMaxCircles] = {};
  double radius[kMaxCircles] = {};
  std::size_t count = 0;
  double outer = 0.0;  ///< every circle lies within this of P
  double inner = 0.0;  ///< the chassis holds the disc of this radius about P
};
Footprint robot_footprint(const Geometry& geometry, const LocalPlannerParams& params);

// Pose advanced by ds along a path of curvature k: the exact arc, by its series (|k ds| <= 0.25
// here, so the terms kept are exact to ~1e-7), rotating (c, s) without a sine or cosine. The
// series of the last (k, ds) is kept: a shape holds its curvature over most of its steps.
struct PathWalker {
  double x = 0.0, y = 0.0, c = 1.0, s = 0.0, travelled = 0.0;
  void advance(double k, double ds) {
    if (!(k == series_k_ && ds == series_ds_)) series(k, ds);
    x += c * along_ - s * across_;
    y += s * along_ + c * across_;
    const double nc = c * cd_ - s * sd_;
    s = s * cd_ + c * sd_;
    c = nc;
    const double norm = 1.5 - 0.5 * (c * c + s * s);  // keeps (c, s) on the unit circle
    c *= norm;
    s *= norm;
    travelled += ds;
  }

 private:
  void series(double k, double ds) {
    const double d = k * ds, d2 = d * d;
    along_ = ds * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);        // sin(d) / k
    across_ = ds * d * (0.5 - d2 / 24.0 + d2 * d2 / 720.0);  // (1 - cos d) / k
    cd_ = 1.0 - d2 / 2.0 + d2 * d2 / 24.0;
    sd_ = d * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);
    series_k_ = k;
    series_ds_ = ds;
  }
  double series_k_ = std::numeric_limits<double>::quiet_NaN(), series_ds_ = 0.0;
  double along_ = 0.0, across_ = 0.0, cd_ = 1.0, sd_ = 0.0;
};

class LocalPlanner {
 public:
  static constexpr std::size_t kMaxReturnSamples = 51;  ///< LocalPlannerParams::return_samples at most

  LocalPlanner(const Geometry& geometry, const OccupancyMapParams& map, const LocalPlannerParams& params);

  /// `current`: the twist being executed; `user`: MotionAssistance's (after the Supervisor),
  /// whose vx > 0 caps the speed; `goal`: PushIntent's goal and path (robot frame, now).
  Plan plan(const OccupancyMap& map, const Twist& current, const Twist& user, const PushGoal& goal);

  /// True if the footprint at robot-frame pose (x, y, yaw) is closer than the margin to an
  /// occupied or unknown cell.
  bool collides(const OccupancyMap& map, double x, double y, double yaw) const;
  /// Distance along the constant-curvature path from P until the footprint first collides, up
  /// to `reach` [m] (reach is clamped to what the map can hold).
  double free_distance(const OccupancyMap& map, double curvature, double reach) const;
  /// Time along the arc (v, w) until the footprint first collides, up to the horizon [s] (with
  /// the margin that is left where the robot stands, as plan(): see update_margin).
  double time_free(const OccupancyMap& map, const Twist& twist);
  /// Forgets the margin left from a pose inside the margin (and the cached fields).
  void reset();

  /// The wavefront distances [m] through free cells to the goal and to the path, sampled at a
  /// robot-frame point (as of the last plan); large where no free way leads there.
  double goal_distance(const OccupancyMap& map, double x, double y) const;
  double path_distance(const OccupancyMap& map, double x, double y) const;

  const LocalPlannerParams& params() const { return params_; }
  const Footprint& footprint() const { return footprint_; }

 private:
  /// A shape being rolled out: where it is, and what its cost needs so far.
  struct Rollout {
    PathWalker walk;
    double k = 0.0, path_sum = 0.0, least = 0.0, free = 0.0;
    int poses = 0;
    bool collided = false;
    bool abandoned = false;  ///< its cost bound rose above the best cost: not rolled out further
    Vec2 end{};  ///< the last free pose within goal_along
  };
  /// What every shape of one plan shares.
  struct Window {
    double margin = 0.0, k_now = 0.0, k_max = 0.0, ramp = 0.0, goal_along = 0.0, v_cap = 0.0;
    int steps = 0, switch_step = 0;
    Vec2 goal{};              ///< where the goal distances are from (robot frame now), for the bounds
    double goal_slack = 0.0;  ///< what the goal distances may lose to roundings there [m]
  };
  /// A shape's cost from below, before its roll-out against the map (see plan).
  struct ShapeBound {
    double cost = 0.0;
    std::int32_t shape = 0;        ///< i n2 + j
    bool admissible_known = true;  ///< counted in Plan::admissible already
    double but_clearance = 0.0;    ///< the bound's terms but the clearance's (the same sums)
  };
  /// The best shape so far: of the least cost, and of equal ones the first (i n2 + j).
  struct Choice {
    double cost = 0.0;
    std::int32_t shape = 0;
    /// Shape `by`, of cost (or cost bound) cost_bound, would be chosen over this one.
    bool beaten_by(double cost_bound, std::int32_t by) const {
      return cost_bound < cost || (cost_bound == cost && by < shape);
    }
  };

  bool collides_at(const OccupancyMap& map, double x, double y, double cos_yaw, double sin_yaw) const;
  /// One step of r toward curvature `target`; false where the footprint hits (r.collided, r.free).
  bool advance_clear(const OccupancyMap& map, const Window& w, Rollout& r, double target, double& slack) const;
  /// Rolls r out toward curvature `target` up to step steps_to.
  void roll(const OccupancyMap& map, const Window& w, Rollout& r, double target, int steps_to) const;
  /// Rolls out the return of first arc r toward k2 to the reach; abandons it (r.abandoned) as
  /// soon as its cost bound cannot beat `chosen`.
  void roll_return(const OccupancyMap& map, const Window& w, Rollout& r, double k1, double k2,
                   const ShapeBound& bound, const Choice& chosen);
  double speed(const Window& w, double free) const;
  bool admissible(const Window& w, double free) const;
  double shape_cost(const OccupancyMap& map, const Window& w, const Rollout& r, double k1, double v) const;
  double k1_of(const Window& w, int i) const;  ///< the i-th of curvature_samples
  double k2_of(const Window& w, int i, int j) const;  ///< the j-th of return_samples
  /// Appends the bounds of the returns of first arc i to bounds_ (from `bounded`); counts those
  /// known to be admissible. Returns the new count.
  std::size_t bound_returns(const Window& w, const Rollout& first, int i, std::size_t bounded, int& admissible_count);
  void consider(const OccupancyMap& map, const Window& w, const Rollout& r, double k1, double k2,
                std::int32_t shape, Plan& best, Choice& chosen) const;
  /// Rolls out the returns bounded in bounds_[0, bounded), least bound first, while one can
  /// still beat the best; counts the admissible ones not counted yet.
  void roll_out_best_first(const OccupancyMap& map, const Window& w, std::size_t bounded, Plan& best, Choice& chosen);
  bool clear_with_margin(const OccupancyMap& map, double x, double y, double cos_yaw, double sin_yaw,
                         double look, double margin, double& slack) const;
  /// The margin for the motions planned now: safety_margin, or, closer than that to something,
  /// the least clearance read since (the platform moves along or away, never closer).
  double update_margin(const OccupancyMap& map);
  void update_fields(const OccupancyMap& map, const PushGoal& goal);
  void seed_wavefront(const OccupancyMap& map, Wavefront& wave, bool from_path, const PushGoal& goal);
  double sample(const OccupancyMap& map, Wavefront& wave, double x, double y) const;
  /// The length [m] of the way from P to the goal that the goal wavefront found (sampled as
  /// sample() at P, after it): its geometry, blocked cells at their weight (max_detour).
  double way_length(const OccupancyMap& map, const Wavefront& wave) const;

  LocalPlannerParams params_;
  Footprint footprint_{};
  double margin_floor_ = 0.0;  ///< the margin inside the margin (safety_margin: not inside) [m]
  // The wavefronts to the goal and to the path over the map's grid (the frame of its last
  // scan), padded by one cell each side, buffers allocated once. Mutable: they are settled as
  // far as the distances read so far need (Wavefront::distance), a read settles more of the
  // same fixed values.
  mutable Wavefront goal_wave_, path_wave_;
  std::vector<std::uint8_t> traversable_;  ///< wavefront step weight of each cell (0: the border)
  std::vector<Rollout> first_arcs_;        ///< each k1's first arc, this plan (allocated once)
  std::vector<ShapeBound> bounds_;         ///< the shapes still to roll out, this plan
  std::vector<Vec2> poses_;                ///< a return's poses, by step (roll_return)
  std::uint64_t fields_scan_ = ~std::uint64_t{0};  ///< the scan the fields were computed for
  Vec2 fields_goal_{};                             ///< and the goal (scan frame)
  bool fields_valid_ = false;
  bool goal_reached_ = false, path_reached_ = false;  ///< a free way leads from P to them
  Vec2 goal_point_{};                                 ///< the plan's goal and path (robot frame)
  std::array<Vec2, kMaxPathPoints> path_{};
  std::size_t path_size_ = 0;

 public:
  // Snapshots (Controller::snapshot): a copy of the planner is its state -- the margin floor,
  // the fields of the last plan with their scan and goal, its goal and path -- and may allocate.
  /// Takes everything from `snapshot` but the parameters and what follows from them alone (the
  /// footprint; the buffers' sizes are the same: Controller refuses other structural parameters).
  void restore(const LocalPlanner& snapshot);
  /// The fields were computed under other parameters: the next plan computes them again.
  void forget_fields() { fields_valid_ = false; }
};

}  // namespace forceguide
