"""Issue 27: Kinematics and Hanoi are composed when their tab is first shown (or once the first
screen is up). Here the idle build is held back, so the first show composes them: the pane then
shows the arm's state at once, takes the keys, and the palette's presses reach its buttons."""

import pytest

from app.commands import _actions
from app.panes.hanoi import HanoiPane
from app.panes.kinematics import KinematicsPane
from app.screens.main import MainScreen
from tests.functional.test_replay_faithful import (
    test_every_pane_replays_what_it_showed_live as every_pane_replays_what_it_showed_live,
)


@pytest.fixture
def no_idle_build(monkeypatch):
    monkeypatch.setattr(MainScreen, "build_hidden_panes", lambda self: None)


async def test_a_pane_shown_first_is_composed_then_with_the_arms_state(make_test_app, wait_for, no_idle_build):
    app = make_test_app(camera="off")
    async with app.run_test(size=(150, 45)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        screen = app.main_screen
        assert not app.query(HanoiPane) and not app.query(KinematicsPane)
        assert screen.built_pane(HanoiPane) is None
        await pilot.press("f4")
        pane = app.query_one(HanoiPane)
        assert screen.built_pane(HanoiPane) is pane and pane.sim_towers is not None  # the newest snapshot's
        assert app.focused is not None and app.focused.id == "hanoi-from"
        await pilot.press("f2")
        assert app.focused is not None and app.focused.id == "fk-t1"
        assert [p.id for p in screen.panes] == ["pendant-pane", "kinematics-pane", "vision-pane", "hanoi-pane",
                                                "log-pane"]  # in tab order


async def test_the_palette_presses_a_button_of_a_pane_not_composed_yet(make_test_app, wait_for, no_idle_build):
    app = make_test_app(camera="off")
    async with app.run_test(size=(150, 45)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        names = {name: callback for name, _, callback in _actions(app.main_screen)}
        names["Hanoi: reset the scene (simulator)"]()
        await wait_for(pilot, lambda: any("scene reset" in line for line in app.activity.lines), what="reset")
        assert app.query_one("#panes").active == "hanoi"


async def test_a_replays_pane_composed_after_a_seek_shows_what_it_showed_live(make_test_app, wait_for, world_hold,
                                                                              tmp_path, config, monkeypatch,
                                                                              no_idle_build):
    """Issue 15's replay test with every late pane composed only when shown: the replay's Hanoi
    pane is first shown after a seek, so it shows the recorded run and state kept for it."""
    await every_pane_replays_what_it_showed_live(make_test_app, wait_for, world_hold, tmp_path, config, monkeypatch)
