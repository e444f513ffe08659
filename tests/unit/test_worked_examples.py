"""Every domain module named here has worked examples in its docstrings, and they are run.

`make test` runs the examples once, through pytest's `--doctest-modules` over app, rhino,
vision and recordings; this file checks that the modules which must have examples have
them (a module whose examples were deleted would pass the doctest run with nothing to run),
and that the test command still runs them.
"""

import doctest
import importlib
from pathlib import Path

import pytest

CONTROLLER_AND_SIM = [
    "rhino.config.sections", "rhino.config.line_settings", "rhino.controller", "rhino.controller.base",
    "rhino.controller.errors", "rhino.controller.line", "rhino.controller.mark3",
    "rhino.controller.mark3_protocol", "rhino.controller.mark3_motion", "rhino.controller.mark3_homing",
    "rhino.controller.mark4", "rhino.controller.mark4_protocol", "rhino.controller.ports",
    "rhino.sim.clock", "rhino.sim.faults", "rhino.sim.link", "rhino.sim.noisy_peer", "rhino.sim.robot",
    "rhino.sim.servers", "rhino.sim.mark4_server", "rhino.sim.mark4_reads", "rhino.sim.simulator",
    "rhino.sim.world", "rhino.sim.urlhandlers.protocol_rhinosim",
]
BUS_AND_RECORDINGS = [
    "rhino.topics.bus", "rhino.topics.messages", "rhino.topics.vision_messages", "rhino.model.frames", "rhino.topics.robot_state",
    "recordings.schemas", "recordings.codec", "recordings.images", "recordings.scan",
    "recordings.reader", "recordings.recorder", "recordings.recovery", "recordings.session",
    "recordings.replay",
]


def example_count(name: str) -> int:
    module = importlib.import_module(name)
    return sum(len(test.examples) for test in doctest.DocTestFinder().find(module))


@pytest.mark.parametrize("name", CONTROLLER_AND_SIM + BUS_AND_RECORDINGS)
def test_the_module_has_worked_examples(name):
    assert example_count(name) > 0, f"{name} has no worked example"


def test_the_test_command_runs_the_examples_of_every_domain_package():
    makefile = (Path(__file__).resolve().parents[2] / "Makefile").read_text()
    (recipe,) = [line for line in makefile.splitlines() if "pytest" in line and "doctest-modules" in line]
    for package in ("app", "rhino", "vision", "recordings"):
        assert f" {package} " in recipe
