"""One writer per directory: an OS lock that the kernel drops when its process dies.

``with DirectoryLock(run_dir): ...`` takes an exclusive ``flock`` on ``run_dir/.lock``
without waiting. A second writer (another terminal, a retried scheduler job, a restarted Ray
driver) gets :class:`DirectoryLocked` at once, naming the directory and the process that
holds it: the holder writes its pid, host and command into the lock file; where that process
no longer runs while the lock is still held, the message names the live processes that hold
the file open instead (from ``/proc``). Nothing is left to clean up: the lock belongs to the
open file, so a SIGKILLed holder releases it, and the file itself may stay; the next writer
takes it over with one line on stderr (``note: took over the lock of DIR from process PID,
which no longer runs``). Readers (``evobrains report`` of a finished run, ``ForagingEnv``
loading a ``best.json``) take no lock and are never blocked.

A process forked while this one holds a lock (a pool's worker: the report's figure workers,
the arm's method runs) gets a copy of the lock's file descriptor, and a copy keeps the lock
held for as long as it is open, however the holder ended. So each forked child closes its
copies at once (never unlocking: that would drop the parent's lock), and ends when the
process that forked it ends (:func:`exit_with_parent`): a helper that outlived its writer
would write the directory without the lock, or idle for good. A spawned child (fork and exec)
inherits no lock: the descriptor is opened non-inheritable (close-on-exec).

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
import threading
import time
from pathlib import Path
from typing import Any

from ..params import ConfigError
from .atomic import write_errors

__all__ = [
    "DirectoryLock",
    "DirectoryLocked",
    "LOCK_NAME",
    "exit_with_parent",
    "holder_alive",
    "lock_holder",
    "vacant",
]

LOCK_NAME = ".lock"
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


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


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this host runs (a zombie, which has ended, does not)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except PermissionError:
        return True  # another user's
    except (OSError, OverflowError):
        return False
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True  # no /proc here (macOS): kill(0) is all there is
    return stat.rsplit(")", 1)[-1].split()[:1] != ["Z"]


def holder_alive(holder: dict[str, Any] | None) -> bool | None:
    """Whether the process a lock file names still runs: None where it cannot be told (no
    holder named, or one of another host)."""
    if not holder or holder.get("host") != socket.gethostname():
        return None
    try:
        return _pid_alive(int(holder["pid"]))
    except (KeyError, ValueError, TypeError):
        return None


def _command(pid: int) -> str:
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return ""
    words = [w.decode(errors="replace") for w in raw.split(b"\0") if w]
    return " ".join([Path(words[0]).name, *words[1:]])[:200] if words else ""


def _openers(fd: int) -> list[int]:
    """The other processes of this host that hold the file of ``fd`` open (from /proc; empty
    where there is no /proc, or the file is open only in processes we may not look into)."""
    st = os.fstat(fd)
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        pid = int(proc.name)
        if pid == os.getpid():
            continue
        try:
            fds = list((proc / "fd").iterdir())
        except OSError:
            continue
        for link in fds:
            try:
                s = link.stat()
            except OSError:
                continue
            if (s.st_dev, s.st_ino) == (st.st_dev, st.st_ino):
                found.append(pid)
                break
    return sorted(found)


def _parent_death_signal() -> None:
    """Linux: have the kernel SIGKILL this process when the thread that started it ends."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # no prctl in this C library: the watch below does it
        pass


def exit_with_parent(parent: int, *, death_signal: bool = True, period_s: float = 0.5) -> None:
    """End this process when the process ``parent`` that started it ends, however it ends
    (SIGKILL included): on Linux at once, by a parent-death signal (``death_signal``: only
    where the thread that started this process lives as long as its process, since the
    kernel sends it when that thread ends), and everywhere within ``period_s`` by a daemon
    thread that watches for a new parent id (POSIX gives an orphan another parent). A parent
    that died before this was called is seen by the first check."""
    if death_signal:
        _parent_death_signal()
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


_HELD: dict[int, DirectoryLock] = {}  # this process's locks, by file descriptor
_FORKING: list[Any] = [0, False]  # the forking process's pid, and whether its main thread forks


def _before_fork() -> None:
    _FORKING[:] = [os.getpid(), threading.current_thread() is threading.main_thread()]


def _after_fork_in_child() -> None:
    """A forked child: close the copies of the parent's locks (never unlock them: that would
    drop the parent's lock), and end with the parent (the module's docstring says why)."""
    if not _HELD:
        return
    held = list(_HELD.values())
    _HELD.clear()
    for lock in held:
        fd, lock._fd = lock._fd, None
        if fd is not None:
            os.close(fd)
    exit_with_parent(_FORKING[0], death_signal=_FORKING[1])


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_before_fork, after_in_child=_after_fork_in_child)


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
            try:
                raise self._refusal(e, fd) from None
            finally:
                os.close(fd)
        self._take_over(lock_holder(self.path))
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
        _HELD[fd] = self
        return self

    def _take_over(self, before: dict[str, Any] | None) -> None:
        """One line on stderr where a holder ended without releasing the lock (killed): its
        record is still in the file, though the kernel dropped its lock."""
        if not before or (before.get("pid"), before.get("host")) == (
            os.getpid(),
            socket.gethostname(),
        ):
            return  # released, or left by this very process (a disk gone read-only)
        pid = before.get("pid", "?")
        if holder_alive(before) is False:
            who = f"process {pid}, which no longer runs"
        elif before.get("host") == socket.gethostname():
            who = f"process {pid}, which no longer holds it"
        else:
            who = f"process {pid} on {before.get('host', '?')}, which no longer holds it"
        print(f"note: took over the lock of {self.path} from {who}", file=sys.stderr, flush=True)

    def _refusal(self, e: OSError, fd: int) -> Exception:
        """The error for a lock not taken: the file system has none, or another writer."""
        if e.errno == errno.ENOLCK:
            return ConfigError(
                f"{self.what} {str(self.path)!r}: its file system offers no locks (ENOLCK); "
                "allowed: a local disk, or a network file system with locking "
                "(docs/guarantees.md)"
            )
        if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return e
        h = self._holder()
        host = h.get("host", "?")
        who = f"process {h.get('pid', '?')} on {host}"
        if h.get("command"):
            who += f" ({h['command']})"
        if holder_alive(h) is False:  # ended, but a process it started holds the lock open
            live = [f"{p} ({_command(p)})" if _command(p) else str(p) for p in _openers(fd)]
            if live:
                many = "es" if len(live) > 1 else ""
                who = (
                    f"process{many} {', '.join(live)} on {host}, which holds it open though "
                    f"its writer, {who}, no longer runs"
                )
            else:
                who = f"a process started by {who}, which itself no longer runs"
        return DirectoryLocked(
            f"{self.what} {str(self.path)!r}: in use by {who}; allowed: one writer at a "
            "time (wait for it, or stop it first)"
        )

    def _holder(self) -> dict[str, Any]:
        """The holder's line; it writes it just after it locks, so a writer that comes at the
        same moment may find it empty, or still naming the killed writer before it, for an
        instant: wait for it, a little."""
        deadline = time.monotonic() + 1.0
        while True:
            h = lock_holder(self.path)
            if (h and holder_alive(h) is not False) or time.monotonic() > deadline:
                return h or {}
            time.sleep(0.01)

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            _HELD.pop(fd, None)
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
