"""Generate examples/recording_push_turn_release.csv: a person pushes AZIMUT-3 forward, turns
it left, and lets go.

    python examples/make_recording.py [--out FILE] [--seed N]

The recording is made in closed loop, so that it is what the real platform would have logged
with this controller in charge:

1. Scenario (the wrench the person applies at the centre P, robot frame REP-103, x forward,
   y left): at rest for 1 s; a forward push fx ramps to 12 N over 0.3 s (1.0 s); a torque tz
   ramps to 3 N m over 0.3 s to turn left (4.0 s); both are released over 0.3 s (7.0 s); then
   the platform coasts to a stop and the controller returns to Mode 3 (about 11 s). 12 s at
   1 kHz, 12001 rows.
2. Platform: it starts at rest with the wheels at the Mode 3 default angles (tangent to the
   circle through the steering axes). Each tick, the measured steering angles follow the
   controller's commanded angles through a first-order lag (tau = 5 ms, the drive the controller
   models: estimator.drive_time_constant; 50 ms made eq. 4.3 compensate the wrong motion), and the wheels'
   rolling speeds follow the commanded wheel speeds through the same lag (exact
   discretisation, x += (1 - exp(-dt/tau)) (command - x)). The wheels roll without slipping:
   turning a wheel about its steering axis moves its offset contact by -arm_side_i l_arm b_dot_i
   along u_i, so the measured wheel speed is the rolling speed less arm_side_i l_arm b_dot_i / r
   (b_dot_i: the rate of the measured angle over the tick), as on the simulated platform.
3. Sensors: the steering torques are the statics of the push on contacts that are springs,
   stiffness k along each rolling direction and RHO k along each axle (docs/physics.md: the
   tyres carry part of every push, unsensed). With u_i = (cos b_i, sin b_i) the rolling
   direction of wheel i, n_i its axle and B_i its contact point (offset l_arm along the axle
   on the side arm_side_i), a_i = (u_i, (B_i x u_i)_z) and l_i = (n_i, (B_i x n_i)_z) in twist
   coordinates, the chassis yields by d with (sum a_i a_i^T + RHO sum l_i l_i^T) d = w and the
   rolling forces are f_i = -a_i . d. Each steering torque is
   tau_i = arm_side_i l_arm f_i + arm_side_i c_acc a_i + I_s b_ddot_i + noise, with a_i the
   acceleration of the wheel's rolling speed (backward difference), I_s b_ddot_i what the DEA
   spends turning its own wheel (I_s = 0.0131 kg m^2), and Gaussian noise of 0.01 N m (numpy
   default_rng, seeded: the file is reproducible bit for bit). While the wheels steer as they
   roll, each contact is also pushed across its axle by RHO k_s v_i b_dot_i (k_s = 40 kg, built
   up over 20 ms; v_i its rolling speed): the tyres' fight of a moving ICR, balanced by the
   contacts like a push. And once the wheels roll, the push's two fights: the person pushes at
   the handle (0.85 m above the floor), which loads the wheels unevenly (a rigid chassis on
   four equal springs), and a loaded tyre rolling at s_i on a smaller radius makes the drives
   fight by LOAD_FIGHT s_i dN_i, which the drives and the tyres' creep share; each DEA yields to
   its torque, so each rolling tyre is pushed across its axle by CREEP s_i tau_i / K (the last
   tick's torque); the platform's own acceleration loads the wheels like a push -m a at its
   centre's height (INERTIA_HEIGHT). All are the simulated AZIMUT-3's, as measured in MuJoCo
   (docs/physics.md).
4. Quantisation: the values are rounded to the resolution written in the file (t 1 ms, torques
   1e-4 N m, angles 1e-5 rad, speeds 1e-4 rad/s) before the controller sees them, so that
   replaying the file reproduces the commands that drove the simulation exactly.

Besides the replay's input columns (t, steer_torque_0..3, steer_angle_0..3, wheel_speed_0..3),
the file carries the ground truth applied_fx, applied_fy, applied_tz [N, N, N m], which the
replay ignores and the demo plots. Wheel order: 0 front-left, 1 rear-left, 2 rear-right,
3 front-right. Parameters are the defaults of forceguide.config (table 4.2).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import forceguide
from forceguide import _core
from forceguide.config import Config, load_config

DEFAULT_OUT = Path(__file__).resolve().parent / "recording_push_turn_release.csv"
SEED = 2011
RATE_HZ = 1000
DURATION = 12.0        # [s]
LAG_TAU = 0.005        # [s], steering and wheel-speed servos: the drive the controller models (estimator.drive_time_constant)
RHO = 2.0              # lateral (tyre) over rolling (drive) contact stiffness (the simulated AZIMUT-3: 1.96)
TORQUE_NOISE = 0.01    # [N m], standard deviation
STEER_INERTIA = 0.0131  # [kg m^2] what each DEA turns itself (rotor, fork, wheel about its diameter)
SLEW_MASS = 40.0        # [kg] the tyres' push across the axle per unit v_i b_dot_i (over RHO)
SLEW_RELAXATION = 0.02  # [s] over which that push builds up
LOAD_FIGHT = 0.073     # [s/m] the drives' fight per m/s of rolling speed and N of load change
PUSH_HEIGHT = 0.85     # [m] the handle, above the floor: the lever of the load transfer
CREEP = 7275.0         # [N s/m] the floor's push across a rolling tyre per m/s of slip
INERTIA_HEIGHT = 0.25  # [m] the sensed mass's centre above the floor
PUSH_FORCE = 12.0      # [N], forward
TURN_TORQUE = 3.0      # [N m], to the left
PUSH_AT, TURN_AT, RELEASE_AT, RAMP = 1.0, 4.0, 7.0, 0.3  # [s]

# Resolution of each column as written (and as the controller sees it in the loop).
FORMATS = {"t": "{:.3f}", "steer_torque": "{:.4f}", "steer_angle": "{:.5f}",
           "wheel_speed": "{:.4f}", "applied": "{:.4f}"}


def ramp(t: float, start: float, duration: float = RAMP) -> float:
    """Smooth step from 0 (before start) to 1 (after start + duration), raised cosine."""
    x = min(max((t - start) / duration, 0.0), 1.0)
    return 0.5 - 0.5 * math.cos(math.pi * x)


def applied_wrench(t: float) -> tuple[float, float, float]:
    """The person's wrench at P at time t [s]: (fx [N], fy [N], tz [N m])."""
    held = 1.0 - ramp(t, RELEASE_AT)
    return PUSH_FORCE * ramp(t, PUSH_AT) * held, 0.0, TURN_TORQUE * ramp(t, TURN_AT) * held


