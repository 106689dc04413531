"""Replay a recording of wheel states through the controller, offline.

Input: a CSV file with a header row and the columns ``t`` [s], ``steer_torque_0..3`` [N m],
``steer_angle_0..3`` [rad] and ``wheel_speed_0..3`` [rad/s], in the wheel order 0 front-left,
1 rear-left, 2 rear-right, 3 front-right. Column order is free and other columns are ignored.
``t`` must increase strictly: the controller's dt of row k is t[k] - t[k-1]; row 0 uses
t[1] - t[0] (1 / estimator.sample_rate_hz for a one-row recording).

Output: one row per input row with the columns of :data:`OUTPUT_COLUMNS` (SI, radians). It is
written to a temporary file beside the output and renamed into place only when complete, so a
failed replay leaves no partial file and does not touch an existing one.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from forceguide.config import Config, load_config
from forceguide.leftovers import temporary_beside

__all__ = ["INPUT_COLUMNS", "OUTPUT_COLUMNS", "ReplayError", "ReplaySummary", "check_output",
           "read_recording", "replay", "run_recording", "save_result", "summarise", "write_columns"]

WHEEL_SIGNALS = ("steer_torque", "steer_angle", "wheel_speed")
INPUT_COLUMNS = ("t",) + tuple(f"{s}_{i}" for s in WHEEL_SIGNALS for i in range(4))


def _four(name: str) -> tuple[str, ...]:
    return tuple(f"{name}_{i}" for i in range(4))


#: Output columns, in order; ``name_i`` columns are entry i of the (N, 4) result ``name``.
OUTPUT_COLUMNS = (
    ("t", "fx", "fy", "tz", "mode", "vx", "vy", "wz") + _four("torque_filtered")
    + ("user_vx", "user_vy", "user_wz", "odom_vx", "odom_vy", "odom_wz",
       "goal_rho", "goal_gamma", "goal_x", "goal_y")
    + _four("torque_net") + _four("inertial_force") + _four("rolling_force")
    + _four("steer_cmd") + _four("wheel_speed_cmd") + ("faults", "status")
)
_INTEGER_COLUMNS = frozenset({"mode", "faults", "status"})


class ReplayError(ValueError):
    """A recording that cannot be replayed; the message names the file, row and column."""


@dataclass(frozen=True)
class ReplaySummary:
    """What a replay did, in SI units (peaks are of absolute values)."""

    rows: int
    duration: float        # [s], t[-1] - t[0]
    sample_rate_hz: float  # median rate of the recording [Hz]
    peak_force: float      # max |fx| [N]
    peak_torque: float     # max |tz| [N m]
    mode_time: Mapping[int, float]  # mode -> time spent in it [s]
    peak_vx: float         # max |vx| [m/s]
    peak_wz: float         # max |wz| [rad/s]
    fault_rows: int        # rows with a fault flag set

    def one_line(self) -> str:
        modes = ", ".join(f"mode {m} {s:.2f} s" for m, s in sorted(self.mode_time.items()))
        return (f"{self.rows} rows, {self.duration:.3f} s at {self.sample_rate_hz:.0f} Hz; "
                f"peak |fx| {self.peak_force:.2f} N, peak |tz| {self.peak_torque:.2f} N m; "
                f"{modes}; peak |vx| {self.peak_vx:.3f} m/s, peak |wz| {self.peak_wz:.3f} rad/s; "
                f"{self.fault_rows} faulted rows")


# --------------------------------------------------------------------------------------------
# Reading.


def read_recording(path: str | Path, allow_nonfinite: bool = False) -> dict[str, np.ndarray]:
    """Read and validate a recording: {"t": (N,), "steer_torque"/"steer_angle"/"wheel_speed":
    (N, 4)} as float64. Non-finite wheel values are an error unless ``allow_nonfinite`` (then
    they reach the controller, which flags the frame and stops safely); t must be finite.
    Raises ReplayError naming the row (1-based data row and file line) and the column."""
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as handle:  # a byte-order mark is no error
            return _parse(csv.reader(handle), path, allow_nonfinite)
    except OSError as exc:
        raise ReplayError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ReplayError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except csv.Error as exc:
        raise ReplayError(f"{path}: malformed CSV: {exc}") from exc


def _parse(reader, path: Path, allow_nonfinite: bool) -> dict[str, np.ndarray]:
    header = next((row for row in reader if row), None)  # blank lines before it are skipped
    if header is None:
        raise ReplayError(f"{path}: empty file (expected a header row naming t, "
                          "steer_torque_0..3, steer_angle_0..3, wheel_speed_0..3)")
    index = _column_index(header, path, reader.line_num)
    values, last_t, row_number = [], -math.inf, 0
    for fields in reader:
        if not fields or all(not f.strip() for f in fields):
            continue
        row_number += 1
        where = f"{path}: row {row_number} (line {reader.line_num})"
        row = [_field(fields, index[c], c, where) for c in INPUT_COLUMNS]
        _require_finite(row[:1] if allow_nonfinite else row, where)  # t must always be finite
        if row[0] <= last_t:
            raise ReplayError(f"{where}, column t: t = {row[0]!r} s does not increase "
                              f"(previous row: {last_t!r} s)")
        last_t = row[0]
        values.append(row)
    if not values:
        raise ReplayError(f"{path}: no data rows after the header")
    data = np.asarray(values, dtype=np.float64)
    out = {"t": data[:, 0].copy()}
    for k, signal in enumerate(WHEEL_SIGNALS):
        out[signal] = np.ascontiguousarray(data[:, 1 + 4 * k: 5 + 4 * k])
    return out


def _column_index(header: list[str], path: Path, line: int) -> dict[str, int]:
    names = [h.strip() for h in header]
    duplicates = sorted({n for n in names if names.count(n) > 1 and n in INPUT_COLUMNS})
    if duplicates:
        raise ReplayError(f"{path}: header (line {line}) repeats column(s) {', '.join(duplicates)}")
    missing = [c for c in INPUT_COLUMNS if c not in names]
    if missing:
        raise ReplayError(f"{path}: header (line {line}) lacks column(s) {', '.join(missing)} "
                          "(needs t, steer_torque_0..3, steer_angle_0..3, wheel_speed_0..3)")
    return {c: names.index(c) for c in INPUT_COLUMNS}


def _field(fields: list[str], i: int, column: str, where: str) -> float:
    if i >= len(fields):
        raise ReplayError(f"{where}, column {column}: missing value "
                          f"(the row has {len(fields)} fields)")
    text = fields[i].strip()
    try:
        return float(text)
    except ValueError:
        raise ReplayError(f"{where}, column {column}: {text!r} is not a number") from None


def _require_finite(row: list[float], where: str) -> None:
    for column, value in zip(INPUT_COLUMNS, row):
        if not math.isfinite(value):
            raise ReplayError(f"{where}, column {column}: {value!r} is not a finite number")


# --------------------------------------------------------------------------------------------
# Running and writing.


def run_recording(recording: Mapping[str, np.ndarray], config: Config) -> dict[str, np.ndarray]:
    """Run the controller over a recording (see read_recording): the dict of Controller.run."""
    from forceguide import _core

    controller = _core.Controller(config.to_params())
    t = recording["t"]
    dt0 = 1.0 / config.estimator.sample_rate_hz if t.size == 1 else None  # else t[1] - t[0]
    return controller.run(t, *(recording[s] for s in WHEEL_SIGNALS), dt0=dt0)


def write_columns(result: Mapping[str, np.ndarray], out_csv: str | Path) -> None:
    """Write a controller result as OUTPUT_COLUMNS, atomically (temporary file + os.replace)."""
    out_csv = Path(out_csv)
    columns, formats = [], []
    for name in OUTPUT_COLUMNS:
        base, _, wheel = name.rpartition("_")
        if name in result:
            columns.append(np.asarray(result[name]))
        else:
            columns.append(np.asarray(result[base])[:, int(wheel)])
        formats.append("%d" if name in _INTEGER_COLUMNS else "%.10g")
    table = np.column_stack(columns) + 0.0  # + 0.0 writes -0.0 as 0
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    temporary = temporary_beside(out_csv, ".tmp")  # removes a killed replay's leftover
    try:
        with open(temporary, "w", newline="") as handle:
            np.savetxt(handle, table, fmt=formats, delimiter=",", header=",".join(OUTPUT_COLUMNS),
                       comments="")
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temporary, _file_mode(out_csv))
        os.replace(temporary, out_csv)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _file_mode(path: Path) -> int:
    """Keep an existing file's permissions; a new file gets 0o666 minus the umask."""
    try:
        return path.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def summarise(result: Mapping[str, np.ndarray]) -> ReplaySummary:
    """Durations per mode weight each row by its dt (row 0 by the median dt)."""
    t = np.asarray(result["t"])
    dt = np.diff(t)
    step = float(np.median(dt)) if dt.size else 0.0
    weights = np.concatenate(([step], dt))
    mode = np.asarray(result["mode"]).astype(int)
    return ReplaySummary(
        rows=int(t.size), duration=float(t[-1] - t[0]),
        sample_rate_hz=1.0 / step if step > 0 else float("nan"),
        peak_force=float(np.max(np.abs(result["fx"]))),
        peak_torque=float(np.max(np.abs(result["tz"]))),
        mode_time={m: float(weights[mode == m].sum()) for m in (1, 2, 3)},
        peak_vx=float(np.max(np.abs(result["vx"]))),
        peak_wz=float(np.max(np.abs(result["wz"]))),
        fault_rows=int(np.count_nonzero(result["faults"])),
    )


