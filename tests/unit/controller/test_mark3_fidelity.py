"""The Mark III as the UIUC host code drives it: switches, streamed moves, homing, the gripper."""

import pytest

from rhino.config import MOTOR_LETTERS
from rhino.controller import ControllerError, open_controller
from rhino.controller.mark3_homing import PROBE_COUNTS
from rhino.sim.servers import Mark3Server


def feed(server, data):
    return b"".join(server.receive(c) for c in data)


def moves_of(sim, letter):
    """The relative moves the simulated controller takes for `letter`, from now on."""
    moves = []
    original = sim.rhino.add_relative

    def watch(motor, counts):
        if motor == letter:
            moves.append(counts)
        original(motor, counts)

    sim.rhino.add_relative = watch
    return moves


@pytest.fixture
def mark3(sim, config):
    c = open_controller(sim.url("mark3"), "mark3", config)
    yield c
    c.close()


def test_the_switches_read_as_the_real_host_reads_them(mark3, sim):
    # At hard home every switch is closed: I = 32 + G, H open (0x30); J = 32 + bits 0-3 of no motor.
    server = Mark3Server(sim.rhino)
    assert feed(server, b"I\r") == b"P" and feed(server, b"J\r") == b"/"
    assert mark3.status().limit_switches == dict.fromkeys(MOTOR_LETTERS, True)
    # Away from home: B (J bit 5) and E (I bit 2) open, the others still closed.
    mark3.move_to({"B": 40, "E": 60})
    assert feed(server, b"J\r") == bytes([32 + 0x0F + 0x20])
    assert feed(server, b"I\r") == bytes([32 + 0x30 + 0x04])
    switches = mark3.status().limit_switches
    assert {m for m, closed in switches.items() if not closed} == {"B", "E"}


def test_lower_case_and_the_accessory_motors_are_served(sim):
    server = Mark3Server(sim.rhino)
    assert feed(server, b"g+30\r") == b""
    assert feed(server, b"G?") == b""  # nothing until the CR
    assert feed(server, b"\r") == bytes([32 + 30])
    assert feed(server, b"\r") == b""  # a bare CR: nothing
    sim.run_for(1.0)
    assert feed(server, b"g?\r") == b" "
    assert feed(server, b"h-5\r") == b"" and feed(server, b"H?\r") == bytes([32 + 5])
    assert feed(server, b"q\r") == b"" and feed(server, b"H?\r") == b" "  # q resets: nothing left to go


def test_a_long_move_streams_top_ups_so_the_motor_never_stops(mark3, sim):
    steps_at_each_top_up = []
    original = sim.rhino.add_relative

    def watch(letter, counts):
        if letter == "F":
            steps_at_each_top_up.append(sim.rhino.steps_to_go("F"))
        original(letter, counts)

    sim.rhino.add_relative = watch
    mark3.move_to({"F": 600})
    assert mark3.read_counts()["F"] == 600
    assert sim.ground_truth().true_counts["F"] == pytest.approx(600, abs=1)
    assert len(steps_at_each_top_up) >= 6
    first, *top_ups = steps_at_each_top_up
    assert first == 0
    assert all(steps > 0 for steps in top_ups), f"the motor ran dry between commands: {steps_at_each_top_up}"


def test_hard_home_probes_20_counts_at_a_time_after_the_soft_home(mark3, sim):
    d = sim.rhino.motors["D"]
    d.encoder = d.true = 150.0  # a slip: D is 150 counts from where the host believes 0 is
    moves = moves_of(sim, "D")
    mark3.hard_home()
    truth = sim.ground_truth()
    assert all(abs(truth.true_counts[m]) <= 1 for m in MOTOR_LETTERS)
    assert all(truth.limit_switch_closed.values())
    assert mark3.read_counts() == dict.fromkeys(MOTOR_LETTERS, 0)
    # The + probes found nothing within the joint's travel; the - probes came back to the switch.
    probes = [n for n in moves if abs(n) == PROBE_COUNTS]
    assert probes and probes[0] == PROBE_COUNTS and -PROBE_COUNTS in probes


def test_the_gripper_closes_in_the_plus_direction_and_homes_by_closing_to_a_stall(mark3, sim, config):
    assert config.gripper.closed_counts > config.gripper.open_counts
    mark3.grip()
    assert sim.ground_truth().gripper_opening_cm == pytest.approx(0.0, abs=0.05)
    mark3.ungrip()
    a = sim.rhino.motors["A"]
    a.encoder = a.true = -30.0  # the fingers 30 counts more open than the host believes
    closes = moves_of(sim, "A")
    mark3.hard_home()
    truth = sim.ground_truth()
    assert truth.true_counts["A"] == pytest.approx(config.gripper.open_counts, abs=1)
    assert mark3.read_counts()["A"] == config.gripper.open_counts
    assert "A" not in truth.stalled or mark3.status().stalled == ()
    assert truth.collisions == ()  # closing on nothing is a stall, not a collision
    assert sum(n for n in closes if n > 0) >= 100  # it drove toward closed well past the travel


def test_a_gripper_that_never_stalls_fails_hard_home_with_the_reason(mark3, sim, monkeypatch):
    monkeypatch.setattr(type(sim.rhino), "_beyond_closed", lambda self, counts: False)
    with pytest.raises(ControllerError, match=r"gripper \(motor A\) closed 200 counts without stopping"):
        mark3.hard_home()
