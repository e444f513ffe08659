"""The Hanoi pane on the simulator: the lab's prompt, a run, the towers and the move list."""

from textual.widgets import Button, Select

from app.panes.hanoi import HanoiPane


def text_of(app, selector):
    return str(app.query_one(selector).render())


async def open_pane(app, pilot, wait_for):
    await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
    app.main_screen.action_show_pane("hanoi")
    pane = app.query_one(HanoiPane)
    await wait_for(pilot, lambda: pane.sim_towers is not None, what="towers from the simulator")
    return pane


async def test_the_same_base_twice_is_refused_inline_and_nothing_moves(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        await open_pane(app, pilot, wait_for)
        app.query_one("#hanoi-to", Select).value = 1
        await pilot.pause(0.05)
        assert "both base 1: choose two different bases" in text_of(app, "#hanoi-message")
        assert app.query_one("#hanoi-moves").row_count == 0
        await pilot.click("#hanoi-run")
        await pilot.pause(0.2)
        assert app.robot.hanoi is None  # no run was started
        assert "not started" in text_of(app, "#hanoi-message")
        assert all(v == 0 for v in app.robot.controller.simulator.ground_truth().true_counts.values())
        # A start where the simulator's tower is not: refused too, saying where it is.
        app.query_one("#hanoi-from", Select).value = 2
        await pilot.pause(0.05)
        await pilot.click("#hanoi-run")
        await pilot.pause(0.1)
        assert app.robot.hanoi is None  # no run was started
        # (from base 2 to base 1: the towers as they stand are already done)
        assert "the tower already stands at base 1" in text_of(app, "#hanoi-message")


async def test_a_run_completes_with_the_towers_and_moves_shown(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        moves = app.query_one("#hanoi-moves")
        assert moves.row_count == 7  # the plan for base 1 -> base 3, before the run
        seen_marks = set()
        show_state = pane.show_state

        def spy(state):
            # Each state as the pane shows it: sampling on a timer can miss a fast run.
            show_state(state)
            if state.moves_done < state.total:
                seen_marks.add(moves.get_cell(str(state.moves_done + 1), "n"))

        pane.show_state = spy

        def progressed():
            state = pane.run_state
            return state is not None and state.finished

        await pilot.click("#hanoi-run")
        await wait_for(pilot, progressed, timeout_s=30, what="the run to end")
        assert pane.run_state.state == "done", pane.run_state.message
        assert any(mark.startswith("▶") for mark in seen_marks)  # the current move was marked
        assert "done: 7 moves, the tower stands at base 3" in text_of(app, "#hanoi-status")
        assert app.query_one("#hanoi-progress").percentage == 1.0
        await wait_for(pilot, lambda: pane.sim_towers == ((), (), (3, 2, 1)), what="towers redrawn")
        drawing = text_of(app, "#hanoi-towers")
        assert drawing.splitlines()[0].index("[ 1 ]") > 36  # block 1 is drawn over base 3
        assert "simulator's world" in drawing
        assert any("hanoi: done" in line for line in app.activity.lines)


async def test_teach_a_level_save_and_load_the_bases(make_test_app, wait_for, tmp_path):
    from textual.widgets import Input

    from rhino.tasks.hanoi_bases import TaughtBase, load_bases

    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        app.robot.service.move_to({"B": 0, "C": 10, "D": -20, "E": 30, "F": 40}).result(timeout=10)
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 40, what="the arm at the taught place")
        app.query_one("#hanoi-teach-base", Select).value = 2
        app.query_one("#hanoi-teach-level", Select).value = 3  # top
        await pilot.pause(0.05)
        await pilot.click("#hanoi-teach")
        taught = pane.bases.bases[1]
        assert isinstance(taught, TaughtBase)
        assert dict(taught.levels[2]) == {"B": 0, "C": 10, "D": -20, "E": 30, "F": 40}
        assert "base 2: taught" in text_of(app, "#hanoi-bases")
        path = tmp_path / "bases.toml"
        app.query_one("#hanoi-bases-path", Input).value = str(path)
        await pilot.click("#hanoi-save")
        assert load_bases(path) == pane.bases
        bad = tmp_path / "bad.toml"
        bad.write_text("[base1]\nbottom = 3\n")
        app.query_one("#hanoi-bases-path", Input).value = str(bad)
        await pilot.click("#hanoi-load")
        assert "The bases are unchanged" in text_of(app, "#hanoi-message")
        assert pane.bases.bases[1] == taught


async def test_pause_resume_and_stop_buttons(make_test_app, wait_for, world_hold):
    # The world is held in move 1's approach, so that the pause and the stop land in move 1
    # however fast the machine runs the simulated arm.
    app = make_test_app(poll_s=0.05)
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        await pilot.click("#hanoi-pause")
        assert "nothing to pause" in text_of(app, "#hanoi-message")
        world = world_hold(app)

        def in_move_1(phase: str) -> bool:
            run = app.robot.hanoi
            return (run is not None and run.state.state == "running" and run.state.moves_done == 0
                    and run.state.phase == phase)

        world.hold_when(lambda: in_move_1("approach"))
        await pilot.click("#hanoi-run")
        await world.arrived(pilot, "move 1's approach")
        app.query_one("#hanoi-pause", Button).press()
        await wait_for(pilot, lambda: app.robot.hanoi.pause_pending, what="the pause taken")
        world.release()
        await wait_for(pilot, lambda: pane.run_state.state == "paused", what="paused")
        assert "paused in move 1 of 7" in text_of(app, "#hanoi-status")
        sim = app.robot.controller.simulator
        assert sim.ground_truth().moving == ()
        world.hold_when(lambda: in_move_1("descend"))
        await pilot.click("#hanoi-resume")
        await world.arrived(pilot, "move 1's descent")
        await wait_for(pilot, lambda: pane.run_state.state == "running", what="running again")
        app.query_one("#hanoi-stop", Button).press()
        await wait_for(pilot, lambda: app.robot.hanoi.stop_pending, what="the stop taken")
        world.release()
        await wait_for(pilot, lambda: pane.run_state.state == "stopped", what="stopped")
        assert "stopped in move 1 of 7" in text_of(app, "#hanoi-status")
        await pilot.pause(0.2)
        first = sim.ground_truth().true_counts
        await pilot.pause(0.3)
        assert sim.ground_truth().true_counts == first  # nothing moves any more
