"""Issue 15, what a student tripped over in the Kinematics pane: IK Move and its rows,
a burst of keys or a paste into the FK fields, stale messages under fields."""

from textual import events
from textual.widgets import Button, Input

from app.panes.pendant import KeyHints
from rhino.model.encoders import angles_to_counts
from tests.functional.test_kinematics_pane import sent_moves, set_fields

# A point where front elbow-up and back elbow-up are both inside the joint limits.
TWO_SOLUTIONS = {"#ik-x": "20", "#ik-y": "-10", "#ik-z": "5", "#ik-pitch": "0", "#ik-roll": "0"}


async def _kinematics(pilot, app, wait_for):
    await wait_for(pilot, lambda: app.robot.latest is not None)
    await pilot.press("f2")
    await pilot.pause()


async def test_ik_move_is_disabled_while_there_is_no_solution(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await _kinematics(pilot, app, wait_for)
        move = app.query_one("#ik-move", Button)
        assert not move.disabled
        await set_fields(pilot, app, {"#ik-x": "150"})
        assert move.disabled
        assert str(app.query_one("#ik-counts").render()) == ""
        await set_fields(pilot, app, {"#ik-x": "x1"})
        assert move.disabled
        await set_fields(pilot, app, {"#ik-x": "30"})
        assert not move.disabled
        assert "front elbow-up: encoders" in str(app.query_one("#ik-counts").render())


async def test_any_ik_row_can_be_chosen_and_moved_to_with_its_counts_shown(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await _kinematics(pilot, app, wait_for)
        await set_fields(pilot, app, TWO_SOLUTIONS)
        back = next(s for s in app.robot.arm.ik_all(20, -10, 5, 0, 0) if s.label == "back elbow-up")
        expected = angles_to_counts(app.config, back.angles_deg)
        table = app.query_one("#ik-solutions")
        table.focus()
        await pilot.press("down", "down")  # front elbow-down, then back elbow-up
        assert table.get_row_at(table.cursor_row)[1].strip() == "back elbow-up"
        counts = str(app.query_one("#ik-counts").render())
        assert counts.startswith("back elbow-up: encoders ")
        assert "  ".join(f"{m}={n}" for m, n in expected.items()) in counts
        await set_fields(pilot, app, {"#ik-roll": "0.0"})  # a recompute keeps the chosen row
        assert table.get_row_at(table.cursor_row)[1].strip() == "back elbow-up"
        await pilot.click("#ik-move")
        await wait_for(pilot, lambda: all(app.robot.latest.status.counts[m] == n for m, n in expected.items()),
                       what="arm at the back elbow-up counts")
        assert "back elbow-up" in str(app.query_one("#ik-error").render())
        moves = len(sent_moves(app))

        # A click chooses a row too; one beyond the limits says so, and Move sends nothing.
        await set_fields(pilot, app, {"#ik-x": "35", "#ik-y": "15", "#ik-z": "8"})
        await pilot.click(table, offset=(5, 4))  # the header, then rows 0..3: back elbow-down
        assert table.cursor_row == 3
        assert "back elbow-down is outside the joint limits" in str(app.query_one("#ik-error").render())
        await pilot.click("#ik-move")
        await pilot.pause(0.2)
        assert "not sent" in str(app.query_one("#ik-error").render())
        assert len(sent_moves(app)) == moves


async def test_a_burst_of_keys_or_a_paste_lands_in_the_right_fk_fields_and_stale_messages_clear(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await _kinematics(pilot, app, wait_for)
        for i in range(1, 4):
            app.query_one(f"#fk-t{i}", Input).value = ""
        app.query_one("#fk-t1", Input).focus()
        await pilot.pause()
        # As a terminal delivers a paste or typed-ahead keys: all at once, no wait in between
        # (Pilot.press waits for the app to be idle after each key, which hides the race).
        for char in "10\t20\t30":
            app.post_message(events.Key("tab" if char == "\t" else char, char))
        await pilot.pause(0.3)
        values = [app.query_one(f"#fk-t{i}", Input).value for i in range(1, 4)]
        assert values == ["10", "20", "30"]

        # A paste of several numbers fills the fields from the focused one on.
        first = app.query_one("#fk-t2", Input)
        first.focus()
        await pilot.pause()
        first.post_message(events.Paste("45\t-30, 60 5\n"))
        await pilot.pause()
        values = [app.query_one(f"#fk-t{i}", Input).value for i in range(1, 6)]
        assert values == ["10", "45", "-30", "60", "5"]
        assert app.query_one("#fk-t5", Input).has_focus
        assert str(app.query_one("#fk-error").render()) == ""

        # A message under the report fields clears when a field is fixed.
        await pilot.click("#fk-add")
        error = app.query_one("#fk-report-error")
        assert "r_x" in str(error.render())
        await set_fields(pilot, app, {"#fk-rx": "30"})
        assert str(error.render()) == ""
        await pilot.click("#fk-export")
        assert "nothing to export" in str(error.render())
        await set_fields(pilot, app, {"#fk-csv-path": "other.csv"})
        assert str(error.render()) == ""


def test_the_pendant_hint_says_h_opens_and_n_closes():
    text = KeyHints().render()
    assert "open h / close n" in text
    assert "grip h/n" not in text
