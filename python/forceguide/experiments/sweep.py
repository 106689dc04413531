"""Sweeps: thousands of simulated trials over people, layouts and parameters (``forceguide sweep``).

A sweep is a TOML spec (see ``examples/sweep.toml`` and docs/sweeps.md)::

    [sweep]
    name = "virtual-mass"
    scenario = "corridor"      # corridor | step | path
    design = "grid"            # grid: every combination; random: `samples` draws
    seeds = 3                  # the simulated people per point: 0..2 (or a list)
    time_limit = 20.0          # [s] of simulated time per trial

    [axes]
    layout = [1, 4, 7]                           # corridor layout K
    "person.force" = [6.0, 8.0, 10.0]            # the simulated person's parameters
    "motion_assistance.m_ttf" = [5.0, 10.0, 20.0]  # any key of the configuration

Each trial is (scenario, a value per axis, seed); its id is a hash of exactly that, so a trial
runs once per output folder: its result is written (atomically) to ``trials/<id>.json`` the
moment it ends, a rerun skips every trial that has one, and Ctrl-C loses nothing finished. At
the end (or at the interruption) ``results.csv`` holds one row per trial of the spec, and
``report.md`` the figures (:mod:`forceguide.experiments.sweep_report`).

Backends run the same :func:`run_trial`: a local process pool (every core by default) or Ray
(``backend="ray"``, an existing cluster at ``address`` or a local instance bound to 127.0.0.1).
A trial is a deterministic function of its spec, so both give the same results.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .runs import atomic_path, jsonable, write_json
from .sweep_backends import make_backend
from .sweep_spec import (BASE_COLUMNS, CHECKED_POINTS, DESIGNS, DRY_RUN_LISTING, METRICS,  # noqa: F401
                         SCENARIOS, SpecError, SweepSpec, load_spec, parse_spec,
                         trial_count, trial_id, trials)
from .sweep_trials import _RUNNERS, _random_corridor, run_trial  # noqa: F401

__all__ = ["SpecError", "SweepSpec", "load_spec", "parse_spec", "trials", "run_trial", "run_sweep",
           "SweepSummary", "METRICS", "SCENARIOS"]

# -------------------------------------------------------------------------------- running


@dataclass
class SweepSummary:
    name: str
    out_dir: Path
    trials: int            #: in the spec
    done: int              #: with a result (this run or before)
    ran: int               #: run now
    skipped: int           #: finished before, not run again
    failed: int
    interrupted: bool
    backend: str
    workers: int
    wall_time: float       #: of this run [s]
    trials_per_minute: float  #: of this run's trials
    #: simulated seconds per second a worker spent on a trial, over this run's trials (NaN: none)
    real_time_factor: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}

    def one_line(self) -> str:
        state = "interrupted" if self.interrupted else "done"
        return (f"sweep {self.name}: {state}: {self.done}/{self.trials} trials "
                f"({self.ran} run now, {self.skipped} finished before, {self.failed} failed) "
                f"in {self.wall_time:.1f} s on {self.workers} {self.backend} worker(s): "
                f"{self.trials_per_minute:.1f} trials/min, {self.real_time_factor:.1f}x real time per worker")


def _result_path(out_dir: Path, tid: str) -> Path:
    return out_dir / "trials" / f"{tid}.json"


def finished(out_dir: Path, spec_trials: Iterable[Mapping[str, Any]]) -> dict[str, dict]:
    """The results already written for these trials (unreadable files are run again)."""
    out = {}
    for trial in spec_trials:
        path = _result_path(out_dir, trial["id"])
        if path.exists():
            try:
                out[trial["id"]] = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
    return out


def run_sweep(spec: SweepSpec, out_dir: str | Path, *, backend: str = "local",
              workers: int | None = None, address: str | None = None, progress: bool = True,
              report: bool = True, on_result: Callable[[dict], None] | None = None) -> SweepSummary:
    """Run the spec's unfinished trials into ``out_dir``; write results.csv (and the report).

    KeyboardInterrupt (Ctrl-C) stops the backend; what finished is kept and tabulated, and the
    summary says ``interrupted``."""
    out_dir = Path(out_dir)
    runner = make_backend(backend, workers=workers, address=address)  # bad options: nothing written
    (out_dir / "trials").mkdir(parents=True, exist_ok=True)
    all_trials = trials(spec)
    done = finished(out_dir, all_trials)
    todo = [t for t in all_trials if t["id"] not in done]
    write_json(out_dir / "spec.json", {"name": spec.name, "scenario": spec.scenario,
                                       "axes": list(spec.axes), "trials": len(all_trials)})
    with atomic_path(out_dir / "spec.toml") as tmp:
        tmp.write_text(spec.text, encoding="utf-8")
    bar = _progress(len(all_trials), len(done), spec.name, progress)
    failed = sum(1 for r in done.values() if r.get("status") != "ok")
    ran = 0
    simulated = worked = 0.0  # of this run's trials that simulated
    interrupted = False
    wall0 = time.perf_counter()
    try:
        for row in runner.run(todo, run_trial):
            for m in METRICS:  # a worker that died yields no metrics
                row.setdefault(m, math.nan)
            write_json(_result_path(out_dir, row["trial"]), row)
            done[row["trial"]] = row
            ran += 1
            failed += row["status"] != "ok"
            if math.isfinite(row.get("sim_time", math.nan)):
                simulated += row["sim_time"]
                worked += row["wall_time"]
            bar.update(1)
            bar.set_postfix(failed=failed, refresh=False)
            if on_result is not None:
                on_result(row)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        runner.close()
        bar.close()
    wall = time.perf_counter() - wall0
    summary = SweepSummary(name=spec.name, out_dir=out_dir, trials=len(all_trials), done=len(done),
                           ran=ran, skipped=len(all_trials) - len(todo), failed=failed,
                           interrupted=interrupted, backend=backend, workers=runner.workers,
                           wall_time=wall, trials_per_minute=60.0 * ran / wall if wall > 0 else 0.0,
                           real_time_factor=simulated / worked if worked > 0 else math.nan)
    rows = [done[t["id"]] for t in all_trials if t["id"] in done]
    write_results(out_dir / "results.csv", rows, list(spec.axes))
    write_json(out_dir / "summary.json", summary.as_dict())
    if report and rows:
        from .sweep_report import write_report

        write_report(out_dir / "results.csv", out_dir, axes=list(spec.axes),
                     title=f"Sweep {spec.name} ({spec.scenario})", spec_text=spec.text,
                     summary=summary.as_dict())
    return summary


def _progress(total: int, initial: int, name: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=f"sweep {name}", unit="trial",
                disable=not enabled, dynamic_ncols=True, smoothing=0.1)


def write_results(path: Path, rows: Sequence[Mapping[str, Any]], axes: Sequence[str]) -> Path:
    """results.csv: the base columns, the axes, the metrics; one row per trial (atomic)."""
    import csv

    columns = list(BASE_COLUMNS[:3]) + list(axes) + list(BASE_COLUMNS[3:]) + list(METRICS)
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])
    return path


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(jsonable(value))
