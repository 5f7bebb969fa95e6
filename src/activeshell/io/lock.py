"""One writer per directory: an advisory lock on ``DIR/.lock`` that names its holder.

A run directory (and a sweep directory) is written by one process at a time: a second
``run --overwrite`` or ``resume`` on a live run would interleave two time series. The lock is
``fcntl.flock`` on a file in the directory, so the operating system releases it when the
holder exits, however it exits (no stale locks after a SIGKILL). The file holds the holder's
pid, host and start time, for the message a refused process prints. Where ``fcntl`` does not
exist (Windows) nothing is locked.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

from activeshell.errors import RunDirectoryError

try:
    import fcntl
except ImportError:  # pragma: no cover - not on POSIX
    fcntl = None

LOCK_NAME = ".lock"


class DirectoryLock:
    """Held from :meth:`acquire` to :meth:`release` (or the process's end)."""

    def __init__(self, directory: str | Path, what: str = "run") -> None:
        self.path = Path(directory) / LOCK_NAME
        self.what = what
        self._file = None

    @property
    def held(self) -> bool:
        return self._file is not None

    def acquire(self) -> None:
        """Take the lock, or raise :class:`RunDirectoryError` naming the process that holds
        it. Taking a lock this object already holds does nothing."""
        if self._file is not None or fcntl is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        f = self.path.open("a+")
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            holder = _holder(f.read())
            f.close()
            raise RunDirectoryError(
                f"{self.path.parent} is in use by {holder}: another {self.what} is writing "
                "there; wait for it to end, stop it, or use another directory") from None
        f.seek(0)
        f.truncate()
        f.write(json.dumps({"pid": os.getpid(), "host": platform.node(),
                            "since": time.strftime("%Y-%m-%dT%H:%M:%S")}))
        f.flush()
        self._file = f

    def holder(self) -> str | None:
        """Who holds the lock now (``process 123 on host (since ...)``), or None if no live
        process does; the lock file is left as it is. Where locks do not exist, None."""
        if self._file is not None:
            return _holder(json.dumps({"pid": os.getpid(), "host": platform.node(),
                                       "since": "now"}))
        if fcntl is None or not self.path.exists():
            return None
        with self.path.open("r") as f:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                return _holder(f.read())
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)
        return None

    def release(self) -> None:
        """Let the lock go (the file stays; an unlocked file means nothing)."""
        if self._file is None:
            return
        try:
            self._file.seek(0)
            self._file.truncate()
            fcntl.flock(self._file.fileno(), fcntl.LOCK_UN)
        finally:
            self._file.close()
            self._file = None

    def __enter__(self) -> DirectoryLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _holder(text: str) -> str:
    """'process 123 on host (since ...)' from the lock file's contents."""
    try:
        info = json.loads(text)
        return f"process {info['pid']} on {info['host']} (since {info['since']})"
    except (ValueError, KeyError, TypeError):
        return "another process"
