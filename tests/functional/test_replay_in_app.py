"""A recorded session opens in the app and plays back into the same views."""

from app.lab.settings import AppSettings
from app.main import make_app
from tests.pilot_waits import tap


async def test_a_recording_replays_in_the_app(make_test_app, wait_for, tmp_path, config):
    live = make_test_app(record=True, record_dir=tmp_path)
    async with live.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: live.robot.latest is not None)
        await tap(pilot, "a", "a", "a")
        await wait_for(pilot, lambda: live.robot.latest.status.counts["F"] == 30)
        await pilot.pause(0.3)
        await pilot.press("ctrl+q")
    (path,) = tmp_path.glob("*.mcap")

    app = make_app(config, AppSettings(record=False), replay=path)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None and app.robot.latest.status.counts["F"] == 30,
                       timeout_s=10, what="the recorded jogs replayed")
        # The screen follows within a redraw period.
        await wait_for(pilot, lambda: app.query_one("#motor-table").get_cell("F", "counts") == "30",
                       what="the readout")
        assert "replay" in str(app.query_one("#session-header").render())
        assert app.robot.latest.truth is not None and app.robot.latest.truth.blocks
        # Robot actions are refused: nothing is sent.
        await pilot.press("a")
        await wait_for(pilot, lambda: any(n.title == "Replay: no robot" for n in app._notifications))
        assert [n.message for n in app._notifications][-1] == (
            f"jog F +10: replaying {path.name}; nothing is sent to a robot")
        # The replayed program is shown, not played: p says so (not "the program is empty").
        await pilot.press("p")
        await wait_for(pilot, lambda: app._notifications and list(app._notifications)[-1].message.startswith(
            "program play: replaying"), what="the play refused")
        # From the start, slowly: the 2.2 s recording must not reach its end before the pause
        # (on a loaded machine the presses above can take that long; "at the end" is not "paused").
        replay = app.robot.replay
        replay.clock.set_rate(0.1)
        replay.seek_to(replay.clock.start_ns)
        if not replay.clock.playing:
            replay.toggle_play()
        await pilot.press("ctrl+t")  # pause
        assert not app.robot.replay.clock.playing
        replay.clock.set_rate(1.0)  # the rate keys below step from 1x
        # At 80 columns the header still shows the clock and the state (the file's name is cut).
        await pilot.resize_terminal(80, 24)
        await pilot.pause(0.4)
        assert "paused" in str(app.query_one("#session-header").render())[:80]
        await pilot.press("greater_than_sign")
        assert app.robot.replay.clock.rate == 2.0
    assert not list(tmp_path.glob("*.part"))


async def test_replaying_a_broken_file_is_refused_with_a_message(tmp_path, capsys):
    from app.cli import main

    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    assert main(["replay", str(bad)]) == 2
    assert "bad.mcap: not an MCAP file" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.mcap")]) == 2
    assert "missing.mcap: cannot read the recording: No such file or directory" in capsys.readouterr().err
