// WrenchEstimator (thesis section 4.5.1): the planar force and torque a person applies to the
// chassis, from the torque sensed on each wheel's steering actuator (DEA).
//
// Per wheel: Chebyshev low-pass (eq. 4.2) -> inertial compensation (eq. 4.3) -> dead zone
// (eq. 4.4) -> rolling-direction force at the contact. Eq. 4.3 removes the torque the
// platform's own acceleration causes; the thesis does it wheel by wheel (C_acc times the wheel's
// acceleration), here for the chassis as a whole: its acceleration (from the model of the motion
// it executes) times its mass and yaw inertia is an inertial wrench, which G below spreads over
// the wheels as it spreads a push (per wheel and straight, it is the thesis's C_acc term; in a
// change of ICR the yaw acceleration and the centripetal force are carried by the tyres too, and
// the per-wheel term misreads them as a push), with two terms the thesis does not have: the
// torque each DEA spends turning its own wheel, and the tyres' fight while the ICR moves (each
// rolling wheel whose heading turns is pushed across its axle). Then the statics, which the thesis writes
// as F = -sum f_i u_i (eqs. 4.5-4.17) and which hold only if the ground could resist along the
// rolling directions alone. It cannot: the tyres carry part of every push across their axles,
// unsensed. Here the four rolling forces f are modelled as f = G(beta, rho) w, the compliance-
// aware statics of docs/physics.md (rho: lateral-tyre / rolling-path stiffness ratio; rho = 0
// is the thesis's model), and w is the Bayesian least-squares estimate from f: each component
// carries its posterior standard deviation and is reported observable only where the wheels'
// geometry resolves it. An unobservable component is 0 with its bit clear, never a guess.
#pragma once

#include <cstdint>

#include "forceguide/filters.hpp"
#include "forceguide/geometry.hpp"
#include "forceguide/kinematics.hpp"
#include "forceguide/types.hpp"

