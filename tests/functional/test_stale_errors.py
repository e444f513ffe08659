"""Issue 15, round 3: an error under a field goes once the field is fixed (the Hanoi blocks
and bases file, the Vision noise threshold, the world and lens wizards' fields)."""

from textual.widgets import Input

from tests.functional.test_hanoi_pane import open_pane


def shown(app_or_screen, selector: str) -> str:
    return str(app_or_screen.query_one(selector).render())


async def test_the_hanoi_fields_errors_go_once_fixed(make_test_app, wait_for, tmp_path):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        blocks = app.query_one("#hanoi-blocks", Input)
        blocks.value = "x"
        await pilot.pause(0.05)
        assert "'x' is not a whole number" in shown(app, "#hanoi-message")
        blocks.value = "3"
        await pilot.pause(0.05)
        assert shown(app, "#hanoi-message") == ""
        path = app.query_one("#hanoi-bases-path", Input)
        path.value = str(tmp_path / "missing.toml")
        pane.load()
        assert "unchanged" in shown(app, "#hanoi-message")
        path.value = str(tmp_path / "bases.toml")  # edited: the error was about the old name
        await pilot.pause(0.05)
        assert shown(app, "#hanoi-message") == ""
        blocks.value = "0"  # a preview's error is not the path's: editing the path keeps it
        await pilot.pause(0.05)
        path.value = "other.toml"
        await pilot.pause(0.05)
        assert "blocks" in shown(app, "#hanoi-message")


async def test_the_vision_noise_fields_error_goes_once_fixed(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.action_show_pane("vision")
        await pilot.pause(0.05)
        camera_off = shown(app, "#vision-problem")
        assert "camera is off" in camera_off
        field = app.query_one("#vision-min-area", Input)
        field.focus()
        for value, fixed in (("-3", "250"), ("many", "auto")):
            field.value = value
            await pilot.press("enter")
            assert "is not a pixel count" in shown(app, "#vision-problem")
            field.value = fixed[:-1] if fixed == "250" else "au"  # typing on: not yet valid ("au")
            await pilot.pause(0.05)
            if fixed == "auto":
                assert "is not a pixel count" in shown(app, "#vision-problem")
            field.value = fixed
            await pilot.pause(0.05)
            assert shown(app, "#vision-problem") == camera_off  # the camera's problem again
        field.value = "-3"
        await pilot.press("enter")
        app.query_one("#vision-pane").apply_min_area(None)  # the auto key: the field is "auto" again
        await pilot.pause(0.05)
        assert shown(app, "#vision-problem") == camera_off


async def test_the_wizards_field_errors_go_once_fixed(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        await pilot.press("ctrl+l")
        await wait_for(pilot, lambda: bool(app.screen.query("#fit-x")), what="the world wizard")
        wizard = app.screen
        wizard.show_step(5)
        before = shown(wizard, "#fit-result")
        wizard.query_one("#fit-x", Input).value = "abc"
        wizard.query_one("#fit-y", Input).value = "10"
        wizard.action_add_point()
        assert "x_w" in shown(wizard, "#fit-result")
        wizard.query_one("#fit-x", Input).value = "30"
        await pilot.pause(0.05)
        assert shown(wizard, "#fit-result") == before
        await pilot.press("escape")
        await wait_for(pilot, lambda: app.screen is not wizard, what="wizard closed")
        await pilot.press("ctrl+b")
        await wait_for(pilot, lambda: bool(app.screen.query("#lens-square")), what="the lens wizard")
        wizard = app.screen
        square = wizard.query_one("#lens-square", Input)
        square.focus()
        square.value = "abc"
        await pilot.press("enter")
        assert "the board stays" in shown(wizard, "#lens-board-status")
        square.value = "-"
        await pilot.pause(0.05)
        assert "the board stays" in shown(wizard, "#lens-board-status")  # still no board
        square.value = "25"
        await pilot.pause(0.05)
        assert "enter applies a change" in shown(wizard, "#lens-board-status")
