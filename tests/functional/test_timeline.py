"""The replay's timeline, its footer and the joint-angle plot, driven with Pilot."""

from textual import events
from textual.widgets import Footer
from textual.widgets._footer import FooterKey
from textual_plot import PlotWidget

from app.lab.settings import AppSettings
from app.main import make_app
from app.widgets.joint_plot import JointPlot
from app.widgets.replay_footer import ReplayFooter
from app.widgets.timeline import Timeline
from tests.functional.timeline_recording import MARKERS_S, T0, S, write_timeline_recording
from tests.pilot_waits import tap


def replay_app(config, tmp_path):
    return make_app(config, AppSettings(record=False, camera="off"), replay=write_timeline_recording(tmp_path / "session.mcap"))


def offset_s(app) -> float:
    return round((app.robot.replay.clock.position_ns - T0) / S, 2)


def footer_labels(app) -> list[str]:
    return [key.description for key in app.query(FooterKey)]


async def test_the_timeline_shows_the_markers_jumps_between_them_and_the_replay_footer(config, tmp_path, wait_for):
    app = replay_app(config, tmp_path)
    async with app.run_test(size=(120, 40)) as pilot:
        screen = app.main_screen
        timeline = app.query_one(Timeline)
        await wait_for(pilot, lambda: len(timeline.markers) == len(MARKERS_S), what="the markers read")
        assert [(round((m.time_ns - T0) / S, 2), m.kind) for m in timeline.markers] == MARKERS_S
        await pilot.press("ctrl+t")  # pause
        app.robot.replay.seek_to(T0)
        await pilot.press("m")
        assert offset_s(app) == 2.0
        # Just after the marker's message: the panes show what it did (the program started).
        await wait_for(pilot, lambda: screen.followed.player is not None
                       and screen.followed.player.state.value == "running", what="the run started")
        await pilot.press("m", "m")
        assert offset_s(app) == 5.0  # the e-stop's key and its log line: one marker
        assert any("E-STOP" in str(n.message) for n in app._notifications)
        await pilot.press("M")
        assert offset_s(app) == 4.0
        await pilot.pause(0.3)  # the timeline follows the playhead
        timeline = app.query_one(Timeline)
        text = timeline.render().plain
        markers_line, bar_line = text.split("\n")
        for symbol in "P!xhk":
            assert symbol in markers_line
        assert "0:04.0" in bar_line and "0:10.0" in bar_line  # the playhead's time, the length
        # The e-stop's symbol stands over its time on the bar.
        column = markers_line.index("!")
        assert abs(timeline.time_at(column) - (T0 + 5 * S)) < S * 10 / timeline.bar_width
        # A click on the bar seeks there.
        await pilot.click(Timeline, offset=(column, 1))
        assert abs(offset_s(app) - 5.0) < 10 / timeline.bar_width
        # Past the last marker: a notice, nothing moves.
        app.robot.replay.seek_to(T0 + 9_500_000_000)
        await pilot.press("m")
        assert offset_s(app) == 9.5
        assert any("no marker after the playhead" in str(n.message) for n in app._notifications)
        # The footer shows the replay's keys, not the pendant's, whatever pane is shown.
        assert app.query_one(Footer).__class__ is ReplayFooter
        await wait_for(pilot, lambda: footer_labels(app), what="the footer")
        labels = footer_labels(app)
        for label in ("Play/pause", "-5 s", "+5 s", "Slower", "Faster", "Step", "Next mark", "Prev mark", "Plot"):
            assert label in labels
        assert "Hard home" not in labels and "Learn" not in labels and "Play" not in labels
        await pilot.press("f5")
        await wait_for(pilot, lambda: app.query_one("#panes").active == "log", what="the Log pane")
        assert "Play/pause" in footer_labels(app) and "Hard home" not in footer_labels(app)


async def test_the_window_zooms_and_the_plot_in_replay_shows_it_and_the_playhead(config, tmp_path, wait_for):
    app = replay_app(config, tmp_path)
    async with app.run_test(size=(120, 40)) as pilot:
        plot = app.query_one(JointPlot)
        await wait_for(pilot, lambda: plot.replay_series is not None, what="the joint angles read")
        assert not plot.display
        await pilot.press("ctrl+t")
        # The window zooms around the playhead: `}`, `{` and the mouse wheel.
        replay = app.robot.replay
        replay.seek_to(T0 + 5 * S)
        await pilot.press("right_curly_bracket")  # }
        assert replay.window_ns() == (T0 + int(2.5 * S), T0 + int(7.5 * S))
        await pilot.pause(0.3)
        timeline = app.query_one(Timeline)
        markers_line, bar_line = timeline.render().plain.split("\n")
        assert "0:02.5-0:07.5 of 0:10.0" in bar_line
        assert "P" in markers_line and "k" not in markers_line  # the pick at 9 s is outside
        # The wheel zooms out (Pilot has no wheel: the event the terminal's wheel makes).
        timeline.post_message(events.MouseScrollDown(timeline, 20, 1, 0, 1, 0, False, False, False))
        await pilot.pause(0.1)
        assert replay.window_ns() == (T0, T0 + 10 * S)
        await pilot.press("left_curly_bracket")  # no further than the whole recording
        assert replay.window_ns() == (T0, T0 + 10 * S)
        await pilot.press("ctrl+g")
        await wait_for(pilot, lambda: plot.draws >= 1, what="a plot")
        widget = plot.query_one(PlotWidget)
        assert len(widget._datasets) == 5  # the five joints
        assert widget._datasets[0].y.max() == 50.0  # theta1's ramp, whole
        assert abs(widget._v_lines[0].x - offset_s(app)) < 0.1  # the playhead
        # A smaller window: the plot shows only it.
        app.robot.replay.set_window_ns(T0 + 2 * S, T0 + 4 * S)
        await wait_for(pilot, lambda: widget._datasets and widget._datasets[0].x.max() <= 4.0,
                       what="the window plotted")
        assert widget._datasets[0].x.min() >= 2.0
        # Redraws are throttled: a new playhead right after a draw waits (a throttle
        # longer than any stall of a loaded machine, so the check does not race it).
        plot.min_redraw_s = 3600.0
        plot.draw(force=True)  # a draw now, whatever the timer did
        draws = plot.draws
        app.robot.replay.seek_to(T0 + 3 * S)
        plot.draw()
        assert plot.draws == draws
        plot.draw(force=True)  # forced (a seek, a new window) it draws at once
        assert plot.draws == draws + 1
        await pilot.press("ctrl+g")
        assert not plot.display


async def test_live_there_is_no_timeline_and_the_plot_follows_the_arm(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        assert not app.query(Timeline) and not app.query(ReplayFooter)
        await wait_for(pilot, lambda: "Hard home" in footer_labels(app), what="the live footer")
        plot = app.query_one(JointPlot)
        await pilot.press("ctrl+g")
        assert plot.display
        await tap(pilot, "a", "a")
        history = plot.history
        await wait_for(pilot, lambda: len(history.series()) >= 2 and plot.draws >= 2, what="the jogs plotted")
        widget = plot.query_one(PlotWidget)
        assert widget._datasets[0].x.max() <= 0.0  # seconds before now
        await pilot.press("ctrl+g")
        assert not plot.display
        draws = plot.draws
        await pilot.press("a")
        await pilot.pause(0.6)
        assert plot.draws == draws  # hidden: no redraws
        await pilot.press("m")  # live: markers are a replay's
        assert any("rhino-lab replay FILE" in str(n.message) for n in app._notifications)

