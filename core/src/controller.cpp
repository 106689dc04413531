#include "forceguide/controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "validation.hpp"

namespace forceguide {

void ControllerOptions::validate() const {
  detail::require_positive(standstill_speed, "ControllerOptions.standstill_speed");
  detail::require_positive(standstill_yaw_rate, "ControllerOptions.standstill_yaw_rate");
  if (!(steer_tolerance > 0.0 && steer_tolerance <= 3.14159265358979323846))
    detail::fail("ControllerOptions.steer_tolerance", "in (0, pi]", steer_tolerance);
  detail::require_positive(consistency_residual, "ControllerOptions.consistency_residual");
  detail::require_positive(consistency_angle, "ControllerOptions.consistency_angle");
  detail::require_non_negative(hold_time, "ControllerOptions.hold_time");
  detail::require_positive(consistency_icr_rate, "ControllerOptions.consistency_icr_rate");
  detail::require_non_negative(settle_time, "ControllerOptions.settle_time");
  detail::require_positive(consistency_jerk, "ControllerOptions.consistency_jerk");
  detail::require_positive(max_dt, "ControllerOptions.max_dt");
  if (max_dt > 10.0) detail::fail("ControllerOptions.max_dt", "at most 10 s", max_dt);
}

void ControllerParams::validate() const {
  geometry.validate();
  estimator.validate();
  mode_selector.validate();
  motion_assistance.validate();
  push_intent.validate();
  kinematics.validate();
  motion_control.validate();
  monitor.validate();
  supervisor.validate();
  occupancy_map.validate();
  local_planner.validate_with(occupancy_map);
  shared_control.validate();
  options.validate();
}

namespace {
constexpr double kJerkArm = 0.25;  // [m] yaw jerks times this are commensurable with a jerk at P
bool all_finite(const WheelArray& v) {  // no early exit: four tests, one branch
  return std::isfinite(v[0]) & std::isfinite(v[1]) & std::isfinite(v[2]) & std::isfinite(v[3]);
}

bool finite(const Wrench& w) { return std::isfinite(w.fx) && std::isfinite(w.fy) && std::isfinite(w.tz); }
}  // namespace

Controller::Controller(const ControllerParams& params)
    : params_(params),
      estimator_(params.geometry, params.estimator),
      mode_selector_(params.mode_selector),
      motion_assistance_(params.motion_assistance),
      push_intent_(params.push_intent),
      kinematics_(params.geometry, params.kinematics),
      motion_control_(params.geometry, params.kinematics, params.motion_control),
      monitor_(params.geometry, params.kinematics, params.monitor),
      supervisor_(params.geometry, params.supervisor),
      map_(params.occupancy_map),
      shared_(params.geometry, params.occupancy_map, params.local_planner, params.shared_control) {
  params_.validate();
  reset();
}

void Controller::reset() {
  estimator_.reset();
  mode_selector_.reset();
  motion_assistance_.reset();
  push_intent_.reset();
  monitor_.reset();
  map_.reset();
  shared_.reset();
  state_ = {};
  state_.command.mode = mode_selector_.mode();
  state_.command.wheels.steer_angle = supervisor_.default_steer(state_.command.mode);
  motion_control_.reset(state_.command.wheels.steer_angle, supervisor_.rest_icr(state_.command.mode));
}

namespace {
// Throws, naming `field`, unless a == b (validated parameters: no NaN).
template <typename T>
void require_same(const T& a, const T& b, const char* field, const char* action) {
  if (a == b) return;
  throw std::invalid_argument(std::string(action) + ": " + field +
                              " differs, and it is structural (it sizes buffers or gives the state "
                              "its meaning): build a new Controller for it");
}
}  // namespace

void require_same_structure(const ControllerParams& now, const ControllerParams& other, const char* action) {
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    const WheelGeometry& a = now.geometry.wheels[i];
    const WheelGeometry& b = other.geometry.wheels[i];
    require_same(a.axis.x, b.axis.x, "Geometry.wheels.axis", action);
    require_same(a.axis.y, b.axis.y, "Geometry.wheels.axis", action);
    require_same(a.arm, b.arm, "Geometry.wheels.arm", action);
    require_same(a.arm_side, b.arm_side, "Geometry.wheels.arm_side", action);
    require_same(a.steer_min, b.steer_min, "Geometry.wheels.steer_min", action);
    require_same(a.steer_max, b.steer_max, "Geometry.wheels.steer_max", action);
  }
  require_same(now.geometry.wheel_radius, other.geometry.wheel_radius, "Geometry.wheel_radius", action);
  require_same(now.kinematics.icr_length_scale, other.kinematics.icr_length_scale,
               "KinematicsParams.icr_length_scale", action);
  const WrenchEstimatorParams &e = now.estimator, &f = other.estimator;
  require_same(e.torque_cutoff, f.torque_cutoff, "WrenchEstimatorParams.torque_cutoff", action);
  require_same(e.torque_ripple_db, f.torque_ripple_db, "WrenchEstimatorParams.torque_ripple_db", action);
  require_same(e.accel_filter, f.accel_filter, "WrenchEstimatorParams.accel_filter", action);
  require_same(e.accel_cutoff, f.accel_cutoff, "WrenchEstimatorParams.accel_cutoff", action);
  require_same(e.accel_ripple_db, f.accel_ripple_db, "WrenchEstimatorParams.accel_ripple_db", action);
  const OccupancyMapParams &m = now.occupancy_map, &n = other.occupancy_map;
  require_same(m.resolution, n.resolution, "OccupancyMapParams.resolution", action);
  require_same(m.size, n.size, "OccupancyMapParams.size", action);
  require_same(m.max_beams, n.max_beams, "OccupancyMapParams.max_beams", action);
  require_same(m.clearance_cap, n.clearance_cap, "OccupancyMapParams.clearance_cap", action);
  require_same(m.laser_position.x, n.laser_position.x, "OccupancyMapParams.laser_position", action);
  require_same(m.laser_position.y, n.laser_position.y, "OccupancyMapParams.laser_position", action);
  require_same(m.laser_yaw, n.laser_yaw, "OccupancyMapParams.laser_yaw", action);
  require_same(m.footprint_half_x, n.footprint_half_x, "OccupancyMapParams.footprint_half_x", action);
  require_same(m.footprint_half_y, n.footprint_half_y, "OccupancyMapParams.footprint_half_y", action);
  const LocalPlannerParams &p = now.local_planner, &q = other.local_planner;
  require_same(p.curvature_samples, q.curvature_samples, "LocalPlannerParams.curvature_samples", action);
  require_same(p.return_samples, q.return_samples, "LocalPlannerParams.return_samples", action);
  require_same(p.reach, q.reach, "LocalPlannerParams.reach", action);
  require_same(p.step, q.step, "LocalPlannerParams.step", action);
  require_same(p.unknown_cost, q.unknown_cost, "LocalPlannerParams.unknown_cost", action);
  require_same(p.blocked_cost, q.blocked_cost, "LocalPlannerParams.blocked_cost", action);
  require_same(p.chassis_half_x, q.chassis_half_x, "LocalPlannerParams.chassis_half_x", action);
  require_same(p.chassis_half_y, q.chassis_half_y, "LocalPlannerParams.chassis_half_y", action);
  require_same(p.wheel_width, q.wheel_width, "LocalPlannerParams.wheel_width", action);
  require_same(p.safety_margin, q.safety_margin, "LocalPlannerParams.safety_margin", action);
}

