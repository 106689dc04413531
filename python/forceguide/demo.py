"""The demo: replay the shipped recording (push forward, turn left, release) and show it.

``forceguide demo [--out DIR]`` writes DIR/replay.csv and DIR/demo.png (default runs/demo)
and prints a summary. The recording is examples/recording_push_turn_release.csv, made in
closed loop by examples/make_recording.py.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from forceguide.flags import names_of
from forceguide.config import Config, load_config
from forceguide.plots import plot_replay
from forceguide.replay import (ReplayError, ReplaySummary, read_recording, run_recording,
                               summarise, write_columns)

__all__ = ["RECORDING_NAME", "find_recording", "run_demo"]

RECORDING_NAME = "recording_push_turn_release.csv"
MODE_NAMES = {1: "forward", 2: "lateral", 3: "rotation"}


def find_recording() -> Path:
    """examples/<RECORDING_NAME> under the current folder or the source checkout."""
    candidates = [Path.cwd() / "examples" / RECORDING_NAME,
                  Path(__file__).resolve().parents[2] / "examples" / RECORDING_NAME]
    for path in candidates:
        if path.is_file():
            return path
    raise ReplayError(f"cannot find examples/{RECORDING_NAME}: run the demo from the "
                      "repository's root folder, or pass --recording FILE")


def read_applied(path: Path) -> dict[str, np.ndarray] | None:
    """The ground-truth columns applied_fx, applied_tz of a synthetic recording, if present."""
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.DictReader(handle)
        if not {"applied_fx", "applied_tz"} <= set(reader.fieldnames or ()):
            return None
        rows = [(float(r["applied_fx"]), float(r["applied_tz"])) for r in reader]
    values = np.asarray(rows)
    return {"fx": values[:, 0], "tz": values[:, 1]}


def describe(summary: ReplaySummary, faults: np.ndarray, applied: dict | None) -> list[str]:
    """The demo's summary lines."""
    truth = applied or {}
    lines = [f"  duration           {summary.duration:8.3f} s  ({summary.rows} rows at "
             f"{summary.sample_rate_hz:.0f} Hz)"]
    peak_f = f"  (applied {np.max(np.abs(truth['fx'])):.2f} N)" if truth else ""
    peak_t = f"  (applied {np.max(np.abs(truth['tz'])):.2f} N m)" if truth else ""
    lines.append(f"  peak force |fx|    {summary.peak_force:8.2f} N{peak_f}")
    lines.append(f"  peak torque |tz|   {summary.peak_torque:8.2f} N m{peak_t}")
    for mode, seconds in summary.mode_time.items():
        lines.append(f"  time in mode {mode}     {seconds:8.3f} s  ({MODE_NAMES[mode]})")
    lines.append(f"  peak vx            {summary.peak_vx:8.3f} m/s")
    lines.append(f"  peak |wz|          {summary.peak_wz:8.3f} rad/s")
    flags = int(np.bitwise_or.reduce(faults.astype(np.uint32))) if faults.size else 0
    kinds = ", ".join(names_of(flags))
    faulted = f"{summary.fault_rows} rows ({kinds})" if summary.fault_rows else "none"
    lines.append(f"  faults             {faulted}")
    return lines


def run_demo(out_dir: str | Path = "runs/demo", recording: str | Path | None = None,
             config: Config | None = None, echo=print) -> ReplaySummary:
    """Replay the recording, print a summary with ``echo``, write DIR/replay.csv and
    DIR/demo.png. Returns the summary."""
    config = config or load_config()
    path = Path(recording) if recording else find_recording()
    out_dir = Path(out_dir)
    result = run_recording(read_recording(path), config)
    summary = summarise(result)
    applied = read_applied(path)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_columns(result, out_dir / "replay.csv")
    png = plot_replay(result, out_dir / "demo.png", applied=applied,
                      title=f"forceguide replay of {path.name}")
    echo(f"forceguide demo: {path}")
    for line in describe(summary, np.asarray(result["faults"]), applied):
        echo(line)
    echo(f"  wrote {out_dir / 'replay.csv'} and {png}")
    return summary
