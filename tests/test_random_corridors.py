"""Is there a way through? The lattice search (experiments/lattice.py) for the real footprint,
on hand-built corridors, on the thesis's 20 layouts (a way in all but K = 0 and K = 19, as
issue 12 says), and the random corridors of ``forceguide sim corridor --random N``."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from forceguide.cli import main
from forceguide.experiments import corridor
from forceguide.experiments.corridor import CorridorLayout, START_POSE
from forceguide.experiments.lattice import (Footprint, LatticeParams, boxes_of, dubins_path,
                                            find_way, primitives)

WIDTH, GOAL = 2.0, 3.0


def box(cx, cy, sx, sy):
    return (cx, cy, sx / 2, sy / 2, 0.0)


def search(boxes, **kw):
    return find_way(np.array(boxes, dtype=float).reshape(-1, 5), width=WIDTH, start=(-0.6, 0.0, 0.0),
                    goal_x=GOAL, **kw)


# ------------------------------------------------------------------------ footprint


def test_footprint_is_the_chassis_and_the_swept_wheels():
    fp = Footprint.from_spec()
    discs = fp.array
    assert len(discs) == 5
    swept = math.hypot(0.0903 + 0.02, 0.08)          # L_arm + width/2 along the axle, R along
    assert sorted(discs[:, 2])[:4] == pytest.approx([swept] * 4, abs=1e-6)
    assert np.allclose(np.sort(np.abs(discs[1:, :2]).ravel()), 0.1768, atol=1e-3)
    assert fp.inscribed == 0.25 and fp.bulge < 0.01
    assert fp.reach == pytest.approx(0.1768 * math.sqrt(2) + swept, abs=1e-3)
    # the union covers the chassis box and every wheel at every steering angle
    from forceguide.experiments.video import RobotShape

    shape = RobotShape.default()
    pts = [shape.chassis((0, 0, 0))]
    for b in np.linspace(-math.pi / 2, math.pi / 2, 19):
        pts.append(shape.wheels((0, 0, 0), [b] * 4).reshape(-1, 2))
    pts = np.vstack(pts)
    inside = np.min(np.hypot(pts[:, None, 0] - discs[None, :, 0], pts[:, None, 1] - discs[None, :, 1])
                    - discs[None, :, 2], axis=1)
    assert np.all(inside <= 1e-9)


def test_dubins_primitives_are_drivable():
    R = 0.5
    rng = np.random.default_rng(0)
    for _ in range(50):
        q0 = (0.0, 0.0, rng.uniform(-math.pi, math.pi))
        q1 = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi))
        word, seg, length = dubins_path(q0, q1, R)   # checks its own end point
        assert length >= math.hypot(q1[0], q1[1]) - 1e-9
    for row in primitives(LatticeParams()):
        assert 6 <= len(row) <= 12
        for p in row:
            s = p.samples
            step = np.hypot(*np.diff(s[:, :2], axis=0).T)
            turn = np.abs(np.diff(np.unwrap(s[:, 2])))
            assert np.all(turn <= step / R * (1 + 1e-4))  # curvature <= 1 / R (chords: 1e-4)
            assert np.all(np.cos(np.diff(np.arctan2(np.diff(s[:, 1]), np.diff(s[:, 0])))) > 0.9)


# ------------------------------------------------------------------- hand-built corridors


def test_a_free_lane_lets_the_footprint_through():
    """A row of boxes across a 2 m corridor leaving one 0.8 m lane on the left: a way, which
    goes through the lane and keeps every disc of the footprint off everything."""
    res = search([box(1.2, -0.4, 0.4, 1.2)], want_path=True)  # y from -1 to 0.2 shut
    assert res.way_exists and res.reason == "path"
    assert res.path_clearance >= 0.0
    at_row = res.path[np.abs(res.path[:, 0] - 1.2) < 0.2]
    assert np.all(at_row[:, 1] > 0.2 + 0.25)        # P in the lane, chassis clear of the row
    assert res.path[-1, 0] >= GOAL and res.seconds < 1.0


def test_a_blocked_row_has_no_way_and_a_narrow_gap_neither():
    """Boxes wall to wall: blocked (P's inscribed disc cannot pass: certified without a
    search). A 0.55 m gap: wider than the chassis's 0.50, narrower than the footprint's 0.63
    with the swept wheels: no way found by the search."""
    shut = search([box(1.5, 0.0, 0.4, 2.0)])
    assert not shut.way_exists and shut.reason == "blocked"
    gap = 0.55
    narrow = search([box(1.5, -0.5 - gap / 2, 0.4, 1.0), box(1.5, 0.5 + gap / 2, 0.4, 1.0)])
    assert not narrow.way_exists and narrow.reason == "no lattice path"
    wide = search([box(1.5, -0.5 - 0.7 / 2, 0.4, 1.0), box(1.5, 0.5 + 0.7 / 2, 0.4, 1.0)])
    assert wide.way_exists


def test_a_way_is_collision_free_in_mujoco():
    """The path found through a tight layout, replayed in the MuJoCo model with the wheels at
    any steering angle: the robot's geoms never touch an obstacle or a wall."""
    from forceguide.sim import Platform

    layout = CorridorLayout.of(10)  # (1, 2, 3): around the first row on the right, then back
    res = find_way(boxes_of(layout.obstacle_boxes()), width=layout.width, start=START_POSE,
                   goal_x=layout.end_x, want_path=True)
    assert res.way_exists
    platform = Platform(obstacles=layout.obstacles())
    rng = np.random.default_rng(0)
    worst = math.inf
    for pose in res.path[::10]:
        platform.reset(pose=tuple(pose), steer=rng.uniform(-math.pi / 2, math.pi / 2, 4))
        assert not platform.in_collision()
        worst = min(worst, platform.clearance())
    assert worst > 0.0


