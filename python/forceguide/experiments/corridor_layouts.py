"""The obstacle course's geometry (thesis section 4.6.2, fig. 4.17): the corridor, its six
obstacle positions and 20 layouts, corridors drawn at random, and whether a collision-free way
exists for the real footprint (the experiment's lattice search, never the controller's).
Runs and people are in :mod:`.corridor`; batches of runs in :mod:`.corridor_batches`."""
from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

__all__ = [
    "NAME", "CORRIDOR_WIDTH", "CORRIDOR_LENGTH", "ENTRANCE_X", "ROWS", "LANES", "OBSTACLE_SIZE",
    "WALL_THICKNESS", "WALL_HEIGHT", "START_POSE", "TIME_LIMIT", "CLEARANCE_RATE_HZ", "N_POSITIONS",
    "LAYOUTS", "N_LAYOUTS", "OUTCOMES", "position", "layout_positions", "layout_for_seed",
    "CorridorLayout", "RANDOM_CORRIDORS", "random_layouts", "way_through", "way_table", "sighted_path",
    "SPARE_MARGINS", "way_spare",
]

NAME = "corridor"
CORRIDOR_WIDTH = 2.64    #: [m] thesis 4.6.2
CORRIDOR_LENGTH = 3.68   #: [m] thesis 4.6.2
ENTRANCE_X = 0.0         #: [m] world x of the corridor's entrance
ROWS = (1.2, 2.5)        #: [m] x of the two obstacle rows (chosen)
LANES = (-0.8, 0.0, 0.8)  #: [m] y of the three lanes (chosen)
OBSTACLE_SIZE = (0.4, 0.4, 0.5)  #: [m] each obstacle box: length, width, height (chosen)
WALL_THICKNESS = 0.1     #: [m]
WALL_HEIGHT = 1.0        #: [m]
START_POSE = (-0.6, 0.0, 0.0)    #: [m, m, rad] P at rest, facing +x (chosen)
TIME_LIMIT = 40.0        #: [s] of simulated time without reaching the end -> "stopped"
CLEARANCE_RATE_HZ = 100.0
N_POSITIONS = len(ROWS) * len(LANES)
#: every layout: the obstacle positions (indices 0..5) in itertools.combinations order
LAYOUTS: tuple[tuple[int, int, int], ...] = tuple(itertools.combinations(range(N_POSITIONS), 3))
N_LAYOUTS = len(LAYOUTS)  # 20
OUTCOMES = ("reached_end", "stopped", "collided")


