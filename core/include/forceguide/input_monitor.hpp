// InputMonitor: every frame is checked against physics and against the controller's own model
// before anything is estimated (the thesis trusts its readings; a sensor can lie, stick or go
// blind). A frame that fails is rejected whole: it never reaches a filter's state. A sensor
// that keeps failing latches a fault, which stops motion until the sensor has been healthy for
// recovery_time.
//
// Checks, per wheel:
//  - finite values (non-finite: the Controller's immediate safe stop, as before);
//  - ranges: |torque| <= torque_max (the sensor's full scale), |wheel speed| <= wheel_speed_max;
//  - jumps since the last accepted frame: a steering angle cannot move faster than the
//    steering can turn (steer_rate_max), a wheel speed cannot change faster than the drive can
//    accelerate the wheel (wheel_accel_max), a torque faster than torque_rate_max; each with an
//    allowance for the sensor's own noise;
//  - the wheel speeds against the common ICR: the rms residual of the 8-equation odometry
//    (rolling speeds and no side slip at the contacts, the steering-coupled spin removed);
//  - the measured steering against the model of the commanded one: a wheel that does not
//    follow its set point for latch_time (stalled, or a stuck encoder) latches a fault;
//  - a steering torque that repeats its last value exactly while the others change, for
//    torque_stuck_time: a stuck sensor (a live one always carries some noise);
//  - after the estimate (check_statics): four torques over-determine the planar wrench, and a
//    residual that no wrench explains, sustained for statics_residual_time, is a sensor that
//    disagrees with the others (a bias, a stuck value, a wrong scale, a stalled wheel). While
//    the chassis rings after a jolt the bound is statics_residual_jolt_max, until a misfit
//    beyond it has started the count; frames rejected and frames misfitting count together. The fight of the wheels
//    during an ICR change lies in G's column space and leaves no residual (docs/physics.md).
#pragma once

#include <cstdint>

#include "forceguide/geometry.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct InputMonitorParams {
  double torque_max = 56.5;         ///< steering torque sensor full scale [N m] (TRT-500: 500 in lb).
  double torque_rate_max = 2500.0;  ///< fastest change of a DEA torque: K (800) times the fastest relative steering rate (3) [N m/s].
  double torque_noise = 0.2;        ///< allowance for the torque sensor's noise in a jump [N m].
  double steer_rate_max = 3.0;      ///< fastest the steering can turn, with margin [rad/s] (DEA: 2).
  double angle_noise = 0.01;        ///< allowance for encoder noise in a jump [rad].
  double wheel_speed_max = 30.0;    ///< |wheel speed| limit [rad/s] (2.4 m/s at the contact).
  double wheel_accel_max = 100.0;   ///< fastest physical change of a wheel speed [rad/s^2].
  double speed_noise = 1.0;         ///< allowance for speed noise and the drive's chatter in a jump [rad/s].
  double odometry_residual_max = 0.06;  ///< rms misfit of the wheel speeds to one ICR [m/s].
  double steer_track_max = 0.35;    ///< measured vs modelled steering, beyond: not following [rad].
  double latch_time = 0.05;         ///< rejected (or not following) this long: a latched fault [s].
  double recovery_time = 0.2;       ///< healthy this long: the latch clears [s].
  /// A torque exactly equal to its last sample while another wheel's changed, this long: stuck
  /// [s] (0: not checked). Simulated and real sensors carry noise of 0.02 N m and more.
  double torque_stuck_time = 0.1;
  /// rms rolling-force residual of the statics that marks a disagreeing torque sensor [N]
  /// (measured: <= 0.5 N under any push of the estimator grid, <= 2.1 N in the corridor's
  /// closed loop and the platform's settling; a 1 N m bias on one DEA gives 3.2 N median).
  double statics_residual_max = 2.5;
  /// ... sustained this long (time above counts up, time below counts down) [s]: short enough
  /// for a disagreeing sensor to stop the platform within 100 ms (issue 13); the misfit of a
  /// jolt is held to statics_residual_jolt_max instead.
  double statics_residual_time = 0.06;
  /// The residual's bound while the chassis rings after a jolt (the Controller's jerk test):
  /// a handle jerked sideways misfits the statics by up to 7 N for 0.1 s; a stalled wheel by
  /// 60 N [N].
  double statics_residual_jolt_max = 12.0;
  /// A jolt's ringing misfits the statics beyond statics_residual_max for this long at most
  /// (a jerked handle: 80 ms measured); a misfit that lasts longer while the chassis rings is a
  /// sensor's (a bias under a platform that keeps jolting) and is judged by the usual bound [s].
  double statics_ring_time = 0.12;

  void validate() const;
};