ControllerState Controller::snapshot() const {
  return ControllerState{params_,
                         state_,
                         estimator_.state(),
                         mode_selector_.state(),
                         motion_assistance_.state(),
                         push_intent_.state(),
                         motion_control_.state(),
                         monitor_.state(),
                         shared_.state(),
                         map_,
                         shared_.planner()};
}

void Controller::restore(const ControllerState& state) {
  require_same_structure(params_, state.params, "Controller.restore");  // before anything changes
  estimator_.restore(state.estimator);
  mode_selector_.restore(state.mode_selector);
  motion_assistance_.restore(state.motion_assistance);
  push_intent_.restore(state.push_intent);
  motion_control_.restore(state.motion_control);
  monitor_.restore(state.monitor);
  map_.restore(state.map);
  shared_.restore(state.shared_control);
  shared_.restore_planner(state.planner);
  state_ = state.controller;
}

void Controller::set_params(const ControllerParams& params) {
  params.validate();
  require_same_structure(params_, params, "Controller.set_params");
  // Components built from the new parameters (what they derive from them, derived again),
  // carrying on from the state of the old ones.
  Controller retuned(params);
  retuned.restore(snapshot());
  // The planner's fields of the last scan were computed with these two.
  const LocalPlannerParams &was = params_.local_planner, &now = params.local_planner;
  if (was.traversable != now.traversable || was.max_detour != now.max_detour) retuned.shared_.forget_planner_fields();
  *this = std::move(retuned);
}

