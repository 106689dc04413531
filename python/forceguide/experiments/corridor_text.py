"""How a corridor run reads in words: the terminal's line and the figures' title, from its
summary (experiments/corridor.py)."""
from __future__ import annotations

from typing import Any

__all__ = ["corridor_name", "run_line", "run_title"]


def run_line(summary: dict[str, Any]) -> str:
    """One line for the terminal: the corridor, the seed, the outcome and why, the clearance."""
    s = summary
    text = f"{corridor_name(s)} seed {s['seed']}: {s['outcome']}"
    if s["outcome"] == "collided" and s["collision"]["contacts"]:
        c = s["collision"]["contacts"][0]
        text += f" ({c['robot_geom']} -> {c['obstacle_geom']})"
    elif s["stop_reason"]:
        text += f" ({s['stop_reason']})"
    text += f" at {s['time']:.2f} s, min clearance {s['min_clearance']:.3f} m"
    if s.get("way_exists") is not None:
        text += "; a way exists" if s["way_exists"] else f"; no way ({s['way']['reason']})"
    return text


def corridor_name(s: dict[str, Any]) -> str:
    """The corridor as a reader names it: a thesis layout, a figure's, or a random one."""
    if s.get("source") == "random":
        return (f"random corridor {s['layout']} ({len(s['obstacles'])} obstacles, "
                f"{s['corridor']['width']:.2f} m wide)")
    if s.get("source") == "figure":
        return f"corridor with obstacles at positions {tuple(s['positions'])}"
    return f"corridor layout {s['layout']:2d} {tuple(s['positions'])}"


def run_title(summary: dict[str, Any]) -> str:
    """The two-line title of a run's figure and animation."""
    s = summary
    extra = ""
    if s["outcome"] == "collided" and s["collision"]["contacts"]:
        extra = f" ({s['collision']['contacts'][0]['obstacle_geom']})"
    elif s["stop_reason"]:
        extra = f" ({s['stop_reason'].replace('_', ' ')})"
    clear = s["min_clearance"]
    clear_text = "0 m (contact)" if clear <= 0.0 else f"{clear:.2f} m"
    way = ""
    if s.get("way_exists") is not None:
        way = ", a way exists" if s["way_exists"] else f", no way ({s['way']['reason']})"
    return (f"{corridor_name(s).replace('  ', ' ')}, seed {s['seed']}: "
            f"{s['outcome'].replace('_', ' ')}{extra} at {s['time']:.1f} s\n"
            f"{s.get('person', 'blindfolded')} person, shared control {s['shared_control']}, "
            f"min clearance {clear_text}{way}")
