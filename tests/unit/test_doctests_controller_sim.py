"""The worked examples in the controller and simulator docstrings stay true."""

import doctest
import importlib

import pytest

MODULES = [
    "rhino.config.sections",
    "rhino.config.line_settings",
    "rhino.controller",
    "rhino.controller.base",
    "rhino.controller.errors",
    "rhino.controller.line",
    "rhino.controller.mark3",
    "rhino.controller.mark3_protocol",
    "rhino.controller.mark3_motion",
    "rhino.controller.mark3_homing",
    "rhino.controller.mark4",
    "rhino.controller.mark4_protocol",
    "rhino.controller.ports",
    "rhino.sim.clock",
    "rhino.sim.faults",
    "rhino.sim.link",
    "rhino.sim.noisy_peer",
    "rhino.sim.robot",
    "rhino.sim.servers",
    "rhino.sim.mark4_server",
    "rhino.sim.mark4_reads",
    "rhino.sim.simulator",
    "rhino.sim.world",
    "rhino.sim.urlhandlers.protocol_rhinosim",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    assert result.attempted > 0, f"{name} has no worked example"