std::uint32_t Controller::check(const Frame& frame, double dt) const {
  std::uint32_t faults = kFaultNone;
  if (!all_finite(frame.steer_torque)) faults |= kFaultSteerTorque;
  if (!all_finite(frame.steer_angle)) faults |= kFaultSteerAngle;
  if (!all_finite(frame.wheel_speed)) faults |= kFaultWheelSpeed;
  if (!(dt > 0.0 && dt <= params_.options.max_dt)) faults |= kFaultDt;  // NaN and inf included
  return faults;
}

void Controller::safe_stop(std::uint32_t faults) {
  // Hold the wheels where they were commanded, stop them, and forget the virtual velocity so
  // that the platform restarts from rest, as it really is, on the next good frame.
  motion_assistance_.reset();
  motion_control_.halt();
  state_.consistent = {};  // a push held from before the stop must not restart the platform
  const Twist& was = state_.command.twist;
  if (was.vx != 0.0 || was.vy != 0.0 || was.wz != 0.0) {
    estimator_.expect_mismatch();  // it stops at its own rate, not the command's
  }
  state_.command.faults = faults;
  state_.command.status = kStatusNone;
  state_.command.twist = {};
  state_.command.user_twist = {};
  state_.command.icr = icr_from_twist({}, params_.kinematics.icr_length_scale);
  state_.command.wheels.wheel_speed = {};
  state_.command.estimate = {};
  state_.command.wrench = {};
  state_.command.odometry = {};
}

bool Controller::at_standstill(const Twist& measured) const {
  const ControllerOptions& o = params_.options;
  auto still = [&o](const Twist& t) {
    return norm(t.vx, t.vy) < o.standstill_speed && std::abs(t.wz) < o.standstill_yaw_rate;
  };
  return still(measured) && still(state_.command.twist);
}

const Command& Controller::step(const Frame& frame, double dt) {
  return tick(frame, dt, nullptr, nullptr, Mode::kRotation);
}

const Command& Controller::step_with_wrench(const Frame& frame, const Wrench& wrench, double dt) {
  return tick(frame, dt, &wrench, nullptr, Mode::kRotation);
}

const Command& Controller::drive(const Frame& frame, Mode mode, const Twist& twist, double dt) {
  return tick(frame, dt, nullptr, &twist, mode);
}

const ScanStats& Controller::update_scan(const ScanView& scan) {
  const ScanStats& stats = map_.update(scan, state_.clock);
  state_.laser_rejected = !stats.accepted;
  if (!stats.suspect()) {  // only a trusted scan keeps shared control going
    state_.last_scan_time = state_.clock;
    state_.has_scan = true;
  }
  return stats;
}

bool Controller::laser_blind() const {
  // A rejected scan proves nothing at once; one that contradicts recent obstacles only stops
  // being fresh (thin obstacles seen edge-on do that for a scan or two), so it stops the
  // platform once no trusted scan has come for scan_timeout.
  return params_.shared_control.enabled &&
         (state_.laser_rejected || !(scan_age() <= params_.shared_control.scan_timeout));
}

double Controller::scan_age() const {
  return state_.has_scan ? state_.clock - state_.last_scan_time : std::numeric_limits<double>::infinity();
}

bool Controller::sense(const Frame& frame, double dt, const Wrench* external, const Twist* open_loop) {
  // Physics and the controller's own model check every reading before anything is estimated.
  Command& c = state_.command;
  std::uint32_t non_finite = check(frame, dt);
  if (external != nullptr && !finite(*external)) non_finite |= kFaultWrench;
  if (open_loop != nullptr && !(std::isfinite(open_loop->vx) && std::isfinite(open_loop->vy) && std::isfinite(open_loop->wz)))
    non_finite |= kFaultTwist;
  if (non_finite != kFaultNone) {
    monitor_.reject_non_finite(non_finite, (non_finite & kFaultDt) ? 0.0 : dt);  // a gap is no failing time
    if (!(non_finite & kFaultDt)) estimator_.skip(c.wheels, c.twist, dt);
    if (!(non_finite & kFaultDt)) state_.clock += dt;
    else if (!(dt <= 0.0)) state_.last_scan_time = -std::numeric_limits<double>::infinity();  // a gap of unknown length
    safe_stop(non_finite | (monitor_.last().latched ? kFaultLatched : 0u));
    return false;
  }
  state_.clock += dt;
  if (!state_.started) {  // the wheels are where they are: MotionControl starts from there
    motion_control_.reset(frame.steer_angle, supervisor_.rest_icr(c.mode));
    c.wheels.steer_angle = motion_control_.last().wheels.steer_angle;
    state_.started = true;
  }
  const InputCheck& in = monitor_.check(frame, estimator_.steer_model(), estimator_.steer_model_rate(),
                                        estimator_.started(), dt);
  c.fault_wheels = in.wheels;
  c.odometry_residual = in.odometry_residual;
  if (in.reject) {
    estimator_.skip(c.wheels, c.twist, dt);
  } else {
    c.estimate = estimator_.step(frame, c.wheels, c.twist, in.odometry, dt);
    // Four torques must agree on one wrench; within settle_time of a jolt (the last tick's: a
    // handle jerked) the chassis rings and misfits them without any sensor at fault.
    monitor_.check_statics(c.estimate.residual, state_.since_jolt < params_.options.settle_time, dt);
  }
  if (in.latched) {
    safe_stop(in.faults);
    c.fault_wheels = in.wheels;
    state_.was_latched = true;
    // Stopped: the steering holds where the wheels are, so that a wheel which did not follow
    // its set point is not fought, and the model of the commanded steering meets the
    // measurement again (the latch can then clear); motion restarts from there, from rest.
    motion_control_.reset(frame.steer_angle, supervisor_.rest_icr(c.mode));
    c.wheels.steer_angle = motion_control_.last().wheels.steer_angle;
    return false;
  }
  if (state_.was_latched) {  // healthy again: restart from rest, as after a silence
    state_.was_latched = false;
    motion_assistance_.reset();
  }
  if (in.reject) {  // one implausible frame: coast on the last command, flagged
    c.faults = in.faults;
    return false;
  }
  c.faults = in.faults;  // kFaultSteerTracking while it builds up to the latch
  return true;
}

