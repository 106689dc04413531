"""The lattice's motion primitives (Dubins arcs between headings on the grid, built once per
parameter set) and the footprint checks along each (chunks of poses against the distance field)."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .lattice_geometry import TWO_PI, Footprint, dubins_path, dubins_sample


# ---------------------------------------------------------------------------- primitives


@dataclass(frozen=True)
class LatticeParams:
    """The lattice's resolution (defaults: see the module docstring)."""

    cell: float = 0.05             #: x, y spacing of the lattice states [m]
    headings: int = 16             #: heading directions (22.5 deg)
    min_turn_radius: float = 0.5   #: [m] Mode 1's ICR limit (forward arcs only)
    grid: float = 0.01             #: distance-field raster [m]; cell must be a multiple of it
    slack: float = 0.006           #: collision sampling slack [m] (see the module docstring)
    margin: float = 0.0            #: grown on every footprint disc [m] (0: the real robot)

    def validate(self) -> None:
        if not (self.cell > 0 and self.grid > 0 and self.min_turn_radius > 0 and self.slack > 0):
            raise ValueError(f"LatticeParams needs positive cell, grid, min_turn_radius, slack: {self}")
        ratio = self.cell / self.grid
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"LatticeParams.cell ({self.cell}) must be a whole multiple of grid "
                             f"({self.grid})")
        if self.headings < 4 or self.headings % 4:
            raise ValueError(f"LatticeParams.headings must be a multiple of 4, got {self.headings}")


#: The fine lattice a caller may retry with where the default one finds no path (and cannot
#: prove there is none): half the cell, twice the headings, a 5 mm distance field and 3 mm of
#: sampling slack (~1 cm of conservatism instead of ~2).
FINE = LatticeParams(cell=0.025, headings=32, grid=0.005, slack=0.003)


@dataclass(frozen=True)
class Primitive:
    """A Dubins path from lattice state (0, 0, heading i) to (dx, dy, heading j) [cells]."""

    i: int
    j: int
    dx: int
    dy: int
    length: float                #: [m]
    word: str
    samples: np.ndarray = field(repr=False, compare=False)  #: (n, 3) poses, from the start
    turn: float = 0.0            #: total absolute heading change [rad]


def _templates(params: LatticeParams):
    """(heading change in bins, arc radius or inf, nominal length, lateral offset [m])."""
    R = params.min_turn_radius
    dth = TWO_PI / params.headings
    c = params.cell
    out = [(0, math.inf, 2 * c, 0.0), (0, math.inf, 5 * c, 0.0),
           (0, math.inf, 6 * c, c), (0, math.inf, 6 * c, -c)]
    for sign in (1, -1):
        for radius in (R, 2 * R):
            out.append((sign, radius, radius * dth, 0.0))
        out.append((2 * sign, R, R * 2 * dth, 0.0))
    return out


@functools.lru_cache(maxsize=8)
def primitives(params: LatticeParams = LatticeParams()) -> tuple[tuple[Primitive, ...], ...]:
    """For each start heading, its primitives (Dubins paths to lattice states near the ideal
    ends of :func:`_templates`: straights, side steps, turns of one and two heading bins at R
    and 2R). Sampled every grid/3 of travel (the checks use a subset)."""
    params.validate()
    n, c, R = params.headings, params.cell, params.min_turn_radius
    dth = TWO_PI / n
    out = []
    for i in range(n):
        th = i * dth
        prims: dict[tuple[int, int, int], Primitive] = {}
        for dj, radius, length, lateral in _templates(params):
            j = (i + dj) % n
            th1 = th + dj * dth
            if math.isinf(radius):
                ex, ey = length, lateral
            else:
                ang = dj * dth
                ex, ey = radius * math.sin(abs(ang)), math.copysign(radius * (1 - math.cos(ang)), ang)
            wx = ex * math.cos(th) - ey * math.sin(th)
            wy = ex * math.sin(th) + ey * math.cos(th)
            best = None
            for ddx in (-1, 0, 1):
                for ddy in (-1, 0, 1):
                    gx, gy = int(round(wx / c)) + ddx, int(round(wy / c)) + ddy
                    if gx == 0 and gy == 0:
                        continue
                    res = dubins_path((0.0, 0.0, th), (gx * c, gy * c, th1), R)
                    if res is None:
                        continue
                    word, seg, plen = res
                    turn = sum(p for k, p in zip(word, seg) if k != "S")
                    # no loops: turning at most the heading change plus 30 deg
                    if turn > abs(dj) * dth + math.pi / 6:
                        continue
                    score = abs(plen - math.hypot(ex, ey) if math.isinf(radius) else plen - length) \
                        + 0.5 * turn * R
                    if best is None or score < best[0]:
                        best = (score, gx, gy, word, seg, plen, turn)
            if best is None:
                continue
            _, gx, gy, word, seg, plen, turn = best
            if plen > 2.0 * max(length, math.hypot(ex, ey)) + 2 * c:
                continue
            key = (j, gx, gy)
            if key in prims:
                continue
            ns = max(2, int(math.ceil(plen / (params.grid / 3))) + 1)
            s = np.linspace(0.0, plen, ns)
            samples = dubins_sample((0.0, 0.0, th), word, seg, R, s)
            prims[key] = Primitive(i, j, gx, gy, plen, word, samples, turn)
        out.append(tuple(prims.values()))
    return tuple(out)


