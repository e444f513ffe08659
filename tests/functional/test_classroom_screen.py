"""The classroom's screen (issue 17), fed by hand: a watcher that never joins a network."""

from __future__ import annotations

import threading
import time

from app.classroom import ClassroomApp
from app.classroom.screen import NO_SECRET_TEXT
from app.classroom.tile import StationTileView, TileField
from app.network.classroom import ClassroomWatcher, EstopReply
from app.widgets.image_view import ImageView
from tests.functional.classroom_fakes import (
    FakeClock,
    FakeEstop,
    S,
    make_watcher,
    opened,
    status,
    thumbnail,
    wait_until,
)
from tests.functional.screen_text import screen_text


def fields(app: ClassroomApp, name: str) -> dict[str, str]:
    return {field.field: field.text for field in app.views[name].query(TileField)}


def log_text(app: ClassroomApp) -> str:
    return "\n".join(app.query_one("#estop-log").lines)


def notices(app: ClassroomApp) -> list[str]:
    return [str(n.message) for n in app._notifications]


def room(clock: FakeClock, count: int = 3) -> ClassroomWatcher:
    watcher = make_watcher(clock)
    for i in range(1, count + 1):
        watcher.ingest_status(status(f"bench{i}"))
    return watcher


async def test_tiles_show_each_station_s_fields():
    clock = FakeClock()
    watcher = make_watcher(clock)
    watcher.ingest_status(status("bench1", state="Hanoi move 2 of 7", estopped=True, estop_by="classroom ta-laptop",
                                 last_error="joint limit: θ2 past -90.0 deg"))
    watcher.ingest_status(status("bench2", robot="/dev/ttyUSB0", state="program 3 of 12", recording=""))
    frame = thumbnail((0, 0, 255))
    watcher.ingest_thumbnail("bench1", frame)
    async with opened(watcher, 2) as (app, pilot):
        await pilot.pause(0.05)
        assert app.title == "classroom: 2 stations, 0 lost"
        assert app.sub_title == "tcp/127.0.0.1:7447"
        one, two = fields(app, "bench1"), fields(app, "bench2")
        assert one == {"robot": "robot: simulator", "state": "Hanoi move 2 of 7",
                       "estop": "■ E-STOP by classroom ta-laptop", "error": "error: joint limit: θ2 past -90.0 deg",
                       "recording": "rec: bench1-20261217.mcap", "angles": "θ1 10.0  θ2 -20.5  θ3 30.0  θ4 0.0  θ5 5.0"}
        assert two["robot"] == "robot: /dev/ttyUSB0" and two["state"] == "program 3 of 12"
        assert two["estop"] == "motors enabled" and two["recording"] == "not recording"
        assert app.views["bench1"].has_class("-estopped") and not app.views["bench2"].has_class("-estopped")
        assert app.views["bench1"].query_one(ImageView).image is frame
        assert app.views["bench2"].query_one(ImageView).image is None


async def test_a_silent_station_is_marked_lost_and_comes_back():
    clock = FakeClock()
    watcher = room(clock, 2)
    async with opened(watcher, 2) as (app, pilot):
        clock.now_ns = 1 * S
        watcher.ingest_status(status("bench2"))  # bench2 keeps talking, bench1 is silent from 0
        clock.now_ns = int(2.5 * S)
        tile = app.views["bench1"]
        await wait_until(pilot, lambda: tile.has_class("-lost"), what="bench1 lost")
        assert tile.border_subtitle == "LOST · silent 0:02"
        assert not app.views["bench2"].has_class("-lost")
        assert app.title == "classroom: 2 stations, 1 lost"
        clock.now_ns = int(4.2 * S)
        watcher.ingest_status(status("bench2"))
        await wait_until(pilot, lambda: tile.border_subtitle == "LOST · silent 0:04", what="the silence counted")
        assert fields(app, "bench1")["state"] == "idle"  # the last data stays, dimmed
        watcher.ingest_status(status("bench1", state="moving"))
        await wait_until(pilot, lambda: not tile.has_class("-lost"), what="bench1 back")
        assert not tile.border_subtitle and fields(app, "bench1")["state"] == "moving"
        await wait_until(pilot, lambda: app.title == "classroom: 2 stations, 0 lost", what="the title")


