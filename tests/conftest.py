"""Shared fixtures: the thesis geometry and parameters, built from the core's defaults."""
from __future__ import annotations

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
