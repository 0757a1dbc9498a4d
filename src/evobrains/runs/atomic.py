"""Atomic writes: a temp file in the same folder, fsync, rename, fsync the folder.

A reader sees either the old file or the new one, never half of either; a crash mid-write
leaves the old file (and at worst a stray ``.tmp-*`` file, ignored by every reader).

A write that the file system refuses (full disk, quota, read-only, no permission: the
errnos of :data:`WRITE_ERRNOS`) raises :class:`WriteFailed`, which names the file and the
reason; the temp file is removed and the old file is left as it was. The CLI prints it as
one line and exits :data:`EXIT_WRITE_FAILED` (docs/guarantees.md).
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "EXIT_WRITE_FAILED",
    "WRITE_ERRNOS",
    "WriteFailed",
    "append_text",
    "atomic_save_npz",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "fsync_file",
    "write_errors",
]

EXIT_WRITE_FAILED = 74  # sysexits' EX_IOERR: free space or fix the folder, then resume
WRITE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EFBIG}
)


class WriteFailed(RuntimeError):
    """A write the file system refused; ``then`` says how to continue once it is fixed."""

    def __init__(self, path: str | os.PathLike, err: OSError, then: str = "") -> None:
        super().__init__(str(path))
        self.path, self.errno, self.then = Path(path), err.errno, then

    def __str__(self) -> str:
        code = errno.errorcode.get(self.errno or 0, str(self.errno))
        text = f"cannot write {self.path}: {os.strerror(self.errno or 0)} ({code})"
        return f"{text}; {self.then}" if self.then else text


@contextlib.contextmanager
def write_errors(path: str | os.PathLike) -> Iterator[None]:
    """Turn a refused write (an errno of WRITE_ERRNOS) into :class:`WriteFailed` for ``path``."""
    try:
        yield
    except OSError as e:
        if e.errno not in WRITE_ERRNOS:
            raise
        raise WriteFailed(path, e) from None


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    path = Path(path)
    with write_errors(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".tmp-{path.name}-", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
            raise
        _fsync_dir(path.parent)
    return path


def append_text(path: str | os.PathLike, text: str, *, sync: bool = False) -> None:
    """Append ``text`` to ``path`` (not atomic: a crash may leave a torn last line, which
    readers such as :meth:`RunDir.truncate_metrics` drop); ``sync`` fsyncs it."""
    data = text.encode("utf-8")
    with write_errors(path):
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            if sync:
                os.fsync(fd)
        finally:
            os.close(fd)


def fsync_file(path: str | os.PathLike) -> None:
    """Make what was appended to ``path`` durable (before a checkpoint that counts on it)."""
    with write_errors(path):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def to_json(obj: Any, *, indent: int | None = 2) -> str:
    return json.dumps(obj, indent=indent, default=_jsonable, allow_nan=True) + "\n"


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    return atomic_write_text(path, to_json(obj))


def atomic_save_npz(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> Path:
    """An uncompressed ``.npz`` of plain (non-object) arrays, written atomically."""
    for k, v in arrays.items():
        if np.asarray(v).dtype == object:
            raise TypeError(f"array {k!r} has dtype object: not allowed (no pickle)")
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())
