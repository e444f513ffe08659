"""No import circle between the project's modules, and the packages' layers point one way.

Every import counts as an edge: at module level, under `if TYPE_CHECKING`, in
`try`, and inside functions and methods. A function-local import runs later
than a module-level one, but a circle made of them is still two modules that
each need the other: one of them holds something that belongs to neither.
The CLI's lazy imports (a subcommand's heavy imports happen when it runs)
stay function-local; they only may not close a circle.

An edge is from a module to the module it names (`from a.b import c` is an
edge to `a.b.c` when that is a module, else to `a.b`). Importing a submodule
also runs its package's `__init__`; that implicit edge is not drawn, or every
package that re-exports its submodules would be a circle with them.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# The layers, top to bottom: an import may only point down this list.
LAYERS = ("app", "recordings", "vision", "rhino")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in LAYERS:
        for path in (REPO / pkg).rglob("*.py"):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _imports(tree: ast.Module) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import node of the module, wherever it stands (functions and methods too)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node


def graph_of(sources: Mapping[str, str], packages: frozenset[str] = frozenset()) -> dict[str, set[str]]:
    """The import edges between `sources` (module name -> its text); the names in `packages` are
    `__init__` modules (a relative import starts from the package itself)."""
    graph: dict[str, set[str]] = {m: set() for m in sources}
    for name, text in sources.items():
        for node in _imports(ast.parse(text, name)):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    base = name.split(".") if name in packages else name.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                targets = [f"{source}.{a.name}" if f"{source}.{a.name}" in sources else source for a in node.names]
            for target in targets:
                while target and target not in sources:
                    target = target.rpartition(".")[0]
                if target and target != name:
                    graph[name].add(target)
    return graph


def import_graph() -> dict[str, set[str]]:
    modules = _modules()
    return graph_of({m: p.read_text() for m, p in modules.items()},
                    frozenset(m for m, p in modules.items() if p.name == "__init__.py"))


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def circle_text(graph: Mapping[str, set[str]], component: list[str]) -> str:
    """A circle's modules and the edges between them, for the failure message."""
    inside = set(component)
    edges = [f"{a} -> {b}" for a in component for b in sorted(graph[a] & inside)]
    return f"{' <-> '.join(component)} (edges: {', '.join(edges)})"


def layer_violations(graph: Mapping[str, set[str]]) -> list[tuple[str, str]]:
    """The edges that point up `LAYERS` (rhino importing vision, vision importing app, ...)."""
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    return sorted((a, b) for a, targets in graph.items() for b in targets
                  if rank[b.split(".")[0]] < rank[a.split(".")[0]])


def test_the_cycle_finder_finds_a_circle_and_ignores_a_chain():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_a_function_local_import_makes_an_edge():
    sources = {
        "pkg": "",
        "pkg.a": "from pkg.b import helper\n",
        "pkg.b": "def helper():\n    pass\n\n"
                 "class Thing:\n    def method(self):\n        from pkg.a import something  # local, late\n",
    }
    graph = graph_of(sources, frozenset({"pkg"}))
    assert graph["pkg.b"] == {"pkg.a"}
    assert cycles(graph) == [["pkg.a", "pkg.b"]]


def test_type_checking_and_relative_imports_make_edges():
    sources = {
        "pkg": "from . import a\n",
        "pkg.a": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import B\n",
        "pkg.b": "",
    }
    assert graph_of(sources, frozenset({"pkg"})) == {"pkg": {"pkg.a"}, "pkg.a": {"pkg.b"}, "pkg.b": set()}


def test_the_layer_check_finds_an_import_that_points_up():
    assert layer_violations({"rhino.x": {"vision.y"}, "vision.y": {"rhino.x"}, "app.z": {"rhino.x"}}) == [
        ("rhino.x", "vision.y")]


def test_no_import_circle_in_the_project():
    graph = import_graph()
    found = cycles(graph)
    assert not found, "import circles: " + "; ".join(circle_text(graph, c) for c in found)


def test_imports_point_down_the_layers():
    """app -> recordings -> vision -> rhino: rhino, vision and recordings never import app."""
    assert layer_violations(import_graph()) == []
