"""Every pane at the smallest and the largest terminal the lab uses (80x24 and 200x50);
120x40 is pinned in test_snapshots.py. Nothing may be cut off or hidden at either size
(issue 15): review the SVGs in tests/snapshots/__snapshots__/ after `--snapshot-update`."""

import pytest

from app.lab.settings import AppSettings
from app.main import make_app
from tests.snapshots.test_snapshots import _settle

SIZES = [(80, 24), (200, 50)]
# The camera is off: its frames would change the picture (the Vision pane's look with a
# camera is pinned at 120x40).
PANES = ["pendant", "kinematics", "vision", "hanoi", "log"]


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("pane", PANES)
def test_every_pane_at_80x24_and_200x50(snap_compare, config, pane, size):
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=0.02, record=False, camera="off"))
    app.activity.stamp = lambda: "12:00:00"

    async def run_before(pilot):
        await _settle(pilot)
        pilot.app.main_screen.action_show_pane(pane)
        if pane == "kinematics":
            await _settle(pilot, lambda: "computing" not in str(pilot.app.query_one("#fk-symbolic").render()))
        elif pane == "hanoi":
            await _settle(pilot, lambda: pilot.app.query_one("#hanoi-moves").row_count == 7)
        else:
            await _settle(pilot)
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=size, run_before=run_before)
