"""Lab 1's demo on the simulator: teach a program that starts and ends at hard
home and stacks one block on another, save it, and play it on a fresh arm."""

from rhino.tasks.program import load_program


def block(app, block_id):
    truth = app.robot.controller.simulator.ground_truth()
    return next(b for b in truth.blocks if b.block_id == block_id)


async def test_teach_and_play_the_lab1_stacking_program(make_test_app, wait_for, tmp_path):
    program_file = tmp_path / "lab1.toml"
    # The single blocks of the default scene: single1 at (30, -8), single2 at (28, 30).
    waypoints = [
        ("move", (30, -8, 12)), ("move", (30, -8, 4.8)), ("grip", None), ("move", (30, -8, 14)),
        ("move", (28, 30, 14)), ("move", (28, 30, 8.8)), ("ungrip", None), ("move", (28, 30, 14)),
    ]
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("H")  # Go Hard Home before teaching, as on the pendant
        await wait_for(pilot, lambda: app.robot.latest.busy is None and not app.robot.latest.status.moving, what="home")
        await pilot.press("l")
        for kind, where in waypoints:
            if kind == "move":
                counts = app.robot.arm.counts(app.robot.arm.ik(*where, 0, 0).solution.angles_deg)
                app.robot.service.move_to(counts)  # as jogging would, but in one go
                await wait_for(pilot, lambda c=counts: app.robot.latest.busy is None
                               and all(app.robot.latest.status.counts[m] == n for m, n in c.items()),
                               what=f"arm at {where}")
                await pilot.press("enter")
            else:
                await pilot.press("n" if kind == "grip" else "h")
                await wait_for(pilot, lambda: app.robot.latest.busy is None)
                await pilot.press("enter")  # the gripper action, stored as its own step
        await pilot.press("S")  # the last step: Go Soft Home, ENTER
        await wait_for(pilot, lambda: app.robot.latest.busy is None and app.robot.latest.status.counts["E"] == 0)
        await pilot.press("enter")
        assert len(app.programs.program.steps) == len(waypoints) + 1
        assert app.programs.program.steps[-1].kind == "soft_home"
        app.main_screen.save_program_file(str(program_file))
    assert load_program(program_file).steps == app.programs.program.steps

    # A fresh arm and world: load the program and play it.
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        assert block(app, "single1").position_world_cm[:2] == (30.0, -8.0)
        app.main_screen.load_program_file(str(program_file))
        await wait_for(pilot, lambda: app.programs.loading is None, what="the load (on its thread)")
        await pilot.press("H")
        await wait_for(pilot, lambda: app.robot.latest.busy is None)
        await pilot.press("p")
        await wait_for(pilot, lambda: app.programs.player_state is not None and app.programs.player_state.state == "done",
                       timeout_s=20, what="program done")
        moved, under = block(app, "single1"), block(app, "single2")
        assert abs(moved.position_world_cm[0] - under.position_world_cm[0]) < 1.0
        assert abs(moved.position_world_cm[1] - under.position_world_cm[1]) < 1.0
        assert moved.position_world_cm[2] == under.position_world_cm[2] + under.size_cm
        assert app.robot.latest.status.counts == {m: 0 for m in "ABCDEF"}  # ended at home
        # The arm view draws the stacked block.
        await pilot.pause(0.2)
        scene = app.query_one("#top-view").scene
        drawn = [b for b in scene.blocks if abs(b.x_cm - 28) < 1 and abs(b.y_cm - 30) < 1]
        assert len(drawn) == 2


async def test_a_malformed_program_file_opens_with_a_message_and_nothing_is_lost(make_test_app, wait_for, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[step]]\nkind = "fly"\n')
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("l", "enter")  # one step: the counts at home
        await wait_for(pilot, lambda: len(app.programs.program.steps) == 1)
        before = app.programs.program
        app.main_screen.load_program_file(str(bad))
        await wait_for(pilot, lambda: app.programs.loading is None, what="the load (on its thread)")
        assert app.programs.program == before
        assert any("step 1: kind: expected one of move, grip, ungrip, soft_home" in n.message
                   for n in app._notifications)
    assert bad.read_text() == 'name = "x"\n[[step]]\nkind = "fly"\n'
