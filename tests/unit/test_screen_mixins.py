"""The main screen's route mixins read only what they declare (issue 27).

Each mixin of `MainScreen` (app/screens/*_routes.py) reads from `self` only its own
methods, the members it declares with class-level annotations, and textual's
`Screen` interface: so no attribute made by one mixin is read, undeclared, by
another, and what a mixin needs of the screen is written at its top.
"""

import ast
from pathlib import Path

from textual.screen import Screen

SCREENS = Path(__file__).resolve().parents[2] / "app" / "screens"


def undeclared_reads(source: str) -> dict[str, list[str]]:
    """For each class in `source`: the `self.X` it reads that it neither defines, declares nor gets from Screen.

    >>> undeclared_reads("class A:\\n    b: int\\n    def f(self):\\n        return self.b + self.c + self.f()\\n")
    {'A': ['c']}
    """
    textual = set(dir(Screen))
    out = {}
    for cls in ast.parse(source).body:
        if not isinstance(cls, ast.ClassDef):
            continue
        own = {n.name for n in cls.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}
        own |= {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
        own |= {t.id for n in cls.body if isinstance(n, ast.Assign) for t in n.targets if isinstance(t, ast.Name)}
        reads = {node.attr for node in ast.walk(cls) if isinstance(node, ast.Attribute)
                 and isinstance(node.value, ast.Name) and node.value.id == "self"}
        missing = sorted(reads - own - textual)
        if missing:
            out[cls.name] = missing
    return out


def test_each_route_mixin_declares_what_it_reads_of_the_screen():
    found = {path.name: undeclared_reads(path.read_text()) for path in sorted(SCREENS.glob("*_routes.py"))}
    assert len(found) >= 7
    assert {name: reads for name, reads in found.items() if reads} == {}
