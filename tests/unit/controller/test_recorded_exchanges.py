"""Both drivers against recorded byte exchanges: what they send and what they make of it."""

import pytest
from scripted_port import ScriptedPort

from rhino.controller.errors import ControllerError, DeviceLost, ProtocolError
from rhino.controller.mark3 import Mark3Controller
from rhino.controller.mark4 import Mark4Controller

# Reset, then the UIUC warm-up: A, B and C are asked; C answering is "connection established".
MARK3_CONNECT = [(b"Q\r", b""), (b"A?\r", b" "), (b"B?\r", b" "), (b"C?\r", b" ")]
# Each move starts as rhino_ammove does: by asking the motor its steps to go.
IDLE_F = [(b"F?\r", b" ")]


def test_mark3_move_is_a_chunk_then_polls(config):
    port = ScriptedPort(
        MARK3_CONNECT + IDLE_F + [(b"F+10\r\r", b""), (b"F?\r", b"*"), (b"F?\r", b"%"), (b"F?\r", b" ")]
    )
    arm = Mark3Controller(port, config)
    arm.connect()
    arm.move_to({"F": 10})
    assert arm.read_counts()["F"] == 10
    assert port.script == []


def test_mark3_garbled_poll_is_retried_and_logged(config):
    port = ScriptedPort(
        MARK3_CONNECT
        + IDLE_F
        + [(b"F-4\r\r", b""), (b"F?\r", b"\x00"), (b"\r", b""), (b"F?\r", b"!"), (b"F?\r", b" ")]
    )
    arm = Mark3Controller(port, config)
    arm.connect()
    arm.move_to({"F": -4})
    assert arm.read_counts()["F"] == -4
    assert len(arm.fault_log) == 1 and "\\x00" in arm.fault_log[0]


def test_unexpected_bytes_are_shown_not_misread(config):
    # A stray byte after an answer would be read as the next answer; it is caught instead.
    port = ScriptedPort(
        MARK3_CONNECT
        + IDLE_F
        + [(b"F-4\r\r", b""), (b"F?\r", b"!!"), (b"\r", b""), (b"F?\r", b" ")]
    )
    arm = Mark3Controller(port, config)
    arm.connect()
    arm.move_to({"F": -4})
    assert arm.read_counts()["F"] == -4
    assert any("unexpected bytes" in f and "b'!'" in f for f in arm.fault_log)


def test_mark3_chunk_not_taken_is_sent_again_only_on_proof(config):
    # 0 steps to go a few ms after a 60-count chunk: it cannot have run, so it was lost.
    port = ScriptedPort(
        MARK3_CONNECT
        + IDLE_F
        + [(b"F+60\r\r", b""), (b"F?\r", b" "), (b"F+60\r\r", b""), (b"F?\r", b"["), (b"F?\r", b" ")]
    )
    arm = Mark3Controller(port, config)
    arm.connect()
    arm.move_to({"F": 60})
    assert arm.read_counts()["F"] == 60
    assert any("did not take" in f for f in arm.fault_log)


def test_mark3_gives_up_on_a_chunk_that_is_never_taken(config):
    lost = [(b"F+60\r\r", b""), (b"F?\r", b" ")]
    port = ScriptedPort(MARK3_CONNECT + IDLE_F + lost * (config.controller.query_retries + 1))
    arm = Mark3Controller(port, config)
    arm.connect()
    with pytest.raises(ProtocolError, match="did not take the move"):
        arm.move_to({"F": 60})
    assert arm.read_counts()["F"] == 0
    assert "did not take" in arm.last_error


def _pa(counts):
    return [(f"PA,{m}\r".encode(), f"{counts.get(m, 0) * 4}\r".encode()) for m in "ABCDEF"]


# Only reads answer: CR, then SS proves the controller, then TH takes control (silent).
MARK4_CONNECT = [(b"\r", b""), (b"SS\r", b"0\r"), (b"TH\r", b"")]


