"""The planner's peer benchmark (forceguide.bench_peer): its scene is the C++ benchmark's, and
without the peer installed it says how to install it instead of failing."""
from __future__ import annotations

import builtins
import math

import numpy as np

from forceguide import bench_peer


def test_the_scene_is_the_cpp_benchmarks_corridor():
    # core/bench/workload.hpp: walls at |y| = 1.32 m, a box face at x = 1.5 m for |y - 0.3| < 0.2
    angles = np.array([0.5 * math.pi, -0.5 * math.pi, 0.9, math.atan2(0.3, 1.5), 0.0, math.pi])
    ranges = bench_peer.corridor_scan(angles, 5.6)
    expected = [1.32, 1.32, 1.32 / math.sin(0.9), math.hypot(1.5, 0.3),
                11.2, 11.2]  # straight ahead passes the box (0.1 < y < 0.5); behind: no return
    np.testing.assert_allclose(ranges, expected, rtol=1e-12)


def test_without_the_peer_the_figures_say_how_to_install_it(monkeypatch):
    real_import = builtins.__import__

    def no_dwa(name, *args, **kwargs):
        if name == "dwa":
            raise ImportError("no module named dwa")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dwa)
    figures = bench_peer.peer_figures(500_000.0)
    assert "cython" in figures["skipped"] and bench_peer.PEER in figures["skipped"]
