"""Issue 17's done-when: a router on a localhost port, three simulated stations as processes and
a classroom. The classroom lists the three with their live joint angles; `kill -9` of one marks it
lost within 3 s and a restart brings it back; an authenticated e-stop stops that arm only (the
simulator's truth, as the station publishes it, stands still while the others move); an
unauthenticated one is refused, and logged at the station."""

from __future__ import annotations

import asyncio
import json
import time

import pytest

from app.network.classroom import ClassroomWatcher
from app.network.lab_net import NetError, NetOptions, open_session
from rhino.topics.bus import LOG, SIM_WORLD
from tests.lab_room import LabRoom, wait_until

STATIONS = ("bench1", "bench2", "bench3")


@pytest.fixture
def room(tmp_path):
    room = LabRoom(tmp_path)
    room.start_router()
    for name in STATIONS:
        room.start_station(name, extra=("--camera", "off"))
    yield room
    room.close()


def moving_angles(watcher, name):
    tile = watcher.tile(name)
    return tile.status.angles_deg if tile and tile.status else None


async def classroom_shows_live_angles(watcher) -> None:
    """The classroom's screen lists the three, each tile's angles changing as its arm moves."""
    from app.classroom import ClassroomApp
    from app.classroom.tile import TileField

    def angles(app) -> dict[str, str]:
        return {name: next(f.text for f in app.views[name].query(TileField) if f.field == "angles")
                for name in STATIONS if name in app.views}

    app = ClassroomApp(watcher)
    async with app.run_test(size=(120, 40)) as pilot:
        for _ in range(100):
            await pilot.pause(0.05)
            if len(angles(app)) == 3:
                break
        first = angles(app)
        assert sorted(first) == list(STATIONS) and all("θ1" in text for text in first.values()), first
        assert app.title == "classroom: 3 stations, 0 lost"
        for _ in range(100):
            await pilot.pause(0.05)
            if all(angles(app)[n] != first[n] for n in STATIONS):
                break
        assert all(angles(app)[n] != first[n] for n in STATIONS), (first, angles(app))


def test_three_stations_a_kill_a_return_and_the_e_stop(room):
    watcher = ClassroomWatcher(NetOptions(config_path=room.lab_config), sender="ta-laptop")
    watcher.start()
    try:
        wait_until(lambda: {t.name for t in watcher.tiles() if t.status} == set(STATIONS), timeout_s=40,
                   what=lambda: (f"three stations (tiles: {[t.name for t in watcher.tiles()]}; router: "
                                 f"{room.log('router')[-300:]}; bench1: {room.log('bench1')[-300:]})"))
        # Live joint angles: each station's change while its tower moves.
        before = {name: moving_angles(watcher, name) for name in STATIONS}
        wait_until(lambda: all(moving_angles(watcher, n) != before[n] for n in STATIONS), timeout_s=15,
                   what="every station's angles to change")
        assert all(len(moving_angles(watcher, n)) == 5 for n in STATIONS)
        assert all(watcher.tile(n).status.recording.endswith(".mcap") for n in STATIONS)
        asyncio.run(classroom_shows_live_angles(watcher))

        # kill -9: lost (its token goes with its link), the others not.
        room.kill("bench2")
        wait_until(lambda: watcher.check_lost() or watcher.tile("bench2").lost,
                   what="bench2 marked lost", poll_s=0.25)
        assert not watcher.tile("bench1").lost and not watcher.tile("bench3").lost
        # Restarted, it is back.
        room.start_station("bench2", extra=("--camera", "off"))
        wait_until(lambda: not watcher.tile("bench2").lost, timeout_s=40, what="bench2 back")

        # An e-stop with the lab's secret stops bench1 only.
        worlds = {name: [] for name in ("bench1", "bench3")}
        logs: list[str] = []
        stops = [watcher.feed(name, lambda topic, m, name=name: worlds[name].append(m.true_angles_deg)
                              if topic == SIM_WORLD else logs.append(m.text) if topic == LOG else None)
                 for name in worlds]
        (reply,) = watcher.estop("bench1")
        assert reply.accepted and reply.station == "bench1", reply
        wait_until(lambda: watcher.tile("bench1").status.estopped, timeout_s=3, what="bench1's e-stop shown")
        assert watcher.tile("bench1").status.estop_by == "ta-laptop"
        time.sleep(0.5)  # the halted motors settle
        # The world is published when it changes: bench1's newest stays the same, bench3's changes.
        stopped_at, bench3_at = worlds["bench1"][-1], len(worlds["bench3"])
        time.sleep(1.5)
        assert worlds["bench1"][-1] == stopped_at, "bench1's arm still moves"
        assert len(set(worlds["bench3"][bench3_at:])) > 1, "bench3 should still be moving"
        assert not watcher.tile("bench3").status.estopped

        # Without the proof (any Zenoh client on the network), refused and logged at the station.
        other = open_session(NetOptions(config_path=room.lab_config), "client")
        try:
            body = json.dumps({"sender": "someone", "time_ns": time.time_ns(), "nonce": "x"}).encode()
            replies = list(other.get("rhino/bench3/station/estop", payload=body, timeout=2))
        finally:
            other.close()
        assert "refused" in replies[0].ok.payload.to_bytes().decode()
        wait_until(lambda: any("refused" in line for line in logs), timeout_s=3, what="the refusal logged")
        time.sleep(0.3)
        assert not watcher.tile("bench3").status.estopped
        for stop in stops:
            stop()
    finally:
        watcher.close()
    # A classroom without the lab's secret is not let in at all.
    with pytest.raises(NetError, match="cannot join"):
        ClassroomWatcher(NetOptions(config_path=room.no_secret_config)).start()
    assert "e-stopped" in room.log("bench1")
