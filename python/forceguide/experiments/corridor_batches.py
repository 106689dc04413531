"""Batches of corridor runs: the 20 layouts x seeds (:func:`run_all`), corridors drawn at random
(:func:`run_random`) and the thesis's figs. 4.17-4.19 (:func:`thesis_figures`), in parallel
worker processes where they can be shipped. One run is :func:`.corridor.simulate`."""
from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .corridor import _options, simulate
from .corridor_layouts import (LAYOUTS, N_LAYOUTS, N_POSITIONS, NAME, OUTCOMES, RANDOM_CORRIDORS,
                               SPARE_MARGINS, CorridorLayout, position, random_layouts, way_spare)
from .corridor_text import run_line, run_title
from .runs import ScenarioResult, atomic_path, run_dir, write_json, worker_init

__all__ = ["run_all", "run_random", "thesis_figures", "THESIS_FIGURES"]

# ---------------------------------------------------------------------------------- all runs

_ROW_KEYS = ("layout", "seed", "positions", "passable", "way_exists", "way_spare", "way_reason", "person",
             "outcome", "stop_reason", "time", "min_clearance", "min_clearance_walls",
             "collision_robot_geom", "collision_obstacle_geom", "shared_control", "wall_time")


def _row(summary: dict[str, Any]) -> dict[str, Any]:
    c = summary["collision"]
    first = c["contacts"][0] if c and c["contacts"] else {}
    return {"layout": summary["layout"], "seed": summary["seed"],
            "positions": "-".join(str(p) for p in summary["positions"]),
            "passable": summary["passable"], "way_exists": summary.get("way_exists"),
            "way_spare": summary.get("way_spare"),
            "way_reason": (summary.get("way") or {}).get("reason"),
            "person": summary.get("person"), "outcome": summary["outcome"],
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


def _simulate(args):
    """One trial of a batch; a random corridor's summary also has the spare of its way."""
    config, seed, layout, shared_control, options = args
    if isinstance(config, _PortableConfig):
        config = config.restore()
    result = simulate(config=config, seed=seed, layout=layout, shared_control=shared_control,
                      **options)
    if isinstance(layout, CorridorLayout) and layout.source == "random" and result.summary.get("way_exists"):
        result.summary["way_spare"] = way_spare(layout, result.spec)
    return result


def _one(args) -> tuple[dict[str, Any], np.ndarray]:
    result = _simulate(args)
    pose = result.log.pose
    trail = pose[::50, :].copy()  # 20 Hz, for the overview figure
    if len(pose):
        trail = np.vstack([trail, pose[-1:]])
    return result.summary, trail


def _parallel(config, options: dict[str, Any], workers: int):
    """(workers, the config as the workers get it): serial (1, config) when the runs cannot be
    shipped to other processes -- a planner object (stateful, reset at each run: a worker would
    get a copy), a config that is not portable, options that do not pickle."""
    if workers <= 1:
        return workers, config
    import pickle

    job_config = _portable(config)
    ok = options.get("planner") is None and not (config is not None and job_config is None)
    try:
        pickle.dumps(options)
    except Exception:
        ok = False
    return (workers, job_config) if ok else (1, config)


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
    workers, job_config = _parallel(config, options, workers)
    out = run_dir(out_dir, f"{NAME}_all")
    jobs = [(job_config, seed, k, shared_control, options) for k in range(N_LAYOUTS)
            for seed in range(seeds)]
    wall0 = time.perf_counter()
    results: list[tuple[dict[str, Any], np.ndarray]] = []
    if workers > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers, initializer=worker_init) as pool:
            for i, res in enumerate(pool.imap(_one, jobs)):
                results.append(res)
                if progress:
                    print(run_line(res[0]), file=sys.stderr, flush=True)
    else:
        for job in jobs:
            res = _one(job)
            results.append(res)
            if progress:
                print(run_line(res[0]), file=sys.stderr, flush=True)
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
        "counts_way": {o: sum(r["outcome"] == o and r["way_exists"] is True for r in rows)
                       for o in OUTCOMES},
        "counts_no_way": {o: sum(r["outcome"] == o and r["way_exists"] is False for r in rows)
                          for o in OUTCOMES},
        "ways": {str(r["layout"]): r["way_exists"] for r in rows},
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


# ---------------------------------------------------------------------- random corridors


