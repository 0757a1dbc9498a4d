"""Imports point down the layers (docs/architecture.md), checked from the AST.

Every module of ``src/evobrains`` is parsed; each import (at module level or inside a
function: a lazy import is still a dependency) and each string naming a module of the package
(registries such as ``"evobrains.bench.foraging"``, importlib calls) is an edge from the
module's layer to the imported one's. The layer is the first name below ``evobrains``
(``evobrains.worlds.foraging`` -> ``worlds``). An edge between two layers must be in
``ALLOWED``; inside a layer anything goes, and importing the root package ``evobrains``
(its ``__version__``, the lazy ``evaluate_genomes``) is always allowed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "evobrains"

BASE = {"params", "seeding", "genome", "kernels"}
#: layer -> the layers it may import (its own is always allowed)
ALLOWED: dict[str, set[str]] = {
    "params": set(),
    "seeding": set(),
    "kernels": set(),
    "genome": {"params"},
    "brains": BASE,
    "worlds": BASE | {"brains"},
    "tasks": BASE | {"brains", "worlds"},
    "evaluate": BASE | {"tasks"},
    "evolution": BASE,
    "active": BASE | {"brains", "worlds"},
    "config": BASE | {"evolution", "tasks", "active", "brains", "worlds"},
    "runs": BASE | {"config", "evaluate", "evolution", "tasks", "active", "worlds"},
    "report": BASE
    | {"runs", "config", "evaluate", "evolution", "active", "tasks", "worlds", "brains"},
    "experiments": BASE
    | {"report", "runs", "config", "evaluate", "evolution", "active", "tasks", "worlds", "brains"},
    "bench": BASE | {"worlds", "brains", "tasks", "config", "runs", "evolution"},
    "interop": BASE | {"runs", "config", "evaluate", "tasks", "worlds", "brains"},
    "cli": BASE
    | {"bench", "experiments", "report", "runs", "config", "evaluate", "interop", "tasks"},
}


def module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def read_sources(root: Path = SRC) -> dict[str, tuple[str, bool]]:
    """module name -> (source, is a package)."""
    return {
        module_name(p, root): (p.read_text(encoding="utf-8"), p.name == "__init__.py")
        for p in sorted(root.rglob("*.py"))
    }


def imported_modules(name: str, source: str, is_package: bool, known: set[str]) -> set[str]:
    """The package's modules that ``name`` imports or names in a string."""
    package = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()

    def add(target: str) -> None:
        while target and target not in known:  # a name inside a module: the module
            target = target.rpartition(".")[0]
        if target:
            out.add(target)

    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            for alias in node.names:
                full = f"{mod}.{alias.name}"
                add(full if full in known else mod)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value.split(":")[0]
            if text in known and text != name:
                out.add(text)
    return out


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def upward_edges(sources: dict[str, tuple[str, bool]]) -> list[str]:
    """'a.b -> c.d (layer x -> y)' for every import between layers that ALLOWED lacks."""
    known = set(sources)
    bad = []
    for name, (source, is_package) in sorted(sources.items()):
        src = layer(name)
        for target in sorted(imported_modules(name, source, is_package, known)):
            dst = layer(target)
            if not dst or dst == src or src == "":
                continue
            if dst not in ALLOWED.get(src, set()):
                bad.append(f"{name} -> {target} (layer {src} -> {dst})")
    return bad


def test_every_layer_is_listed():
    layers = {layer(m) for m in read_sources()} - {""}
    assert layers == set(ALLOWED), "a new top-level module needs its line in ALLOWED"


def test_no_module_imports_upward():
    assert upward_edges(read_sources()) == []


def test_no_two_modules_import_each_other():
    """No circles such as runner <-> run_report or local <-> ray_backend (a module importing
    its own package's ``__init__`` does not count)."""
    sources = read_sources()
    known = set(sources)
    graph = {n: imported_modules(n, s, p, known) for n, (s, p) in sources.items()}

    def inside(a: str, b: str) -> bool:
        return a.startswith(b + ".")

    pairs = {
        tuple(sorted((a, b)))
        for a, targets in graph.items()
        for b in targets
        if a in graph.get(b, ()) and a != b and not inside(a, b) and not inside(b, a)
    }
    assert pairs == set()


def test_nothing_imports_a_paper_except_the_cli_and_the_papers():
    for name, (source, pkg) in read_sources().items():
        if layer(name) in ("experiments", "cli", ""):
            continue
        targets = imported_modules(name, source, pkg, set(read_sources()))
        assert not any(layer(t) == "experiments" for t in targets), name


@pytest.mark.parametrize(
    "module, source",
    [
        ("evobrains.tasks.fake", "from ..experiments.claims import Claim\n"),
        ("evobrains.runs.fake", "def f():\n    from ..report import build_run_report\n"),
        ("evobrains.worlds.fake", "import evobrains.evolution.gaot\n"),
        ("evobrains.evaluate.fake", 'MOD = "evobrains.runs.runner"\n'),
    ],
)
def test_the_check_finds_an_upward_edge(module, source):
    sources = {**read_sources(), module: (source, False)}
    bad = upward_edges(sources)
    assert len(bad) == 1 and bad[0].startswith(f"{module} -> ")


def test_no_module_over_500_lines():
    long = {
        str(p.relative_to(SRC)): n
        for p in SRC.rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > 500
    }
    assert long == {}
