"""Pane states in a replay (issue 15): the newest of each pane at a seek, the notice
an older app recording gets, and /rhino/encoders' e-stop and busy text, old and new."""

import json

import jsonschema
import pytest

from app.lab.replay_feeds import ReplayIndex
from recordings.codec import decode, encode
from recordings.recorder import Recorder
from recordings.schemas import SCHEMAS
from recordings.session import SessionInfo
from rhino.topics.bus import ENCODERS, LOG, PANE_STATE, PROGRAM, RUN_LISTING, Bus
from rhino.topics.messages import (
    EncoderState,
    LogLine,
    MotorStatus,
    PaneState,
    ProgramRun,
    RunListing,
)

S = 10**9
HANOI_COMMAND = "hanoi --from 1 --to 3 --blocks 1"  # what `rhino hanoi` names its recording


def record(tmp_path, config, messages, command="app"):
    """A recording by the app's own recorder, with the session metadata `command` would write."""
    bus = Bus()
    rec = Recorder(tmp_path / "s.mcap", metadata=SessionInfo("sim", "simulator", command).metadata(config))
    rec.start(bus)
    for t, topic, msg in messages:
        bus.publish(topic, msg, t)
    return rec.stop()


def panes_at(index, t):
    state = index.state_at(t)
    return {p.pane: p for p in state.panes}


# ------------------------------------------------------------ state_at: newest per pane
PENDANT_SLOW = PaneState("pendant", (("slow", "1"),))
PENDANT_LEARNING = PaneState("pendant", (("slow", ""), ("learning", "1")))
KIN_45 = PaneState("kinematics", (("fk-t1", "45"), ("fk-error", "")))
KIN_90 = PaneState("kinematics", (("fk-t1", "90"), ("fk-error", "sent: move to θ = (90, 90)")))


@pytest.fixture
def two_panes(tmp_path, config):
    path = record(tmp_path, config, [
        (1 * S, PANE_STATE, PENDANT_SLOW),
        (2 * S, PANE_STATE, KIN_45),
        (3 * S, PANE_STATE, PENDANT_LEARNING),
        (4 * S, LOG, LogLine("between the states")),
        (5 * S, PANE_STATE, KIN_90),
    ])
    index = ReplayIndex(path)
    yield index
    index.close()


def missing_notice(path) -> str:
    """What a replay of `path` says its recording lacks ("" for nothing)."""
    index = ReplayIndex(path)
    try:
        return index.missing
    finally:
        index.close()


def test_each_pane_gets_its_own_newest_state_before_t(two_panes):
    assert two_panes.pane_keys == ("pendant", "kinematics")  # in the order they first appear
    # At 2.5 s the newest pane state is the Kinematics pane's: the pendant keeps its own.
    assert panes_at(two_panes, 2 * S + S // 2) == {"pendant": PENDANT_SLOW, "kinematics": KIN_45}
    assert panes_at(two_panes, 4 * S) == {"pendant": PENDANT_LEARNING, "kinematics": KIN_45}
    assert panes_at(two_panes, 6 * S) == {"pendant": PENDANT_LEARNING, "kinematics": KIN_90}
    # Strictly before, as the other topics: the pendant's state at 3 s is not in at 3 s.
    assert panes_at(two_panes, 3 * S)["pendant"] == PENDANT_SLOW
    assert panes_at(two_panes, 6 * S)["kinematics"].get("fk-error") == "sent: move to θ = (90, 90)"


def test_a_pane_with_no_state_yet_comes_back_empty_so_a_seek_back_resets_it(two_panes):
    assert panes_at(two_panes, 6 * S)["kinematics"] == KIN_90
    # Seek back to before the Kinematics pane's first state: as it opened, not its later fields.
    back = panes_at(two_panes, 1 * S + S // 2)
    assert back == {"pendant": PENDANT_SLOW, "kinematics": PaneState("kinematics")}
    assert back["kinematics"].fields == () and "fk-t1" not in back["kinematics"]
    # Before any: every recorded pane is there, empty (so each is reset, none left as it was).
    assert two_panes.state_at(0).panes == (PaneState("pendant"), PaneState("kinematics"))
    assert two_panes.pane_state_at("kinematics", 2 * S) == PaneState("kinematics")


# ------------------------------------------------------------ the `missing` notice
def test_an_app_recording_without_pane_states_says_they_are_missing(tmp_path, config):
    path = record(tmp_path, config, [(1 * S, LOG, LogLine("connected"))])
    index = ReplayIndex(path)
    try:
        assert PANE_STATE in index.missing and "/app/pane_state" in index.missing
        assert RUN_LISTING not in index.missing  # no program run either: only the pane states
        assert index.pane_keys == () and index.state_at(2 * S).panes == ()
    finally:
        index.close()


def test_an_app_recording_with_pane_states_has_no_notice(tmp_path, config):
    path = record(tmp_path, config, [(1 * S, LOG, LogLine("connected")), (1 * S, PANE_STATE, PENDANT_SLOW)])
    assert missing_notice(path) == ""


def test_a_command_line_recording_has_no_panes_to_miss(tmp_path, config):
    path = record(tmp_path, config, [
        (1 * S, RUN_LISTING, RunListing("hanoi", "hanoi", (), 1, 1, 3)),
        (2 * S, PROGRAM, ProgramRun("hanoi", "start", 0, 1, "1 move")),
    ], command=HANOI_COMMAND)
    assert missing_notice(path) == ""


def test_the_pane_state_notice_joins_the_run_listing_one(tmp_path, config):
    path = record(tmp_path, config, [(1 * S, PROGRAM, ProgramRun("lab1", "end", 2, 2, "done"))])
    first, second = missing_notice(path).split("; ")
    assert RUN_LISTING in first and PANE_STATE in second


# ------------------------------------------------------------ /rhino/encoders' e-stop and busy
MOTORS = tuple(MotorStatus(letter, counts) for letter, counts in zip("ABCDEF", (0, 5, -40, 7, 0, 12), strict=True))


def test_an_encoder_state_recorded_before_estopped_and_busy_reads_as_not_estopped_and_idle():
    # The bytes the recorder wrote before issue 15: today's, without the two fields.
    d = json.loads(encode("rhino.EncoderState", EncoderState(MOTORS, "E3", estopped=True, busy="move"), 1 * S))
    del d["estopped"], d["busy"]
    jsonschema.validate(d, SCHEMAS["rhino.EncoderState"])  # still a valid message of the schema
    old = decode("rhino.EncoderState", json.dumps(d).encode())
    assert (old.estopped, old.busy) == (False, "")
    assert old == EncoderState(MOTORS, "E3")  # the rest as recorded


def test_estopped_and_busy_round_trip_through_a_recording(tmp_path, config):
    path = record(tmp_path, config, [
        (1 * S, ENCODERS, EncoderState(MOTORS, estopped=True, busy="soft home")),
        (2 * S, ENCODERS, EncoderState(MOTORS)),
    ])
    index = ReplayIndex(path)
    try:
        during = index.state_at(1 * S + S // 2).encoders
        assert (during.estopped, during.busy) == (True, "soft home")
        assert during == EncoderState(MOTORS, estopped=True, busy="soft home")
        after = index.state_at(3 * S).encoders
        assert (after.estopped, after.busy) == (False, "")
    finally:
        index.close()
