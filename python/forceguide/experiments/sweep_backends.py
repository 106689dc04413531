"""Where a sweep's trials run: a local process pool, or Ray. Both take the trials and the
function that runs one, and yield each result row as soon as it is done (in completion order).

* ``local``: ``concurrent.futures.ProcessPoolExecutor`` with ``spawn`` workers (MuJoCo's state is
  never forked), every core by default. The workers ignore Ctrl-C: the parent catches it,
  cancels what has not started and ends the workers, so nothing is half-written (the parent
  alone writes results).
* ``ray``: an existing cluster (``address``, e.g. "ray://head:10001" or "auto"), or else a local
  instance that binds every port to 127.0.0.1 (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` is set
  before Ray starts: without it Ray listens on every interface) with no dashboard. On a cluster,
  forceguide must be installed on the nodes (the same version: results are compared by value).
"""
from __future__ import annotations

import math
import os
from typing import Any, Callable, Iterator, Mapping, Sequence

__all__ = ["make_backend", "LocalPool", "RayBackend", "failed_row", "default_workers"]

Trial = Mapping[str, Any]


def default_workers() -> int:
    """Every core this process may run on."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def failed_row(trial: Trial, error: str) -> dict[str, Any]:
    """The row of a trial whose worker died (the sweep adds its metrics, NaN)."""
    return {"trial": trial["id"], "scenario": trial["scenario"], "seed": trial["seed"],
            **trial["params"], "status": "failed", "error": error, "wall_time": math.nan}


def make_backend(name: str, *, workers: int | None = None, address: str | None = None):
    if name == "local":
        if address is not None:
            raise ValueError("--address applies to --backend ray only")
        return LocalPool(workers)
    if name == "ray":
        return RayBackend(workers, address)
    raise ValueError(f"backend must be 'local' or 'ray', got {name!r}")


def _ignore_sigint() -> None:
    from .runs import worker_init

    worker_init(ignore_sigint=True)  # and die with the parent


class LocalPool:
    def __init__(self, workers: int | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        self.workers = workers or default_workers()
        self._executor = None

    def run(self, todo: Sequence[Trial], fn: Callable[[Trial], dict]) -> Iterator[dict]:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        if not todo:
            return
        self._executor = ProcessPoolExecutor(max_workers=min(self.workers, len(todo)),
                                             mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_ignore_sigint)
        futures = {self._executor.submit(fn, t): t for t in todo}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died (e.g. out of memory)
                yield failed_row(futures[future], f"{type(exc).__name__}: {exc}")

    def close(self) -> None:
        if self._executor is None:
            return
        processes = list(getattr(self._executor, "_processes", {}).values())
        self._executor.shutdown(wait=False, cancel_futures=True)
        for process in processes:  # an interrupted sweep: end the trials still running
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join(timeout=5.0)
        self._executor = None


class RayBackend:
    def __init__(self, workers: int | None = None, address: str | None = None):
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # before Ray starts
        from forceguide.extras import require

        ray = require("ray", "the Ray sweep backend (--backend ray)")

        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            if address is not None:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers or default_workers(), include_dashboard=False,
                         _node_ip_address="127.0.0.1", log_to_driver=False)
        self.workers = int(ray.cluster_resources().get("CPU", 1)) if workers is None else workers
        self._pending: dict = {}

    def run(self, todo: Sequence[Trial], fn: Callable[[Trial], dict]) -> Iterator[dict]:
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        self._pending = {remote.remote(dict(t)): t for t in todo}
        while self._pending:
            ready, _ = ray.wait(list(self._pending), num_returns=1)
            for ref in ready:
                trial = self._pending.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:
                    yield failed_row(trial, f"{type(exc).__name__}: {exc}")

    def close(self) -> None:
        ray = self._ray
        for ref in list(self._pending):
            ray.cancel(ref, force=True)
        self._pending = {}
        if self._started:
            ray.shutdown()