/// Bits of InputCheck::faults (also the Controller's Fault bits, see controller.hpp).
enum InputFault : std::uint32_t {
  kInputNone = 0,
  kInputTorqueNonFinite = 1u << 0,
  kInputAngleNonFinite = 1u << 1,
  kInputSpeedNonFinite = 1u << 2,
  kInputTorqueImplausible = 1u << 5,   ///< out of range, or a jump no physics makes
  kInputAngleImplausible = 1u << 6,    ///< a jump faster than the steering can turn
  kInputSpeedImplausible = 1u << 7,    ///< out of range, or a jump the drive cannot make
  kInputOdometry = 1u << 8,            ///< wheel speeds disagree with any common ICR
  kInputSteerTracking = 1u << 9,       ///< a wheel does not follow its steering set point
  kInputLatched = 1u << 10,            ///< a sensor kept failing: motion stopped until healthy
  kInputTorqueStuck = 1u << 12,        ///< a steering torque repeats its value while the others change
  kInputTorqueResidual = 1u << 13,     ///< the torques disagree: a residual no wrench explains
};

struct InputCheck {
  std::uint32_t faults = kInputNone;   ///< InputFault bits of this frame (and the latch)
  std::uint32_t wheels = 0;            ///< bit i: wheel i's readings were at fault
  bool reject = false;                 ///< the frame must not reach any filter
  bool latched = false;                ///< motion must stop
  double odometry_residual = 0.0;      ///< [m/s]
  Twist odometry{};                    ///< the least-squares twist of the wheel states
};

/// What InputMonitor carries from one frame to the next (a snapshot): the reference frames of
/// the jump checks, the leaky and consecutive times of every check, the latch, the last check.
struct InputMonitorState {
  Frame accepted{};          ///< the last accepted frame
  bool has_accepted = false;
  Frame previous{};          ///< the last frame, accepted or not
  bool has_previous = false;
  double consistent_time = 0.0;  ///< consecutive time the raw frames agreed with each other [s]
  double since_accepted = 0.0;   ///< [s]
  double bad_time = 0.0;         ///< leaky time rejected: + while rejected, - while accepted [s]
  double off_track_time = 0.0;   ///< consecutive time a wheel is off its set point [s]
  double good_time = 0.0;        ///< consecutive time healthy since the latch [s]
  WheelArray stuck_time{};       ///< per wheel: time its torque repeated while another's changed [s]
  double residual_time = 0.0;    ///< leaky time above statics_residual_max [s]
  double ring_time = 0.0;        ///< leaky time above statics_residual_max, jolted or not [s]
  double bad_time_before = 0.0;  ///< bad_time before the last frame counted it down [s]
  bool latched = false;
  std::uint32_t latched_faults = kInputNone;
  InputCheck out{};            ///< the last check (last())
};

class InputMonitor {
 public:
  InputMonitor(const Geometry& geometry, const KinematicsParams& kinematics,
               const InputMonitorParams& params);

  /// Checks `frame` (dt > 0, finite) against the last accepted one and the model of the
  /// steering the platform executes (`steer_model`, `steer_model_rate`: the estimator's).
  const InputCheck& check(const Frame& frame, const WheelArray& steer_model,
                          const WheelArray& steer_model_rate, bool model_valid, double dt);
  /// A frame with non-finite values or a bad dt (found by the caller): counts as rejected.
  const InputCheck& reject_non_finite(std::uint32_t faults, double dt);
  /// After the estimate of an accepted frame: its statics residual [N] (WrenchEstimate::residual).
  /// Sustained beyond statics_residual_max (while `jolted`: beyond statics_residual_jolt_max,
  /// or beyond statics_residual_max for longer than statics_ring_time), it latches
  /// kInputTorqueResidual (updates last()).
  const InputCheck& check_statics(double residual, bool jolted, double dt);
  void reset();  ///< restore({})
  const InputMonitorState& state() const { return state_; }
  void restore(const InputMonitorState& state) { state_ = state; }

  const InputCheck& last() const { return state_.out; }
  const InputMonitorParams& params() const { return params_; }

 private:
  void update_latch(bool bad, double dt);
  void stuck_torques(const Frame& frame, double dt);
  double odometry_residual(const Frame& frame, const WheelArray& steer_model_rate, Twist& twist) const;
  std::uint32_t jumps(const Frame& frame, const Frame& reference, double gap, std::uint32_t& wheels) const;

  Geometry geometry_;
  Kinematics kinematics_;
  InputMonitorParams params_;
  InputMonitorState state_{};
};

}  // namespace forceguide