def check_output(out_csv: Path, source: Path | None = None) -> None:
    """ReplayError if ``out_csv`` cannot take a replay's output (a folder, the input itself)."""
    if source is not None and out_csv.exists() and source.exists() and out_csv.samefile(source):
        raise ReplayError(f"{out_csv}: the output would overwrite the input recording")
    if out_csv.is_dir():
        raise ReplayError(f"{out_csv}: is a folder; --out takes a file name")


def save_result(result: Mapping[str, np.ndarray], out_csv: Path) -> None:
    """write_columns, its OSError as a ReplayError."""
    try:
        write_columns(result, out_csv)
    except OSError as exc:
        raise ReplayError(f"cannot write {out_csv}: {exc.strerror or exc}") from exc


def replay(in_csv: str | Path, out_csv: str | Path, config: Config | None = None,
           allow_nonfinite: bool = False) -> ReplaySummary:
    """Replay ``in_csv`` through the controller configured by ``config`` (None: defaults) and
    write ``out_csv``. Raises ReplayError (bad input) or ConfigError; on any failure no output
    is written and an existing ``out_csv`` is left as it was. (A rosbag2 bag:
    :func:`forceguide.bag.replay_bag`.)"""
    config = config or load_config()
    in_csv, out_csv = Path(in_csv), Path(out_csv)
    check_output(out_csv, in_csv)
    recording = read_recording(in_csv, allow_nonfinite)
    result = run_recording(recording, config)
    save_result(result, out_csv)
    return summarise(result)
