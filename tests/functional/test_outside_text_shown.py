"""Issue 25: no markup or control byte from a file, a recording or the command line reaches
the screen as such. A program named `[/]` (in a folder named `[`), a step file that quotes
markup in its error, a `--camera` path with `[/]` in it, a recording whose `/log` lines and
pane states carry ESC and `[@click=...]`: each is shown as its characters (control
characters as their pictures), nothing is read as markup, no action link works, and the
app keeps running.
"""

from __future__ import annotations

from textual.widgets import Static
from textual.widgets._toast import Toast

from app.lab.activity_log import LOG_PANE_NAME
from app.lab.settings import AppSettings
from app.main import make_app
from app.panes.base import LogPane
from rhino.topics.bus import LOG, PANE_STATE, RUN_LISTING
from rhino.topics.messages import LogLine, PaneState, RunListing
from tests.functional.screen_text import screen_text

# What a hostile file says: an OSC that sets the window's title, a BEL, markup that closes
# nothing, an action link (quit), a style.
HOSTILE = "[/]\x1b]2;PWNED\x07 [@click=app.quit]q[/] [b]bold"
# ... and how it must show: every character, ESC and BEL as their pictures.
SHOWN = "[/]␛]2;PWNED␇ [@click=app.quit]q[/] [b]bold"
# A recorded pane message that is valid markup, with an action and a link in it.
ACTING = "[red]refused[/] \x1b]2;PWNED\x07 [@click=app.quit]quit[/] [link='file:///etc/passwd']here[/link]"
TOML_HOSTILE = HOSTILE.replace("\x1b", "\\u001b").replace("\x07", "\\u0007")


def _content_text(widget: Static) -> str:
    """What a Static shows, as plain text."""
    return str(widget.render())


def _log_pane_text(app) -> str:
    """The Log pane's lines as one text without its white space (a long line wraps)."""
    return "".join("".join(strip.text for strip in app.query_one(LogPane).lines).split())


def _squeezed(text: str) -> str:
    return "".join(text.split())


def _actions_on_screen(app) -> list[str]:
    """Every action a click on the screen would run through markup (a `[@click=...]` that worked)."""
    update = app.screen._compositor.render_update(full=True)
    return [str(segment.style.meta["@click"]) for line in update.strips for strip in line for segment in strip
            if segment.style is not None and "@click" in segment.style.meta]


def _hostile_folder(tmp_path):
    """`tmp/[/]x.toml`: a folder named `[` holding `]x.toml`, so its path reads `[/]`."""
    folder = tmp_path / "["
    folder.mkdir()
    return folder


async def test_a_program_named_markup_in_a_path_with_markup_is_shown_as_its_characters(
        make_test_app, wait_for, tmp_path):
    path = _hostile_folder(tmp_path) / "]x.toml"
    path.write_text(f'name = "{TOML_HOSTILE}"\n[[step]]\nkind = "grip"\n')
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.load_program_file(str(path))
        await pilot.pause(0.05)
        assert app.programs.program.name == HOSTILE  # kept as the file says; only its showing is safe
        status = _content_text(app.query_one("#program-status", Static))
        assert f"program: {SHOWN}  (1 steps)" in status
        assert "\x1b" not in screen_text(app) and "\x07" not in screen_text(app)
        assert f"program: {SHOWN}" in screen_text(app)
        await pilot.press("f5")  # the Log pane draws its lines now: the path's [/] is no markup
        await wait_for(pilot, lambda: _squeezed(f"loaded {path} (1 steps)") in _log_pane_text(app), what="the log line")
        assert app.is_running
        assert not _actions_on_screen(app)


