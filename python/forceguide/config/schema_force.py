"""The schema, first half: the force pipeline's keys (geometry, dea, estimator, mode_selector,
motion_assistance, push_intent, kinematics, motion_control, monitor), in the order of
docs/parameters.md. Each default says where it comes from and why."""
from __future__ import annotations

from .checks import (Param, _RAD, _T42, _check, _filter_kind, _p, anything, between, half_open,
                     inside_unit_interval, non_negative, one_of, positive, signs)

FORCE_SCHEMA: tuple[Param, ...] = (
    # geometry: built into _core.Geometry by Config.to_params, not field by field.
    _p("geometry", "l_diag", 0.2501, "m", _T42,
       "distance from the centre P to each steering axis A_i",
       check=_check("in (0, 10]", lambda v: 0 < v <= 10), core=None),
    _p("geometry", "alpha_deg", (45.0, 135.0, 225.0, 315.0), "deg", "chosen",
       "direction of each A_i from P (fig. 4.5: a square), in the wheel order",
       kind="4 numbers", core=None),
    _p("geometry", "l_arm", 0.0903, "m", "table 4.2, corrected",
       "distance A_i B_i: offset of each contact from its steering axis; the printed 0.903 m is a slipped "
       "decimal point (C_acc = 5.87e-2 kg m^2 ~ l_arm m r / 4 for a 34 kg platform, r = 0.08 m)",
       kind="number or 4 numbers", check=positive, core=None),
    _p("geometry", "arm_side", (1, 1, -1, -1), "-", "chosen",
       "+1: contact left of the rolling direction; +1 left, -1 right keeps contacts outboard",
       kind="4 signs", check=signs, core=None),
    _p("geometry", "wheel_radius", 0.08, "m", "chosen",
       "AZIMUT-3 wheel radius, converts wheel speed [rad/s] to contact speed [m/s]",
       check=positive, core=None),
    _p("geometry", "steer_min_deg", -90.0, "deg", "chosen",
       "lower steering limit; the range must span at least 180 deg",
       kind="number or 4 numbers", check=between(-360.0, 360.0), core=None),
    _p("geometry", "steer_max_deg", 90.0, "deg", "chosen",
       "upper steering limit; [-90, 90] covers every direction with a wheel-speed sign flip",
       kind="number or 4 numbers", check=between(-360.0, 360.0), core=None),
    # dea: the steering actuators' admittance X/F = 1/(D s + K); used by the simulator.
    _p("dea", "d", 1.0, "N m s/rad", _T42,
       "DEA damping of the steering axis (the table prints kg.s^-2 for D and K)",
       check=non_negative, core=None),
    _p("dea", "k", 800.0, "N m/rad", _T42, "DEA stiffness of the steering axis (the estimator's "
       "compliance steer uses it too)",
       check=positive, core="estimator.steer_stiffness"),
    # estimator
    _p("estimator", "sample_rate_hz", 1000.0, "Hz", "chosen",
       "torque sampling rate behind the normalised cutoff: 1 kHz gives a 6 ms filter delay; "
       "used only for the first row's dt of a replay, never passed to the core",
       check=_check("in [1, 100000]", lambda v: 1 <= v <= 1e5), core=None),
    _p("estimator", "torque_cutoff", 0.05, "x Nyquist", "thesis 4.5.1",
       "cutoff of the 2nd-order Chebyshev low-pass on each steering torque (eq. 4.2)",
       check=inside_unit_interval),
    _p("estimator", "torque_ripple_db", 0.5, "dB", "chosen",
       "Chebyshev pass-band ripple (not given); the DC gain is normalised to 1",
       check=positive),
    _p("estimator", "accel_filter", "chebyshev1", "-", "chosen",
       "2nd-order low-pass on the differentiated wheel speed (eq. 4.3)",
       kind="string", check=one_of("chebyshev1", "butterworth"), to_core=_filter_kind),
    _p("estimator", "accel_cutoff", 0.05, "x Nyquist", "chosen",
       "equal to the torque cutoff so that eq. 4.3 subtracts signals of equal delay",
       check=inside_unit_interval),
    _p("estimator", "accel_ripple_db", 0.5, "dB", "chosen",
       "pass-band ripple of the acceleration filter when it is a Chebyshev",
       check=positive),
    _p("estimator", "c_acc", 5.87e-2, "kg m^2", _T42,
       "C_acc of eq. 4.3: steering torque per unit wheel acceleration, L_arm r m / 4: it gives the "
       "sensed (above-the-wheels) mass 4 C_acc / (r L_arm) of the chassis-level compensation",
       check=non_negative),
    _p("estimator", "j_acc", 1.4, "kg m^2", "chosen",
       "yaw inertia about P of the sensed part (chassis and forks; the simulated AZIMUT-3's): "
       "eq. 4.3's compensation of a yaw acceleration", check=non_negative),
    _p("estimator", "steer_inertia", 0.0131, "kg m^2", "chosen",
       "what each DEA accelerates itself when it steers a wheel on the ground (rotor reflected, "
       "fork, the wheel about its vertical diameter; the wheel's mass at its arm is moved by the "
       "ground; the simulated AZIMUT-3's): I beta_ddot is removed from each reading (0: the "
       "thesis's model)",
       check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "slew_mass", 40.0, "kg", "chosen",
       "mass-like coefficient of the tyre force a rolling wheel's change of heading makes, k v_i "
       "beta_dot_i across each axle while the ICR moves: the fight it makes is removed (fitted on "
       "the simulated AZIMUT-3 by `forceguide calibrate --slew`; 0: the thesis's model)",
       check=_check("in [0, 10000]", lambda v: 0 <= v <= 1e4)),
    _p("estimator", "slew_relaxation", 0.02, "s", "chosen",
       "the tyres' forces build up behind a wheel's heading with this time constant (fitted with "
       "slew_mass)", check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "max_steer_accel", 20.0, "rad/s^2", "chosen",
       "bound on the steering acceleration of the model of the commanded steering (a set point "
       "that jumps is no acceleration the wheels can make)", check=positive),
    _p("estimator", "t_dz", 2e-2, "N m", _T42,
       "T_dz of eq. 4.4: dead zone on each compensated steering torque (a zone wider than "
       "any push's torque is a platform that never moves)",
       check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "t_dz_blend", 0.5, "-", "chosen",
       "half-width of eq. 4.4's edge as a fraction of T_dz: zero below (1 - b) T_dz, unchanged "
       "above (1 + b) T_dz, a smoothstep between (0: the thesis's step, which makes a lightly "
       "loaded wheel's share of a push jump between 0 and T_dz)",
       check=_check("in [0, 1]", lambda v: 0 <= v <= 1)),
    _p("estimator", "drive_time_constant", 0.005, "s", "chosen",
       "the drive follows its set points through this lag: the model whose acceleration eq. 4.3 "
       "compensates (the simulated velocity servo: about 1.3 ms)", check=positive),
    _p("estimator", "speed_correction_hz", 2.0, "Hz", "chosen",
       "bandwidth of the measured wheel speed's correction of the drive model: low, because a "
       "differentiated speed's noise becomes torque", check=non_negative),
    _p("estimator", "model_tolerance", 0.05, "m/s", "chosen",
       "the measured twist farther than this from the model of the commanded motion (a safe stop "
       "on braking wheels, a stalled wheel): the model is re-synchronised, the estimate not acted on",
       check=positive),
    _p("estimator", "model_settle_time", 0.1, "s", "chosen",
       "the estimate stays flagged this long after the model and the odometry agree again, while "
       "the acceleration filter forgets the episode",
       check=non_negative),
    _p("estimator", "rho", 2.0, "-", "chosen",
       "lateral (tyre) over rolling (drive) contact stiffness of the statics G(beta, rho); "
       "0 is the thesis's rigid model; `forceguide calibrate` fits it (the simulated AZIMUT-3: 1.96)",
       check=between(0.0, 1000.0)),
    _p("estimator", "load_fight", 0.073, "s/m", "chosen",
       "the drives' fight under a push's load transfer: a push at push_height loads the wheels "
       "unevenly, a loaded tyre rolls on a smaller radius, and at rolling speed s_i the velocity "
       "servos fight by load_fight s_i dN_i, which G' of the push models (fitted on the simulated "
       "AZIMUT-3 from the rolling forces' misfit; 0: the thesis's model)",
       check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "push_height", 0.85, "m", "chosen",
       "where the hands push, above the floor (the handle's): the lever of the load transfer",
       check=_check("in (0, 10]", lambda v: 0 < v <= 10)),
    _p("estimator", "inertia_height", 0.25, "m", "chosen",
       "where the sensed mass's inertia acts, above the floor (the simulated AZIMUT-3's chassis "
       "and payload): its acceleration loads the wheels like a push there, and the drives' load "
       "fight of that is removed with eq. 4.3's", check=_check("in [0, 10]", lambda v: 0 <= v <= 10)),
    _p("estimator", "creep_damping", 7275.0, "N s/m", "chosen",
       "lateral creep of a rolling tyre, the force across its axle per m/s of slip: each DEA yields "
       "to its torque (the wheel heads off by -tau/K) and the rolling tyre is pushed across its axle "
       "by creep_damping s tau / K (the sign measured), a fight that is removed (fitted with "
       "load_fight; 0: the thesis's model)", check=_check("in [0, 1e6]", lambda v: 0 <= v <= 1e6)),
    _p("estimator", "force_noise", 1.0, "N", "chosen",
       "std of one wheel's rolling-force misfit (noise and model) in the Bayesian inversion of G",
       check=positive),
    _p("estimator", "prior_force", 30.0, "N", "chosen", "prior std of each applied force component",
       check=positive),
    _p("estimator", "prior_torque", 10.0, "N m", "chosen", "prior std of the applied torque",
       check=positive),
    _p("estimator", "min_resolution", 0.95, "-", "chosen",
       "a component is observable (reported) when 1 - posterior/prior variance is at least this",
       check=inside_unit_interval),
    # mode_selector
    _p("mode_selector", "c_tf", 1.5, "N", _T42,
       "C_tf: force that leaves Mode 3 for Mode 1 or 2 (fig. 4.7)", check=positive),
    _p("mode_selector", "c_tt", 0.4, "N m", "chosen",
       "torque below which no torque is perceived for inactivity (about C_tf times L_diag)",
       check=positive),
    _p("mode_selector", "c_in", 2.0, "s", "chosen",
       "C_in: inactivity period before returning to Mode 3", check=positive),
    _p("mode_selector", "c_dwell", 0.08, "s", "chosen",
       "from Mode 3 the force stays above C_tf this long before its direction picks the mode (at "
       "a push's onset the four torques cross the dead zone one by one)", check=non_negative),
    # motion_assistance
    _p("motion_assistance", "m_ttf", 10.0, "kg", _T42, "M_TTF: virtual mass (eq. 4.18)",
       check=positive),
    _p("motion_assistance", "d_ttf", 9.0, "kg/s", _T42,
       "D_TTF: translational damping (eq. 4.18); > 0: without it a push never stops",
       check=positive),
    _p("motion_assistance", "j_rtf", 5.0, "kg m^2", _T42, "J_RTF: virtual inertia (eq. 4.19)",
       check=positive),
    _p("motion_assistance", "d_rtf", 30.0, "kg m^2/s", _T42,
       "D_RTF: rotational damping (eq. 4.19); > 0: without it a turn never stops",
       check=positive),
    _p("motion_assistance", "v_max", 0.5, "m/s", _T42,
       "Vymax: translational speed limit (at most 100 m/s: beyond any platform)",
       check=_check("in (0, 100]", lambda v: 0 < v <= 100)),
    _p("motion_assistance", "w_max", 1.0, "rad/s", "chosen",
       "rotational speed limit (not given; at most 100 rad/s)",
       check=_check("in (0, 100]", lambda v: 0 < v <= 100)),
    # push_intent
    _p("push_intent", "c_rho_g", 5.0, "m/N", _T42,
       "C_rho_g of eq. 4.20: goal distance per newton of forward force", check=positive),
    _p("push_intent", "c_gamma_g", 3.0, "rad/(N m)", _T42,
       "C_gamma_g of eq. 4.21: goal bearing per newton-metre of torque", check=positive),
    _p("push_intent", "t_deadband", 0.4, "N m", "chosen",
       "torque below this is no intent to turn (= mode_selector.c_tt): estimate noise must not "
       "swing the goal by C_gamma_g = 3 rad per N m", check=non_negative),
    _p("push_intent", "rho_max", 3.4, "m", "chosen",
       "limit of |rho_g|: the goal stays inside the 7 m local map", check=positive),
    _p("push_intent", "gamma_max_deg", 90.0, "deg", "chosen",
       "limit of |gamma_g|: at 90 deg the arc to the goal is a half circle",
       check=half_open(0.0, 90.0), core="gamma_max", to_core=_RAD),
    _p("push_intent", "path_spacing", 0.1, "m", "chosen",
       "distance between path points (the 10 cm map resolution)", check=positive),
    _p("push_intent", "world_anchored", True, "-", "chosen",
       "the intent lives in the odometry frame (false: the thesis's robot-frame goal and arc)",
       kind="boolean", check=anything),
    _p("push_intent", "turn_torque", 0.8, "N m", "chosen",
       "a torque beyond this for deliberate_time is deliberate: only then does eq. 4.21 turn the "
       "goal and the intent line (twice C_tt: an unsteady hand's 0.3 N m rms rarely stays there)",
       check=non_negative),
    _p("push_intent", "deliberate_time", 0.5, "s", "chosen",
       "how long a torque stays beyond turn_torque to be deliberate", check=non_negative),
    _p("push_intent", "turn_time_constant", 2.0, "s", "chosen",
       "a deliberate torque turns the intent line toward gamma_g at gamma_g / this", check=positive),
    _p("push_intent", "reanchor_after", 1.0, "s", "chosen",
       "no push this long: the intent is forgotten, the next push anchors a new one",
       check=non_negative),
    _p("push_intent", "min_push_rho", 0.05, "m", "chosen", "rho_g below this is no push",
       check=non_negative),
    _p("push_intent", "reach_time_constant", 0.5, "s", "chosen",
       "the world goal's distance ahead follows rho_g through this lag: a single low sample of "
       "the estimate must not pull the goal back beside the robot", check=non_negative),
    # kinematics
    _p("kinematics", "icr_length_scale", 0.2501, "m", "chosen",
       "makes wz commensurable with vx, vy on the ICR sphere (L_diag)", check=positive),
    # motion_control (the ICR on the sphere, coordinated steering)
    _p("motion_control", "icr_rate", 0.5, "rad/s", "chosen",
       "fastest the ICR moves on the unit sphere: straight to a 0.5 m turn is 0.46 rad",
       check=positive),
    _p("motion_control", "icr_brake", 10.0, "rad/s^2", "chosen",
       "how fast the ICR's slew brakes before it reverses (a slew reversed at once reverses every "
       "steering rate, which the wheels cannot follow)", check=positive),
    _p("motion_control", "icr_accel", 2.0, "rad/s^2", "chosen", "the ICR's angular acceleration limit",
       check=positive),
    _p("motion_control", "steer_rate", 1.5, "rad/s", "chosen",
       "fastest a steering set point moves (below the DEAs' 2 rad/s)", check=positive),
    _p("motion_control", "steer_accel", 5.0, "rad/s^2", "chosen",
       "acceleration limit of a reconfiguring set point (below the DEAs' 10 rad/s^2)", check=positive),
    _p("motion_control", "decel", 1.0, "m/s^2", "chosen",
       "braking when the ICR cannot follow the target (the steering range's edge)", check=positive),
    _p("motion_control", "speed_time_constant", 0.1, "s", "chosen",
       "the speed along the ICR follows the target's through this lag: the set-point smoothing the "
       "admittance loop needs (docs/physics.md), applied before the ICR gives the wheels' set points",
       check=non_negative),
    _p("motion_control", "aligned_deg", 1.15, "deg", "chosen",
       "a reconfiguration at rest ends with every wheel this close to its new angle",
       check=half_open(0.0, 45.0), core="aligned", to_core=_RAD),
    _p("motion_control", "start_slew_deg", 8.6, "deg", "chosen",
       "from rest toward an ICR farther than this on the sphere, the wheels turn first",
       check=half_open(0.0, 180.0), core="start_slew", to_core=_RAD),
    # monitor (input plausibility)
    _p("monitor", "torque_max", 56.5, "N m", "chosen",
       "steering torque sensor full scale (TRT-500): beyond, the reading is implausible",
       check=positive),
    _p("monitor", "torque_rate_max", 2500.0, "N m/s", "chosen",
       "fastest change of a DEA torque: its stiffness K times the fastest relative steering rate",
       check=positive),
    _p("monitor", "torque_noise", 0.2, "N m", "chosen", "torque noise allowance of the jump test",
       check=non_negative),
    _p("monitor", "steer_rate_max", 3.0, "rad/s", "chosen",
       "fastest the steering can turn (the DEAs: 2 rad/s) with margin", check=positive),
    _p("monitor", "angle_noise", 0.01, "rad", "chosen", "encoder noise allowance of the jump test",
       check=non_negative),
    _p("monitor", "wheel_speed_max", 30.0, "rad/s", "chosen", "wheel speed range (2.4 m/s at the contact)",
       check=positive),
    _p("monitor", "wheel_accel_max", 100.0, "rad/s^2", "chosen",
       "fastest physical change of a wheel speed", check=positive),
    _p("monitor", "speed_noise", 1.0, "rad/s", "chosen",
       "allowance for speed noise and the drive's chatter in the jump test (the simulated wheels "
       "chatter by 0.4 rad/s from tick to tick)", check=non_negative),
    _p("monitor", "odometry_residual_max", 0.06, "m/s", "chosen",
       "rms misfit of the wheel speeds to one ICR beyond which they are implausible", check=positive),
    _p("monitor", "steer_track_max", 0.35, "rad", "chosen",
       "a wheel farther than this from the model of its set point is not following it",
       check=positive),
    _p("monitor", "latch_time", 0.05, "s", "chosen",
       "a sensor rejected (or a wheel not following) this long latches a fault: motion stops",
       check=positive),
    _p("monitor", "recovery_time", 0.2, "s", "chosen", "healthy this long, the latch clears",
       check=positive),
    _p("monitor", "torque_stuck_time", 0.1, "s", "chosen",
       "a steering torque repeating its value exactly while another's changed this long is a "
       "stuck sensor (0: not checked)", check=non_negative),
    _p("monitor", "statics_residual_max", 2.5, "N", "chosen",
       "rms rolling-force residual no wrench explains that marks a disagreeing torque sensor "
       "(<= 0.5 N under any grid push, <= 2.1 N in the corridor; 1 N m of bias: 3.2 N)",
       check=positive),
    _p("monitor", "statics_residual_time", 0.06, "s", "chosen",
       "... sustained this long (above counts up, below counts down): short enough to stop "
       "within 0.1 s; a jolt's misfit is held to statics_residual_jolt_max instead",
       check=positive),
    _p("monitor", "statics_residual_jolt_max", 12.0, "N", "chosen",
       "the residual's bound while the chassis rings after a jolt (a jerked handle misfits the "
       "statics by up to 7 N for 0.1 s, a stalled wheel by 60 N); >= statics_residual_max",
       check=positive),
    _p("monitor", "statics_ring_time", 0.12, "s", "chosen",
       "a jolt's ringing misfits the statics beyond statics_residual_max this long at most (a "
       "jerked handle: 80 ms); longer while the chassis rings is a sensor's, judged by the usual "
       "bound", check=non_negative),
)
