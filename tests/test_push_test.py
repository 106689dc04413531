"""Push test (thesis fig. 4.13): the estimator against the applied wrench, in closed loop.

The bounds are the issue's: in the Mode-1 window (wheels parallel, see push_test's docstring)
the forward force's delay is at most the thesis's 10 ms and its NRMSE at most 15 %. The other
windows are checked for what physics says they must show, so that nothing is hidden by the
choice of window."""
from __future__ import annotations

import json

import numpy as np
import pytest

import forceguide as fg
from forceguide.experiments import push_test
from forceguide.sim.people import ScriptedPush, Segment


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    return push_test.run(tmp_path_factory.mktemp("push_test"), seed=0)


def test_default_script_meets_the_bounds_in_mode_1(default_run):
    s = default_run.summary
    m1 = s["windows"]["mode1"]
    assert s["bounds"]["window"] == "mode1" and s["bounds"]["met"] is True
    assert 0.0 <= m1["fx"]["delay_s"] <= 0.010
    assert m1["fx"]["nrmse"] <= 0.15
    assert m1["fx"]["correlation"] > 0.98
    assert m1["fx"]["gain"] == pytest.approx(1.0, abs=0.05)
    # the window covers every Mode-1 push of the script and never leaves Mode 1
    assert m1["modes"] == [1] and m1["start"] < 4.0 and m1["stop"] == pytest.approx(s["duration_s"])
    assert [c["to"] for c in s["events"]["mode_changes"]] == [1]


def test_issue_11_targets_are_reported_against_the_windows(default_run):
    s = default_run.summary
    t, w = s["targets"], s["windows"]
    assert {k: v["max"] for k, v in t.items()} == {"mode1_fx_nrmse": 0.05, "all_fx_nrmse": 0.15,
                                                   "fx_delay_s": 0.010}
    assert t["mode1_fx_nrmse"]["value"] == w["mode1"]["fx"]["nrmse"]
    assert t["all_fx_nrmse"]["value"] == w["all"]["fx"]["nrmse"]
    # every sample after the first push (Mode 3, the wheels turning to Mode 1, Mode 1) within
    # 15 % of the applied force: the target the issue set against 16.4 % before it
    assert t["all_fx_nrmse"]["met"] is True and w["all"]["fx"]["nrmse"] <= 0.15
    assert t["fx_delay_s"]["met"] is True
    for v in t.values():
        assert v["met"] == (v["value"] <= v["max"] + 1e-9)


def test_the_other_windows_show_what_the_wheels_can_sense(default_run):
    s = default_run.summary
    w = s["windows"]
    log = np.load(default_run.out_dir / "timeseries.npz")
    t, est, true = log["t"], log["wrench_est"], log["wrench_true"]
    status = log["status"].astype(int)
    # Mode 3 (rotation in place): a pure torque is carried by the rolling forces only
    assert w["mode3"]["tz"]["gain"] == pytest.approx(1.0, abs=0.15)
    assert w["mode3"]["tz"]["correlation"] > 0.95
    assert abs(w["mode3"]["tz"]["delay_s"]) <= 0.010
    # Mode 1: a lateral force passes through the steering axes (not observable) ...
    assert w["mode1"]["fy"]["nrmse"] > 0.9 and abs(w["mode1"]["fy"]["gain"]) < 0.1
    # ... and is now reported as unknown, never a guess (issue 11): 0, its bit clear
    mode1 = t >= w["mode1"]["start"]
    assert np.all(est[mode1, 1] == 0.0) and not np.any(log["observable"][mode1] & fg.AXIS_FY)
    # ... while the torque is sensed whole: the statics G(beta, rho) now model the tyres'
    # share, which made the thesis's statics read about half of it (old bound: 0.3 < gain < 0.8).
    x, y = true[mode1, 2], est[mode1, 2]
    assert np.dot(x, y) / np.dot(x, x) == pytest.approx(1.0, abs=0.1)
    assert np.corrcoef(x, y)[0, 1] > 0.95
    # ... and while the ICR slews (STATUS_STEERING) too: the estimator removes the tyre fight it
    # makes (before, its rms error was the larger and the Controller held its last wrench)
    slewing = mode1 & (status & fg.STATUS_STEERING != 0)
    assert slewing.sum() > 500
    rms = lambda m: np.sqrt(np.mean((est[m, 2] - true[m, 2]) ** 2))  # noqa: E731
    assert rms(slewing) < 0.15 * np.sqrt(np.mean(true[slewing, 2] ** 2)) + 0.1
    assert np.all(log["wrench_used"][mode1] == est[mode1])
    # The wheels turning under the first push, at rest: they roll only as their steering makes
    # them (the odometry removes it) and the estimator removes the steering's own inertia, so the
    # Controller acts on the live estimate, within 10 % of the 8 N push (before: the estimate of
    # the switch, held); its torque is no evidence of a turn for the push intent (STEERING)
    turning = (t > s["events"]["mode1_at"]) & (t < w["mode1"]["start"])
    assert np.all(status[turning] & fg.STATUS_STEERING)
    assert np.all(log["wrench_used"][turning] == est[turning])
    assert np.sqrt(np.mean((est[turning, 0] - true[turning, 0]) ** 2)) < 0.1 * 8.0
    assert w["all"]["fx"]["nrmse"] > w["mode1"]["fx"]["nrmse"]


