"""The sweep report: Wilson and t intervals against scipy, group_by by construction, and
report.md on a synthetic results.csv (figures on disk, the thesis sentence's numbers, failed
trials, atomic writing)."""
from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from forceguide.experiments import sweep_report as sr

# ------------------------------------------------------------------------------ intervals


@pytest.mark.parametrize("k,n", [(0, 1), (1, 1), (0, 10), (10, 10), (3, 10), (1, 2), (7, 13),
                                 (0, 50), (50, 50), (17, 200), (499, 1000)])
@pytest.mark.parametrize("confidence", [0.95, 0.9, 0.99])
def test_wilson_interval_matches_scipy(k, n, confidence):
    p, low, high = sr.wilson_interval(k, n, confidence)
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    assert p == pytest.approx(k / n)
    assert low == pytest.approx(ref.low, abs=1e-12)
    assert high == pytest.approx(ref.high, abs=1e-12)
    assert 0.0 <= low <= p <= high <= 1.0


def test_wilson_interval_closed_form_and_known_values():
    z = stats.norm.ppf(0.975)
    for k, n in [(2, 9), (5, 20), (31, 40)]:
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        assert sr.wilson_interval(k, n)[1:] == pytest.approx((centre - half, centre + half), abs=1e-14)
    assert sr.wilson_interval(0, 10) == (0.0, 0.0, pytest.approx(0.2775, abs=5e-5))
    assert sr.wilson_interval(10, 10) == (1.0, pytest.approx(0.7225, abs=5e-5), 1.0)
    # 0 of n: the upper bound is z^2 / (n + z^2)
    assert sr.wilson_interval(0, 30)[2] == pytest.approx(z * z / (30 + z * z))
    assert all(math.isnan(x) for x in sr.wilson_interval(0, 0))
    for bad in [(-1, 5), (6, 5), (1, -1)]:
        with pytest.raises(ValueError):
            sr.wilson_interval(*bad)
    with pytest.raises(ValueError):
        sr.wilson_interval(1, 2, confidence=1.0)


@pytest.mark.parametrize("n", [2, 3, 5, 30, 400])
@pytest.mark.parametrize("confidence", [0.95, 0.8])
def test_mean_interval_matches_scipy(n, confidence):
    x = np.random.default_rng(n).normal(3.0, 1.5, n)
    mean, low, high, count = sr.mean_interval(x, confidence)
    ref = stats.t.interval(confidence, n - 1, loc=np.mean(x), scale=stats.sem(x))
    assert count == n
    assert mean == pytest.approx(np.mean(x))
    assert (low, high) == pytest.approx(ref, rel=1e-12)


def test_mean_interval_ignores_nan_and_its_edge_cases():
    x = np.array([1.0, np.nan, 2.0, 4.0, np.nan, np.inf])
    ref = stats.t.interval(0.95, 2, loc=7 / 3, scale=stats.sem([1.0, 2.0, 4.0]))
    mean, low, high, n = sr.mean_interval(x)
    assert (mean, n) == (pytest.approx(7 / 3), 3)
    assert (low, high) == pytest.approx(ref)
    assert sr.mean_interval([1.0, 2.0, 4.0])[:3] == pytest.approx((mean, low, high))  # a list too
    one = sr.mean_interval([np.nan, 5.0])  # one sample: no interval
    assert one[0] == 5.0 and math.isnan(one[1]) and math.isnan(one[2]) and one[3] == 1
    assert sr.mean_interval([2.0, 2.0, 2.0]) == (2.0, 2.0, 2.0, 3)  # no spread: zero width
    empty = sr.mean_interval([np.nan])
    assert empty[3] == 0 and all(math.isnan(v) for v in empty[:3])


# ------------------------------------------------------------------------------ group_by


def _hand_table():
    layout = np.repeat(np.arange(4), 6)              # 4 layouts x 6 trials
    shared = np.tile([False, True], 12)
    mode = np.array(["fast", "slow", "mid"] * 8, dtype=object)
    return {
        "trial": np.array([f"{i:04x}" for i in range(24)], dtype=object),
        "status": np.array(["ok"] * 24, dtype=object),
        "seed": np.tile(np.arange(6), 4),
        "layout": layout.astype(float),
        "shared_control": shared,
        "mode": mode,
        "collided": (layout % 2).astype(float),       # collides exactly on odd layouts
        "time": layout * 10.0 + np.tile(np.arange(6), 4),  # mean = 10 * layout + 2.5
    }


