"""Step response: a push from rest, held; how fast and how steadily the platform answers.

The thesis (section 4.6.1, on fig. 4.15) remarks that a lower virtual mass M_TTF (inertia
J_RTF) shortens the response to a push but can cost stability. This scenario measures both
sides on the simulated platform: a forward force ``force`` [N] (and a yaw torque ``torque`` [N m]) applied at the
handle from ``start`` [s] on, with the controller estimating it from the steering torques as in
real use. From the true twist:

* ``final_speed``: the mean forward speed over the last second [m/s];
* ``rise_time``: from the push to 63 % of ``final_speed`` [s] (a first-order response's tau:
  M_TTF / D_TTF for the virtual mass-damper alone, eq. 4.18);
* ``settling_time``: from the push until the speed stays within 5 % of ``final_speed`` [s];
* ``overshoot``: (peak - final) / final;
* ``oscillation``: the speed's standard deviation over the last second [m/s];
* the same for the yaw rate (``yaw_*``) when ``torque`` is not zero.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["simulate", "response_metrics", "NAME"]

NAME = "step"


def response_metrics(t: np.ndarray, signal: np.ndarray, start: float, window: float = 1.0,
                     prefix: str = "") -> dict[str, float]:
    """Rise, settling, overshoot and oscillation of ``signal`` answering a step at ``start``."""
    after = t >= start
    last = t >= t[-1] - window
    final = float(np.mean(signal[last]))
    out = {f"{prefix}final_speed" if not prefix else f"{prefix}final": final,
           f"{prefix}oscillation": float(np.std(signal[last]))}
    nan = math.nan
    if abs(final) < 1e-6:
        out.update({f"{prefix}rise_time": nan, f"{prefix}settling_time": nan,
                    f"{prefix}overshoot": nan})
        return out
    x = signal / final  # normalised: the final value is 1
    risen = np.flatnonzero(after & (x >= 0.63))
    out[f"{prefix}rise_time"] = float(t[risen[0]] - start) if risen.size else nan
    outside = np.flatnonzero(after & (np.abs(x - 1.0) > 0.05))
    out[f"{prefix}settling_time"] = float(t[outside[-1]] - start) if outside.size else 0.0
    out[f"{prefix}overshoot"] = float(max(0.0, np.max(x[after]) - 1.0))
    return out


def simulate(*, config: Any = None, seed: int = 0, force: float = 10.0, torque: float = 0.0,
             start: float = 0.5, time_limit: float = 5.0,
             wrench_source: str = "estimate") -> tuple[dict[str, Any], Any]:
    """One step response; returns (metrics, log)."""
    from forceguide.sim import SimLoop
    from forceguide.sim.loop import ConstantPush
    from forceguide.sim.platform import Push

    if not time_limit > start + 1.0:
        raise ValueError(f"time_limit must exceed start + 1 s ({start + 1.0} s), got {time_limit}")
    person = ConstantPush(Push(force=(float(force), 0.0, 0.0), torque=(0.0, 0.0, float(torque))),
                          start=float(start))
    loop = SimLoop(config, person=person, laser=False, seed=int(seed), wrench_source=wrench_source)
    log = loop.run(float(time_limit))
    metrics = response_metrics(log.t, log.twist[:, 0], start)
    if torque:
        metrics.update(response_metrics(log.t, log.twist[:, 2], start, prefix="yaw_"))
    return metrics, log
