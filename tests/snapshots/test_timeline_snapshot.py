"""The replay screen with its timeline, replay footer and joint-angle plot at 120x40, pinned.

Run `pytest tests/snapshots/test_timeline_snapshot.py --snapshot-update` after an intended
change of look, and review the SVG in tests/snapshots/__snapshots__/.
"""

import asyncio

from app.lab.settings import AppSettings
from app.main import make_app
from app.widgets.timeline import Timeline
from tests.functional.timeline_recording import MARKERS_S, T0, S, write_timeline_recording


def test_replay_screen_with_the_timeline(snap_compare, config, tmp_path):
    app = make_app(config, AppSettings(record=False, camera="off"),
                   replay=write_timeline_recording(tmp_path / "session.mcap"))
    app.activity.stamp = lambda: "12:00:00"

    async def run_before(pilot):
        await pilot.press("ctrl+t")  # paused: the picture holds still
        timeline = app.query_one(Timeline)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + 20.0
        while loop.time() < deadline and (len(timeline.markers) < len(MARKERS_S)
                                          or app.robot.latest is None):
            await pilot.pause(0.05)
        app.robot.replay.seek_to(T0 + 45 * S // 10)
        await pilot.press("ctrl+g")
        await pilot.pause(1.2)  # the plot's throttled redraw, the timeline's tick

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)
