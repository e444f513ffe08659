"""Issue 26's frictions from the long trial session, a test each: what the student met, pinned.

Each test names the friction it pins (the issue's words) and checks what the screen shows
or what the app did, at the terminal size the trial had.
"""

import pytest
from textual.widgets import DataTable, Input

from app.panes.hanoi import RUN_IS_ON, HanoiPane
from rhino.tasks.hanoi import initial_towers
from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.tasks.run import RunProgress, RunState
from tests.functional.test_vision_pick_place import (
    open_vision,
    start_app,
    true_camera,
    truth_calibration,
)
from tests.functional.wizard_frames import BLOCKS_WORLD_CM, POLL_S, fixed_frame


@pytest.fixture
def calibration_file(config, tmp_path):
    """A calibration of the simulator's true camera (as test_vision_pick_place's)."""
    from vision.calibration.file import save_calibration
    from vision.sim_view import table_camera

    path = tmp_path / "calibration.toml"
    save_calibration(truth_calibration(config, table_camera(config.scene)), path)
    return path


def text_of(app, selector: str) -> str:
    return str(app.screen.query_one(selector).render())


def field_line(app, selector: str) -> str:
    """The field's text as drawn: the middle line of its three (border, text, border)."""
    field = app.screen.query_one(selector, Input)
    lines = field.render_lines(field.region.reset_offset)  # the widget's own strips
    return lines[1].text


async def first_snapshot(app, pilot, wait_for) -> None:
    await wait_for(pilot, lambda: app.robot.latest is not None, what="the first snapshot")


# -------------------------------------------------- 1. number fields show about 4 characters
async def test_a_number_field_shows_the_whole_number_typed(make_test_app, wait_for):
    """'typing 37.82 shows "7.82"': the field is wide enough for a signed number with decimals."""
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await first_snapshot(app, pilot, wait_for)
        app.main_screen.action_show_pane("kinematics")
        await pilot.pause()
        for field_id, typed in (("#fk-t1", "37.82"), ("#ik-x", "-37.82")):
            app.screen.query_one(field_id, Input).focus()
            app.screen.query_one(field_id, Input).value = ""
            await pilot.press(*typed)
            await pilot.pause()
            assert app.screen.query_one(field_id, Input).value == typed
            assert typed in field_line(app, field_id), f"{field_id} shows {field_line(app, field_id)!r}"


# -------------------------------------------------- 3. H on the Hanoi pane
async def test_hard_home_on_the_hanoi_pane_homes_or_says_why_not(make_test_app, wait_for):
    """'H on the Hanoi pane does nothing and says nothing': it hard homes, as the pendant does;
    under a run it refuses, saying so, and homes nothing."""
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await first_snapshot(app, pilot, wait_for)
        homes = []
        service = app.robot.service
        real = service.hard_home
        service.hard_home = lambda: homes.append("H") or real()
        app.main_screen.action_show_pane("hanoi")
        await pilot.pause()
        pane = app.screen.query_one(HanoiPane)
        await pilot.press("H")
        await wait_for(pilot, lambda: homes == ["H"], what="the hard home asked of the robot")
        assert "hard home" in text_of(app, "#hanoi-message")
        # Under a run: refused, with the reason, and no second hard home.
        pane.run_state = HanoiRunState(3, 1, 3, RunProgress("hanoi", RunState.RUNNING, 1, 7, "move 2"),
                                       initial_towers(3, 1))
        await pilot.press("H")
        await pilot.pause()
        assert homes == ["H"]
        assert RUN_IS_ON in text_of(app, "#hanoi-message")


