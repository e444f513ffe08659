"""The app opens on the simulator, shows the robot model, and quits with ctrl+q."""

from tests.pilot_waits import tap


async def test_app_shows_the_model_and_quits(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        header = str(app.query_one("#session-header").render())
        assert "simulator (mark3)" in header and "motors enabled" in header
        await pilot.press("f2")
        summary = str(app.query_one("#model-summary").render())
        assert "Rhino XR-4" in summary and "22.86" in summary and "hard home" in summary
        await pilot.press("ctrl+q")
        await pilot.pause()
    assert app.return_code == 0


async def test_help_screen_lists_the_key_map(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("question_mark")
        await pilot.pause()
        assert app.screen.__class__.__name__ == "HelpScreen"
        await pilot.press("escape")
        await pilot.pause()
        assert app.screen.__class__.__name__ != "HelpScreen"


async def test_the_session_is_recorded_and_the_path_shown_and_printed(make_test_app, wait_for, tmp_path):
    from recordings.reader import Recording

    app = make_test_app(record=True, record_dir=tmp_path)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        header = str(app.query_one("#session-header").render())
        (part,) = tmp_path.glob("*.mcap.part")
        name = part.name.removesuffix(".part")
        assert header.rstrip().endswith(name)  # the name always shows; the folders as room allows
        assert any(str(tmp_path / name) in line for line in app.activity.lines)  # the whole path in the log
        await tap(pilot, "a", "a")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 20)
        await pilot.pause(0.2)
        await pilot.press("ctrl+q")
    files = list(tmp_path.glob("*.mcap"))
    assert len(files) == 1
    assert app.exit_message == f"rhino-lab: recorded this session in {files[0]}"
    with Recording.open(files[0]) as rec:
        topics = rec.summary.topics
        for topic in ("/rhino/encoders", "/robot/joint_states", "/tf", "/rhino/command", "/rhino/pendant",
                      "/sim/world", "/sim/scene", "/log"):
            assert topics[topic].count > 0, topic
        pendant = [m for m in rec.iter_messages(["/rhino/pendant"])]
        assert len(pendant) == 2


async def test_quit_with_unsaved_steps_asks_first(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("l", "enter")
        await wait_for(pilot, lambda: len(app.programs.program.steps) == 1)
        await pilot.press("ctrl+q")
        await pilot.pause(0.2)
        assert app.screen.__class__.__name__ == "ConfirmScreen"
        await pilot.press("enter")  # the default answer keeps the work
        await pilot.pause(0.2)
        assert app.is_running and len(app.programs.program.steps) == 1
        await pilot.press("ctrl+q")
        await pilot.pause(0.2)
        await pilot.press("y")
        await pilot.pause(0.2)
    assert app.return_code == 0


async def test_the_header_keeps_the_recording_file_name_visible_at_120_columns(make_test_app, wait_for):
    app = make_test_app()
    deep = "/srv/lab/" + "/".join(f"folder-{i:02d}" for i in range(12)) + "/rhino-20261216-161404.mcap"
    async with app.run_test(size=(120, 40)) as pilot:
        header = app.query_one("#session-header")
        header.recording = deep
        await pilot.pause()
        shown = str(header.render())
        assert len(shown) <= 120
        assert shown.rstrip().endswith("rhino-20261216-161404.mcap") and "E-STOP" not in shown
