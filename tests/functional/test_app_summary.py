"""The app opens on the robot model summary and quits with q."""

from app.main import make_app


async def test_app_shows_the_model_and_quits_with_q(config):
    app = make_app(config)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause()
        assert "Rhino XR-4" in str(app.query_one("#robot-name").render())
        assert app.query_one("#dh-table").row_count == 5
        assert app.query_one("#motor-table").row_count == 5
        assert "Hard home" in str(app.query_one("#home-pose").render())
        await pilot.press("q")
        await pilot.pause()
    assert app.return_code == 0
