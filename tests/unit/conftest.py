"""Fixtures shared by the controller and simulator tests: a fast simulator, a
connected controller of each protocol, a robot service on its own simulator."""

import pytest

from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.service import RobotService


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


@pytest.fixture
def robot(config):
    """A started robot service on a fast simulator of its own (mark3), and the simulator."""
    sim = create_simulator(config, clock="fast")
    service = RobotService(open_controller(sim.url("mark3"), "mark3", config), config, poll_s=0.05)
    service.start()
    yield service, sim
    service.close()
    forget_simulator(sim.name)
