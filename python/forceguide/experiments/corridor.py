"""The obstacle corridor of the shared-control trials (thesis section 4.6.2, figs 4.16-4.19).

A blindfolded person pushes AZIMUT-3 straight ahead through a corridor 2.64 m wide and 3.68 m
long in which three obstacles stand at three of six possible positions. The thesis gives the
corridor's size only; everything else here is chosen:

Geometry (world frame, metres; the corridor runs along +x):

* the corridor's entrance is at x = 0 and its far end at x = 3.68 (``CORRIDOR_LENGTH``); its
  side walls (:func:`~forceguide.sim.model.corridor_walls`, 0.1 m thick, 1 m tall) have their
  inner faces at y = +-1.32 (``CORRIDOR_WIDTH`` / 2) and span the corridor's length only;
* the six obstacle positions form two rows along the corridor, x in ``ROWS`` = (1.2, 2.5), by
  three lanes across it, y in ``LANES`` = (-0.8, 0.0, +0.8); position index
  ``p = 3 * row + lane``::

        p:  0 (1.2, -0.8)   1 (1.2, 0.0)   2 (1.2, +0.8)
            3 (2.5, -0.8)   4 (2.5, 0.0)   5 (2.5, +0.8)

* each obstacle is an axis-aligned box ``OBSTACLE_SIZE`` = 0.4 x 0.4 x 0.5 m (taller than the
  laser's 0.30 m plane, so the scanner sees it);
* layout K = 0..19 is the K-th element of ``itertools.combinations(range(6), 3)``:
  K = 0 -> (0, 1, 2), 1 -> (0, 1, 3), ..., 19 -> (3, 4, 5) (:func:`layout_positions`).
  ``layout=None`` draws K from the seed: ``numpy.random.default_rng(seed).integers(20)``;
* the robot starts at rest at ``START_POSE`` = (-0.6, 0, 0): centred, facing +x, its front
  wheels 0.28 m before the entrance, in Mode 3 (the Controller's start-up mode; the thesis's
  platform "goes into Mode 1 once the user starts pushing forward").

What that geometry implies. The robot is 0.574 m wide over its wheels in Mode 1 (wheel centres
at y = +-0.267, 4 cm wide; :func:`robot_width`), its chassis 0.50 m. Between a centre-lane and
a side-lane obstacle of one row there are 0.40 m, between a side-lane obstacle and the wall
0.32 m: neither gap lets the robot through, so a row holding all three obstacles (layouts 0 and
19) blocks the corridor for any controller (``passable`` = False in the summary: every row must
leave a free interval wider than the robot; a necessary condition only). A robot pushed
straight along the centre line hits any centre-lane obstacle (0.40 m wide: the chassis's front
face meets it, the wheels pass either side of it) and clears the side-lane ones by 0.31 m, so
the layouts with both centre positions free (K = 4, 6, 8, 17) are the ones a straight push gets
through.

Outcome (first one that happens):

* ``"collided"``: a MuJoCo contact between any robot geom (chassis, handle pole, wheel
  cylinders) and an obstacle or a wall (``Platform.in_collision``, checked after every control
  tick, i.e. every physics step at the default 1 ms -- never a map); the run stops there and
  ``collision`` records which robot geom touched which obstacle, when, where and how deep;
* ``"reached_end"``: P crosses x = 3.68, the corridor's far end;
* ``"stopped"``: the pusher gave up after being held still (``BlindfoldedParams.give_up_after``,
  ``stop_reason`` "gave_up"), or ``time_limit`` (default 40 s of simulated time: a straight push
  needs about 10 s) passed (``stop_reason`` "time_limit").

Minimum clearance: the smallest signed robot-obstacle distance (``mj_geomDistance`` between every
robot collision geom and every obstacle geom), sampled at ``clearance_rate_hz`` (default 100 Hz,
0.5 cm of travel at 0.5 m/s) and at the outcome; reported separately for the three obstacles
(``min_clearance``), the walls (``min_clearance_walls``) and both (``min_clearance_any``).

Shared control. The local planner (the thesis's DWA and the shared-control arbitration) is not
built yet. ``shared_control=True`` asks for it: the planner comes from the ``planner`` option or
from :func:`default_planner` (which returns None until the shared-control issue fills it in);
with none available the run goes on without avoidance and the summary records
``"shared_control": "unavailable"`` -- so every run today is the ablation (``"off"`` when asked
for explicitly with ``shared_control=False``). A planner is any object with

* ``on_scan(t, ranges, loop)``: called at every laser scan (10 Hz) -- it is the SimLoop's
  ``on_scan``;
* optionally ``reset(loop)`` (called once per run, after the loop is built), ``name``
  (recorded), and ``controller`` (used instead of ``forceguide.Controller(config)`` if not None,
  its ``reset()`` called before each run: e.g. a core controller with the shared-control stage
  enabled, fed the scans by ``on_scan`` through ``loop.controller``, or a wrapper that blends the
  planner's twist with the user's).

Randomness: one seed drives the SimLoop's streams (torque noise, laser noise, the pusher's force
and yaw torque) and, when ``layout`` is None, the layout; same seed and layout -> same run.
"""
from __future__ import annotations

