"""`forceguide sim estimator-grid`: open-loop measurement of what the estimator sees."""
from __future__ import annotations

import json

import pytest

from conftest import cli_runner
from forceguide.cli import main
from forceguide.experiments import estimator_grid as eg


@pytest.fixture(scope="module")
def turning(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid") / "grid"
    return out, eg.run(out, states=["mode1 turn R=1"], pushes=["forward", "couple +", "left"])


def test_a_turning_state_reports_what_the_wheels_see(turning):
    out, result = turning
    s = result.summary
    assert s["cells"] == 3 and (out / "grid.png").stat().st_size > 0
    cells = {c["push"]: c for c in s["grid"]}
    # Mode 1 never sees a lateral push: fy is reported unknown all the time, in every cell
    assert all(c["seen"]["fy"] == 0.0 for c in cells.values())
    # what it does see, it sees right (simulated ground truth)
    assert cells["forward"]["gain"]["fx"] == pytest.approx(1.0, abs=0.1)
    assert cells["couple +"]["gain"]["tz"] == pytest.approx(1.0, abs=0.1)
    assert cells["forward"]["seen"]["fx"] >= 0.9


# Issue 11's target, a strict xfail until the estimator removed the tyre fight of a moving ICR
# (4.3 N rms with the forward force live, the rest held). Now nothing is held while it slews.
def test_the_wrench_acted_on_during_a_change_of_icr_stays_small(turning):
    _, result = turning
    fake = result.summary["fake_icr_change"]
    assert fake["force_rms_n"] <= 2.0
    assert fake["rms"]["tz"] <= 0.4  # [N m]: a fifth of the grid's 2 N m couple


def test_the_command_prints_the_table_and_writes_its_summary(tmp_path, monkeypatch):
    monkeypatch.setattr(eg, "STATES", eg.STATES[:1])
    monkeypatch.setattr(eg, "PUSHES", eg.PUSHES[:2])
    out = tmp_path / "g"
    result = cli_runner().invoke(main, ["sim", "estimator-grid", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["cells"] == 2 and json.loads((out / "summary.json").read_text())["cells"] == 2
    assert cli_runner().invoke(main, ["sim", "estimator-grid", "--bag", str(tmp_path / "b")]).exit_code == 2
