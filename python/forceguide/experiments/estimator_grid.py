"""The estimator grid: what the wrench estimator sees, cell by cell, in open loop.

Each cell is one motion state of one mode with one push. The platform is driven along a fixed
twist (``Controller.drive``: the monitor, the estimator and MotionControl run as in a real tick,
but the push does not move the platform), so the estimate cannot feed back into the motion it
is measured on. The simulated person applies a constant wrench from ``PUSH_START`` (with a
0.15 s raised-cosine onset) to the end; the metrics are taken over ``[PUSH_START + SETTLE, end]``.

States: Mode 1 at rest, straight (0.3 m/s), turning at R = 1 m and R = 0.5 m; Mode 2 at rest
and straight (sideways, 0.3 m/s; the steering range allows no Mode 2 turn, see docs/physics.md);
Mode 3 at rest and rotating in place (0.3 rad/s). Pushes: forward, backward, lateral, 45 deg,
at the handle (above P) and at hand offsets 0.1 and 0.2 m to either side and at the front and
back edges; pure couples; a push with a couple.

Per cell and component (fx, fy, tz): the fraction of the window the estimator reports it
observable; over those samples the ``gain`` (least-squares slope of the estimate on the truth,
where the truth is at least a third of the push's scale) and the ``nrmse`` (rms error over the
larger of the truth's rms and the push's scale: 10 N, 2 N m, so that a fake component of a
clean push counts against the push). ``fake``: the wrench estimated during an ICR change from
straight to R = 0.5 m with nobody pushing.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .runs import ScenarioResult, check_options, check_seed, run_dir, write_json

__all__ = ["NAME", "STATES", "PUSHES", "Cell", "measure_cell", "fake_wrench", "run", "TARGETS"]

NAME = "estimator-grid"
PUSH_START = 2.0     #: [s] the platform has reached its motion state by then
SETTLE = 0.5         #: [s] after the push's onset, before the metrics' window
DURATION = 4.5       #: [s] per cell
RAMP = 1.0           #: [s] the motion state's twist ramps up over this from rest
FORCE = 10.0         #: [N] the pushes' force
COUPLE = 2.0         #: [N m] the pure couples
SCALE = (FORCE, FORCE, COUPLE)   #: per component, the push's scale for the normalised error
COMPONENTS = ("fx", "fy", "tz")
HANDLE_Z = 0.85      #: [m] above the floor: the hands' height (P is at axle height, 0.08 m)
#: targets of the issue, for the summary's pass/fail
TARGETS = {"gain": (0.9, 1.1), "nrmse": 0.10, "seen_fraction": 0.90, "fake_rms_n": 2.0}


@dataclass(frozen=True)
class State:
    name: str
    mode: int
    twist: tuple[float, float, float]
    #: the components that must be seen >= 90 % of the time while a push is applied here
    must_see: tuple[str, ...]


STATES: tuple[State, ...] = (
    State("mode1 rest", 1, (0.0, 0.0, 0.0), ("fx",)),
    State("mode1 straight", 1, (0.3, 0.0, 0.0), ("fx",)),
    State("mode1 turn R=1", 1, (0.3, 0.0, 0.3), ("fx", "tz")),
    State("mode1 turn R=0.5", 1, (0.3, 0.0, 0.6), ("tz",)),
    State("mode2 rest", 2, (0.0, 0.0, 0.0), ("fy",)),
    State("mode2 sideways", 2, (0.0, 0.3, 0.0), ("fy",)),
    State("mode3 rest", 3, (0.0, 0.0, 0.0), ("tz",)),
    State("mode3 rotating", 3, (0.0, 0.0, 0.3), ("tz",)),
)
STRAIGHT = STATES[1]  #: the state the fake-wrench trial starts from


@dataclass(frozen=True)
class Push:
    name: str
    force: tuple[float, float]
    torque: float = 0.0
    point: tuple[float, float] = (0.0, 0.0)   #: hand position in the robot frame [m]


def _pushes() -> tuple[Push, ...]:
    out = [Push("forward", (FORCE, 0.0)), Push("backward", (-FORCE, 0.0)),
           Push("left", (0.0, FORCE)), Push("right", (0.0, -FORCE)),
           Push("45 deg", (FORCE / math.sqrt(2), FORCE / math.sqrt(2)))]
    for y in (0.1, 0.2, -0.1, -0.2):
        out.append(Push(f"forward at y={y:+.1f}", (FORCE, 0.0), point=(0.0, y)))
    out += [Push("left at front edge", (0.0, FORCE), point=(0.25, 0.0)),
            Push("left at back edge", (0.0, FORCE), point=(-0.25, 0.0)),
            Push("couple +", (0.0, 0.0), COUPLE), Push("couple -", (0.0, 0.0), -COUPLE),
            Push("forward + couple", (FORCE, 0.0), COUPLE)]
    return tuple(out)


PUSHES: tuple[Push, ...] = _pushes()


@dataclass
class Cell:
    state: str
    push: str
    true_wrench: tuple[float, float, float]  #: at P, robot frame
    seen: dict[str, float]                   #: fraction of the window each component is reported
    gain: dict[str, float | None]
    nrmse: dict[str, float | None]
    must_see: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"state": self.state, "push": self.push, "true_wrench": list(self.true_wrench),
                "seen": self.seen, "gain": self.gain, "nrmse": self.nrmse, "must_see": list(self.must_see)}


class _OpenLoop:
    """A Controller driven along a fixed twist in a fixed mode (Controller.drive)."""

    def __init__(self, controller, mode, twist):
        import forceguide as fg

        self.controller = controller
        self.occupancy_map = None
        self.params = controller.params
        self.mode = {1: fg.Mode.FORWARD, 2: fg.Mode.LATERAL, 3: fg.Mode.ROTATION}[mode]
        self.twist = fg.Twist()
        self.twist.vx, self.twist.vy, self.twist.wz = twist
        self._now = fg.Twist()
        self.time = 0.0

    def set_twist(self, twist) -> None:
        self.twist.vx, self.twist.vy, self.twist.wz = twist

    def step(self, frame, dt):
        # the twist ramps up over RAMP s from the first tick, as MotionAssistance's would
        self.time += dt
        scale = min(1.0, self.time / RAMP)
        self._now.vx, self._now.vy, self._now.wz = (scale * self.twist.vx, scale * self.twist.vy,
                                                    scale * self.twist.wz)
        return self.controller.drive(frame, self.mode, self._now, dt)

    def reset(self):
        self.controller.reset()
        self.time = 0.0


def _simulate(config, state: State, push: Push | None, seed: int, sim=None, duration: float = DURATION,
              twist_after: tuple[float, float, float] | None = None, switch_at: float = math.inf,
              rolling: bool = False):
    import forceguide as fg
    from forceguide.sim import SimLoop
    from forceguide.sim.people import ScriptedPush, Segment

    controller = _OpenLoop(fg.Controller(config), state.mode, state.twist)
    person = None
    if push is not None:
        point = (push.point[0], push.point[1], HANDLE_Z - 0.08)
        person = ScriptedPush([Segment(PUSH_START, duration + 1.0, force=push.force, torque=push.torque,
                                       point=point, rise=0.15)])
    loop = SimLoop(config, sim=sim, person=person, controller=controller, seed=seed, laser=False)
    if twist_after is None and rolling:  # the estimator's rolling forces too, tick by tick
        forces: list[np.ndarray] = []
        log = loop.run(duration, stop=lambda lp: forces.append(np.array(lp.command.estimate.rolling_force)) and False)
        log.meta["rolling_force"] = np.array(forces)
        return log
    if twist_after is None:
        return loop.run(duration)
    first = loop.run(switch_at)
    controller.set_twist(twist_after)
    second = loop.run(duration - switch_at)
    return first, second


def _component_metrics(truth: np.ndarray, est: np.ndarray, seen: np.ndarray, scale: float):
    frac = float(np.mean(seen)) if len(seen) else 0.0
    if not np.any(seen):
        return frac, None, None
    t, e = truth[seen], est[seen]
    rms_truth = float(np.sqrt(np.mean(t ** 2)))
    err = float(np.sqrt(np.mean((e - t) ** 2)) / max(rms_truth, scale))
    gain = float(np.dot(t, e) / np.dot(t, t)) if rms_truth >= scale / 3.0 else None
    return frac, gain, err


def measure_cell(config, state: State, push: Push, seed: int = 0, sim=None) -> Cell:
    log = _simulate(config, state, push, seed, sim)
    window = log.t >= PUSH_START + SETTLE
    truth, est = log.wrench_true[window], log.wrench_est[window]
    observable = log.observable[window]
    seen, gain, err = {}, {}, {}
    for k, name in enumerate(COMPONENTS):
        mask = (observable & (1 << k)) != 0
        seen[name], gain[name], err[name] = _component_metrics(truth[:, k], est[:, k], mask, SCALE[k])
    true_wrench = tuple(float(v) for v in np.mean(truth, axis=0))
    return Cell(state.name, push.name, true_wrench, seen, gain, err, state.must_see)


def fake_wrench(config, seed: int = 0, sim=None) -> dict[str, Any]:
    """No push; Mode 1 straight at 0.3 m/s, then at t = 2 s the target turns at R = 0.5 m: from
    the switch until 1.5 s after the ICR has arrived, the rms of the wrench the controller acts
    on (Command.wrench: the estimate, or the last consistent one while the wheels slew) and of
    the raw estimate."""
    import forceguide as fg
    from forceguide.sim import SimLoop

    controller = _OpenLoop(fg.Controller(config), 1, STRAIGHT.twist)
    loop = SimLoop(config, sim=sim, controller=controller, seed=seed, laser=False)
    rows: list[tuple[float, ...]] = []

    def record(lp) -> bool:
        c = lp.command
        rows.append((lp.t, c.wrench.fx, c.wrench.fy, c.wrench.tz, c.estimate.wrench.fx,
                     c.estimate.wrench.fy, c.estimate.wrench.tz,
                     float((c.status & fg.STATUS_ICR_LIMITED) != 0)))
        return False

    loop.run(2.0)
    controller.set_twist((0.3, 0.0, 0.6))
    loop.run(4.0, stop=record)
    data = np.array(rows)
    limited = np.nonzero(data[:, 7])[0]
    arrival = float(data[limited[-1], 0]) if len(limited) else float(data[0, 0])
    window = data[:, 0] <= arrival + 1.5
    used, raw = data[window, 1:4], data[window, 4:7]
    rms = np.sqrt(np.mean(used ** 2, axis=0))
    return {"icr_change_s": arrival - 2.0, "window_s": float(np.ptp(data[window, 0])),
            "rms": {name: float(rms[k]) for k, name in enumerate(COMPONENTS)},
            "force_rms_n": float(np.sqrt(np.mean(used[:, 0] ** 2 + used[:, 1] ** 2))),
            "peak": {name: float(np.max(np.abs(used[:, k]))) for k, name in enumerate(COMPONENTS)},
            "raw_estimate_force_rms_n": float(np.sqrt(np.mean(raw[:, 0] ** 2 + raw[:, 1] ** 2))),
            "raw_estimate_tz_rms": float(np.sqrt(np.mean(raw[:, 2] ** 2)))}


def _summary(cells: Sequence[Cell], fake: dict[str, Any]) -> dict[str, Any]:
    lo, hi = TARGETS["gain"]
    worst_gain = [(c.state, c.push, n, g) for c in cells for n, g in c.gain.items()
                  if g is not None and not lo <= g <= hi]
    worst_err = [(c.state, c.push, n, e) for c in cells for n, e in c.nrmse.items()
                 if e is not None and e > TARGETS["nrmse"]]
    blind = [(c.state, c.push, n, c.seen[n]) for c in cells for n in c.must_see
             if c.seen[n] < TARGETS["seen_fraction"]]
    per_state: dict[str, dict[str, Any]] = {}
    for c in cells:
        s = per_state.setdefault(c.state, {n: {"seen": [], "nrmse": [], "gain": []} for n in COMPONENTS})
        for n in COMPONENTS:
            s[n]["seen"].append(c.seen[n])
            if c.nrmse[n] is not None:
                s[n]["nrmse"].append(c.nrmse[n])
            if c.gain[n] is not None:
                s[n]["gain"].append(c.gain[n])
    table = {state: {n: {"seen": float(np.mean(v["seen"])),
                         "nrmse_max": max(v["nrmse"]) if v["nrmse"] else None,
                         "gain_min": min(v["gain"]) if v["gain"] else None,
                         "gain_max": max(v["gain"]) if v["gain"] else None}
                     for n, v in comps.items()} for state, comps in per_state.items()}
    return {"cells": len(cells), "per_state": table,
            "out_of_gain": [list(x) for x in worst_gain], "over_nrmse": [list(x) for x in worst_err],
            "not_seen_enough": [list(x) for x in blind],
            "fake_ok": fake["force_rms_n"] <= TARGETS["fake_rms_n"],
            "all_ok": not worst_gain and not worst_err and not blind and fake["force_rms_n"] <= TARGETS["fake_rms_n"]}


def heat_map(cells: Sequence[Cell], path: Path) -> Path:
    """One row per cell, one column per component: the normalised error, grey where the
    component is not reported; the fraction seen printed in each square."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .runs import atomic_path

    err = np.array([[np.nan if c.nrmse[n] is None else c.nrmse[n] for n in COMPONENTS] for c in cells])
    fig, ax = plt.subplots(figsize=(6.0, 0.18 * len(cells) + 1.5))
    cmap = matplotlib.colormaps["RdYlGn_r"].copy()
    cmap.set_bad("0.8")
    image = ax.imshow(np.ma.masked_invalid(err), cmap=cmap, vmin=0.0, vmax=0.3, aspect="auto")
    for r, c in enumerate(cells):
        for k, n in enumerate(COMPONENTS):
            label = "-" if c.nrmse[n] is None else f"{100 * c.nrmse[n]:.0f}%"
            ax.text(k, r, f"{label} ({100 * c.seen[n]:.0f})", ha="center", va="center", fontsize=5)
    ax.set_xticks(range(3), ["fx", "fy", "tz"])
    ax.set_yticks(range(len(cells)), [f"{c.state} | {c.push}" for c in cells], fontsize=5)
    fig.colorbar(image, ax=ax, label="error / max(rms truth, push scale)")
    ax.set_title("Estimator grid: error where reported (grey: unobservable), % of time seen")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format="png")
    plt.close(fig)
    return path


