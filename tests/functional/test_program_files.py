"""Issue 15: program files: the load dialog lists and completes names (`lab1` finds lab1.toml),
quitting with unsaved steps offers "save and quit" and counts only the unsaved steps, enter
twice in one pose stores no duplicate (and says so), enter after a hard home says what it stored."""

from textual.widgets import Input, Label

from app.commands import _actions
from app.screens.confirm import ConfirmScreen
from app.screens.prompt import PromptScreen
from rhino.tasks.program import Program, Step, load_program, save_program


def palette(app, name):
    return next(callback for n, _, callback in _actions(app.main_screen) if n == name)


def lab1(path):
    steps = tuple(Step.move({"B": 0, "C": 0, "D": 0, "E": 0, "F": n}) for n in (10, 20, 30))
    save_program(Program("lab1", steps), path)


async def test_load_lists_and_completes_names_and_quit_saves_only_what_is_new(
        make_test_app, wait_for, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    lab1(tmp_path / "lab1.toml")
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        palette(app, "Load a program")()
        await pilot.pause(0.05)
        assert isinstance(app.screen, PromptScreen)
        assert "lab1.toml" in str(app.screen.query_one("#prompt-files", Label).render())
        field = app.screen.query_one("#prompt-0", Input)
        field.value = ""
        await pilot.press("l", "a")
        await wait_for(pilot, lambda: field._suggestion == "lab1.toml", what="the completion")
        await pilot.press("tab")
        assert field.value == "lab1.toml"
        field.value = "lab1"  # the name alone finds the file too
        await pilot.press("enter")
        await wait_for(pilot, lambda: len(app.programs.program.steps) == 3, what="lab1 loaded")
        # One new step on a program of three: one unsaved step, not four.
        await pilot.press("l", "g")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["B"] == 10 and not app.robot.moving,
                       what="B jogged")
        await pilot.press("enter")
        assert len(app.programs.program.steps) == 4
        await app.action_quit()
        await pilot.pause(0.05)
        assert isinstance(app.screen, ConfirmScreen)
        assert "1 unsaved step" in app.screen.question
        assert app.screen.query_one("#confirm-save").label.plain.startswith("Save and quit")
        await pilot.press("s")  # save and quit
        await pilot.pause(0.1)
    assert len(load_program(tmp_path / "lab1.toml").steps) == 4
    assert app.return_code is not None or not app.is_running  # it quit


async def test_enter_twice_stores_no_duplicate_and_after_a_hard_home_says_what_it_stored(
        make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        await pilot.press("l", "a")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 10 and not app.robot.moving,
                       what="F jogged")
        await pilot.press("enter", "enter")
        assert len(app.programs.program.steps) == 1
        assert any("step 2 would be the same pose as step 1: not stored" in line for line in app.activity.lines)
        await pilot.press("H")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 0 and not app.robot.moving,
                       timeout_s=20, what="hard home")
        await pilot.press("enter")
        assert len(app.programs.program.steps) == 2
        assert any("stored step 2: move B=0 C=0 D=0 E=0 F=0 (the hard home's zeroed counts" in line
                   for line in app.activity.lines)