void Controller::choose_wrench(const Wrench* external, double dt) {
  // The statics hold for wheels that roll about one ICR and follow their set points, while the
  // chassis's acceleration changes slowly enough for eq. 4.3 to follow; otherwise (a wheel off
  // its model, the wheel speeds off one ICR, a jolt) the last consistent estimate stands in,
  // for hold_time at most, then nothing is known. A moving ICR no longer breaks them: the
  // estimator removes the tyre fight it makes (estimator.slew_mass), and wheels reconfiguring
  // at rest roll only as their steering makes them, its own inertia removed.
  Command& c = state_.command;
  const ControllerOptions& o = params_.options;
  state_.since_slew = motion_control_.icr_speed() > o.consistency_icr_rate ? 0.0 : state_.since_slew + dt;
  const Twist& a = c.estimate.accel;
  const double jerk = norm(a.vx - state_.previous_accel.vx, a.vy - state_.previous_accel.vy,
                                 (a.wz - state_.previous_accel.wz) * kJerkArm) / dt;
  state_.previous_accel = a;
  state_.since_jolt = jerk > o.consistency_jerk ? 0.0 : state_.since_jolt + dt;
  const bool jolted = state_.since_jolt < o.settle_time;
  const bool steady = c.odometry_residual <= o.consistency_residual && state_.tracking_ok &&
                      !estimator_.model_mismatch() && !jolted;
  const bool slewing = state_.since_slew < o.settle_time;
  // While the wheels turn (the ICR slews, or they reconfigure at rest and leave up to 0.8 N m of
  // their steering in the torque) a torque is no fresh evidence of a deliberate turn for the
  // push intent: with a hand off the pole the push's own couple would swing its goal.
  if (slewing || motion_control_.last().reconfiguring) c.status |= kStatusSteering;
  if (steady) {
    state_.consistent = c.estimate;
    state_.inconsistent_time = 0.0;
  } else {
    c.status |= kStatusSteering;
    state_.inconsistent_time += dt;
    // Off the model of its own motion the platform is not doing what it is told: nothing it
    // senses is a push, and nothing from before is to be continued.
    if (state_.inconsistent_time > o.hold_time || estimator_.model_mismatch()) state_.consistent = {};
  }
  c.wrench = external != nullptr ? *external : state_.consistent.wrench;
  c.wrench_observable = external != nullptr ? static_cast<std::uint32_t>(kAxesAll) : state_.consistent.observable;
}

void Controller::integrate_pose(const Twist& t, double dt) {
  // The odometry pose: the measured twist, constant over the tick, integrated exactly (an arc).
  const Pose motion = twist_motion(t, dt);
  const double c = std::cos(state_.pose.yaw), s = std::sin(state_.pose.yaw);
  state_.pose.x += c * motion.x - s * motion.y;
  state_.pose.y += s * motion.x + c * motion.y;
  state_.pose.yaw = wrap_angle(state_.pose.yaw + motion.yaw);
}

