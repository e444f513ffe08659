"""`--live` under hostile clients (issue 25): who may connect, who may move the arm, what reaches `/log`.

A real WebSocket client (tests/unit/foxglove_client.py) against a real `LiveServer`
on a free port. Every wait is for an event or a count (a log line, the mailbox's
`received`); the timeouts only catch a hang. Where a test must know that nothing
more moved, the arm is a fake whose moves end only when the test says so.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from concurrent.futures import Future

import pytest
from websockets.exceptions import InvalidStatus

from app.cli import main
from app.network.live import CONTROL_OFF, TARGET_POINT, TOKEN_NEEDED, LiveControls, LiveServer
from app.network.live_door import DOOR_CHANNEL_ID, DOOR_TOPIC_PREFIX
from rhino.tasks.target_point import point_counts
from rhino.text import LINE_MAX_CHARS, LineBudget
from rhino.topics.bus import JOINT_STATES, LOG, Bus
from rhino.topics.messages import JointStates
from tests.live_robot import started_robot
from tests.unit.foxglove_client import FoxgloveClient

HANG_S = 30.0
EVIL = "http://evil.example.com"


def _wait(predicate, what: str) -> None:
    deadline = time.monotonic() + HANG_S
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {HANG_S} s (a hang)")
        time.sleep(0.005)


@pytest.fixture
def robot(config):
    """A started robot service on the fast (virtual, holdable) simulator, with its bus's log lines."""
    with started_robot(config) as (sim, session, service, logs):
        try:
            yield sim, session.bus, service, logs
        finally:
            sim.clock.release()


@pytest.fixture
def serve(robot, config):
    """`serve(control=..., origins=...)`: a live server on the robot (service controls), stopped at the end."""
    from app.cli.live_cmds import service_controls

    servers = []

    def factory(**options) -> LiveServer:
        _sim, bus, service, _logs = robot
        server = LiveServer(bus, config, port=0, controls=service_controls(service), **options).start()
        servers.append(server)
        return server

    yield factory
    for server in servers:
        server.stop()


class FakeArm:
    """LiveControls whose moves end when the test says so: `calls` are the targets moved to."""

    def __init__(self) -> None:
        self.calls: list[tuple[float, float, float]] = []
        self.moves: list[Future] = []
        self.stops = 0
        self._lock = threading.Lock()

    def target_point(self, x_cm: float, y_cm: float, z_cm: float):
        move: Future = Future()
        with self._lock:
            self.calls.append((x_cm, y_cm, z_cm))
            self.moves.append(move)
        return f"target point: moving the tool to ({x_cm:.3f}, {y_cm:.3f}, {z_cm:.3f}) cm", move

    def stop_motion(self) -> None:
        self.stops += 1

    def controls(self) -> LiveControls:
        return LiveControls(target_point=self.target_point, stop_motion=self.stop_motion, estop=lambda: None)


@pytest.fixture
def fake_live(config):
    """A live server with control on over a fake arm, and its bus's log lines."""
    bus, arm, logs = Bus(), FakeArm(), []
    bus.subscribe(LOG, lambda env: logs.append(env.message.text))
    server = LiveServer(bus, config, port=0, controls=arm.controls(), control=True).start()
    try:
        yield server, arm, logs
    finally:
        for move in arm.moves:
            if not move.done():
                move.set_result(None)
        server.stop()


def _at_rest(service) -> dict[str, int]:
    return dict(service.snapshot().status.counts)


def _assert_nothing_moved(server, service, before: dict[str, int]) -> None:
    """No target reached the server's mailbox, no move started, and the arm is still at `before`."""
    assert server.targets.received == 0 and server.moves_started == 0
    assert _at_rest(service) == before


# ----------------------------------------------------------------------------- origins
def test_a_cross_origin_page_is_refused_at_the_handshake_and_cannot_move_the_arm(robot, serve):
    _sim, _bus, service, logs = robot
    server = serve(control=True)
    before = _at_rest(service)
    for _ in range(3):  # a page that retries: refused each time, logged once
        with pytest.raises(InvalidStatus) as refused:
            FoxgloveClient(server.url, origin=EVIL)
        assert refused.value.response.status_code == 403
        assert b"origin 'http://evil.example.com' may not connect" in refused.value.response.body
    with pytest.raises(InvalidStatus):
        FoxgloveClient(server.url, origin="null")  # a sandboxed page or a file: no origin we know
    _wait(lambda: sum("refused a connection (HTTP 403)" in line for line in logs) == 2, "the refusals' lines")
    assert sum(EVIL in line for line in logs) == 1
    _assert_nothing_moved(server, service, before)


