"""The app's shape (issue 11): the state lives in plain objects that need no textual.

(No import circle anywhere, app/ included: tests/unit/test_import_cycles.py.)
"""

import json
import subprocess
import sys

from test_import_cycles import cycles, import_graph

PLAIN = ["app.keymap"]  # beside app.lab and app.network, walked whole by tests/unit/test_import_hygiene.py


def test_the_app_shell_is_app_then_main_screen_and_a_circle_there_would_be_found():
    graph = import_graph()
    assert "app.rhino_app" in graph["app.main"] and "app.screens.main" in graph["app.rhino_app"]
    assert not [c for c in cycles(graph) if any(m.startswith("app.") for m in c)]
    graph["app.lab.settings"] = graph["app.lab.settings"] | {"app.main"}  # as app.main once imported the app back
    assert any("app.lab.settings" in c for c in cycles(graph))


def test_the_plain_objects_import_no_textual():
    code = (
        "import json, sys, importlib\n"
        f"for name in {PLAIN!r}:\n"
        "    importlib.import_module(name)\n"
        "print(json.dumps(sorted(k for k in sys.modules if k.split('.')[0] == 'textual')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert json.loads(out.stdout) == []
