"""The simulated body on its own: speeds, switches, Mark IV homing, the gripper."""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rhino.sim.clock import VirtualClock
from rhino.sim.mark4_server import Mark4Server
from rhino.sim.robot import SimulatedRhino
from rhino.sim.servers import Mark3Server


def feed(server, text):
    out = b""
    for c in text:
        out += server.receive(c)
    return out


@pytest.fixture
def body(config):
    return SimulatedRhino(config, VirtualClock())


def test_motors_move_at_their_configured_speed(body, config):
    body.add_relative("E", 260)
    body.advance_to_ns(500_000_000)
    assert body.position("E") == pytest.approx(config.motors["E"].speed_counts_per_s * 0.5)


def test_limit_switches_close_only_near_true_home(body, config):
    assert body.switch_closed("D")
    body.add_relative("D", 40)
    body.advance_to_ns(1_000_000_000)
    assert not body.switch_closed("D")


def test_mark3_server_bytes(body):
    s = Mark3Server(body)
    # At home C..F are closed; G and H have no switch and read open (bits 4, 5 of I).
    assert feed(s, b"I\r") == bytes([32 + 0x30])
    # J: A (0x10) and B (0x20) closed; its bits 0-3 belong to no motor and read 1.
    assert feed(s, b"J\r") == bytes([32 + 0x0F])
    assert feed(s, b"D+90\r") == b""
    assert feed(s, b"D?\r") == bytes([32 + 90])
    assert feed(s, b"D+96\r") == b""  # beyond one command: ignored
    assert feed(s, b"Q\r") == b""
    assert feed(s, b"D?\r") == b" "
    assert feed(s, b"nonsense\r") == b""


def test_mark4_server_bytes(body, config):
    s = Mark4Server(body)
    assert feed(s, b"TH\r") == b""  # take control from the pendant: no answer
    assert feed(s, b"PD,F,400\r") == b""
    assert feed(s, b"SA\r") == b"0\r"  # a destination alone does not start
    assert feed(s, b"MI\r") == b""
    assert feed(s, b"SA\r") == b"32\r"
    assert feed(s, b"XX\r") == b""
    assert feed(s, b"PD,Z,1\r") == b""
    assert feed(s, b"PA,Z\r") == b""  # a read with a bad parameter: no answer
    assert feed(s, b"SE\r") == b"92\r"  # invalid motor, twice, then invalid command
    assert feed(s, b"SE\r") == b"92\r"
    assert feed(s, b"SE\r") == b"10\r"
    assert feed(s, b"SE\r") == b"0\r"
    body.advance_to_ns(2_000_000_000)
    assert feed(s, b"PA,F\r") == b"400\r"  # 100 config counts x 4
    assert feed(s, b"RL\r") == b"224\r"  # F's switch open, G and H have none


def test_mark4_hard_home_zeroes_after_a_slip(body):
    s = Mark4Server(body)
    # As a collision leaves it: the link at 100 counts, the encoder 30 ahead.
    body.motors["E"].encoder, body.motors["E"].true = 130.0, 100.0
    assert feed(s, b"TH\r") + feed(s, b"HH\r") == b""
    assert feed(s, b"SS\r") == b"128\r"
    assert feed(s, b"PD,E,40\r") + feed(s, b"MI\r") == b""  # busy homing: nothing else starts
    assert feed(s, b"SS\r") == b"192\r" and feed(s, b"SE\r") == b"56\r"  # still executing a move
    body.advance_to_ns(10_000_000_000)
    assert feed(s, b"SA\r") == b"0\r" and feed(s, b"SS\r") == b"0\r"
    truth = body.ground_truth()
    assert truth.encoder_counts["E"] == 0 and truth.true_counts["E"] == 0


def test_gripper_opening_follows_motor_a(body, config):
    assert body.ground_truth().gripper_opening_cm == pytest.approx(config.sim.gripper_max_opening_cm)
    body.add_relative("A", config.gripper.closed_counts)
    body.advance_to_ns(5_000_000_000)
    assert body.ground_truth().gripper_opening_cm == pytest.approx(0.0)


@given(st.lists(st.tuples(st.binary(max_size=8), st.booleans()), max_size=12))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_fuzz_the_firmware_answers_only_bytes(config, chunks):
    """Any bytes, spoiled or not, give well-formed answers or none; nothing raises."""
    body = SimulatedRhino(config, VirtualClock())
    for server in (Mark3Server(body), Mark4Server(body)):
        server.receive(ord("\r"))
        if isinstance(server, Mark4Server):
            server.host_mode = bool(chunks) and chunks[0][1]  # both pendant and host mode
        for data, ok in chunks:
            for c in data + b"\r":
                out = server.receive(c & 0x7F, ok)
                if isinstance(server, Mark3Server):
                    assert len(out) <= 1
                else:
                    assert out == b"" or out.endswith(b"\r") or out == b"%\x1a"
                    assert len(server.errors) <= 24
