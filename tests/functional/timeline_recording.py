"""A small recording with one marker of most kinds, written directly (no live session to wait for)."""

from pathlib import Path

from mcap.writer import Writer

from recordings.codec import encode
from recordings.schemas import schema_bytes
from rhino.topics.bus import (
    ENCODERS,
    JOINT_STATES,
    LOG,
    PENDANT,
    PICK_PLACE_OUTCOME,
    PROGRAM,
    RUN_LISTING,
    TOPICS,
)
from rhino.topics.messages import (
    EncoderState,
    JointStates,
    LogLine,
    MotorStatus,
    PendantEvent,
    PickPlaceOutcome,
    ProgramRun,
    RunListing,
)

S = 1_000_000_000
T0 = 1_700_000_000 * S
LENGTH_S = 10.0
# (seconds after the start, kind) of the markers the file holds, in time order.
MARKERS_S = [(2.0, "program"), (4.0, "program"), (5.0, "estop"), (6.0, "error"),
             (7.0, "hanoi"), (7.5, "hanoi"), (8.0, "hanoi"), (9.0, "pick_place")]


def timeline_messages() -> list[tuple[float, str, object]]:
    encoders = EncoderState(tuple(MotorStatus(letter, 0) for letter in "ABCDEF"))
    out: list[tuple[float, str, object]] = [(0.0, ENCODERS, encoders)]
    # theta1 ramps 0 -> 50 deg over the recording, every 0.5 s.
    out += [(i / 2, JOINT_STATES, JointStates.from_angles_deg([i * 2.5, 90, -90, 0, 0]))
            for i in range(int(LENGTH_S * 2) + 1)]
    out += [
        (1.0, RUN_LISTING, RunListing("program", "lab1", ("move B=0 C=10 D=0 E=0 F=0", "close gripper"))),
        (2.0, PROGRAM, ProgramRun("lab1", "start", 0, 2, "")),
        (3.0, PROGRAM, ProgramRun("lab1", "step", 1, 2, "step 2 of 2")),
        (4.0, PROGRAM, ProgramRun("lab1", "end", 2, 2, "done: 2 steps")),
        (5.0, PENDANT, PendantEvent("ctrl+e", "press", "e-stop")),
        (5.0, LOG, LogLine("E-STOP: every motor halted")),
        (6.0, LOG, LogLine("jog F +360 failed (JointLimit): beyond theta1", "error")),
        (7.0, RUN_LISTING, RunListing("hanoi", "hanoi", (), 1, 1, 3)),
        (7.0, PROGRAM, ProgramRun("hanoi", "start", 0, 1, "1 move")),
        (7.5, PROGRAM, ProgramRun("hanoi", "step", 0, 1, "move 1 of 1 (block 1 from base 1 to base 3): lift")),
        (8.0, PROGRAM, ProgramRun("hanoi", "end", 1, 1, "done: 1 units")),
        (9.0, PICK_PLACE_OUTCOME, PickPlaceOutcome("pick", True, "picking block 2", state="started")),
    ]
    return out


def write_messages(stream, messages) -> None:
    """An MCAP of `messages` ((seconds after T0, topic, message)) into a binary stream."""
    w = Writer(stream)
    w.start()
    channels: dict[str, int] = {}
    for at_s, topic, message in sorted(messages, key=lambda m: m[0]):
        schema = next(t.schema_name for t in TOPICS if t.name == topic)
        if topic not in channels:
            channels[topic] = w.register_channel(
                topic, "json", w.register_schema(schema, "jsonschema", schema_bytes(schema)))
        t = T0 + int(at_s * S)
        w.add_message(channels[topic], t, encode(schema, message, t), t)
    w.finish()


def write_timeline_recording(path: Path) -> Path:
    with open(path, "wb") as f:
        write_messages(f, timeline_messages())
    return path
