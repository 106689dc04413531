"""The forceguide command: output of each subcommand and exit status 2 on user errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import cli_runner

from forceguide.cli import main
from forceguide.config import SECTIONS

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "recording_push_turn_release.csv"


def invoke(*args: str):
    return cli_runner().invoke(main, list(args))


def test_config_show_prints_every_section_and_the_geometry():
    result = invoke("config", "show")
    assert result.exit_code == 0, result.output
    for section in SECTIONS:
        assert f"[{section}]" in result.stdout
    assert "m_ttf" in result.stdout and "(table 4.2)" in result.stdout
    for name in ("front-left", "rear-left", "rear-right", "front-right"):
        assert name in result.stdout
    assert "0.1768" in result.stdout  # L_diag / sqrt(2): the steering axes
    assert "0.0903" in result.stdout and "wheel radius 0.08 m" in result.stdout


def test_config_show_reads_a_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[geometry]\nwheel_radius = 0.1\n")
    result = invoke("config", "show", "--config", str(path), "--json")
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["config_file"] == str(path)
    assert document["geometry"]["wheel_radius"] == 0.1


@pytest.mark.parametrize("text, fragment", [
    ("[motion_assistance]\nm_ttf = -1\n", "motion_assistance.m_ttf: must be > 0"),
    ("[estimator]\nc_ac = 1\n", "did you mean estimator.c_acc?"),
    ("[estimator\n", "malformed TOML"),
])
def test_config_errors_exit_2_without_traceback(tmp_path, text, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    result = invoke("config", "show", "--config", str(path))
    assert result.exit_code == 2
    assert fragment in result.stderr and str(path) in result.stderr
    assert "Traceback" not in result.output and result.stdout == ""


def test_missing_config_file_exits_2(tmp_path):
    result = invoke("replay", str(EXAMPLE), "--out", str(tmp_path / "o.csv"),
                    "--config", str(tmp_path / "missing.toml"))
    assert result.exit_code == 2 and "missing.toml" in result.stderr
    assert not (tmp_path / "o.csv").exists()


def test_config_docs_and_defaults_match_the_shipped_files():
    assert invoke("config", "docs").stdout == (ROOT / "docs" / "parameters.md").read_text()
    assert invoke("config", "defaults").stdout == (ROOT / "examples" / "default.toml").read_text()


def test_replay_prints_a_one_line_summary(tmp_path):
    out = tmp_path / "out.csv"
    result = invoke("replay", str(EXAMPLE), "--out", str(out), "--config",
                    str(ROOT / "examples" / "default.toml"))
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1 and "12001 rows" in lines[0] and "0 faulted rows" in lines[0]
    assert out.exists() and result.stderr == ""


def test_replay_warns_when_the_rate_differs_from_the_configuration(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text("[estimator]\nsample_rate_hz = 200\n")
    result = invoke("replay", str(EXAMPLE), "--out", str(tmp_path / "o.csv"), "--config", str(config))
    assert result.exit_code == 0 and "warning" in result.stderr and "200 Hz" in result.stderr


def test_demo_writes_a_plot_and_a_summary(tmp_path):
    result = invoke("demo", "--out", str(tmp_path / "demo"), "--recording", str(EXAMPLE))
    assert result.exit_code == 0, result.output
    for fragment in ("duration", "peak force", "peak torque", "time in mode 1", "time in mode 3",
                     "peak vx", "peak |wz|", "faults             none"):
        assert fragment in result.stdout
    png = tmp_path / "demo" / "demo.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "demo" / "replay.csv").exists()


def test_demo_finds_the_recording_from_the_repository(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = invoke("demo", "--out", str(tmp_path / "d"))
    assert result.exit_code == 0, result.output


def test_bench_prints_what_the_bench_module_returns(monkeypatch):
    import forceguide.bench

    monkeypatch.setattr(forceguide.bench, "run",
                        lambda json_output, ros, sweep, sim: {"controller": {"tick_ns": 812.5}, "ticks": 10})
    as_json = invoke("bench", "--json")
    assert as_json.exit_code == 0 and json.loads(as_json.stdout)["controller"]["tick_ns"] == 812.5
    text = invoke("bench")
    assert "controller.tick_ns: 812.5" in text.stdout and "ticks: 10" in text.stdout


def test_sim_rejects_unknown_scenarios_and_layouts_with_status_2():
    assert invoke("sim", "nope").exit_code == 2
    result = invoke("sim", "corridor", "--layout", "20")
    assert result.exit_code == 2 and "20" in result.output


def test_sim_rejects_an_invalid_configuration_with_status_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[motion_assistance]\nm_ttf = -1\n")
    result = invoke("sim", "corridor", "--layout", "0", "--config", str(bad))
    assert result.exit_code == 2 and "m_ttf" in result.stderr


def _command() -> list[str]:
    script = Path(sys.executable).with_name("forceguide")
    return [str(script)] if script.exists() else [sys.executable, "-m", "forceguide.cli"]


def test_installed_command_exits_2_on_bad_input_without_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,steer_torque_0\n0,1\n")
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    done = subprocess.run(_command() + ["replay", str(bad), "--out", str(tmp_path / "o.csv")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 2
    assert "lacks column(s) steer_torque_1" in done.stderr and "Traceback" not in done.stderr
    assert done.stdout == ""


def test_installed_command_shows_its_help():
    done = subprocess.run(_command() + ["--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0
    for command in ("config", "replay", "demo", "bench", "sim"):
        assert command in done.stdout