def run_random(out_dir: Path, n: int, *, config=None, seed: int = 0, shared_control: bool = True,
               progress: bool = False, workers: int = 1, figures: bool = True,
               **options) -> ScenarioResult:
    """``n`` random corridors (:func:`random_layouts` from ``seed``: width, obstacle count,
    sizes and positions, see :data:`RANDOM_CORRIDORS`), one trial each. Writes, per trial,
    ``<i>/summary.json`` (the run's summary: the obstacle geometry, ``way_exists`` and the
    lattice search's ``way``, the outcome) and with ``figures`` ``<i>/corridor.png``; and over
    all of them summary.json (rows and counts, split by whether a way exists), results.csv and
    corridor_random.png (the first 40). ``options`` as for :func:`run` (no bag)."""
    if options.get("bag") is not None:
        raise ValueError("run_random writes no bag")
    options = dict(options)
    options.pop("figure", None)
    _options(options)
    draws = random_layouts(n, seed)
    out = run_dir(out_dir, f"{NAME}_random")
    workers, job_config = _parallel(config, options, workers)
    jobs = [(job_config, sim_seed, layout, shared_control, options) for layout, sim_seed in draws]
    wall0 = time.perf_counter()
    results: list[tuple[dict[str, Any], np.ndarray, Any]] = []

    def done(i: int, res) -> None:
        summary, trail, log = res
        folder = out / f"{i:03d}"
        folder.mkdir(parents=True, exist_ok=True)
        summary["random"] = {"seed": int(seed), "index": i, "sim_seed": summary["seed"]}
        files = {"summary": "summary.json"}
        if figures and log is not None:
            from .corridor_figures import _person_path, plot_corridor_run

            plot_corridor_run(log, folder / "corridor.png", layout=draws[i][0],
                              title=run_title(summary), collision=summary["collision"],
                              path=_person_path(summary), dpi=80)
            files["figure"] = "corridor.png"
        summary["files"] = files
        write_json(folder / "summary.json", summary)
        results.append((summary, trail, None))
        if progress:
            print(run_line(summary), file=sys.stderr, flush=True)

    keep_log = figures
    if workers > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers, initializer=worker_init) as pool:
            for i, res in enumerate(pool.imap(_one_logged if keep_log else _one_trail, jobs)):
                done(i, res)
    else:
        for i, job in enumerate(jobs):
            done(i, (_one_logged if keep_log else _one_trail)(job))
    wall = time.perf_counter() - wall0
    rows = [_row(s) for s, _, _ in results]
    for r, (s, _, _) in zip(rows, results):
        r["positions"] = ""
        r["obstacles"] = len(s["obstacles"])
        r["width"] = s["corridor"]["width"]
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    with_way = [r for r in rows if r["way_exists"] is True]
    without = [r for r in rows if r["way_exists"] is False]
    sim_time = sum(s["sim"]["sim_time"] for s, _, _ in results)
    summary = {
        "scenario": f"{NAME}_random",
        "seed": int(seed),
        "corridors": len(rows),
        "draw": {k: list(v) if isinstance(v, tuple) else v for k, v in RANDOM_CORRIDORS.items()},
        "shared_control": sorted({r["shared_control"] for r in rows}),
        "counts": counts,
        "with_way": {"corridors": len(with_way),
                     **{o: sum(r["outcome"] == o for r in with_way) for o in OUTCOMES}},
        "without_way": {"corridors": len(without),
                        **{o: sum(r["outcome"] == o for r in without) for o in OUTCOMES}},
        "with_way_by_spare": _by_spare(with_way),
        "way_search_seconds": {"median": float(np.median([s["way"]["seconds"] for s, _, _ in results
                                                         if s.get("way")] or [math.nan])),
                               "max": float(max([s["way"]["seconds"] for s, _, _ in results
                                                 if s.get("way")] or [math.nan]))},
        "rows": rows,
        "sim": {"wall_time": wall, "sim_time": sim_time,
                "real_time_factor": sim_time / wall if wall > 0 else math.inf, "workers": workers},
        "files": {"summary": "summary.json", "table": "results.csv",
                  "figure": "corridor_random.png", "runs": [f"{i:03d}/summary.json"
                                                            for i in range(len(rows))]},
    }
    keys = ("layout", "seed", "width", "obstacles") + tuple(k for k in _ROW_KEYS
                                                            if k not in ("layout", "seed", "positions",
                                                                         "passable"))
    with atomic_path(out / "results.csv") as tmp:
        with open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(keys), extrasaction="ignore")
            writer.writeheader()
            for r in rows:
                writer.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    from .corridor_figures import plot_corridor_random

    plot_corridor_random([s for s, _, _ in results], [tr for _, tr, _ in results],
                         out / "corridor_random.png")
    write_json(out / "summary.json", summary)
    lines = [f"corridor: {len(rows)} random corridors (seed {seed}), shared control "
             f"{', '.join(summary['shared_control'])}: "
             + ", ".join(f"{o} {k}" for o, k in counts.items()),
             f"  with a way ({len(with_way)}): " + ", ".join(
                 f"{o} {summary['with_way'][o]}" for o in OUTCOMES),
             f"  without a way ({len(without)}): " + ", ".join(
                 f"{o} {summary['without_way'][o]}" for o in OUTCOMES),
             "  with a way that leaves at least: " + ", ".join(
                 f"{k} m {v['reached_end']}/{v['corridors']}" for k, v in summary["with_way_by_spare"].items()),
             f"wall time {wall:.1f} s ({summary['sim']['real_time_factor']:.1f}x real time); wrote {out}"]
    return ScenarioResult(f"{NAME}_random", summary, lines, out)


