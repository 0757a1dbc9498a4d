"""The report's blocks as Markdown, beside the HTML page: GitHub and any editor render it, and
its tables paste into notes, issues and docs as they are (the numbers are the report's, not
retyped).

Same blocks as :mod:`.html`; figures are linked by a path relative to the Markdown file (the
HTML page inlines them instead), so the file stays small and reads next to its ``figures/``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .cells import cell, compact

__all__ = ["markdown_report", "markdown_table"]


def _cell(v: Any) -> str:
    # a pipe ends a cell and a newline ends the row: both are escaped, not dropped; the
    # indentation of nested measurements (cells.compact) is kept as non-breaking spaces
    lines = cell(v).replace("\\", "\\\\").replace("|", "\\|").split("\n")
    return "<br>".join("&nbsp;" * (len(ln) - len(ln.lstrip(" "))) + ln.lstrip(" ") for ln in lines)


def markdown_table(rows: list[Mapping[str, Any]]) -> str:
    """Rows with the same keys as a pipe table (floats to 4 significant digits, as in the
    HTML page)."""
    if not rows:
        return "*(empty)*"
    keys = list(rows[0].keys())
    lines = [
        "| " + " | ".join(_cell(k) for k in keys) + " |",
        "| " + " | ".join("---" for _ in keys) + " |",
    ]
    lines += ["| " + " | ".join(_cell(r.get(k)) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def _claims(claims: Iterable[Any]) -> str:
    rows = []
    for c in claims:
        deciding = getattr(c, "deciding", {}) or {}
        rows.append(
            {
                "claim": f"**{c.id}**: {c.claim}",
                "deciding numbers": compact(deciding) if deciding else compact(c.measured),
                "rule": getattr(c, "note", "") or "",
                "verdict": "**holds**" if c.passed else "**does not hold**",
            }
        )
    return markdown_table(rows)


def _figure(path: Path, caption: str, here: Path) -> str:
    if not path.is_file():
        return f"*missing figure {path.name}*"
    rel = Path(os.path.relpath(path.resolve(), here.resolve())).as_posix()
    alt = caption.replace("[", "(").replace("]", ")").replace("\n", " ") or path.stem
    return f"![{alt}]({rel})" + (f"\n\n*{caption}*" if caption else "")


def markdown_report(
    path: str | Path, title: str, blocks: Iterable[tuple], env: Mapping[str, str]
) -> str:
    """The Markdown text of a report written to ``path`` (figure links are relative to its
    folder); ``env``: the environment table's items."""
    import tomli_w

    here = Path(path).parent
    parts = [f"# {title}"]
    for block in blocks:
        kind = block[0]
        if kind == "heading":
            parts.append(f"## {block[1]}")
        elif kind == "text":
            parts += [p.strip() for p in block[1].split("\n\n") if p.strip()]
        elif kind == "figure":
            parts.append(_figure(Path(block[1]), block[2] if len(block) > 2 else "", here))
        elif kind == "table":
            parts.append(markdown_table(list(block[1])))
        elif kind == "claims":
            parts.append(_claims(block[1]))
        elif kind == "config":
            cfg = block[1] if isinstance(block[1], str) else tomli_w.dumps(dict(block[1]))
            parts.append("```toml\n" + cfg.rstrip("\n") + "\n```")
        else:
            raise ValueError(f"unknown report block {kind!r}")
    parts.append("## Environment")
    parts.append(markdown_table([{"item": k, "value": v} for k, v in env.items()]))
    return "\n\n".join(parts) + "\n"
