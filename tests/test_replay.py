"""Replay of recordings: the shipped example, malformed inputs, atomic output."""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_runner

from forceguide import _core
from forceguide.cli import main
from forceguide.config import load_config
from forceguide.replay import (INPUT_COLUMNS, OUTPUT_COLUMNS, ReplayError, read_recording,
                               replay, run_recording)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "recording_push_turn_release.csv"


def load_generator():
    spec = importlib.util.spec_from_file_location("make_recording", ROOT / "examples" / "make_recording.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def read_output(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == OUTPUT_COLUMNS
    data = np.asarray(rows[1:], dtype=float)
    return {name: data[:, j] for j, name in enumerate(OUTPUT_COLUMNS)}


@pytest.fixture(scope="module")
def example_output(tmp_path_factory) -> tuple[object, dict[str, np.ndarray]]:
    out = tmp_path_factory.mktemp("replay") / "out.csv"
    summary = replay(EXAMPLE, out, load_config())
    return summary, read_output(out)


def small_recording(rows: int = 20) -> list[list[str]]:
    """A header and `rows` rows at rest, 1 kHz, at the Mode 3 wheel angles."""
    steer = [-math.pi / 4, math.pi / 4, -math.pi / 4, math.pi / 4]
    lines = [list(INPUT_COLUMNS)]
    for k in range(rows):
        lines.append([f"{k / 1000:.3f}"] + ["0.0"] * 4 + [f"{a:.6f}" for a in steer] + ["0.0"] * 4)
    return lines


def write_rows(path: Path, rows: list[list[str]]) -> Path:
    path.write_text("\n".join(",".join(r) for r in rows) + "\n")
    return path


# ---------------------------------------------------------------------------- the example


def test_example_replays_push_turn_release(example_output):
    summary, out = example_output
    assert summary.rows == 12001 and summary.duration == pytest.approx(12.0)
    assert summary.sample_rate_hz == pytest.approx(1000.0)
    assert summary.fault_rows == 0 and not out["faults"].any()
    t, mode = out["t"], out["mode"]
    assert mode[0] == 3, "starts in Mode 3"
    assert set(mode[(t > 1.5) & (t < 9.0)]) == {1}, "the forward push selects Mode 1"
    held = (t > 2.5) & (t < 3.9)
    assert np.median(out["fx"][held]) == pytest.approx(12.0, rel=0.05)
    # v_max (Vymax), from 3.0 s rather than 2.5 s: motion now waits for the wheels to reconfigure
    # at rest (about 2.0 s) and the executed speed follows through MotionControl's two 50 ms
    # lags (issue 11)
    saturated = (t > 3.0) & (t < 3.9)
    assert np.median(out["vx"][saturated]) == pytest.approx(0.5, rel=1e-5)  # 1e-6 before: the ICR,
    # live on the estimated torque while it slews, is a hair off straight
    turning = (t > 5.5) & (t < 6.9)
    assert np.median(out["tz"][turning]) == pytest.approx(3.0, rel=0.05)
    assert np.median(out["wz"][turning]) == pytest.approx(3.0 / 30.0, rel=0.05)  # T / D_RTF, left
    # MotionAssistance saturates exactly at v_max; the executed vx may pass it by a hair (issue
    # 11): MotionControl smooths the speed along the ICR, sqrt(v^2 + (wz L_c)^2), and while wz
    # falls at the release the lagged speed on the sphere exceeds the target's, so the bound is
    # the largest speed on the sphere, sqrt(v_max^2 + (peak wz L_c)^2)
    assert out["user_vx"].max() == pytest.approx(0.5, rel=1e-12)
    l_c = load_config().kinematics.icr_length_scale
    assert 0.5 <= summary.peak_vx <= math.hypot(0.5, summary.peak_wz * l_c) and summary.peak_wz < 0.11


# Split from the test above. Found at 866a06f: after the release the torque was held for 2.5 s
# while the ICR slewed back, and the forward force swung between -19 and +24 N (eq. 4.3
# compensated a 5 ms drive, the recording's platform lagged 50 ms). Passes since the estimate
# stays live while the ICR slews (its tyre fight removed) and the recording's platform is the
# drive the controller models (5 ms).
def test_example_stops_after_the_release_and_returns_to_mode_3(example_output):
    _, out = example_output
    t, mode = out["t"], out["mode"]
    assert mode[-1] == 3, "ends in Mode 3"
    # release complete at 7.3 s; from v_max the speed decays to the standstill limit (0.02 m/s)
    # in (M/D) ln(0.5/0.02) = 3.6 s, 10.9 s, but the last consistent push is now held while the
    # ICR slews back to straight (issue 11, ~0.2 s): stopped by 11.5 s, no longer by 11.0 s
    assert np.all(out["vx"][t > 11.5] == 0.0), "stopped after the release"


def test_replay_reproduces_the_closed_loop_that_made_the_example(example_output):
    # The recording's steering angles follow the controller's commands through a 5 ms lag:
    # replaying it must give back the very commands that drove the simulation.
    _, out = example_output
    recording = read_recording(EXAMPLE)
    gain = 1.0 - math.exp(-1e-3 / 0.005)
    steer = recording["steer_angle"]
    commands = np.column_stack([out[f"steer_cmd_{i}"] for i in range(4)])
    predicted = steer[:-1] + gain * (commands[:-1] - steer[:-1])
    assert np.max(np.abs(predicted - steer[1:])) < 1e-5  # the file's angle resolution


def test_shipped_recording_is_up_to_date_with_its_generator():
    generator = load_generator()
    assert generator.to_csv(generator.simulate()) == EXAMPLE.read_text(), (
        "examples/recording_push_turn_release.csv is stale: run examples/make_recording.py")


def test_extra_columns_are_ignored_and_order_is_free(tmp_path):
    rows = small_recording()
    rows[5][1] = "0.5"  # a torque blip on wheel 0
    order = list(reversed(range(len(INPUT_COLUMNS))))
    shuffled = [[r[j] for j in order] + ["extra"] for r in rows]
    shuffled[0][-1] = "comment"
    a = replay(write_rows(tmp_path / "a.csv", rows), tmp_path / "a_out.csv")
    b = replay(write_rows(tmp_path / "b.csv", shuffled), tmp_path / "b_out.csv")
    assert (tmp_path / "a_out.csv").read_text() == (tmp_path / "b_out.csv").read_text()
    assert a == b


def test_one_row_recording_uses_the_configured_rate(tmp_path):
    summary = replay(write_rows(tmp_path / "one.csv", small_recording(1)), tmp_path / "out.csv")
    assert summary.rows == 1 and summary.fault_rows == 0


def test_blank_lines_are_skipped_and_lines_counted(tmp_path):
    path = tmp_path / "blank.csv"
    rows = small_recording(4)
    rows[3][2] = "oops"
    text = "\n".join(",".join(r) for r in rows[:2]) + "\n\n" + "\n".join(",".join(r) for r in rows[2:])
    path.write_text(text + "\n")
    with pytest.raises(ReplayError, match=r"row 3 \(line 5\), column steer_torque_1: 'oops'"):
        read_recording(path)


# ---------------------------------------------------------------------- malformed inputs


def _drop_column(rows, name):
    j = rows[0].index(name)
    return [r[:j] + r[j + 1:] for r in rows]


def _set(rows, row, column, value):
    rows = [list(r) for r in rows]
    rows[row][rows[0].index(column)] = value
    return rows


MALFORMED = {
    "missing column": (lambda r: _drop_column(r, "steer_angle_2"), ["lacks column(s) steer_angle_2"]),
    "unparsable value": (lambda r: _set(r, 3, "wheel_speed_1", "1.2.3"),
                         ["row 3 (line 4)", "column wheel_speed_1", "'1.2.3' is not a number"]),
    "empty value": (lambda r: _set(r, 2, "steer_angle_0", ""), ["row 2 (line 3)", "column steer_angle_0"]),
    "nan value": (lambda r: _set(r, 7, "steer_torque_3", "nan"),
                  ["row 7 (line 8)", "column steer_torque_3", "not a finite number"]),
    "inf value": (lambda r: _set(r, 9, "wheel_speed_0", "-inf"), ["row 9 (line 10)", "column wheel_speed_0"]),
    "nan time": (lambda r: _set(r, 4, "t", "NaN"), ["row 4 (line 5)", "column t"]),
    "repeated time": (lambda r: _set(r, 6, "t", r[5][0]),
                      ["row 6 (line 7)", "column t", "does not increase"]),
    "decreasing time": (lambda r: _set(r, 2, "t", "-1"), ["row 2 (line 3)", "column t"]),
    "short row": (lambda r: r[:4] + [r[4][:5]] + r[5:], ["row 4 (line 5)", "column", "missing value"]),
    "empty file": (lambda r: [], ["empty file"]),
    "header only": (lambda r: r[:1], ["no data rows"]),
    "duplicate column": (lambda r: [x + [x[1]] for x in r[:1]] + [x + ["0"] for x in r[1:]],
                         ["repeats column(s) steer_torque_0"]),
}


@pytest.mark.parametrize("kind", MALFORMED)
def test_malformed_input_exits_2_naming_row_and_column(tmp_path, kind):
    corrupt, fragments = MALFORMED[kind]
    rows = corrupt(small_recording())
    source = tmp_path / "in.csv"
    source.write_text("\n".join(",".join(r) for r in rows) + ("\n" if rows else ""))
    out = tmp_path / "out.csv"
    result = cli_runner().invoke(main, ["replay", str(source), "--out", str(out)])
    assert result.exit_code == 2, result.output
    for fragment in fragments:
        assert fragment in result.stderr
    assert str(source) in result.stderr
    assert "Traceback" not in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"], "no output, no temporary"


@pytest.mark.parametrize("kind", ["nan value", "missing column", "repeated time"])
def test_failure_leaves_an_existing_output_untouched(tmp_path, kind):
    corrupt, _ = MALFORMED[kind]
    source = write_rows(tmp_path / "in.csv", corrupt(small_recording()))
    out = tmp_path / "out.csv"
    out.write_text("previous results\n")
    result = cli_runner().invoke(main, ["replay", str(source), "--out", str(out)])
    assert result.exit_code == 2
    assert out.read_text() == "previous results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "out.csv"]


def test_unreadable_input_exits_2(tmp_path):
    result = cli_runner().invoke(main, ["replay", str(tmp_path / "absent.csv"), "--out",
                                       str(tmp_path / "out.csv")])
    assert result.exit_code == 2 and "cannot read" in result.stderr and "absent.csv" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_failure_while_writing_leaves_no_partial_file(tmp_path, monkeypatch):
    source = write_rows(tmp_path / "in.csv", small_recording())
    out = tmp_path / "out.csv"
    out.write_text("previous results\n")

    def broken_savetxt(handle, *args, **kwargs):
        handle.write("t,fx\n0,")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savetxt", broken_savetxt)
    with pytest.raises(ReplayError, match="No space left"):
        replay(source, out)
    assert out.read_text() == "previous results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "out.csv"]


def test_output_may_not_overwrite_the_input(tmp_path):
    source = write_rows(tmp_path / "in.csv", small_recording())
    before = source.read_text()
    with pytest.raises(ReplayError, match="overwrite the input"):
        replay(source, source)
    assert source.read_text() == before


# ------------------------------------------------------------------------------- NaN rows


def test_nan_rows_are_rejected_by_default(tmp_path):
    source = write_rows(tmp_path / "in.csv", _set(small_recording(), 5, "steer_angle_1", "nan"))
    with pytest.raises(ReplayError, match=r"row 5 \(line 6\), column steer_angle_1"):
        replay(source, tmp_path / "out.csv")


def test_nan_rows_allowed_become_faulted_safe_stops(tmp_path):
    rows = small_recording(40)
    rows = _set(rows, 10, "steer_torque_2", "nan")
    rows = _set(rows, 11, "wheel_speed_0", "inf")
    source = write_rows(tmp_path / "in.csv", rows)
    out = tmp_path / "out.csv"
    result = cli_runner().invoke(main, ["replay", str(source), "--out", str(out), "--allow-nonfinite"])
    assert result.exit_code == 0, result.output
    assert "2 faulted rows" in result.stdout
    data = read_output(out)
    faults = data["faults"].astype(int)
    assert faults[9] == _core.FAULT_STEER_TORQUE and faults[10] == _core.FAULT_WHEEL_SPEED
    assert np.count_nonzero(faults) == 2
    assert data["vx"][9] == 0 and data["wz"][9] == 0
    assert np.all(np.isfinite(data["fx"]))


def test_nan_time_is_rejected_even_when_nonfinite_values_are_allowed(tmp_path):
    source = write_rows(tmp_path / "in.csv", _set(small_recording(), 3, "t", "nan"))
    with pytest.raises(ReplayError, match=r"row 3 \(line 4\), column t"):
        read_recording(source, allow_nonfinite=True)


def test_run_recording_matches_step_by_step(tmp_path):
    recording = read_recording(EXAMPLE)
    short = {k: v[:300] for k, v in recording.items()}
    batch = run_recording(short, load_config())
    controller = _core.Controller(load_config().to_params())
    for k in range(300):
        dt = 1e-3 if k == 0 else short["t"][k] - short["t"][k - 1]
        frame = _core.Frame(short["steer_torque"][k], short["steer_angle"][k], short["wheel_speed"][k])
        command = controller.step(frame, dt)
        assert batch["fx"][k] == command.estimate.wrench.fx
        assert int(batch["mode"][k]) == int(command.mode)


def test_a_byte_order_mark_is_no_error_in_a_recording_or_a_config(tmp_path):
    # issue 13: both were rejected ("lacks column t", "Invalid statement") by a Windows editor's BOM
    csv_bom = tmp_path / "bom.csv"
    csv_bom.write_text(EXAMPLE.read_text(encoding="utf-8"), encoding="utf-8-sig")
    plain = read_recording(EXAMPLE)
    np.testing.assert_array_equal(read_recording(csv_bom)["t"], plain["t"])
    toml_bom = tmp_path / "bom.toml"
    toml_bom.write_text("[motion_assistance]\nm_ttf = 12.0\n", encoding="utf-8-sig")
    assert load_config(toml_bom).motion_assistance.m_ttf == 12.0


def test_extreme_finite_values_are_faulted_rows_and_the_output_stays_finite(tmp_path):
    # issue 13: 1e308 wheel speeds once gave inf/NaN in the output and "0 faulted rows"
    rows = list(csv.reader(open(EXAMPLE, newline="")))
    rows[201][9], rows[202][9] = "1e308", "-1e308"  # wheel_speed_0 of two data rows
    path = tmp_path / "huge.csv"
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows[:1500])
    out = tmp_path / "out.csv"
    result = cli_runner().invoke(main, ["replay", str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "0 faulted rows" not in result.output and "faulted rows" in result.output
    values = np.genfromtxt(out, delimiter=",", skip_header=1)
    assert np.all(np.isfinite(values))
