"""The Pendant pane on the simulator: jogging, learn mode, play, e-stop, stalls."""

from textual import events

from app import keymap
from app.panes.pendant import PendantPane
from rhino.model.encoders import angles_to_counts
from tests.pilot_waits import tap


def counts(app):
    return app.robot.latest.status.counts if app.robot.latest else None


async def test_each_motor_jogs_10_counts_a_press_and_1_in_slow_mode(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        for motor, (plus, minus) in keymap.JOG_KEYS.items():
            before = counts(app)[motor]
            await pilot.press(plus)
            await wait_for(pilot, lambda m=motor, b=before: counts(app)[m] == b + 10, what=f"{motor} +10")
            await tap(pilot, minus, minus)
            await wait_for(pilot, lambda m=motor, b=before: counts(app)[m] == b - 10, what=f"{motor} -10")
        await pilot.press(keymap.SLOW_KEY)
        assert app.query_one(PendantPane).slow
        before = counts(app)["F"]
        await tap(pilot, "a", "a", "a")
        await wait_for(pilot, lambda: counts(app)["F"] == before + 3, what="slow jog")
        # The readout shows it.
        table = app.query_one("#motor-table")
        await wait_for(pilot, lambda: table.get_cell("F", "counts") == str(before + 3), what="the readout")


async def test_learn_three_steps_and_play_them(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("l")  # learn mode
        # Enter stores nothing while the arm moves: wait for it to be still, as a student would.
        await tap(pilot, "a", "a", "a")  # F +30
        await wait_for(pilot, lambda: counts(app)["F"] == 30 and app.robot.latest.busy is None)
        await pilot.press("enter")
        await tap(pilot, "x", "x")  # E -20
        await wait_for(pilot, lambda: counts(app)["E"] == -20 and app.robot.latest.busy is None)
        await pilot.press("enter")
        await pilot.press("d")  # D +10
        await wait_for(pilot, lambda: counts(app)["D"] == 10 and app.robot.latest.busy is None)
        await pilot.press("enter")
        assert [s.describe() for s in app.programs.program.steps] == [
            "move B=0 C=0 D=0 E=0 F=30",
            "move B=0 C=0 D=0 E=-20 F=30",
            "move B=0 C=0 D=10 E=-20 F=30",
        ]
        assert app.query_one("#program-list").row_count == 3
        # Go elsewhere, then play: the simulator ends at the last step's counts.
        await pilot.press("S")
        await wait_for(pilot, lambda: counts(app)["D"] == 0 and counts(app)["F"] == 0, what="soft home")
        await pilot.press("enter")  # "Go Soft Home, ENTER": soft home is a step of its own
        assert len(app.programs.program.steps) == 4 and app.programs.program.steps[-1].kind == "soft_home"
        await pilot.press("l")  # learn off
        app.main_screen.edit_program("delete", 3)
        await pilot.press("p")
        await wait_for(pilot, lambda: app.programs.player_state is not None and app.programs.player_state.state == "done",
                       what="program done")
        truth = app.robot.controller.simulator.ground_truth()
        assert truth.encoder_counts["F"] == 30
        assert truth.encoder_counts["E"] == -20
        assert truth.encoder_counts["D"] == 10
        assert "done" in str(app.query_one("#program-status").render())


async def test_estop_during_play_halts_every_motor(make_test_app, wait_for, world_hold):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        from rhino.tasks.program import Program, Step

        sim = app.robot.controller.simulator
        app.programs.program = Program("long", (Step.move({"F": 600}), Step.move({"F": 0})))
        # The world held mid-move (motor F truly past 200 counts, as the simulator last
        # advanced it): on the fast clock the whole program would otherwise be over before any
        # key could land.
        world = world_hold(app)
        motor_f = sim.rhino.motors["F"]
        world.hold_when(lambda: motor_f.true >= 200)
        await pilot.press("p")
        await world.arrived(pilot, "the arm mid-move")
        held = sim.ground_truth().true_counts
        await pilot.pause(0.3)  # the UI runs on; the world stands still
        assert sim.ground_truth().true_counts == held and 200 <= held["F"] < 600
        assert app.programs.player_state.state == "running"
        await pilot.press("ctrl+e")  # the e-stop is not held back by the hold (the UI's thread)
        world.release()
        await wait_for(pilot, lambda: app.programs.player_state.state == "stopped", what="player stopped")
        await wait_for(pilot, lambda: app.robot.latest.busy is None, what="the move's end")
        first = sim.ground_truth().true_counts["F"]
        await pilot.pause(0.3)
        assert sim.ground_truth().true_counts["F"] == first  # nothing moves any more
        assert 0 < first < 600
        assert app.query_one("#estop-banner").display
        # Actions are refused until the e-stop is cleared, and the refusal says so (once).
        await pilot.press("a", "a", "a")
        await pilot.pause(0.3)
        assert sim.ground_truth().true_counts["F"] == first
        refusals = [n for n in app._notifications if n.title == "E-stop is on"]
        assert len(refusals) == 1 and "clear it first" in refusals[0].message
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: not app.query_one("#estop-banner").display, what="banner gone")


async def test_a_stall_shows_a_notification_and_the_app_keeps_running(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        cfg = app.config
        app.robot.service.move_to(angles_to_counts(cfg, [0, 40, -110, 70, 0]))
        app.robot.service.move_to(angles_to_counts(cfg, [0, 10, -110, 100, 0]))  # into the table
        await wait_for(pilot, lambda: any("slipped" in n.message for n in app._notifications), what="slip notice")
        assert app.is_running
        # Issue 26: the notice says which motor, where, and what follows (it said "stalled ... Go Hard Home").
        assert any(n.title == "Motor slipped" and n.severity == "error" and "slipped against an obstacle" in n.message
                   and "hard home (H) to re-zero" in n.message for n in app._notifications)
        log_text = "\n".join(app.activity.lines)
        assert "slipped against an obstacle" in log_text
        assert "slipped against an obstacle" in app.query_one(PendantPane).slip_text
        # Still usable: a jog works.
        before = counts(app)["F"]
        await pilot.press("a")
        await wait_for(pilot, lambda: counts(app)["F"] == before + 10)
        truth = app.robot.controller.simulator.ground_truth()
        assert truth.collisions


async def test_cartesian_jog_moves_the_tool_and_reports_reach_errors(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        x0, y0, z0 = app.robot.latest.pose.position_world_cm
        await pilot.press("right")
        await wait_for(pilot, lambda: app.robot.latest.pose.position_world_cm[0] > x0 + 0.5, what="x +1 cm")
        x1, y1, z1 = app.robot.latest.pose.position_world_cm
        assert abs(x1 - (x0 + 1.0)) < 0.2 and abs(z1 - z0) < 0.2  # counts quantize the pose
        for _ in range(40):
            await pilot.press("pageup")
        await wait_for(pilot, lambda: "beyond reach" in str(app.query_one("#cartesian-message").render()),
                       what="reach error")


async def test_program_list_editing_keys(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("l")
        for key, motor in (("a", "F"), ("s", "E"), ("d", "D")):
            await pilot.press(key)
            await wait_for(pilot, lambda m=motor: counts(app)[m] == 10 and app.robot.latest.busy is None)
            await pilot.press("enter")
        await wait_for(pilot, lambda: len(app.programs.program.steps) == 3)
        first, second, third = app.programs.program.steps
        app.query_one("#program-list").focus()
        await pilot.press("down")  # select step 2
        await pilot.press("ctrl+up")  # move it up
        assert app.programs.program.steps == (second, first, third)
        await pilot.press("delete")
        assert len(app.programs.program.steps) == 2
        await pilot.press("g")  # jog B: the current counts change
        await wait_for(pilot, lambda: app.robot.latest.status.counts["B"] == 10)
        await pilot.press("r")  # re-teach the selected step with the current counts
        assert dict(app.programs.program.steps[app.query_one("#program-list").cursor_row].counts)["B"] == 10
        await pilot.press("i")  # insert the current counts before it
        assert len(app.programs.program.steps) == 3


async def test_pause_resume_and_single_step(make_test_app, wait_for):
    from rhino.tasks.program import Program, Step

    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        app.programs.program = Program("three", (Step.move({"F": 10}), Step.move({"F": 20}), Step.move({"F": 30})))
        await pilot.press("full_stop")  # one step, then pause
        await wait_for(pilot, lambda: app.programs.player_state is not None and app.programs.player_state.state == "paused")
        assert app.robot.latest.status.counts["F"] == 10 and app.programs.player_state.index == 1
        await pilot.press("full_stop")
        await wait_for(pilot, lambda: app.programs.player_state.index == 2 and app.programs.player_state.state == "paused")
        await pilot.press("space")  # resume to the end
        await wait_for(pilot, lambda: app.programs.player_state.state == "done")
        assert app.robot.latest.status.counts["F"] == 30
        assert app.query_one("#program-progress").progress == 3


async def test_a_lost_port_is_reported_once_and_the_app_keeps_running(make_test_app, wait_for):
    app = make_test_app(poll_s=0.05)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        app.robot.controller.simulator.disconnect()
        await wait_for(pilot, lambda: any(n.title == "Controller lost" for n in app._notifications), what="lost port")
        await pilot.pause(0.5)  # polls go on failing: one notice, not one per poll
        assert sum(1 for n in app._notifications if n.title == "Controller lost") == 1
        assert app.is_running


async def test_the_true_pose_is_drawn_when_it_differs_after_a_collision(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        assert app.query_one("#side-view").scene.true_angles_deg is None
        cfg = app.config
        app.robot.service.move_to(angles_to_counts(cfg, [0, 40, -110, 70, 0]))
        app.robot.service.move_to(angles_to_counts(cfg, [0, 10, -110, 100, 0]))  # into the table
        await wait_for(pilot, lambda: app.robot.latest.truth.collisions and app.robot.latest.busy is None)
        await pilot.press("S")  # soft home keeps the offset (lab 1, step 7)
        await wait_for(pilot, lambda: app.robot.latest.busy is None and app.robot.latest.status.counts["E"] == 0)
        await pilot.pause(0.1)
        assert app.query_one("#side-view").scene.true_angles_deg is not None


async def test_after_a_lost_port_reconnect_brings_the_robot_back(make_test_app, wait_for):
    app = make_test_app(poll_s=0.05)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        sim = app.robot.controller.simulator
        sim.disconnect()
        await wait_for(pilot, lambda: any(n.title == "Controller lost" for n in app._notifications))
        sim.reconnect()
        app.robot.service.reconnect()
        await wait_for(pilot, lambda: any("reconnect: done" in line for line in app.activity.lines), what="reconnected")
        await pilot.press("a")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 10, what="jog after reconnect")


async def test_pause_while_playing_does_not_crash(make_test_app, wait_for, world_hold):
    """Pause from the UI thread calls the player's callback on the UI thread itself."""
    from rhino.tasks.program import Program, Step

    app = make_test_app(poll_s=0.05)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        app.programs.program = Program("slow", tuple(Step.move({"F": 200 * (i % 2)}) for i in range(1, 9)))
        world = world_hold(app)
        # Held in step 2, so the pause lands before step 3 however fast the machine runs the arm.
        motor_f = app.robot.controller.simulator.rhino.motors["F"]
        world.hold_when(lambda: app.programs.player is not None and app.programs.player.progress.index == 1
                        and motor_f.moving and motor_f.target == 0)
        await pilot.press("p")
        await world.arrived(pilot, "step 2 running")
        # Posted as a terminal delivers it.
        app.post_message(events.Key("space", " "))
        await wait_for(pilot, lambda: app.programs.player.pause_pending, what="the pause taken")
        world.release()
        await wait_for(pilot, lambda: app.programs.player_state.state == "paused", what="paused")
        assert app.programs.player_state.index == 2  # after step 2, before step 3
        assert app.is_running
        app.post_message(events.Key("escape", None))
        await wait_for(pilot, lambda: app.programs.player_state.state == "stopped", what="stopped")
