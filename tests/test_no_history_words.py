"""The project speaks of itself (docs/architecture.md, invariant 10).

Its files name dates, commits and commands: no word for how the work on it was organised, no
ticket numbers, no absolute paths of one machine, no pointer outside the repository, and every
relative link of the Markdown files resolves. Each failure names file:line.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEXT = {".md", ".py", ".toml", ".txt", ".sh", ".cfg", ".json", ".csv", ".yaml", ".yml", ""}
SKIP_DIRS = {"__pycache__", ".venv", ".git", ".pytest_cache", ".hypothesis"}
# built by concatenation so that this file does not match itself
HISTORY = re.compile(r"\b" + "sess" + r"ions?\b|\b" + "iss" + r"ue \d+", re.I)
ALLOWED = re.compile(r"start_new_" + "sess" + "ion", re.I)
MACHINE_PATH = re.compile(r"(^|[ `\"(=])/(work|home|root)/")
OUTSIDE = re.compile(r"\.\./shared/|\bshared/notes/|\b" + "DES" + r"IGN\.md\b")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _files(*roots: str):
    for name in roots:
        path = ROOT / name
        if path.is_file():
            yield path
            continue
        for p in sorted(path.rglob("*")):
            rel = p.relative_to(ROOT).parts
            if any(part in SKIP_DIRS or part.endswith(".egg-info") for part in rel):
                continue
            if p.is_file() and p.suffix in TEXT:
                yield p


def _hits(pattern: re.Pattern, roots: tuple[str, ...], allowed: re.Pattern | None = None):
    hits = []
    for path in _files(*roots):
        if path == Path(__file__).resolve():
            continue
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(lines, 1):
            text = allowed.sub("", line) if allowed else line
            if pattern.search(text):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:120]}")
    return hits


def test_no_history_words():
    hits = _hits(HISTORY, ("README.md", "docs", "src", "tests"), ALLOWED)
    assert not hits, "history words (say dates, commits, commands):\n" + "\n".join(hits)


def test_no_machine_paths():
    roots = ("README.md", "docs", "results", "examples", "src", "benchmarks")
    hits = _hits(MACHINE_PATH, roots)
    assert not hits, "absolute paths of one machine:\n" + "\n".join(hits)


def test_no_pointer_outside_the_repository():
    hits = _hits(OUTSIDE, ("README.md", "docs", "results", "examples", "src", "tests"))
    assert not hits, "pointers outside the repository:\n" + "\n".join(hits)


def test_markdown_links_resolve():
    bad = []
    for path in _files("README.md", "docs", "results", "examples", "benchmarks"):
        if path.suffix != ".md":
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for target in LINK.findall(line):
                if re.match(r"[a-z]+:", target) or target.startswith("#"):
                    continue
                file_part = target.split("#", 1)[0]
                if not (path.parent / file_part).exists():
                    bad.append(f"{path.relative_to(ROOT)}:{n}: {target}")
    assert not bad, "links to missing files:\n" + "\n".join(bad)


def test_the_checks_can_fail():
    assert HISTORY.search("as in Sess" + "ion 12") and HISTORY.search("iss" + "ue 11's bar")
    assert not HISTORY.search(ALLOWED.sub("", "Popen(start_new_" + "sess" + "ion=True)"))
    assert MACHINE_PATH.search("cd /wo" + "rk/runs") and not MACHINE_PATH.search("runs/work/x")
    assert OUTSIDE.search("see ../sha" + "red/DESIGN.md")
    assert LINK.findall("[a](docs/x.md#y)") == ["docs/x.md#y"]
