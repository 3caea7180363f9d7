"""A folder's lock: one job at a time on a run or sweep folder.

The lock is a small JSON file (host, process id, start time, command) created atomically
(O_CREAT | O_EXCL), so of two jobs started together exactly one gets it. A lock whose process is
gone (same host, no such pid) is stale: it is cleared and taken. A lock from another host cannot
be checked from here and is left to the user. With several processes (jax.distributed) only the
primary takes the lock; the others learn whether it got it. The lock file this process created is
remembered by its device and inode, so a job can tell that its folder was deleted or replaced
under it (`replaced`).
"""
from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import time
from pathlib import Path

from mjx_infant.errors import UsageError
from mjx_infant.jobs import processes

# A lock file still empty this long after its creation was left by a process killed between
# creating and writing it.
_EMPTY_GRACE_S = 10.0

# (st_dev, st_ino) of each lock file this process holds, by its absolute path
_taken: dict[str, tuple[int, int]] = {}


def _alive(pid) -> bool:
    if not isinstance(pid, int) or pid <= 0:  # os.kill(-1 or 0, ...) would address a whole group
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _holder(path: Path) -> dict | None:
    """The lock's record, {} when it cannot be read yet, None when there is no lock."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    try:
        record = json.loads(text)
    except ValueError:
        return {}
    return record if isinstance(record, dict) else {}


def _stale(path: Path, record: dict) -> bool:
    if not record:
        try:
            return time.time() - path.stat().st_mtime > _EMPTY_GRACE_S
        except FileNotFoundError:
            return True
    return record.get("host") == socket.gethostname() and not _alive(record.get("pid"))


def _mine(record: dict | None) -> bool:
    return bool(record) and record.get("pid") == os.getpid() and record.get("host") == socket.gethostname()


def acquire(path: Path, folder: Path) -> bool:
    """Takes the lock file `path` of `folder` (creating the folder), or raises UsageError naming
    the job that holds it. An unwritable folder is a UsageError too. Returns False when this
    process holds it already (a sweep holds its points' locks while it runs their groups)."""
    me = {"host": socket.gethostname(), "pid": os.getpid(), "since": time.strftime("%Y-%m-%d %H:%M:%S"),
          "command": " ".join(sys.argv)}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for _ in range(2):  # a second try after clearing a stale lock
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                record = _holder(path)
                if _mine(record):
                    return False
                if record is None or _stale(path, record):
                    path.unlink(missing_ok=True)
                    continue
                raise UsageError(f"{folder} is in use by process {record.get('pid', '?')} on host "
                                 f"{record.get('host', '?')} (since {record.get('since', '?')}); wait for it to end, "
                                 f"or if that job is gone, delete {path}") from None
            with os.fdopen(fd, "w") as f:
                f.write(json.dumps(me) + "\n")
                st = os.fstat(f.fileno())
            _taken[str(path.absolute())] = (st.st_dev, st.st_ino)
            return True
    except OSError as e:
        raise UsageError(f"cannot write to {folder}: {e.strerror or e}") from None
    raise UsageError(f"could not take the lock {path}: another job takes it at the same time")


def release(path: Path) -> None:
    """Removes the lock if this process holds it."""
    identity = _taken.pop(str(path.absolute()), None)
    if _mine(_holder(path)) and not _differs(path, identity):
        path.unlink(missing_ok=True)


def _differs(path: Path, identity: tuple[int, int] | None) -> bool:
    try:
        st = os.stat(path)
    except OSError:
        return True
    return identity is not None and (st.st_dev, st.st_ino) != identity


def replaced(path: Path) -> bool:
    """Whether the lock file this process took at `path` is gone or is another file: its folder was
    deleted (or moved) and perhaps made again. False for a lock this process did not take."""
    identity = _taken.get(str(path.absolute()))
    return identity is not None and _differs(path, identity)


@contextlib.contextmanager
def held(locks: list[tuple[Path, Path]]):
    """Holds every (lock file, folder) while the block runs (taken by the primary process only);
    a lock this process holds already stays with its outer holder."""
    taken: list[Path] = []
    error = None
    if processes.is_primary():
        try:
            for path, folder in locks:
                if acquire(path, folder):
                    taken.append(path)
        except UsageError as e:
            error = e
    failed = processes.any_process(error is not None)
    try:
        if error is not None:
            raise error
        if failed:
            raise UsageError(f"the primary process could not lock {locks[0][1]}")
        yield
    finally:
        for path in reversed(taken):
            release(path)
