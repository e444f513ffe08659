"""The topic bus: typed topics, subscribers, latest message, subscribe-all, threads."""

import threading

import pytest

from rhino.topics.bus import LOG, TOOL_POSE, TOPICS, Bus, BusError, Envelope, Topic
from rhino.topics.messages import ControllerCommand, LogLine


def make_bus():
    ticks = iter(range(1000, 10**9, 1000))
    return Bus(clock_ns=lambda: next(ticks))


def test_catalog_names_are_unique_and_have_the_issue_topics():
    names = [t.name for t in TOPICS]
    assert len(names) == len(set(names))
    for required in ("/rhino/encoders", "/robot/joint_states", "/tf", "/rhino/command",
                     "/sim/world", "/camera/image/compressed", "/log"):
        assert required in names
    by_name = {t.name: t.schema_name for t in TOPICS}
    assert by_name["/robot/joint_states"] == "foxglove.JointStates"
    assert by_name["/tf"] == "foxglove.FrameTransforms"
    assert by_name["/camera/image/compressed"] == "foxglove.CompressedImage"
    assert by_name["/log"] == "foxglove.Log"


def test_subscriber_gets_envelope_with_bus_time():
    bus = make_bus()
    got = []
    bus.subscribe(LOG, got.append)
    env = bus.publish(LOG, LogLine("a"))
    assert got == [Envelope(LOG, LogLine("a"), 1000)] and env == got[0]


def test_explicit_log_time_is_kept():
    bus = make_bus()
    got = []
    bus.subscribe(LOG, got.append)
    bus.publish(LOG, LogLine("a"), log_time_ns=42)
    assert got[0].log_time_ns == 42


def test_wrong_type_and_unknown_topic_are_refused():
    bus = make_bus()
    with pytest.raises(BusError, match="carries LogLine"):
        bus.publish(LOG, ControllerCommand("Q"))
    with pytest.raises(BusError, match="unknown topic"):
        bus.publish("/nope", LogLine("a"))
    with pytest.raises(BusError, match="unknown topic"):
        bus.subscribe("/nope", print)


def test_subscribers_only_get_their_topic_and_subscribe_all_gets_everything():
    bus = make_bus()
    logs, everything = [], []
    bus.subscribe(LOG, logs.append)
    bus.subscribe_all(everything.append)
    bus.publish(LOG, LogLine("a"))
    bus.publish("/rhino/command", ControllerCommand("Q"))
    assert [e.topic for e in logs] == [LOG]
    assert [e.topic for e in everything] == [LOG, "/rhino/command"]


def test_latest_for_late_subscribers():
    bus = make_bus()
    assert bus.latest(LOG) is None
    bus.publish(LOG, LogLine("first"))
    bus.publish(LOG, LogLine("second"))
    assert bus.latest(LOG).message.text == "second"
    late = []
    bus.subscribe(LOG, late.append, with_latest=True)
    assert [e.message.text for e in late] == ["second"]
    assert bus.latest(TOOL_POSE) is None


def test_close_unsubscribes():
    bus = make_bus()
    got = []
    sub = bus.subscribe(LOG, got.append)
    every = bus.subscribe_all(got.append)
    sub.close()
    every.close()
    sub.close()  # idempotent
    bus.publish(LOG, LogLine("a"))
    assert got == []


def test_failing_subscriber_does_not_stop_the_others(caplog):
    bus = make_bus()
    got = []

    def broken(env):
        raise RuntimeError("boom")

    bus.subscribe(LOG, broken)
    bus.subscribe(LOG, got.append)
    bus.publish(LOG, LogLine("a"))
    assert len(got) == 1 and bus.callback_errors == 1
    assert "subscriber of /log failed" in caplog.text


def test_callback_may_subscribe_and_publish_without_deadlock():
    bus = make_bus()
    seen = []

    def chain(env):
        seen.append(env.message.text)
        if env.message.text == "a":
            bus.subscribe(LOG, lambda e: seen.append("late:" + e.message.text))
            bus.publish(LOG, LogLine("b"))

    bus.subscribe(LOG, chain)
    bus.publish(LOG, LogLine("a"))
    assert seen == ["a", "b", "late:b"]


def test_add_topic():
    bus = make_bus()
    t = Topic("/extra", LogLine, "foxglove.Log", "extra log")
    bus.add_topic(t)
    bus.add_topic(t)
    with pytest.raises(BusError, match="already exists"):
        bus.add_topic(Topic("/extra", ControllerCommand, "rhino.ControllerCommand", ""))
    assert bus.publish("/extra", LogLine("x")).topic == "/extra"


def test_many_threads_publish_while_others_subscribe():
    bus = Bus()
    counts = []
    lock = threading.Lock()
    sub_all = []
    bus.subscribe_all(lambda e: sub_all.append(1))

    def publisher(n):
        for i in range(500):
            bus.publish(LOG, LogLine(f"{n}:{i}"))

    def subscriber():
        for _ in range(200):
            s = bus.subscribe(LOG, lambda e: None)
            s.close()
        with lock:
            counts.append(1)

    threads = [threading.Thread(target=publisher, args=(n,)) for n in range(4)]
    threads += [threading.Thread(target=subscriber) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(sub_all) == 2000 and len(counts) == 2
    assert bus.callback_errors == 0


def test_session_clock_is_monotonic_and_near_unix_time():
    import time

    bus = Bus()
    a, b = bus.clock_ns(), bus.clock_ns()
    assert b >= a and abs(a - time.time_ns()) < 5 * 10**9


def test_a_failing_robot_listener_is_logged_and_counted_like_a_bus_subscriber(caplog):
    from rhino.config import load_default_config
    from rhino.controller import ControllerStatus
    from rhino.tasks.snapshots import SnapshotPublisher

    pub = SnapshotPublisher(load_default_config())
    heard = []

    def broken(event):
        raise RuntimeError("listener bug")

    pub.add_listener(broken)
    pub.add_listener(heard.append)
    pub.publish(1, ControllerStatus(counts={m: 0 for m in "ABCDEF"}), estopped=False)
    assert len(heard) == 1 and pub.listener_errors == 1
    assert "a robot listener failed" in caplog.text and "listener bug" in caplog.text


def test_the_live_service_and_the_replay_both_satisfy_the_robot_link():
    import inspect

    from app.lab.replay import ReplayService
    from rhino.tasks.service import RobotService
    from rhino.tasks.snapshots import RobotLink

    wanted = {n for n, _ in inspect.getmembers(RobotLink) if not n.startswith("_")} - {"config", "arm"}
    for cls in (RobotService, ReplayService):
        missing = {n for n in wanted if not hasattr(cls, n)}
        assert not missing, f"{cls.__name__} lacks {missing}"