namespace forceguide {

/// Bits of WrenchEstimate::observable.
enum WrenchAxis : std::uint32_t {
  kAxisNone = 0,
  kAxisFx = 1u << 0,
  kAxisFy = 1u << 1,
  kAxisTz = 1u << 2,
  kAxesAll = kAxisFx | kAxisFy | kAxisTz,
};

struct WrenchEstimatorParams {
  double torque_cutoff = 0.05;     ///< eq. 4.2 cutoff, normalised to Nyquist (thesis: 0.05).
  double torque_ripple_db = 0.5;   ///< eq. 4.2 Chebyshev pass-band ripple [dB] (thesis: not given).
  FilterKind accel_filter = FilterKind::kChebyshev1;  ///< low-pass on the wheel acceleration.
  double accel_cutoff = 0.05;      ///< normalised to Nyquist; equal to the torque filter's so the
                                   ///< compensation of eq. 4.3 subtracts signals of equal delay.
  double accel_ripple_db = 0.5;    ///< [dB], used when accel_filter is Chebyshev.
  double c_acc = 5.87e-2;          ///< C_acc of eq. 4.3 [kg m^2] (table 4.2): per wheel L_arm r m/4, so
                                   ///< the sensed (above-the-wheels) mass is 4 C_acc / (r L_arm).
  double j_acc = 1.4;              ///< yaw inertia about P of the sensed part [kg m^2] (not given).
  /// What each DEA accelerates itself when it steers a wheel on the ground [kg m^2] (not given;
  /// the simulated AZIMUT-3's): the rotor reflected, the fork and the wheel's own inertia about
  /// its vertical diameter, 0.0131 (the wheel's mass swung at its arm, m_w L_arm^2, is moved by
  /// the ground: the drive rolls it). It spends I beta_ddot on them, no ground force. 0 is the
  /// thesis's model.
  double steer_inertia = 0.0131;
  /// Mass-like coefficient of the tyre forces a rolling wheel's change of heading makes [kg]
  /// (not given; fitted on the simulated AZIMUT-3 by `forceguide calibrate --slew`): while the ICR
  /// moves, each contact is pushed across its axle by k v_i beta_dot_i (v_i its rolling speed,
  /// beta_dot_i its steering rate), which the contacts balance among themselves as G does a
  /// push -- a fight that is no push (docs/physics.md). 0 is the thesis's model.
  double slew_mass = 40.0;
  /// The tyres' forces build up behind the heading with this time constant [s] (not given;
  /// fitted with slew_mass: 96 % of the fight in alternating turns, 91 % without the lag).
  double slew_relaxation = 0.02;
  /// Bound on the model's steering acceleration [rad/s^2]: a set point that jumps (the steering
  /// held where the wheels are after a stop) is no acceleration the wheels can make.
  double max_steer_accel = 20.0;
  double t_dz = 2e-2;              ///< T_dz of eq. 4.4 [N m] (table 4.2).
  /// Half-width of eq. 4.4's edge, as a fraction of T_dz (not in the thesis; 0: its step): a
  /// torque below (1 - b) T_dz is zeroed, one above (1 + b) T_dz passes unchanged, and between
  /// them it passes in part (a smoothstep). A step at T_dz makes a lightly loaded wheel's share
  /// of a push jump between 0 and T_dz as its load wanders about it (docs/physics.md).
  double t_dz_blend = 0.5;
  /// The drive follows its set points through this first-order lag [s]: the model whose
  /// acceleration eq. 4.3 compensates (the simulated velocity servo follows in about 1.3 ms;
  /// the smoothing of the set points themselves is MotionControl's).
  double drive_time_constant = 0.005;
  /// Bandwidth of the measured wheel speed's correction of that model [Hz]: low, because
  /// differentiating a measured speed turns its noise into acceleration (and torque) noise.
  double speed_correction_hz = 2.0;
  /// The measured twist farther than this from the model's [m/s; yaw rates times 0.25 m]:
  /// the platform is not doing what it was told: the model follows the odometry and the
  /// estimate is flagged (WrenchEstimator::model_mismatch) until they agree again.
  double model_tolerance = 0.05;
  /// The flag stays for this long after the model and the odometry agree again, while the
  /// acceleration filter forgets the episode [s].
  double model_settle_time = 0.1;
  /// rho of G: lateral (tyre) over rolling (drive) stiffness of the contacts (calibrated by
  /// `forceguide calibrate`; 0 is the thesis's rigid model) [-].
  double rho = 2.0;
  /// The drives' fight under a push's load transfer [s/m] (not given; fitted on the simulated
  /// AZIMUT-3 from the rolling forces' misfit, docs/physics.md): a push at push_height loads
  /// the wheels unevenly, a loaded tyre rolls on a smaller radius, and at rolling speed s_i the
  /// velocity-servoed drives fight by load_fight s_i dN_i along the rolling directions. 0 is
  /// the thesis's model.
  double load_fight = 0.073;
  double push_height = 0.85;       ///< where the hands push, above the floor [m] (the handle's; not given).
  /// Where the sensed mass's inertia acts, above the floor [m] (not given; the simulated
  /// AZIMUT-3's chassis and payload): accelerating it loads the wheels as a push there would, and
  /// the drives fight the same way (eq. 4.3's wrench spread with G' at this height).
  double inertia_height = 0.25;
  /// Lateral creep of a rolling tyre [N s/m] (not given; fitted with load_fight): the force
  /// across its axle per m/s of slip. A DEA yields to its torque, so each wheel heads off its
  /// set point by -tau_i / K and, rolling at s_i, its tyre is pushed across its axle (along
  /// +n_i) by creep_damping s_i tau_i / K (the sign measured in simulation): a fight among the
  /// contacts that no push makes (the Mode-2 lateral push read as a couple; docs/physics.md).
  /// 0 is the thesis's model.
  double creep_damping = 7275.0;
  double steer_stiffness = 800.0;  ///< K of the DEAs [N m/rad] (table 4.2; the config's [dea] k).
  double force_noise = 1.0;        ///< std of a wheel's rolling force misfit (noise + model) [N].
  double prior_force = 30.0;       ///< prior std of each applied force component [N].
  double prior_torque = 10.0;      ///< prior std of the applied torque [N m].
  /// A component is observable when its resolution 1 - var_posterior / var_prior is >= this.
  double min_resolution = 0.95;