_OPTIONS = ("states", "pushes", "figures", "sim")


def run(out_dir: Path, *, config=None, seed: int = 0, video: Path | None = None,
        progress: bool = False, **options) -> ScenarioResult:
    """Every cell of the grid, the fake wrench of an ICR change, summary.json and grid.png."""
    import forceguide as fg

    check_options(NAME, options, _OPTIONS)
    check_seed(seed)
    if video is not None:
        raise ValueError("estimator-grid has no video: it is many short open-loop runs")
    config = config if config is not None else fg.load_config()
    states = [s for s in STATES if options.get("states") is None or s.name in options["states"]]
    pushes = [p for p in PUSHES if options.get("pushes") is None or p.name in options["pushes"]]
    sim = options.get("sim")
    w0 = time.perf_counter()
    cells = []
    total = len(states) * len(pushes)
    for state in states:
        for push in pushes:
            cells.append(measure_cell(config, state, push, seed, sim))
            if progress:
                import sys

                print(f"\r[{NAME}] {len(cells)}/{total} cells", end="", file=sys.stderr, flush=True)
    if progress:
        import sys

        print(file=sys.stderr)
    fake = fake_wrench(config, seed, sim)
    out = run_dir(out_dir, NAME)
    summary = {"scenario": NAME, "seed": int(seed), "targets": TARGETS, "fake_icr_change": fake,
               **_summary(cells, fake), "grid": [c.as_dict() for c in cells],
               "timing": {"wall_s": time.perf_counter() - w0}}
    files = {"summary": "summary.json"}
    if options.get("figures", True):
        heat_map(cells, out / "grid.png")
        files["figure"] = "grid.png"
    summary["files"] = files
    write_json(out / "summary.json", summary)
    return ScenarioResult(NAME, summary, _text(summary).splitlines(), out)