# ------------------------------------------------------------------- the 20 layouts


def test_the_thesis_layouts_have_a_way_except_full_rows():
    rows = corridor.way_table()
    assert [r["layout"] for r in rows if not r["way_exists"]] == [0, 19]
    assert {r["reason"] for r in rows if not r["way_exists"]} == {"blocked"}
    assert np.median([r["seconds"] for r in rows]) < 0.25


# ----------------------------------------------------------------- random corridors


def test_random_corridors_are_a_function_of_the_seed():
    a = corridor.random_layouts(5, seed=3)
    b = corridor.random_layouts(8, seed=3)
    c = corridor.random_layouts(5, seed=4)
    assert [x for x, _ in a] == [x for x, _ in b[:5]] and [s for _, s in a] == [s for _, s in b[:5]]
    assert [x for x, _ in a] != [x for x, _ in c]
    r = corridor.RANDOM_CORRIDORS
    for layout, _ in b:
        assert r["width"][0] <= layout.width <= r["width"][1]
        assert r["count"][0] <= len(layout.boxes) <= r["count"][1]
        for (cx, cy), (sx, sy, _) in layout.boxes:
            assert r["size"][0] <= sx <= r["size"][1] and abs(cy) + sy / 2 <= layout.width / 2 + 1e-9
            assert cx - sx / 2 >= layout.entrance_x and cx + sx / 2 <= layout.end_x
    with pytest.raises(ValueError):
        corridor.random_layouts(0)


# With figures the runs keep their logs for them (another worker function): the spare of each
# way must be there too (it was None, so the overview's spare table counted no corridor).
@pytest.mark.parametrize("figures", [False, True])
def test_cli_random_writes_a_summary_per_corridor(tmp_path, figures):
    out = tmp_path / "rand"
    result = CliRunner().invoke(main, ["sim", "corridor", "--random", "3", "--seed", "5",
                                       "--time-limit", "0.3", "--out", str(out), "--json"]
                                + ([] if figures else ["--no-figures"]))
    assert result.exit_code == 0, result.output
    overview = json.loads(result.output)
    assert overview["corridors"] == 3 and len(overview["rows"]) == 3
    draws = corridor.random_layouts(3, seed=5)
    for i, (layout, sim_seed) in enumerate(draws):
        s = json.loads((out / f"{i:03d}" / "summary.json").read_text())
        assert s["source"] == "random" and s["random"] == {"seed": 5, "index": i, "sim_seed": sim_seed}
        assert [o["center"] for o in s["obstacles"]] == [list(c) for c, _ in layout.boxes]
        assert [o["size"] for o in s["obstacles"]] == [list(z) for _, z in layout.boxes]
        assert s["corridor"]["width"] == layout.width
        assert isinstance(s["way_exists"], bool) and s["way"]["reason"] in (
            "path", "blocked", "no lattice path")
        assert s["way_exists"] == corridor.way_through(layout).way_exists
        assert s["person"] == "walker"
    with_way = overview["with_way"]["corridors"]
    assert with_way + overview["without_way"]["corridors"] == 3
    by_spare = overview["with_way_by_spare"]
    assert list(by_spare) == ["0.00", "0.05", "0.10", "0.15"] and by_spare["0.00"]["corridors"] == with_way
    sizes = [v["corridors"] for v in by_spare.values()]
    assert sizes == sorted(sizes, reverse=True)  # a way with more spare also has the less
    for row in overview["rows"]:
        assert (row["way_spare"] is None) == (row["way_exists"] is not True)
        if row["way_spare"] is not None:
            layout = draws[row["layout"]][0]
            assert row["way_spare"] == corridor.way_spare(layout)
    assert (out / "results.csv").read_text().count("\n") == 4
    assert (out / "corridor_random.png").stat().st_size > 0


def _gap_corridor(gap: float) -> CorridorLayout:
    """A 2 m corridor with one box from the right wall, leaving `gap` [m] on the left."""
    width, top = 2.0, 1.0 - gap
    size_y = top + 1.0
    return CorridorLayout(0, (), width=width, source="random",
                          boxes=(((1.8, (top - 1.0) / 2), (0.4, size_y, 0.5)),))


def test_the_spare_of_a_way_is_what_the_gap_leaves_beside_the_footprint():
    """A gap as wide as the footprint (the union of its discs, across the heading) grown by s on
    each side, plus a lattice cell (P's positions are the lattice's), leaves a spare of s: the
    largest margin tried that still fits (the next is 5 cm more on each side, beyond the gap);
    a gap narrower than the footprint has no way at all."""
    width, cell = Footprint.from_spec().width_y(), LatticeParams().cell
    for spare in (0.0,) + corridor.SPARE_MARGINS:
        assert corridor.way_spare(_gap_corridor(width + 2 * spare + cell + 0.01)) == spare, spare
    assert corridor.way_spare(_gap_corridor(width - 0.01)) is None


def test_cli_ways_and_bad_combinations(tmp_path):
    runner = CliRunner()
    ways = runner.invoke(main, ["sim", "corridor", "--ways", "--json"])
    assert ways.exit_code == 0, ways.output
    table = json.loads(ways.output)["layouts"]
    assert [r["layout"] for r in table if not r["way_exists"]] == [0, 19]
    for args in (["--random", "2", "--all"], ["--random", "2", "--layout", "3"],
                 ["--thesis-figures", "--person", "sighted"], ["--person-param", "forse=1"],
                 ["--person-param", "speed"]):
        bad = runner.invoke(main, ["sim", "corridor", *args, "--out", str(tmp_path / "x")])
        assert bad.exit_code == 2, (args, bad.output)
