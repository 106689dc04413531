"""Temporary files beside a target, named after their writer's process, and the removal of
those a killed writer left (issue 13: kill -9 left .partial bag folders, hidden replay and
video temporaries, piling up over reruns). The one owner of that naming: runs.atomic_path, the
bag writer and the replay use it.

A temporary of ``target`` is ``.{target.name}.{pid}.{random}{suffix}`` in target's folder.
Before making one, any other temporary of the same target whose pid is not a live process is
removed: a rerun cleans what a killed run left, and never touches a live writer's file."""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["temporary_beside", "remove_leftovers"]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def remove_leftovers(target: str | Path) -> list[Path]:
    """Remove the temporaries of ``target`` whose writer is gone; the paths removed."""
    target = Path(target)
    prefix = f".{target.name}."
    removed = []
    if not target.parent.is_dir():
        return removed
    for path in target.parent.glob(f"{prefix}*"):
        pid = path.name[len(prefix):].split(".", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid() or _alive(int(pid)):
            continue  # not ours to judge (an older name), ours, or a live writer's
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed.append(path)
    return removed


def temporary_beside(target: str | Path, suffix: str = "", directory: bool = False) -> Path:
    """A new temporary file (or folder) beside ``target``, after removing dead writers' ones."""
    target = Path(target)
    remove_leftovers(target)
    prefix = f".{target.name}.{os.getpid()}."
    if directory:
        return Path(tempfile.mkdtemp(prefix=prefix, suffix=suffix, dir=target.parent))
    fd, name = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=target.parent)
    os.close(fd)
    return Path(name)