def test_group_by_known_by_construction():
    table = _hand_table()
    groups = sr.group_by(table, "layout", "collided")
    assert [g[0] for g in groups] == [0, 1, 2, 3]
    assert all(isinstance(g[0], int) for g in groups)
    for value, p, low, high, n in groups:
        assert n == 6
        assert (p, low, high) == pytest.approx(sr.wilson_interval(6 * (value % 2), 6))
        assert p == value % 2
    t = sr.group_by(table, "layout", "time")
    for value, mean, low, high, n in t:
        ref = stats.t.interval(0.95, 5, loc=10 * value + 2.5, scale=stats.sem(np.arange(6.0)))
        assert (mean, n) == (pytest.approx(10 * value + 2.5), 6)
        assert (low, high) == pytest.approx(ref)
    # pooled over layouts: half the trials collide whatever shared_control is
    assert [g[:2] + (g[4],) for g in sr.group_by(table, "shared_control", "collided")] == \
        [(False, 0.5, 12), (True, 0.5, 12)]
    # text in the order it first appears
    assert [g[0] for g in sr.group_by(table, "mode", "time")] == ["fast", "slow", "mid"]


def test_group_by_excludes_failed_and_missing():
    table = _hand_table()
    table["status"][0] = "failed"
    table["collided"][0] = 1.0          # a failed row's value must not count
    table["time"][[1, 2]] = np.nan      # not applicable
    g0 = sr.group_by(table, "layout", "collided")[0]
    assert (g0[1], g0[4]) == (0.0, 5)
    t0 = sr.group_by(table, "layout", "time")[0]
    assert (t0[1], t0[4]) == (pytest.approx(np.mean([3.0, 4.0, 5.0])), 3)


# ------------------------------------------------------------------------------ the report


AXES = ("layout", "motion_assistance.m_ttf", "person.force")
M_TTF = (5.0, 10.0, 20.0, 40.0)
METRIC_COLUMNS = ("collided", "completed", "time", "min_clearance", "est_fx_nrmse", "est_tz_nrmse",
                  "rise_time", "settling_time", "overshoot", "oscillation", "final_speed")


def _synthetic_rows(n_seeds: int = 4, failed: int = 1):
    """layout 0..2 x m_ttf 4 values x force 2 values x (corridor, step) x seeds: rise time
    grows with m_ttf, oscillation shrinks, collisions only on layout 2."""
    rng = np.random.default_rng(7)
    rows = []
    i = 0
    for layout in range(3):
        for m in M_TTF:
            for force in (6.0, 10.0):
                for scenario in ("corridor", "step"):
                    for seed in range(n_seeds):
                        row = {"trial": f"{i:08x}", "scenario": scenario, "seed": seed, "status": "ok",
                               "error": "", "wall_time": f"{rng.uniform(0.5, 2.0):.3f}",
                               "layout": layout, "motion_assistance.m_ttf": m, "person.force": force}
                        row.update({c: "" for c in METRIC_COLUMNS})
                        if scenario == "corridor":
                            row.update(collided=int(layout == 2), completed=int(layout != 2),
                                       time=f"{10 + rng.normal(0, 1):.4f}",
                                       min_clearance=f"{0.3 + rng.normal(0, 0.05):.4f}",
                                       est_fx_nrmse=f"{0.2 + rng.normal(0, 0.02):.4f}",
                                       est_tz_nrmse=f"{0.3 + rng.normal(0, 0.02):.4f}")
                        else:
                            row.update(rise_time=f"{0.03 * m + rng.normal(0, 0.02):.5f}",
                                       settling_time=f"{0.1 * m + rng.normal(0, 0.05):.5f}",
                                       overshoot=f"{abs(rng.normal(0.05, 0.01)):.5f}",
                                       oscillation=f"{0.2 / m + abs(rng.normal(0, 0.001)):.6f}",
                                       final_speed=f"{force / 9.0:.4f}")
                        rows.append(row)
                        i += 1
    for row in rows[:failed]:
        row.update({c: "" for c in METRIC_COLUMNS})
        row.update(status="failed", error="RuntimeError: simulated | blow-up\nat t = 3 s")
    return rows


def _write_csv(path: Path, rows) -> Path:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


@pytest.fixture(scope="module")
def results_csv(tmp_path_factory):
    return _write_csv(tmp_path_factory.mktemp("sweep") / "results.csv", _synthetic_rows())