async def test_a_station_whose_token_goes_is_lost_at_once():
    clock = FakeClock()
    watcher = room(clock, 2)
    async with opened(watcher, 2) as (app, pilot):
        watcher.mark_liveliness("bench2", alive=False)
        await wait_until(pilot, lambda: app.views["bench2"].has_class("-lost"), what="bench2 lost")
        assert app.views["bench2"].border_subtitle.startswith("LOST")
        assert app.title == "classroom: 2 stations, 1 lost"
        watcher.mark_liveliness("bench2", alive=True)
        await wait_until(pilot, lambda: not app.views["bench2"].has_class("-lost"), what="bench2 back")


async def test_arrows_choose_a_tile_and_enter_returns_its_name():
    watcher = room(FakeClock(), 6)
    app = ClassroomApp(watcher)
    async with app.run_test(size=(120, 40)) as pilot:  # four tiles a row
        await wait_until(pilot, lambda: isinstance(app.focused, StationTileView), what="a chosen tile")
        assert app.focused.station == "bench1"
        await pilot.press("right")
        assert app.focused.station == "bench2"
        await pilot.press("down")
        assert app.focused.station == "bench6"
        await pilot.press("down", "right")  # off the grid: stays
        assert app.focused.station == "bench6"
        await pilot.press("up", "left")
        assert app.focused.station == "bench1"
        await pilot.press("right", "right", "enter")
    assert app.return_value == "bench3"


async def test_at_80_columns_the_grid_has_two_columns():
    watcher = room(FakeClock(), 5)
    app = ClassroomApp(watcher)
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_until(pilot, lambda: isinstance(app.focused, StationTileView), what="a chosen tile")
        await pilot.press("down", "down")
        assert app.focused.station == "bench5"
        await wait_until(pilot, lambda: app.focused.region.bottom <= app.query_one("#tiles").region.bottom,
                         what="the grid scrolled to the chosen tile")  # the scroll is animated
        await pilot.press("enter")
    assert app.return_value == "bench5"


async def test_a_click_on_a_tile_returns_its_name():
    watcher = room(FakeClock(), 3)
    async with opened(watcher, 3) as (app, pilot):
        await pilot.pause(0.05)
        await pilot.click(app.views["bench2"])
    assert app.return_value == "bench2"


async def test_ctrl_q_returns_none_and_the_app_can_be_made_again():
    clock = FakeClock()
    watcher = room(clock, 3)
    first = ClassroomApp(watcher)
    async with first.run_test(size=(120, 40)) as pilot:
        await wait_until(pilot, lambda: len(first.views) == 3, what="three tiles")
        await pilot.press("ctrl+q")
    assert first.return_value is None
    second = ClassroomApp(watcher, selected="bench2")  # back from bench2's view
    async with second.run_test(size=(120, 40)) as pilot:
        await wait_until(pilot, lambda: isinstance(second.focused, StationTileView), what="a chosen tile")
        assert second.focused.station == "bench2"
        watcher.ingest_status(status("bench4"))  # the first app's listener is quiet, this one's not
        await wait_until(pilot, lambda: "bench4" in second.views, what="a new tile")
        assert "bench4" not in first.views
        await pilot.press("enter")
    assert second.return_value == "bench2"


async def test_the_estop_key_stops_the_chosen_station_and_shows_its_answer(monkeypatch):
    watcher = room(FakeClock(), 3)
    fake = FakeEstop(lambda station: [EstopReply(station, True, f"stopped {station}")])
    monkeypatch.setattr(watcher, "estop", fake)
    app = ClassroomApp(watcher)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_until(pilot, lambda: isinstance(app.focused, StationTileView), what="a chosen tile")
        await pilot.press("right", "ctrl+e")
        await wait_until(pilot, lambda: "bench2 stopped" in log_text(app), what="the answer")
        assert fake.asked == ["bench2"]
        assert "E-STOP sent to bench2" in log_text(app)
        assert "bench2 stopped" in notices(app)


