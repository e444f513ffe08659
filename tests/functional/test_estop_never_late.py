"""Issue 25: the e-stop is never late. Its key is taken on the driver's input thread
(app/estop_key.py), so the halt reaches the controller whatever the UI loop is doing; a
program file is read on a thread of its own; changes to the program wait for it.

The key is given as the terminal's driver gives it: `Driver.process_message` on a thread
that is not the UI loop's (Pilot's presses go past that layer, straight to the loop).
"""

import threading

from textual import events

import app.screens.program_routes as program_routes
from app import keymap
from app.panes.pendant import PendantPane
from recordings.markers import ESTOP_COMMAND
from rhino.topics.bus import PENDANT
from tests.heavy_program import write_heaviest_program
from tests.pilot_waits import HANG_S

HALTS = (b"Q\r", b"MA\r")  # Mark III reset, Mark IV stop-all


def watch_halts(app, order: list[str] | None = None) -> threading.Event:
    """Set when a halt command crosses the app's serial line, from whichever thread."""
    seen = threading.Event()
    line = app.robot.controller.line
    recorded = line.on_exchange

    def told(command: bytes, reply: bytes) -> None:
        if command in HALTS and not seen.is_set():
            if order is not None:
                order.append("halt on the line")
            seen.set()
        if recorded is not None:
            recorded(command, reply)

    line.on_exchange = told
    return seen


def press_on_the_input_thread(app, key: str = keymap.ESTOP_KEY) -> threading.Thread:
    thread = threading.Thread(target=app._driver.process_message, args=(events.Key(key, None),),
                              name="input", daemon=True)
    thread.start()
    return thread


def pendant_estops(app) -> list:
    events_seen: list = []
    app.session.bus.subscribe(PENDANT, lambda env: env.message.command == ESTOP_COMMAND and events_seen.append(env))
    return events_seen


async def test_the_estop_halts_the_arm_while_the_ui_loop_is_held(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        halted, recorded = watch_halts(app), pendant_estops(app)
        press_on_the_input_thread(app)
        # This coroutine runs on the UI loop and does not yield: the loop is held until the
        # halt is on the line. Were the e-stop handled on the loop, it would never come.
        assert halted.wait(HANG_S), "the e-stop waited for the UI loop"
        assert app.robot.service.estopped
        # The loop, once free, shows (and records) the e-stop once, without a second halt.
        await wait_for(pilot, lambda: app.query_one("#estop-banner").display, what="the e-stop banner")
        await wait_for(pilot, lambda: any("E-STOP" in line for line in app.activity.lines), what="the log line")
        assert sum("E-STOP" in line for line in app.activity.lines) == 1
        assert len(recorded) == 1
        assert app.estop_tap.take_sent() is False


async def test_the_estop_during_the_heaviest_load_halts_a_hard_home_before_the_load_ends(
        make_test_app, wait_for, world_hold, tmp_path, monkeypatch):
    path = tmp_path / "heaviest.toml"
    steps = write_heaviest_program(path)
    order: list[str] = []
    started, hand_over = threading.Event(), threading.Event()
    parse = program_routes.load_program

    def load_program(p):
        order.append("load started")
        started.set()
        program = parse(p)
        hand_over.wait(HANG_S)  # the parsed program waits for the test: the order cannot race
        order.append("load finished")
        return program

    monkeypatch.setattr(program_routes, "load_program", load_program)
    app = make_test_app(protocol="mark4")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        hold = world_hold(app)
        homing = app.robot.service.hard_home()
        hold.hold_when(lambda: app.robot.service._busy == "hard home")
        await hold.arrived(pilot, "the hard home under way, held")
        halted = watch_halts(app, order)
        app.main_screen.load_program_file(str(path))
        await wait_for(pilot, started.is_set, what="the load to start")
        press_on_the_input_thread(app)
        await wait_for(pilot, halted.is_set, what="the halt on the line")
        assert app.programs.loading == path
        hand_over.set()
        hold.release()
        await wait_for(pilot, homing.done, what="the hard home to end")
        await wait_for(pilot, lambda: app.programs.loading is None, what="the load to end")
    assert order == ["load started", "halt on the line", "load finished"]
    assert "stopped" in str(homing.exception())  # halted, not finished
    assert len(app.programs.program.steps) == steps
    assert app.robot.controller.simulator.ground_truth().moving == ()


async def test_the_ui_loop_goes_on_during_a_load_and_changes_to_the_program_wait(
        make_test_app, wait_for, tmp_path, monkeypatch):
    path = tmp_path / "heaviest.toml"
    steps = write_heaviest_program(path)
    parsed, hand_over = threading.Event(), threading.Event()
    parse = program_routes.load_program

    def load_program(p):
        program = parse(p)
        parsed.set()
        hand_over.wait(HANG_S)
        return program

    monkeypatch.setattr(program_routes, "load_program", load_program)
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.load_program_file(str(path))
        status = app.query_one("#program-status")
        assert "loading heaviest.toml (4 MiB)…" in str(status.render())
        # The loop handles keys while the file is parsed: the pendant's learn mode toggles.
        await pilot.press("l")
        assert app.query_one(PendantPane).learning
        await wait_for(pilot, parsed.is_set, what="the parse")
        for ask in (lambda: app.main_screen.store_step(), lambda: app.main_screen.edit_program("delete", 0),
                    lambda: app.main_screen.player_control("play"), lambda: app.main_screen.new_program(),
                    lambda: app.main_screen.save_program_file(str(tmp_path / "other.toml")),
                    lambda: app.main_screen.load_program_file(str(path))):
            ask()
        refusals = [line for line in app.activity.lines if "is still loading" in line]
        assert len(refusals) == 5  # the second load is refused in a notice only
        assert "storing a step refused: heaviest.toml is still loading (wait for it); nothing changed" in refusals[0]
        assert not (tmp_path / "other.toml").exists() and app.programs.program.steps == ()
        hand_over.set()
        await wait_for(pilot, lambda: app.programs.loading is None, what="the load to end")
        listed = app.query_one("#program-list")
        assert len(app.programs.program.steps) == steps
        assert listed.row_count == 100 and listed.selected_step == 0
        listed.focus()
        await pilot.press("end")
        assert listed.selected_step == steps - 1
        assert listed.get_row_at(listed.cursor_row)[0] == str(steps)
        await pilot.press("up")
        assert listed.selected_step == steps - 2
        await pilot.press("home")
        assert listed.selected_step == 0 and listed.first == 0
