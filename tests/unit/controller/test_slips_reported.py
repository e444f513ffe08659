"""Issue 26: a slip (a motor stalled against something, its counts short of the target) is
reported by both drivers in words that say which motor, where, and what follows; the
simulator's truth checks that every collision it saw was reported."""

import re

import pytest

from app.keymap import HARD_HOME_KEY
from rhino.controller import open_controller
from rhino.controller.errors import MotorStalled
from rhino.controller.slips import HARD_HOME_HINT, grip_missed, slip_message
from rhino.model.encoders import angles_to_counts
from rhino.sim import create_simulator, forget_simulator

SLIP = re.compile(r"motors? [A-F].* slipped against an obstacle .*: the counts no longer match the arm; "
                  r"hard home \(H\) to re-zero")
ABOVE_TABLE = [0, 40, -110, 70, 0]
INTO_TABLE = [0, 10, -110, 100, 0]


@pytest.fixture(params=["mark3", "mark4"])
def controller_on_sim(request, config):
    sim = create_simulator(config, clock="fast")
    controller = open_controller(sim.url(request.param), request.param, config)
    yield controller, sim
    controller.close()
    forget_simulator(sim.name)


def test_the_hint_names_the_apps_hard_home_key():
    assert f"hard home ({HARD_HOME_KEY})" in HARD_HOME_HINT


def test_a_slip_message_names_each_motor_where_it_stopped_and_its_target():
    one = slip_message({"D": -12}, {"D": -40, "E": 3})
    assert one == ("motor D slipped against an obstacle at -12 counts (target -40): "
                   "the counts no longer match the arm; hard home (H) to re-zero")
    two = slip_message({"E": 730, "D": -372}, {"E": 760})
    assert two.startswith("motors E, D slipped against an obstacle (E at 730 counts, target 760; D at -372 counts)")


def test_a_grip_is_judged_by_where_the_fingers_stopped(config):
    g = config.gripper
    assert grip_missed(g, g.closed_counts) is not None and grip_missed(g, g.closed_counts - 2) is not None
    assert grip_missed(g, 38) is None  # on a 1.2 cm peg the fingers stop near 38 of 50
    assert grip_missed(g, g.open_counts) is None  # not a grip at all: not called a miss


def test_a_move_into_the_table_raises_the_slip_and_every_collision_is_reported(controller_on_sim, config):
    controller, sim = controller_on_sim
    controller.move_to(angles_to_counts(config, ABOVE_TABLE))
    with pytest.raises(MotorStalled) as info:
        controller.move_to(angles_to_counts(config, INTO_TABLE))
    assert SLIP.search(str(info.value)), str(info.value)
    truth = sim.ground_truth()
    assert truth.collisions, "the move was meant to hit the table"
    # Ground truth, for the test only: every motor that hit something was named.
    assert {c.motor for c in truth.collisions} <= set(info.value.motors)
    for m in info.value.motors:  # where each stopped, in the counts the host has
        assert f"at {controller.read_counts()[m]} counts" in str(info.value)
