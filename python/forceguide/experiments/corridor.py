"""The obstacle corridor of the shared-control trials (thesis section 4.6.2, figs 4.16-4.19).

A blindfolded person pushes AZIMUT-3 toward the far end of a corridor 2.64 m wide and 3.68 m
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
* ``"stopped"``: the person gave up after being held still (their ``give_up_after``: 8 s for
  the default walker, ``stop_reason`` "gave_up"), or ``time_limit`` (default 40 s of simulated
  time: a straight walk takes about 12 s) passed (``stop_reason`` "time_limit").

People (the ``person`` option, :data:`PERSONS`; their parameters the ``pusher`` option, see
:func:`person_params`; all in :mod:`forceguide.sim.people`):

* "walker" (default): :class:`~forceguide.sim.people.WalkingPusher`, a blindfolded person whose
  hands hold the handle through a spring-damper arm, whose body walks behind the platform at a
  preferred pace, who keeps pushing along the world direction from the start toward the far end
  ``(end_x, start y)`` -- so a platform that turned aside sees a lateral force -- and gives up
  after 8 s held still;
* "blindfolded": :class:`~forceguide.sim.people.BlindfoldedPusher`, the person before issue 12:
  a constant force straight ahead in the robot frame, 3 s of patience (the sweeps' corridor
  person, whose ``person.<field>`` axes are BlindfoldedParams's);
* "sighted": :class:`~forceguide.sim.people.SightedWalker`, a path follower on the path the
  lattice search finds (:func:`sighted_path`), with the walker's patience.

A way through? Every run's summary records ``way_exists`` and ``way`` (:func:`way_through`): a
lattice search (:mod:`.lattice`) of forward motions with a turning radius >= 0.5 m for the real
footprint (the chassis and the wheels' swept discs, from the PlatformSpec) from the start pose
to the far end -- experiment code, never the controller. For the 20 layouts: a way in all but
K = 0 and K = 19 (a full row), ``forceguide sim corridor --ways``. ``passable`` is the older
necessary condition (a free interval wider than the Mode-1 width in every row).

Random corridors (:func:`.corridor_batches.run_random`, ``forceguide sim corridor --random N --seed S``): the
width, the obstacle count, their sizes and positions drawn at random
(:data:`RANDOM_CORRIDORS`, :func:`random_layouts`); each run's summary holds the obstacle
geometry (``obstacles``, ``corridor``) and ``way_exists``.

Figures (:mod:`.corridor_figures`): the run's top view with the push goal as it moved in the
world and where the planner slowed (SHARED_LIMITED / SHARED_BLOCKED); figs. 4.17-4.19 as one
command (:func:`.corridor_batches.thesis_figures`, ``--thesis-figures``).

Minimum clearance: the smallest signed robot-obstacle distance (``mj_geomDistance`` between every
robot collision geom and every obstacle geom), sampled at ``clearance_rate_hz`` (default 100 Hz,
0.5 cm of travel at 0.5 m/s) and at the outcome; reported separately for the three obstacles
(``min_clearance``), the walls (``min_clearance_walls``) and both (``min_clearance_any``).

Shared control. ``shared_control=True`` (the default) runs the core's shared control: the
planner comes from the ``planner`` option or from :func:`default_planner` (the core's
Controller with its shared-control stage, :class:`CoreSharedControl`); with none available the
run goes on without avoidance and the summary records ``"shared_control": "unavailable"``
(``"off"`` when asked for explicitly with ``shared_control=False``). A planner is any object with

* ``on_scan(t, ranges, loop)``: called at every laser scan (10 Hz) -- it is the SimLoop's
  ``on_scan``;
* optionally ``reset(loop)`` (called once per run, after the loop is built), ``name``
  (recorded), and ``controller`` (used instead of ``forceguide.Controller(config)`` if not None,
  its ``reset()`` called before each run: e.g. a core controller with the shared-control stage
  enabled, fed the scans by ``on_scan`` through ``loop.controller``, or a wrapper that blends the
  planner's twist with the user's).

Randomness: one seed drives the SimLoop's streams (torque noise, laser noise, the person's
draws) and, when ``layout`` is None, the layout; same seed and layout -> same run.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .corridor_layouts import (  # noqa: F401  (re-exported: the corridor's public names)
    CLEARANCE_RATE_HZ, CORRIDOR_LENGTH, CORRIDOR_WIDTH, ENTRANCE_X, LANES, LAYOUTS, N_LAYOUTS,
    N_POSITIONS, NAME, OBSTACLE_SIZE, OUTCOMES, RANDOM_CORRIDORS, ROWS, START_POSE, TIME_LIMIT,
    WALL_HEIGHT, WALL_THICKNESS, CorridorLayout, layout_for_seed, layout_positions, position,
    SPARE_MARGINS, random_layouts, sighted_path, way_spare, way_table, way_through)
from .corridor_monitor import Monitor
from .corridor_people import PERSONS, describe_person, make_person, person_params  # noqa: F401
from .corridor_text import run_line, run_title
from .runs import ScenarioResult, bag_target, run_dir, write_bag, write_json, write_log

__all__ = [
    "CORRIDOR_WIDTH", "CORRIDOR_LENGTH", "ROWS", "LANES", "OBSTACLE_SIZE", "START_POSE",
    "N_LAYOUTS", "LAYOUTS", "OUTCOMES", "CorridorLayout", "layout_positions", "layout_for_seed",
    "default_planner", "simulate", "run", "random_layouts", "RANDOM_CORRIDORS", "PERSONS",
    "person_params", "way_through", "way_table", "sighted_path", "way_spare", "SPARE_MARGINS",
]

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


# ---------------------------------------------------------------------------------- one run


_OPTIONS = {
    "time_limit": TIME_LIMIT,          # [s] simulated
    "start_pose": START_POSE,          # (x, y, yaw) of P at rest
    "person": None,                    # "walker" (default), "blindfolded", "sighted": PERSONS
    "pusher": None,                    # the person's parameters: a params object, a dict, None
    "planner": None,                   # see the module docstring
    "clearance_rate_hz": CLEARANCE_RATE_HZ,
    "laser": True,                     # cast the 10 Hz scan (the planner needs it)
    "sim": None,                       # SimParams
    "wrench_source": "estimate",       # or "truth" (the six-axis sensor)
    "figure": True,                    # write corridor.png
    "keep_scans": False,               # keep every scan in the log (timeseries.npz)
    "bag": None,                       # run(): also write the run as a rosbag2 bag (a new folder)
    "way_check": True,                 # search for a way through (lattice.py): way_exists
    "faults": (),                      # forceguide.sim.faults: Faults or "KIND@START..." texts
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
    if out["person"] is not None and out["person"] not in PERSONS:
        raise ValueError(f"person must be one of {', '.join(PERSONS)}, got {out['person']!r}")
    return out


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


def simulate(*, config=None, seed: int = 0, layout: "int | CorridorLayout | None" = None,
             shared_control: bool = True, progress: bool = False, **options) -> Simulation:
    """Run one corridor trial without writing anything (see :func:`run`). ``layout``: a
    thesis layout K, None (drawn from the seed) or a :class:`CorridorLayout` (e.g. a random
    one)."""
    import forceguide as fg
    from forceguide.sim import SimLoop, SimParams
    from forceguide.sim.model import platform_spec

    opts = _options(options)
    if isinstance(layout, CorridorLayout):
        corridor, layout_source = layout, layout.source
    else:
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
    sim = opts["sim"] or SimParams()
    spec = platform_spec(config, sim)
    kind, pusher_params = person_params(opts["person"], opts["pusher"])
    pusher, person_setup = make_person(kind, pusher_params, corridor, spec, opts["start_pose"])
    way, way_error = None, None
    if opts["way_check"]:
        try:
            way = way_through(corridor, spec, start=opts["start_pose"])
        except ValueError as exc:  # e.g. a start heading off the lattice's 16
            way_error = str(exc)
    controller = getattr(planner, "controller", None) if planner is not None else None
    if controller is not None and hasattr(controller, "reset"):
        controller.reset()  # a planner's controller is reused from run to run
    from forceguide.sim.faults import FaultInjector, fault_report, parse_fault

    faults = [f if not isinstance(f, str) else parse_fault(f) for f in opts["faults"]]
    injector = FaultInjector(faults, seed=seed) if faults else None
    loop = SimLoop(config, sim=sim, obstacles=corridor.obstacles(), person=pusher, faults=injector,
                   controller=controller, seed=seed, pose=tuple(opts["start_pose"]),
                   laser=bool(opts["laser"]) or planner is not None,
                   keep_scans=bool(opts["keep_scans"]),
                   on_scan=None if planner is None else planner.on_scan,
                   wrench_source=opts["wrench_source"])
    if planner is not None and hasattr(planner, "reset"):
        planner.reset(loop)
    every = max(1, int(round(1.0 / (opts["clearance_rate_hz"] * loop.dt))))
    tag = f"K={corridor.index}" if corridor.source != "random" else f"random {corridor.index}"
    monitor = Monitor(loop, corridor, pusher, every, progress, f"{NAME} {tag} seed={seed}")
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
        "way_exists": None if way is None else way.way_exists,
        "way": ({"error": way_error} if way_error else None) if way is None else way.describe(),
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
        "person": kind,
        "pusher": {**describe_person(kind, pusher, pusher_params), **person_setup},
        "sim": meta,
    }
    report = fault_report(injector, log)
    if report is not None:
        summary["fault"] = report
    return Simulation(summary, log, corridor, spec)


def run(out_dir: Path, *, config=None, seed: int = 0, layout: int | None = None,
        shared_control: bool = True, video: Path | None = None, progress: bool = False,
        **options) -> ScenarioResult:
    """One corridor trial: writes summary.json, timeseries.npz/.csv, corridor.png (and the
    video if ``video`` is a path: .gif always, .mp4 with ffmpeg) into ``out_dir``.

    ``options`` (all optional): ``time_limit`` [s] (40), ``start_pose`` (x, y, yaw),
    ``person`` (one of :data:`PERSONS`, default "walker"), ``pusher`` (the person's parameters:
    WalkingPusherParams, BlindfoldedParams, SightedParams or a dict of fields, see
    :func:`person_params`), ``planner`` (the shared-control hook, see the module docstring),
    ``clearance_rate_hz`` (100), ``laser`` (True), ``sim`` (SimParams), ``wrench_source``
    ("estimate" | "truth"), ``figure`` (True), ``keep_scans``, ``bag`` (a new folder: the run
    as a rosbag2 bag, see forceguide.bag; keeps the scans), ``way_check`` (True: the lattice
    search's ``way_exists`` in the summary). ``layout`` may also be a CorridorLayout.
    Raises ValueError for a layout outside 0..19 or an existing bag folder."""
    import forceguide as fg

    if layout is not None and not isinstance(layout, CorridorLayout):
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

        from .corridor_figures import _person_path

        plot_corridor_run(result.log, out / "corridor.png", layout=result.layout, spec=result.spec,
                          title=run_title(summary), collision=summary["collision"],
                          path=_person_path(summary))
        files["figure"] = "corridor.png"
    if video is not None:
        from .video import render_for_run

        video, seconds = render_for_run(result.log, out, video, obstacles=result.layout.obstacles(),
                                        title=run_title(summary), spec=result.spec)
        files["video"] = str(video.relative_to(out)) if video.is_relative_to(out) else str(video)
        summary["sim"]["video_render_time"] = seconds
    if bag is not None:
        files["bag"] = write_bag(bag, result.log, config, scenario=NAME, seed=seed, options={
            "layout": summary["layout"], "shared_control": shared_control,
            "time_limit": float(opts["time_limit"]), "start_pose": list(opts["start_pose"]),
            "wrench_source": opts["wrench_source"]})
    summary["files"] = files
    write_json(out / "summary.json", summary)
    lines = [run_line(summary),
             f"shared control: {summary['shared_control']}; real-time factor "
             f"{summary['sim']['real_time_factor']:.1f}x"]
    return ScenarioResult(NAME, summary, lines, out)
