"""Calibration of the tyre fight of a moving ICR: ``estimator.slew_mass`` k and
``estimator.slew_relaxation`` tau (docs/physics.md, "The tyre fight of a moving ICR").

While the ICR moves, each rolling wheel whose heading turns is pushed across its axle by
rho k v_i beta_dot_i, built up over tau, and the contacts balance those pushes like a push: the
rolling forces they make are f = -G(beta, rho) (rho k L^T (v beta_dot)), L the axle rows. Nobody
pushing, with the estimator told nothing of the fight (slew_mass 0), its rolling forces are that
fight alone. The platform is driven open loop (``Controller.drive``) through alternating turns in
Mode 1 in the simulator; for each tau of a grid the predictor (the law above with k = 1, through
the build-up and the torques' Chebyshev) is compared with the measured rolling forces, k is their
least-squares ratio, and the tau that explains most of the forces' variance is kept.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

__all__ = ["SlewCalibration", "SlewSamples", "slew_samples_from_simulation", "fit_slew",
           "slew_toml", "describe_slew"]

TAUS = np.arange(0.0, 0.0801, 0.0025)  #: [s] the build-up times tried
LEGS = ((0.4, 0.3, 0.3), (0.3, 0.6, 0.6), (0.4, 0.1, 0.15))  #: (speed, yaw rate, seconds a turn)
TURNS = 6  #: alternating left and right turns per leg


@dataclass(frozen=True)
class SlewSamples:
    """Per tick: the commanded steering (N, 4) and its rate [rad/s], the contacts' commanded
    rolling speeds [m/s], the estimator's rolling forces [N], and the tick length [s]."""

    steer: np.ndarray
    steer_rate: np.ndarray
    rolling_speed: np.ndarray
    rolling_force: np.ndarray
    dt: float


@dataclass(frozen=True)
class SlewCalibration:
    slew_mass: float        #: k [kg]
    slew_relaxation: float  #: tau [s]
    explained: float        #: fraction of the rolling forces' variance the law explains
    explained_static: float  #: the same with tau = 0
    samples: int
    source: str

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def slew_samples_from_simulation(config, seed: int = 0) -> SlewSamples:
    """Nobody pushing, open loop in Mode 1: straight, then alternating turns (LEGS)."""
    import forceguide as fg
    from forceguide.config import config_from_mapping
    from forceguide.experiments.estimator_grid import _OpenLoop
    from forceguide.sim import SimLoop

    document = config.to_dict()
    document.setdefault("estimator", {})["slew_mass"] = 0.0  # the forces are then the fight alone
    blind = config_from_mapping(document)
    radius = blind.to_params().geometry.wheel_radius
    parts = []
    for speed, yaw_rate, seconds in LEGS:
        controller = _OpenLoop(fg.Controller(blind), 1, (speed, 0.0, 0.0))
        loop = SimLoop(blind, controller=controller, seed=seed, laser=False)
        rows: list[np.ndarray] = []

        def record(lp) -> bool:
            c = lp.command
            rows.append(np.concatenate([c.wheels.steer_angle, c.wheels.wheel_speed, c.estimate.rolling_force]))
            return False

        loop.run(2.0)  # reconfigured and rolling straight
        for turn in range(TURNS):
            controller.set_twist((speed, 0.0, yaw_rate if turn % 2 == 0 else -yaw_rate))
            loop.run(seconds, stop=record)
        controller.set_twist((speed, 0.0, 0.0))
        loop.run(1.0, stop=record)
        parts.append(np.array(rows))
    dt = loop.dt  # the loop's control tick (1 kHz)
    data = np.concatenate(parts)
    steer = data[:, 0:4]
    rate = np.concatenate([np.gradient(p[:, 0:4], dt, axis=0) for p in parts])
    return SlewSamples(steer, rate, data[:, 4:8] * radius, data[:, 8:12], dt)


def _axle_rows(config, steer: np.ndarray) -> np.ndarray:
    """(N, 4, 3): a unit force at each contact B_i along its axle, as a wrench at P (by hand)."""
    g = config.geometry
    axis = np.asarray(config.wheel_axes())                      # (4, 2)
    offset = np.asarray(g.arm_side) * np.asarray(g.l_arm)       # (4,)
    nx, ny = -np.sin(steer), np.cos(steer)                      # (N, 4)
    bx, by = axis[:, 0] + offset * nx, axis[:, 1] + offset * ny
    return np.stack([nx, ny, bx * ny - by * nx], axis=-1)


def _predictor(config, samples: SlewSamples, rho: float) -> np.ndarray:
    """The fight's rolling forces (N, 4) for k = 1 and no build-up: -G (rho L^T (v beta_dot))."""
    from forceguide.calibrate import statics_stack

    params = config.to_params()
    g = statics_stack(params.geometry, samples.steer, rho)           # (N, 4, 3)
    source = rho * np.einsum("nij,ni->nj", _axle_rows(config, samples.steer),
                             samples.rolling_speed * samples.steer_rate)
    return -np.einsum("nij,nj->ni", g, source)


def fit_slew(samples: SlewSamples, config, source: str) -> SlewCalibration:
    from scipy.signal import cheby1, lfilter

    from forceguide.calibrate import CalibrationError

    if len(samples.steer) < 1000:
        raise CalibrationError(f"{len(samples.steer)} samples: too few to fit the tyre fight")
    est = config.estimator
    b, a = cheby1(2, est.torque_ripple_db, est.torque_cutoff)
    b = b * (np.sum(a) / np.sum(b))  # unit DC gain, as the core's eq. 4.2
    raw = _predictor(config, samples, est.rho)
    measured = samples.rolling_force
    total = float(np.sum(measured ** 2))
    if not total > 0.0:
        raise CalibrationError("the rolling forces are all zero: no fight to fit")
    fits = []
    for tau in TAUS:
        built = raw if tau == 0.0 else lfilter([1.0 - np.exp(-samples.dt / tau)],
                                               [1.0, -np.exp(-samples.dt / tau)], raw, axis=0)
        p = lfilter(b, a, built, axis=0)
        k = float(np.sum(p * measured) / np.sum(p * p))
        fits.append((1.0 - float(np.sum((measured - k * p) ** 2)) / total, k, float(tau)))
    explained, k, tau = max(fits)
    return SlewCalibration(slew_mass=k, slew_relaxation=tau, explained=explained,
                           explained_static=fits[0][0], samples=len(samples.steer), source=source)


def slew_toml(calibration: SlewCalibration) -> str:
    return (f"# the tyre fight fitted from {calibration.source}: "
            f"{100 * calibration.explained:.1f} % of the rolling forces' variance\n"
            f"slew_mass = {calibration.slew_mass:.4g}\nslew_relaxation = {calibration.slew_relaxation:.4g}\n")


def describe_slew(calibration: SlewCalibration) -> Sequence[str]:
    return [f"slew_mass = {calibration.slew_mass:.4g} kg, slew_relaxation = {calibration.slew_relaxation:.4g} s "
            f"from {calibration.source}",
            f"the law explains {100 * calibration.explained:.1f} % of the fight's rolling forces "
            f"({100 * calibration.explained_static:.1f} % without the build-up), {calibration.samples} samples"]