  /// Throws std::invalid_argument naming the first invalid field.
  void validate() const;
};

/// What one estimator step produces; all arrays follow the wheel order.
struct WrenchEstimate {
  Wrench wrench{};                ///< F'_APP (fx, fy) and T'_APP (tz) at P; 0 where unobservable.
  Wrench std{};                   ///< posterior standard deviation of each component [N, N, N m].
  Wrench resolution{};            ///< 1 - posterior / prior variance: 1 resolved, 0 not seen.
  std::uint32_t observable = kAxisNone;  ///< WrenchAxis bits of the components reported.
  double residual = 0.0;          ///< rms of the rolling forces no wrench explains [N].
  WheelArray misfit{};            ///< per wheel: the rolling force no wrench explains [N].
  WheelArray torque_filtered{};   ///< T_{0->i-chebychev}, eq. 4.2 [N m].
  Twist accel{};                  ///< filtered acceleration of the chassis at P, robot frame, with
                                   ///< the centripetal terms [m/s^2, m/s^2, rad/s^2].
  WheelArray inertial_force{};    ///< rolling force the platform's own motion causes (its
                                   ///< acceleration, eq. 4.3, and the fight of a moving ICR) [N].
  Wrench slew_wrench{};           ///< the fight's share, rho k L^T (v beta_dot), filtered [N, N, N m].
  Wrench creep_wrench{};          ///< the compliance steer's, L^T (b s tau / K) [N, N, N m].
  WheelArray steer_inertial{};    ///< torque spent accelerating each wheel's steering [N m].
  WheelArray torque_net{};        ///< T_{0->i} after eqs. 4.3-4.4 [N m].
  WheelArray rolling_force{};     ///< ground force on wheel i along its rolling direction [N].
};

/// f = G w: the rolling forces (4) a planar wrench w = (fx, fy, tz) at P produces on the wheels
/// at steering angles beta, with contact stiffness k along the rolling direction and rho k
/// across it (docs/physics.md): G = -A (A^T A + rho L^T L)^-1, rows of A: the contacts' rolling
/// directions in twist coordinates, rows of L: their axle directions.
struct Statics {
  double g[kNumWheels][3] = {};
};
Statics statics_matrix(const Geometry& geometry, const WheelArray& steer_angle, double rho);
/// What G' = G + F of a push needs from the angles alone: the projection I + G A^T of a
/// prescribed rolling mismatch onto the contacts' forces, and each contact's normal-load change
/// per unit fx and fy of a push at the push height (docs/physics.md).
struct LoadFightBasis {
  double project[kNumWheels][kNumWheels] = {};
  double transfer[kNumWheels][2] = {};
  bool valid = false;  ///< false until built for the current angles, or for contacts on one line
};

/// G' of a push at `height` above the floor on wheels rolling at `rolling_speed` [m/s]: G and
/// the drives' fight under the push's load transfer, (I + G A^T) diag(-load_fight s) dN
/// (WrenchEstimatorParams::load_fight; docs/physics.md). load_fight = 0 gives G.
Statics push_statics_matrix(const Geometry& geometry, const WheelArray& steer_angle,
                            const WheelArray& rolling_speed, double rho, double load_fight, double height);

/// The thesis's statics alone (eqs. 4.5-4.17, rho = 0): the wrench balanced by per-wheel
/// steering torques if only rolling-direction ground forces existed. Linear in torque.
Wrench wrench_from_steer_torques(const Geometry& geometry, const WheelArray& steer_torque,
                                 const WheelArray& steer_angle);

/// What WrenchEstimator carries from one sample to the next (a snapshot, see Controller::snapshot):
/// its filters' delays, the models of the motion the platform executes, the mismatch flag, the
/// angles and rolling speeds its statics were last solved for (G itself follows from those and
/// the parameters, and is solved again on restore()), and the last estimate.
struct WrenchEstimatorState {
  std::array<BiquadState, kNumWheels> torque_filter{};       ///< eq. 4.2
  std::array<BiquadState, 3> accel_filter{};                 ///< the chassis acceleration's components
  std::array<BiquadState, kNumWheels> steer_accel_filter{};  ///< the steering accelerations
  std::array<BiquadState, 3> slew_filter{};  ///< the fight's wrench-like source, filtered as the torques
  std::array<double, 3> slew_source{};       ///< that source through the tyres' relaxation
  WheelArray steer_model{};        ///< the executed steering set points through the drive lag
  WheelArray steer_model_rate{};
  WheelArray steer_model_accel{};  ///< the model's steering acceleration, bounded [rad/s^2]
  Twist twist_model{};             ///< the executed twist through the drive lag, corrected
  Twist accel_raw{};               ///< its rate of change over the last step
  bool model_mismatch = false;
  double mismatch_left = 0.0;      ///< [s] of the flag still to run
  bool expect_mismatch = false;
  bool started = false;
  bool has_statics = false;        ///< statics were solved, for statics_steer and statics_speed
  WheelArray statics_steer{};
  WheelArray statics_speed{};      ///< the rolling speeds the load fight was solved for [m/s]
  WrenchEstimate estimate{};       ///< the last one (last())
};

class WrenchEstimator {
 public:
  /// Validates both arguments (std::invalid_argument) and designs the filters.
  WrenchEstimator(const Geometry& geometry, const WrenchEstimatorParams& params);

