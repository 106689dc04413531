"""Run-folder writing and the metrics every scenario reports."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from forceguide.experiments import metrics, runs


def test_delay_of_a_shifted_signal_is_found():
    dt = 1e-3
    t = np.arange(0, 5, dt)
    truth = np.sin(2 * np.pi * 0.7 * t) + 0.5 * np.sin(2 * np.pi * 2.3 * t)
    late = np.roll(truth, 7)
    late[:7] = truth[0]
    assert metrics.delay_by_xcorr(truth, late, dt) == pytest.approx(0.007)
    assert metrics.delay_by_xcorr(late, truth, dt) == pytest.approx(-0.007)


def test_nrmse_and_correlation_closed_forms():
    truth = np.array([1.0, -1.0, 1.0, -1.0])
    assert metrics.nrmse(truth * 1.1, truth) == pytest.approx(0.1)
    assert metrics.correlation(truth * 3 + 2, truth) == pytest.approx(1.0)
    assert metrics.correlation(-truth, truth) == pytest.approx(-1.0)
    assert math.isnan(metrics.nrmse(truth, np.zeros(4)))


def test_json_is_strict_and_numpy_free(tmp_path):
    path = runs.write_json(tmp_path / "s.json", {"a": np.float64(1.5), "b": np.arange(3), "c": math.inf,
                                                  "d": np.bool_(True)})
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": True}


def test_a_failed_write_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with runs.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_written_files_are_readable_like_any_other(tmp_path):
    import os
    import stat

    path = runs.write_json(tmp_path / "s.json", {"a": 1})
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
