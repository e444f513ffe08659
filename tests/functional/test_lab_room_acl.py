"""Issue 25's done-when for the lab room, on a real router with the shipped access control
(docs/lab-room/router-acl.json5, `rhino-lab router` as a process) and the shipped per-member
configs: station bench1, with its own user and password, publishes under rhino/bench1/ and
nowhere else, cannot ask any station for an e-stop, and cannot be started twice; the
classroom watches and stops. The router listens where its file says, and only there."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from app.network.classroom import ClassroomWatcher
from app.network.estop_proof import make_request
from app.network.lab_net import NetOptions, lab_secret, open_session, status_key, topic_key
from recordings.codec import encode
from rhino.topics.bus import LOG
from rhino.topics.station_status import StationStatus
from tests.lab_room import LabRoom, wait_until


def listening_addresses(port: int) -> set[str]:
    """The local addresses a TCP socket listens on at `port` (Linux's /proc/net/tcp, tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(table)
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, port_hex = local.rsplit(":", 1)
            if state == "0A" and int(port_hex, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


@pytest.fixture
def room(tmp_path):
    room = LabRoom(tmp_path, acl=True)
    room.start_router()
    yield room
    room.close()


def test_the_shipped_access_control_on_a_real_router(room):
    port = int(room.endpoint.rsplit(":", 1)[1])
    assert f"listens on {room.endpoint}" in room.log("router"), room.log("router")
    if Path("/proc/net/tcp").exists():  # 127.0.0.1 as the file says, not every interface
        assert listening_addresses(port) == {"0100007F"}, listening_addresses(port)

    for name in ("bench1", "bench2"):
        room.start_station(name, demo="idle", extra=("--camera", "off", "--no-record"))
    watcher = ClassroomWatcher(NetOptions(config_path=room.member_configs["classroom"]), sender="ta-laptop")
    watcher.start()
    intruder = None
    try:
        wait_until(lambda: {t.name for t in watcher.tiles() if t.status} == {"bench1", "bench2"},
                   what=lambda: f"both tiles (router: {room.log('router')[-400:]}; bench1: {room.log('bench1')[-400:]})")

        # A second bench1 is refused, with the reason, and the first one's tile stays.
        # (It would record: refused before anything is, the recordings' folder stays empty.)
        second = room.start_station("bench1", demo="idle", extra=("--camera", "off"), process_name="bench1-again")
        assert second.wait(timeout=120) == 2
        assert "already live" in room.log("bench1-again"), room.log("bench1-again")
        recordings = room.folder / "recordings"
        assert not recordings.exists() or not any(recordings.iterdir()), list(recordings.iterdir())
        assert not watcher.tile("bench1").lost

        # bench2's log, as the classroom sees it: what reached its e-stop queryable.
        lines: list[str] = []
        stop_feed = watcher.feed("bench2", lambda topic, m: lines.append(m.text) if topic == LOG else None)

        # bench1's credentials in a process of its own making: the worst a student's bench can do.
        bench1 = NetOptions(config_path=room.member_configs["bench1"])
        intruder = open_session(bench1, "peer")
        seen: list[tuple[str, bytes]] = []
        spy = open_session(NetOptions(config_path=room.member_configs["classroom"]), "client")
        spy_sub = spy.declare_subscriber("rhino/**", lambda s: seen.append((str(s.key_expr), s.payload.to_bytes())))
        fake = StationStatus("bench2", "simulator", "E-STOP by ta-laptop", True, "", "", (), (), "ta-laptop")
        own_key = topic_key("bench1", "/probe")

        ghost = StationStatus("ghost", "simulator", "idle", False, "", "", (), ())
        ghost_token = intruder.liveliness().declare_token("rhino/ghost")  # a station nobody runs

        def own_arrived() -> bool:
            # The fake first, then its own on the same link: once its own arrived, the fake
            # would have arrived before it (one link, one priority, reliable: in order).
            intruder.put(status_key("bench2"), encode("rhino.StationStatus", fake, time.time_ns()))
            intruder.put(topic_key("bench2", "/robot/joint_states"), b"{}")
            intruder.put(status_key("ghost"), encode("rhino.StationStatus", ghost, time.time_ns()))
            intruder.put(own_key, b"mine")
            return any(key == own_key for key, _ in seen)

        wait_until(own_arrived, what="bench1's own key published")
        assert not [key for key, data in seen if key.startswith("rhino/bench2/") and b"E-STOP" in data
                    or key == topic_key("bench2", "/robot/joint_states") or key.startswith("rhino/ghost")]
        assert not watcher.tile("bench2").status.estopped and watcher.dropped == 0

        # bench1 holds the e-stop proof's key (every member does) but may not ask: no station answers.
        secret = lab_secret(bench1)
        assert secret is not None
        for key in ("rhino/bench2/station/estop", "rhino/*/station/estop"):
            replies = list(intruder.get(key, payload=make_request(secret, key, "ta-laptop", time.time_ns()),
                                        timeout=2))
            assert [r for r in replies if r.ok is not None] == [], key
        # Nor the admin space's config (the secret is in the members' files only).
        admin = [r.ok.payload.to_bytes() for r in intruder.get("@/**", timeout=2) if r.ok is not None]
        assert not any(secret in body for body in admin)

        # The classroom may: bench2 stops (and a ghost tile never appeared).
        (reply,) = watcher.estop("bench2")
        assert reply.accepted and reply.station == "bench2", reply
        wait_until(lambda: watcher.tile("bench2").status.estopped, what="bench2's e-stop shown")
        assert watcher.tile("bench2").status.estop_by == "ta-laptop"
        assert {t.name for t in watcher.tiles()} == {"bench1", "bench2"}  # no ghost: its token never passed
        ghost_token.undeclare()
        assert not watcher.tile("bench1").status.estopped
        # bench2's log: the classroom's e-stop, and nothing of bench1's (not even a refusal).
        wait_until(lambda: any("e-stop from the network (ta-laptop)" in line for line in lines),
                   what=lambda: f"bench2's log of the e-stop (lines: {lines})")
        assert [line for line in lines if "e-stop" in line] == [
            "e-stop from the network (ta-laptop): the arm is stopped; clear it here"], lines
        stop_feed()
        spy_sub.undeclare()
        spy.close()
    finally:
        if intruder is not None:
            intruder.close()
        watcher.close()