import csv
import itertools
import math
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .runs import ScenarioResult, atomic_path, bag_target, run_dir, write_bag, write_json, write_log

__all__ = [
    "CORRIDOR_WIDTH", "CORRIDOR_LENGTH", "ROWS", "LANES", "OBSTACLE_SIZE", "START_POSE",
    "N_LAYOUTS", "LAYOUTS", "OUTCOMES", "CorridorLayout", "layout_positions", "layout_for_seed",
    "default_planner", "simulate", "run", "run_all",
]

NAME = "corridor"
CORRIDOR_WIDTH = 2.64    #: [m] thesis 4.6.2
CORRIDOR_LENGTH = 3.68   #: [m] thesis 4.6.2
ENTRANCE_X = 0.0         #: [m] world x of the corridor's entrance
ROWS = (1.2, 2.5)        #: [m] x of the two obstacle rows (chosen)
LANES = (-0.8, 0.0, 0.8)  #: [m] y of the three lanes (chosen)
OBSTACLE_SIZE = (0.4, 0.4, 0.5)  #: [m] each obstacle box: length, width, height (chosen)
WALL_THICKNESS = 0.1     #: [m]
WALL_HEIGHT = 1.0        #: [m]
START_POSE = (-0.6, 0.0, 0.0)    #: [m, m, rad] P at rest, facing +x (chosen)
TIME_LIMIT = 40.0        #: [s] of simulated time without reaching the end -> "stopped"
CLEARANCE_RATE_HZ = 100.0
N_POSITIONS = len(ROWS) * len(LANES)
#: every layout: the obstacle positions (indices 0..5) in itertools.combinations order
LAYOUTS: tuple[tuple[int, int, int], ...] = tuple(itertools.combinations(range(N_POSITIONS), 3))
N_LAYOUTS = len(LAYOUTS)  # 20
OUTCOMES = ("reached_end", "stopped", "collided")


