"""Fixtures shared by the controller and simulator tests: a fast simulator and a
connected controller of each protocol."""

import pytest

from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator


@pytest.fixture(params=["mark3", "mark4"])
def protocol(request):
    return request.param


@pytest.fixture
def sim(config):
    simulator = create_simulator(config, clock="fast")
    yield simulator
    forget_simulator(simulator.name)


@pytest.fixture
def controller(sim, protocol, config):
    c = open_controller(sim.url(protocol), protocol, config)
    yield c
    c.close()
