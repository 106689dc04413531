"""The obstacle corridor of thesis section 4.6.2 without avoidance: the collision detector (MuJoCo
contacts) stops a straight push into a centre-lane obstacle, a straight push down a free centre
lane reaches the far end, the pusher gives up when held still, and runs are reproducible.

Seed 0 is used throughout: its blindfolded pusher pushes 9.35 N with a yaw torque of 0.3 N m
RMS, which drifts the platform by under 0.1 m over the corridor (5 seeds x 20 layouts all give
the outcome the geometry predicts: reached_end exactly for layouts 4, 6, 8, 17).
"""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from forceguide.experiments import corridor  # noqa: E402
from forceguide.sim.people import WalkingPusherParams
from forceguide.experiments.corridor import (LAYOUTS, N_LAYOUTS, CorridorLayout,  # noqa: E402
                                             layout_for_seed, layout_positions)

CENTRE_BLOCKED = 1   # positions (0, 1, 3): an obstacle at (1.2, 0), on the straight line
CENTRE_FREE = 4      # positions (0, 2, 3): both centre positions free


@pytest.fixture(scope="module")
def collided(tmp_path_factory):
    out = tmp_path_factory.mktemp("corridor_collided")
    return corridor.run(out, seed=0, layout=CENTRE_BLOCKED, time_limit=8.0, shared_control=False)


@pytest.fixture(scope="module")
def reached(tmp_path_factory):
    out = tmp_path_factory.mktemp("corridor_reached")
    return corridor.run(out, seed=0, layout=CENTRE_FREE, time_limit=15.0, shared_control=False)


# ------------------------------------------------------------------------------ layouts


def test_layouts_are_the_combinations_in_order():
    assert N_LAYOUTS == 20 and len(set(LAYOUTS)) == 20
    assert LAYOUTS[0] == (0, 1, 2) and LAYOUTS[1] == (0, 1, 3) and LAYOUTS[19] == (3, 4, 5)
    assert layout_positions(CENTRE_FREE) == (0, 2, 3)
    xy = [corridor.position(p) for p in range(6)]
    assert xy[1] == (1.2, 0.0) and xy[4] == (2.5, 0.0) and xy[0] == (1.2, -0.8)


def test_only_full_rows_block_the_corridor():
    width = 0.574  # over the wheels in Mode 1
    blocked = [k for k in range(N_LAYOUTS) if not CorridorLayout.of(k).passable(width)]
    assert blocked == [0, 19]


@pytest.mark.parametrize("bad", [-1, 20, 100])
def test_layout_out_of_range(tmp_path, bad):
    with pytest.raises(ValueError, match=r"0\.\.19"):
        corridor.run(tmp_path, layout=bad)
    assert not (tmp_path / "summary.json").exists()


def test_layout_not_an_integer(tmp_path):
    with pytest.raises(ValueError, match="layout"):
        corridor.run(tmp_path, layout="3")


def test_unknown_option(tmp_path):
    with pytest.raises(TypeError, match="time_limt"):
        corridor.run(tmp_path, layout=0, time_limt=1.0)


def test_layout_drawn_from_the_seed():
    result = corridor.simulate(seed=7, layout=None, time_limit=0.2)
    assert result.summary["layout"] == layout_for_seed(7)
    assert result.summary["layout_source"] == "seed"
    assert layout_for_seed(7) == int(np.random.default_rng(7).integers(0, 20))


# ------------------------------------------------------------------------------ outcomes


def test_straight_push_into_a_centre_obstacle_collides(collided):
    s = collided.summary
    assert s["outcome"] == "collided"
    c = s["collision"]
    assert c is not None and c["contacts"]
    first = c["contacts"][0]
    assert first["obstacle_geom"] == "obstacle_p1" and first["kind"] == "obstacle"
    assert first["robot_geom"] in ("chassis", "handle_pole", "wheel0", "wheel3")
    assert first["distance"] <= 0.0
    # the obstacle's near face is x = 1.0: the contact is on it, the chassis front is there
    assert first["position"][0] == pytest.approx(1.0, abs=0.01)
    assert c["pose"][0] + 0.25 == pytest.approx(1.0, abs=0.02)
    assert s["time"] == pytest.approx(c["time"]) and 2.0 < s["time"] < 8.0
    assert s["min_clearance"] <= 0.0 + 1e-6
    # the run stopped at the contact
    assert s["sim"]["sim_time"] == pytest.approx(s["time"], abs=0.01)
    assert s["shared_control"] == "off"
    assert "collided" in collided.lines[0]


def test_straight_push_down_a_free_centre_lane_reaches_the_end(reached):
    s = reached.summary
    assert s["outcome"] == "reached_end", s.get("collision")
    assert s["collision"] is None and s["stop_reason"] is None
    assert s["final_pose"][0] >= s["corridor"]["end_x"]
    # side-lane obstacles at |y| = 0.8 (inner faces at 0.6), wheels out to 0.287: ~0.3 m clear
    assert 0.2 < s["min_clearance"] < 0.32
    assert s["min_clearance_walls"] > 0.9
    # 4.3 m from the start to the far end: no faster than the 0.5 m/s limit, no slower than the
    # walking person's pace less its spread, plus their start and Mode 3 -> Mode 1 (~2 s)
    walker = WalkingPusherParams()
    distance = s["corridor"]["end_x"] - corridor.START_POSE[0]
    assert distance / 0.5 < s["time"] < distance / (walker.speed * (1 - walker.variability)) + walker.start + 2.0
    assert s["mode1_time"] is not None and s["mode1_time"] < 2.0  # Mode 3 -> Mode 1 on the push


