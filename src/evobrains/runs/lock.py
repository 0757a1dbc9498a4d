"""One writer per directory: an OS lock that the kernel drops when its process dies.

``with DirectoryLock(run_dir): ...`` takes an exclusive ``flock`` on ``run_dir/.lock``
without waiting. A second writer (another terminal, a retried scheduler job, a restarted Ray
driver) gets :class:`DirectoryLocked` at once, naming the directory and the holder's process
as the holder wrote it into the lock file. Nothing is left to clean up: the lock belongs to
the open file, so a SIGKILLed holder releases it, and the file itself may stay. Readers
(``evobrains report`` of a finished run, ``ForagingEnv`` loading a ``best.json``) take no
lock and are never blocked.

Network file systems: on Linux, ``flock`` on NFS v4 (and v3 with ``lockd``) is emulated with
POSIX byte-range locks that the server enforces across machines; on file systems mounted
with ``nolock``, or on some FUSE and SMB mounts, a lock may hold only within one machine.
Run one writer per directory there by other means (docs/guarantees.md).
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any

from ..params import ConfigError
from .atomic import write_errors

__all__ = ["DirectoryLock", "DirectoryLocked", "LOCK_NAME", "lock_holder", "vacant"]

LOCK_NAME = ".lock"


class DirectoryLocked(ConfigError):
    """Another process writes this directory; the CLI prints it and exits 2."""


def vacant(path: str | os.PathLike, *, also: tuple[str, ...] = ()) -> bool:
    """True for a path that does not exist, or a folder with nothing in it but a released lock,
    the temp files of atomic writes that a kill interrupted, and the names in ``also``."""
    path = Path(path)
    if not path.exists():
        return True
    ignored = {LOCK_NAME, *also}
    return path.is_dir() and all(
        p.name in ignored or p.name.startswith(".tmp-") for p in path.iterdir()
    )


def lock_holder(path: str | os.PathLike) -> dict[str, Any] | None:
    """What the holder wrote into ``path/.lock`` (pid, host, command, since), if readable."""
    try:
        text = (Path(path) / LOCK_NAME).read_text()
        return json.loads(text) if text.strip() else None
    except (OSError, ValueError):
        return None


class DirectoryLock:
    """Exclusive, non-blocking lock on a directory, held while the context is open."""

    def __init__(self, path: str | os.PathLike, *, what: str = "directory") -> None:
        self.path = Path(path)
        self.what = what
        self._fd: int | None = None

    def acquire(self) -> DirectoryLock:
        with write_errors(self.path / LOCK_NAME):  # a read-only or full disk: WriteFailed
            self.path.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            os.close(fd)
            if e.errno == errno.ENOLCK:
                raise ConfigError(
                    f"{self.what} {str(self.path)!r}: its file system offers no locks (ENOLCK); "
                    "allowed: a local disk, or a network file system with locking "
                    "(docs/guarantees.md)"
                ) from None
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            h = self._holder()
            who = f"process {h.get('pid', '?')} on {h.get('host', '?')}"
            if h.get("command"):
                who += f" ({h['command']})"
            raise DirectoryLocked(
                f"{self.what} {str(self.path)!r}: in use by {who}; allowed: one writer at a "
                "time (wait for it, or stop it first)"
            ) from None
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "command": " ".join(Path(sys.argv[0]).name.split() + sys.argv[1:])[:200],
            "since": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        except OSError:  # a full disk: the lock holds all the same, unnamed
            pass
        self._fd = fd
        return self

    def _holder(self) -> dict[str, Any]:
        """The holder's line; it writes it just after it locks, so a writer that comes at the
        same moment may find it empty for an instant: wait for it, a little."""
        deadline = time.monotonic() + 1.0
        while True:
            h = lock_holder(self.path)
            if h or time.monotonic() > deadline:
                return h or {}
            time.sleep(0.01)

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            try:
                os.ftruncate(fd, 0)
            except OSError:  # a disk gone read-only: the kernel drops the lock all the same
                pass
            finally:
                fcntl.flock(fd, fcntl.LOCK_UN)
                os.close(fd)

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> DirectoryLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
