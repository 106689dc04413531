"""How fast the simulator runs: bare MuJoCo, the platform, the closed loop (figures, never
pass/fail)."""
from __future__ import annotations

import time

from .loop import ConstantPush, SimLoop
from .platform import Platform, Push

__all__ = ["measure_speed"]


def measure_speed(seconds: float = 5.0, *, with_laser: bool = True, obstacles=()) -> dict[str, float]:
    """Figures for the report: bare MuJoCo steps/s of the platform model, Platform.step steps/s,
    and the closed loop's real-time factor under a constant 10 N push at the handle."""
    import mujoco

    from .mjcf import build_model

    m, _ = build_model()
    d = mujoco.MjData(m)
    n = 20000
    w0 = time.perf_counter()
    mujoco.mj_step(m, d, n)
    bare = n / (time.perf_counter() - w0)
    p = Platform()
    w0 = time.perf_counter()
    p.step(n)
    platform_sps = n / (time.perf_counter() - w0)
    loop = SimLoop(person=ConstantPush(Push(force=(10.0, 0.0, 0.0))), laser=with_laser,
                   obstacles=obstacles)
    log = loop.run(seconds)
    return {"bare_steps_per_s": bare, "platform_steps_per_s": platform_sps,
            "closed_loop_real_time_factor": log.meta["real_time_factor"],
            "closed_loop_ticks_per_s": len(log) / log.meta["wall_time"]}
