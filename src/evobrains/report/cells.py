"""What the HTML page and the Markdown file share, so the two read the same: one measured
value as a table cell or a line, a config as TOML, and the walk over a report's blocks."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["cell", "short", "compact", "config_text", "render_blocks"]


def render_blocks(blocks: Iterable[tuple], render: Mapping[str, Callable[..., str]]) -> list[str]:
    """Each block through the renderer of its kind (``render[kind](*block[1:])``); an unknown
    kind is an error, never skipped."""
    parts = []
    for block in blocks:
        if block[0] not in render:
            raise ValueError(f"unknown report block {block[0]!r}")
        parts.append(render[block[0]](*block[1:]))
    return parts


def config_text(cfg: Any) -> str:
    """A ``("config", ...)`` block's TOML: text as it is, a mapping written out."""
    if isinstance(cfg, str):
        return cfg
    import tomli_w

    return tomli_w.dumps(dict(cfg))


def cell(v: Any) -> str:
    """A table cell: floats to 4 significant digits, lists and dicts as JSON."""
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (dict, list)):
        return json.dumps(v, default=str)
    return "" if v is None else str(v)


def short(v: Any, digits: int = 4) -> str:
    """One measured value in a line: floats to ``digits`` significant digits, flat lists
    element by element."""
    if isinstance(v, bool) or v is None:
        return json.dumps(v)
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    if isinstance(v, (list, tuple)) and all(not isinstance(x, (dict, list)) for x in v):
        return "[" + ", ".join(short(x, digits) for x in v) + "]"
    return json.dumps(v, default=str) if not isinstance(v, (int, str)) else str(v)


def compact(obj: Any, indent: int = 0) -> str:
    """Nested measurements as short indented ``key: value`` lines, numbers to 4 digits."""
    if not isinstance(obj, dict):
        return " " * indent + short(obj)
    lines = []
    for k, v in obj.items():
        if isinstance(v, dict):
            lines.append(" " * indent + f"{k}:")
            lines.append(compact(v, indent + 2))
        else:
            lines.append(" " * indent + f"{k}: {short(v)}")
    return "\n".join(lines)
