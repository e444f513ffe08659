"""Issue 15's done-when: a replayed session shows, at each time, what every pane showed live.

A live session (simulator, fast clock) types into the Kinematics fields and moves
there, jogs in slow mode, teaches and plays a program, runs the Tower of Hanoi
(stopped after a move, its blocks field edited, then a refusal shown in the pane), shows the camera and
takes an e-stop, and notes at a few quiet moments the bus time and each pane's
screen region as text. Its replay is sought to those times, paused, in a
different order (back in time too), and each pane's region must be the same
text: "snapshots equal apart from the header".

The region of a pane is the tab's content (below the tab bar, above the footer),
cut from the whole screen rendered as text (the compositor into a recording
rich Console, as `App.export_screenshot` does). The replay's own chrome (the
timeline above its footer) takes rows from the panes, so the replay's terminal
is made taller by exactly those rows: the pane regions then have the same size
(asserted), and a pane lays out the same. The header and the e-stop banner
above the tabs are compared as states (the banner shown, the header's e-stop)
rather than as text: the header names the replay.

The Vision pane's region is compared too, but for its frame statistics (frames
read, pipeline ms: the replay's own pipeline run, not the session's); its
images are half blocks, the same characters whatever the pixels' colours.
"""

import io

from rich.console import Console

from app import keymap
from app.lab.settings import AppSettings
from app.main import make_app
from app.panes.kinematics_fk import FKPanel
from app.panes.registry import PANES
from tests.pilot_waits import tap

VISION, LOG = "vision", "log"
SIZE = (120, 40)


def _render(app, selector: str) -> str:
    return str(app.query_one(selector).render())


def screen_lines(app) -> list[str]:
    """The whole screen as text, one string a row."""
    width, height = app.size
    console = Console(width=width, height=height, file=io.StringIO(), record=True, force_terminal=True,
                      color_system="truecolor", legacy_windows=False, safe_box=False)
    console.print(app.screen._compositor.render_update(full=True))
    return console.export_text(styles=False).splitlines()


def pane_region(app):
    """The shown pane's content region (a textual Region), below the tab bar."""
    return app.query_one("#panes ContentSwitcher").region


async def pane_screens(app, pilot) -> dict[str, object]:
    """Each pane's region as text (F1..F5), the Vision pane's object count, the e-stop's states."""
    out: dict[str, object] = {}
    for spec in PANES:  # as F1..F5 do (a key press would wait for an idle app: the camera never is)
        await show_pane(app, pilot, spec.pane_id)
        r = pane_region(app)
        lines = screen_lines(app)
        if spec.pane_id == VISION:  # the replay's own frame statistics left out
            s = app.query_one("#vision-stats").region
            for y in range(s.y, s.bottom):
                lines[y] = lines[y][: s.x] + " " * s.width + lines[y][s.right:]
        rows = [line[r.x: r.right].rstrip() for line in lines[r.y: r.bottom]]
        # The Log pane wraps each line at the width it had when the line was written
        # (live: before the pane was first shown, too): its characters are compared.
        out[spec.pane_id] = "".join(rows).replace(" ", "") if spec.pane_id == LOG else rows
    out["e-stop"] = (app.query_one("#estop-banner").display, app.query_one("#session-header").estopped)
    await show_pane(app, pilot, PANES[0].pane_id)
    return out


def rows_that_differ(got, expected) -> object:
    """The rows of a region that differ, (row, replayed, live), or the two values."""
    if isinstance(got, list) and isinstance(expected, list) and len(got) == len(expected):
        return [(row, g, e) for row, (g, e) in enumerate(zip(got, expected, strict=True)) if g != e]
    return got, expected


async def show_pane(app, pilot, pane_id: str) -> None:
    """Switch panes and wait until the screen has laid the pane out (at most 5 s)."""
    app.screen.action_show_pane(pane_id)
    content = app.query_one(f"#{pane_id}").children[0]
    for _ in range(100):
        await pilot.pause(0.05)
        if content.region.area and content in app.screen._compositor.visible_widgets:
            await pilot.pause(0.05)  # its first render
            return
    raise AssertionError(f"the {pane_id} pane did not show")


