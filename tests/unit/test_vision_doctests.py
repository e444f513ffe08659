"""The worked examples in the vision package's docstrings are run, so they stay true."""

import doctest
import importlib
import pkgutil

import pytest

import vision

MODULES = ["vision"] + sorted(m.name for m in pkgutil.iter_modules(vision.__path__, "vision."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_every_public_function_has_a_docstring_example_or_text():
    missing = []
    for name in MODULES:
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != name:
                continue
            if callable(obj) and not (obj.__doc__ or "").strip():
                missing.append(f"{name}.{attr}")
    assert missing == []
