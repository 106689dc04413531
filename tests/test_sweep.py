"""Sweeps: specs checked before anything runs, trials that are functions of their spec, the
local pool and Ray giving the same results, resumption after an interruption."""
from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import cli_runner, require_extra
from forceguide.cli import main
from forceguide.experiments import sweep as sw

SMALL = textwrap.dedent("""
    [sweep]
    name = "small"
    scenario = "corridor"
    seeds = 2
    time_limit = 4.0

    [axes]
    layout = [1, 4]
    "motion_assistance.m_ttf" = [5.0, 10.0]
""")


def _write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _rows(path: Path) -> dict[str, dict]:
    rows = {r["trial"]: r for r in csv.DictReader(open(path))}
    for r in rows.values():
        r.pop("wall_time")  # the only column that depends on the machine
    return rows


# ------------------------------------------------------------------------------ the spec


@pytest.mark.parametrize("change, named", [
    (("[axes]", "[axes]\n\"motion_assistance.m_tff\" = [1.0]"), "motion_assistance.m_tff"),
    (("[axes]", "[axes]\n\"person.forse\" = [1.0]"), "forse"),
    (("layout = [1, 4]", "layout = [1, 40]"), "layout"),
    (("layout = [1, 4]", "layout = []"), "axes.layout"),
    (("scenario = \"corridor\"", "scenario = \"corridors\""), "sweep.scenario"),
    (("seeds = 2", "seeds = 0"), "sweep.seeds"),
    (("seeds = 2", "seeds = 2\nworkers = 3"), "sweep.workers"),
    (("time_limit = 4.0", "time_limit = -1"), "sweep.time_limit"),
    (("[5.0, 10.0]", "[5.0, -10.0]"), "motion_assistance.m_ttf"),
    (("[axes]", "[axis]"), "axis"),
    (("[axes]", "[axes]\ntorque = [1.0]"), "torque"),
    # issue 13: each of these passed --dry-run, then every trial failed with exit 0
    (("time_limit = 4.0", "time_limit = inf"), "sweep.time_limit"),
    (("[axes]", "[axes]\n\"person.force\" = [\"strong\"]"), "person.force"),
    (("[axes]", "[axes]\nfault = [\"laser_blind@x\"]"), "axes.fault"),
    (("[axes]", "[axes]\nperson_kind = [\"runner\"]"), "axes.person_kind"),
    (("layout = [1, 4]", "random_corridor = [-1]"), "axes.random_corridor"),
])
def test_a_bad_spec_fails_naming_the_key_before_any_trial_runs(tmp_path, monkeypatch, change, named):
    ran = []
    monkeypatch.setattr(sw, "run_trial", lambda trial: ran.append(trial))
    spec = _write(tmp_path, SMALL.replace(*change))
    result = cli_runner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert named in result.stderr
    assert not ran and not (tmp_path / "out").exists()


def test_a_step_sweep_shorter_than_the_step_needs_is_a_spec_error():
    with pytest.raises(sw.SpecError, match="exceed 1.5 s"):
        sw.parse_spec('[sweep]\nscenario = "step"\ntime_limit = 1.2\n[axes]\nforce = [4.0]\n')


def test_a_spec_not_in_utf8_is_a_spec_error_and_a_byte_order_mark_is_none(tmp_path):
    latin = tmp_path / "latin.toml"
    latin.write_bytes(SMALL.replace('"small"', '"caf\xe9"').encode("latin-1"))
    result = cli_runner().invoke(main, ["sweep", str(latin), "--dry-run"])
    assert result.exit_code == 2 and "not UTF-8" in result.stderr, result.output
    bom = tmp_path / "bom.toml"
    bom.write_text(SMALL, encoding="utf-8-sig")
    assert sw.load_spec(bom).name == "small"


