"""The report's blocks as Markdown, beside the HTML page: GitHub and any editor render it, and
its tables paste into notes, issues and docs as they are (the numbers are the report's, not
retyped).

Same blocks as :mod:`.html`; figures are linked by a path relative to the Markdown file (the
HTML page inlines them instead), so the file stays small and reads next to its ``figures/``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .cells import cell, compact, config_text, render_blocks
from .claim_rules import condition_rows, registry_line

__all__ = ["markdown_report", "markdown_table"]


def _cell(v: Any) -> str:
    # a pipe ends a cell and a newline ends the row: both are escaped, not dropped; the
    # indentation of nested measurements (cells.compact) is kept as non-breaking spaces
    lines = cell(v).replace("\\", "\\\\").replace("|", "\\|").split("\n")
    return "<br>".join("&nbsp;" * (len(ln) - len(ln.lstrip(" "))) + ln.lstrip(" ") for ln in lines)


_BLOCK_START = re.compile(r"^[ \t]*(?=[>#+*-]|\d+[.)]\s)", re.M)  # opens a quote, heading, list
_TAG = re.compile(r"<(?=[A-Za-z/!?])")  # would open raw HTML


def _paragraphs(text: str) -> str:
    """A text block's paragraphs as Markdown that reads as the text: "> 3 of 10" at the start
    of a paragraph is not a block quote, nor "<details>" in it an HTML tag."""
    out = []
    for p in text.split("\n\n"):
        p = p.strip()
        if p:
            out.append(_BLOCK_START.sub("\\\\", _TAG.sub("&lt;", p)))
    return "\n\n".join(out)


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
    claims = list(claims)
    rows = []
    for c in claims:
        deciding = getattr(c, "deciding", {}) or {}
        conds = condition_rows(c)
        rule = "; ".join(f"{r['rule']} [{r['source']}]: {r['measured']}" for r in conds)
        rows.append(
            {
                "claim": f"**{c.id}**: {c.claim}",
                "deciding numbers": compact(deciding) if deciding else compact(c.measured),
                "rule": rule or getattr(c, "note", "") or "",
                "verdict": "**holds**" if c.passed else "**does not hold**",
            }
        )
    sha = registry_line(claims)
    return markdown_table(rows) + (f"\n\n*{sha}*" if sha else "")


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
    here = Path(path).parent
    parts = [f"# {title}"]
    parts += render_blocks(blocks, {
        "heading": lambda text: f"## {text}",
        "text": _paragraphs,
        "figure": lambda fig, caption="": _figure(Path(fig), caption, here),
        "table": lambda rows: markdown_table(list(rows)),
        "claims": _claims,
        "config": lambda cfg: "```toml\n" + config_text(cfg).rstrip("\n") + "\n```",
    })  # fmt: skip
    parts.append("## Environment")
    parts.append(markdown_table([{"item": k, "value": v} for k, v in env.items()]))
    return "\n\n".join(p for p in parts if p) + "\n"
