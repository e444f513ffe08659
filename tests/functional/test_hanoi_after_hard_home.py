"""Issue 26's reproduction, pinned: a fresh app, `H` (hard home), then the Hanoi run.

It failed at move 5 ("the grip closed on nothing: no block is held"): the gripper's hard
home left motor A's true 0 a count off the host's, and the Mark III stop of the gripper
stalled on the peg backed the fingers off to exactly the width that let go
(tests/unit/controller/test_grip_holds.py has the cause and the property).
"""

from tests.functional.test_hanoi_pane import open_pane, text_of


def hard_home_done(app) -> bool:
    return any("hard home" in line and "done" in line for line in app.activity.lines)


async def test_hard_home_then_hanoi_completes_with_the_tower_at_base_3(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        await pilot.press("H")
        await wait_for(pilot, lambda: hard_home_done(app), what="the hard home to end")
        truth = app.robot.controller.simulator.ground_truth()
        assert truth.true_counts == {m: 0 for m in truth.true_counts}  # A too: its switch is where 0 is
        pane = await open_pane(app, pilot, wait_for)
        await pilot.click("#hanoi-run")
        await wait_for(pilot, lambda: pane.run_state is not None and pane.run_state.finished,
                       what="the run to end")
        assert pane.run_state.state == "done", pane.run_state.message
        assert "done: 7 moves, the tower stands at base 3" in text_of(app, "#hanoi-status")
        await wait_for(pilot, lambda: pane.sim_towers == ((), (), (3, 2, 1)), what="the tower at base 3")
        truth = app.robot.controller.simulator.ground_truth()
        assert truth.held_block is None and truth.violations == ()
        tower = sorted((b for b in truth.blocks if b.is_tower_block), key=lambda b: b.lab_number)
        base_3 = app.config.scene.tower_bases_world_cm[2]
        for level, block in zip((3, 2, 1), tower, strict=True):  # block 1 on top, block 3 on the table
            x, y, z = block.position_world_cm
            assert abs(x - base_3[0]) < app.config.scene.base_tolerance_cm
            assert abs(y - base_3[1]) < app.config.scene.base_tolerance_cm
            assert abs(z - (level - 1) * app.config.scene.block_size_cm) < 1e-6