def test_pushes_from_anywhere_are_estimated_forward(default_run):
    segments = {s["label"]: s for s in default_run.summary["segments"]}
    for label in ("forward ramp to 12 N", "forward impulse 15 N", "pull at the front-right corner",
                  "push on the left side"):
        seg = segments[label]
        assert seg["modes"] == [1]
        assert seg["mean_estimate"][0] == pytest.approx(seg["mean_true"][0], rel=0.05), label
    for label in ("pull at the front-right corner", "push on the left side",
                  "torque step 2.5 N m while moving"):
        seg = segments[label]
        assert np.sign(seg["mean_estimate"][2]) == np.sign(seg["mean_true"][2]) != 0, label


def test_run_folder_and_summary(default_run):
    out = default_run.out_dir
    for name in ("summary.json", "timeseries.npz", "timeseries.csv", "push_wrench.png",
                 "push_velocity.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    assert s["scenario"] == "push-test" and s["seed"] == 0 and s["wrench_source"] == "estimate"
    assert s["config_source"].startswith("defaults")
    assert s["sim"]["physics_timestep"] == pytest.approx(1e-3)
    assert s["sim"]["control_rate_hz"] == pytest.approx(1000.0)
    assert s["timing"]["real_time_factor"] > 1.0
    assert set(s["window_definitions"]) == {"all", "mode3", "reorientation", "mode1"}
    log = np.load(out / "timeseries.npz")
    assert log["t"].shape == (20000,) and log["wrench_est"].shape == (20000, 3)
    assert default_run.name == "push-test" and len(default_run.lines) >= 3


def test_a_push_ahead_from_rest_is_estimated_forward_then_close_to_the_truth(tmp_path):
    r = push_test.run(tmp_path, seed=1, script="forward", duration=2.5, figures=False)
    s = r.summary
    log = np.load(tmp_path / "timeseries.npz")
    est, true = log["wrench_est"], log["wrench_true"]
    ev = s["events"]
    # Mode 3 (tangent wheels): the push's direction is sensed -- enough for the FSM
    k = int(round(ev["mode1_at"] / 1e-3))  # the tick Mode 1 is chosen
    first = int(round(ev["first_push"] / 1e-3))
    assert ev["first_push"] < ev["mode1_at"] < ev["first_push"] + 0.5
    assert np.all(est[first:k, 0] > -0.05)  # never backwards
    # chosen only after the force has stayed above C_tf for c_dwell (issue 11), counting the
    # tick it crossed
    params = fg.ControllerParams()
    crossed = first + int(np.argmax(np.hypot(est[first:, 0], est[first:, 1]) > params.mode_selector.c_tf))
    assert np.all(np.hypot(est[crossed:k + 1, 0], est[crossed:k + 1, 1]) > params.mode_selector.c_tf)
    assert (k - crossed + 1) * 1e-3 == pytest.approx(params.mode_selector.c_dwell)
    # no longer biased low (old: < 0.6 of the push, the tyres carrying two thirds of it): the
    # statics G(beta, rho) model their share (issue 11)
    assert 0.6 * true[k, 0] < est[k, 0] < 1.05 * true[k, 0]
    assert 0.0 < abs(est[k, 1]) < 0.2 * est[k, 0]  # mostly forward: Mode 1 (not 2) is chosen
    # Mode 1 (parallel wheels) from near rest: within 10 % of the 10 N push
    a = int(round(ev["aligned_at"] / 1e-3))
    window = slice(a, a + 500)
    assert np.mean(est[window, 0]) == pytest.approx(10.0, rel=0.10)
    assert np.max(log["twist"][window, 0]) < 0.4  # still slow: it has just set off


# Found by this test: a return to Mode 3 at the standstill re-steered the offset wheels, whose
# steering-coupled spin entered eq. 4.3 as platform acceleration. Fixed in the core (the coupled
# spin is removed from the acceleration; a zero-twist deadband holds the wheels at rest).
def test_left_alone_after_a_push_the_platform_stays_at_rest(tmp_path):
    r = push_test.run(tmp_path, seed=0, script="forward", tail=12.0, figures=False)
    log = np.load(tmp_path / "timeseries.npz")
    speed = np.hypot(log["twist"][:, 0], log["twist"][:, 1])
    after = log["t"] >= 4.0  # the push ends at 4 s
    rest = after & (np.cumsum(after & (speed < 0.02)) > 0)  # from the first standstill on
    assert rest.sum() > 5000
    # at rest, nobody pushing: back to Mode 3 once, and no motion (the log's wrench_est is the
    # raw estimate, which may still swing while the Controller holds its wrench: not asserted)
    assert [(c["from"], c["to"]) for c in r.summary["events"]["mode_changes"]] == [(3, 1), (1, 3)]
    pose = log["pose"][rest]
    assert np.hypot(*(pose[-1, :2] - pose[0, :2])) < 0.005
    assert np.max(speed[rest]) < 0.02 and np.max(np.abs(log["twist"][rest, 2])) < 0.02


def test_same_seed_same_summary(tmp_path):
    a = push_test.run(tmp_path / "a", seed=7, script="forward", duration=1.5, figures=False)
    b = push_test.run(tmp_path / "b", seed=7, script="forward", duration=1.5, figures=False)
    strip = lambda s: {k: v for k, v in s.items() if k != "timing"}  # noqa: E731
    assert json.dumps(strip(a.summary), sort_keys=True) == json.dumps(strip(b.summary), sort_keys=True)
    la, lb = np.load(tmp_path / "a" / "timeseries.npz"), np.load(tmp_path / "b" / "timeseries.npz")
    assert all(np.array_equal(la[k], lb[k]) for k in la.files)


@pytest.mark.parametrize("options, match", [
    ({"duration": -1.0}, "duration"),
    ({"duration": 0.0}, "duration"),
    ({"tail": -0.5}, "tail"),
    ({"rise": float("nan")}, "rise"),
    ({"script": "sideways"}, "script"),
    ({"script": []}, "script"),
    ({"script": ["not a segment"]}, "Segment"),
    ({"align_tol_deg": 0}, "align_tol_deg"),
    ({"speed": 3}, "unknown push-test option"),
])
def test_bad_options_raise_value_error(tmp_path, options, match):
    with pytest.raises(ValueError, match=match):
        push_test.run(tmp_path, **options)
    assert not (tmp_path / "summary.json").exists()


def test_bad_seed_raises(tmp_path):
    with pytest.raises(ValueError, match="seed"):
        push_test.run(tmp_path, seed=-1)


def test_scripted_segments_rise_smoothly_and_overlapping_pushes_add():
    step = Segment(1.0, 2.0, force=(4.0, 0.0), rise=0.2)
    assert step.scale(1.0) == 0.0 and step.scale(1.1) == pytest.approx(0.5) and step.scale(1.5) == 1.0
    assert step.scale(1.9) == pytest.approx(0.5)
    script = ScriptedPush([step, Segment(1.4, 1.6, torque=2.0)])
    push = script(1.5, None)
    assert tuple(push.force) == (4.0, 0.0, 0.0) and tuple(push.torque) == (0.0, 0.0, 2.0)
    assert script(1.5, None) is push  # unchanged push, same object: no per-tick update
    assert script(0.5, None) is None and script(2.0, None) is None
    with pytest.raises(ValueError, match="different points"):
        ScriptedPush([step, Segment(1.5, 3.0, force=(1.0, 0.0), point=(0.2, 0.0, 0.1))])
    with pytest.raises(ValueError, match="rise"):
        Segment(0.0, 0.3, force=(1.0, 0.0), rise=0.2)