async def test_the_all_stations_key_stops_every_station_and_shows_refusals(monkeypatch):
    watcher = room(FakeClock(), 2)
    refused = "refused: no proof of the lab's secret"
    fake = FakeEstop(lambda station: [EstopReply("bench1", True, "stopped bench1"),
                                      EstopReply("bench2", False, refused)])
    monkeypatch.setattr(watcher, "estop", fake)
    async with opened(watcher, 2) as (app, pilot):
        await pilot.press("E")
        await wait_until(pilot, lambda: refused in log_text(app), what="the answers")
        assert fake.asked == [None]
        assert "E-STOP sent to every station" in log_text(app)
        assert "bench1 stopped" in log_text(app)
        assert f"bench2: {refused}" in notices(app)


async def test_an_estop_that_fails_is_said_not_raised(monkeypatch):
    watcher = room(FakeClock(), 1)

    def broken(station):
        raise RuntimeError("session closed")

    monkeypatch.setattr(watcher, "estop", broken)
    app = ClassroomApp(watcher)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_until(pilot, lambda: isinstance(app.focused, StationTileView), what="a chosen tile")
        await pilot.press("ctrl+e")
        await wait_until(pilot, lambda: "e-stop not sent: session closed" in log_text(app), what="the failure")
        assert app.is_running


async def test_the_estop_key_without_a_tile_says_how_to_choose():
    app = ClassroomApp(make_watcher(FakeClock()))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("ctrl+e")
        await pilot.pause(0.05)
        assert any("no station chosen" in text for text in notices(app))
        assert app.query_one("#no-stations").display


async def test_a_classroom_without_the_lab_secret_says_its_estops_will_be_refused(monkeypatch):
    app = ClassroomApp(room(FakeClock(), 1))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(0.05)
        assert app.query_one("#no-secret").display
        assert NO_SECRET_TEXT in screen_text(app)
    monkeypatch.setattr(ClassroomWatcher, "secret_configured", property(lambda self: True))
    app = ClassroomApp(room(FakeClock(), 1))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(0.05)
        assert not app.query_one("#no-secret").display


async def test_only_the_changed_tiles_redraw_and_a_burst_is_one_redraw():
    clock = FakeClock()
    watcher = room(clock, 30)
    async with opened(watcher, 30) as (app, pilot):
        await pilot.pause(0.2)
        before = {name: view.renders for name, view in app.views.items()}
        redraws = app.redraws
        for step in range(50):  # a burst from the network, faster than the screen redraws
            watcher.ingest_status(status("bench7", angles_deg=(float(step), 0.0, 0.0, 0.0, 0.0)))
        await wait_until(pilot, lambda: fields(app, "bench7")["angles"].startswith("θ1 49.0"), what="the last")
        assert app.redraws - redraws <= 2
        after = {name: view.renders for name, view in app.views.items()}
        assert [name for name in after if after[name] != before[name]] == ["bench7"]


async def test_the_help_shows_the_classroom_s_keys_and_that_the_estop_clears_at_the_station():
    app = ClassroomApp(room(FakeClock(), 1))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("question_mark")
        await pilot.pause(0.2)
        shown = screen_text(app)
        assert "E-STOP every station" in shown and "clears only at the station itself" in shown
        await pilot.press("escape")
        await pilot.pause(0.05)
        assert "e-stop clears only at the station itself" in screen_text(app)  # the log's hint


async def test_quitting_while_an_estop_waits_for_its_answers_does_not_hang(monkeypatch):
    watcher = room(FakeClock(), 1)
    answered = threading.Event()

    def slow(station):
        answered.wait(5.0)
        return (EstopReply(station, True, f"stopped {station}"),)

    monkeypatch.setattr(watcher, "estop", slow)
    app = ClassroomApp(watcher)
    started = time.monotonic()
    try:
        async with app.run_test(size=(120, 40)) as pilot:
            await wait_until(pilot, lambda: isinstance(app.focused, StationTileView), what="a chosen tile")
            await pilot.press("ctrl+e", "ctrl+q")
    finally:
        answered.set()
    assert app.return_value is None and time.monotonic() - started < 4.0