def test_an_origin_with_control_characters_is_refused_and_logged_visibly(robot, serve):
    _sim, _bus, _service, logs = robot
    server = serve(control=True)
    # Raw bytes: a well-behaved client library would not send them.
    with socket.create_connection(("127.0.0.1", server.port), timeout=HANG_S) as raw:
        raw.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                    b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                    b"Origin: http://evil.example.com\x1b[2J\x07\r\n\r\n")
        reply = raw.recv(4096)
    assert reply.startswith(b"HTTP/1.1 403 Forbidden") and b"\x1b" not in reply
    _wait(lambda: any("refused a connection" in line for line in logs), "the refusal's line")
    line = next(line for line in logs if "refused a connection" in line)
    assert "\x1b" not in line and "\x07" not in line and "␛[2J␇" in line


def test_a_broken_handshake_is_closed_and_the_door_serves_on(robot, serve):
    """An endless header, garbage, and a client gone mid-handshake: closed, nothing passed on."""
    _sim, _bus, _service, _logs = robot
    server = serve()
    for junk in (b"GET / HTTP/1.1\r\nX: " + b"A" * 20_000, b"\x16\x03\x01 not http\r\n\r\n", b"GET / HT"):
        with socket.create_connection(("127.0.0.1", server.port), timeout=HANG_S) as raw:
            raw.sendall(junk)
            raw.shutdown(socket.SHUT_WR)
            reply = b""
            while chunk := raw.recv(4096):  # to the end: the door closes it
                reply += chunk
            assert b" 101 " not in reply  # never upgraded
    with FoxgloveClient(server.url) as client:
        assert "clientPublish" in client.info["capabilities"]


@pytest.mark.parametrize("origin", [None, "http://localhost:5173", "http://127.0.0.1:8080", "http://[::1]:3000",
                                    "https://app.foxglove.dev", "https://studio.foxglove.dev",
                                    "https://lab.example.org"])
def test_local_tools_foxglove_and_named_origins_watch(robot, serve, origin):
    _sim, bus, _service, _logs = robot
    server = serve(origins=["https://lab.example.org"])  # watch only
    with FoxgloveClient(server.url, origin=origin) as client:
        client.subscribe(JOINT_STATES)
        _wait(lambda: server._channels[JOINT_STATES].has_sinks(), "the subscription")
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([1, 2, 3, 4, 5]))
        assert client.message(lambda topic, *_: topic == JOINT_STATES, timeout_s=HANG_S)[0] == JOINT_STATES


# ----------------------------------------------------------------------------- control
def test_without_live_control_a_target_point_moves_nothing_and_says_so_once(robot, serve):
    _sim, _bus, service, logs = robot
    server = serve()  # no control: watch only
    before = _at_rest(service)
    assert any("watch only: moving the arm from a client is off" in line for line in logs)
    with FoxgloveClient(server.url, origin="http://localhost:8080") as client:
        client.advertise(7, TARGET_POINT)
        for _ in range(5):
            client.publish(7, {"point": {"x": 0.30, "y": 0.05, "z": 0.10}})
        _wait(lambda: any(CONTROL_OFF in line for line in logs), "the refusal")
        # A call after the targets answers only once they were all read: the service is in order.
        client.ws.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "sync"}))
        client._next_json("parameterValues")
    assert sum(CONTROL_OFF in line for line in logs) == 1
    _assert_nothing_moved(server, service, before)


def test_with_live_control_a_local_foxglove_client_moves_the_arm(robot, serve):
    _sim, _bus, service, logs = robot
    server = serve(control=True)
    target = point_counts(service.arm, 30.0, 5.0, 10.0)
    assert any("control on (--live-control)" in line for line in logs)
    with FoxgloveClient(server.url, origin="https://app.foxglove.dev") as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"header": {"frame_id": "world"}, "point": {"x": 0.30, "y": 0.05, "z": 0.10}})
        _wait(lambda: all(_at_rest(service)[m] == c for m, c in target.items()), "the move")
    assert any("target point: moving the tool to (30.00, 5.00, 10.00) cm" in line for line in logs)


def test_a_client_around_the_door_cannot_move_the_arm(robot, serve):
    """A page that found the SDK's own port (127.0.0.1, a free one) skipped the origin check."""
    _sim, _bus, service, logs = robot
    server = serve(control=True)
    before = _at_rest(service)
    with FoxgloveClient(f"ws://127.0.0.1:{server._server.port}", origin=EVIL) as client:
        client.advertise(DOOR_CHANNEL_ID, DOOR_TOPIC_PREFIX + "0" * 32, "rhino.Door")  # a guess is no secret
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"point": {"x": 0.30, "y": 0.05, "z": 0.10}})
        _wait(lambda: any("did not connect through" in line for line in logs), "the refusal")
    assert server.targets.received == 0 and _at_rest(service) == before