def test_pusher_gives_up_when_held_still():
    # a push below the estimator's dead zone: the platform never moves
    result = corridor.simulate(seed=0, layout=CENTRE_FREE, shared_control=False,
                               pusher={"force": 0.5, "force_spread": 0.0}, time_limit=10.0)
    s = result.summary
    assert s["outcome"] == "stopped" and s["stop_reason"] == "gave_up"
    # starts at 0.5 s, counts from 1.5 s, gives up after 3 s of stillness
    assert s["time"] == pytest.approx(4.5, abs=0.05)
    assert s["distance_travelled"] < 0.01


def test_shared_control_prevents_the_collision_the_ablation_makes(collided):
    """The layout the straight push drives into an obstacle: with the core's shared control the
    platform never touches anything (MuJoCo contacts) and stops short of the obstacle."""
    s = corridor.simulate(seed=0, layout=CENTRE_BLOCKED, time_limit=8.0).summary
    assert collided.summary["outcome"] == "collided"
    assert s["shared_control"] == "on"
    assert s["outcome"] != "collided" and s["collision"] is None
    assert s["min_clearance"] > 0.05


@pytest.fixture(scope="module")
def free_lane_shared():
    return corridor.simulate(seed=0, layout=CENTRE_FREE, time_limit=15.0).summary


def test_shared_control_on_a_free_straight_lane_touches_nothing(free_lane_shared):
    s = free_lane_shared
    assert s["shared_control"] == "on"
    assert s["outcome"] != "collided" and s["collision"] is None


# Split from the safety test above. With issue 11 alone, shared control stopped seed 0 at
# x = 1.35 m in the free centre lane (the pusher gave up); passes again with issue 12's planner.
def test_shared_control_lets_a_free_straight_lane_through(free_lane_shared):
    """Avoidance must not block what is free: the centre lane open, the pusher goes through."""
    s = free_lane_shared
    assert s["outcome"] == "reached_end" and s["collision"] is None


def test_time_limit_stops():
    s = corridor.simulate(seed=0, layout=CENTRE_FREE, time_limit=1.5).summary
    assert s["outcome"] == "stopped" and s["stop_reason"] == "time_limit" and s["time"] == 1.5


def test_same_seed_same_run(collided):
    again = corridor.simulate(seed=0, layout=CENTRE_BLOCKED, time_limit=8.0, shared_control=False).summary
    first = collided.summary
    for key in ("outcome", "time", "min_clearance", "final_pose", "collision", "pusher"):
        assert again[key] == first[key], key


# ------------------------------------------------------------------------------ files


def test_run_folder(collided):
    out = collided.out_dir
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "seed", "layout", "positions", "obstacles", "walls", "corridor",
                "outcome", "time", "min_clearance", "collision", "shared_control", "sim"):
        assert key in summary, key
    assert summary["scenario"] == "corridor" and summary["layout"] == CENTRE_BLOCKED
    assert [o["center"] for o in summary["obstacles"]] == [[1.2, -0.8], [1.2, 0.0], [2.5, -0.8]]
    sim = summary["sim"]
    assert sim["physics_timestep"] == 1e-3 and sim["control_rate_hz"] == pytest.approx(1000.0)
    assert sim["real_time_factor"] > 1.0
    assert math.isclose(sim["real_time_factor"], sim["sim_time"] / sim["wall_time"], rel_tol=1e-6)
    for name in ("timeseries.npz", "timeseries.csv", "corridor.png"):
        assert (out / name).stat().st_size > 0, name
    with np.load(out / "timeseries.npz") as npz:
        assert npz["pose"].shape[1] == 3
        assert npz["t"][-1] == pytest.approx(summary["time"], abs=0.002)
    assert (out / "corridor.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


class _CountingPlanner:
    """The shared-control hook: on_scan at every scan, reset once, its name recorded."""

    name = "counting"

    def __init__(self):
        self.scans, self.resets = 0, 0

    def reset(self, loop):
        self.resets += 1

    def on_scan(self, t, ranges, loop):
        self.scans += 1


def test_shared_control_flag_and_planner_hook():
    default = corridor.simulate(layout=0, time_limit=0.1).summary
    assert default["shared_control"] == "on" and "SharedControl" in default["planner"]
    assert corridor.simulate(layout=0, time_limit=0.1,
                             shared_control=False).summary["shared_control"] == "off"
    planner = _CountingPlanner()
    s = corridor.simulate(layout=0, time_limit=1.0, planner=planner).summary
    assert s["shared_control"] == "on" and s["planner"] == "counting"
    assert planner.resets == 1 and planner.scans == 10  # 10 Hz laser over 1 s
    # shared_control=False ignores a planner
    planner = _CountingPlanner()
    s = corridor.simulate(layout=0, time_limit=0.5, planner=planner, shared_control=False).summary
    assert s["shared_control"] == "off" and planner.scans == 0


def test_run_all_table(tmp_path):
    # a short time limit: every layout stops before reaching an obstacle (the table's shape)
    from forceguide.experiments import corridor_batches

    result = corridor_batches.run_all(tmp_path, seeds=1, time_limit=0.3)
    s = result.summary
    assert s["runs"] == 20 and len(s["rows"]) == 20
    assert s["counts"] == {"reached_end": 0, "stopped": 20, "collided": 0}
    assert [r["layout"] for r in s["rows"]] == list(range(20))
    with open(tmp_path / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 20
    assert {"layout", "seed", "outcome", "min_clearance", "time"} <= set(rows[0])
    assert rows[19]["positions"] == "3-4-5" and rows[0]["passable"] == "False"
    assert (tmp_path / "corridor_all.png").stat().st_size > 0
    assert json.loads((tmp_path / "summary.json").read_text())["counts"]["stopped"] == 20