def _play(config, script, targets):
    """A Mark IV connected over the recording, moved to `targets`; the recording must be used up."""
    port = ScriptedPort(script)
    arm = Mark4Controller(port, config)
    arm.connect()
    arm.move_to(targets)
    assert port.script == [], f"the driver stopped short of the recording: {port.script[:3]}"
    return arm


def test_mark4_move_sets_target_proves_it_starts_and_waits(config):
    script = (
        MARK4_CONNECT
        + _pa({})  # the limit guard reads where the arm is
        + _pa({})
        + [(b"TH\r", b""), (b"PD,F,40\r", b""), (b"PW,F\r", b"40\r"), (b"MS,F\r", b""), (b"SS\r", b"128\r")]
        + [(b"SS\r", b"136\r"), (b"SA\r", b"32\r"), (b"PA,F\r", b"20\r")]  # bit 7 set, bit 3 too
        + [(b"SS\r", b"8\r"), (b"SS\r", b"8\r")]  # idle (no pendant); no error pending
        + _pa({"F": 10})
    )
    arm = _play(config, script, {"F": 10})
    assert arm.snapshot().counts["F"] == 10


def test_mark4_several_motors_start_together_with_mc(config):
    script = (
        MARK4_CONNECT + _pa({}) + _pa({})
        + [(b"TH\r", b""), (b"PD,F,40\r", b""), (b"PW,F\r", b"40\r"), (b"PD,E,-8\r", b""), (b"PW,E\r", b"-8\r")]
        + [(b"MC\r", b""), (b"SS\r", b"0\r"), (b"PA,F\r", b"40\r"), (b"PA,E\r", b"-8\r")]  # done already
        + [(b"SS\r", b"0\r"), (b"SS\r", b"0\r")]
        + _pa({"F": 10, "E": -2})
    )
    _play(config, script, {"F": 10, "E": -2})


def test_mark4_a_destination_that_did_not_take_is_sent_again(config):
    script = (
        MARK4_CONNECT + _pa({}) + _pa({})
        + [(b"TH\r", b""), (b"PD,F,40\r", b""), (b"PW,F\r", b"0\r")]  # lost on the line
        + [(b"TH\r", b""), (b"PD,F,40\r", b""), (b"PW,F\r", b"40\r"), (b"MS,F\r", b""), (b"SS\r", b"128\r")]
        + [(b"SS\r", b"0\r"), (b"SS\r", b"64\r"), (b"SE\r", b"22\r"), (b"SE\r", b"0\r")]
        + _pa({"F": 10})
    )
    arm = _play(config, script, {"F": 10})
    assert any("did not take" in f for f in arm.fault_log)
    assert any("host USART error (framing, parity, etc.) (code 22)" in f for f in arm.fault_log)


def test_mark4_refused_action_says_why(config):
    tries = config.controller.query_retries + 1
    refused = [(b"PD,F,40\r", b""), (b"PW,F\r", b"0\r")]
    script = (
        MARK4_CONNECT + _pa({}) + _pa({}) + [(b"TH\r", b"")] + refused
        + ([(b"TH\r", b"")] + refused) * (tries - 1)
        + [(b"SS\r", b"64\r"), (b"SE\r", b"16\r"), (b"SE\r", b"0\r")]
    )
    arm = Mark4Controller(ScriptedPort(script), config)
    arm.connect()
    with pytest.raises(ControllerError, match=r"did not take b'PD,F,40\\r'.*teach pendant is active or busy \(code 16\)"):
        arm.move_to({"F": 10})


def test_mark4_connect_logs_stale_errors(config):
    script = [(b"\r", b""), (b"SS\r", b"64\r"), (b"TH\r", b""), (b"SE\r", b"105\r"), (b"SE\r", b"0\r")]
    arm = Mark4Controller(ScriptedPort(script), config)
    arm.connect()
    assert arm.fault_log == ["errors left on the controller's stack at connect: motor F stalled (code 105)"]


def test_a_port_that_fails_is_device_lost(config):
    class Unplugged(ScriptedPort):
        def write(self, data):
            raise OSError(5, "Input/output error")

    arm = Mark3Controller(Unplugged([]), config)
    with pytest.raises(DeviceLost, match="Input/output error"):
        arm.connect()
