"""Issue 15: `?` opens help from a pane's field (never typed there; typed in a dialog's field),
every pane's footer offers help, the help has a Hanoi section, the palette reaches every action."""

from textual.widgets import Input

from app.commands import _actions
from app.keymap import KEYMAP_MARKDOWN
from app.panes.registry import PANES
from app.screens.help import HelpScreen
from app.screens.prompt import PromptScreen


async def test_question_mark_is_help_in_every_pane_and_text_in_a_dialog(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        screen = app.main_screen
        for spec in PANES:
            screen.action_show_pane(spec.pane_id)
            await pilot.pause(0.05)
            footer_keys = {key for key, b in app.screen.active_bindings.items() if b.binding.show}
            assert "question_mark" in footer_keys, f"no Help in the {spec.title} footer"
        # Every field of a pane leaves `?` to help.
        for field in screen.query(Input):
            assert not field.check_consume_key("question_mark", "?"), field.id
        screen.action_show_pane("kinematics")
        await pilot.pause(0.05)
        field = app.focused
        before = field.value
        await pilot.press("question_mark")
        assert isinstance(app.screen, HelpScreen) and field.value == before
        assert "## Tower of Hanoi" in KEYMAP_MARKDOWN and "Reset scene" in KEYMAP_MARKDOWN
        await pilot.press("question_mark")  # closes it again
        assert not isinstance(app.screen, HelpScreen)
        app.push_screen(PromptScreen("Connect", [("port URL", "rhinosim://")]))
        await pilot.pause(0.05)
        await pilot.press("end", "question_mark")
        assert app.screen.query_one("#prompt-0", Input).value == "rhinosim://?"


async def test_the_palette_reaches_panes_hanoi_move_and_vision_toggles(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        names = {name: callback for name, _, callback in _actions(app.main_screen)}
        for spec in PANES:
            assert f"Show the {spec.title} pane" in names
        for name in ("Hanoi: run", "Hanoi: stop", "Hanoi: reset the scene (simulator)", "Kinematics: FK Move",
                     "Kinematics: IK Move", "Vision: ROI", "Vision: Colour mode", "Vision: Undistort",
                     "Export the replay window", "Pendant: Learn"):
            assert name in names, name
        names["Show the Hanoi pane"]()
        await pilot.pause(0.05)
        assert app.query_one("#panes").active == "hanoi"
        vision = app.query_one("#vision-pane")
        roi = vision.roi_on
        await names["Vision: ROI"]()
        assert app.query_one("#panes").active == "vision"
        assert vision.roi_on != roi
        names["Hanoi: reset the scene (simulator)"]()
        await wait_for(pilot, lambda: any("scene reset" in line for line in app.activity.lines), what="reset")


async def test_question_mark_is_help_in_the_calibration_wizards_fields(make_test_app, wait_for):
    """The wizards' fields (numbers: board size, cm) are `Field`s: `?` opens help, types nothing."""
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        for key, field_id in (("ctrl+l", "#beta-distance"), ("ctrl+b", "#lens-square")):
            await pilot.press(key)
            await wait_for(pilot, lambda fid=field_id: bool(app.screen.query(fid)), what=f"{key} wizard")
            wizard = app.screen
            for field in wizard.query(Input):
                assert not field.check_consume_key("question_mark", "?"), field.id
            field = wizard.query_one(field_id, Input)
            if field_id == "#beta-distance":
                wizard.show_step(1)  # the step with the ruler's distance
                await pilot.pause(0.05)
            field.focus()
            await pilot.pause(0.05)
            before = field.value
            await pilot.press("question_mark")
            assert isinstance(app.screen, HelpScreen) and field.value == before, field_id
            await pilot.press("question_mark")
            assert app.screen is wizard
            await pilot.press("escape")
            await wait_for(pilot, lambda w=wizard: app.screen is not w, what="wizard closed")