def contact_rows(config: Config, steer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a_i, l_i) per wheel (4 x 3 each): a unit force at the contact B_i along u_i, and along
    the axle n_i, as a wrench at P."""
    g = config.geometry
    u = np.column_stack((np.cos(steer), np.sin(steer)))
    axle = np.column_stack((-np.sin(steer), np.cos(steer)))
    offset = np.asarray(g.arm_side) * np.asarray(g.l_arm)
    contact = np.asarray(config.wheel_axes()) + offset[:, None] * axle
    along = np.column_stack((u, contact[:, 0] * u[:, 1] - contact[:, 1] * u[:, 0]))
    across = np.column_stack((axle, contact[:, 0] * axle[:, 1] - contact[:, 1] * axle[:, 0]))
    return along, across


def rolling_forces(config: Config, steer: np.ndarray, wrench) -> np.ndarray:
    """Ground forces f_i [N] along each rolling direction when the wrench is balanced by
    contacts of stiffness k along u_i and RHO k along the axle n_i (k cancels)."""
    along, across = contact_rows(config, steer)
    stiffness = along.T @ along + RHO * across.T @ across
    return -along @ np.linalg.solve(stiffness, np.asarray(wrench))


def load_fight(config: Config, steer: np.ndarray, rolling_speed: np.ndarray, wrench) -> np.ndarray:
    """Rolling forces [N] of the drives' fight under the push's load transfer: the normal loads
    change by dN = n0 + n1 x + n2 y over the contacts (sum 0, moments H fx and H fy), each wheel
    lags by LOAD_FIGHT s dN, and the chassis (displaced by d) and the tyres' creep take that
    mismatch: f = delta - A d with (A^T A + RHO L^T L) d = A^T delta."""
    along, across = contact_rows(config, steer)
    g = config.geometry
    offset = np.asarray(g.arm_side) * np.asarray(g.l_arm)
    axle = np.column_stack((-np.sin(steer), np.cos(steer)))
    contact = np.asarray(config.wheel_axes()) + offset[:, None] * axle
    m = np.column_stack((np.ones(4), contact))
    fx, fy, _ = wrench
    transfer = m @ np.linalg.solve(m.T @ m, [0.0, PUSH_HEIGHT * fx, PUSH_HEIGHT * fy])
    delta = -LOAD_FIGHT * rolling_speed * transfer
    stiffness = along.T @ along + RHO * across.T @ across
    return delta - along @ np.linalg.solve(stiffness, along.T @ delta)


def quantise(value: float, kind: str) -> float:
    """The value as the file stores it (so a replay sees exactly what the loop saw)."""
    return float(FORMATS[kind].format(value))


def simulate(config: Config | None = None, seed: int = SEED) -> dict[str, np.ndarray]:
    """Run the closed loop; arrays t (N,), steer_torque/steer_angle/wheel_speed (N, 4),
    applied (N, 3)."""
    config = config or load_config()
    params = config.to_params()
    controller = forceguide.Controller(params)
    rng = np.random.default_rng(seed)
    g = config.geometry
    side, arm, c_acc = np.asarray(g.arm_side), np.asarray(g.l_arm), config.estimator.c_acc
    mass = 4.0 * c_acc / (g.wheel_radius * float(np.mean(arm)))  # the sensed mass (eq. 4.3)
    n = int(round(DURATION * RATE_HZ)) + 1
    t = np.array([quantise(k / RATE_HZ, "t") for k in range(n)])
    supervisor = _core.Supervisor(params.geometry, params.supervisor)
    steer = np.array(supervisor.default_steer(_core.Mode.ROTATION), dtype=float)
    rolling = np.zeros(4)  # the contacts' rolling speeds over r [rad/s]
    speed = np.zeros(4)    # the wheels' own (measured) speeds [rad/s]
    previous_rolling = rolling.copy()
    steer_rate = np.zeros(4)  # [rad/s] over the last tick
    steer_accel = np.zeros(4)
    pushed_across = np.zeros(4)  # [N] the tyres' push across each axle
    torque = np.zeros(4)         # [N m] the last tick's steering torques
    out = {name: np.zeros((n, 4)) for name in ("steer_torque", "steer_angle", "wheel_speed")}
    out["t"], out["applied"] = t, np.zeros((n, 3))
    for k in range(n):
        dt = t[1] - t[0] if k == 0 else t[k] - t[k - 1]
        wrench = applied_wrench(t[k])
        accel = (rolling - previous_rolling) / dt
        pushed_across += (RHO * SLEW_MASS * rolling * g.wheel_radius * steer_rate - pushed_across) * (
            1.0 - math.exp(-dt / SLEW_RELAXATION))
        creep = CREEP * rolling * g.wheel_radius * torque / config.dea.k  # the last tick's torque
        load = np.asarray(wrench) - contact_rows(config, steer)[1].T @ (pushed_across + creep)
        fight = load_fight(config, steer, rolling * g.wheel_radius, wrench)
        # the sensed mass accelerated at INERTIA_HEIGHT loads the wheels like a push -m a there
        a_xy = np.mean(accel * g.wheel_radius * np.column_stack((np.cos(steer), np.sin(steer))).T, axis=1)
        fight += INERTIA_HEIGHT / PUSH_HEIGHT * load_fight(config, steer, rolling * g.wheel_radius,
                                                           (-mass * a_xy[0], -mass * a_xy[1], 0.0))
        torque = side * arm * (rolling_forces(config, steer, load) + fight) + side * c_acc * accel
        torque += STEER_INERTIA * steer_accel
        torque += rng.normal(0.0, TORQUE_NOISE, 4)
        measured = {
            "steer_torque": [quantise(v, "steer_torque") for v in torque],
            "steer_angle": [quantise(v, "steer_angle") for v in steer],
            "wheel_speed": [quantise(v, "wheel_speed") for v in speed],
        }
        for name, values in measured.items():
            out[name][k] = values
        out["applied"][k] = [quantise(v, "applied") for v in wrench]
        command = controller.step(_core.Frame(**measured), dt)
        gain = 1.0 - math.exp(-dt / LAG_TAU)
        previous_rolling = rolling.copy()
        turned = gain * (np.asarray(command.wheels.steer_angle) - steer)
        steer = steer + turned
        steer_accel = (turned / dt - steer_rate) / dt
        steer_rate = turned / dt
        rolling = rolling + gain * (np.asarray(command.wheels.wheel_speed) - rolling)
        speed = rolling - side * arm * (turned / dt) / g.wheel_radius
    return out


def to_csv(recording: dict[str, np.ndarray]) -> str:
    """The recording as CSV text, at the resolutions of FORMATS."""
    header = (["t"] + [f"{s}_{i}" for s in ("steer_torque", "steer_angle", "wheel_speed")
                       for i in range(4)] + ["applied_fx", "applied_fy", "applied_tz"])
    lines = [",".join(header)]
    for k in range(recording["t"].size):
        fields = [FORMATS["t"].format(recording["t"][k])]
        for name in ("steer_torque", "steer_angle", "wheel_speed", "applied"):
            fields += [FORMATS[name].format(v) for v in recording[name][k]]
        lines.append(",".join(fields))
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="CSV file to write")
    parser.add_argument("--seed", type=int, default=SEED, help="noise seed")
    args = parser.parse_args()
    args.out.write_text(to_csv(simulate(seed=args.seed)), newline="")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