def position(p: int) -> tuple[float, float]:
    """World (x, y) of obstacle position p = 3 * row + lane [m]."""
    if not 0 <= p < N_POSITIONS:
        raise ValueError(f"obstacle position must be in 0..{N_POSITIONS - 1}, got {p}")
    return (ENTRANCE_X + ROWS[p // len(LANES)], LANES[p % len(LANES)])


def layout_positions(layout: int) -> tuple[int, int, int]:
    """The three obstacle positions of layout K (itertools.combinations(range(6), 3) order)."""
    if isinstance(layout, bool) or not isinstance(layout, (int, np.integer)):
        raise ValueError(f"layout must be an integer in 0..{N_LAYOUTS - 1} (or None: drawn from "
                         f"the seed), got {layout!r}")
    if not 0 <= int(layout) < N_LAYOUTS:
        raise ValueError(f"layout must be in 0..{N_LAYOUTS - 1} (the C(6,3) = {N_LAYOUTS} "
                         f"combinations of 3 of the 6 obstacle positions), got {layout}")
    return LAYOUTS[int(layout)]


def layout_for_seed(seed: int) -> int:
    """The layout a seed draws when none is given: ``default_rng(seed).integers(20)``."""
    return int(np.random.default_rng(seed).integers(0, N_LAYOUTS))


@dataclass(frozen=True)
class CorridorLayout:
    """One corridor: the walls and the obstacles -- the three of the thesis's layout ``index``
    (``source`` "thesis"), or any boxes (``boxes``, e.g. a random draw: ``source`` "random",
    ``index`` the draw's number, ``positions`` empty)."""

    index: int
    positions: tuple[int, ...]
    width: float = CORRIDOR_WIDTH
    length: float = CORRIDOR_LENGTH
    entrance_x: float = ENTRANCE_X
    obstacle_size: tuple[float, float, float] = OBSTACLE_SIZE
    #: obstacles placed freely instead of at ``positions``: ((cx, cy), (size_x, size_y, height))
    #: each, world frame [m], axis-aligned
    boxes: tuple[tuple[tuple[float, float], tuple[float, float, float]], ...] | None = None
    source: str = "thesis"

    @classmethod
    def of(cls, layout: int, **kw: Any) -> "CorridorLayout":
        return cls(int(layout), layout_positions(layout), **kw)

    @classmethod
    def random(cls, rng: np.random.Generator, index: int = 0) -> "CorridorLayout":
        """A corridor drawn at random (see :data:`RANDOM_CORRIDORS` for the ranges, in the order
        drawn): width, obstacle count, then each obstacle's size and position."""
        r = RANDOM_CORRIDORS
        width = float(rng.uniform(*r["width"]))
        count = int(rng.integers(r["count"][0], r["count"][1] + 1))
        boxes = []
        for _ in range(count):
            sx, sy = (float(v) for v in rng.uniform(*r["size"], size=2))
            lo_x, hi_x = r["x_margin"] + sx / 2, CORRIDOR_LENGTH - r["x_margin"] - sx / 2
            cx = ENTRANCE_X + float(rng.uniform(lo_x, hi_x))
            cy = float(rng.uniform(-width / 2 + sy / 2, width / 2 - sy / 2))
            boxes.append(((round(cx, 4), round(cy, 4)),
                          (round(sx, 4), round(sy, 4), OBSTACLE_SIZE[2])))
        return cls(int(index), (), width=round(width, 4), boxes=tuple(boxes), source="random")

    @property
    def end_x(self) -> float:
        return self.entrance_x + self.length

    @property
    def label(self) -> str:
        if self.source == "random":
            return f"random corridor {self.index} ({len(self.boxes or ())} obstacles, " \
                   f"{self.width:.2f} m wide)"
        if self.source == "figure":
            return f"corridor with obstacles at positions {tuple(self.positions)}"
        return f"corridor layout {self.index} {tuple(self.positions)}"

    def obstacle_boxes(self):
        from forceguide.sim import BoxObstacle

        if self.boxes is not None:
            return [BoxObstacle(tuple(c), tuple(sz), name=f"obstacle{k}")
                    for k, (c, sz) in enumerate(self.boxes)]
        return [BoxObstacle(position(p), self.obstacle_size, name=f"obstacle_p{p}")
                for p in self.positions]

    def walls(self):
        from forceguide.sim import corridor_walls

        return corridor_walls(self.length, self.width, start_x=self.entrance_x,
                              thickness=WALL_THICKNESS, height=WALL_HEIGHT)

    def obstacles(self):
        """Everything placed in the MuJoCo model: the obstacle boxes, then the two walls."""
        return self.obstacle_boxes() + self.walls()

    def passable(self, robot_width: float) -> bool | None:
        """Necessary condition for getting through: every row leaves a free interval across the
        corridor wider than the robot (the rows are 0.9 m apart, free between them). None for
        boxes placed freely (no rows: see :func:`way_through`)."""
        if self.boxes is not None:
            return None
        half = self.width / 2
        for row in range(len(ROWS)):
            ys = sorted(LANES[p % len(LANES)] for p in self.positions if p // len(LANES) == row)
            edges = [-half] + [e for y in ys for e in (y - self.obstacle_size[1] / 2,
                                                       y + self.obstacle_size[1] / 2)] + [half]
            gaps = [edges[i + 1] - edges[i] for i in range(0, len(edges), 2)]
            if max(gaps) <= robot_width:
                return False
        return True

    def describe(self) -> dict[str, Any]:
        positions = list(self.positions) if self.boxes is None else [None] * len(self.boxes)
        corridor = {"width": self.width, "length": self.length,
                    "entrance_x": self.entrance_x, "end_x": self.end_x}
        if self.boxes is None:
            corridor.update({"rows_x": [self.entrance_x + r for r in ROWS], "lanes_y": list(LANES),
                             "obstacle_size": list(self.obstacle_size)})
        return {
            "index": self.index,
            "source": self.source,
            "positions": list(self.positions),
            "obstacles": [{"name": b.name, "position_index": p, "center": list(b.center),
                           "size": list(b.size)}
                          for p, b in zip(positions, self.obstacle_boxes())],
            "walls": [{"name": w.name, "center": list(w.center), "size": list(w.size)}
                      for w in self.walls()],
            "corridor": corridor,
        }


#: What :meth:`CorridorLayout.random` draws, uniformly: the width [m] (the thesis's is 2.64);
#: the obstacle count (integers, both ends included; the thesis has 3); each obstacle's size
#: along x and y [m] (the thesis's 0.4; height 0.5 m, above the laser's plane); its centre
#: ``x_margin`` [m] or more inside the corridor's ends, anywhere across (touching a wall is
#: allowed). Chosen so that about half the draws leave a way for the real footprint.
RANDOM_CORRIDORS: dict[str, Any] = {"width": (1.6, 3.2), "count": (1, 7), "size": (0.2, 0.7),
                                    "x_margin": 0.3}


def random_layouts(n: int, seed: int = 0) -> list[tuple[CorridorLayout, int]]:
    """``n`` random corridors and their simulation seeds: corridor i is drawn from
    ``default_rng(SeedSequence(seed).spawn(n)[i])`` and simulated with that child's first
    32-bit state word as the run's seed (so corridor i is the same whatever n)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the number of random corridors must be a positive integer, got {n!r}")
    out = []
    for i in range(int(n)):
        child = np.random.SeedSequence(int(seed), spawn_key=(i,))
        out.append((CorridorLayout.random(np.random.default_rng(child), i),
                    int(child.generate_state(1)[0])))
    return out


# ------------------------------------------------------------------------ a way through?


def _lattice_boxes(layout: CorridorLayout) -> np.ndarray:
    from .lattice import boxes_of

    return boxes_of(layout.obstacle_boxes())


@functools.lru_cache(maxsize=256)
def _way(layout: CorridorLayout, footprint, params, start: tuple[float, float, float],
         refine: bool):
    from .lattice import FINE, find_way

    boxes = _lattice_boxes(layout)
    result = find_way(boxes, width=layout.width, start=start, goal_x=layout.end_x,
                      footprint=footprint, params=params)
    if refine and result.reason == "no lattice path" and params != FINE:
        fine = find_way(boxes, width=layout.width, start=start, goal_x=layout.end_x,
                        footprint=footprint, params=FINE)
        fine.seconds += result.seconds
        fine.coarse = result
        result = fine
    return result


def way_through(layout: CorridorLayout, spec=None, *, params=None,
                start: Sequence[float] = START_POSE, refine: bool = True):
    """Whether a collision-free forward way exists for the real footprint (the chassis and the
    wheels' swept discs, from ``spec``, the PlatformSpec; default: the default
    configuration's) from ``start`` to the far end (P's x >= end_x): a
    :class:`~forceguide.experiments.lattice.WayResult` (``way_exists``, ``reason``,
    ``describe()`` for the summary). Experiment code, not the controller (see
    :mod:`.lattice`). The default lattice (5 cm, 16 headings) first; where it finds no path
    and cannot prove there is none, with ``refine`` the fine one (2.5 cm, 32 headings: ~0.1-0.5
    s; over 200 random corridors it finds 7 of the 8 ways the coarse one missed). Cached per
    layout."""
    from .lattice import Footprint, LatticeParams

    footprint = Footprint.from_spec(spec)
    return _way(layout, footprint, params or LatticeParams(), tuple(float(v) for v in start),
                bool(refine))


#: [m] The footprint grown by these, a way still exists: the spare a way leaves (chosen: the
#: planner keeps a 5 cm safety margin, and its map measures to the returns to about 1 cm).
SPARE_MARGINS = (0.05, 0.10, 0.15)


def way_spare(layout: CorridorLayout, spec=None, *, start: Sequence[float] = START_POSE) -> float | None:
    """The largest of :data:`SPARE_MARGINS` by which the real footprint can grow and still find
    a way through (0.0: a way only for the footprint itself; None: no way at all)."""
    import dataclasses

    from .lattice import LatticeParams

    if not way_through(layout, spec, start=start).way_exists:
        return None
    spare = 0.0
    for margin in SPARE_MARGINS:
        params = dataclasses.replace(LatticeParams(), margin=margin)
        if not way_through(layout, spec, params=params, start=start, refine=False).way_exists:
            break
        spare = margin
    return spare


def way_table(spec=None) -> list[dict[str, Any]]:
    """For the thesis's 20 layouts: layout, positions, way_exists, reason, search time [s]."""
    rows = []
    for k in range(N_LAYOUTS):
        layout = CorridorLayout.of(k)
        way = way_through(layout, spec)
        rows.append({"layout": k, "positions": list(layout.positions),
                     "way_exists": way.way_exists, "reason": way.reason, "seconds": way.seconds})
    return rows


def sighted_path(layout: CorridorLayout, spec=None, start: Sequence[float] = START_POSE,
                 beyond: float = 0.8):
    """The path a sighted person walks (a :class:`~forceguide.sim.people.ReferencePath`) and how
    it was found: the lattice's path through the corridor for the footprint grown by 0.1 m,
    with a turning radius of 1 m, kept away from obstacles and walls (a clearance cost) and
    with few turns; failing that 0.5 m, failing that the real footprint; with no way at all,
    straight ahead. Continued straight ``beyond`` the far end, so that the walker lets go
    past it."""
    from forceguide.sim.people import ReferencePath

    from .lattice import Footprint, LatticeParams, find_way

    footprint = Footprint.from_spec(spec)
    boxes = _lattice_boxes(layout)
    path, how = None, "straight (no way found)"
    for margin, radius in ((0.1, 1.0), (0.1, 0.5), (0.0, 0.5)):
        res = find_way(boxes, width=layout.width, start=start, goal_x=layout.end_x,
                       footprint=footprint, want_path=True, clearance_weight=0.3, turn_weight=0.2,
                       params=LatticeParams(margin=margin, min_turn_radius=radius))
        if res.way_exists:
            path = res.path[:, :2]
            how = f"lattice: footprint + {margin:g} m, turning radius >= {radius:g} m"
            break
    if path is None:
        path = np.array([[start[0], start[1]], [layout.end_x, start[1]]])
    # ~2 cm spacing, then straight on beyond the end
    step = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(step)])
    keep = np.unique(np.concatenate([np.searchsorted(s, np.arange(0.0, s[-1], 0.02)), [len(s) - 1]]))
    path = path[keep]
    d = path[-1] - path[-2]
    d = d / max(float(np.hypot(*d)), 1e-12)
    path = np.vstack([path, path[-1] + beyond * d])
    return ReferencePath(path), how
