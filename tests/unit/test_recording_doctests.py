"""The worked examples in the bus and recordings docstrings stay true."""

import doctest
import importlib

import pytest

MODULES = [
    "rhino.topics.bus", "rhino.topics.messages", "rhino.model.frames", "rhino.topics.robot_state",
    "recordings.schemas", "recordings.codec", "recordings.images", "recordings.scan",
    "recordings.reader", "recordings.recorder", "recordings.recovery", "recordings.session",
    "recordings.replay",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
