// MotionControl (the thesis's Motion Control box, its ref. [3]; the ICR on the Riemann sphere,
// its ref. [7]): coordinated steering. One ICR, moving continuously on the unit sphere at a
// bounded rate, gives every tick all four steering set points and wheel speeds, so the wheels'
// axle lines always meet at one point and the wheels never fight each other while the ICR moves.
//
// Two regimes, as libswervedrive's RUNNING / RECONFIGURING:
//  - running: the ICR slews toward the target's along a great circle (angular speed and
//    acceleration bounded), every set point's rate within the steering actuators' limit. A step
//    that would need a wheel to flip (beta -> beta +- pi: leave its steering range) is not taken:
//    the ICR holds at the edge of what the wheels can follow and the platform slows to a stop;
//  - reconfiguring: at a standstill the wheels turn, each rate-limited, to the angles of the
//    new configuration (the mode's rest ICR after a mode change, or a target the running ICR
//    could not reach), with zero wheel speed; motion waits until they are there.
#pragma once

#include <array>
#include <cmath>

#include "forceguide/filters.hpp"
#include "forceguide/geometry.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

struct MotionControlParams {
  double icr_rate = 0.5;        ///< max angular speed of the ICR on the unit sphere [rad/s] (not given).
  double icr_accel = 2.0;       ///< max angular acceleration of the ICR [rad/s^2] (not given).
  /// How fast the ICR's slew brakes before it reverses [rad/s^2] (not given): a slew reversed
  /// in one tick reversed every steering rate, which the wheels cannot follow (30 N of fight);
  /// a brake as slow as icr_accel ratchets the ICR toward the first of two alternating targets.
  double icr_brake = 10.0;
  double steer_rate = 1.5;      ///< max rate of a steering set point [rad/s]: below the DEA's 2 rad/s.
  double steer_accel = 5.0;     ///< max acceleration of a reconfiguring set point [rad/s^2] (DEA: 10).
  double decel = 1.0;           ///< braking when the ICR cannot follow the target [m/s^2 at P].
  /// The speed along the ICR follows the target's through two lags of half this in cascade [s]: the
  /// motion controller's set-point smoothing, which the admittance loop needs to be stable
  /// (docs/physics.md). It acts on the speed before the ICR gives the wheels their set points,
  /// so the smoothed set points stay kinematically consistent (a lag on each wheel's own set
  /// points would make them fight whenever the ICR moves).
  double speed_time_constant = 0.1;
  double aligned = 0.02007128639793479;  ///< a reconfiguration ends with every wheel this close [rad] (1.15 deg).
  /// Starting from rest toward an ICR farther than this on the sphere, the wheels reconfigure
  /// for it first instead of slewing while moving [rad] (not given).
  double start_slew = 0.15009831567151233;  // 8.6 deg

  void validate() const;
};

struct MotionControlOutput {
  Twist twist{};                ///< what the wheels realise (the ICR's twist)
  Icr icr{};
  WheelCommand wheels{};
  bool reconfiguring = false;   ///< the wheels turn at rest to a new configuration
  bool limited = false;         ///< the twist differs from the target (ICR still slewing, or held)
};

/// What MotionControl carries from one tick to the next (a snapshot): the ICR, its slew and
/// speed along it, the set points and whether the wheels reconfigure, and the last output.
struct MotionControlState {
  Icr icr{};               ///< unit vector; eta signed (negative: the twist of -icr)
  double eta = 0.0;
  double eta_inner = 0.0;  ///< the first of the two smoothing lags
  std::array<double, 3> icr_velocity{};  ///< the ICR's slew, tangent to the sphere at icr [rad/s]
  WheelArray steer{};      ///< set points
  WheelArray steer_rate{};  ///< their rates over the last tick [rad/s]
  bool reconfiguring = false;
  bool configured = false;  ///< a reconfiguration has just ended: start by slewing
  Icr reconfigure_to{};
  MotionControlOutput out{};  ///< the last output (last())
};

class MotionControl {
 public:
  MotionControl(const Geometry& geometry, const KinematicsParams& kinematics,
                const MotionControlParams& params);

  /// Starts from the wheels where they are, with the ICR of `rest` and no motion.
  void reset(const WheelArray& steer, const Icr& rest);
  /// The platform has stopped for a new configuration (a mode change, a safe stop): no speed
  /// is left along the ICR, and the next target is reached through a reconfiguration at rest.
  void halt();
  /// One tick toward the twist `target` (the safe twist); `rest`: the ICR the wheels hold when
  /// the target is zero (the mode's rest configuration); `standstill`: the platform is at rest
  /// (the wheels may then reconfigure); `measured`: the wheels' angles (a reconfiguration ends
  /// when they, not only the set points, have arrived). dt > 0.
  const MotionControlOutput& step(const Twist& target, const Icr& rest, bool zero_target,
                                  bool standstill, const WheelArray& measured, double dt);

  const MotionControlState& state() const { return state_; }
  void restore(const MotionControlState& state);

  const MotionControlOutput& last() const { return state_.out; }
  /// How fast the ICR moves on the sphere now [rad/s] (0: steady, or reconfiguring at rest).
  double icr_speed() const {
    const std::array<double, 3>& v = state_.icr_velocity;
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  const MotionControlParams& params() const { return params_; }
  /// Steering angles that put every axle through the ICR `h` (unit vector), each the one of
  /// beta, beta +- pi in its range closest to `current` (a wheel whose axis is the ICR keeps it).
  WheelArray steer_for(const Icr& h, const WheelArray& current) const;

 private:
  bool follow(const Icr& h, WheelArray& steer, double dt) const;
  void reconfigure(const Icr& rest, const WheelArray& measured, double dt);
  void start_reconfiguring(const Icr& to, const WheelArray& measured, double dt);
  void run(const Icr& target, double eta_target, double dt);
  void output();
  double smooth(double eta, double target, double dt);
  bool concurrent_with(const Icr& h) const;
  double speed_preserving(const Icr& goal, const Twist& target, double eta_goal) const;

  Geometry geometry_;
  KinematicsParams kinematics_;
  MotionControlParams params_;
  LagGain smooth_gain_;     ///< the smoothing lags' exact step for the last tick length
  MotionControlState state_{};
  /// The set points' rolling directions as output() last computed them, for the set points
  /// direction_steer_: concurrent_with needs no trigonometry on the next tick.
  std::array<Vec2, kNumWheels> direction_{};
  WheelArray direction_steer_{};
  bool has_direction_ = false;  ///< a cache: restore() clears it
};

/// Angle between two unit vectors of the sphere [rad].
double icr_angle(const Icr& a, const Icr& b);

}  // namespace forceguide
