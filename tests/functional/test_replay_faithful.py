"""Issue 15's done-when: a replayed session shows, at each time, what every pane showed live.

A live session (simulator, fast clock) jogs, teaches and plays a program, runs
the Tower of Hanoi, shows the camera and takes an e-stop, and notes each pane's
text at a few quiet moments (and the bus time). Its replay is sought to those
times, paused, in a different order (back in time too), and each pane must
show the same text; the header alone may differ.
"""

from app.main import make_app
from app.panes.base import LogPane
from app.settings import AppSettings


def _render(app, selector: str) -> str:
    return str(app.query_one(selector).render())


def _rows(app, selector: str) -> list[tuple]:
    table = app.query_one(selector)
    return [tuple(str(c) for c in table.get_row_at(i)) for i in range(table.row_count)]


def pane_texts(app) -> dict[str, object]:
    """What each pane shows, as text (the header is left out)."""
    vision_status = _render(app, "#vision-status").splitlines()
    return {
        # The lines' characters: the pane wraps them at the width it had when each was written.
        "log": "".join(strip.text for strip in app.query_one(LogPane).lines).replace(" ", ""),
        "motors": _rows(app, "#motor-table"),
        "joints": _render(app, "#joint-readout"),
        "program status": _render(app, "#program-status"),
        "program list": _rows(app, "#program-list"),
        "program progress": app.query_one("#program-progress").progress,
        "hanoi status": _render(app, "#hanoi-status"),
        "hanoi towers": _render(app, "#hanoi-towers"),
        "hanoi moves": _rows(app, "#hanoi-moves"),
        "hanoi progress": app.query_one("#hanoi-progress").progress,
        # The first line names the source ("recorded camera (replay)" in a replay), the second
        # the threshold: Otsu's on the recorded JPEG frame may differ by a few grey levels.
        "vision": vision_status[2:4],
    }


async def test_every_pane_replays_what_it_showed_live(make_test_app, wait_for, tmp_path, config):
    live = make_test_app(record=True, record_dir=tmp_path)
    moments: list[tuple[int, dict]] = []

    async def note(pilot) -> None:
        await pilot.pause(0.3)  # the redraw (20 ms) and every message have landed
        moments.append((live.robot.session.bus.clock_ns(), pane_texts(live)))
        await pilot.pause(0.05)

    async with live.run_test(size=(120, 40)) as pilot:
        robot = live.robot
        await wait_for(pilot, lambda: robot.latest is not None)
        await pilot.press("f5", "f1")  # the Log pane sized once (a RichLog lays out its lines when shown)
        await pilot.press("a", "a", "s")
        await wait_for(pilot, lambda: robot.latest.status.counts["E"] == 10 and not robot.moving)
        await pilot.press("l", "enter", "a")
        await wait_for(pilot, lambda: robot.latest.status.counts["F"] == 30 and not robot.moving)
        await pilot.press("enter", "p")
        await wait_for(pilot, lambda: "done" in _render(live, "#program-status"), what="the program played")
        await note(pilot)  # 1: jogs and a program
        await pilot.press("l", "f4")
        await pilot.click("#hanoi-run")
        await wait_for(pilot, lambda: live.query_one("#hanoi-progress").progress >= 1, timeout_s=10,
                       what="a Hanoi move")
        await pilot.click("#hanoi-stop")
        await wait_for(pilot, lambda: "stop" in _render(live, "#hanoi-status"), what="the run stopped")
        await note(pilot)  # 2: a Hanoi run, stopped after a move
        await pilot.press("f3")
        await wait_for(pilot, lambda: live.query_one("#vision-objects").row_count > 0, what="camera frames")
        await pilot.press("ctrl+e", "ctrl+r")
        await note(pilot)  # 3: the camera and an e-stop
        await pilot.press("ctrl+q")
        await pilot.pause(0.2)
        if live.screen.query("ConfirmScreen") or type(live.screen).__name__ == "ConfirmScreen":
            await pilot.press("y")
    (path,) = tmp_path.glob("*.mcap")

    app = make_app(config, AppSettings(record=False), replay=path)
    async with app.run_test(size=(120, 40)) as pilot:
        replay = app.robot.replay
        await pilot.press("ctrl+t")  # pause at the start
        await pilot.press("f5", "f3")  # the Log pane sized (a RichLog lays out its lines once shown), then Vision
        for number in (3, 1, 2):  # forward, back, forward: each pane rebuilt, not accumulated
            t, expected = moments[number - 1]
            replay.seek_to(t)
            await pilot.pause(0.6)  # the rebuild, a camera frame through the pipeline, the redraw
            got = pane_texts(app)
            differ = {pane: (got[pane], text) for pane, text in expected.items() if got[pane] != text}
            assert not differ, f"moment {number}: replayed != live: {differ}"
        assert not any("replay" in line for line in pane_texts(app)["log"])  # nothing live in the log
        # The plain seek keys move the playhead, paused; the clock shows milliseconds.
        before = replay.clock.position_ns
        await pilot.press("j")
        assert replay.clock.position_ns == max(replay.clock.start_ns, before - 5 * 10**9)
        assert not replay.clock.playing
        header = str(app.query_one("#session-header").render())
        assert "paused" in header and "." in header.split("/")[0][-5:]
