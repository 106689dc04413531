"""Calibration of rho, the contacts' lateral / rolling stiffness ratio of the statics G(beta, rho).

The estimator models the four rolling forces a wrench w produces as f = G(beta, rho) w
(docs/physics.md). rho is the platform's: how much stiffer its tyres are across their axles than
its drives are along the rolling direction. It is fitted from pushes whose wrench is known:

* in simulation (the default): the platform at rest in Mode 1 under a pure couple, and in
  Mode 3 under a forward push at the handle (the two cases where the split between the paths
  shows most: half of a couple goes through the tyres with parallel wheels, two thirds of a push
  with tangent ones), open loop (``Controller.drive``), with the simulator's ground truth;
* from a recording of a real robot under a known load: a CSV in the replay's format (t,
  steer_torque_0..3, steer_angle_0..3, wheel_speed_0..3) with the known wrench at P in the
  columns ``fx_known``, ``fy_known``, ``tz_known``.

The measured rolling forces (the estimator's own filtered, dead-zoned forces) are compared with
G(beta, rho) w over every sample once the push has settled; rho minimises the squared misfit
(a bounded one-dimensional search over log rho with scipy). The result is written as a TOML
file with an ``[estimator]`` section that ``--config`` loads over the defaults.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["Calibration", "CalibrationError", "fit_rho", "samples_from_simulation", "statics_stack",
           "samples_from_recording", "write_toml", "KNOWN_COLUMNS"]

KNOWN_COLUMNS = ("fx_known", "fy_known", "tz_known")
RHO_RANGE = (1e-2, 1e2)
SETTLE = 0.5  #: [s] after a push's onset before its samples count


class CalibrationError(ValueError):
    """Calibration input that cannot be used; the message says why."""


@dataclass(frozen=True)
class Calibration:
    rho: float
    rms_misfit: float          #: [N] per wheel, at the fitted rho
    rms_misfit_before: float   #: [N] at the configuration's rho
    rho_before: float
    samples: int
    source: str

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Samples:
    """Steering angles (N, 4), measured rolling forces (N, 4), known wrench (N, 3)."""

    steer: np.ndarray
    rolling: np.ndarray
    wrench: np.ndarray


def statics_stack(geometry, steer: np.ndarray, rho: float) -> np.ndarray:
    """G(beta, rho) for each sample (N, 4, 3), computed once per distinct set of angles (to
    1e-4 rad): the fit of rho and the tyre fight's (calibrate_slew) share it."""
    from forceguide import _core

    out = np.empty((len(steer), 4, 3))
    cache: dict[bytes, np.ndarray] = {}
    for k, beta in enumerate(np.round(steer, 4)):
        key = beta.tobytes()
        if key not in cache:
            cache[key] = _core.statics_matrix(geometry, beta, rho)
        out[k] = cache[key]
    return out


def misfit(samples: Samples, geometry, rho: float) -> float:
    """rms over samples and wheels of f - G(beta, rho) w [N]."""
    g = statics_stack(geometry, samples.steer, rho)
    predicted = np.einsum("nij,nj->ni", g, samples.wrench)
    return float(np.sqrt(np.mean((samples.rolling - predicted) ** 2)))


def fit_rho(samples: Samples, geometry, rho_before: float, source: str) -> Calibration:
    from scipy.optimize import minimize_scalar

    if len(samples.steer) < 10:
        raise CalibrationError(f"{source}: fewer than 10 settled samples under a known push")
    if not np.any(np.abs(samples.wrench) > 1e-6):
        raise CalibrationError(f"{source}: the known wrench is zero in every sample")
    lo, hi = (math.log(v) for v in RHO_RANGE)
    result = minimize_scalar(lambda x: misfit(samples, geometry, math.exp(x)), bounds=(lo, hi),
                             method="bounded", options={"xatol": 1e-4})
    rho = float(math.exp(result.x))
    return Calibration(rho=rho, rms_misfit=misfit(samples, geometry, rho),
                       rms_misfit_before=misfit(samples, geometry, rho_before),
                       rho_before=float(rho_before), samples=len(samples.steer), source=source)


