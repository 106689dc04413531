"""Push test: the wrench estimator against the applied wrench (thesis fig. 4.13), closed loop.

The platform starts at rest in Mode 3 (the Controller's default). A scripted person
(:class:`~forceguide.sim.people.ScriptedPush`) pushes it, and the robot moves freely under the
Controller driven by its own estimate (``wrench_source="estimate"``, as in real use). Every
metric is computed from the logged signals: the estimate ``F'_APP, T'_APP``
(``log.wrench_est``, the estimator's output at every tick -- the Controller may hold its last
quasi-static wrench while a wheel steers fast, which these metrics do not use) against the
applied wrench reduced to P (``log.wrench_true``, the thesis's six-axis sensor).

The default script (:func:`default_script`, 20 s):

====  ===========  =====================================================================
 #    time [s]     push
====  ===========  =====================================================================
 1    0.5 - 2.5    torque step 4 N m at the handle, at rest in Mode 3: rotation in place
 2    3.0 - 6.0    forward step 8 N at the handle: Mode 3 -> Mode 1, drives off
 3    6.5 - 8.5    forward ramp 0 -> 12 N, then let go
 4    9.0 - 9.3    forward impulse, half-sine of 15 N
 5    9.8 - 13.0   forward step 4 N ...
 6    11.0 - 12.5  ... with a torque step of 2.5 N m on top, while moving
 7    13.5 - 15.5  pull forward 6 N at the front-right corner of the chassis (F and T)
 8    16.0 - 18.0  push on the left side of the chassis: 5 N forward, 3 N inward (F, T, lateral)
====  ===========  =====================================================================

then 2 s coasting. Steps and ramps have a 0.15 s raised-cosine onset and release (``rise``): a
hand builds up and lets go of a force over ~0.1-0.2 s; an ideal step also rings the chassis on
its DEA springs (~15 Hz), which is not what the thesis's users did. ``rise=0`` gives ideal
edges (measured: the forward delay then reads 12-17 ms per edge, the filter's 6 ms plus the
mechanical response).

Evaluation windows (all contiguous, from the log; see ``summary["windows"]``):

* ``all``: from the first push to the end of the run -- reported, not held to the bounds;
* ``mode3``: from the first push to the switch to Mode 1. The wheels are tangent to the circle
  through the axes: a torque is fully sensed, a forward push only partly (about a third in this
  simulator: the rest is carried by tyre friction) -- enough for the mode FSM, which needs only
  the direction (docs/physics.md);
* ``reorientation``: from the switch to Mode 1 until every wheel is within ``align_tol`` of its
  set point: the wheels turn under the person's load (and the motion starts at 20 deg), which
  the estimator's statics do not model;
* ``mode1``: from then to the end (cut at the next mode change, if any): the wheels parallel and
  rolling, the condition of the thesis's fig. 4.13. **The bounds are evaluated here**: forward
  force delay <= 10 ms (the thesis's measured delay) and NRMSE <= 15 %.

The run ends ``tail`` (2 s) after the last push, while the platform still coasts. A longer tail
lets it come to rest, and it stays there (``tests/test_push_test.py``: after ``script="forward"``
with a 12 s tail, under 5 mm and 0.02 m/s from the first standstill on, back to Mode 3 once).
Before the core removed the offset wheels' steering-coupled spin from eq. 4.3's acceleration,
the re-steering at that standstill read as a push and the platform set off again by itself.
While the wheels stop and reconfigure, the raw estimate (``log.wrench_est``) still swings -- up
to ~35 N for ~0.1 s as the platform stops -- flagged as steering and not used by the Controller;
``summary["no_push"]`` shows it: the largest estimate while nobody pushes.

The lateral force fy is reported for every window: in Mode 1 it is not observable (the axles
are parallel to y: a lateral push passes through the steering axes and is carried by tyre
friction), so its NRMSE is ~1 and its correlation ~0 by physics, not by a defect. In Mode 1 the
torque is sensed only in part too (about half here: the lateral friction of the wheels carries
the rest): its ``gain`` (least-squares slope of the estimate on the truth) says by how much.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..sim.people import ScriptedPush, Segment
from .push_test_analysis import (ALIGN_TOL_DEG, BOUNDS, MAX_LAG, _segment_dict, analyse,  # noqa: F401
                                 component_metrics)
from .runs import (ScenarioResult, bag_target, check_options, check_seed, run_dir, write_bag,
                   write_json, write_log)

__all__ = ["NAME", "BOUNDS", "RISE", "default_script", "forward_script", "SCRIPTS", "simulate",
           "analyse", "component_metrics", "run"]

NAME = "push-test"
RISE = 0.15             #: [s] onset and release of a scripted step (a hand's)
TAIL = 2.0              #: [s] simulated after the script's last push

_CORNER_FR = (0.25, -0.25, 0.15)  # front-right corner of the chassis, 0.15 m above P (mid-side)
_SIDE_L = (0.0, 0.25, 0.15)       # middle of the left side


def default_script(rise: float = RISE) -> list[tuple[str, Segment]]:
    """The default push sequence: (label, Segment) pairs (see the module docstring)."""
    return [
        ("torque step at rest (Mode 3)", Segment(0.5, 2.5, torque=4.0, rise=rise)),
        ("forward step 8 N", Segment(3.0, 6.0, force=(8.0, 0.0), rise=rise)),
        ("forward ramp to 12 N", Segment(6.5, 8.5, force=(12.0, 0.0), shape="ramp", rise=rise)),
        ("forward impulse 15 N", Segment(9.0, 9.3, force=(15.0, 0.0), shape="impulse")),
        ("forward step 4 N", Segment(9.8, 13.0, force=(4.0, 0.0), rise=rise)),
        ("torque step 2.5 N m while moving", Segment(11.0, 12.5, torque=2.5, rise=rise)),
        ("pull at the front-right corner", Segment(13.5, 15.5, force=(6.0, 0.0), point=_CORNER_FR,
                                                   rise=rise)),
        ("push on the left side", Segment(16.0, 18.0, force=(5.0, -3.0), point=_SIDE_L, rise=rise)),
    ]


def forward_script(rise: float = RISE) -> list[tuple[str, Segment]]:
    """A single 10 N push ahead at the handle, from rest, 0.5 s to 4 s."""
    return [("forward step 10 N from rest", Segment(0.5, 4.0, force=(10.0, 0.0), rise=rise))]


SCRIPTS = {"default": default_script, "forward": forward_script}

_OPTIONS = ("script", "rise", "tail", "duration", "laser", "figures", "align_tol_deg", "bag")


# ------------------------------------------------------------------------------ options


def _number(name: str, value: Any, *, minimum: float = 0.0, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"push-test option {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value < minimum or (strict and value <= minimum):
        op = ">" if strict else ">="
        raise ValueError(f"push-test option {name} must be a finite number {op} {minimum:g}, "
                         f"got {value!r}")
    return value


def _script(script: Any, rise: float) -> tuple[str, list[tuple[str, Segment]]]:
    """(name, [(label, Segment)]) from a script name or a sequence of Segments/(label, Segment)."""
    if isinstance(script, str):
        if script not in SCRIPTS:
            raise ValueError(f"push-test option script must be one of {sorted(SCRIPTS)} or a list "
                             f"of Segment, got {script!r}")
        return script, SCRIPTS[script](rise)
    if not isinstance(script, Sequence) or not script:
        raise ValueError(f"push-test option script must be a name or a non-empty list of "
                         f"Segment, got {script!r}")
    out = []
    for k, item in enumerate(script):
        label, seg = item if isinstance(item, tuple) and len(item) == 2 else (f"segment {k}", item)
        if not isinstance(seg, Segment):
            raise ValueError(f"push-test script item {k} is not a Segment: {item!r}")
        out.append((str(label), seg))
    return "custom", out


def _config(config: Any):
    """(config object, its source for the summary)."""
    import forceguide as fg

    if config is None:
        return fg.load_config(), "defaults (table 4.2 + chosen values)"
    if isinstance(config, (str, Path)):
        return fg.load_config(config), str(config)
    path = getattr(config, "path", None)
    return config, str(path) if path else f"{type(config).__name__} object (defaults unless changed)"


# ---------------------------------------------------------------------------- simulation


class _Progress:
    """The loop's stop callback: never stops, prints the simulated time every 2 s."""

    def __init__(self, label: str, duration: float):
        self.label, self.duration, self.next = label, duration, 2.0

    def __call__(self, loop) -> bool:
        if loop.t >= self.next:
            self.next += 2.0
            print(f"[{self.label}] t = {loop.t:5.1f} / {self.duration:.1f} s", file=sys.stderr, flush=True)
        return False


