"""Checkpoints: one ``.npz`` (plain arrays, no pickle) holding the algorithm's arrays and a
JSON header with a format name and version and a SHA-256 of every array.

Loading checks the format, the version and the checksum; a truncated, corrupt or foreign
file raises :class:`CheckpointError` with a message that says which and where.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import atomic_save_npz

__all__ = ["CheckpointError", "FORMAT", "VERSION", "save_checkpoint", "load_checkpoint"]

FORMAT = "evobrains-checkpoint"
VERSION = 1
_META = "__meta__"


class CheckpointError(ValueError):
    """A checkpoint that cannot be trusted: the message says why; nothing was changed."""


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_checkpoint(path: str | Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    if _META in arrays:
        raise ValueError(f"array name {_META!r} is reserved")
    header = {"format": FORMAT, "version": VERSION, "sha256": _digest(arrays), "meta": meta}
    blob = np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)
    return atomic_save_npz(path, {**arrays, _META: blob})


def load_checkpoint(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path}: missing")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as e:
        raise CheckpointError(f"checkpoint {path}: unreadable or truncated ({e})") from None
    blob = arrays.pop(_META, None)
    if blob is None:
        raise CheckpointError(f"checkpoint {path}: not an evobrains checkpoint (no header)")
    try:
        header = json.loads(bytes(blob.astype(np.uint8)).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise CheckpointError(f"checkpoint {path}: header is corrupt") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path}: not an evobrains checkpoint")
    if header.get("version") != VERSION:
        raise CheckpointError(
            f"checkpoint {path}: format version {header.get('version')!r}; "
            f"this evobrains reads version {VERSION}"
        )
    if header.get("sha256") != _digest(arrays):
        raise CheckpointError(f"checkpoint {path}: checksum mismatch (corrupt data)")
    return arrays, header["meta"]
