"""What a plain ``pip install forceguide`` (no extras) user may run, in a scratch venv of its own.

The wheel is built from this checkout (incrementally, in the build folder the package's install
already used) and installed into a new venv with the lock as constraints and no extra: no pytest,
no hypothesis, no rclpy, no Ray. Everything a user can reach without an extra must work; what
needs one must exit 2 and name the extra. Slow by nature (a venv and ~20 wheels from the pip
cache), so it is one module-scoped venv for all the checks.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
TINY_SWEEP = textwrap.dedent("""
    [sweep]
    name = "tiny"
    scenario = "step"
    seeds = 1
    time_limit = 2.0

    [axes]
    "motion_assistance.m_ttf" = [5.0, 10.0]
""")


def _run(args, cwd, check=True, timeout=600):
    proc = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONNOUSERSITE": "1"})
    if check and proc.returncode != 0:
        pytest.fail(f"{' '.join(map(str, args))} exited {proc.returncode}:\n{proc.stdout[-2000:]}\n"
                    f"{proc.stderr[-4000:]}", pytrace=False)
    return proc


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """(the venv's forceguide executable, a work folder)."""
    if not (ROOT / "pyproject.toml").exists() or not LOCK.exists():
        pytest.skip("not a source checkout: nothing to build a wheel from")
    base = tmp_path_factory.mktemp("plain")
    wheels = base / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-build-isolation", "--no-deps",
          "-w", str(wheels), str(ROOT)], cwd=ROOT)
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=base)
    wheel = next(wheels.glob("forceguide-*.whl"))
    _run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "-c", str(LOCK), str(wheel)],
         cwd=base)
    return venv / "bin" / "forceguide", base


def test_no_extra_is_installed(plain):
    exe, base = plain
    probe = ("import importlib.util as u; print([m for m in ('pytest', 'hypothesis', 'rclpy', "
             "'ray', 'yaml') if u.find_spec(m)])")
    out = _run([str(exe.parent / "python"), "-c", probe], cwd=base).stdout.strip()
    assert out == "[]", f"the plain venv has modules of extras: {out}"


def test_help_and_configuration(plain):
    exe, base = plain
    assert "sweep" in _run([str(exe), "--help"], cwd=base).stdout
    shown = json.loads(_run([str(exe), "config", "show", "--json"], cwd=base).stdout)
    assert shown["parameters"]["motion_assistance"]["m_ttf"] == 10.0  # table 4.2


def test_push_test_runs(plain):
    exe, base = plain
    summary = json.loads(_run([str(exe), "sim", "push-test", "--out", str(base / "push"), "--json"],
                              cwd=base).stdout)
    assert summary["scenario"] == "push-test"
    assert (base / "push" / "summary.json").exists()


def test_tiny_sweep_with_its_report(plain):
    exe, base = plain
    spec = base / "tiny.toml"
    spec.write_text(TINY_SWEEP)
    _run([str(exe), "sweep", str(spec), "--out", str(base / "sweep"), "--workers", "1"], cwd=base)
    report = (base / "sweep" / "report.md").read_text()
    assert "95 %" in report or "95%" in report  # the confidence intervals (scipy.special)
    assert (base / "sweep" / "results.csv").read_text().count("\n") == 3  # header + 2 trials


@pytest.mark.parametrize("args, extra", [
    (["ros", "up"], "ros"),
    (["ros", "watch", "--duration", "0.1"], "ros"),
    (["ros", "record", "bagdir", "--duration", "0.1"], "ros"),
    (["sweep", "tiny.toml", "--backend", "ray", "--out", "ray-out"], "ray"),
])
def test_a_feature_of_an_extra_names_it(plain, args, extra):
    exe, base = plain
    (base / "tiny.toml").write_text(TINY_SWEEP)
    proc = _run([str(exe), *args], cwd=base, check=False)
    assert proc.returncode == 2, proc.stderr
    assert f"pip install 'forceguide[{extra}]'" in proc.stderr
    assert "Traceback" not in proc.stderr
