"""`rhino-lab --live`: the bus served to a Foxglove WebSocket client (app.network.live).

A client of our own (tests/unit/foxglove_client.py, over `websockets`) speaks the
Foxglove protocol to a live server on a free port, on a bus fed by a robot
service on a fast simulator, as the headless commands build it.
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

from app.cli import main
from app.network.live import ESTOP_SERVICE, ROBOT_DESCRIPTION, TARGET_POINT, LiveError, LiveServer
from recordings.codec import decode
from rhino.tasks.target_point import point_counts
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, LOG, TF
from rhino.topics.messages import JointStates
from rhino.topics.vision_messages import CameraFrame
from tests.live_robot import started_robot
from tests.unit.foxglove_client import FoxgloveClient


@pytest.fixture
def live(config):
    """A session bus with a started robot service (mark4, fast simulator) and a live server on it."""
    from app.cli.live_cmds import service_controls

    with started_robot(config) as (_sim, session, service, logs):
        server = LiveServer(session.bus, config, port=0, controls=service_controls(service), control=True).start()
        try:
            yield session.bus, service, server, logs
        finally:
            server.stop()


def _wait(predicate, timeout_s: float = 10.0, what: str = "the condition") -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} not met within {timeout_s} s")
        time.sleep(0.01)


def test_a_client_gets_the_jogged_joint_angles_within_100_ms(live, config):
    bus, service, server, _ = live
    with FoxgloveClient(server.url) as client:
        assert {"clientPublish", "services", "parameters"} <= set(client.info["capabilities"])
        client.subscribe(JOINT_STATES, TF, CAMERA_IMAGE)
        # The same schema as a recording: foxglove.JointStates in JSON schema.
        assert client.channels[JOINT_STATES]["schemaName"] == "foxglove.JointStates"
        assert client.channels[JOINT_STATES]["encoding"] == "json"
        _wait(lambda: server._channels[JOINT_STATES].has_sinks(), 5, "the subscription")
        service.jog("B", 200).result(timeout=10)
        _wait(lambda: service.snapshot().status.counts["B"] == 200, 10, "the jog")
        wanted = JointStates.from_angles_deg(service.arm.angles(service.snapshot().status.counts)).angles_deg

        def moved(topic, _t, payload):
            return topic == JOINT_STATES and np.allclose(decode("foxglove.JointStates", payload).angles_deg,
                                                         wanted, atol=1e-6)

        _topic, log_time_ns, payload, received_ns = client.message(moved, timeout_s=5)
        # The bus clock is the unix epoch (monotonic since the start): the delay from publish to receipt.
        assert (received_ns - log_time_ns) / 1e6 < 100
        assert client.message(lambda topic, *_: topic == TF, timeout_s=5)[0] == TF
        bus.publish(CAMERA_IMAGE, CameraFrame(np.zeros((48, 64, 3), np.uint8)))
        _topic, _t, image, _r = client.message(lambda topic, *_: topic == CAMERA_IMAGE, timeout_s=5)
        assert json.loads(image)["format"] == "jpeg"


def test_a_client_target_point_moves_the_tool_there(live, config):
    bus, service, server, logs = live
    target = point_counts(service.arm, 30.0, 5.0, 10.0)
    with FoxgloveClient(server.url) as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, {"header": {"frame_id": "world"}, "point": {"x": 0.30, "y": 0.05, "z": 0.10}})
        _wait(lambda: all(service.snapshot().status.counts[m] == c for m, c in target.items()), 20, "the move")
    assert any("target point: moving the tool to (30.00, 5.00, 10.00) cm" in line for line in logs)


def test_a_client_publish_on_any_other_topic_is_refused_and_logged(live):
    bus, service, server, logs = live
    seen: list = []
    bus.subscribe(JOINT_STATES, seen.append)
    with FoxgloveClient(server.url) as client:
        client.advertise(3, JOINT_STATES, "foxglove.JointStates")
        for _ in range(3):
            client.publish(3, {"joints": [{"name": "joint1", "position": 1.0}]})
        client.advertise(4, TARGET_POINT)
        client.publish(4, {"point": {"x": "far"}})  # malformed: refused with the reason
        _wait(lambda: any("refused its publish on /robot/joint_states" in line for line in logs), 5, "the refusal")
        _wait(lambda: any("/rhino/target_point refused: no y, z; a target point needs x, y and z"
                          in line for line in logs),
              5, "the malformed point's refusal")
    assert not any(env.message.angles_deg[0] == pytest.approx(57.29578, abs=1e-3) for env in seen)
    assert sum("refused its publish" in line for line in logs) == 1  # once per channel, not per message
    assert service.snapshot().status.counts == {m: 0 for m in "ABCDEF"}


def test_the_estop_service_stops_the_arm_and_the_urdf_is_a_parameter(live, config):
    bus, service, server, logs = live
    with FoxgloveClient(server.url) as client:
        service.move_to({"B": 3000})  # a long move under way
        reply = client.call_service(ESTOP_SERVICE)
        assert json.loads(reply) == {"estopped": True}
        assert service.estopped
        client.ws.send(json.dumps({"op": "getParameters", "parameterNames": [ROBOT_DESCRIPTION], "id": "p"}))
        params = client._next_json("parameterValues")["parameters"]
        assert params[0]["name"] == ROBOT_DESCRIPTION and params[0]["value"].startswith("<?xml")
    assert any("E-STOP" in line for line in logs)
    assert server._asset("package://rhino_lab/robot.urdf") == server.urdf.encode()
    assert server._asset("package://rhino_lab/../../etc/passwd") is None


def test_a_client_that_never_reads_does_not_slow_the_publisher(live):
    """Thousands of joint states and frames to a client that reads nothing, then one that vanishes:
    each publish stays a queue put (the SDK drops a slow client's oldest message)."""
    bus, service, server, _ = live
    client = FoxgloveClient(server.url)
    client.subscribe(JOINT_STATES, CAMERA_IMAGE)
    _wait(lambda: server._channels[CAMERA_IMAGE].has_sinks(), 5, "the subscription")
    frame = CameraFrame(np.random.default_rng(0).integers(0, 255, (480, 640, 3), np.uint8))  # ~0.3 MB as JPEG
    worst_s: list[float] = []

    def publish() -> None:
        for i in range(2000):
            start = time.perf_counter()
            bus.publish(JOINT_STATES, JointStates.from_angles_deg([i % 90, 0, 0, 0, 0]))
            if i % 40 == 0:
                bus.publish(CAMERA_IMAGE, frame)
            worst_s.append(time.perf_counter() - start)
            if i == 1000:
                client.ws.socket.close()  # vanished without a goodbye

    publisher = threading.Thread(target=publish, daemon=True)
    publisher.start()
    publisher.join(timeout=20)  # a send that blocked on the client would hang here: fail instead
    assert not publisher.is_alive() and len(worst_s) == 2000
    # A queue put each: a publish that waited on the client would stall them all (and hang the
    # join above); the median, not the worst, so a loaded machine's scheduler hiccup is no failure.
    assert sorted(worst_s)[len(worst_s) // 2] < 0.01
    client.close()
    # The server still serves a new client after that.
    with FoxgloveClient(server.url) as again:
        again.subscribe(JOINT_STATES)
        _wait(lambda: server._channels[JOINT_STATES].has_sinks(), 5, "the new subscription")
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([1, 2, 3, 4, 5]))
        assert again.message(timeout_s=5)[0] == JOINT_STATES


def test_a_taken_port_is_refused_with_what_to_do(config, capsys):
    from rhino.topics.bus import Bus

    with LiveServer(Bus(), config, port=0) as first:
        with pytest.raises(LiveError, match=r"cannot serve Foxglove on 127\.0\.0\.1:\d+: .*give --live PORT"):
            LiveServer(Bus(), config, port=first.port).start()
        # The CLI: exit 2, one line, nothing recorded or moved.
        assert main(["--no-record", "--live", str(first.port), "status"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rhino-lab: cannot serve Foxglove on 127.0.0.1:") and err.count("\n") == 1


@pytest.mark.parametrize("port", ["0", "65536"])
def test_a_bad_live_port_is_refused(port, capsys):
    assert main(["--live", port, "status"]) == 2
    assert f"'{port}': expected a TCP port number 1-65535" in capsys.readouterr().err


def test_the_layout_names_only_what_the_server_serves():
    """docs/foxglove-layout.json: its topics are catalog topics (or the target point), its
    URDF is the server's asset, its button calls the e-stop service."""
    import re
    from pathlib import Path

    from app.network.live import URDF_ASSET
    from rhino.topics.bus import TOPICS
    from rhino.topics.messages import JOINT_NAMES

    layout = json.loads((Path(__file__).parents[2] / "docs" / "foxglove-layout.json").read_text())
    panels = layout["configById"]
    text = json.dumps(layout)
    for panel_id in re.findall(r'"((?:3D|Image|Plot|RosOut|CallService)![a-z0-9]+)"', json.dumps(layout["layout"])):
        assert panel_id in panels
    three_d = panels["3D!rhino"]
    urdf = three_d["layers"]["xr4-urdf"]
    assert urdf["url"] == URDF_ASSET and urdf["jointStatesTopic"] == JOINT_STATES
    assert three_d["publish"]["pointTopic"] == TARGET_POINT
    assert panels["CallService!estop"]["serviceName"] == ESTOP_SERVICE
    assert panels["Image!camera"]["imageMode"]["imageTopic"] == CAMERA_IMAGE
    assert panels["RosOut!log"]["topicToRender"] == LOG
    plotted = [re.search(r'name=="(\w+)"', p["value"]).group(1) for p in panels["Plot!joints"]["paths"]]
    assert plotted == list(JOINT_NAMES)
    catalog = {t.name for t in TOPICS} | {TARGET_POINT, "/clicked_point", "/move_base_simple/goal", "/initialpose"}
    assert set(re.findall(r'"(/[a-z_/]+)', text)) - {ESTOP_SERVICE, ROBOT_DESCRIPTION} <= catalog


def test_the_apps_estop_halts_at_once_then_does_what_ctrl_e_does(config, tmp_path):
    """In the app a client's e-stop halts the arm in the caller's thread (the session's
    `estop_now`) and hands the rest (program stop, marker, banner) to the UI thread; a target
    point in a replay is refused by the session's mode, and its e-stop halts nothing here."""
    from types import SimpleNamespace

    from app.cli.live_cmds import app_controls
    from app.lab.session import LabSession
    from app.lab.settings import AppSettings
    from tests.recording_samples import camera_session

    calls: list[str] = []
    done = threading.Event()

    def on_ui(fn):
        fn()
        done.set()

    live = LabSession(config, AppSettings(record=False, camera="off", sim_clock="fast"))
    try:
        halt = live.robot.service.estop
        live.robot.service.estop = lambda: (calls.append("service.estop"), halt())[1]
        app = SimpleNamespace(lab=live, main_screen=SimpleNamespace(estop=lambda: calls.append("screen.estop")),
                              call_from_thread=on_ui)
        app_controls(app).estop()
        assert calls[0] == "service.estop"
        assert done.wait(5) and calls == ["service.estop", "screen.estop"]
    finally:
        live.close()
    camera_session(tmp_path / "replayed.mcap")
    replay = LabSession(config, AppSettings(record=False, camera="off"), replay_path=tmp_path / "replayed.mcap")
    try:
        calls.clear()
        controls = app_controls(SimpleNamespace(lab=replay, main_screen=None, call_from_thread=on_ui))
        controls.estop()
        assert calls == []  # nothing to halt in a replay (the key's action pauses it)
        outcome, move = controls.target_point(30.0, 0.0, 10.0)
        assert outcome.startswith("target point refused: a move to a point: a replay") and move is None
    finally:
        replay.close()