def simulate(*, config: Any = None, seed: int = 0, script: Any = "default", rise: float = RISE,
             tail: float = TAIL, duration: float | None = None, laser: bool = False,
             progress: bool = False, keep_scans: bool = False):
    """Run the push script in closed loop; returns (log, script name, [(label, Segment)],
    config source, loop). ``keep_scans``: keep the laser's scans in the log (for a bag)."""
    from ..sim.loop import SimLoop

    rise = _number("rise", rise)
    tail = _number("tail", tail)
    name, labelled = _script(script, rise)
    segments = [seg for _, seg in labelled]
    person = ScriptedPush(segments)
    if duration is None:
        duration = person.duration + tail
    duration = _number("duration", duration, strict=True)
    cfg, source = _config(config)
    loop = SimLoop(cfg, person=person, laser=bool(laser), seed=int(seed), wrench_source="estimate",
                   keep_scans=bool(keep_scans))
    log = loop.run(duration, stop=_Progress(f"{NAME} seed={seed}", duration) if progress else None)
    return log, name, labelled, source, loop


# ----------------------------------------------------------------------------------- run


def run(out_dir: Path, *, config=None, seed: int = 0, video: Path | None = None,
        progress: bool = False, **options) -> ScenarioResult:
    """The push test: writes summary.json, timeseries.npz/.csv, push_wrench.png (fig. 4.13:
    F'_APP x, F'_APP y, T'_APP against the applied wrench) and push_velocity.png (fig. 4.14:
    F'_APP with V_x, T'_APP with V_theta) into ``out_dir``; returns a ScenarioResult.

    ``options``: ``script`` ("default", "forward" or a list of Segment / (label, Segment)),
    ``rise`` [s] (0.15: onset/release of the scripted steps), ``tail`` [s] (2: simulated after
    the last push), ``duration`` [s] (instead of script + tail), ``laser`` (False: no scan is
    needed without obstacles), ``figures`` (True), ``align_tol_deg`` (1), ``bag`` (a new folder:
    the run as a rosbag2 bag, see forceguide.bag). A bad value raises ValueError naming the
    option. Deterministic under ``seed`` except ``summary["timing"]``."""
    check_options("push-test", options, _OPTIONS)
    check_seed(seed)
    align_tol = _number("align_tol_deg", options.get("align_tol_deg", ALIGN_TOL_DEG), strict=True)
    figures = options.get("figures", True)
    bag = bag_target(options.get("bag"))
    w0 = time.perf_counter()
    log, script_name, labelled, source, loop = simulate(
        config=config, seed=seed, script=options.get("script", "default"),
        rise=options.get("rise", RISE), tail=options.get("tail", TAIL),
        duration=options.get("duration"), laser=options.get("laser", False), progress=progress,
        keep_scans=bag is not None)
    w1 = time.perf_counter()
    result = analyse(log, labelled, align_tol_deg=align_tol)
    out = run_dir(out_dir, NAME)
    files: dict[str, Any] = {"summary": "summary.json", "timeseries": ["timeseries.npz", "timeseries.csv"]}
    write_log(out, log)
    if figures:
        _figures(out, log, result, title=f"push test ({script_name} script, seed {seed})")
        files["figures"] = ["push_wrench.png", "push_velocity.png"]
    if bag is not None:
        files["bag"] = write_bag(bag, log, loop.config, scenario=NAME, seed=seed, options={
            "script": script_name, "rise": options.get("rise", RISE), "tail": options.get("tail", TAIL),
            "duration": options.get("duration"), "laser": bool(options.get("laser", False))})
    w2 = time.perf_counter()
    meta = log.meta
    summary: dict[str, Any] = {
        "scenario": NAME,
        "seed": int(seed),
        "config_source": source,
        "script": {"name": script_name, "rise_s": float(options.get("rise", RISE)),
                   "segments": [{"label": label, **_segment_dict(seg)} for label, seg in labelled]},
        "duration_s": float(meta["sim_time"]),
        "wrench_source": meta["wrench_source"],
        **result,
        "notes": [
            "bounds (forward force delay <= 10 ms, NRMSE <= 15 %) are evaluated in the mode1 "
            "window; the other windows are reported for what they show (window_definitions)",
            "fy in Mode 1 is not observable (axles parallel to y): its NRMSE ~1 is physics",
            "tz in Mode 1 is sensed in part (gain ~0.5 here): tyre friction carries the rest",
            "delay_s: lag of the cross-correlation peak of the mean-removed signals within "
            f"+-{MAX_LAG:g} s (positive: the estimate is late); None where it cannot be "
            "measured (delay_note)",
            "no_push: the largest estimate while nobody pushes after the first push (release "
            "transients while the platform brakes); with a long tail it also shows the "
            "platform failing to stay at rest (module docstring)",
        ],
        "sim": {
            "physics_timestep": meta["physics_timestep"],
            "control_rate_hz": 1.0 / meta["dt"],
            "substeps": meta["substeps"],
            "laser_rate_hz": meta["laser_rate_hz"],
            "torque_noise_std": loop.platform.sim.torque_noise_std,
            "estimator_delay_note": "2nd-order Chebyshev at 0.05 x Nyquist, 1 kHz: 6 samples",
        },
        "files": files,
        # the only block that differs between two runs of the same seed
        "timing": {"wall_time_s": meta["wall_time"], "real_time_factor": meta["real_time_factor"],
                   "total_wall_time_s": w2 - w0, "analysis_and_output_s": w2 - w1},
    }
    if video is not None:
        summary["files"]["video"] = _video(log, out, video, summary)
    write_json(out / "summary.json", summary)
    return ScenarioResult(NAME, summary, _lines(summary, out), out)


