"""The app's shape (issue 11): no import circle in app/, and the state lives in plain objects."""

import ast
import json
import subprocess
import sys
from pathlib import Path

APP = Path(__file__).resolve().parents[2] / "app"
PLAIN = ["app.settings", "app.robot_link", "app.program_session", "app.activity_log", "app.session"]


def _module_name(path: Path) -> str:
    parts = path.relative_to(APP.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _top_level_imports(tree: ast.Module) -> set[str]:
    """Names imported when the module loads: its body, and inside if/try (TYPE_CHECKING counts)."""
    out: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.Import):
                out.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                out.add(node.module)
                out.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.If | ast.Try):
                visit(node.body)
                visit(node.orelse)
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)

    visit(tree.body)
    return out


def import_graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in APP.rglob("*.py")}
    return {
        name: {m for m in _top_level_imports(ast.parse(path.read_text())) if m in modules and m != name}
        for name, path in modules.items()
    }


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle, as the modules around it, or None.

    >>> find_cycle({"a": {"b"}, "b": {"a"}}), find_cycle({"a": {"b"}, "b": set()})
    (['a', 'b', 'a'], None)
    """
    done: set[str] = set()

    def walk(node: str, path: list[str]) -> list[str] | None:
        for dep in sorted(graph.get(node, ())):
            if dep in path:
                return path[path.index(dep):] + [dep]
            if dep not in done:
                found = walk(dep, path + [dep])
                if found:
                    return found
        done.add(node)
        return None

    for start in sorted(graph):
        found = walk(start, [start])
        if found:
            return found
    return None


def test_no_module_level_import_circle_in_app():
    graph = import_graph()
    assert "app.screens.main" in graph and "app.rhino_app" in graph["app.main"]
    assert find_cycle(graph) is None


def test_a_circle_would_be_found():
    graph = import_graph()
    graph["app.settings"] = graph["app.settings"] | {"app.main"}  # as app.main once imported the app back
    assert find_cycle(graph) is not None


def test_the_plain_objects_import_no_textual():
    code = (
        "import json, sys, importlib\n"
        f"for name in {PLAIN!r}:\n"
        "    importlib.import_module(name)\n"
        "print(json.dumps(sorted(k for k in sys.modules if k.split('.')[0] == 'textual')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert json.loads(out.stdout) == []