@pytest.fixture(scope="module")
def report(results_csv):
    """One report of the synthetic sweep, shared by the tests that only read it."""
    return sr.write_report(results_csv, results_csv.parent / "report", axes=AXES, title="Demo sweep",
                           spec_text=SPEC, summary={"trials": 192, "done": 192, "failed": 1,
                                                    "wall_time": 60.0, "workers": 4,
                                                    "backend": "process", "interrupted": False,
                                                    "out_dir": str(results_csv.parent.resolve())})


SPEC = 'name = "demo"\n[axes]\n"motion_assistance.m_ttf" = [5, 10, 20, 40]\n'


def _embedded(text: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)


def test_load_results_types(results_csv):
    r = sr.load_results(results_csv)
    assert r["trial"].dtype == object and r["trial"][0] == "00000000"  # a hex id stays text
    assert r["seed"].dtype == np.int64
    assert r["layout"].dtype == float and r["collided"].dtype == float
    assert np.isnan(r["rise_time"][r["scenario"] == "corridor"]).all()
    assert sr.metric_columns(r, AXES) == list(METRIC_COLUMNS)
    assert sr.ok_mask(r).sum() == len(r["trial"]) - 1


def test_report_names_axes_embeds_existing_pngs_and_states_the_remark(results_csv, report):
    out = results_csv.parent / "report"
    assert report == out / "report.md"
    text = report.read_text()
    assert text.startswith("# Demo sweep")
    for axis in AXES:
        assert f"`{axis}`" in text
    assert "```\n" + SPEC + "```" in text
    assert "trials per minute | 192" in text and "backend | process" in text
    assert "| interrupted | false |" in text
    assert str(results_csv.parent.resolve()) not in text  # no folder of this machine
    figures = _embedded(text)
    assert "figures/axis_motion_assistance.m_ttf.png" in figures
    assert "figures/response_vs_virtual_mass.png" in figures
    assert len(figures) == len(AXES) + 1
    for rel in figures:
        assert not Path(rel).is_absolute()
        assert (out / rel).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", rel
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(Path(f).name for f in figures)

    # the thesis sentence: numbers are the group means of the data at the extreme M_TTF values
    r = sr.load_results(results_csv)
    ok = sr.ok_mask(r)

    def mean_at(metric, m):
        v = r[metric][ok & (r["motion_assistance.m_ttf"] == m)]
        return np.nanmean(v)

    match = re.search(r"the mean rise time (rises|falls) from ([0-9.e+-]+) s at M_TTF = ([0-9.]+) kg "
                      r"to ([0-9.e+-]+) s at M_TTF = ([0-9.]+) kg", text, flags=re.I)
    assert match, text
    verb, x, a, y, b = match.groups()
    assert verb == "rises" and float(a) == M_TTF[0] and float(b) == M_TTF[-1]
    assert float(x) == pytest.approx(mean_at("rise_time", M_TTF[0]), rel=5e-3)
    assert float(y) == pytest.approx(mean_at("rise_time", M_TTF[-1]), rel=5e-3)
    match = re.search(r"speed oscillation (rises|falls) from ([0-9.e+-]+) m/s at M_TTF = 5 kg "
                      r"to ([0-9.e+-]+) m/s at M_TTF = 40 kg", text)
    assert match, text
    assert match.group(1) == "falls"
    assert float(match.group(2)) == pytest.approx(mean_at("oscillation", 5.0), rel=5e-3)
    assert float(match.group(3)) == pytest.approx(mean_at("oscillation", 40.0), rel=5e-3)
    assert "a lower M_TTF shortens the response but costs stability" in text


def test_the_verdict_follows_the_data(tmp_path):
    rows = _synthetic_rows(n_seeds=3, failed=0)
    for row in rows:  # make the response slower at a lower virtual mass
        if row["rise_time"]:
            row["rise_time"] = f"{2.0 - 0.03 * row['motion_assistance.m_ttf']:.4f}"
    text = sr.write_report(_write_csv(tmp_path / "results.csv", rows), tmp_path / "out", axes=AXES,
                           title="t").read_text()
    assert "rise time falls from 1.85 s at M_TTF = 5 kg to 0.8 s at M_TTF = 40 kg" in text
    assert "a lower M_TTF does not shorten the response and oscillates more" in text