def _video(log, out: Path, video: Path, summary: dict[str, Any]) -> str | None:
    try:
        from .video import render_for_run
    except ImportError as exc:
        summary["notes"].append(f"video not written: {exc}")
        return None
    video, summary["timing"]["video_render_s"] = render_for_run(
        log, out, video, obstacles=(), reference_path=None, title="push test")
    return str(video)


def _figures(out: Path, log, result: dict[str, Any], title: str) -> None:
    from .figures import Series, plot_wrench_tracking, plot_wrench_velocity

    series = Series.from_log(log, "")
    m1 = result["windows"]["mode1"]
    window = None if m1 is None else (m1["start"], m1["stop"])
    plot_wrench_tracking(out / "push_wrench.png", [series], components=("fx", "fy", "tz"),
                         title=f"{title}\nbackground: mode (blue 1, grey 3); dashed: mode1 window",
                         window=window)
    plot_wrench_velocity(out / "push_velocity.png", [series], title=title)


def _fmt(m: dict[str, Any] | None, comp: str) -> str:
    if m is None or comp not in m or m[comp].get("nrmse") is None:
        return f"{comp}: n/a"
    c = m[comp]

    def value(key: str, fmt: str, scale: float = 1.0, unit: str = "") -> str:
        return "n/a" if c.get(key) is None else format(scale * c[key], fmt) + unit

    return (f"{comp}: nrmse {value('nrmse', '.1f', 100, ' %')}, corr {value('correlation', '.3f')}, "
            f"delay {value('delay_s', '.0f', 1000, ' ms')}, gain {value('gain', '.2f')}")


