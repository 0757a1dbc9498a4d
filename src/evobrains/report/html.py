"""A self-contained HTML report: images inlined as data URIs, opens offline anywhere.

Blocks are plain tuples, so any driver can compose a report:

- ``("heading", text)`` and ``("text", text)`` (blank lines separate paragraphs);
- ``("figure", path, caption)``: a PNG, SVG or GIF file, inlined;
- ``("table", rows)``: a list of dicts with the same keys;
- ``("claims", claims)``: :class:`~evobrains.experiments.claims.Claim` objects;
- ``("config", mapping_or_text)``: shown as TOML.
"""

from __future__ import annotations

import base64
import html
import platform
import subprocess
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .cells import cell as _cell
from .cells import compact, config_text, render_blocks, short
from .claim_rules import condition_rows, registry_line

__all__ = ["write_html_report", "environment", "short", "compact"]

_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".gif": "image/gif", ".jpg": "image/jpeg"}

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1320px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #444}h2{margin-top:1.8em;border-bottom:1px solid #ccc}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555}table{border-collapse:collapse;margin:1em 0;
font-size:.9em}td,th{border:1px solid #ccc;padding:.3em .6em;vertical-align:top}
th{background:#f3f3f3}.pass{color:#17701c;font-weight:bold}.fail{color:#b00;font-weight:bold}
pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:.85em}
.meta{font-size:.85em;color:#555}
td pre{white-space:pre-wrap;word-break:break-word;max-width:480px;margin:0}
.wide{overflow-x:auto}td.short,.pass,.fail{white-space:nowrap}
.rule{margin:0;padding-left:1.1em}.rule li.ok{color:#17701c}.rule li.miss{color:#b00}
.src-ours{background:#fff3cd;color:#6b4e00;font-weight:bold}.src-paper{background:#e0f0ff}
.claims td:nth-child(2){min-width:22em}
"""


def _git_commit() -> str:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        if out.returncode == 0:
            dirty = subprocess.run(
                ["git", "status", "--porcelain"],
                cwd=here,
                capture_output=True,
                text=True,
                timeout=5,
            ).stdout.strip()
            return out.stdout.strip() + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return "unknown (not a git checkout)"


def environment() -> dict[str, str]:
    """Package versions, machine and git commit: what a reader needs to trust a figure."""
    from importlib import metadata

    env = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
    }
    for pkg in ("evobrains", "numpy", "numba", "scipy", "matplotlib"):
        try:
            env[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            env[pkg] = "not installed"
    env["git commit"] = _git_commit()
    return env


def _img(path: Path) -> str:
    mime = _MIME.get(path.suffix.lower(), "application/octet-stream")
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.stem)}" src="data:{mime};base64,{data}">'


def _table(rows: list[Mapping[str, Any]]) -> str:
    if not rows:
        return "<p><em>(empty)</em></p>"
    keys = list(rows[0].keys())
    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in keys)
    body = "".join("<tr>" + "".join(_td(_cell(r.get(k))) for k in keys) + "</tr>" for r in rows)
    return f"<div class=wide><table><tr>{head}</tr>{body}</table></div>"


#: a cell this short is a name or a number: kept on one line, so that a browser does not break
#: "changing-ffnn" or "0.40 / - / 0.40" at a hyphen or a space (a wide table scrolls instead)
SHORT_CELL = 24


def _td(text: str) -> str:
    cls = " class=short" if len(text) <= SHORT_CELL else ""
    return f"<td{cls}>{html.escape(text)}</td>"


def _claims(claims: Iterable[Any]) -> str:
    """Per claim: what the paper says, the numbers that decide it, the rule, the verdict;
    every measurement in a collapsed <details> under the numbers."""
    rows = []
    for c in claims:
        cls = "pass" if c.passed else "fail"
        deciding = getattr(c, "deciding", {}) or {}
        key = html.escape(compact(deciding)) if deciding else ""
        full = html.escape(compact(c.measured))
        numbers = (f"<pre>{key}</pre>" if key else "") + (
            f"<details><summary>all measurements</summary><pre>{full}</pre></details>"
        )
        conds = condition_rows(c)
        rule = (
            "<ul class=rule>"
            + "".join(
                f"<li class={'ok' if r['held'] == 'yes' else 'miss'}>{html.escape(r['rule'])} "
                f'<span class=src-{r["source"]} title="{html.escape(r["why"])}">'
                f"[{r['source']}]</span>: {html.escape(r['measured'])}</li>"
                for r in conds
            )
            + "</ul>"
            if conds
            else html.escape(getattr(c, "note", "") or "")
        )
        rows.append(
            f"<tr><td><b>{html.escape(c.id)}</b><br>{html.escape(c.claim)}</td>"
            f"<td>{numbers}</td><td><small>{rule}</small></td>"
            f"<td class={cls}>{'holds' if c.passed else 'does not hold'}</td></tr>"
        )
    sha = registry_line(list(claims))
    return (
        "<table class=claims><tr><th>the paper says</th><th>deciding numbers</th>"
        "<th>rule (source of each threshold)</th><th>verdict</th></tr>"
        + "".join(rows)
        + "</table>"
        + (f"<p><small>{html.escape(sha)}</small></p>" if sha else "")
    )


def _figure(path: Any, caption: str = "") -> str:
    p = Path(path)
    img = _img(p) if p.is_file() else f"<p class=fail>missing figure {p.name}</p>"
    return f"<figure>{img}<figcaption>{html.escape(caption)}</figcaption></figure>"


def _text(t: str) -> str:
    return "".join(f"<p>{html.escape(p.strip())}</p>" for p in t.split("\n\n") if p.strip())


def write_html_report(
    path: str | Path,
    title: str,
    blocks: Iterable[tuple],
    *,
    meta: Mapping[str, Any] | None = None,
    markdown: bool = True,
) -> Path:
    """Write the report atomically; returns its path. ``markdown``: also write the same
    blocks as Markdown beside it (``report.md`` for ``report.html``, figures linked)."""
    from ..runs.atomic import atomic_write_text

    blocks = list(blocks)
    parts = [f"<h1>{html.escape(title)}</h1>"]
    parts += render_blocks(blocks, {
        "heading": lambda text: f"<h2>{html.escape(text)}</h2>",
        "text": _text,
        "figure": _figure,
        "table": lambda rows: _table(list(rows)),
        "claims": _claims,
        "config": lambda cfg: f"<pre>{html.escape(config_text(cfg))}</pre>",
    })  # fmt: skip
    env = {**environment(), **{k: str(v) for k, v in (meta or {}).items()}}
    env["report written"] = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    if markdown:
        from .markdown import markdown_report

        md = Path(path).with_suffix(".md")
        atomic_write_text(md, markdown_report(md, title, blocks, env))
    parts.append("<h2>Environment</h2>" + _table([{"item": k, "value": v} for k, v in env.items()]))
    doc = (
        f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        + "\n".join(parts)
        + "</body></html>\n"
    )
    return atomic_write_text(path, doc)
