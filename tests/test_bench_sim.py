"""`forceguide bench --sim`: the simulation's speed figures (issue 14). Figures are printed, never
held to a bound here; these tests check that they are measured on what they claim."""
import math

from forceguide import bench_sim
from forceguide.experiments.corridor_layouts import CORRIDOR_LENGTH, ENTRANCE_X


def test_the_growth_corridors_differ_only_by_their_count_of_boxes_inside_the_walls():
    few, many = bench_sim._boxes(3), bench_sim._boxes(30)
    assert len(few.boxes) == 3 and len(many.boxes) == 30
    assert many.boxes[:3] == few.boxes  # the same draw, longer: nothing else changes
    for (cx, cy), (sx, sy, _) in many.boxes:
        assert abs(cy) + sy / 2 <= many.width / 2 + 1e-9
        assert ENTRANCE_X <= cx - sx / 2 and cx + sx / 2 <= ENTRANCE_X + CORRIDOR_LENGTH


def test_every_scenario_and_growth_trial_reports_a_real_time_factor_from_a_spawned_worker():
    figures = bench_sim.sim_figures()
    rates = dict(figures["real_time_factor"])
    rates.update({f"obstacles {k}": v for k, v in figures["growth"]["real_time_factor_by_obstacles"].items()})
    rates.update({f"beams {k}": v for k, v in figures["growth"]["real_time_factor_by_beams"].items()})
    assert len(rates) == 3 + len(bench_sim.OBSTACLE_COUNTS) + len(bench_sim.BEAM_COUNTS)
    assert all(math.isfinite(v) and v > 0 for v in rates.values()), rates
    # MuJoCo and the core alone are tens of MiB: a figure of a few KiB would be the wrong unit
    assert 20 < figures["worker_peak_rss_mib"] < 1 << 20