async def test_a_program_file_whose_error_quotes_markup_is_refused_with_its_words(
        make_test_app, wait_for, tmp_path):
    path = _hostile_folder(tmp_path) / "]bad.toml"
    path.write_text(f'[[step]]\nkind = "{TOML_HOSTILE}"\n')
    app = make_test_app()
    async with app.run_test(size=(120, 40), notifications=True) as pilot:  # the toasts drawn too
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        app.main_screen.load_program_file(str(path))
        await wait_for(pilot, lambda: app._notifications, what="the refusal")
        (notice,) = app._notifications
        # The notice says what was wrong, quoting the file's text: the toast shows it as such.
        # (the parser quotes the value with repr: its controls as \\x escapes)
        quoted = "'[/]\\x1b]2;PWNED\\x07 [@click=app.quit]q[/] [b]bold'"
        await wait_for(pilot, lambda: app.screen.query(Toast), what="the toast")
        screen_text(app)  # it draws
        assert str(app.screen.query_one(Toast).render()) == (
            f"]bad.toml: step 1: kind: expected one of move, grip, ungrip, soft_home, got {quoted}. "
            "Nothing was changed.")
        assert "Nothing was changed" in notice.message
        assert app.programs.program.name == "untitled"
        await pilot.press("f5")
        await wait_for(pilot, lambda: _squeezed("load failed: ]bad.toml: step 1: kind") in _log_pane_text(app),
                       what="the log line")
        assert _squeezed(quoted) in _log_pane_text(app)
        assert app.is_running and not _actions_on_screen(app)


async def test_a_camera_path_with_markup_starts_the_app_with_a_clear_message(make_test_app, wait_for, tmp_path):
    folder = _hostile_folder(tmp_path)
    camera = str(folder / "]x.png")  # no such image: ".../[/]x.png"
    app = make_test_app(camera=camera)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        await pilot.press("f3")
        problem = app.query_one("#vision-problem", Static)
        await wait_for(pilot, lambda: "no camera" in _content_text(problem), what="the camera's problem")
        assert f"no camera: {camera}: no camera, folder, image or video of that name" in _content_text(problem)
        assert camera in _content_text(app.query_one("#vision-status", Static))
        assert app.is_running
        screen_text(app)  # every layer draws (the notice too)


async def test_a_recording_whose_log_and_pane_states_carry_escapes_and_actions_replays_them_escaped(
        make_test_app, wait_for, tmp_path, config):
    live = make_test_app(record=True, record_dir=tmp_path)
    async with live.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: live.robot.latest is not None, what="first snapshot")
        bus = live.session.bus
        # What a file may hold in place of the app's lines: written onto the bus as they are.
        bus.publish(LOG, LogLine(f"from the file: {HOSTILE}", "info", LOG_PANE_NAME))
        bus.publish(RUN_LISTING, RunListing("program", HOSTILE, ("close gripper",)))  # a program's name
        # A pane's recorded message carries the app's markup by design: a file's may act.
        bus.publish(PANE_STATE, PaneState("hanoi", (("message", ACTING),)))
        # And a line the app wrote itself about a file with [/] in its name.
        live.main_screen.log_line("[red]load failed: " + "\\[/]x.toml" + "[/]")
        await pilot.pause(0.1)
        await pilot.press("ctrl+q")
    (path,) = tmp_path.glob("*.mcap")

    app = make_app(config, AppSettings(record=False), replay=path)
    async with app.run_test(size=(120, 40)) as pilot:
        replay = app.robot.replay
        await wait_for(pilot, lambda: replay.clock.finished, timeout_s=20, what="the replay's end")
        await pilot.press("f5")
        await wait_for(pilot, lambda: "fromthefile" in _log_pane_text(app), what="the replayed line")
        log_text = _log_pane_text(app)
        assert _squeezed(f"from the file: {SHOWN}") in log_text
        assert _squeezed("load failed: [/]x.toml") in log_text  # recorded as the pane showed it, not "load failed: \"
        assert "\x1b" not in log_text and "\x07" not in log_text
        assert f"program: {SHOWN}  (1 steps)" in _content_text(app.query_one("#program-status", Static))
        await pilot.press("f4")
        message = app.query_one("#hanoi-message", Static)
        await wait_for(pilot, lambda: "refused" in _content_text(message), what="the pane state")
        # The app's colour kept; the action and the link dropped, their words shown; ESC a picture.
        assert _content_text(message) == "refused ␛]2;PWNED␇ quit here"
        assert app.is_running and not _actions_on_screen(app)
