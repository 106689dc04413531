// Controller: the facade that the simulator, the ROS nodes and the replay all drive.
// One tick: WrenchEstimator -> ModeSelector -> MotionAssistance -> PushIntent -> Supervisor ->
// SharedControl (OccupancyMap + LocalPlanner, fed by update_scan) -> Kinematics. It never reads
// a clock, a file or a global, and never allocates in step() or update_scan(): its clock is the
// sum of the dt it is given.
#pragma once

#include <cstdint>

#include "forceguide/geometry.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/local_planner.hpp"
#include "forceguide/mode_selector.hpp"
#include "forceguide/motion_assistance.hpp"
#include "forceguide/occupancy_map.hpp"
#include "forceguide/push_intent.hpp"
#include "forceguide/shared_control.hpp"
#include "forceguide/supervisor.hpp"
#include "forceguide/wrench_estimator.hpp"

namespace forceguide {

/// Fault flags: a frame that raises one is not used; the command is a safe stop.
enum Fault : std::uint32_t {
  kFaultNone = 0,
  kFaultSteerTorque = 1u << 0,  ///< a steering torque is NaN or infinite
  kFaultSteerAngle = 1u << 1,   ///< a steering angle is NaN or infinite
  kFaultWheelSpeed = 1u << 2,   ///< a wheel speed is NaN or infinite
  kFaultDt = 1u << 3,           ///< dt is not a finite positive number
  kFaultWrench = 1u << 4,       ///< an external wrench (step_with_wrench) is NaN or infinite
};

/// Status flags: normal conditions worth showing.
enum Status : std::uint32_t {
  kStatusNone = 0,
  kStatusStandstill = 1u << 0,  ///< measured and commanded motion below the standstill limits
  kStatusAligning = 1u << 1,    ///< wheels still turning to their set points: motion held
  kStatusSaturated = 1u << 2,   ///< MotionAssistance at a speed limit
  kStatusSteering = 1u << 3,    ///< wheels steering fast: the wrench is held (not re-estimated)
};

struct ControllerOptions {
  double standstill_speed = 0.02;     ///< [m/s] (thesis: not given).
  double standstill_yaw_rate = 0.05;  ///< [rad/s] (thesis: not given).
  /// Motion is held while a wheel is farther than this from its set point [rad] (not given).
  double steer_tolerance = 0.3490658503988659;  // 20 deg
  /// While a wheel steers faster than this, its DEA torque is mostly the steering itself, not a
  /// push: the wrench that drives the tick is held at its last quasi-static value [rad/s].
  double steering_rate_limit = 0.3;

  void validate() const;
};

struct ControllerParams {
  Geometry geometry = azimut3_geometry();
  WrenchEstimatorParams estimator{};
  ModeSelectorParams mode_selector{};
  MotionAssistanceParams motion_assistance{};
  PushIntentParams push_intent{};
  KinematicsParams kinematics{};
  SupervisorParams supervisor{};
  OccupancyMapParams occupancy_map{};
  LocalPlannerParams local_planner{};
  SharedControlParams shared_control{};
  ControllerOptions options{};

  void validate() const;
};

struct Command {
  Mode mode = Mode::kRotation;
  Twist twist{};        ///< the safe twist sent to the platform [m/s, m/s, rad/s]
  Twist user_twist{};   ///< MotionAssistance's twist before the Supervisor
  Icr icr{};
  WheelCommand wheels{};
  WrenchEstimate estimate{};  ///< wrench, filtered torques, accelerations, rolling forces
  Wrench wrench{};      ///< the wrench that drove the tick: the estimate, or the external one
  Twist odometry{};     ///< measured twist from the wheel states
  PushGoal goal{};
  std::uint32_t shared = kSharedNone;  ///< SharedControlFlag bits
  Plan plan{};          ///< the LocalPlanner's last plan (Mode 1 forward)
  double scan_age = 0.0;  ///< time since the last accepted scan [s] (infinite: none yet)
  std::uint32_t faults = kFaultNone;
  std::uint32_t status = kStatusNone;
};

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
  /// A laser scan taken now (between two steps): updates the occupancy map at the current
  /// pose. Invalid beams are ignored and counted; a rejected scan blanks the map.
  const ScanStats& update_scan(const ScanView& scan);
  void reset();

  const Command& last() const { return command_; }
  const ControllerParams& params() const { return params_; }
  const WrenchEstimator& estimator() const { return estimator_; }
  const ModeSelector& mode_selector() const { return mode_selector_; }
  const MotionAssistance& motion_assistance() const { return motion_assistance_; }
  const Kinematics& kinematics() const { return kinematics_; }
  const Supervisor& supervisor() const { return supervisor_; }
  const OccupancyMap& occupancy_map() const { return map_; }
  const SharedControl& shared_control() const { return shared_; }
  double clock() const { return clock_; }

 private:
  const Command& tick(const Frame& frame, double dt, const Wrench* external);
  std::uint32_t check(const Frame& frame, double dt) const;
  void safe_stop(std::uint32_t faults);
  bool at_standstill(const Twist& measured) const;
  double scan_age() const;

  ControllerParams params_;
  WrenchEstimator estimator_;
  ModeSelector mode_selector_;
  MotionAssistance motion_assistance_;
  PushIntent push_intent_;
  Kinematics kinematics_;
  Supervisor supervisor_;
  OccupancyMap map_;
  SharedControl shared_;
  double clock_ = 0.0;
  double last_scan_time_ = 0.0;
  bool has_scan_ = false;
  WheelArray previous_steer_{};
  bool has_previous_steer_ = false;
  Wrench held_wrench_{};
  Command command_{};
};

}  // namespace forceguide