void Controller::actuate(const Twist& safe, bool standstill, const Frame& frame, double dt) {
  Command& c = state_.command;
  const bool zero = supervisor_.is_zero(safe);
  const MotionControlOutput& motion =
      motion_control_.step(zero ? Twist{} : safe, supervisor_.rest_icr(c.mode), zero, standstill,
                           frame.steer_angle, dt);
  c.twist = motion.twist;
  c.wheels = motion.wheels;
  shared_.executed(motion.twist);  // the next plan's window starts from what the wheels do
  c.icr = icr_from_twist(c.twist, params_.kinematics.icr_length_scale);
  if (motion.limited) c.status |= kStatusIcrLimited;
  // Moving while a wheel is still far from its set point would drag it sideways: hold the
  // motion, and the virtual velocity where it was (neither lost nor built up meanwhile), until
  // the wheels have turned.
  double misalignment = 0.0;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    misalignment = std::max(misalignment,
                            std::abs(angle_difference(frame.steer_angle[i], c.wheels.steer_angle[i])));
  if (motion.reconfiguring) c.status |= kStatusReconfiguring;
  if (motion.reconfiguring || misalignment > params_.options.steer_tolerance) {
    c.status |= kStatusAligning;  // the virtual velocity's step is not committed
    c.twist = {};
    c.wheels.wheel_speed = {};
    c.icr = icr_from_twist({}, params_.kinematics.icr_length_scale);
    return;
  }
  motion_assistance_.commit();  // the end of a tick whose motion went ahead
}

const Command& Controller::tick(const Frame& frame, double dt, const Wrench* external,
                                const Twist* open_loop, Mode open_loop_mode) {
  Command& c = state_.command;
  c.status = kStatusNone;
  if (!sense(frame, dt, external, open_loop)) {
    if (open_loop == nullptr && laser_blind()) c.faults |= kFaultLaser;  // named on every tick
    return c;
  }
  // Kinematic consistency of this frame: every wheel close to the model of its commanded angle.
  state_.tracking_ok = true;
  for (std::size_t i = 0; i < kNumWheels; ++i)
    if (std::abs(angle_difference(frame.steer_angle[i], estimator_.steer_model()[i])) >
        params_.options.consistency_angle)
      state_.tracking_ok = false;
  choose_wrench(external, dt);
  const Wrench& wrench = c.wrench;
  c.odometry = monitor_.last().odometry;
  if (state_.has_scan) map_.move(c.odometry, dt);  // the map follows the measured motion
  integrate_pose(c.odometry, dt);
  c.pose = state_.pose;
  const bool standstill = at_standstill(c.odometry);
  if (standstill) c.status |= kStatusStandstill;

  const Mode previous_mode = c.mode;
  // No mode is chosen on the wheels' own turning: while they reconfigure, the estimate carries
  // what the model of their steering assumes (a wheel that did not turn read as a push of 2 N,
  // and chose Mode 2), so the mode selector sees no push meanwhile.
  const Wrench none{};
  const Wrench& for_mode = motion_control_.last().reconfiguring ? none : wrench;
  c.mode = open_loop != nullptr ? open_loop_mode : mode_selector_.step(for_mode, standstill, dt);
  if (c.mode != previous_mode) {  // at a standstill (fig. 4.7): the wheels reconfigure first
    motion_assistance_.reset();
    motion_control_.halt();
  }
  c.user_twist = open_loop != nullptr ? *open_loop : motion_assistance_.propose(c.mode, wrench, dt);
  if (motion_assistance_.saturated() && open_loop == nullptr) c.status |= kStatusSaturated;
  // A held torque is no fresh evidence of a deliberate turn: the intent's torque is unknown then.
  const std::uint32_t fresh = (c.status & kStatusSteering) ? (c.wrench_observable & ~static_cast<std::uint32_t>(kAxisTz))
                                                          : c.wrench_observable;
  push_intent_.step(wrench, fresh, state_.pose, c.mode == Mode::kForward && c.user_twist.vx > 0.0, dt, c.goal);

  Twist safe = supervisor_.constrain(c.mode, c.user_twist);
  c.scan_age = scan_age();
  if (open_loop == nullptr) {
    const SharedControlOutput& shared = shared_.step(c.mode, safe, c.goal, map_, c.scan_age, dt);
    safe = shared.twist;
    c.shared = shared.flags;
    c.plan = shared.plan;
    // A laser that cannot prove anything free -- its last scan rejected or contradicting what it
    // saw a moment ago, or no trusted scan for scan_timeout -- is a fault: a safe stop at once
    // (the wheels brake at their own rate), not a ramp down through unproven space.
    if (laser_blind()) {
      safe_stop(c.faults | kFaultLaser);
      return c;
    }
  }
  actuate(safe, standstill, frame, dt);
  return c;
}

}  // namespace forceguide