# -------------------------------------------------- 2. the focus after a keyboard pick, and shown
async def test_after_a_keyboard_pick_the_arrows_move_the_cursor_and_the_focus_shows(
        make_test_app, wait_for, calibration_file):
    """'after a keyboard pick the focus stays in the noise field, so the arrows move the text
    cursor, and nothing shows where the focus is'."""
    app = start_app(make_test_app, calibration_path=calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        view = app.query_one("#view-color")
        field = app.query_one("#vision-min-area", Input)
        field.focus()
        await pilot.pause()
        border_elsewhere = view.styles.border_top
        await pilot.press("tab")  # from the noise field to the objects table
        assert app.focused is app.query_one("#vision-objects", DataTable)
        await pilot.press("enter")  # pick the first row's block
        await wait_for(pilot, lambda: vp.has_focus, what="the keys back on the views")
        assert vp.cursor_rc is not None
        start = vp.cursor_rc
        await pilot.press("down")
        assert vp.cursor_rc[0] > start[0] and field.cursor_position == len(field.value)
        assert view.styles.border_top != border_elsewhere, "the views show that the keys are theirs"
        # A refused pick (no block under the cursor) also leaves the keys on the views.
        field.focus()
        await pilot.pause()
        vp.ask_pick(None, 0, 0)
        await pilot.pause()
        assert vp.has_focus


# -------------------------------------------------- 4. a row click in the world wizard
async def open_wizard(pilot, wait_for):
    from app.screens.world_wizard import WorldWizard

    await first_snapshot(pilot.app, pilot, wait_for)
    await pilot.press("ctrl+l")
    await wait_for(pilot, lambda: isinstance(pilot.app.screen, WorldWizard), what="the wizard")
    wizard = pilot.app.screen
    wizard.hold_frame(fixed_frame())
    await pilot.pause()
    return wizard


@pytest.fixture
def wizard_app(make_test_app, tmp_path, monkeypatch):
    """The app for a world-wizard test: no camera thread, the user's config in tmp."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    return make_test_app(camera="off", poll_s=POLL_S)


async def test_one_click_on_a_row_of_the_world_wizard_fills_block_1_then_block_2(wizard_app, wait_for):
    """'a table row click in the world wizard does not fill "block 1" as the README says'."""
    app = wizard_app
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        await pilot.press("pagedown")  # step 2, beta
        assert wizard.step == "beta"
        labels = [o.label for o in wizard.frame.objects]
        await pilot.click("#wizard-objects", offset=(3, 2))  # its second row (line 0 is the header)
        await pilot.pause()
        assert wizard.pairs["beta"][0] is not None and wizard.pairs["beta"][0].label == labels[1]
        assert f"block 1: #{labels[1]}" in text_of(app, "#beta-pair")
        await pilot.click("#wizard-objects", offset=(3, 3))  # the next row: block 2
        await pilot.pause()
        assert wizard.pairs["beta"][1] is not None and wizard.pairs["beta"][1].label == labels[2]
        await pilot.click("#wizard-objects", offset=(3, 3))  # the same row again: block 1 again
        await pilot.pause()
        assert wizard.pairs["beta"][0].label == labels[2]


# -------------------------------------------------- 5. o in step 6 is a command, not text
async def test_o_in_the_wizards_number_field_chooses_the_model_and_types_nothing(wizard_app, wait_for):
    """'`o` in step 6 types into the x_w field (a key meant as a command is eaten by the input)'."""
    app = wizard_app
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.show_step(5)
        field = wizard.query_one("#fit-x", Input)
        field.focus()
        await pilot.press("3", "o", "0", "x")
        await pilot.pause()
        assert field.value == "30x", "o went on to its command; other letters are typed (and refused)"
        assert any("no model yet" in n.message for n in app._notifications), "o answered as a command"
        # With a model to choose from, o changes the one to save, from inside the field.
        for row, (x, y) in enumerate(BLOCKS_WORLD_CM[:4]):
            wizard.query_one("#wizard-objects", DataTable).move_cursor(row=row)
            wizard.query_one("#fit-x", Input).value = str(x)
            wizard.query_one("#fit-y", Input).value = str(y)
            wizard.action_add_point()
            await pilot.pause()
        field.focus()
        before = wizard.save_model
        await pilot.press("o")
        await pilot.pause()
        assert wizard.save_model != before and field.value == ""


# -------------------------------------------------- 6. 120x40: the objects table, no stale message
async def test_at_120x40_the_objects_table_stays_on_screen_and_a_saved_calibration_clears_the_refusal(
        make_test_app, wait_for, config, tmp_path, monkeypatch):
    """'at 120x40 the Vision objects table is pushed off screen, and a stale "pick and place
    needs a calibration" message stays after the wizard saved one'."""
    from app.screens.messages import CalibrationChanged

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))  # no calibration
    app = start_app(make_test_app)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        table = app.query_one("#vision-objects", DataTable)
        table.focus()
        await pilot.press("enter")  # a pick, refused: no calibration
        await pilot.pause()
        assert "needs a calibration" in text_of(app, "#vision-pick")
        assert table_rows_on_screen(app, table) == len(vp.result.objects)
        app.main_screen.post_message(CalibrationChanged(truth_calibration(config, true_camera(app))))
        await wait_for(pilot, lambda: vp.calibration is not None, what="the calibration in use")
        await pilot.pause()
        assert "needs a calibration" not in text_of(app, "#vision-pick")
        assert "calibration: lab" in text_of(app, "#vision-calibration")
        assert table_rows_on_screen(app, table) == len(vp.result.objects)


