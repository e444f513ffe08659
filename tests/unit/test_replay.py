"""The replay clock: recorded timing, rate, pause, step, seek; replay looks like live."""

import io
import threading
import time

import pytest
from mcap.writer import Writer
from recording_samples import assert_same, sample_messages

from recordings.codec import encode
from recordings.errors import RecordingError
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.replay import ReplayClock
from recordings.schemas import schema_bytes
from rhino.topics.bus import JOINT_STATES, LOG, TOPICS, Bus
from rhino.topics.messages import JointStates, LogLine

S = 1_000_000_000
T0 = 1_700_000_000 * S


def joint_file(n=11, step_ns=S // 10, extra_topic=False):
    """Joint states every 0.1 s from T0 (angle = index), and a log line at 0.55 s."""
    buf = io.BytesIO()
    w = Writer(buf)
    w.start()
    js = w.register_channel(JOINT_STATES, "json", w.register_schema("foxglove.JointStates", "jsonschema",
                                                                    schema_bytes("foxglove.JointStates")))
    log = w.register_channel(LOG, "json", w.register_schema("foxglove.Log", "jsonschema", schema_bytes("foxglove.Log")))
    for i in range(n):
        t = T0 + i * step_ns
        w.add_message(js, t, encode("foxglove.JointStates", JointStates.from_angles_deg([i, 0, 0, 0, 0]), t), t)
    w.add_message(log, T0 + 55 * S // 100, encode("foxglove.Log", LogLine("mid"), 0), 0)
    if extra_topic:
        other = w.register_channel("/not/on/the/bus", "json", 0)
        w.add_message(other, T0 + 1, b"{}", 0)
    w.finish()
    return Recording(io.BytesIO(buf.getvalue()))


def replay(rec=None, **kw):
    bus = Bus()
    got = []
    bus.subscribe_all(got.append)
    return ReplayClock(rec or joint_file(**kw), bus), got


def angles(got):
    return [int(e.message.angles_deg[0]) for e in got if e.topic == JOINT_STATES]


def test_plays_with_the_recorded_timing():
    clock, got = replay()
    clock.play(now_s=10.0)
    next_due = clock.advance(now_s=10.0)
    assert angles(got) == [0] and next_due == pytest.approx(10.1)
    clock.advance(now_s=10.35)
    assert angles(got) == [0, 1, 2, 3]
    assert got[-1].log_time_ns == T0 + 3 * S // 10
    clock.advance(now_s=10.61)
    assert [e.topic for e in got][-2:] == [LOG, JOINT_STATES] and angles(got)[-1] == 6
    clock.advance(now_s=99.0)
    assert angles(got) == list(range(11)) and clock.finished and not clock.playing


def test_rate_scales_wall_time():
    clock, got = replay()
    clock.set_rate(2.0)
    clock.play(now_s=0.0)
    clock.advance(now_s=0.25)  # half a second of recording
    assert angles(got) == [0, 1, 2, 3, 4, 5]
    clock.set_rate(0.5, now_s=0.25)
    clock.advance(now_s=0.45)  # +0.1 s of recording
    assert angles(got)[-1] == 6
    for bad in (0.05, 10.5, 0):
        with pytest.raises(RecordingError, match="0.1 to 10"):
            clock.set_rate(bad)


def test_pause_stops_and_play_resumes_without_a_jump():
    clock, got = replay()
    clock.play(now_s=0.0)
    clock.advance(now_s=0.22)
    clock.pause(now_s=0.22)
    assert clock.advance(now_s=5.0) is None and angles(got) == [0, 1, 2]
    clock.play(now_s=100.0)
    clock.advance(now_s=100.05)
    assert angles(got) == [0, 1, 2]  # 0.27 s of recording: nothing new yet
    clock.advance(now_s=100.09)
    assert angles(got) == [0, 1, 2, 3]


def test_step_publishes_one_message_and_pauses():
    clock, got = replay()
    clock.play(now_s=0.0)
    env = clock.step()
    assert not clock.playing and angles(got) == [0] and env.log_time_ns == T0
    clock.step()
    clock.step()
    assert angles(got) == [0, 1, 2]
    assert clock.position_ns == T0 + 2 * S // 10


def test_seek_continues_from_the_first_message_at_or_after_t():
    clock, got = replay()
    clock.seek(T0 + 45 * S // 100)
    clock.step()
    assert angles(got) == [5]
    clock.seek_offset_s(0.0)
    clock.step()
    assert angles(got) == [5, 0]
    clock.seek(T0 + 100 * S)  # past the end: clamped, nothing left after the last
    assert clock.step().log_time_ns == T0 + S and clock.step() is None and clock.finished


def test_seek_while_playing_keeps_playing_from_there():
    clock, got = replay()
    clock.play(now_s=0.0)
    clock.advance(now_s=0.0)
    clock.seek(T0 + 5 * S // 10, now_s=50.0)
    clock.advance(now_s=50.0)
    assert angles(got) == [0, 5] and clock.playing
    clock.advance(now_s=50.21)
    assert angles(got) == [0, 5, 6, 7]


def test_unknown_topics_and_undecodable_messages_are_skipped():
    clock, got = replay(extra_topic=True)
    clock.play(now_s=0.0)
    clock.advance(now_s=10.0)
    assert clock.skipped == 1 and clock.published == 12 and len(got) == 12


def test_replay_looks_like_live(tmp_path):
    live_bus = Bus()
    live = []
    live_bus.subscribe_all(live.append)
    rec = Recorder(tmp_path / "live.mcap")
    rec.start(live_bus)
    for topic, msg in sample_messages().items():
        live_bus.publish(topic, msg)
    path = rec.stop()
    with Recording.open(path) as r:
        clock, replayed = replay(r)
        clock.play(now_s=0.0)
        clock.advance(now_s=60.0)
    assert [(e.topic, e.log_time_ns) for e in replayed] == [(e.topic, e.log_time_ns) for e in live]
    for a, b in zip(replayed, live, strict=True):
        assert_same(a.message, b.message, a.topic)
    assert {e.topic for e in replayed} == {t.name for t in TOPICS}


def test_thread_plays_in_real_time_at_the_rate():
    clock, got = replay()
    arrivals = []
    lock = threading.Lock()
    clock.bus.subscribe(JOINT_STATES, lambda e: arrivals.append(time.monotonic()))
    clock.set_rate(10.0)
    clock.start()
    try:
        start = time.monotonic()
        clock.play()
        deadline = start + 3.0
        while not clock.finished and time.monotonic() < deadline:
            time.sleep(0.005)
    finally:
        clock.close()
    with lock:
        span = arrivals[-1] - arrivals[0]
    assert len(arrivals) == 11
    assert 0.08 <= span <= 1.0, f"1 s of recording at 10x took {span:.3f} s (0.1 s expected)"


def test_a_subscriber_waiting_on_another_thread_that_pauses_does_not_deadlock():
    """Like a UI subscriber that hands each message to its own thread and waits for it."""
    clock, got = replay()
    finished_in_time = []

    def ui_round_trip(env):
        if len(finished_in_time) == 0:
            worker = threading.Thread(target=clock.pause)
            worker.start()
            worker.join(timeout=2.0)
            finished_in_time.append(not worker.is_alive())

    clock.bus.subscribe(JOINT_STATES, ui_round_trip)
    clock.set_rate(10.0)
    clock.start()
    try:
        clock.play()
        deadline = time.monotonic() + 3.0
        while not finished_in_time and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        clock.close()
    assert finished_in_time == [True]
    assert not clock.playing
