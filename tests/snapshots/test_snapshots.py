"""The look of each pane at 120x40, pinned (pytest-textual-snapshot).

Run `pytest tests/snapshots --snapshot-update` after an intended change of look,
and review the SVGs in tests/snapshots/__snapshots__/.
"""

import asyncio

import pytest

from app.main import make_app
from app.settings import AppSettings


@pytest.fixture
def app(config):
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=0.02, record=False))
    app.activity.stamp = lambda: "12:00:00"  # the log's times would change the picture
    return app


async def _settle(pilot, predicate=lambda: True, timeout_s: float = 20.0) -> None:
    from textual.widgets import Input

    for field in pilot.app.query(Input):
        field.cursor_blink = False  # a blinking cursor is a different picture half the time
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while loop.time() < deadline:
        await pilot.pause(0.05)
        if pilot.app.robot.latest is not None and predicate():
            break
    await pilot.pause(0.3)


def test_pendant_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("a", "a", "s")
        await _settle(pilot, lambda: pilot.app.robot.latest.status.counts["E"] == 10)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_kinematics_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("f2")
        await _settle(pilot, lambda: "computing" not in str(pilot.app.query_one("#fk-symbolic").render()))

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_log_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("h")  # open the gripper: a logged action
        await _settle(pilot)
        pilot.app.main_screen.action_show_pane("log")
        await _settle(pilot)
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_help_screen(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("question_mark")
        await pilot.pause(0.3)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_hanoi_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        pilot.app.main_screen.action_show_pane("hanoi")
        await _settle(pilot, lambda: pilot.app.query_one("#hanoi-moves").row_count == 7)
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)
