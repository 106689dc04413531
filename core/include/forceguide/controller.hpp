// Controller: the facade that the simulator, the ROS nodes and the replay all drive.
// One tick: InputMonitor -> WrenchEstimator -> ModeSelector -> MotionAssistance -> PushIntent ->
// Supervisor -> SharedControl (OccupancyMap + LocalPlanner, fed by update_scan) ->
// MotionControl (the ICR, coordinated steering). It never reads a clock, a file or a global,
// and never allocates in step() or update_scan(): its clock is the sum of the dt it is given.
#pragma once

#include <cstdint>

#include "forceguide/geometry.hpp"
#include "forceguide/input_monitor.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/mode_selector.hpp"
#include "forceguide/motion_assistance.hpp"
#include "forceguide/motion_control.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/shared_control.hpp"
#include "forceguide/supervisor.hpp"
#include "forceguide/wrench_estimator.hpp"

namespace forceguide {

/// Fault flags. A non-finite frame or dt is a safe stop at once. An implausible frame is
/// rejected (never filtered) and the tick coasts on the last command; a sensor that keeps
/// failing latches kFaultLatched: a safe stop until it has been healthy for a while.
enum Fault : std::uint32_t {
  kFaultNone = 0,
  kFaultSteerTorque = kInputTorqueNonFinite,  ///< a steering torque is NaN or infinite
  kFaultSteerAngle = kInputAngleNonFinite,    ///< a steering angle is NaN or infinite
  kFaultWheelSpeed = kInputSpeedNonFinite,    ///< a wheel speed is NaN or infinite
  kFaultDt = 1u << 3,           ///< dt is not in (0, ControllerOptions::max_dt]
  kFaultWrench = 1u << 4,       ///< an external wrench (step_with_wrench) is NaN or infinite
  kFaultSteerTorqueImplausible = kInputTorqueImplausible,  ///< out of range, or a jump
  kFaultSteerAngleImplausible = kInputAngleImplausible,    ///< faster than the steering turns
  kFaultWheelSpeedImplausible = kInputSpeedImplausible,    ///< out of range, or a jump
  kFaultOdometry = kInputOdometry,            ///< wheel speeds disagree with any common ICR
  kFaultSteerTracking = kInputSteerTracking,  ///< a wheel does not follow its set point
  kFaultLatched = kInputLatched,              ///< a sensor kept failing: stopped until healthy
  kFaultSteerTorqueStuck = kInputTorqueStuck,        ///< a steering torque stopped changing
  kFaultSteerTorqueResidual = kInputTorqueResidual,  ///< the torques disagree (statics residual)
  /// With shared control on: the last scan was rejected, or no trusted scan came for
  /// scan_timeout (a silent laser, none yet, or scans that keep contradicting obstacles seen a
  /// moment ago, ScanStats::suspect): a safe stop until a trusted scan.
  kFaultLaser = 1u << 11,
  kFaultTwist = 1u << 14,       ///< an open-loop twist (drive) is NaN or infinite
};

/// Status flags: normal conditions worth showing.
enum Status : std::uint32_t {
  kStatusNone = 0,
  kStatusStandstill = 1u << 0,  ///< measured and commanded motion below the standstill limits
  kStatusAligning = 1u << 1,    ///< wheels still turning to their set points: motion held
  kStatusSaturated = 1u << 2,   ///< MotionAssistance at a speed limit
  kStatusSteering = 1u << 3,    ///< the wheels are not kinematically consistent (reconfiguring
                                ///< at rest, off their model): the last consistent wrench is held
  kStatusReconfiguring = 1u << 4,  ///< MotionControl turns the wheels at rest to a new ICR
  kStatusIcrLimited = 1u << 5,  ///< the executed twist lags the safe one (the ICR is slewing)
};

struct ControllerOptions {
  double standstill_speed = 0.02;     ///< [m/s] (thesis: not given).
  double standstill_yaw_rate = 0.05;  ///< [rad/s] (thesis: not given).
  /// Motion is held while a wheel is farther than this from its set point [rad] (not given).
  double steer_tolerance = 0.3490658503988659;  // 20 deg
  /// The estimate is kinematically consistent (the statics hold) while the wheel speeds fit
  /// one ICR within this rms [m/s] ...
  double consistency_residual = 0.02;
  /// ... and every wheel is within this of the model of its commanded angle [rad].
  double consistency_angle = 0.05061454830783556;  // 2.9 deg
  /// While the ICR slews faster than this [rad/s], and for settle_time after, the push intent
  /// takes no torque as fresh evidence of a deliberate turn (kStatusSteering). The estimate
  /// itself stands: the estimator removes the tyre fight of a moving ICR (before, it was held).
  double consistency_icr_rate = 0.05;
  /// While the model's acceleration changes faster than this [m/s^3; yaw jerks times 0.25 m],
  /// and for settle_time after, eq. 4.3's compensation is behind the chassis (it rings on the
  /// DEA springs at 10-17 Hz: +-20 N of estimate when the planner brakes at 2 m/s^2): the
  /// estimate is not consistent.
  double consistency_jerk = 15.0;
  double settle_time = 0.15;  ///< [s]
  /// An inconsistent estimate is replaced by the last consistent one for at most this long;
  /// then the wrench is unknown (zero, no component observable) [s]. Unfaded: where the ICR
  /// slews most of the time (a curved path, 89 % of ticks) a 0.5 s fade took the person's own
  /// torque away and the 5 m path 1.1 m off.
  double hold_time = 2.5;
  /// A step longer than this is a gap, not a tick [s] (not given): a kFaultDt stop, and the last
  /// scan is stale from then on (the time it spans is not known). 1e17 s once froze the clock.
  double max_dt = 0.1;