def test_a_dry_run_of_a_million_trials_counts_them_without_making_them(tmp_path, monkeypatch):
    # listing 1e6 trials took 3 min and 389 MB; counting is a product
    monkeypatch.setattr(sw, "trials", lambda spec: pytest.fail("the trials were listed"))
    spec = _write(tmp_path, '[sweep]\nscenario = "corridor"\ndesign = "random"\nsamples = 500000\n'
                            'seeds = 2\n[axes]\nlayout = [1, 2]\n')
    result = cli_runner().invoke(main, ["sweep", str(spec), "--dry-run", "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    assert "1000000 trials" in result.output
    grid = sw.parse_spec(SMALL)
    assert sw.trial_count(grid) == 2 * 2 * 2


def test_malformed_toml_and_a_missing_file_are_spec_errors(tmp_path):
    with pytest.raises(sw.SpecError, match="malformed TOML"):
        sw.parse_spec("[sweep\nname = 1")
    with pytest.raises(sw.SpecError, match="cannot read"):
        sw.load_spec(tmp_path / "none.toml")


def test_a_grid_is_every_combination_times_the_seeds_each_with_its_own_id():
    spec = sw.parse_spec(SMALL)
    trials = sw.trials(spec)
    assert len(trials) == spec.trial_count == 2 * 2 * 2
    points = {(t["params"]["layout"], t["params"]["motion_assistance.m_ttf"], t["seed"]) for t in trials}
    assert points == {(k, m, s) for k in (1, 4) for m in (5.0, 10.0) for s in (0, 1)}
    assert len({t["id"] for t in trials}) == len(trials)
    # the id is of the trial, not of the spec: the same point in another spec is the same trial
    other = sw.parse_spec(SMALL.replace("layout = [1, 4]", "layout = [4, 7]").replace('"small"', '"other"'))
    shared = {t["id"] for t in trials} & {t["id"] for t in sw.trials(other)}
    assert len(shared) == 4  # layout 4 x 2 masses x 2 seeds


def test_a_random_design_draws_within_the_ranges_reproducibly():
    text = textwrap.dedent("""
        [sweep]
        scenario = "step"
        design = "random"
        samples = 200
        draw_seed = 7
        time_limit = 3.0
        [axes]
        "motion_assistance.m_ttf" = {min = 1.0, max = 40.0, log = true}
        force = {min = 2.0, max = 6.0}
        "local_planner.c_speed" = [0.1, 0.2]
    """)
    a, b = sw.trials(sw.parse_spec(text)), sw.trials(sw.parse_spec(text))
    assert [t["id"] for t in a] == [t["id"] for t in b]
    m = np.array([t["params"]["motion_assistance.m_ttf"] for t in a])
    f = np.array([t["params"]["force"] for t in a])
    assert m.min() >= 1.0 and m.max() <= 40.0 and f.min() >= 2.0 and f.max() <= 6.0
    # log-uniform: half the draws below the geometric mean sqrt(40) (binomial, 200 draws)
    assert 70 < np.sum(m < np.sqrt(40.0)) < 130
    assert {t["params"]["local_planner.c_speed"] for t in a} == {0.1, 0.2}


# ------------------------------------------------------------------------------- running


def test_a_trial_is_what_its_scenario_says():
    """The step scenario answers as the virtual mass-damper of eq. 4.18: the final speed F/D_TTF
    and a time constant M/D_TTF. The rise time also holds the switch to Mode 1 and the wheels'
    turn, the same for both masses: their difference is (M2 - M1) / D_TTF."""
    spec = sw.parse_spec(textwrap.dedent("""
        [sweep]
        scenario = "step"
        time_limit = 14.0
        [axes]
        "motion_assistance.m_ttf" = [9.0, 27.0]
        force = [4.0]
    """))
    rows = [sw.run_trial(t) for t in sw.trials(spec)]
    assert all(r["status"] == "ok" for r in rows), rows
    d_ttf = 9.0  # table 4.2
    for r in rows:
        assert r["final_speed"] == pytest.approx(4.0 / d_ttf, rel=0.1)
    light, heavy = sorted(rows, key=lambda r: r["motion_assistance.m_ttf"])
    assert heavy["rise_time"] - light["rise_time"] == pytest.approx((27.0 - 9.0) / d_ttf, abs=0.25)


def test_a_failing_trial_is_a_failed_row_not_the_end_of_the_sweep(monkeypatch):
    trial = sw.trials(sw.parse_spec(SMALL))[0]
    monkeypatch.setitem(sw._RUNNERS, "corridor", lambda t: 1 / 0)
    row = sw.run_trial(trial)
    assert row["status"] == "failed" and "ZeroDivisionError" in row["error"]
    assert all(np.isnan(row[m]) for m in sw.METRICS)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "out"
    spec = sw.parse_spec(SMALL)
    summary = sw.run_sweep(spec, out, workers=2, progress=False, report=False)
    return spec, out, summary


def test_the_local_pool_runs_every_trial_and_tabulates_them(local_run):
    spec, out, summary = local_run
    assert summary.done == summary.ran == 8 and summary.failed == 0 and not summary.interrupted
    rows = _rows(out / "results.csv")
    assert set(rows) == {t["id"] for t in sw.trials(spec)}
    for r in rows.values():
        assert r["status"] == "ok" and r["collided"] in ("0.0", "1.0")
        assert (out / "trials" / f"{r['trial']}.json").exists()
    # layout 1 puts an obstacle on the pusher's line: shared control stops the robot in front
    assert all(r["collided"] == "0.0" for r in rows.values())


def test_the_summary_gives_the_real_time_factor_of_what_the_workers_simulated(local_run):
    """Simulated seconds per worker second: each row's simulated time (up to the time limit,
    past the outcome's time) over its wall time, summed over the run's trials."""
    spec, out, summary = local_run
    rows = [json.loads(p.read_text()) for p in (out / "trials").glob("*.json")]
    assert len(rows) == summary.ran == 8
    for r in rows:
        assert r["time"] - 1e-9 <= r["sim_time"] <= spec.time_limit + 1e-3
    expected = sum(r["sim_time"] for r in rows) / sum(r["wall_time"] for r in rows)
    assert summary.real_time_factor == pytest.approx(expected, rel=1e-12)
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["real_time_factor"] == pytest.approx(expected, rel=1e-12)


def test_rerunning_skips_every_finished_trial(local_run, monkeypatch):
    spec, out, _ = local_run
    monkeypatch.setattr(sw, "run_trial", lambda trial: pytest.fail("a finished trial ran again"))
    summary = sw.run_sweep(spec, out, workers=1, progress=False, report=False)
    assert summary.ran == 0 and summary.skipped == 8 and summary.done == 8


def test_ray_gives_the_local_pools_results_and_listens_on_loopback_only(local_run, tmp_path):
    """A local Ray instance (its own HOME for the token, its own temp folder), bound to
    127.0.0.1: every port it opens is on loopback (checked with ss while it runs)."""
    require_extra("ray", "ray")
    spec, local_out, _ = local_run
    spec_file = _write(tmp_path, SMALL)
    out = tmp_path / "ray_out"
    ray_tmp = tempfile.mkdtemp(prefix="fgray")  # short: Ray's socket paths must fit 107 bytes
    env = {**os.environ, "HOME": str(tmp_path / "home"), "RAY_TMPDIR": ray_tmp,
           "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    before = _listening()
    proc = subprocess.Popen([sys.executable, "-m", "forceguide", "sweep", str(spec_file), "--out",
                             str(out), "--backend", "ray", "--workers", "2", "--no-report"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    opened: set[str] = set()
    while proc.poll() is None:
        opened |= _listening() - before
        time.sleep(0.2)
    output = proc.stdout.read()
    shutil.rmtree(ray_tmp, ignore_errors=True)
    assert proc.returncode == 0, output
    assert opened, "saw no Ray port open"
    assert all(_loopback(addr) for addr in opened), sorted(opened)
    assert _rows(out / "results.csv") == _rows(local_out / "results.csv")


def _listening() -> set[str]:
    out = subprocess.run(["ss", "-Hltn"], capture_output=True, text=True, check=True).stdout
    return {line.split()[3] for line in out.splitlines() if line.strip()}


def _loopback(address: str) -> bool:
    host = address.rsplit(":", 1)[0].strip("[]")
    return host in ("127.0.0.1", "::1", "::ffff:127.0.0.1") or host.startswith("127.")


def test_ctrl_c_keeps_what_finished_and_the_rerun_completes(tmp_path):
    """Interrupt a sweep mid-way (SIGINT, as Ctrl-C): the finished trials stay, each result file
    is whole, no temporary file is left; the rerun runs only the rest."""
    # 40 short trials: many more than can finish between the first results and the signal
    spec_file = _write(tmp_path, SMALL.replace("seeds = 2", "seeds = 10").replace("time_limit = 4.0",
                                                                                  "time_limit = 3.0"))
    out = tmp_path / "out"
    # as from a terminal: SIGINT at its default (a test run started in the background of a
    # non-interactive shell hands its children SIGINT ignored)
    proc = subprocess.Popen([sys.executable, "-m", "forceguide", "sweep", str(spec_file), "--out",
                             str(out), "--workers", "2", "--no-report"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while len(list((out / "trials").glob("*.json"))) < 3:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    kept = {p.stem: json.loads(p.read_text()) for p in (out / "trials").glob("*.json")}
    assert 3 <= len(kept) < 40
    assert not [p for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]
    assert set(_rows(out / "results.csv")) == set(kept)  # the table of what finished
    result = cli_runner().invoke(main, ["sweep", str(spec_file), "--out", str(out), "--no-report"])
    assert result.exit_code == 0, result.output
    assert f"{40 - len(kept)} run now, {len(kept)} finished before" in result.stdout
    assert len(_rows(out / "results.csv")) == 40


def test_the_example_specs_are_valid():
    root = Path(__file__).resolve().parents[1] / "examples"
    for name in ("sweep.toml", "sweep_virtual_mass.toml", "sweep_hand_offset.toml", "stress.toml",
                 "stress_adversarial.toml", "stress_faults.toml"):
        spec = sw.load_spec(root / name)
        assert spec.trial_count > 0, name
    assert sw.trial_count(sw.load_spec(root / "stress.toml")) == 10_000


def test_dry_run_counts_and_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(sw, "run_trial", lambda trial: pytest.fail("a dry run ran a trial"))
    spec = _write(tmp_path, SMALL)
    result = cli_runner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "out"), "--dry-run"])
    assert result.exit_code == 0 and "8 trials (8 to run, 0 finished" in result.stdout
    assert not (tmp_path / "out").exists()


def test_an_address_without_ray_is_refused(tmp_path):
    spec = _write(tmp_path, SMALL)
    result = cli_runner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "out"),
                                        "--address", "auto"])
    assert result.exit_code == 2 and "--address" in result.stderr
    assert not (tmp_path / "out").exists()
