"""The Pendant pane on the simulator: jogging, learn mode, play, e-stop, stalls."""

from app import keymap
from app.panes.pendant import PendantPane
from rhino.encoders import angles_to_counts


def counts(app):
    return app.latest.status.counts if app.latest else None


async def test_each_motor_jogs_10_counts_a_press_and_1_in_slow_mode(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None, what="first snapshot")
        for motor, (plus, minus) in keymap.JOG_KEYS.items():
            before = counts(app)[motor]
            await pilot.press(plus)
            await wait_for(pilot, lambda m=motor, b=before: counts(app)[m] == b + 10, what=f"{motor} +10")
            await pilot.press(minus, minus)
            await wait_for(pilot, lambda m=motor, b=before: counts(app)[m] == b - 10, what=f"{motor} -10")
        await pilot.press(keymap.SLOW_KEY)
        assert app.query_one(PendantPane).slow
        before = counts(app)["F"]
        await pilot.press("a", "a", "a")
        await wait_for(pilot, lambda: counts(app)["F"] == before + 3, what="slow jog")
        # The readout shows it.
        table = app.query_one("#motor-table")
        assert table.get_cell("F", "counts") == str(before + 3)


async def test_learn_three_steps_and_play_them(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None)
        await pilot.press("l")  # learn mode
        await pilot.press("a", "a", "a")  # F +30
        await wait_for(pilot, lambda: counts(app)["F"] == 30)
        await pilot.press("enter")
        await pilot.press("x", "x")  # E -20
        await wait_for(pilot, lambda: counts(app)["E"] == -20)
        await pilot.press("enter")
        await pilot.press("d")  # D +10
        await wait_for(pilot, lambda: counts(app)["D"] == 10)
        await pilot.press("enter")
        assert [s.describe() for s in app.program.steps] == [
            "move B=0 C=0 D=0 E=0 F=30",
            "move B=0 C=0 D=0 E=-20 F=30",
            "move B=0 C=0 D=10 E=-20 F=30",
        ]
        assert app.query_one("#program-list").row_count == 3
        # Go elsewhere, then play: the simulator ends at the last step's counts.
        await pilot.press("S")
        await wait_for(pilot, lambda: counts(app)["D"] == 0 and counts(app)["F"] == 0, what="soft home")
        assert len(app.program.steps) == 4  # soft home in learn mode is a step too
        await pilot.press("l")  # learn off
        app.edit_program("delete", 3)
        await pilot.press("p")
        await wait_for(pilot, lambda: app.player_state is not None and app.player_state.state == "done",
                       what="program done")
        truth = app.controller.simulator.ground_truth()
        assert truth.encoder_counts["F"] == 30
        assert truth.encoder_counts["E"] == -20
        assert truth.encoder_counts["D"] == 10
        assert "done" in str(app.query_one("#program-status").render())


async def test_estop_during_play_halts_every_motor(make_test_app, wait_for):
    app = make_test_app(sim_clock="real", poll_s=0.05)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None)
        from rhino.program import Program, Step

        app.program = Program("long", (Step.move({"F": 400}), Step.move({"F": 0})))
        await pilot.press("p")
        await wait_for(pilot, lambda: app.player_state is not None and app.player_state.state == "running")
        await pilot.pause(0.4)
        await pilot.press("ctrl+e")
        await wait_for(pilot, lambda: app.player_state.state == "stopped", what="player stopped")
        sim = app.controller.simulator
        await pilot.pause(0.3)
        first = sim.ground_truth().true_counts["F"]
        await pilot.pause(0.3)
        assert sim.ground_truth().true_counts["F"] == first  # nothing moves any more
        assert 0 < first < 400
        assert app.query_one("#estop-banner").display
        # Actions are refused until the e-stop is cleared.
        await pilot.press("a")
        await pilot.pause(0.3)
        assert sim.ground_truth().true_counts["F"] == first
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: not app.query_one("#estop-banner").display, what="banner gone")


async def test_a_stall_shows_a_notification_and_the_app_keeps_running(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None)
        cfg = app.config
        app.service.move_to(angles_to_counts(cfg, [0, 40, -110, 70, 0]))
        app.service.move_to(angles_to_counts(cfg, [0, 10, -110, 100, 0]))  # into the table
        await wait_for(pilot, lambda: any("stalled" in n.message for n in app._notifications), what="stall notice")
        assert app.is_running
        assert any(n.title == "MotorStalled" and n.severity == "error" for n in app._notifications)
        log_text = "\n".join(app.log_lines)
        assert "stalled" in log_text
        # Still usable: a jog works.
        before = counts(app)["F"]
        await pilot.press("a")
        await wait_for(pilot, lambda: counts(app)["F"] == before + 10)
        truth = app.controller.simulator.ground_truth()
        assert truth.collisions


async def test_cartesian_jog_moves_the_tool_and_reports_reach_errors(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None)
        x0, y0, z0 = app.latest.pose.position_world_cm
        await pilot.press("right")
        await wait_for(pilot, lambda: app.latest.pose.position_world_cm[0] > x0 + 0.5, what="x +1 cm")
        x1, y1, z1 = app.latest.pose.position_world_cm
        assert abs(x1 - (x0 + 1.0)) < 0.2 and abs(z1 - z0) < 0.2  # counts quantize the pose
        for _ in range(40):
            await pilot.press("pageup")
        await wait_for(pilot, lambda: "beyond reach" in str(app.query_one("#cartesian-message").render()),
                       what="reach error")
