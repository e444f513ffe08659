"""The classroom's read-only view of a station, without the app: `RemoteService` (app/lab/remote.py)."""

import inspect

from app.lab.activity_log import LOG_PANE_NAME
from app.lab.remote import RemoteService, RemoteStation, estop_notice
from app.network.classroom import EstopReply
from rhino.tasks.snapshots import ActionEvent, RobotLink
from rhino.topics.bus import ENCODERS, LOG, Bus, Envelope
from rhino.topics.messages import EncoderState, LogLine, MotorStatus


def _station(stops: list, published: list):
    def start_feed(publish):
        published.append(publish)
        return lambda: stops.append("stopped")
    return RemoteStation("bench3", start_feed, lambda: (EstopReply("bench3", True, "stopped bench3"),))


def test_the_remote_service_satisfies_the_robot_link():
    wanted = {n for n, _ in inspect.getmembers(RobotLink) if not n.startswith("_")} - {"config", "arm"}
    assert not {n for n in wanted if not hasattr(RemoteService, n)}


def test_the_feed_starts_once_and_stops_once_and_its_messages_make_snapshots(config):
    stops, published = [], []
    bus = Bus()
    service = RemoteService(_station(stops, published), config, bus)
    events = []
    service.add_listener(events.append)
    service.start()
    service.start()  # twice: one feed
    assert len(published) == 1
    motors = tuple(MotorStatus(m, 30 if m == "F" else 0) for m in "ABCDEF")
    published[0](ENCODERS, EncoderState(motors, estopped=True))
    assert service.snapshot().status.counts["F"] == 30 and service.snapshot().estopped
    published[0](ENCODERS, "not an encoder state")  # the wrong type: dropped, counted, no exception
    assert service.dropped == 1
    service.close()
    service.close()
    assert stops == ["stopped"]
    published[0](ENCODERS, EncoderState(motors))  # after close: no snapshot from it
    assert service.snapshot().estopped


def test_every_action_is_refused_and_said(config):
    service = RemoteService(_station([], []), config, Bus())
    events = []
    service.add_listener(events.append)
    for future in (service.jog("F", 10), service.move_to({"F": 0}), service.move_to_angles((0,) * 5),
                   service.grip(), service.ungrip(), service.hard_home(), service.soft_home(), service.reconnect()):
        assert "watched read-only from the classroom: nothing is sent" in str(future.exception())
    assert [e.error_type for e in events if isinstance(e, ActionEvent)] == ["WatchedOnly"] * 8
    assert service.ask_estop()[0].accepted


def test_the_log_pane_shows_the_station_pane_lines_once_it_sent_one(config):
    service = RemoteService(_station([], []), config, Bus())

    def line(name):
        return Envelope(LOG, LogLine("x", "info", name), 0)
    assert service.shows_log_line(line("rhino-lab"))  # a headless station: every line
    assert service.shows_log_line(line(LOG_PANE_NAME))
    assert not service.shows_log_line(line("rhino-lab"))  # an app: its Log pane's lines only


def test_estop_answers_read_as_notices():
    assert estop_notice(EstopReply("b1", False, "no answer (is the station on the network?)")) == (
        "error", "b1: e-stop not confirmed: no answer (is the station on the network?)")


def test_the_shared_read_only_base_refuses_with_its_own_error(config):
    from app.lab.bus_robot import BusRobot, ReadOnlyError

    robot = BusRobot(config, Bus())
    events = []
    robot.add_listener(events.append)
    error = robot.grip().exception()
    assert type(error) is ReadOnlyError and "nothing is sent to a robot" in str(error)
    assert [(e.name, e.phase, e.error_type) for e in events if isinstance(e, ActionEvent)] == [
        ("close gripper", "failed", "ReadOnlyError")]
    robot.close()