  /// One sample. `executing`: the set points the platform is executing and `twist` the motion
  /// they realise (the controller's last command), which drive the models; `odometry`: the
  /// measured twist, which corrects them slowly. Inputs must be finite and dt > 0 (the caller
  /// validates: this never throws).
  const WrenchEstimate& step(const Frame& frame, const WheelCommand& executing, const Twist& twist,
                             const Twist& odometry, double dt);
  /// The same when no command is known (a recording alone): the models follow the measured
  /// steering angles and the odometry of the wheel states.
  const WrenchEstimate& step(const Frame& frame, double dt);
  void reset();
  /// A sample was rejected: the models of the executed command advance (they need no
  /// measurement), the filters are untouched.
  void skip(const WheelCommand& executing, const Twist& twist, double dt);
  /// The command jumped where the platform cannot follow (a safe stop): until the odometry
  /// meets the model again the model follows the odometry and the estimate is flagged.
  void expect_mismatch() { state_.expect_mismatch = true; }
  /// Everything that carries over (WrenchEstimatorState); restore() solves the statics again for
  /// its angles and speeds with this estimator's parameters. reset() is restore({}).
  const WrenchEstimatorState& state() const { return state_; }
  void restore(const WrenchEstimatorState& state);

  const Geometry& geometry() const { return geometry_; }
  const WrenchEstimatorParams& params() const { return params_; }
  const WrenchEstimate& last() const { return state_.estimate; }
  /// The model of the steering the platform executes: angle [rad] and rate [rad/s] per wheel.
  const WheelArray& steer_model() const { return state_.steer_model; }
  const WheelArray& steer_model_rate() const { return state_.steer_model_rate; }
  /// The model of the chassis's twist [m/s, m/s, rad/s].
  const Twist& twist_model() const { return state_.twist_model; }
  bool started() const { return state_.started; }
  /// The last step found the platform off the model of its commanded motion.
  bool model_mismatch() const { return state_.model_mismatch; }

 private:
  void advance_models(const Frame* frame, const WheelCommand& executing, const Twist& twist,
                      const Twist* odometry, double dt);
  void update_statics(const WheelArray& steer_angle);
  void solve_angles();  ///< G and the contact rows at state_.statics_steer
  void solve_push();    ///< G' and the estimate's gains at state_.statics_speed
  void solve_statics();
  Twist odometry_of(const Frame& frame) const;
  Wrench slew_wrench(double dt);
  Wrench creep_wrench(const WheelArray& torque) const;

  Geometry geometry_;
  WrenchEstimatorParams params_;
  Kinematics odometry_;
  double mass_ = 0.0;  ///< the sensed mass, 4 C_acc / (r L_arm) [kg]
  BiquadCoefficients torque_coefficients_{};  ///< eq. 4.2's filter
  BiquadCoefficients accel_coefficients_{};   ///< the acceleration's, the steering's and the slew's
  LagGain slew_gain_, steer_gain_, twist_gain_;  ///< the lags' exact steps for the last tick length
  double kinematics_scale_ = 0.25;  ///< [m] makes yaw rates commensurable with speeds
  WrenchEstimatorState state_{};
  // The statics at state_.statics_steer and state_.statics_speed (solve_angles, solve_push).
  Statics statics_{};               ///< G: how the contacts share a wrench (the push's and eq. 4.3's)
  Statics push_statics_{};          ///< G of a push at push_height: G and the drives' load fight
  LoadFightBasis fight_basis_{};    ///< its parts at statics_steer
  double rolling_rows_[kNumWheels][3] = {};  ///< a_i at statics_steer (docs/physics.md)
  double axle_rows_[kNumWheels][3] = {};     ///< l_i at statics_steer
  WheelArray rolling_speed_{};      ///< the contacts' rolling speeds of the twist model this tick [m/s]
  double gain_[3][kNumWheels] = {};  ///< E: the estimate is E f
  double std_[3] = {}, resolution_[3] = {};
};

}  // namespace forceguide