def _fmt(x, pct=True):
    if x is None:
        return "   -"
    return f"{100 * x:4.0f}%" if pct else f"{x:5.2f}"


def _text(summary: dict[str, Any]) -> str:
    lines = [f"estimator grid: {summary['cells']} cells (open loop; seen = reported observable)",
             f"{'state':18s} " + " ".join(f"{n:>6s} seen  err  gain[min,max]" for n in COMPONENTS)]
    for state, comps in summary["per_state"].items():
        parts = []
        for n in COMPONENTS:
            c = comps[n]
            gains = "  -   -  " if c["gain_min"] is None else f"{c['gain_min']:4.2f} {c['gain_max']:4.2f}"
            parts.append(f"{_fmt(c['seen'])} {_fmt(c['nrmse_max'])} {gains}")
        lines.append(f"{state:18s} " + " | ".join(parts))
    fake = summary["fake_icr_change"]
    lines.append(f"fake wrench during straight -> R = 0.5 m ({fake['icr_change_s']:.2f} s): "
                 f"force rms {fake['force_rms_n']:.2f} N, tz rms {fake['rms']['tz']:.2f} N m")
    lines.append("targets met" if summary["all_ok"] else
                 f"off target: gain {len(summary['out_of_gain'])}, error {len(summary['over_nrmse'])}, "
                 f"not seen {len(summary['not_seen_enough'])}, fake ok {summary['fake_ok']}")
    return "\n".join(lines)