async def test_every_pane_replays_what_it_showed_live(make_test_app, wait_for, world_hold, tmp_path, config,
                                                      monkeypatch):
    # The symbolic d_5^0 is the robot model's, not the session's, and takes sympy seconds: not run.
    monkeypatch.setattr(FKPanel, "compute_symbolic", lambda self: None)
    live = make_test_app(record=True, record_dir=tmp_path)
    live.animation_level = "none"  # a progress bar drawn at its value, not on its way there
    moments: list[tuple[int, dict]] = []

    async def note(pilot) -> None:
        # The camera held still while the panes are noted: a frame read after the note's
        # time would show a later moment than the one noted.
        camera = live.screen.camera
        if camera is not None:
            camera.pause()
            camera.resume = lambda: None  # showing the Vision pane would resume it
        await pilot.pause(0.3)  # the redraw (20 ms), the frame in flight and every message have landed
        t = live.robot.session.bus.clock_ns()
        moments.append((t, await pane_screens(live, pilot)))
        if camera is not None:
            del camera.resume
            camera.resume()

    async with live.run_test(size=SIZE) as pilot:
        robot = live.robot
        await wait_for(pilot, lambda: robot.latest is not None)
        await pilot.press("f5", "f2")  # the Log pane sized once (a RichLog lays out its lines when shown)
        # Kinematics: an FK entry moved to, an IK target with another solution chosen.
        live.query_one("#fk-t1").value = "30"
        live.query_one("#ik-x").value = "28"
        await pilot.pause(0.1)
        live.query_one("#ik-solutions").move_cursor(row=1)
        await pilot.click("#fk-move")
        await wait_for(pilot, lambda: abs(robot.latest.angles_deg[0] - 30) < 0.5 and not robot.moving,
                       timeout_s=10, what="the FK move")
        await pilot.press("f1")
        await tap(pilot, "a", "a", "s")
        await pilot.press("l", "enter")
        await tap(pilot, "a")
        await wait_for(pilot, lambda: not robot.moving and robot.latest.busy is None)
        await pilot.press("enter", "p")
        await wait_for(pilot, lambda: "done" in _render(live, "#program-status"), what="the program played")
        await pilot.press(keymap.SLOW_KEY)
        await note(pilot)  # 1: kinematics, jogs, a program, slow and learn on
        await pilot.press("l", keymap.SLOW_KEY, "f4")
        # The world held when the first move is done: on the virtual clock the whole run
        # takes as long as the CPU does, so a Stop clicked "after the first move" would land
        # wherever the machine's speed put it.
        world = world_hold(live)
        world.hold_when(lambda: live.robot.hanoi is not None and live.robot.hanoi.state.moves_done >= 1)
        await pilot.click("#hanoi-run")
        await world.arrived(pilot, "the first Hanoi move done")
        await wait_for(pilot, lambda: live.query_one("#hanoi-progress").progress >= 1, what="the pane's move")
        await pilot.click("#hanoi-stop")
        world.release()
        await wait_for(pilot, lambda: "stop" in _render(live, "#hanoi-status"), what="the run stopped")
        assert "move 2 of 7" in _render(live, "#hanoi-status")  # stopped in the move after the first
        live.query_one("#hanoi-blocks").value = "4"  # edited after the run: the pane previews 4 blocks
        await pilot.pause(0.1)
        await pilot.click("#hanoi-save")  # no file named: refused in the pane
        await note(pilot)  # 2: a Hanoi run stopped after a move, its fields edited, a refusal
        await pilot.press("f3")
        await wait_for(pilot, lambda: live.query_one("#vision-objects").row_count > 0, what="camera frames")
        await pilot.press(keymap.ESTOP_KEY)
        await note(pilot)  # 3: the camera and an e-stop
        assert moments[-1][1]["e-stop"] == (True, True)
        await pilot.press(keymap.ESTOP_CLEAR_KEY)
        await pilot.press("ctrl+q")
        await pilot.pause(0.2)
        if live.screen.query("ConfirmScreen") or type(live.screen).__name__ == "ConfirmScreen":
            await pilot.press("y")
        live_height = pane_region(live).height
    (path,) = tmp_path.glob("*.mcap")

    app = make_app(config, AppSettings(record=False), replay=path)
    app.animation_level = "none"
    async with app.run_test(size=SIZE) as pilot:
        replay = app.robot.replay
        await pilot.press("ctrl+t")  # pause at the start
        await pilot.resize_terminal(SIZE[0], SIZE[1] + live_height - pane_region(app).height)
        await pilot.press("f5", "f2")  # the Log pane sized
        assert pane_region(app).height == live_height
        for number in (3, 1, 2):  # forward, back, forward: each pane rebuilt, not accumulated
            t, expected = moments[number - 1]
            app.screen.action_show_pane(VISION)  # the camera's frame through the pipeline while shown
            replay.seek_to(t)
            await pilot.pause(0.6)  # the rebuild, a camera frame through the pipeline, the redraw
            got = await pane_screens(app, pilot)
            differ = {pane: rows_that_differ(got[pane], shown) for pane, shown in expected.items()
                      if got[pane] != shown}
            assert not differ, f"moment {number}: replayed != live: {differ}"
        # The plain seek keys move the playhead, paused; the clock shows milliseconds.
        before = replay.clock.position_ns
        await pilot.press("j")
        assert replay.clock.position_ns == max(replay.clock.start_ns, before - 5 * 10**9)
        assert not replay.clock.playing
        header = str(app.query_one("#session-header").render())
        assert "paused" in header and "." in header.split("/")[0][-5:]
