"""The classroom (issue 17) at 120x40, pinned: four stations, one lost, one e-stopped.

Run `pytest tests/snapshots/test_classroom_snapshot.py --snapshot-update` after an intended
change of look, and review the SVG in tests/snapshots/__snapshots__/.
"""

from app.classroom import ClassroomApp
from tests.functional.classroom_fakes import (
    FakeClock,
    S,
    make_watcher,
    status,
    thumbnail,
    wait_until,
)


def test_classroom_with_four_stations(snap_compare):
    clock = FakeClock()
    watcher = make_watcher(clock)
    watcher.ingest_status(status("bench1", state="Hanoi move 3 of 7"))
    watcher.ingest_status(status("bench2", robot="/dev/ttyUSB0", state="program 4 of 12", estopped=True,
                                 estop_by="classroom ta-laptop", angles_deg=(-45.0, 12.5, 60.0, -30.0, 0.0)))
    watcher.ingest_status(status("bench3", state="pick and place", last_error="no block at the pick point"))
    watcher.ingest_status(status("bench4", state="moving", recording=""))
    for name, bgr in (("bench1", (0, 0, 255)), ("bench2", (0, 200, 0)), ("bench3", (255, 0, 0))):
        watcher.ingest_thumbnail(name, thumbnail(bgr))
    clock.now_ns = 4 * S
    for name in ("bench1", "bench2", "bench3"):  # bench4 has been silent 4 s
        watcher.ingest_status(watcher.tile(name).status)
    app = ClassroomApp(watcher)

    async def run_before(pilot):
        await wait_until(pilot, lambda: app.views and app.views["bench4"].border_subtitle, what="bench4 lost")
        await pilot.pause(0.2)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)
