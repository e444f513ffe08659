"""Issue 15: Hanoi after Stop is no dead end: the refusal is whole (80 columns) and logged,
the simulated scene can be reset, and a run starts from the towers as they stand."""

from textual.geometry import Region

from rhino.tasks.hanoi_bases import resolve_positions
from tests.functional.test_hanoi_pane import open_pane


def shown_text(widget) -> str:
    """What the widget draws, its lines joined (a cut-off line would lose words)."""
    strips = widget.render_lines(Region(0, 0, widget.size.width, widget.size.height))
    return " ".join(" ".join(strip.text.split()) for strip in strips).strip()




def stopped_run(app, pane, when, blocks=3):
    """A run of `blocks` blocks 1 -> 3, paused (on the runner's thread: deterministic) once `when(state)`
    holds, then stopped, as a student's Stop leaves it."""
    def on_state(state):
        if when(state):
            app.robot.hanoi.pause()

    runner = app.robot.start_hanoi(resolve_positions(pane.bases, app.config, blocks), blocks, 1, 3, on_state)
    runner.start()
    return runner


async def test_stopped_holding_a_block_explains_then_reset_scene_restacks(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(80, 30)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        runner = stopped_run(app, pane, lambda s: s.phase == "grip")  # paused before the lift
        await wait_for(pilot, lambda: runner.state.state == "paused", timeout_s=20, what="paused")
        app.robot.hanoi_control("stop")
        await wait_for(pilot, lambda: pane.held_block == 1, what="block 1 held")
        pane.run()
        await pilot.pause(0.05)
        message = app.query_one("#hanoi-message")
        text = str(message.render())
        assert "block 1 is held by the gripper" in text and "Reset scene" in text
        assert len(text) > message.size.width  # wrapped at 80 columns ...
        assert shown_text(message) == " ".join(text.split())  # ... and every word shown
        assert any("block 1 is held by the gripper" in line for line in app.activity.lines)
        assert runner is app.robot.hanoi  # no new run
        pane.reset_scene()
        await wait_for(pilot, lambda: pane.sim_towers == ((3, 2, 1), (), ()) and pane.held_block is None,
                       what="the tower restacked")
        assert "scene reset: 3 blocks at base 1" in str(message.render())
        full_cm = app.config.sim.gripper_max_opening_cm  # the fingers open again, as at start-up
        await wait_for(pilot, lambda: abs(app.robot.latest.truth.gripper_opening_cm - full_cm) < 1e-6,
                       what="the gripper open")
        assert any("scene reset" in line for line in app.activity.lines)
        controller, app.robot.controller = app.robot.controller, None  # as on a real robot: no simulator
        try:
            assert "simulator only" in app.robot.reset_scene(1, 3)
        finally:
            app.robot.controller = controller


async def test_a_run_starts_from_the_towers_as_they_stand(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        assert app.robot.reset_scene(1, 2) == ""  # two blocks: a short run
        runner = stopped_run(app, pane, lambda s: s.moves_done == 1 and s.phase == "approach", blocks=2)
        await wait_for(pilot, lambda: runner.state.state == "paused", timeout_s=20, what="paused after move 1")
        app.robot.hanoi_control("stop")
        await wait_for(pilot, lambda: pane.sim_towers == ((2,), (1,), ()), what="block 1 on base 2")
        pane.run()
        await wait_for(pilot, lambda: pane.run_state is not None and pane.run_state.finished,
                       timeout_s=30, what="the run from the towers as they stand")
        assert pane.run_state.state == "done", pane.run_state.message
        assert pane.run_state.total == 2  # the 2 moves left, not 3 from a fresh tower
        await wait_for(pilot, lambda: pane.sim_towers == ((), (), (2, 1)), what="the tower at base 3")
        assert any("from the towers as they stand" in line for line in app.activity.lines)
