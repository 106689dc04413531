"""Path following (thesis section 4.6.1): the 5 m S path, pushed by the simulated person once
with the estimated wrench driving the Controller and once with the applied wrench.

Deviation bound: 0.25 m, the chassis's half-width -- the line drawn on the floor stays under
the platform all along (the thesis's fig. 4.12 shows the participants' trajectories about as
far from the reference). Measured here (seeds 0-4): max 0.047-0.048 m with the estimate, 0.048 m
with the applied wrench (0.13-0.14 m with the estimate while it was held as the ICR slewed)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from forceguide.experiments import path_following
from forceguide.sim.people import PathFollowerParams, s_path

HALF_WIDTH = 0.25  # [m] chassis half-width (SimParams.chassis_half_y)


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    return path_following.run(tmp_path_factory.mktemp("path"), seed=0)


# Found with issue 11 and reported: with the estimate driving, the person's continual steering
# kept the ICR slewing, and the Controller acted on a held, stale wrench (STATUS_STEERING on 89 %
# of the ticks, seed 0: backing up at 0.43 m/s while pushed forward, 0.59 m off the path). Since
# issue 12's "the forward force stays live while the ICR slews" the path is completed; the person
# still needs more torque with the estimate than with the sensor (see the xfail below).
@pytest.mark.parametrize("source", ["estimate", "truth"])
def test_the_path_is_completed_with_both_wrench_sources(trial, source):
    r = trial.summary["runs"][source]
    assert r["wrench_source"] == source
    assert r["stopped"] and r["reached_end"], r["end_reason"]
    assert 15.0 < r["completion_time"] < 40.0
    assert r["end_distance"] < 0.3
    assert r["deviation"]["max"] < HALF_WIDTH
    assert r["deviation"]["mean"] < 0.1
    assert r["motion"]["min_forward_speed_after_5s"] > 0.0  # never stalls or backs up
    assert [c["to"] for c in r["motion"]["mode_changes"]] == [1]


def test_the_estimate_driven_run_follows_as_close_as_the_sensor_driven_one(trial):
    # Changed by design (the sensor-driven run followed closer: 0.05 against 0.13 m): with the
    # tyre fight of a moving ICR removed, nothing is held while it slews, and the estimate
    # drives the platform as the six-axis sensor does (seed 0: 0.048 and 0.047 m).
    runs = trial.summary["runs"]
    assert runs["truth"]["deviation"]["max"] < 0.1
    assert runs["estimate"]["deviation"]["max"] < runs["truth"]["deviation"]["max"] + 0.02


@pytest.mark.parametrize("source", ["estimate", "truth"])
def test_in_mode_1_the_torque_is_sensed_whole(trial, source):
    # Before issue 11 about half of a torque was sensed in Mode 1 (0.35 < gain < 0.75: the
    # tyres carry the rest, which the thesis's statics ignore); the statics G(beta, rho) now
    # model the tyres' share (docs/physics.md). Measured on every Mode-1 tick: the ICR slews on
    # most of them, and the estimator removes the tyre fight that makes.
    log = np.load(trial.out_dir / ("timeseries.npz" if source == "estimate" else "timeseries_truth.npz"))
    used = log["mode"] == 1
    x, y = log["wrench_true"][used, 2], log["wrench_est"][used, 2]
    assert used.sum() > 1000
    assert np.dot(x, y) / np.dot(x, x) == pytest.approx(1.0, abs=0.1)
    assert np.corrcoef(x, y)[0, 1] > 0.95


def test_with_the_torque_sensed_whole_the_estimate_needs_no_more_torque(trial):
    # Before issue 11 the person had to twist harder with the estimate (effort ratio > 1.5),
    # because about half of a torque was sensed; sensed whole, it should not (see above). A
    # strict xfail while the torque was held as the ICR slewed (1.67 x, 0.12 s at the limit).
    runs = trial.summary["runs"]
    assert trial.summary["comparison"]["torque_effort_ratio_estimate_over_truth"] < 1.5
    assert runs["estimate"]["person"]["time_at_torque_limit"] == 0.0


def test_run_folder_and_summary(trial):
    out = trial.out_dir
    for name in ("summary.json", "timeseries.npz", "timeseries.csv", "timeseries_truth.npz",
                 "timeseries_truth.csv", "path_trajectories.png", "path_wrench.png",
                 "path_wrench_velocity.png", "path_velocity.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    assert s["scenario"] == "path" and s["seed"] == 0
    assert s["path"]["polyline_length"] == pytest.approx(5.0, abs=1e-3)
    assert s["path"]["followable_in_mode1"] is True
    assert s["sim"]["control_rate_hz"] == pytest.approx(1000.0)
    assert s["timing"]["estimate"]["real_time_factor"] > 1.0
    assert s["files"]["timeseries"] == {"estimate": ["timeseries.npz", "timeseries.csv"],
                                        "truth": ["timeseries_truth.npz", "timeseries_truth.csv"]}
    est = np.load(out / "timeseries.npz")
    assert str(json.loads(json.dumps(s))["runs"]["estimate"]["wrench_source"]) == "estimate"
    assert est["t"][-1] == pytest.approx(s["runs"]["estimate"]["t_stop"] - 1e-3, abs=1e-9)
    assert len(trial.lines) == 4


def test_s_path_is_five_metres_of_smooth_turns_above_the_mode1_radius():
    path = s_path()
    assert path.length == pytest.approx(5.0, abs=1e-4)
    assert path.points[0].tolist() == [0.0, 0.0]
    assert np.max(np.abs(path.curvature)) == pytest.approx(1 / 1.25, rel=1e-3)
    assert 1.0 / np.max(np.abs(path.curvature)) > 0.5  # Mode-1 minimum turning radius
    seg = np.diff(path.points, axis=0)
    heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    assert heading[0] == 0.0 and heading[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.max(np.abs(np.diff(heading))) < 0.02  # no kink at the junctions
    assert np.max(heading) == pytest.approx(math.pi / 2, abs=0.01)  # chords of a quarter turn
    with pytest.raises(ValueError, match="exceed"):
        s_path(radius=2.0)
    # local projection: a point near the start is not projected onto another part of the path
    assert path.project((0.3, 0.05), near=0.3)[0] == pytest.approx(0.3, abs=1e-6)


def test_same_seed_same_summary(tmp_path):
    kw = dict(time_limit=3.0, sources=("estimate",), figures=False)
    a = path_following.run(tmp_path / "a", seed=4, **kw)
    b = path_following.run(tmp_path / "b", seed=4, **kw)
    c = path_following.run(tmp_path / "c", seed=5, **kw)
    strip = lambda s: json.dumps({k: v for k, v in s.items() if k != "timing"}, sort_keys=True)  # noqa: E731
    assert strip(a.summary) == strip(b.summary)
    assert strip(a.summary) != strip(c.summary)  # the person's seeded draws differ
    run = a.summary["runs"]["estimate"]
    assert run["stopped"] is False and run["completion_time"] is None and not run["reached_end"]
    assert "not completed" in a.lines[0]


@pytest.mark.parametrize("options, match", [
    ({"time_limit": -5.0}, "time_limit"),
    ({"time_limit": float("inf")}, "time_limit"),
    ({"sources": ("estimate", "sensor")}, "sources"),
    ({"sources": ()}, "sources"),
    ({"person": {"walking_speed": 1.0}}, "person"),
    ({"person": {"speed": -0.3}}, "speed"),
    ({"person": PathFollowerParams(max_torque=0.0)}, "max_torque"),
    ({"path": {"radius": 3.0}}, "exceed"),
    ({"path": {"curvature": 1.0}}, "path"),
    ({"stop_speed": 0.0}, "stop_speed"),
    ({"duration": 10.0}, "unknown path option"),
])
def test_bad_options_raise_value_error(tmp_path, options, match):
    with pytest.raises(ValueError, match=match):
        path_following.run(tmp_path, **options)
    assert not (tmp_path / "summary.json").exists()
