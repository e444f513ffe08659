"""A lab room on this machine: headless simulated stations (processes) and one classroom.

The load stations run `station --demo idle --camera off --no-record` with
`--station`: what a tile needs (the 8 Hz heartbeat) and nothing the machine's
two cores cannot carry thirty times. Beside them, the peer pair that prices the
publishing: two stations with their camera (thumbnails, 2 Hz) on the
network and two the same without `--station`; the extra CPU per station is
the difference of their means. The classroom is this process: the watcher and
its Textual screen (`ClassroomApp`, headless), so its CPU is this process's.
Every figure is read over a window after all stations are seen, for 10, 20 and
30 load stations; the report gives how each scales with the count. Under
--benchmark-disable three load stations, one peer pair and a short window, nothing asserted
about rates or CPU (make test's pass is busy).
"""

from __future__ import annotations

import asyncio
import os
import time

from app.network.classroom import ClassroomWatcher
from app.network.lab_net import NetOptions
from tests.lab_room import LabRoom, wait_until

TICKS_S = os.sysconf("SC_CLK_TCK")
PEERS = 2  # a pair of each: with and without the network (camera on in both)


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_S


def tile_renders(app) -> dict[str, int]:
    """How often each station's tile redrew (StationTileView.renders)."""
    return {name: view.renders for name, view in app.views.items()}


def cpu_of(room: LabRoom, names) -> dict[str, float]:
    return {name: cpu_s(room.processes[name].pid) for name in names}


async def measure(app, pilot, room: LabRoom, watcher, names, window_s: float, peers: int) -> dict:
    """CPU shares (of one core) and tile update rates over `window_s`."""
    peers_on = [f"peer-net{i}" for i in range(peers)]
    peers_off = [f"peer-plain{i}" for i in range(peers)]
    await pilot.pause(1.0)
    before = cpu_of(room, [*names, *peers_on, *peers_off])
    renders0, updates0 = tile_renders(app), {t.name: t.updates for t in watcher.tiles()}
    own0, t0 = time.process_time(), time.monotonic()
    await asyncio.sleep(window_s)
    own1, t1 = time.process_time(), time.monotonic()
    renders1, updates1 = tile_renders(app), {t.name: t.updates for t in watcher.tiles()}
    after = cpu_of(room, [*names, *peers_on, *peers_off])
    dt = t1 - t0
    share = {n: (after[n] - before[n]) / dt for n in before}
    return {
        "classroom": (own1 - own0) / dt,
        "tile_hz": min((renders1.get(n, 0) - renders0.get(n, 0)) / dt for n in names),
        "status_hz": min((updates1.get(n, 0) - updates0.get(n, 0)) / dt for n in names),
        "extra": sum(share[n] for n in peers_on) / peers - sum(share[n] for n in peers_off) / peers,
        "station": sum(share[n] for n in names) / len(names),
    }


def test_thirty_stations_and_a_classroom(benchmark, tmp_path, report):
    from app.classroom.screen import ClassroomApp

    counts = (3,) if benchmark.disabled else (10, 20, 30)
    window_s = 2.0 if benchmark.disabled else 10.0
    peers = 1 if benchmark.disabled else PEERS
    room = LabRoom(tmp_path)
    figures: dict[int, dict] = {}

    async def run() -> None:
        watcher = ClassroomWatcher(NetOptions(config_path=room.lab_config))
        watcher.start()
        try:
            app = ClassroomApp(watcher)
            async with app.run_test(size=(200, 60)) as pilot:
                for i in range(peers):  # the peer pair: camera on, with and without the network
                    room.start_station(f"peer-net{i}", demo="idle", extra=("--no-record",))
                    room._spawn(f"peer-plain{i}", ["--no-record", "station", "--demo", "idle"])
                names: list[str] = []
                for count in counts:
                    while len(names) < count:
                        name = f"bench{len(names) + 1:02d}"
                        room.start_station(name, demo="idle", extra=("--no-record", "--camera", "off"))
                        names.append(name)
                    wait_until(lambda: {t.name for t in watcher.tiles() if t.status and not t.lost}
                               >= {*names, *(f"peer-net{i}" for i in range(peers))}, timeout_s=120,
                               what=f"{count} stations seen")
                    figures[count] = await measure(app, pilot, room, watcher, names, window_s, peers)
        finally:
            watcher.close()

    room.start_router()
    try:
        benchmark.pedantic(lambda: asyncio.run(run()), rounds=1, iterations=1)
    finally:
        room.close()
    for count, f in figures.items():
        report(f"{count} stations: every tile >= {f['tile_hz']:.1f} Hz (heartbeats {f['status_hz']:.1f} Hz), "
               f"classroom {100 * f['classroom']:.1f}% of a core, publishing +{100 * f['extra']:.1f}% a station "
               f"(an idle networked station {100 * f['station']:.1f}%)")
    benchmark.extra_info.update({str(c): f for c, f in figures.items()})
    assert all(f["status_hz"] > 0 for f in figures.values())
    if not benchmark.disabled:
        for count, f in figures.items():
            assert f["tile_hz"] >= 5.0, (count, f)
            assert f["classroom"] < 0.30, (count, f)
            assert f["extra"] < 0.03, (count, f)
