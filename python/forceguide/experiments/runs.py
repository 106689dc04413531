"""Run folders: what every scenario writes, written so that nothing is ever half-written.

A run folder holds ``summary.json`` (the metrics), ``timeseries.npz`` (every logged signal)
and ``timeseries.csv`` (the main columns, for a spreadsheet), and the scenario's PNG figures.
Each file is written to a temporary name in the same folder and renamed into place.
"""
from __future__ import annotations

import csv
import json
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from forceguide.jsonable import jsonable

__all__ = ["ScenarioResult", "run_dir", "atomic_path", "write_json", "write_log", "jsonable",
           "check_options", "check_seed", "bag_target", "write_bag", "DEFAULT_RUNS"]

DEFAULT_RUNS = Path("runs")


@dataclass
class ScenarioResult:
    """What a scenario returns: its JSON summary, a few human lines, and where it wrote."""

    name: str
    summary: dict[str, Any]
    lines: list[str] = field(default_factory=list)
    out_dir: Path | None = None

    @property
    def text(self) -> str:
        return "\n".join(self.lines)


def check_options(scenario: str, options: dict, accepted) -> None:
    """ValueError naming every option a scenario does not take, and the ones it does."""
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise ValueError(f"unknown {scenario} option(s) {unknown}; accepted: {list(accepted)}")


def check_seed(seed: Any) -> int:
    """The seed as an int; ValueError unless it is a non-negative integer."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def bag_target(value: Any) -> Path | None:
    """A scenario's ``bag`` option: None, or a folder that must not exist yet (checked before
    the simulation runs; BagError, a ValueError, names it)."""
    if value is None:
        return None
    from forceguide.bag import check_bag_target

    if not isinstance(value, (str, Path)):
        raise ValueError(f"option bag must be a folder path, got {value!r}")
    return check_bag_target(value)


def write_bag(bag: Path, log: Any, config: Any, *, scenario: str, seed: int,
              options: dict[str, Any]) -> str:
    """The run as a rosbag2 bag (:func:`forceguide.bag.write_sim_bag`); returns its path."""
    from forceguide.bag import write_sim_bag

    return str(write_sim_bag(log, bag, config, scenario=scenario, seed=seed, options=options))


def run_dir(out: str | Path | None, scenario: str) -> Path:
    """The run folder: ``out`` if given, else ``runs/<scenario>``; created if missing."""
    path = Path(out) if out is not None else DEFAULT_RUNS / scenario
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed onto it only if the block succeeds."""
    path = Path(path)
    from forceguide.leftovers import temporary_beside

    tmp = temporary_beside(path, path.suffix)  # and a killed run's leftovers of it are removed
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; a run folder is for reading
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_json(path: str | Path, obj: Any) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
    return Path(path)


def write_log(out_dir: Path, log: Any, name: str = "timeseries") -> tuple[Path, Path]:
    """A SimLog as ``<name>.npz`` (everything) and ``<name>.csv`` (the per-tick scalars and
    per-wheel columns)."""
    arrays = {k: v for k, v in log.as_dict().items() if isinstance(v, np.ndarray)}
    npz = out_dir / f"{name}.npz"
    with atomic_path(npz) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)
    n = len(log.t)
    header, columns = [], []
    for key, value in arrays.items():
        if value.shape[:1] != (n,) or value.ndim > 2:
            continue  # scans and other per-scan series stay in the npz
        if value.ndim == 1:
            header.append(key)
            columns.append(value.reshape(n, 1))
        else:
            header += [f"{key}_{j}" for j in range(value.shape[1])]
            columns.append(value)
    table = np.hstack([c.astype(float) for c in columns])
    path = out_dir / f"{name}.csv"
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(np.round(table, 9).tolist())
    return npz, path


def worker_init(ignore_sigint: bool = False) -> None:
    """Initializer of a pool's worker process: it dies with its parent, even one killed -9 (Linux:
    PR_SET_PDEATHSIG; issue 13 found two sweep workers orphaned and blocked), and optionally
    leaves Ctrl-C to the parent (which stops the pool itself)."""
    import signal
    import sys

    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        parent = os.getppid()
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before prctl took effect
            os._exit(1)
