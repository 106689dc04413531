"""Is there a collision-free way through? A state-lattice search for the real footprint.

Experiment code, not the controller: the corridor scenario uses it to record, for each layout,
whether *any* forward motion of the real platform gets from the start pose to the far end
(``way_exists`` in the summary), so that "stopped" can be told apart from "could not have
passed", and the sighted person walks the path it finds.

What it searches
----------------
Forward motion with a turning radius >= ``min_turn_radius`` (0.5 m, Mode 1's ICR limit): the
platform as a car, no reversing, no turning on the spot, no crab motion (Modes 2 and 3 can do
more: a way found here exists for Mode 1 alone; none found means none in Mode 1).

The footprint (:class:`Footprint`, from the PlatformSpec the simulator builds its model from) is
the chassis box (0.50 x 0.50 m) plus, for each wheel, the disc it sweeps while steering: the
wheel (a 2R x width rectangle) is centred L_arm from its steering axis A_i along the axle, so it
stays within ``hypot(L_arm + width/2, R)`` = 0.136 m of A_i, at (+-0.177, +-0.177): the footprint
reaches 0.313 m from P along x and y whatever the steering (0.287 m over the wheels in Mode 1).
For the search the footprint is an exact union of discs: the four swept discs and one disc on
P covering what they leave of the chassis (radius 0.258 m: it bulges 7.6 mm beyond the chassis's
side faces at their middles, the only over-approximation).

How (a state lattice, every edge exactly feasible)
--------------------------------------------------
* States (x, y, heading) on a grid: ``cell`` (5 cm) in x and y from the start pose, ``headings``
  (16, 22.5 deg) directions.
* Motion primitives: for each start heading, about ten Dubins paths (the shortest curves with
  curvature <= 1/min_turn_radius, arcs and straights) from the state to lattice states ahead:
  straights, one-cell side steps, quarter- and half-bin turns at R and 2R (:func:`primitives`).
  Each ends exactly on a lattice state, so chains of them are drivable paths, tangent-continuous.
* Collisions: an exact Euclidean distance field of the obstacle boxes on a ``grid`` (1 cm)
  raster, computed once per corridor; the walls are the half-planes |y| >= width/2 and are
  tested exactly (along the whole search, before the entrance and past the far end too: the
  way must stay within the corridor's strip, never go round a wall's end). A primitive is free from a state if along it (sampled so that no disc centre
  moves more than 2 ``slack`` between samples) every disc k keeps distance >= r_k + ``slack`` +
  grid/sqrt(2) (the distance field is 1-Lipschitz: what is checked at the raster cell bounds the
  true distance) -- conservative by ~1.5 cm at most. Most edges are decided by one look-up of
  the primitive's bounding disc; only those near an obstacle are checked sample by sample,
  all in numpy.
* Reachability: breadth-first search on the edge graph (scipy.sparse.csgraph) from the start
  state; a way exists if a state with x >= ``goal_x`` is reached. For a path (the sighted
  person's) a Dijkstra search on lengths plus a clearance and a turning cost.
* Before the search, a certificate of no way: P's inscribed disc (radius 0.25 m, inside the
  chassis) must itself be free, so if the obstacles inflated by it cut the corridor (a 2-D flood
  fill on the distance field) no motion at all gets through: ``reason`` "blocked".
* A path found is re-checked exactly (analytic distances to the boxes at 2 mm of travel).

``way_exists`` True is thus a certificate (a drivable, checked path); False means "blocked" (no
motion of any kind passes) or "no lattice path" (none at this resolution: a way tighter than a
couple of centimetres might be missed). Callers may retry the latter with :data:`FINE` (2.5 cm,
32 headings, ~1 cm of conservatism): over 200 random corridors it finds 7 of the 8 ways the
default lattice misses (the corridor scenario does, :func:`~.corridor.way_through`).

Speed (one core of this machine): ~50 ms per corridor of the thesis's size (~6 ms when the
inscribed-disc certificate settles it), of which ~10 ms the distance field, ~35 ms the edges
(~200 000 of them, most decided by one look-up), ~7 ms the graph and its breadth-first search;
the fine lattice 0.1-0.5 s. The primitives and their checks are built once per parameter set
and footprint (~0.35 s; ~1 s for the fine lattice).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .lattice_geometry import TWO_PI, Footprint, boxes_of, distance_to_boxes, dubins_path  # noqa: F401
from .lattice_primitives import (FINE, LatticeParams, Primitive, _Check, _checks,  # noqa: F401
                                 primitives)

__all__ = ["Footprint", "LatticeParams", "FINE", "Primitive", "WayResult", "dubins_path", "primitives",
           "find_way", "boxes_of", "distance_to_boxes"]


# ------------------------------------------------------------------------------- search


@dataclass
class WayResult:
    """What :func:`find_way` found."""

    way_exists: bool
    reason: str                  #: "path", "blocked", "no lattice path", "start in collision"
    seconds: float               #: wall time of the search [s]
    states: int = 0              #: lattice states (free ones)
    edges: int = 0               #: free edges
    reached: int = 0             #: states reachable from the start
    path: np.ndarray | None = None   #: (n, 3) poses x, y, yaw every ~1 cm, if asked for
    path_length: float | None = None
    path_clearance: float | None = None  #: the path's smallest footprint-obstacle distance [m]
    params: LatticeParams = field(default_factory=LatticeParams)
    footprint: Footprint | None = None
    coarse: "WayResult | None" = None  #: the first search's result when this one refines it

    def describe(self) -> dict[str, Any]:
        out = {"way_exists": self.way_exists, "reason": self.reason,
               "seconds": self.seconds, "states": self.states, "edges": self.edges,
               "reached": self.reached,
               "lattice": {"cell": self.params.cell, "headings": self.params.headings,
                           "min_turn_radius": self.params.min_turn_radius,
                           "grid": self.params.grid, "slack": self.params.slack,
                           "margin": self.params.margin}}
        if self.footprint is not None:
            out["footprint"] = {"discs": [list(d) for d in self.footprint.discs],
                                "bulge": self.footprint.bulge,
                                "inscribed": self.footprint.inscribed,
                                "reach": self.footprint.reach,
                                "description": self.footprint.description}
        if self.path_length is not None:
            out["path_length"] = self.path_length
            out["path_clearance"] = self.path_clearance
        out["refined"] = self.coarse is not None
        if self.coarse is not None:
            out["coarse"] = {"reason": self.coarse.reason, "seconds": self.coarse.seconds}
        return out


def find_way(boxes: np.ndarray, *, width: float, start: Sequence[float], goal_x: float,
             footprint: Footprint | None = None, params: LatticeParams = LatticeParams(),
             want_path: bool = False, clearance_weight: float = 0.0,
             turn_weight: float = 0.0, y_center: float = 0.0) -> WayResult:
    """Search forward motions from ``start`` (x, y, yaw; yaw must be on a lattice heading) to
    any pose with x >= ``goal_x`` in a corridor |y - y_center| < width/2 with the obstacle
    ``boxes`` ((n, 5): cx, cy, half_x, half_y, yaw; see :func:`boxes_of`; the walls are the
    corridor's sides, not boxes). ``want_path``: also return the path, the shortest under
    length + ``clearance_weight`` * sum(1 / clearance) * cell + ``turn_weight`` * |turn| [m]."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order, dijkstra

    wall0 = time.perf_counter()
    params.validate()
    if footprint is None:
        footprint = Footprint.from_spec()
    if params.margin:
        footprint = Footprint(tuple((x, y, r + params.margin) for x, y, r in footprint.discs),
                              footprint.bulge + params.margin, footprint.inscribed + params.margin,
                              footprint.description + f" + margin {params.margin:g} m")
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 5)
    n_head, c, g = params.headings, params.cell, params.grid
    m = int(round(c / g))
    x0, y0, yaw0 = (float(v) for v in start)
    i0 = yaw0 / (TWO_PI / n_head)
    if abs(i0 - round(i0)) > 1e-6:
        raise ValueError(f"the start heading {yaw0} rad is not one of the {n_head} lattice headings")
    i0 = int(round(i0)) % n_head
    half = width / 2.0
    y_lo, y_hi = y_center - half, y_center + half
    checks = _checks(params, footprint)
    reach = max(max(ch.brad for ch in row) for row in checks) + c
    # lattice: x from a little behind the start to past the goal line; y across the corridor
    nx = int(math.ceil((goal_x - x0) / c)) + 3
    ix_lo = -2
    iy_lo = int(math.floor((y_lo - y0) / c))
    iy_hi = int(math.ceil((y_hi - y0) / c))
    ny = iy_hi - iy_lo + 1
    nxl = nx - ix_lo
    # distance field, raster aligned with the lattice (lattice cell (ix, iy) = raster
    # (ix * m + pad, iy * m + pad) after the shift), padded by the primitives' reach
    pad = int(math.ceil(reach / g)) + 2
    rx = (nxl - 1) * m + 2 * pad + 1
    ry = (ny - 1) * m + 2 * pad + 1
    gx = x0 + (ix_lo * m - pad + np.arange(rx)) * g
    gy = y0 + (iy_lo * m - pad + np.arange(ry)) * g
    if len(boxes):
        field_d = distance_to_boxes(gx[:, None], gy[None, :], boxes)
    else:
        field_d = np.full((rx, ry), np.inf)
    result = WayResult(False, "", 0.0, params=params, footprint=footprint)

    # certificate of no way: P's inscribed disc must be free; flood fill of {d >= inscribed}
    # within the corridor from the start
    blocked = _inscribed_barrier(field_d, gx, gy, x0, y0, goal_x, y_lo, y_hi, footprint.inscribed)
    if blocked is not None:
        result.reason = blocked
        result.seconds = time.perf_counter() - wall0
        return result

    # free lattice states: P's disc clear of the boxes and the walls; then edges
    lx = x0 + (ix_lo + np.arange(nxl)) * c
    ly = y0 + (iy_lo + np.arange(ny)) * c
    rxi = (np.arange(nxl) * m + pad)[:, None]          # raster index of lattice x
    ryi = (np.arange(ny) * m + pad)[None, :]
    d_state = field_d[rxi, ryi]                          # (nxl, ny)
    ok_state = (d_state >= footprint.inscribed) & (ly[None, :] - footprint.inscribed >= y_lo) \
        & (ly[None, :] + footprint.inscribed <= y_hi)
    n_cells = nxl * ny
    src_all, dst_all, prim_all = [], [], []
    flat = [ch for row in checks for ch in row]
    index = {id(ch): k for k, ch in enumerate(flat)}
    cand_x, cand_y = np.nonzero(ok_state)
    dflat = np.ascontiguousarray(field_d).ravel()
    for i in range(n_head):
        for ch in checks[i]:
            p = ch.prim
            ex, ey = cand_x + p.dx, cand_y + p.dy
            inside = (ex >= 0) & (ex < nxl) & (ey >= 0) & (ey < ny)
            sx, sy = cand_x[inside], cand_y[inside]
            ex, ey = ex[inside], ey[inside]
            yy = ly[sy]
            ok = (yy + ch.ymax <= y_hi) & (yy + ch.ymin >= y_lo) & ok_state[ex, ey]
            sx, sy, ex, ey = sx[ok], sy[ok], ex[ok], ey[ok]
            if not len(sx):
                continue
            # one look-up decides most edges: the bounding disc of all that the path sweeps
            base = (sx * m + pad) * ry + (sy * m + pad)
            easy = dflat.take(base + (ch.bx * ry + ch.by)) >= ch.brad
            hard = np.flatnonzero(~easy)
            if len(hard):
                easy[hard[_hard_edges(dflat, ry, base[hard], ch)]] = True
            sx, sy, ex, ey = sx[easy], sy[easy], ex[easy], ey[easy]
            src_all.append(i * n_cells + sx * ny + sy)
            dst_all.append(p.j * n_cells + ex * ny + ey)
            prim_all.append(np.full(len(sx), index[id(ch)], dtype=np.int64))
    src = np.concatenate(src_all) if src_all else np.zeros(0, dtype=np.int64)
    dst = np.concatenate(dst_all) if dst_all else np.zeros(0, dtype=np.int64)
    prim = np.concatenate(prim_all) if prim_all else np.zeros(0, dtype=np.int64)
    result.states = int(ok_state.sum()) * n_head
    result.edges = int(len(src))
    sx0, sy0 = -ix_lo, -iy_lo
    start_id = i0 * n_cells + sx0 * ny + sy0
    if not ok_state[sx0, sy0] or _footprint_distance(np.array([[x0, y0, yaw0]]), boxes,
                                                     footprint, y_lo, y_hi)[0] < 0.0:
        result.reason = "start in collision"
        result.seconds = time.perf_counter() - wall0
        return result
    n_nodes = n_head * n_cells
    goal_ix = int(np.searchsorted(lx, goal_x - 1e-9))
    # each edge's primitive, by (source, destination): one per pair (primitives of a heading
    # end on distinct states)
    ones = np.ones(len(src))
    graph = csr_matrix((ones, (src, dst)), shape=(n_nodes, n_nodes))
    order, pred = breadth_first_order(graph, start_id, directed=True, return_predecessors=True)
    result.reached = int(len(order))
    goals = order[(order % n_cells) // ny >= goal_ix]
    if not len(goals):
        result.reason = "no lattice path"
        result.seconds = time.perf_counter() - wall0
        return result
    if want_path:  # the shortest under the costs, not BFS's fewest primitives
        lengths = np.array([ch.prim.length for ch in flat])[prim]
        weights = lengths + turn_weight * np.array([ch.prim.turn for ch in flat])[prim]
        if clearance_weight:  # the clearance of the destination, to the boxes and the walls
            wall = np.minimum(y_hi - ly, ly - y_lo)[None, :]
            near = np.minimum(d_state, wall).ravel()
            cl = np.maximum(near[dst % n_cells] - footprint.reach, 0.02)
            weights = weights + clearance_weight * c / cl
        graph = csr_matrix((weights, (src, dst)), shape=(n_nodes, n_nodes))
        dist, pred = dijkstra(graph, indices=start_id, return_predecessors=True)
        goal_nodes = goals[np.isfinite(dist[goals])]
        end = int(goal_nodes[np.argmin(dist[goal_nodes])])
    else:
        end = int(goals[0])
    nodes = [end]
    while nodes[-1] != start_id:
        nodes.append(int(pred[nodes[-1]]))
    nodes.reverse()
    by_key = {(ch.prim.i, ch.prim.j, ch.prim.dx, ch.prim.dy): ch.prim for ch in flat}
    poses = [np.array([[x0, y0, yaw0]])]
    for a, b in zip(nodes[:-1], nodes[1:]):
        ia, ib = a // n_cells, b // n_cells
        ax_, ay_ = (a % n_cells) // ny, (a % n_cells) % ny
        bx_, by_ = (b % n_cells) // ny, (b % n_cells) % ny
        p = by_key[(ia, ib, bx_ - ax_, by_ - ay_)]
        poses.append(p.samples[1:] + np.array([lx[ax_], ly[ay_], 0.0]))
    path = np.vstack(poses)
    path[:, 2] = np.unwrap(path[:, 2])
    clearance = float(np.min(_footprint_distance(path, boxes, footprint, y_lo, y_hi)))
    if clearance < 0.0:  # the conservative checks make this impossible: a bug if it happens
        raise AssertionError(f"find_way: the lattice path touches an obstacle ({clearance:.4f} m)")
    result.way_exists, result.reason = True, "path"
    result.path_clearance = clearance
    result.path_length = float(np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1])).sum())
    if want_path:
        result.path = path
    result.seconds = time.perf_counter() - wall0
    return result


