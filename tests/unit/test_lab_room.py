"""The lab room over a real Zenoh router on localhost (no multicast): a station's bus,
its heartbeat and thumbnails reach a classroom; the e-stop needs the lab's secret."""

from __future__ import annotations

import socket
import time
from pathlib import Path

import numpy as np
import pytest

from app.network.classroom import ClassroomWatcher
from app.network.lab_net import NetError, NetOptions, open_session, topic_key
from app.network.station import StationPublisher
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, LOG, Bus
from rhino.topics.messages import JointStates
from rhino.topics.vision_messages import CameraFrame

SECRET = "lab-s3cret"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition, timeout_s: float = 5.0, what: str = "the condition") -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def lab_config(
    tmp_path: Path, endpoint: str, password: str | None, name: str = "lab.json5"
) -> Path:
    auth = (
        f', transport: {{auth: {{usrpwd: {{user: "rhino-lab", password: "{password}"}}}}}}'
        if password
        else ""
    )
    path = tmp_path / name
    path.write_text(
        f'{{connect: {{endpoints: ["{endpoint}"]}}, scouting: {{multicast: {{enabled: false}}}}{auth}}}'
    )
    return path


@pytest.fixture
def router(tmp_path):
    """A router that demands the lab's user and password."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    (tmp_path / "users.txt").write_text(f"rhino-lab:{SECRET}\n")
    config = tmp_path / "router.json5"
    config.write_text(
        '{transport: {auth: {usrpwd: {dictionary_file: "%s"}}}, '
        "scouting: {multicast: {enabled: false}}}" % (tmp_path / "users.txt")
    )
    session = open_session(NetOptions(endpoint=endpoint, config_path=config), "router")
    yield endpoint
    session.close()


class Station:
    def __init__(self, options: NetOptions) -> None:
        self.bus = Bus()
        self.stops: list[str] = []
        self.logs: list[str] = []
        self.bus.subscribe(LOG, lambda e: self.logs.append(e.message.text))
        self.publisher = StationPublisher(
            self.bus,
            options,
            robot="simulator",
            estop=self.stops.append,
            recording=lambda: "session.mcap",
        )

    def __enter__(self):
        self.publisher.start()
        return self

    def __exit__(self, *exc):
        self.publisher.stop()


def test_a_station_reaches_the_classroom_and_only_the_lab_secret_stops_it(router, tmp_path):
    config = lab_config(tmp_path, router, SECRET)
    options = NetOptions(station="bench1", config_path=config, thumbnail_width_px=32)
    watcher = ClassroomWatcher(NetOptions(config_path=config), sender="ta-laptop")
    watcher.start()
    try:
        with Station(options) as station:
            received = []
            stop_feed = watcher.feed(
                "bench1", lambda topic, message: received.append((topic, message))
            )
            wait_until(lambda: watcher.tile("bench1") is not None, what="the station's heartbeat")
            for i in range(20):
                station.bus.publish(
                    JOINT_STATES, JointStates.from_angles_deg([float(i), 1, 2, 3, 4])
                )
                station.bus.publish(
                    CAMERA_IMAGE, CameraFrame(np.full((120, 160, 3), i, np.uint8), "camera")
                )
                time.sleep(0.01)
            wait_until(
                lambda: (t := watcher.tile("bench1")).status and t.status.angles_deg[0] == 19.0,
                what="the joint angles in the tile",
            )
            tile = watcher.tile("bench1")
            assert tile.status.robot == "simulator" and tile.status.recording == "session.mcap"
            assert tile.status.state == "idle" and not tile.status.estopped
            wait_until(lambda: watcher.tile("bench1").thumbnail_bgr is not None, what="a thumbnail")
            assert watcher.tile("bench1").thumbnail_bgr.shape == (
                24,
                32,
                3,
            )  # scaled for the network
            # Thumbnails at 2 Hz: 20 frames in ~0.3 s are one or two on the network.
            assert sum(1 for topic, _ in received if topic == CAMERA_IMAGE) <= 2
            assert [m for topic, m in received if topic == JOINT_STATES][-1].angles_deg[0] == 19.0
            stop_feed()
            # The e-stop: with the lab's secret it is accepted ...
            (reply,) = watcher.estop("bench1")
            assert reply.accepted and reply.station == "bench1", reply
            assert station.stops == ["ta-laptop"]
            # ... a request without the proof (any Zenoh tool on the network) is refused and logged.
            other = open_session(NetOptions(config_path=config), "client")
            try:
                replies = list(
                    other.get(
                        "rhino/bench1/station/estop",
                        payload=b'{"sender": "x", "time_ns": 0, "nonce": "n"}',
                        timeout=2,
                    )
                )
            finally:
                other.close()
            assert "refused" in replies[0].ok.payload.to_bytes().decode()
            assert station.stops == ["ta-laptop"]
            assert any("refused" in line and "unauthenticated" in line for line in station.logs)
        # The station's token went with it: lost without waiting for the silence (nothing
        # here calls `check_lost`, the silence's check: only the token can mark it).
        wait_until(lambda: watcher.tile("bench1").lost, what="the station marked lost")
    finally:
        watcher.close()


def test_a_classroom_without_the_lab_secret_cannot_join(router, tmp_path):
    watcher = ClassroomWatcher(NetOptions(config_path=lab_config(tmp_path, router, None)))
    with pytest.raises(NetError, match="cannot join the lab's network"):
        watcher.start()


def test_a_station_starts_without_the_network_and_publishes_when_it_returns(tmp_path):
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"

    def heartbeats_through_a_router() -> None:
        router = open_session(NetOptions(endpoint=endpoint), "router")
        try:
            seen = []
            sub = router.declare_subscriber(topic_key("bench9", "/station/status"), seen.append)
            wait_until(lambda: seen, timeout_s=8, what="the station (re)connecting")
            sub.undeclare()
        finally:
            router.close()

    with Station(NetOptions(station="bench9", endpoint=endpoint)) as station:
        station.bus.publish(JOINT_STATES, JointStates.from_angles_deg([1, 2, 3, 4, 5]))  # nobody there
        heartbeats_through_a_router()
        # The network goes away and comes back: the station kept running and publishes again.
        station.bus.publish(JOINT_STATES, JointStates.from_angles_deg([2, 2, 3, 4, 5]))
        heartbeats_through_a_router()
        assert station.publisher.tracker.angles_deg[0] == 2.0


def test_names_and_endpoints_are_checked():
    from app.network.lab_net import check_endpoint, check_station_name

    with pytest.raises(NetError, match="expected 1-32 letters"):
        check_station_name("a/b")
    with pytest.raises(NetError, match="expected PROTOCOL/HOST:PORT"):
        check_endpoint("localhost")


@pytest.mark.parametrize("name", ["router-usrpwd.json5", "lab-usrpwd.json5", "router-tls.json5", "lab-tls.json5",
                                  "router-acl.json5", "bench1.json5", "bench2.json5", "classroom.json5"])
def test_the_documented_lab_configs_are_zenoh_configs(name):
    from app.network.lab_net import lab_secret, session_config

    path = Path(__file__).resolve().parents[2] / "docs" / "lab-room" / name
    options = NetOptions(config_path=path)
    session_config(options, "router" if name.startswith("router") else "peer")  # parses, or NetError
    assert (lab_secret(options) is not None) == (not name.startswith("router"))


def test_a_config_file_that_is_not_one_says_so(tmp_path):
    from app.network.lab_net import session_config

    bad = tmp_path / "bad.json5"
    bad.write_text("{ transport: { nonsense: 1 } }")
    with pytest.raises(NetError, match="not a Zenoh config file"):
        session_config(NetOptions(config_path=bad), "peer")
    with pytest.raises(NetError, match="no such Zenoh config file"):
        session_config(NetOptions(config_path=tmp_path / "missing.json5"), "peer")


def test_garbage_on_a_station_s_keys_is_dropped_never_a_crash(tmp_path):
    """Malformed, oversized or misnamed payloads: dropped and counted, the tiles untouched."""
    from app.network.lab_net import MAX_PAYLOAD_BYTES, status_key
    from recordings.codec import encode
    from rhino.topics.station_status import StationStatus

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = open_session(NetOptions(endpoint=endpoint), "router")
    watcher = ClassroomWatcher(NetOptions(endpoint=endpoint))
    watcher.start()
    sender = open_session(NetOptions(endpoint=endpoint), "client")
    try:
        received = []
        stop_feed = watcher.feed("bench4", lambda topic, message: received.append((topic, message)))
        good = StationStatus("bench4", "simulator", "idle", False, "", "", (), ())
        probe = StationStatus("probe", "simulator", "idle", False, "", "", (), ())
        joints = encode("foxglove.JointStates", JointStates.from_angles_deg([1, 2, 3, 4, 5]), 0)

        def routes_ready() -> bool:  # a new session's puts go nowhere until it knows the subscribers
            sender.put(status_key("probe"), encode("rhino.StationStatus", probe, 0))
            sender.put(topic_key("bench4", "/robot/joint_states"), joints)
            return watcher.tile("probe") is not None and any(topic == JOINT_STATES for topic, _ in received)

        wait_until(routes_ready, what="the subscribers known to the sender")
        probe_joints = received[0][1]
        dropped = watcher.dropped
        sender.put(status_key("bench4"), b"{not json")
        sender.put(status_key("bench4"), b'{"station": "bench4"}')  # fields missing
        import zenoh  # a 1 MB put under "drop" congestion may be dropped by the sender itself

        sender.put(status_key("bench4"), b"x" * (MAX_PAYLOAD_BYTES + 1), congestion_control=zenoh.CongestionControl.BLOCK)
        sender.put(status_key("bench5"), encode("rhino.StationStatus", good, 0))  # another station's name
        sender.put(topic_key("bench4", "/camera/image/compressed"), b'{"data": "not base64!", "format": "jpeg"}')
        sender.put(topic_key("bench4", "/robot/joint_states"), b'{"joints": 5}')
        wait_until(lambda: watcher.dropped - dropped >= 7, timeout_s=60, what="seven drops")
        # Only the probe's own joints got through (a late one of the probing may still arrive).
        assert [t.name for t in watcher.tiles()] == ["probe"]
        assert all(topic == JOINT_STATES and message == probe_joints for topic, message in received), received
        sender.put(status_key("bench4"), encode("rhino.StationStatus", good, 0))
        wait_until(lambda: watcher.tile("bench4") is not None, what="the good status after the garbage")
        stop_feed()
    finally:
        sender.close()
        watcher.close()
        router.close()


def test_an_e_stop_request_that_is_not_one_is_refused():
    from app.network.estop_proof import MAX_REQUEST_BYTES, ProofChecker

    checker = ProofChecker(b"secret")
    key = "rhino/b/station/estop"
    assert checker.check(None, key, 0)[0] is False
    assert "needs JSON" in checker.check(b"[1, 2]", key, 0)[1]
    assert "needs a JSON body" in checker.check(b"x" * (MAX_REQUEST_BYTES + 1), key, 0)[1]
    assert "no lab secret" in ProofChecker(None).check(b"{}", key, 0)[1]