  void validate() const;
};

struct ControllerParams {
  Geometry geometry = azimut3_geometry();
  WrenchEstimatorParams estimator{};
  ModeSelectorParams mode_selector{};
  MotionAssistanceParams motion_assistance{};
  PushIntentParams push_intent{};
  KinematicsParams kinematics{};
  MotionControlParams motion_control{};
  InputMonitorParams monitor{};
  SupervisorParams supervisor{};
  OccupancyMapParams occupancy_map{};
  LocalPlannerParams local_planner{};
  SharedControlParams shared_control{};
  ControllerOptions options{};

  void validate() const;
};

struct Command {
  Mode mode = Mode::kRotation;
  Twist twist{};        ///< the twist the wheels execute: the safe twist through the ICR's slew
  Twist user_twist{};   ///< MotionAssistance's twist before the Supervisor
  Icr icr{};
  WheelCommand wheels{};
  WrenchEstimate estimate{};  ///< wrench, filtered torques, accelerations, rolling forces
  Wrench wrench{};      ///< the wrench that drove the tick: the estimate (the last consistent one
                        ///< while the wheels are not kinematically consistent), or the external one
  std::uint32_t wrench_observable = 0;  ///< WrenchAxis bits of `wrench` that are known
  Pose pose{};          ///< odometry pose: the measured twist integrated since reset
  Twist odometry{};     ///< measured twist from the wheel states
  PushGoal goal{};
  std::uint32_t shared = kSharedNone;  ///< SharedControlFlag bits
  Plan plan{};          ///< the LocalPlanner's last plan (Mode 1 forward)
  double scan_age = 0.0;  ///< time since the last accepted scan [s] (infinite: none yet)
  std::uint32_t faults = kFaultNone;
  std::uint32_t fault_wheels = 0;  ///< bit i: wheel i's readings were at fault
  std::uint32_t status = kStatusNone;
  double odometry_residual = 0.0;  ///< rms misfit of the wheel speeds to one ICR [m/s]
};

/// What the Controller itself carries from one tick to the next (its components' state apart):
/// its clock, the odometry pose, the laser's freshness, the consistency of the estimate, and
/// the last Command.
struct ControllerOwnState {
  double clock = 0.0;            ///< the sum of the dt stepped [s]
  Pose pose{};                   ///< odometry pose, the measured twist integrated
  double last_scan_time = 0.0;   ///< the clock at the last trusted scan [s]
  bool has_scan = false;
  bool laser_rejected = false;   ///< the map rejected the last scan
  bool started = false;          ///< MotionControl starts from the first frame's wheels
  bool was_latched = false;
  bool tracking_ok = true;       ///< this frame's wheels are on the model of their set points
  WrenchEstimate consistent{};   ///< the last kinematically consistent estimate
  double inconsistent_time = 0.0;
  double since_slew = 1e9;       ///< time since the ICR last slewed fast [s]
  double since_jolt = 1e9;       ///< time since the model's acceleration last changed fast [s]
  Twist previous_accel{};        ///< the estimator's model acceleration at the last estimate
  Command command{};             ///< the last Command (last())
};

/// A snapshot of a whole Controller (Controller::snapshot): every component's state and the
/// Controller's own, with the parameters it was taken under. The map and the planner are
/// snapshotted by copy (their memories and fields are large): taking one allocates, restoring
/// one does not. Plain data: copy it, keep several, restore any of them.
struct ControllerState {
  ControllerParams params;  ///< restore() refuses a controller of other structural parameters
  ControllerOwnState controller;
  WrenchEstimatorState estimator;
  ModeSelectorState mode_selector;
  MotionAssistanceState motion_assistance;
  PushIntentState push_intent;
  MotionControlState motion_control;
  InputMonitorState monitor;
  SharedControlState shared_control;
  OccupancyMap map;       ///< a copy; restored but for its parameters
  LocalPlanner planner;   ///< a copy; restored but for its parameters
};

/// Structural parameters: they size buffers, or give the state its meaning, so that a state
/// taken under one value is meaningless under another. Controller::set_params and restore()
/// refuse a change of any of them (std::invalid_argument naming the field); every other
/// parameter may change between two ticks, the state kept (docs/parameters.md):
///  - geometry (all of it), kinematics.icr_length_scale: the set points, the ICR on its sphere,
///    the statics and the odometry are in its coordinates;
///  - estimator.torque_cutoff, torque_ripple_db, accel_filter, accel_cutoff, accel_ripple_db:
///    the filters' delays are in the coordinates of their coefficients;
///  - occupancy_map.resolution, size, max_beams, clearance_cap (the grid and its buffers),
///    laser_position, laser_yaw (the polar table of the scan's geometry), footprint_half_x,
///    footprint_half_y (the cells under the robot);
///  - local_planner.curvature_samples, return_samples, reach, step, unknown_cost, blocked_cost
///    (the buffers of the roll-outs and the wavefronts), chassis_half_x, chassis_half_y,
///    wheel_width, safety_margin (the footprint, and the margin floor carried over against it).
/// Throws std::invalid_argument naming the first structural field that differs (`action`
/// starts the message).
void require_same_structure(const ControllerParams& now, const ControllerParams& other, const char* action);

class Controller {
 public:
  explicit Controller(const ControllerParams& params = ControllerParams{});