def position(p: int) -> tuple[float, float]:
    """World (x, y) of obstacle position p = 3 * row + lane [m]."""
    if not 0 <= p < N_POSITIONS:
        raise ValueError(f"obstacle position must be in 0..{N_POSITIONS - 1}, got {p}")
    return (ENTRANCE_X + ROWS[p // len(LANES)], LANES[p % len(LANES)])


def layout_positions(layout: int) -> tuple[int, int, int]:
    """The three obstacle positions of layout K (itertools.combinations(range(6), 3) order)."""
    if isinstance(layout, bool) or not isinstance(layout, (int, np.integer)):
        raise ValueError(f"layout must be an integer in 0..{N_LAYOUTS - 1} (or None: drawn from "
                         f"the seed), got {layout!r}")
    if not 0 <= int(layout) < N_LAYOUTS:
        raise ValueError(f"layout must be in 0..{N_LAYOUTS - 1} (the C(6,3) = {N_LAYOUTS} "
                         f"combinations of 3 of the 6 obstacle positions), got {layout}")
    return LAYOUTS[int(layout)]


def layout_for_seed(seed: int) -> int:
    """The layout a seed draws when none is given: ``default_rng(seed).integers(20)``."""
    return int(np.random.default_rng(seed).integers(0, N_LAYOUTS))


@dataclass(frozen=True)
class CorridorLayout:
    """One corridor: the walls and the three obstacles of layout ``index``."""

    index: int
    positions: tuple[int, int, int]
    width: float = CORRIDOR_WIDTH
    length: float = CORRIDOR_LENGTH
    entrance_x: float = ENTRANCE_X
    obstacle_size: tuple[float, float, float] = OBSTACLE_SIZE

    @classmethod
    def of(cls, layout: int, **kw: Any) -> "CorridorLayout":
        return cls(int(layout), layout_positions(layout), **kw)

    @property
    def end_x(self) -> float:
        return self.entrance_x + self.length

    def obstacle_boxes(self):
        from forceguide.sim import BoxObstacle

        return [BoxObstacle(position(p), self.obstacle_size, name=f"obstacle_p{p}")
                for p in self.positions]

    def walls(self):
        from forceguide.sim import corridor_walls

        return corridor_walls(self.length, self.width, start_x=self.entrance_x,
                              thickness=WALL_THICKNESS, height=WALL_HEIGHT)

    def obstacles(self):
        """Everything placed in the MuJoCo model: the three boxes, then the two walls."""
        return self.obstacle_boxes() + self.walls()

    def passable(self, robot_width: float) -> bool:
        """Necessary condition for getting through: every row leaves a free interval across the
        corridor wider than the robot (the rows are 0.9 m apart, free between them)."""
        half = self.width / 2
        for row in range(len(ROWS)):
            ys = sorted(LANES[p % len(LANES)] for p in self.positions if p // len(LANES) == row)
            edges = [-half] + [e for y in ys for e in (y - self.obstacle_size[1] / 2,
                                                       y + self.obstacle_size[1] / 2)] + [half]
            gaps = [edges[i + 1] - edges[i] for i in range(0, len(edges), 2)]
            if max(gaps) <= robot_width:
                return False
        return True

    def describe(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "positions": list(self.positions),
            "obstacles": [{"name": b.name, "position_index": p, "center": list(b.center),
                           "size": list(b.size)}
                          for p, b in zip(self.positions, self.obstacle_boxes())],
            "walls": [{"name": w.name, "center": list(w.center), "size": list(w.size)}
                      for w in self.walls()],
            "corridor": {"width": self.width, "length": self.length,
                         "entrance_x": self.entrance_x, "end_x": self.end_x,
                         "rows_x": [self.entrance_x + r for r in ROWS], "lanes_y": list(LANES),
                         "obstacle_size": list(self.obstacle_size)},
        }


# --------------------------------------------------------------------------------- planner


class CoreSharedControl:
    """The core's shared control in the loop: a Controller with ``shared_control.enabled`` (its
    OccupancyMap, LocalPlanner and arbitration), fed every laser scan. Nothing is re-implemented
    here: the scan goes to ``Controller.update_scan`` as a ROS node would pass a LaserScan."""

    name = "forceguide.SharedControl (OccupancyMap + LocalPlanner DWA)"

    def __init__(self, config: Any = None):
        import forceguide as fg

        params = (config or fg.load_config()).to_params()
        shared = params.shared_control
        shared.enabled = True
        params.shared_control = shared
        self.controller = fg.Controller(params)

    def on_scan(self, t: float, ranges, loop) -> None:
        laser = loop.laser
        self.controller.update_scan(ranges, laser.angle_min, laser.angle_max, laser.angle_increment)


def default_planner(config: Any = None):
    """The shared-control planner used when ``shared_control=True`` and no ``planner`` option
    is given: the core's (see :class:`CoreSharedControl`)."""
    return CoreSharedControl(config)


# ------------------------------------------------------------------------------ the monitor


class _Monitor:
    """The loop's ``stop`` callback: collision (every tick), end line, give-up, clearance."""

    def __init__(self, loop, layout: CorridorLayout, pusher, clearance_every: int,
                 progress: bool, label: str):
        import mujoco

        self._mj = mujoco
        self.loop, self.pusher = loop, pusher
        self.platform = p = loop.platform
        self.end_x = layout.end_x
        names = [p.model.geom(int(g)).name for g in p.obstacle_geoms]
        self.obstacle_ids = [int(g) for g, n in zip(p.obstacle_geoms, names) if not n.startswith("wall")]
        self.wall_ids = [int(g) for g, n in zip(p.obstacle_geoms, names) if n.startswith("wall")]
        self.robot_ids = [int(g) for g in p.robot_geoms]
        self._qpos = p.data.qpos
        self.every = max(1, int(clearance_every))
        self.count = 0
        self.outcome: str | None = None
        self.stop_reason: str | None = None
        self.t_outcome: float | None = None
        self.collision: dict[str, Any] | None = None
        self.min_obstacle = (math.inf, None)  # (distance, time)
        self.min_wall = (math.inf, None)
        self.progress, self.label = progress, label
        self._next_report = 0.0
        self.sample()

    def _distance(self, geoms: Sequence[int]) -> float:
        distance, m, d = self._mj.mj_geomDistance, self.platform.model, self.platform.data
        best = 10.0
        for a in self.robot_ids:
            for b in geoms:
                x = distance(m, d, a, b, best, None)
                if x < best:  # min(best, x)
                    best = x
        return best

    def sample(self) -> None:
        t = self.platform.time
        if self.obstacle_ids:
            dist = self._distance(self.obstacle_ids)
            if dist < self.min_obstacle[0]:
                self.min_obstacle = (dist, t)
        if self.wall_ids:
            dist = self._distance(self.wall_ids)
            if dist < self.min_wall[0]:
                self.min_wall = (dist, t)

    def __call__(self, loop) -> bool:
        p = self.platform
        self.count += 1
        # the loop has just called p.in_collision() on this state (SimLoop.collision)
        if loop.collision:
            # The contacts of the step just taken: detected at the state of tick time loop.t.
            self.sample()
            contacts = p.obstacle_contacts()
            x, y, yaw = p.pose().tolist()
            self.outcome, self.t_outcome = "collided", loop.t
            self.collision = {
                "time": loop.t,
                "pose": [x, y, yaw],
                "contacts": [{"robot_geom": c.robot_geom, "obstacle_geom": c.obstacle_geom,
                              "kind": "wall" if c.obstacle_geom.startswith("wall") else "obstacle",
                              "distance": c.distance, "position": list(c.position)}
                             for c in contacts],
            }
            return True
        if self.count % self.every == 0:
            self.sample()
        t_now = loop.t + loop.dt
        if self._qpos.item(0) >= self.end_x:
            self.sample()
            self.outcome, self.t_outcome = "reached_end", t_now
            return True
        if self.pusher.gave_up_at is not None:
            self.sample()
            self.outcome, self.stop_reason, self.t_outcome = "stopped", "gave_up", self.pusher.gave_up_at
            return True
        if self.progress and t_now >= self._next_report:
            self._next_report += 2.0
            x, y, _ = p.pose().tolist()
            print(f"[{self.label}] t = {t_now:5.1f} s  x = {x:5.2f} m  y = {y:+5.2f} m",
                  file=sys.stderr, flush=True)
        return False


# ---------------------------------------------------------------------------------- one run


_OPTIONS = {
    "time_limit": TIME_LIMIT,          # [s] simulated
    "start_pose": START_POSE,          # (x, y, yaw) of P at rest
    "pusher": None,                    # BlindfoldedParams, a dict of its fields, or None
    "planner": None,                   # see the module docstring
    "clearance_rate_hz": CLEARANCE_RATE_HZ,
    "laser": True,                     # cast the 10 Hz scan (the planner needs it)
    "sim": None,                       # SimParams
    "wrench_source": "estimate",       # or "truth" (the six-axis sensor)
    "figure": True,                    # write corridor.png
    "keep_scans": False,               # keep every scan in the log (timeseries.npz)
    "bag": None,                       # run(): also write the run as a rosbag2 bag (a new folder)
}


def _options(options: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise TypeError(f"unknown corridor option(s) {unknown}; valid: {sorted(_OPTIONS)}")
    out = dict(_OPTIONS)
    out.update(options)
    if not (isinstance(out["time_limit"], (int, float)) and out["time_limit"] > 0):
        raise ValueError(f"time_limit must be a positive number of seconds, got {out['time_limit']!r}")
    if not out["clearance_rate_hz"] > 0:
        raise ValueError(f"clearance_rate_hz must be > 0, got {out['clearance_rate_hz']!r}")
    return out


def _pusher_params(value):
    from forceguide.sim.people import BlindfoldedParams

    if value is None:
        return BlindfoldedParams()
    if isinstance(value, BlindfoldedParams):
        return value
    if isinstance(value, dict):
        return replace(BlindfoldedParams(), **value)
    raise TypeError(f"pusher must be BlindfoldedParams, a dict of its fields or None, got {value!r}")


@dataclass
class Simulation:
    """What :func:`simulate` returns: the summary (JSON-ready), the log, the layout and the
    platform spec (for pictures)."""

    summary: dict[str, Any]
    log: Any
    layout: CorridorLayout
    spec: Any = None
    extra: dict[str, Any] = field(default_factory=dict)


def robot_width(spec) -> float:
    """Width of the robot over its wheels with the wheels along x (Mode 1) [m]."""
    s = spec.sim
    wheel_out = max(abs(w.axis[1] + w.arm_side * w.arm) + s.wheel_width / 2 for w in spec.wheels)
    return 2.0 * max(s.chassis_half_y, wheel_out)


def simulate(*, config=None, seed: int = 0, layout: int | None = None,
             shared_control: bool = True, progress: bool = False, **options) -> Simulation:
    """Run one corridor trial without writing anything (see :func:`run`)."""
    import forceguide as fg
    from forceguide.sim import SimLoop, SimParams
    from forceguide.sim.people import BlindfoldedPusher

    opts = _options(options)
    if layout is None:
        layout = layout_for_seed(seed)
        layout_source = "seed"
    else:
        layout_source = "given"
    corridor = CorridorLayout.of(layout)
    if config is None:
        config = fg.load_config()
    planner = None
    if shared_control:
        planner = opts["planner"] if opts["planner"] is not None else default_planner(config)
        sc_state = "on" if planner is not None else "unavailable"
    else:
        sc_state = "off"
    pusher_params = _pusher_params(opts["pusher"])
    pusher = BlindfoldedPusher(pusher_params)
    sim = opts["sim"] or SimParams()
    controller = getattr(planner, "controller", None) if planner is not None else None
    if controller is not None and hasattr(controller, "reset"):
        controller.reset()  # a planner's controller is reused from run to run
    loop = SimLoop(config, sim=sim, obstacles=corridor.obstacles(), person=pusher,
                   controller=controller, seed=seed, pose=tuple(opts["start_pose"]),
                   laser=bool(opts["laser"]) or planner is not None,
                   keep_scans=bool(opts["keep_scans"]),
                   on_scan=None if planner is None else planner.on_scan,
                   wrench_source=opts["wrench_source"])
    if planner is not None and hasattr(planner, "reset"):
        planner.reset(loop)
    every = max(1, int(round(1.0 / (opts["clearance_rate_hz"] * loop.dt))))
    monitor = _Monitor(loop, corridor, pusher, every, progress, f"{NAME} K={corridor.index} seed={seed}")
    wall0 = time.perf_counter()
    log = loop.run(float(opts["time_limit"]), stop=monitor)
    wall = time.perf_counter() - wall0
    if monitor.outcome is None:
        monitor.sample()
        monitor.outcome, monitor.stop_reason = "stopped", "time_limit"
        monitor.t_outcome = float(opts["time_limit"])

    spec = loop.platform.spec
    width = robot_width(spec)
    pose = log.pose
    step = np.hypot(np.diff(pose[:, 0]), np.diff(pose[:, 1]))
    mode1 = np.flatnonzero(log.mode == 1)
    sim_time = float(log.meta["sim_time"])
    min_any = min(monitor.min_obstacle[0], monitor.min_wall[0])
    meta = dict(log.meta)
    meta.update({
        "wall_time": wall, "sim_time": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 else math.inf,
        "physics_timestep": loop.platform.timestep,
        "control_rate_hz": 1.0 / loop.dt,
        "clearance_rate_hz": 1.0 / (every * loop.dt),
        "time_limit": float(opts["time_limit"]),
        "contacts_checked": "every control tick (Platform.in_collision)",
    })
    summary: dict[str, Any] = {
        "scenario": NAME,
        "seed": int(seed),
        "layout": corridor.index,
        "layout_source": layout_source,
        **{k: v for k, v in corridor.describe().items() if k != "index"},
        "passable": corridor.passable(width),
        "robot_width": width,
        "start_pose": list(opts["start_pose"]),
        "config_path": None if getattr(config, "path", None) is None else str(config.path),
        "shared_control": sc_state,
        "planner": None if planner is None else getattr(planner, "name", type(planner).__name__),
        "outcome": monitor.outcome,
        "stop_reason": monitor.stop_reason,
        "time": monitor.t_outcome,
        "min_clearance": monitor.min_obstacle[0],
        "min_clearance_time": monitor.min_obstacle[1],
        "min_clearance_walls": monitor.min_wall[0],
        "min_clearance_walls_time": monitor.min_wall[1],
        "min_clearance_any": min_any,
        "collision": monitor.collision,
        "final_pose": loop.platform.pose().tolist(),  # after the last step (the log's last
        # row is the state before it)
        "distance_travelled": float(step.sum()),
        "mean_speed": float(step.sum() / sim_time) if sim_time > 0 else 0.0,
        "max_abs_y": float(np.max(np.abs(pose[:, 1]))) if len(pose) else 0.0,
        "mode1_time": float(log.t[mode1[0]]) if mode1.size else None,
        "pusher": {"force": pusher.force, "gave_up_at": pusher.gave_up_at,
                   "params": asdict(pusher_params)},
        "sim": meta,
    }
    return Simulation(summary, log, corridor, spec)


def _line(summary: dict[str, Any]) -> str:
    s = summary
    text = (f"corridor layout {s['layout']:2d} {tuple(s['positions'])} seed {s['seed']}: "
            f"{s['outcome']}")
    if s["outcome"] == "collided" and s["collision"]["contacts"]:
        c = s["collision"]["contacts"][0]
        text += f" ({c['robot_geom']} -> {c['obstacle_geom']})"
    elif s["stop_reason"]:
        text += f" ({s['stop_reason']})"
    text += f" at {s['time']:.2f} s, min clearance {s['min_clearance']:.3f} m"
    return text


def run(out_dir: Path, *, config=None, seed: int = 0, layout: int | None = None,
        shared_control: bool = True, video: Path | None = None, progress: bool = False,
        **options) -> ScenarioResult:
    """One corridor trial: writes summary.json, timeseries.npz/.csv, corridor.png (and the
    video if ``video`` is a path: .gif always, .mp4 with ffmpeg) into ``out_dir``.

    ``options`` (all optional): ``time_limit`` [s] (40), ``start_pose`` (x, y, yaw),
    ``pusher`` (BlindfoldedParams or a dict of its fields), ``planner`` (the shared-control
    hook, see the module docstring), ``clearance_rate_hz`` (100), ``laser`` (True), ``sim``
    (SimParams), ``wrench_source`` ("estimate" | "truth"), ``figure`` (True), ``keep_scans``,
    ``bag`` (a new folder: the run as a rosbag2 bag, see forceguide.bag; keeps the scans).
    Raises ValueError for a layout outside 0..19 or an existing bag folder."""
    import forceguide as fg

    if layout is not None:
        layout_positions(layout)  # validate before any work
    opts = _options(options)
    bag = bag_target(opts["bag"])
    if bag is not None:
        opts["keep_scans"] = True
        if config is None:
            config = fg.load_config()  # the bag stores the configuration it ran with
    result = simulate(config=config, seed=seed, layout=layout, shared_control=shared_control,
                      progress=progress, **opts)
    out = run_dir(out_dir, NAME)
    summary = result.summary
    files = {"summary": "summary.json", "timeseries": ["timeseries.npz", "timeseries.csv"]}
    write_log(out, result.log)
    if opts["figure"]:
        from .corridor_figures import plot_corridor_run

        plot_corridor_run(result.log, out / "corridor.png", layout=result.layout, spec=result.spec,
                          title=_title(summary), collision=summary["collision"])
        files["figure"] = "corridor.png"
    if video is not None:
        from .video import render_for_run

        video, seconds = render_for_run(result.log, out, video, obstacles=result.layout.obstacles(),
                                        title=_title(summary), spec=result.spec)
        files["video"] = str(video.relative_to(out)) if video.is_relative_to(out) else str(video)
        summary["sim"]["video_render_time"] = seconds
    if bag is not None:
        files["bag"] = write_bag(bag, result.log, config, scenario=NAME, seed=seed, options={
            "layout": summary["layout"], "shared_control": shared_control,
            "time_limit": float(opts["time_limit"]), "start_pose": list(opts["start_pose"]),
            "wrench_source": opts["wrench_source"]})
    summary["files"] = files
    write_json(out / "summary.json", summary)
    lines = [_line(summary),
             f"shared control: {summary['shared_control']}; real-time factor "
             f"{summary['sim']['real_time_factor']:.1f}x"]
    return ScenarioResult(NAME, summary, lines, out)


def _title(summary: dict[str, Any]) -> str:
    s = summary
    extra = ""
    if s["outcome"] == "collided" and s["collision"]["contacts"]:
        extra = f" ({s['collision']['contacts'][0]['obstacle_geom']})"
    elif s["stop_reason"]:
        extra = f" ({s['stop_reason'].replace('_', ' ')})"
    clear = s["min_clearance"]
    clear_text = "0 m (contact)" if clear <= 0.0 else f"{clear:.2f} m"
    return (f"corridor layout {s['layout']} {tuple(s['positions'])}, seed {s['seed']}: "
            f"{s['outcome'].replace('_', ' ')}{extra} at {s['time']:.1f} s\n"
            f"shared control {s['shared_control']}, min clearance {clear_text}")


# ---------------------------------------------------------------------------------- all runs


_ROW_KEYS = ("layout", "seed", "positions", "passable", "outcome", "stop_reason", "time",
             "min_clearance", "min_clearance_walls", "collision_robot_geom",
             "collision_obstacle_geom", "shared_control", "wall_time")


def _row(summary: dict[str, Any]) -> dict[str, Any]:
    c = summary["collision"]
    first = c["contacts"][0] if c and c["contacts"] else {}
    return {"layout": summary["layout"], "seed": summary["seed"],
            "positions": "-".join(str(p) for p in summary["positions"]),
            "passable": summary["passable"], "outcome": summary["outcome"],
            "stop_reason": summary["stop_reason"], "time": summary["time"],
            "min_clearance": summary["min_clearance"],
            "min_clearance_walls": summary["min_clearance_walls"],
            "collision_robot_geom": first.get("robot_geom"),
            "collision_obstacle_geom": first.get("obstacle_geom"),
            "shared_control": summary["shared_control"],
            "wall_time": summary["sim"]["wall_time"]}


class _PortableConfig:
    """A Config for a worker process (Config holds mappingproxies, which do not pickle)."""

    def __init__(self, config):
        self.values, self.path = dict(config._values), config.path

    def restore(self):
        from forceguide.config import Config

        return Config(self.values, self.path)


def _portable(config):
    """``config`` in a form a spawned worker can unpickle, or None if there is none."""
    import pickle

    from forceguide.config import Config

    if config is None:
        return config
    if isinstance(config, Config):
        return _PortableConfig(config)
    try:
        pickle.dumps(config)
    except Exception:
        return None
    return config


def _one(args) -> tuple[dict[str, Any], np.ndarray]:
    config, seed, layout, shared_control, options = args
    if isinstance(config, _PortableConfig):
        config = config.restore()
    result = simulate(config=config, seed=seed, layout=layout, shared_control=shared_control,
                      **options)
    pose = result.log.pose
    trail = pose[::50, :].copy()  # 20 Hz, for the overview figure
    if len(pose):
        trail = np.vstack([trail, pose[-1:]])
    return result.summary, trail


def run_all(out_dir: Path, *, config=None, seeds: int = 1, shared_control: bool = True,
            progress: bool = False, workers: int = 1, **options) -> ScenarioResult:
    """All 20 layouts x seeds 0..seeds-1: summary.json (rows + outcome counts), results.csv,
    corridor_all.png (every layout's trajectories). ``workers`` > 1 runs them in a process
    pool (default 1: serial; serial anyway with a ``planner`` object, which is reused from run
    to run with its ``reset(loop)`` called at each). ``options`` as for :func:`run`
    (``figure`` is ignored; no per-run folders are written)."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds must be a positive integer, got {seeds!r}")
    options = dict(options)
    options.pop("figure", None)
    if options.get("bag") is not None:
        raise ValueError("run_all writes no per-run files: it takes no bag option")
    _options(options)
    job_config = config
    if workers > 1:
        import pickle

        # a planner object is stateful (reset at each run) and a worker would get a copy
        ok = options.get("planner") is None
        job_config = _portable(config)
        if config is not None and job_config is None:
            ok = False
        try:
            pickle.dumps(options)
        except Exception:
            ok = False
        if not ok:
            workers, job_config = 1, config  # run serially
    out = run_dir(out_dir, f"{NAME}_all")
    jobs = [(job_config, seed, k, shared_control, options) for k in range(N_LAYOUTS)
            for seed in range(seeds)]
    wall0 = time.perf_counter()
    results: list[tuple[dict[str, Any], np.ndarray]] = []
    if workers > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers) as pool:
            for i, res in enumerate(pool.imap(_one, jobs)):
                results.append(res)
                if progress:
                    print(_line(res[0]), file=sys.stderr, flush=True)
    else:
        for job in jobs:
            res = _one(job)
            results.append(res)
            if progress:
                print(_line(res[0]), file=sys.stderr, flush=True)
    wall = time.perf_counter() - wall0
    rows = [_row(s) for s, _ in results]
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    sim_time = sum(s["sim"]["sim_time"] for s, _ in results)
    summary = {
        "scenario": f"{NAME}_all",
        "seeds": seeds,
        "layouts": N_LAYOUTS,
        "runs": len(rows),
        "shared_control": sorted({r["shared_control"] for r in rows}),
        "layout_positions": {str(k): list(v) for k, v in enumerate(LAYOUTS)},
        "position_xy": [list(position(p)) for p in range(N_POSITIONS)],
        "counts": counts,
        "counts_passable": {o: sum(r["outcome"] == o and r["passable"] for r in rows)
                            for o in OUTCOMES},
        "rows": rows,
        "sim": {"wall_time": wall, "sim_time": sim_time,
                "real_time_factor": sim_time / wall if wall > 0 else math.inf,
                "workers": workers},
        "files": {"summary": "summary.json", "table": "results.csv", "figure": "corridor_all.png"},
    }
    with atomic_path(out / "results.csv") as tmp:
        with open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(_ROW_KEYS))
            writer.writeheader()
            for r in rows:
                writer.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    from .corridor_figures import plot_corridor_all

    plot_corridor_all([s for s, _ in results], [tr for _, tr in results], out / "corridor_all.png")
    write_json(out / "summary.json", summary)
    lines = [f"corridor: {len(rows)} runs ({N_LAYOUTS} layouts x {seeds} seed(s)), shared control "
             f"{', '.join(summary['shared_control'])}: "
             + ", ".join(f"{o} {n}" for o, n in counts.items()),
             f"wall time {wall:.1f} s ({summary['sim']['real_time_factor']:.1f}x real time); wrote {out}"]
    return ScenarioResult(f"{NAME}_all", summary, lines, out)
