"""The app opens on the simulator, shows the robot model, and quits with ctrl+q."""


async def test_app_shows_the_model_and_quits(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.latest is not None)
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
