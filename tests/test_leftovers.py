"""What a killed run leaves is removed by the next one; a live writer's file never is (issue 13)."""
from __future__ import annotations

import os
import subprocess
import sys
import time

from forceguide.leftovers import remove_leftovers, temporary_beside


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid  # finished and reaped: no process has it (pids are not reused this fast)


def test_a_killed_writers_temporaries_go_and_a_live_writers_stay(tmp_path):
    target = tmp_path / "out.csv"
    dead = tmp_path / f".out.csv.{_dead_pid()}.abc.tmp"
    dead.write_text("half")
    dead_bag = tmp_path / f".out.csv.{_dead_pid()}.xyz.partial"
    dead_bag.mkdir()
    (dead_bag / "data.mcap").write_bytes(b"\0" * 10)
    live = tmp_path / f".out.csv.{os.getppid()}.def.tmp"  # our parent: alive
    live.write_text("being written")
    other = tmp_path / ".other.csv.1.tmp"  # another target's
    other.write_text("x")
    made = temporary_beside(target, ".tmp")
    assert not dead.exists() and not dead_bag.exists()
    assert live.exists() and other.exists() and made.exists()
    assert made.name.startswith(f".out.csv.{os.getpid()}.")
    assert remove_leftovers(target) == []  # ours is ours


def test_pool_workers_die_with_a_parent_killed_hard(tmp_path):
    # a parent that starts a spawn pool with the project's initializer, prints its workers'
    # pids, gives them a 30 s task each (a trial) and is then killed -9: the workers must not
    # outlive it (idle workers see their pipe close; busy ones ran on, orphaned)
    script = tmp_path / "parent.py"
    script.write_text(
        "import multiprocessing as mp, os, sys, time\n"
        "from forceguide.experiments.runs import worker_init\n"
        "def pid(_):\n    time.sleep(0.2)\n    return os.getpid()\n"
        "if __name__ == '__main__':\n"
        "    pool = mp.get_context('spawn').Pool(2, initializer=worker_init)\n"
        "    pids = sorted(set(pool.map(pid, range(8))))\n"
        "    pool.map_async(time.sleep, [30, 30])\n"
        "    time.sleep(0.5)\n"
        "    print(*pids, flush=True)\n"
        "    time.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert workers
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 5.0
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [p for p in alive if _running(p)]
    assert not alive, f"workers {alive} outlived their parent"


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"  # a zombie has exited
    except FileNotFoundError:
        return False