def _hard_edges(flat: np.ndarray, ry_size: int, base: np.ndarray, ch: _Check) -> np.ndarray:
    """Which of the edges from raster cells ``base`` (flat indices into the distance field
    ``flat``, ``ry_size`` cells per row) are free: the bounding discs of each disc's chunks
    first; a disc's samples only where one of its chunks fails that."""
    coarse = flat.take(base[:, None] + (ch.cbx * ry_size + ch.cby)[None, :]) >= ch.cbrad[None, :]
    alive = np.ones(len(base), dtype=bool)
    lin = ch.ox * ry_size + ch.oy
    for (a, b), (qa, qb) in zip(ch.disc_bounds, ch.disc_chunks):
        sel = np.flatnonzero(alive & ~coarse[:, qa:qb].all(axis=1))
        if not len(sel):
            continue
        ok = (flat.take(base[sel, None] + lin[None, a:b]) >= ch.need[None, a:b]).all(axis=1)
        alive[sel[~ok]] = False
    return alive


def _footprint_distance(poses: np.ndarray, boxes: np.ndarray, footprint: Footprint,
                        y_lo: float, y_hi: float) -> np.ndarray:
    """Exact smallest distance of the footprint's discs to the boxes and walls at each pose."""
    d = footprint.array
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
    X = poses[:, :1] + c * d[None, :, 0] - s * d[None, :, 1]
    Y = poses[:, 1:2] + s * d[None, :, 0] + c * d[None, :, 1]
    r = d[None, :, 2]
    walls = np.minimum(y_hi - (Y + r), (Y - r) - y_lo)
    if len(boxes):
        dist = distance_to_boxes(X, Y, boxes) - r
        dist = np.minimum(dist, walls)
    else:
        dist = walls
    return dist.min(axis=1)


def _inscribed_barrier(field_d, gx, gy, x0, y0, goal_x, y_lo, y_hi, radius) -> str | None:
    """"blocked" if P (whose disc of ``radius`` must be free) cannot reach x >= goal_x through
    the raster, "start in collision" if it is not free at the start, else None."""
    from scipy import ndimage

    free = (field_d >= radius) & (gy[None, :] - radius >= y_lo) & (gy[None, :] + radius <= y_hi)
    ix0 = int(np.argmin(np.abs(gx - x0)))
    iy0 = int(np.argmin(np.abs(gy - y0)))
    if not free[ix0, iy0]:
        return "start in collision"
    labels, _ = ndimage.label(free)
    lab = labels[ix0, iy0]
    goal_cols = gx >= goal_x
    if not np.any(labels[goal_cols] == lab):
        return "blocked"
    return None
