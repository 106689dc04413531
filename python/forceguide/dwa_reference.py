"""A straightforward Python DWA, in the style of PythonRobotics' dynamic_window_approach.py, on
the same inputs as the core's LocalPlanner: the benchmark's yardstick (figures only, never used
to drive a robot). Same window, samples, roll-out, footprint circles, clearance interpolation
and cost (eq. 4.22); the speed refinement along the chosen arc is left out."""
from __future__ import annotations

import math

import numpy as np


def plan(distance_field: np.ndarray, origin: float, resolution: float, scan_frame, footprint_half,
         params, current, user, goal) -> tuple[float, float, int]:
    """(v, w, arcs evaluated) of the cheapest admissible arc."""
    n = distance_field.shape[0]
    field = distance_field.tolist()
    c0, s0, x0, y0 = scan_frame
    hx, hy = footprint_half
    circles = [(i * 2 * hx / 3, j * 2 * hy / 3) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    radius, outer, inner = math.hypot(hx / 3, hy / 3), math.hypot(hx, hy), min(hx, hy)
    margin = params.safety_margin

    def clearance(x, y):
        xs, ys = c0 * x - s0 * y + x0, s0 * x + c0 * y + y0
        gx, gy = (xs - origin) / resolution - 0.5, (ys - origin) / resolution - 0.5
        ix, iy = math.floor(gx), math.floor(gy)
        if ix < 0 or iy < 0 or ix + 1 >= n or iy + 1 >= n:
            return 0.0
        ux, uy = gx - ix, gy - iy
        d = (1 - uy) * ((1 - ux) * field[iy][ix] + ux * field[iy][ix + 1]) + \
            uy * ((1 - ux) * field[iy + 1][ix] + ux * field[iy + 1][ix + 1])
        return max(0.0, (d - 0.7071067811865476) * resolution)

    def collides(x, y, yaw):
        around = clearance(x, y)
        if around >= outer + margin:
            return False
        if around < inner + margin:
            return True
        c, s = math.cos(yaw), math.sin(yaw)
        return any(clearance(x + c * px - s * py, y + s * px + c * py) < radius + margin for px, py in circles)

    def distance_to_path(x, y):
        k, length = goal.curvature, goal.arc_length
        if abs(k) * length < 1e-9:
            u = min(max(x, 0.0), length)
            return math.hypot(x - u, y)
        r, side = 1.0 / abs(k), 1.0 if k > 0 else -1.0
        cy = side * r
        span = abs(k) * length
        ex, ey = r * math.sin(span), -cy * math.cos(span)
        px, py = x, y - cy
        if side * (0.0 * py + cy * px) >= 0 and side * (px * ey - py * ex) >= 0:
            return abs(math.hypot(px, py) - r)
        return min(math.hypot(x, y), math.hypot(px - ex, py - ey))

    p = params
    v_user = max(0.0, user.vx)
    v_lo = min(max(0.0, current.vx - p.accel * p.window_time), v_user)
    v_hi = min(current.vx + p.accel * p.window_time, v_user)
    w_lo = max(user.wz - p.w_correction, current.wz - p.yaw_accel * p.window_time)
    w_hi = min(user.wz + p.w_correction, current.wz + p.yaw_accel * p.window_time)
    steps = math.ceil(p.horizon / p.sim_dt - 1e-9)
    best, best_cost, evaluated = (0.0, 0.0), math.inf, 0
    for i in range(p.v_samples):
        v = v_lo + (v_hi - v_lo) * i / (p.v_samples - 1)
        for j in range(p.w_samples):
            w = min(max(w_lo + (w_hi - w_lo) * j / (p.w_samples - 1), -v / p.min_turn_radius), v / p.min_turn_radius)
            evaluated += 1
            x = y = yaw = 0.0
            path_sum, t_free, rejected = 0.0, None, False
            for k in range(1, steps + 1):
                t = k * p.sim_dt
                yaw = w * t
                if abs(yaw) < 1e-6:
                    x, y = v * t, 0.5 * v * t * yaw
                else:
                    x, y = v * math.sin(yaw) / w, v * (1 - math.cos(yaw)) / w
                if t_free is None and v > 0 and collides(x, y, yaw):
                    t_free = (k - 1) * p.sim_dt
                    if t_free < p.time_to_collision or v > 2 * p.accel * t_free:
                        rejected = True
                        break
                path_sum += distance_to_path(x, y)
            if rejected:
                continue
            cost = (p.c_d_goal * math.hypot(x - goal.point.x, y - goal.point.y) + p.c_d_path * path_sum / steps
                    + p.c_speed / (v + 1) + 0.01 * abs(w - user.wz))
            if cost < best_cost:
                best, best_cost = (v, w), cost
    return best[0], best[1], evaluated
