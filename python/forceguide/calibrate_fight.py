"""Calibration of the drives' fights under a push at speed: ``estimator.load_fight`` c and
``estimator.creep_damping`` b (docs/physics.md, "The fights of a push at speed").

Two effects that the thesis's statics lack make a push read wrong once the wheels roll:
- **the load fight**: a push at the handle's height loads the wheels unevenly (dN = L w); a
  loaded tyre rolls on a smaller radius, so the velocity-servoed drives fight by c s_i dN_i,
  which the contacts share: the push's rolling forces are G' w = (G + c F) w;
- **the compliance steer**: each DEA yields to its torque, so each wheel heads off its set point
  and, rolling, its tyre is pushed across its axle by b s_i tau_i / K, which the contacts balance
  as a push: the rolling forces carry -G of that wrench.

Both are linear in their coefficient. Told neither (c = 0, b = 1 N s/m: the estimator then
reports the compliance steer's wrench per unit b and leaves it in its forces), the platform is
driven open loop (``Controller.drive``) through motion states with pushes of known wrench at the
handle, and c and b are the least-squares fit of the rolling forces' misfit f - G w to
(F w, -G wrench_b). The pushes and states are not the estimator grid's, which measures the result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

__all__ = ["FightCalibration", "FightSamples", "fight_samples_from_simulation", "fit_fight",
           "fight_toml", "describe_fight", "STATES", "FORCE"]

#: (mode, twist) of the motion states the pushes are applied in
STATES = ((1, (0.4, 0.0, 0.0)), (1, (0.35, 0.0, 0.5)), (1, (0.3, 0.0, -0.6)), (2, (0.0, 0.25, 0.0)),
          (3, (0.0, 0.0, 0.4)))
FORCE = 12.0          #: [N] each push, at the handle, in eight directions
PUSH_START = 1.5      #: [s] the motion state is reached by then (its twist ramps over 1 s)
SETTLE = 0.5          #: [s] after the push's onset, before the samples are kept
DURATION = 3.5        #: [s] per trial
UNIT_CREEP = 1.0      #: [N s/m] the creep damping the samples are taken at (its wrench per unit b)


@dataclass(frozen=True)
class FightSamples:
    """Per kept tick: the measured steering angles (N, 4), the wheels' rolling speeds [m/s], the
    estimator's rolling forces [N], its compliance-steer wrench at UNIT_CREEP (N, 3), and the true
    wrench at P (N, 3)."""

    steer: np.ndarray
    rolling_speed: np.ndarray
    rolling_force: np.ndarray
    creep_wrench: np.ndarray
    wrench: np.ndarray


@dataclass(frozen=True)
class FightCalibration:
    load_fight: float        #: c [s/m]
    creep_damping: float     #: b [N s/m]
    rms_misfit: float        #: of the rolling forces with both fights modelled [N]
    rms_misfit_before: float  #: without them [N]
    samples: int
    source: str

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _pushes() -> list[tuple[float, float]]:
    return [(FORCE * math.cos(k * math.pi / 4), FORCE * math.sin(k * math.pi / 4)) for k in range(8)]


def fight_samples_from_simulation(config, seed: int = 0) -> FightSamples:
    """Open loop, each STATE with each push of _pushes(), the estimator told no fight."""
    import forceguide as fg
    from forceguide.config import config_from_mapping
    from forceguide.experiments.estimator_grid import _OpenLoop
    from forceguide.sim import SimLoop
    from forceguide.sim.people import ScriptedPush, Segment

    document = config.to_dict()
    document.setdefault("estimator", {}).update(load_fight=0.0, creep_damping=UNIT_CREEP)
    blind = config_from_mapping(document)
    radius = blind.to_params().geometry.wheel_radius
    rows: list[np.ndarray] = []
    for mode, twist in STATES:
        for force in _pushes():
            controller = _OpenLoop(fg.Controller(blind), mode, twist)
            person = ScriptedPush([Segment(PUSH_START, DURATION + 1.0, force=force, rise=0.15)])
            loop = SimLoop(blind, controller=controller, person=person, seed=seed, laser=False)

            def record(lp) -> bool:
                if lp.t >= PUSH_START + SETTLE:
                    e = lp.command.estimate
                    w = e.creep_wrench
                    rows.append(np.concatenate([lp.frame.steer_angle, np.asarray(lp.frame.wheel_speed) * radius,
                                                e.rolling_force, (w.fx, w.fy, w.tz), lp.platform.true_wrench()]))
                return False

            loop.run(DURATION, stop=record)
    data = np.array(rows)
    return FightSamples(data[:, 0:4], data[:, 4:8], data[:, 8:12], data[:, 12:15], data[:, 15:18])


def _statics(geometry, samples: FightSamples, rho: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """G (N, 4, 3) and F (N, 4, 3), the load fight per unit c, once per distinct state."""
    from forceguide import _core

    g = np.empty((len(samples.steer), 4, 3))
    f = np.empty_like(g)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    for k, (beta, speed) in enumerate(zip(np.round(samples.steer, 4), np.round(samples.rolling_speed, 3))):
        key = beta.tobytes() + speed.tobytes()
        if key not in cache:
            plain = _core.statics_matrix(geometry, beta, rho)
            cache[key] = plain, _core.push_statics_matrix(geometry, beta, speed, rho, 1.0, height) - plain
        g[k], f[k] = cache[key]
    return g, f


def fit_fight(samples: FightSamples, config, source: str) -> FightCalibration:
    from forceguide.calibrate import CalibrationError

    if len(samples.steer) < 1000:
        raise CalibrationError(f"{len(samples.steer)} samples: too few to fit the fights of a push")
    params = config.to_params()
    est = params.estimator
    g, f = _statics(params.geometry, samples, est.rho, est.push_height)
    creep = np.einsum("nij,nj->ni", g, samples.creep_wrench)   # G of the wrench at UNIT_CREEP
    raw = samples.rolling_force - creep * 1.0                  # the estimator had added it
    misfit = raw - np.einsum("nij,nj->ni", g, samples.wrench)
    x = np.stack([np.einsum("nij,nj->ni", f, samples.wrench), -creep / UNIT_CREEP], axis=-1)
    (c, b), *_ = np.linalg.lstsq(x.reshape(-1, 2), misfit.reshape(-1), rcond=None)
    if not (np.isfinite(c) and np.isfinite(b)):
        raise CalibrationError("the fights' fit is not finite: the pushes did not load the wheels")
    c, b = max(0.0, float(c)), max(0.0, float(b))
    after = misfit - c * x[..., 0] - b * x[..., 1]
    return FightCalibration(load_fight=c, creep_damping=b, rms_misfit=float(np.sqrt(np.mean(after ** 2))),
                            rms_misfit_before=float(np.sqrt(np.mean(misfit ** 2))),
                            samples=len(samples.steer), source=source)


def fight_toml(calibration: FightCalibration) -> str:
    return (f"# the fights of a push at speed fitted from {calibration.source}: rms misfit "
            f"{calibration.rms_misfit:.3f} N per wheel (without: {calibration.rms_misfit_before:.3f} N)\n"
            f"load_fight = {calibration.load_fight:.4g}\ncreep_damping = {calibration.creep_damping:.4g}\n")


def describe_fight(calibration: FightCalibration) -> Sequence[str]:
    return [f"load_fight = {calibration.load_fight:.4g} s/m, creep_damping = {calibration.creep_damping:.4g} N s/m "
            f"from {calibration.source}",
            f"rms misfit of the pushes' rolling forces: {calibration.rms_misfit:.3f} N per wheel "
            f"(without the fights: {calibration.rms_misfit_before:.3f} N), {calibration.samples} samples"]
