"""Shared fixtures: the thesis geometry and parameters, built from the core's defaults; and
:func:`require_extra`, which imports an optional extra's module for a test module."""
from __future__ import annotations

import importlib
import os
import sys
from types import ModuleType

import numpy as np
import pytest
from click.testing import CliRunner

import forceguide as fg


@pytest.fixture
def params() -> fg.ControllerParams:
    return fg.ControllerParams()


@pytest.fixture
def geometry() -> fg.Geometry:
    return fg.azimut3_geometry()


def contact_points(geometry: fg.Geometry, beta: np.ndarray) -> np.ndarray:
    """B_i = A_i + arm_side*arm*(-sin b, cos b), from the geometry's definition (4, 2)."""
    out = np.empty((4, 2))
    for i, w in enumerate(geometry.wheels):
        out[i] = (w.axis_x - w.arm_side * w.arm * np.sin(beta[i]),
                  w.axis_y + w.arm_side * w.arm * np.cos(beta[i]))
    return out


def arm_signed(geometry: fg.Geometry) -> np.ndarray:
    return np.array([w.arm_side * w.arm for w in geometry.wheels])


def cli_runner() -> CliRunner:
    """stdout and stderr apart (click 8.1 needs mix_stderr=False; 8.2 always separates them)."""
    try:
        return CliRunner(mix_stderr=False)
    except TypeError:
        return CliRunner()


def extras_expected() -> set[str]:
    """The optional extras this test run must have: where `make` installs them (the ROS 2 wheels
    exist for CPython 3.11 only; Ray for every supported Python). FORCEGUIDE_TEST_EXTRAS (a comma
    list, possibly empty) overrides it, e.g. for a run in a reduced environment."""
    chosen = os.environ.get("FORCEGUIDE_TEST_EXTRAS")
    if chosen is not None:
        return {e.strip() for e in chosen.split(",") if e.strip()}
    return {"ros", "ray"} if sys.version_info[:2] == (3, 11) else {"ray"}


def require_extra(module: str, extra: str) -> ModuleType:
    """Import ``module`` of ``extra`` for the calling test module. Missing where the extra is
    expected: the suite fails with a message (a vanished test is not a passed one). Missing
    elsewhere: the module is skipped, and the reason shows in the summary (pytest -ra)."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        reason = (f"{module} is not installed (the '{extra}' extra: pip install "
                  f"'forceguide[{extra}]'): {exc}")
        if extra in extras_expected():
            pytest.fail(f"{reason}; it is expected on Python {sys.version_info.major}."
                        f"{sys.version_info.minor} (set FORCEGUIDE_TEST_EXTRAS to change that)",
                        pytrace=False)
        pytest.skip(reason, allow_module_level=True)
