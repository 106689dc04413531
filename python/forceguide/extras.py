"""Optional extras: what a plain ``pip install forceguide`` lacks, and the sentence that says so.

The core, the simulator, the scenarios, sweeps on the local pool, their reports, replays and bags
need nothing beyond the runtime dependencies. Two features need an extra: the ROS 2 graph
(``forceguide[ros]``: rclpy and the message packages, CPython 3.11 wheels) and the Ray sweep
backend (``forceguide[ray]``). A command that needs a missing one exits with status 2 and names
the extra to install (the CLI turns :class:`MissingExtra` into that message).
"""
from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingExtra", "EXTRAS", "require", "missing_extra_for"]

#: extra -> the top-level modules it provides (the first one stands for the extra)
EXTRAS: dict[str, tuple[str, ...]] = {
    "ros": ("rclpy", "rcl_interfaces", "std_msgs", "geometry_msgs", "sensor_msgs", "nav_msgs",
            "diagnostic_msgs", "yaml"),
    "ray": ("ray",),
}


class MissingExtra(RuntimeError):
    """A feature needs an optional extra that is not installed."""

    def __init__(self, extra: str, feature: str, missing: str):
        self.extra, self.feature, self.missing = extra, feature, missing
        where = " (ROS 2 Kilted wheels, CPython 3.11 only)" if extra == "ros" else ""
        super().__init__(f"{feature} needs the '{extra}' extra, which is not installed "
                         f"(no module {missing!r}): pip install 'forceguide[{extra}]'{where}")


def missing_extra_for(exc: ImportError, feature: str) -> MissingExtra | None:
    """The MissingExtra an ImportError of an extra's module amounts to (None: not an extra's)."""
    top = (exc.name or "").split(".")[0]
    for extra, modules in EXTRAS.items():
        if top in modules:
            return MissingExtra(extra, feature, top)
    return None


def require(module: str, feature: str) -> ModuleType:
    """Import ``module`` of an extra, or raise MissingExtra naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        error = missing_extra_for(exc, feature)
        if error is None:
            raise
        raise error from exc