def table_rows_on_screen(app, table) -> int:
    """How many of the table's rows are drawn on the screen (its header is not counted)."""
    from textual.geometry import Region

    visible = table.region.intersection(Region(0, 0, *app.size))
    header = 1 if table.show_header else 0
    rows_room = max(0, visible.height - header - (table.region.height - table.content_region.height))
    return min(table.row_count, rows_room)


# -------------------------------------------------- 7. 80x24: the dialog's buttons, the objects table
async def test_at_80x24_the_new_program_dialog_shows_every_button_whole(make_test_app, wait_for):
    """'at 80x24 the new-program dialog cuts its buttons'."""
    from textual.geometry import Region
    from textual.widgets import Button

    from app.screens.confirm import ConfirmScreen

    app = make_test_app(camera="off")
    async with app.run_test(size=(80, 24)) as pilot:
        await first_snapshot(app, pilot, wait_for)
        app.push_screen(ConfirmScreen("The program has 1 unsaved step. Start a new program anyway?",
                                      yes="Start a new program without saving", save="Save and start a new program"))
        await pilot.pause()
        screen = Region(0, 0, 80, 24)
        buttons = list(app.screen.query(Button))
        assert len(buttons) == 3
        for button in buttons:
            label = str(button.label)
            assert screen.contains_region(button.region), label
            assert button.content_region.width >= len(label), f"{label!r} cut to {button.content_region.width}"
        await pilot.press("n")  # the answers still work
        assert not isinstance(app.screen, ConfirmScreen)


async def test_at_80x24_the_vision_objects_table_is_on_screen(make_test_app, wait_for):
    """'at 80x24 ... the Vision objects table is not visible'."""
    app = start_app(make_test_app)
    async with app.run_test(size=(80, 24)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        await pilot.pause()
        table = app.query_one("#vision-objects", DataTable)
        assert table_rows_on_screen(app, table) >= min(3, len(vp.result.objects))


# -------------------------------------------------- 8. durations as m:ss
async def test_the_replay_header_shows_the_length_as_minutes_and_seconds(make_test_app, wait_for, tmp_path,
                                                                         config):
    """'the replay header's "/ 2026.0 s" reads as a year': m:ss, as rhino.numbers.duration_text."""
    import re

    from app.lab.settings import AppSettings
    from app.main import make_app

    live = make_test_app(record=True, record_dir=tmp_path, camera="off")
    async with live.run_test(size=(120, 40)) as pilot:
        await first_snapshot(live, pilot, wait_for)
        await pilot.pause(0.3)
        await pilot.press("ctrl+q")
    (path,) = tmp_path.glob("*.mcap")
    app = make_app(config, AppSettings(record=False, camera="off"), replay=path)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: "replay" in str(app.query_one("#session-header").render()),
                       what="the replay header")
        header = str(app.query_one("#session-header").render())
        assert re.search(r"replay +\d+:\d\d\.\d+ / \d+:\d\d  ", header), header
        assert not re.search(r"/ \d+\.\d s", header), header