def _lines(summary: dict[str, Any], out: Path) -> list[str]:
    w = summary["windows"]
    b = summary["bounds"]
    lines = [f"push test ({summary['script']['name']}, seed {summary['seed']}): "
             f"{summary['duration_s']:.1f} s simulated at "
             f"{summary['timing']['real_time_factor']:.1f}x real time"]
    if w["mode1"] is not None:
        lines.append(f"mode1 window {w['mode1']['start']:.2f}-{w['mode1']['stop']:.2f} s: "
                     + "; ".join(_fmt(w["mode1"], c) for c in ("fx", "tz", "fy")))
    if w["all"] is not None:
        lines.append("all samples after the first push: " + "; ".join(_fmt(w["all"], c) for c in ("fx", "tz")))
    if w["mode3"] is not None and w["mode3"]["tz"].get("nrmse") is not None:
        lines.append("mode3 window (rotation in place): " + _fmt(w["mode3"], "tz"))
    if b.get("met") is not None:
        lines.append(f"bounds (fx delay <= {1000 * b['fx_delay_s_max']:.0f} ms, nrmse <= "
                     f"{100 * b['fx_nrmse_max']:.0f} %): {'met' if b['met'] else 'NOT met'}")
    targets = summary.get("targets", {})
    parts = [f"{key} {t['value']:.3g} <= {t['max']:g}: {'met' if t['met'] else 'NOT met'}"
             for key, t in targets.items() if t["met"] is not None]
    if parts:
        lines.append("issue 11 targets: " + "; ".join(parts))
    lines.append(f"wrote {out}")
    return lines