def _settled(log, start: float) -> np.ndarray:
    return log.t >= start + SETTLE


def samples_from_simulation(config, seed: int = 0, duration: float = 3.0) -> Samples:
    """The two known pushes of the module docstring, open loop in the simulator."""
    from forceguide.experiments.estimator_grid import PUSH_START, PUSHES, STATES, _simulate

    cases = [(STATES[0], next(p for p in PUSHES if p.name == "couple +")),   # Mode 1, at rest
             (STATES[6], next(p for p in PUSHES if p.name == "forward"))]    # Mode 3, at rest
    parts = []
    for state, push in cases:
        log = _simulate(config, state, push, seed, duration=PUSH_START + duration,
                        rolling=True)
        keep = _settled(log, PUSH_START)
        parts.append(Samples(log.steer_angle[keep], log.meta["rolling_force"][keep],
                             log.wrench_true[keep]))
    return Samples(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("steer", "rolling", "wrench")))


def samples_from_recording(path: str | Path, config) -> Samples:
    """The recording's rows where the known wrench has been constant for SETTLE seconds."""
    import forceguide as fg
    from forceguide.replay import ReplayError, read_recording

    path = Path(path)
    try:
        rec = read_recording(path)
    except ReplayError as exc:
        raise CalibrationError(str(exc)) from exc
    known = _known_columns(path, len(rec["t"]))
    params = config.to_params()
    estimator = fg.WrenchEstimator(params.geometry, params.estimator)
    t = rec["t"]
    rolling = np.empty((len(t), 4))
    for k in range(len(t)):
        dt = t[1] - t[0] if k == 0 else t[k] - t[k - 1]
        e = estimator.step(rec["steer_torque"][k], rec["steer_angle"][k], rec["wheel_speed"][k], dt)
        rolling[k] = e.rolling_force
    change = np.r_[True, np.any(np.diff(known, axis=0) != 0.0, axis=1)]
    last_change = np.maximum.accumulate(np.where(change, t, -np.inf))
    keep = (t - last_change >= SETTLE) & np.any(known != 0.0, axis=1)
    return Samples(rec["steer_angle"][keep], rolling[keep], known[keep])


def _known_columns(path: Path, rows: int) -> np.ndarray:
    import csv

    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader)]
        missing = [c for c in KNOWN_COLUMNS if c not in header]
        if missing:
            raise CalibrationError(f"{path}: the known load needs the columns {', '.join(missing)}")
        index = [header.index(c) for c in KNOWN_COLUMNS]
        values = []
        for line, fields in enumerate(reader, start=2):
            if not fields or not any(s.strip() for s in fields):
                continue
            try:
                row = [float(fields[i]) for i in index]
            except (ValueError, IndexError) as exc:
                raise CalibrationError(f"{path}, line {line}: a known-load column is not a number") from exc
            if not all(math.isfinite(v) for v in row):
                raise CalibrationError(f"{path}, line {line}: a known-load value is not finite")
            values.append(row)
    if len(values) != rows:
        raise CalibrationError(f"{path}: {len(values)} known-load rows for {rows} recording rows")
    return np.array(values)


def write_toml(calibration: Calibration, path: str | Path, extra: str = "") -> Path:
    """The [estimator] section with rho, and `extra` lines of the same section (the tyre fight's,
    calibrate_slew.slew_toml)."""
    from forceguide.experiments.runs import atomic_path

    path = Path(path)
    text = (f"# forceguide calibrate: rho fitted from {calibration.source}\n"
            f"# {calibration.samples} samples; rms misfit {calibration.rms_misfit:.3f} N per wheel "
            f"(at rho = {calibration.rho_before:g}: {calibration.rms_misfit_before:.3f} N)\n"
            f"[estimator]\nrho = {calibration.rho:.4g}\n{extra}")
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def describe(calibration: Calibration) -> Sequence[str]:
    return [f"rho = {calibration.rho:.4g} (was {calibration.rho_before:g}) from {calibration.source}",
            f"rms misfit of the rolling forces: {calibration.rms_misfit:.3f} N per wheel "
            f"(was {calibration.rms_misfit_before:.3f} N), {calibration.samples} samples"]