def test_failed_trial_is_counted_excluded_and_listed(report, tmp_path):
    rows = _synthetic_rows()
    text = report.read_text()
    n = len(rows)
    assert f"| trials in results.csv | {n} ({n - 1} ok, 1 failed) |" in text
    failed = text.split("## Failed trials", 1)[1]
    assert "| 00000000 | corridor | 0 | 0 | 5 | 6 |" in failed
    assert "RuntimeError: simulated \\| blow-up at t = 3 s" in failed  # one table row, escaped pipe
    # the corridor metrics pool n - 1 ok corridor trials (n / 2 corridor rows, one failed)
    collided = next(line for line in text.splitlines() if line.startswith("| `collided`"))
    assert collided.split("|")[6].strip() == str(n // 2 - 1)
    # and a failed row with stale metric cells is still excluded
    rows[0].update(collided=1, completed=0, time="99")
    r = sr.load_results(_write_csv(tmp_path / "stale.csv", rows))
    g = sr.group_by(r, "layout", "collided")[0]
    assert (g[1], g[4]) == (0.0, 4 * 2 * 4 - 1)


def test_report_is_atomic(results_csv, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    calls = []

    def boom(self, *args, **kwargs):
        calls.append(args)
        if len(calls) == 2:
            raise RuntimeError("disk full")
        return real(self, *args, **kwargs)

    real = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="disk full"):
        sr.write_report(results_csv, out, axes=AXES, title="t")
    assert not (out / "report.md").exists()
    leftovers = [p.name for p in out.rglob("*") if p.name.startswith(".")]
    assert leftovers == []  # no temporary left behind
    assert [p.name for p in (out / "figures").iterdir()] == ["axis_layout.png"]  # only whole files


def test_single_valued_and_text_axes_and_missing_axis(tmp_path):
    rows = _synthetic_rows(n_seeds=2, failed=0)
    for k, row in enumerate(rows):
        row["shared_control"] = "true"
        row["planner"] = ("dwa", "none")[k % 2]
    path = _write_csv(tmp_path / "results.csv", rows)
    text = sr.write_report(path, tmp_path / "out", axes=("layout", "shared_control", "planner"),
                           title="t").read_text()
    assert "`shared_control` = true" in text
    assert "figures/axis_planner.png" in text and "| metric [unit] | planner = dwa | planner = none |" in text
    assert (tmp_path / "out" / "figures" / "axis_planner.png").exists()
    assert not (tmp_path / "out" / "figures" / "axis_shared_control.png").exists()
    with pytest.raises(ValueError, match="person.mass"):
        sr.write_report(path, tmp_path / "out2", axes=("person.mass",), title="t")


def test_no_remark_without_the_virtual_mass_axis(results_csv, tmp_path):
    text = sr.write_report(results_csv, tmp_path / "out", axes=("layout", "person.force"),
                           title="t").read_text()
    # the remark needs M_TTF as an axis (a column not named as an axis is read as a metric)
    assert "response_vs_virtual_mass" not in text
    assert "| `motion_assistance.m_ttf` |" in text




def test_the_upper_bound_is_clopper_pearsons_as_scipy_computes_it():
    from scipy import stats

    from forceguide.experiments.sweep_report import upper_bound

    assert upper_bound(0, 10_000) == pytest.approx(1 - 0.05 ** (1 / 10_000), rel=1e-12)  # ~3e-4
    assert upper_bound(0, 10_000) < 3e-4
    for k, n in ((1, 50), (3, 1000), (10, 12)):
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.90, method="exact")
        assert upper_bound(k, n) == pytest.approx(ci.high, rel=1e-9)  # one-sided 95 % = two-sided 90 %
    assert upper_bound(5, 5) == 1.0 and math.isnan(upper_bound(0, 0))


def test_an_axis_drawn_per_trial_is_named_not_tabulated_value_by_value(tmp_path):
    n = sr.MAX_TABULATED + 5
    rows = [{"trial": f"t{i}", "scenario": "corridor", "seed": 0, "status": "ok", "error": "",
             "random_corridor": i, "collided": 0.0, "wall_time": 1.0} for i in range(n)]
    text = sr.write_report(_write_csv(tmp_path / "results.csv", rows), tmp_path / "out",
                           axes=["random_corridor"], title="t").read_text()
    assert f"`random_corridor` ({n} values)" in text
    assert "### `random_corridor`" not in text
    assert f"Collisions: 0 in {n} trials" in text