@pytest.mark.parametrize(("point", "said"), [
    ({"x": "0.3", "y": 0.05, "z": 0.1}, "x is the string '0.3'"),
    ({"x": True, "y": 0.05, "z": 0.1}, "x is true (a boolean)"),
    ({"x": 0.3, "y": None, "z": 0.1}, "y is null"),
    ({"x": 0.3, "y": 0.05, "z": [0.1]}, "z is a JSON array"),
    ({"x": 0.3, "y": 0.05, "z": 10**400}, "z = an integer of 401 digits is out of range"),
    ({"x": 0.3, "y": 0.05}, "no z"),
])
def test_a_target_that_is_not_three_numbers_is_refused_and_nothing_moves(robot, serve, point, said):
    _sim, _bus, service, logs = robot
    server = serve(control=True)
    before = _at_rest(service)
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"point": point})
        _wait(lambda: any("refused" in line and said in line for line in logs), f"the refusal ({said})")
    line = next(line for line in logs if said in line)
    assert "a target point needs x, y and z as JSON numbers in metres" in line or "expected a length" in line
    assert server.targets.received == 0 and _at_rest(service) == before


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_a_non_finite_coordinate_is_refused(robot, serve, literal):
    _sim, _bus, service, logs = robot
    server = serve(control=True)
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        channel = (7).to_bytes(4, "little")
        client.ws.send(bytes([1]) + channel + f'{{"x": {literal}, "y": 0, "z": 0.1}}'.encode())
        _wait(lambda: any("x = " in line and "is not a finite number" in line for line in logs), "the refusal")
    assert server.targets.received == 0 and _at_rest(service) == {m: 0 for m in "ABCDEF"}


def test_with_a_live_token_only_the_client_presenting_it_moves_the_arm(robot, serve):
    _sim, _bus, service, logs = robot
    token = "bench2-s3cret"
    server = serve(token=token)  # no --live-control needed: the token is the permission
    target = point_counts(service.arm, 30.0, 5.0, 10.0)
    before = _at_rest(service)
    assert any("control by token (--live-token)" in line for line in logs)
    for url in (server.url, f"{server.url}/?token=wrong-token-1"):
        with FoxgloveClient(url) as watcher:  # watches, cannot move the arm
            watcher.advertise(7, TARGET_POINT)
            watcher.publish(7, {"point": {"x": 0.30, "y": 0.05, "z": 0.10}})
            watcher.ws.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "sync"}))
            watcher._next_json("parameterValues")
    assert sum(TOKEN_NEEDED in line for line in logs) == 2
    assert server.targets.received == 0 and _at_rest(service) == before
    with FoxgloveClient(f"{server.url}/?token={token}", origin="http://localhost:8080") as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"point": {"x": 0.30, "y": 0.05, "z": 0.10}})
        _wait(lambda: all(_at_rest(service)[m] == c for m, c in target.items()), "the move")
    assert not any(token in line for line in logs)  # the token is never logged


def test_a_bad_live_token_is_refused_with_what_is_expected(capsys):
    assert main(["--live-token", "short", "--live", "status"]) == 2
    assert "a token of 5 characters; expected 8 to 128 of A-Z a-z 0-9" in capsys.readouterr().err


# ----------------------------------------------------------------------------- the latest target only
def test_a_burst_of_2000_targets_is_two_moves_the_last_one_the_latest(fake_live):
    server, arm, logs = fake_live
    targets = [{"x": 0.20 + i * 1e-5, "y": 0.0, "z": 0.10} for i in range(2000)]
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        for point in targets:
            client.publish(7, {"point": point})
        _wait(lambda: server.targets.received == 2000, "the 2,000 targets read")
        assert len(arm.calls) == 1  # the first move has not ended: the rest wait, replacing each other
        arm.moves[0].set_result(None)
        _wait(lambda: len(arm.calls) == 2, "the latest target's move")
        last = targets[-1]
        assert arm.calls[1] == pytest.approx((last["x"] * 100, last["y"] * 100, last["z"] * 100))
        assert server.targets.replaced == 1998  # each target moved once or was replaced: none queued
        arm.moves[1].set_result(None)
    assert any("earlier targets replaced" in line for line in logs)