  /// One control tick. Never throws: a frame with a non-finite value or a bad dt gives a zero
  /// twist with the fault flags set, leaves the filters untouched and resets the virtual
  /// velocity, so the next good frame is processed normally.
  const Command& step(const Frame& frame, double dt);
  /// The same tick driven by a wrench measured elsewhere (a six-axis sensor on the handle, as
  /// in the thesis's comparison trials, or a simulator's ground truth) instead of the estimate.
  /// The estimator still runs, so Command::estimate stays available for comparison. A
  /// non-finite wrench is a kFaultWrench.
  const Command& step_with_wrench(const Frame& frame, const Wrench& wrench, double dt);
  /// An open-loop tick for measurements: the monitor and the estimator run as in step(), but
  /// the platform is driven along `twist` in `mode` (through MotionControl), whatever the push.
  /// A non-finite twist is a kFaultTwist (a safe stop).
  const Command& drive(const Frame& frame, Mode mode, const Twist& twist, double dt);
  /// A laser scan taken now (between two steps): updates the occupancy map at the current
  /// pose. Invalid beams are ignored and counted; a rejected scan blanks the map.
  const ScanStats& update_scan(const ScanView& scan);
  void reset();

  /// The whole state (ControllerState): restoring it, here or into a Controller built from the
  /// same parameters, and stepping the same inputs gives the same Commands, to the bit.
  /// Allocates (the map's and the planner's copies): never inside a control loop's tick.
  ControllerState snapshot() const;
  /// Restores a snapshot; the parameters stay this controller's. Throws std::invalid_argument
  /// naming the field, and changes nothing, if the snapshot's structural parameters differ.
  void restore(const ControllerState& state);
  /// New parameters from the next tick on, the state kept (the virtual velocity, the filters,
  /// the pose, the map). The whole set is validated first; an invalid one, or one whose
  /// structural parameters differ (require_same_structure), throws std::invalid_argument
  /// naming the field and changes nothing. Allocates: between ticks, not inside one.
  void set_params(const ControllerParams& params);

  const Command& last() const { return state_.command; }
  const ControllerParams& params() const { return params_; }
  const WrenchEstimator& estimator() const { return estimator_; }
  const ModeSelector& mode_selector() const { return mode_selector_; }
  const MotionAssistance& motion_assistance() const { return motion_assistance_; }
  const Kinematics& kinematics() const { return kinematics_; }
  const MotionControl& motion_control() const { return motion_control_; }
  const InputMonitor& monitor() const { return monitor_; }
  const Supervisor& supervisor() const { return supervisor_; }
  const OccupancyMap& occupancy_map() const { return map_; }
  const SharedControl& shared_control() const { return shared_; }
  double clock() const { return state_.clock; }

 private:
  const Command& tick(const Frame& frame, double dt, const Wrench* external, const Twist* open_loop,
                      Mode open_loop_mode);
  std::uint32_t check(const Frame& frame, double dt) const;
  bool sense(const Frame& frame, double dt, const Wrench* external, const Twist* open_loop);
  /// Shared control is on and its laser proves nothing: the last scan untrusted, or stale.
  bool laser_blind() const;
  void choose_wrench(const Wrench* external, double dt);
  void safe_stop(std::uint32_t faults);
  bool at_standstill(const Twist& measured) const;
  double scan_age() const;
  void actuate(const Twist& safe, bool standstill, const Frame& frame, double dt);
  void integrate_pose(const Twist& twist, double dt);

  ControllerParams params_;
  WrenchEstimator estimator_;
  ModeSelector mode_selector_;
  MotionAssistance motion_assistance_;
  PushIntent push_intent_;
  Kinematics kinematics_;
  MotionControl motion_control_;
  InputMonitor monitor_;
  Supervisor supervisor_;
  OccupancyMap map_;
  SharedControl shared_;
  ControllerOwnState state_{};
};

}  // namespace forceguide
