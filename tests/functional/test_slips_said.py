"""Issue 26: jogging into the tower while teaching is not silent. The slip is said at once
(which motor, where, what follows), stays on the pendant until a hard home or `K`, and a
program whose grip closes on nothing shows the failed step in the pane and the Log."""

from app import keymap
from app.panes.pendant import PendantPane, ProgramStatus
from rhino.model.arm import Arm
from rhino.tasks.pick_place import PickPlaceRequest, targets_for
from rhino.tasks.program import Program, Step

TOWER = (41.0, -4.0)  # the default scene's Hanoi tower, three blocks (top at 11.4 cm)
HINT = "the counts no longer match the arm; hard home (H) to re-zero"


def _idle(app) -> bool:
    service, latest = app.robot.service, app.robot.latest
    return (service._queue.empty() and service._busy is None and latest is not None
            and latest.busy is None and not latest.status.moving)


async def _over_the_tower_then_down(app, pilot, wait_for) -> PendantPane:
    """Learn mode on, the tool over the tower, then pagedown until a slip is shown."""
    await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
    above = targets_for(app.config, PickPlaceRequest("pick", *TOWER, 0.0, 0.0, 3), arm=Arm(app.config)).above
    app.robot.service.move_to(above)
    await wait_for(pilot, lambda: _idle(app) and all(app.robot.latest.status.counts[m] == c
                                                     for m, c in above.items()), what="over the tower")
    pendant = app.query_one(PendantPane)
    await pilot.press(keymap.LEARN_KEY)
    assert pendant.learning and not pendant.slip_text
    for _ in range(20):  # 1 cm a press from 19.2 cm; the tower's top is at 11.4
        await pilot.press("pagedown")
        await wait_for(pilot, lambda: _idle(app) or pendant.slip_text, what="the press's move to end")
        if pendant.slip_text:
            break
    truth = app.robot.controller.simulator.ground_truth()
    assert truth.collisions, "the jogs were meant to push into the tower"
    return pendant


async def test_a_jog_into_the_tower_says_the_slip_and_it_stays_until_hard_home(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        pendant = await _over_the_tower_then_down(app, pilot, wait_for)
        warning = pendant.slip_text
        assert "slipped against an obstacle" in warning and HINT in warning, warning
        assert any(n.title == "Motor slipped" and HINT in n.message for n in app._notifications)
        assert any("slipped against an obstacle" in line for line in app.activity.lines)
        # Other keys do not clear it: a jog up, soft home's absence, a learn toggle.
        await pilot.press("pageup")
        await wait_for(pilot, lambda: _idle(app), what="the jog up")
        await pilot.press(keymap.LEARN_KEY)
        assert pendant.slip_text == warning and app.query_one("#slip-warning").display
        await pilot.press(keymap.HARD_HOME_KEY)
        await wait_for(pilot, lambda: not pendant.slip_text, what="the hard home to clear the warning")
        assert not app.query_one("#slip-warning").display
        assert any("hard home re-zeroed the counts" in line for line in app.activity.lines)


async def test_the_slip_warning_can_be_acknowledged_and_the_help_says_the_key(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        pendant = await _over_the_tower_then_down(app, pilot, wait_for)
        assert pendant.slip_text
        await pilot.press(keymap.SLIP_ACK_KEY)
        assert not pendant.slip_text
        assert any("slip acknowledged" in line and "hard home (H)" in line for line in app.activity.lines)
        assert f"`{keymap.SLIP_ACK_KEY}` (shift+k) | acknowledge a slip" in keymap.KEYMAP_MARKDOWN


async def test_a_program_grip_on_nothing_shows_the_failed_step_in_the_pane_and_the_log(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.programs.program = Program("grip nothing", (Step.move({"F": 30}), Step.grip(), Step.move({"F": 60})))
        app.main_screen.show_program()
        await pilot.press(keymap.PLAY_KEY)
        await wait_for(pilot, lambda: app.programs.player_state is not None
                       and app.programs.player_state.state == "failed", what="the play to fail")
        failed = "step 2 of 3 (close gripper) failed at grip: the grip closed on nothing"
        assert app.programs.player_state.message.startswith(failed)
        assert failed in str(app.query_one(ProgramStatus).content)
        assert any(failed in line for line in app.activity.lines)
        assert app.robot.latest.status.counts["F"] == 30  # step 3 never ran


async def test_the_palettes_choice_lets_a_play_go_on_after_a_missed_grip_and_the_log_says_so(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.toggle_go_on_after_missed_grip()
        assert app.programs.go_on_after_missed_grip
        assert any("the play goes on" in line for line in app.activity.lines)
        app.programs.program = Program("grip nothing", (Step.grip(), Step.move({"F": 60})))
        app.main_screen.show_program()
        await pilot.press(keymap.PLAY_KEY)
        await wait_for(pilot, lambda: app.programs.player_state is not None
                       and app.programs.player_state.state == "done", what="the play to end")
        failed = "step 1 of 2 (close gripper) failed: the grip closed on nothing"
        await wait_for(pilot, lambda: any(failed in line and "going on, as chosen" in line
                                          for line in app.activity.lines), what="the Log's note")
        assert "1 grip closed on nothing" in app.programs.player_state.message
        assert app.robot.latest.status.counts["F"] == 60