def test_a_burst_on_the_simulator_ends_at_the_latest_target(robot, serve):
    """The same on the simulated arm, its world held while the burst comes in: two moves."""
    sim, _bus, service, _logs = robot
    server = serve(control=True)
    xs = [0.25 + i * 1e-4 for i in range(2000)]
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        sim.clock.hold()  # the first move cannot end until the burst is all read
        for x in xs:
            client.publish(7, {"point": {"x": x, "y": 0.05, "z": 0.10}})
        _wait(lambda: server.targets.received == 2000, "the 2,000 targets read")
        sim.clock.release()
        target = point_counts(service.arm, xs[-1] * 100, 5.0, 10.0)
        _wait(lambda: all(_at_rest(service)[m] == c for m, c in target.items()), "the latest target reached")
    assert server.moves_started == 2 and server.targets.replaced == 1998


def test_when_the_commanding_client_leaves_its_waiting_target_is_dropped_and_its_move_stopped(fake_live):
    server, arm, logs = fake_live
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"point": {"x": 0.30, "y": 0.0, "z": 0.10}})
        _wait(lambda: len(arm.calls) == 1, "the first move")
        client.publish(7, {"point": {"x": 0.20, "y": 0.0, "z": 0.10}})  # waits behind the first
        _wait(lambda: server.targets.received == 2, "the second target read")
    _wait(lambda: any("left: its waiting target point dropped; its move stopped" in line for line in logs),
          "the leave")
    assert arm.stops == 1
    arm.moves[0].set_result(None)  # the stopped move ends; the dropped target must not follow it
    with FoxgloveClient(server.url) as other:
        other.advertise(3, TARGET_POINT)
        other.publish(3, {"point": {"x": 0.25, "y": 0.0, "z": 0.10}})
        _wait(lambda: len(arm.calls) == 2, "the other client's move")
    assert arm.calls == [pytest.approx((30.0, 0.0, 10.0)), pytest.approx((25.0, 0.0, 10.0))]


# ----------------------------------------------------------------------------- the log
def test_a_flood_of_advertisements_with_control_characters_is_visible_bounded_and_counted(config):
    """3 advertisements of 200 channels with 2 KB names of ESC, BEL and newline: each client's
    lines within its budget (a clock that stands still: 5 lines, ever), none raw, the rest counted."""
    bus, logs = Bus(), []
    bus.subscribe(LOG, lambda env: logs.append(env.message.text))
    budget = LineBudget(lines_per_s=5, clock=lambda: 0.0)
    with LiveServer(bus, config, port=0, budget=budget) as server:
        with FoxgloveClient(server.url) as client:
            for batch in range(3):
                channels = [{"id": batch * 1000 + i, "topic": f"/x{batch}_{i}\x1b[2J\x07\n" + "A" * 2048,
                             "encoding": "json", "schemaName": "\x1b]2;PWNED\x07"} for i in range(200)]
                client.ws.send(json.dumps({"op": "advertise", "channels": channels}))
            _wait(lambda: len(server._refused) == 600, "the 600 channels refused")
        _wait(lambda: any("left:" in line for line in logs), "the client's leave")
    about = [line for line in logs if line.startswith("Foxglove client")]
    assert len(about) == 6  # 5 refusals and the leave
    assert about[-1].endswith("595 more lines about it dropped")
    for line in about:
        assert not any(ch in line for ch in "\x1b\x07\n") and len(line) <= LINE_MAX_CHARS
    assert "␛[2J␇␊" in about[0]


# ----------------------------------------------------------------------------- the command line
def test_a_bad_live_origin_is_refused_with_what_is_expected(capsys):
    assert main(["--live-origin", "*", "--live", "status"]) == 2
    assert "'*' is not an origin; expected scheme://host[:port]" in capsys.readouterr().err


@pytest.mark.parametrize(("control", "said"), [
    (False, "watch only: moving the arm from a client is off (start with --live-control to allow it)"),
    (True, "control on (--live-control): a client on an allowed origin may move the arm"),
])
def test_the_command_line_says_which_mode_it_serves_in(config, capsys, control, said):
    """The app and every command start the server through `start_live`: one check, its mode said."""
    from argparse import Namespace
    from types import SimpleNamespace

    from app.cli.live_cmds import start_live

    ctx = SimpleNamespace(args=Namespace(live=0, live_host=None, live_control=control, live_origin=[]),
                          config=config)
    server = start_live(ctx, Bus())
    try:
        assert server is not None and server.control is control
    finally:
        server.stop()
    assert said in capsys.readouterr().err