async def test_a_station_s_texts_are_shown_never_obeyed():
    """Issue 25: a state "moving ESC[2J" wiped the screen, an OSC set the terminal's title, a
    name "[red]X" was markup. Each is shown as its characters; the texts the screen renders
    hold no control character, and a station that is no station name on its key is dropped."""
    clock = FakeClock()
    watcher = make_watcher(clock)
    watcher.ingest_status(status("bench1", state="moving\x1b[2J", estopped=True,
                                 estop_by="\x1b]2;PWNED-TITLE\x07", last_error="[bold red]fake[/] " + "e" * 500))
    watcher.ingest_status(status("[red]X", state="[blink]idle"))  # by hand: the network's path drops it
    async with opened(watcher, 2) as (app, pilot):
        await pilot.pause(0.05)
        one = fields(app, "bench1")
        assert one["state"] == "moving␛[2J" and one["estop"] == "■ E-STOP by ␛]2;PWNED-TITLE␇"
        assert one["error"].startswith("error: [bold red]fake[/] e") and len(one["error"]) <= 210
        text = screen_text(app)
        assert "moving␛[2J" in text and "[red]X" in text and "[blink]idle" in text
        update = app.screen._compositor.render_update(full=True)  # the cells sent to the terminal
        rendered = "".join(segment.text for line in update.strips for segment in line)
        assert not any(ch in rendered for ch in "\x1b\x07"), "a control character reached the terminal"
        app._estop_answered(type("M", (), {"replies": (EstopReply("bench1", False, "refused\x1b[2J [b]x"),)})())
        await pilot.pause(0.05)
        assert "bench1: refused␛[2J [b]x" in log_text(app)
        assert any("refused␛\\[2J \\[b]x" in n for n in notices(app)), notices(app)  # markup escaped
    # The network's path: a status on a key whose station is no station name is dropped.
    from recordings.codec import encode

    sample = type("S", (), {"key_expr": "rhino/[red]Y/station/status",
                            "payload": type("P", (), {"to_bytes": lambda self: encode(
                                "rhino.StationStatus", status("[red]Y"), 0)})()})()
    dropped = watcher.dropped
    watcher._on_status(sample)
    assert watcher.dropped == dropped + 1 and watcher.tile("[red]Y") is None
    bad_type = type("S", (), {"key_expr": "rhino/bench9/station/status",
                              "payload": type("P", (), {"to_bytes": lambda self: encode(
                                  "rhino.StationStatus", status("bench9", state={"x": 1}), 0)})()})()
    watcher._on_status(bad_type)
    assert watcher.dropped == dropped + 2 and watcher.tile("bench9") is None


async def test_the_estop_keys_are_sent_from_the_input_thread_while_the_loop_is_held(monkeypatch):
    """Issue 25: nothing delays the e-stop; the classroom's keys start the query on the input
    thread, so a held UI loop does not hold them, and the loop then logs each once."""
    from app import keymap
    from tests.functional.test_estop_never_late import press_on_the_input_thread

    watcher = room(FakeClock(), 2)
    asked = threading.Event()
    fake = FakeEstop(lambda station: [EstopReply(station or "bench2", True, "stopped")])
    monkeypatch.setattr(watcher, "estop", lambda station: (asked.set(), fake(station))[1])
    async with opened(watcher, 2) as (app, pilot):
        await wait_until(pilot, lambda: app.chosen_station == "bench1", what="the chosen tile's station")
        press_on_the_input_thread(app, keymap.ESTOP_KEY)
        # This coroutine holds the UI loop (it does not yield) until the query was made.
        assert asked.wait(30), "the classroom's e-stop waited for the UI loop"
        await wait_until(pilot, lambda: "bench1 stopped" in log_text(app), what="the answer")
        assert fake.asked == ["bench1"]
        assert log_text(app).count("E-STOP sent to bench1") == 1
        asked.clear()
        press_on_the_input_thread(app, keymap.ESTOP_ALL_KEY)
        assert asked.wait(30), "the classroom's e-stop all waited for the UI loop"
        await wait_until(pilot, lambda: "bench2 stopped" in log_text(app), what="the answers")
        assert fake.asked == ["bench1", None]
        assert log_text(app).count("E-STOP sent to every station") == 1