def _by_spare(with_way: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Corridors with a way that leaves at least each spare (SPARE_MARGINS), and how many reached."""
    out = {}
    for spare in (0.0,) + SPARE_MARGINS:
        rows = [r for r in with_way if (r.get("way_spare") or 0.0) >= spare - 1e-9]
        out[f"{spare:.2f}"] = {"corridors": len(rows),
                               "reached_end": sum(r["outcome"] == "reached_end" for r in rows)}
    return out


def _one_trail(args):
    summary, trail = _one(args)
    return summary, trail, None


def _one_logged(args):
    """A trial's summary, trail and a light log for its figure (what the figure reads)."""
    from types import SimpleNamespace

    result = _simulate(args)  # the figures' runs keep the spare of the way too
    log = result.log
    pose = log.pose
    trail = np.vstack([pose[::50, :], pose[-1:]]) if len(pose) else pose[::50, :].copy()
    light = SimpleNamespace(**{k: getattr(log, k) for k in (
        "t", "pose", "steer_angle", "shared", "goal", "goal_odom", "odom_pose", "user_twist",
        "cmd_twist")})
    return result.summary, trail, light


# ------------------------------------------------------------------- thesis figs 4.17-4.19


#: The three trials behind :func:`thesis_figures`, chosen to show what each figure of the
#: thesis shows (the thesis gives neither the layouts nor the people): (figure, layout,
#: person, the person's parameters, caption).
#:
#: * fig. 4.17 "going through the corridor and avoiding the obstacles": layout 14 (1, 3, 5),
#:   an obstacle on the centre line in the first row and the side lanes of the second: the
#:   way goes around the first and back to the centre; the default blindfolded walker.
#: * fig. 4.18 "avoiding the obstacles, but blocked at the end": the thesis's explanation of
#:   its stops is a slow push toward an obstacle; layout 10 (1, 2, 3): around the first row on
#:   the right, then the second row's obstacle ahead on the right; a slow (0.2 m/s), weak
#:   (10 N) walker.
#: * fig. 4.19 "stopped by the wall and an obstacle, assuming that the user wanted to park the
#:   platform against the wall": layout 3 (0, 1, 5), the way on the left, the second row's
#:   obstacle against the left wall; a walker whose sense of direction veers 0.2 rad (11 deg)
#:   left, toward that wall.
#: (figure, layout, person, its parameters, caption). The thesis gives neither its layouts nor
#: its people; a layout here is a thesis layout K or obstacle positions of the 6 (a "figure"
#: corridor: the way shut at the second row takes four boxes).
THESIS_FIGURES = (
    ("4.17", 14, "walker", {},
     "as fig. 4.17 (through the corridor, avoiding the obstacles): the default walker"),
    ("4.18", (1, 3, 4, 5), "walker", {},
     "as fig. 4.18 (avoiding the obstacles, but blocked at the end): the second row shut"),
    ("4.19", (2, 3, 4, 5), "walker", {"aim_offset": 0.2},
     "as fig. 4.19 (stopped in front of the obstacles): a walker veering 0.2 rad left"),
)


def thesis_figures(out_dir: Path, *, config=None, seed: int = 0, shared_control: bool = True,
                   progress: bool = False, **options) -> ScenarioResult:
    """Figs. 4.17-4.19 as one command: the three trials of :data:`THESIS_FIGURES` (seed
    ``seed``), each drawn as its own figure (fig_4_17.png, fig_4_18.png, fig_4_19.png: the
    trajectory, the obstacles, the push goal in the world, where the planner slowed) and all
    three side by side (thesis_figures.png); summary.json holds the three runs' summaries."""
    from .corridor_figures import _person_path, plot_corridor_run, plot_thesis_figures

    for key in ("person", "pusher", "figure", "bag"):
        if options.get(key) is not None:
            raise ValueError(f"thesis_figures chooses the layouts and people itself: no {key} option")
    options = {k: v for k, v in options.items() if k not in ("person", "pusher", "figure", "bag")}
    out = run_dir(out_dir, f"{NAME}_thesis")
    runs, summaries, lines = [], [], []
    for fig, layout, person, params, caption in THESIS_FIGURES:
        if isinstance(layout, tuple):
            layout = CorridorLayout(-1, layout, source="figure")
        result = simulate(config=config, seed=seed, layout=layout, shared_control=shared_control,
                          progress=progress, person=person, pusher=dict(params), **options)
        s = result.summary
        s["figure"] = fig
        name = f"fig_{fig.replace('.', '_')}.png"
        title = f"{caption}\n{run_title(s)}"
        plot_corridor_run(result.log, out / name, layout=result.layout, spec=result.spec,
                          title=title, collision=s["collision"], path=_person_path(s))
        s["files"] = {"figure": name}
        runs.append((result.log, result.layout, s, f"{caption}\n{run_line(s)}"))
        summaries.append(s)
        lines.append(f"fig. {fig}: {run_line(s)} -> {name}")
    plot_thesis_figures(runs, out / "thesis_figures.png")
    summary = {"scenario": f"{NAME}_thesis", "seed": int(seed), "runs": summaries,
               "files": {"summary": "summary.json", "figures": [s["files"]["figure"] for s in summaries],
                         "combined": "thesis_figures.png"}}
    write_json(out / "summary.json", summary)
    lines.append(f"wrote {out}")
    return ScenarioResult(f"{NAME}_thesis", summary, lines, out)