# ------------------------------------------------------------------------------- checks


@dataclass
class _Check:
    """A primitive's collision test, in distance-field cells from the start state: the disc
    centres' raster offsets and the distance each needs, grouped in chunks of consecutive
    samples of one disc, each chunk with a bounding disc."""

    prim: Primitive
    ox: np.ndarray          #: (m,) raster offsets of the disc centres, x
    oy: np.ndarray
    need: np.ndarray        #: (m,) distance each needs [m]
    cbx: np.ndarray         #: (c,) each chunk's bounding disc: raster offsets of its centre,
    cby: np.ndarray
    cbrad: np.ndarray       #: ... and the distance it needs [m]
    disc_bounds: tuple[tuple[int, int], ...]  #: each footprint disc's slice of ox, oy, need
    disc_chunks: tuple[tuple[int, int], ...]  #: ... and of cbx, cby, cbrad
    ymax: float             #: the highest point of the swept discs above the start's y [m]
    ymin: float
    bx: int                 #: the whole primitive's bounding disc, raster offsets
    by: int
    brad: float             #: ... and the distance it needs [m]


#: chunk length along a disc's track for the two-level check [m]
_CHUNK = 0.08


@functools.lru_cache(maxsize=8)
def _checks(params: LatticeParams, footprint: Footprint) -> tuple[tuple[_Check, ...], ...]:
    discs = footprint.array
    g = params.grid
    round_err = g / math.sqrt(2.0)
    out = []
    for prims in primitives(params):
        row = []
        for p in prims:
            poses = p.samples
            c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
            # disc centres along the path (n, k)
            X = poses[:, :1] + c[:, None] * discs[None, :, 0] - s[:, None] * discs[None, :, 1]
            Y = poses[:, 1:2] + s[:, None] * discs[None, :, 0] + c[:, None] * discs[None, :, 1]
            ox_l, oy_l, need_l, cbx, cby, cbrad = [], [], [], [], [], []
            disc_bounds, disc_chunks = [], []
            start = 0
            for k in range(len(discs)):
                start_k, chunk_k = start, len(cbx)
                r = float(discs[k, 2])
                xs, ys = X[:, k], Y[:, k]
                # samples so that the disc centre moves at most 2 slack between two kept (its
                # travel between the dense samples is at most the largest step)
                step = np.hypot(np.diff(xs), np.diff(ys))
                stride = max(1, int(2 * params.slack / max(float(step.max()), 1e-12)))
                keep = np.unique(np.concatenate([np.arange(0, len(xs), stride), [len(xs) - 1]]))
                travel = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs[keep]), np.diff(ys[keep])))])
                chunk_of = np.floor(travel / _CHUNK).astype(int)
                for q in np.unique(chunk_of):
                    sel = keep[chunk_of == q]
                    px, py = xs[sel], ys[sel]
                    ox = np.rint(px / g).astype(np.int64)
                    oy = np.rint(py / g).astype(np.int64)
                    cells = np.unique(np.column_stack([ox, oy]), axis=0)
                    ox_l.append(cells[:, 0])
                    oy_l.append(cells[:, 1])
                    need_l.append(np.full(len(cells), r + params.slack + round_err))
                    bxq, byq = int(round(px.mean() / g)), int(round(py.mean() / g))
                    cbx.append(bxq)
                    cby.append(byq)
                    cbrad.append(float(np.max(np.hypot(px - bxq * g, py - byq * g))) + r
                                 + params.slack + round_err)
                    start += len(cells)
                disc_bounds.append((start_k, start))
                disc_chunks.append((chunk_k, len(cbx)))
            rr = discs[None, :, 2]
            cx, cy = 0.5 * (X.max() + X.min()), 0.5 * (Y.max() + Y.min())
            bxr, byr = int(round(cx / g)), int(round(cy / g))
            brad = float(np.max(np.hypot(X - bxr * g, Y - byr * g) + rr)) + params.slack + round_err
            ymax = float(np.max(Y + rr)) + params.slack
            ymin = float(np.min(Y - rr)) - params.slack
            row.append(_Check(p, np.concatenate(ox_l), np.concatenate(oy_l), np.concatenate(need_l),
                              np.array(cbx), np.array(cby), np.array(cbrad), tuple(disc_bounds),
                              tuple(disc_chunks),
                              ymax, ymin, bxr, byr, brad))
        out.append(tuple(row))
    return tuple(out)
