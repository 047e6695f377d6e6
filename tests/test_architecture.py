"""The package's import graph: subpackages import only from the layers below them, and no module imports
itself back through others (every import counts, those inside functions included)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "quadjax"
#: The layers, bottom first: a module may import from its own layer and the ones before it.
LAYERS = (
    ("quadjax.errors", "quadjax.registry", "quadjax.runtime"),
    ("quadjax.sim",),
    ("quadjax.worlds", "quadjax.scenarios"),
    ("quadjax.env",),
    ("quadjax.agents",),
    ("quadjax.swarm",),
    ("quadjax.evaluation",),
    ("quadjax.training",),
    ("quadjax.policies",),
    ("quadjax.export",),
    ("quadjax.bench",),
    ("quadjax.cli",),
)


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the quadjax modules it imports (``from quadjax.x import y`` counts as quadjax.x.y where that is
    a module, else as quadjax.x)."""
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            absolute = isinstance(node, ast.ImportFrom) and not node.level and node.module
            if absolute and node.module.startswith("quadjax"):
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    deps.add(sub if sub in files else node.module)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith("quadjax"))
            elif isinstance(node, ast.ImportFrom) and node.level:
                raise AssertionError(f"{name}: relative import; quadjax imports are absolute")
        deps.discard(name)
        graph[name] = {d for d in deps if d != "quadjax"}
    return graph


def layer_of(module: str) -> int:
    for i, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise AssertionError(f"{module} belongs to no layer of tests/test_architecture.py")


GRAPH = import_graph()


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if m != "quadjax"))
def test_imports_point_down(module):
    upward = sorted(d for d in GRAPH[module] if layer_of(d) > layer_of(module))
    assert not upward, f"{module} imports from a layer above it: {upward}"


def test_no_import_cycle():
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in GRAPH.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_top_level_is_small():
    modules = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(modules) <= 12, modules


def test_graph_sees_imports():
    """The parser finds a known downward import and a function-level one (the checks above cannot pass vacuously)."""
    assert "quadjax.sim.dynamics" in GRAPH["quadjax.sim.controller"]
    assert "quadjax.worlds.scenarios" in GRAPH["quadjax.worlds.families"]
