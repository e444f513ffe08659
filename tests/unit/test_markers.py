"""Timeline markers from a recording: each kind from the topic that records it."""

import io

import numpy as np

from recordings.markers import STARTUP_NS, Marker, next_marker, recording_markers
from recordings.reader import Recording
from rhino.topics.bus import (
    CAMERA_IMAGE,
    JOINT_STATES,
    LOG,
    PENDANT,
    PICK_PLACE_OUTCOME,
    PROGRAM,
    TABLE_CALIBRATION,
)
from rhino.topics.messages import JointStates, LogLine, PendantEvent, PickPlaceOutcome, ProgramRun
from rhino.topics.vision_messages import CameraFrame, TableCalibration
from tests.functional.timeline_recording import T0, S, write_messages


def recording(messages):
    """An MCAP in memory holding `messages`: (seconds after T0, topic, message)."""
    buf = io.BytesIO()
    write_messages(buf, messages)
    return Recording(io.BytesIO(buf.getvalue()))


def seconds(markers):
    return [(round((m.time_ns - T0) / S, 2), m.kind) for m in markers]


def test_each_kind_comes_from_its_topic():
    image = np.zeros((8, 8, 3), np.uint8)
    cal = TableCalibration(240.0, 320.0, 7.5, 1.5, 12.0, -4.0)
    rec = recording([
        (0.0, TABLE_CALIBRATION, cal),  # the calibration loaded at start: no marker
        (0.5, JOINT_STATES, JointStates.from_angles_deg([0, 0, 0, 0, 0])),
        (1.0, PROGRAM, ProgramRun("lab1", "start", 0, 2, "")),
        (1.5, PROGRAM, ProgramRun("lab1", "step", 0, 2, "step 1 of 2")),  # steps of a program: no marker
        (2.0, PROGRAM, ProgramRun("lab1", "end", 2, 2, "done: 2 steps")),
        (3.0, PROGRAM, ProgramRun("hanoi", "start", 0, 3, "3 moves")),
        (3.1, PROGRAM, ProgramRun("hanoi", "step", 0, 3, "move 1 of 3 (block 1 from base 1 to base 3): lift")),
        (3.2, PROGRAM, ProgramRun("hanoi", "step", 0, 3, "move 1 of 3 (block 1 from base 1 to base 3): grip")),
        (3.5, PROGRAM, ProgramRun("hanoi", "step", 1, 3, "move 2 of 3 (block 2 from base 1 to base 2): lift")),
        (3.9, PROGRAM, ProgramRun("hanoi", "abort", 1, 3, "stopped by the e-stop in move 2 of 3")),
        (3.8, PENDANT, PendantEvent("ctrl+e", "press", "e-stop")),
        (3.81, LOG, LogLine("E-STOP: every motor halted")),  # the same e-stop: one marker
        (4.0, PENDANT, PendantEvent("a", "press", "jog F+")),  # any other key: no marker
        (5.0, LOG, LogLine("jog F +360 failed (JointLimit): beyond theta1", "error")),
        (5.5, LOG, LogLine("stored step 1", "info")),
        (6.0, PROGRAM, ProgramRun("pick", "start", 0, 4, "")),  # pick-and-place runs: from /rhino/pick_place
        (6.0, PICK_PLACE_OUTCOME, PickPlaceOutcome("pick", True, "picking block 2", state="started")),
        (7.0, PICK_PLACE_OUTCOME, PickPlaceOutcome("pick", True, "done", state="done")),
        (8.0, CAMERA_IMAGE, CameraFrame(image)),  # a live frame (JPEG): no marker
        (8.5, CAMERA_IMAGE, CameraFrame(image, captured=True)),
        (9.0, TABLE_CALIBRATION, cal),  # a wizard saved a calibration
        (9.1, TABLE_CALIBRATION, cal),  # its other topics at the same time: one marker
    ])
    markers = recording_markers(rec)
    assert seconds(markers) == [
        (1.0, "program"), (2.0, "program"),
        (3.0, "hanoi"), (3.1, "hanoi"), (3.5, "hanoi"), (3.8, "estop"), (3.9, "hanoi"),
        (5.0, "error"), (6.0, "pick_place"), (7.0, "pick_place"), (8.5, "capture"), (9.0, "capture"),
    ]
    labels = [m.label for m in markers]
    assert labels[0] == "program lab1: start" and labels[1] == "program lab1: end: done: 2 steps"
    assert labels[3] == "Hanoi move 1 of 3 (block 1 from base 1 to base 3)"
    assert labels[6] == "Hanoi: stopped: stopped by the e-stop in move 2 of 3"
    assert labels[8] == "pick: started: picking block 2"


def test_an_old_recording_marks_the_estop_from_its_log_line():
    rec = recording([(0.0, LOG, LogLine("connected")), (2.0, LOG, LogLine("E-STOP: every motor halted"))])
    assert seconds(recording_markers(rec)) == [(2.0, "estop")]


def test_a_calibration_first_saved_after_the_start_is_a_capture():
    late_s = STARTUP_NS / S + 1
    cal = TableCalibration(240.0, 320.0, 7.5, 1.5, 12.0, -4.0)
    rec = recording([(0.0, LOG, LogLine("connected")), (late_s, TABLE_CALIBRATION, cal)])
    assert seconds(recording_markers(rec)) == [(late_s, "capture")]


def test_a_recording_without_events_has_no_markers():
    rec = recording([(t / 10, JOINT_STATES, JointStates.from_angles_deg([t, 0, 0, 0, 0])) for t in range(5)])
    assert recording_markers(rec) == []


def test_next_and_previous_marker():
    ms = [Marker(T0 + t * S, "error", str(t)) for t in (1, 5, 9)]
    assert next_marker(ms, T0, +1).label == "1"
    assert next_marker(ms, T0 + 5 * S, +1).label == "9"
    assert next_marker(ms, T0 + 9 * S, +1) is None
    assert next_marker(ms, T0, -1) is None
    assert next_marker(ms, T0 + 6 * S, -1).label == "5"
    assert next_marker([], T0, +1) is None
