"""The lens calibration wizard on the simulator's chessboard: capture, calibrate, drop, save."""

import pytest
from textual.widgets import DataTable, Input

from tests.functional.wizard_frames import POLL_S


@pytest.fixture(autouse=True)
def _config_in_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


async def open_wizard(pilot, wait_for):
    from app.screens.intrinsics_wizard import IntrinsicsWizard

    await wait_for(pilot, lambda: pilot.app.robot.latest is not None, 10, "the first snapshot")
    await pilot.press("ctrl+b")
    await wait_for(pilot, lambda: isinstance(pilot.app.screen, IntrinsicsWizard), 5, "the wizard")
    return pilot.app.screen


async def test_views_of_the_simulated_board_recover_the_camera(make_test_app, wait_for):
    from rhino.topics.bus import CAMERA_IMAGE
    from vision.calibration.file import default_calibration_path, load_calibration

    app = make_test_app(poll_s=POLL_S)
    frames = []
    app.session.bus.subscribe(CAMERA_IMAGE, lambda env: env.message.captured and frames.append(env.message))
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        truth = wizard.board_scene.intrinsics
        assert wizard.corners is not None and len(wizard.corners) == 54
        await pilot.press("k")
        assert "needs at least" in wizard.fit_problem  # no views yet
        for _ in range(10):
            await pilot.press("space")
        assert len(wizard.views) == 10 and wizard.board_scene.pose_index == 10  # each capture moved on
        assert all(v.path is not None and v.path.read_bytes()[:4] == b"\x89PNG" for v in wizard.views)
        assert len(frames) == 10  # on the bus, as captured (PNG) frames
        assert "[" in str(wizard.query_one("#lens-coverage").render())
        await pilot.press("k")
        fit = wizard.fit
        assert fit is not None
        assert fit.intrinsics.focal_px[0] == pytest.approx(truth.focal_px[0], rel=0.01)
        assert fit.intrinsics.focal_px[1] == pytest.approx(truth.focal_px[1], rel=0.01)
        assert "◀ worst" in str(wizard.query_one("#lens-views", DataTable).get_row_at(fit.worst_view))
        # Drop the worst view: the fit is rerun without it; x again takes it back.
        worst = fit.worst_view
        wizard.query_one("#lens-views", DataTable).move_cursor(row=worst)
        await pilot.press("x")
        assert worst not in wizard.fit.views and len(wizard.fit.views) == 9
        await pilot.press("x")
        assert len(wizard.fit.views) == 10
        await pilot.press("ctrl+s")
        await pilot.pause()
        saved = load_calibration(default_calibration_path())
        assert saved.intrinsics.focal_px[0] == pytest.approx(fit.intrinsics.focal_px[0])


async def test_dropping_every_view_is_refused_with_the_reason(make_test_app, wait_for):
    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        for _ in range(4):
            await pilot.press("space")
        await pilot.press("k")
        assert wizard.fit is not None
        table = wizard.query_one("#lens-views", DataTable)
        for row in range(4):
            table.move_cursor(row=row)
            await pilot.press("x")
        assert wizard.fit is None and "0 views" in wizard.fit_problem
        assert "0 views" in str(wizard.query_one("#lens-result").render())
        await pilot.press("ctrl+s")
        await pilot.pause()
        from vision.calibration.file import default_calibration_path

        assert not default_calibration_path().exists()


async def test_a_bad_board_is_refused_and_a_new_one_asks_before_dropping_views(make_test_app, wait_for):
    from app.screens.confirm import ConfirmScreen

    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        field = wizard.query_one("#lens-board", Input)
        field.value = "9by6"
        field.focus()
        await pilot.press("enter")
        assert "is not COLSxROWS" in str(wizard.query_one("#lens-board-status").render())
        assert (wizard.board.inner_cols, wizard.board.inner_rows) == (9, 6)
        wizard.query_one("#lens-views", DataTable).focus()
        await pilot.press("space")
        assert len(wizard.views) == 1
        field.value = "7x5"
        field.focus()
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, ConfirmScreen), 5, "the question")
        await pilot.press("n")
        await pilot.pause()
        assert len(wizard.views) == 1 and wizard.board.inner_cols == 9
        field.focus()
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, ConfirmScreen), 5, "the question")
        await pilot.press("y")
        await pilot.pause()
        assert wizard.views == [] and (wizard.board.inner_cols, wizard.board.inner_rows) == (7, 5)


async def test_no_board_in_view_captures_nothing(make_test_app, wait_for):
    import numpy as np

    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.show_frame(np.full((480, 640, 3), 128, np.uint8))
        await pilot.press("space")
        assert wizard.views == []
        assert "no 9x6 board in view" in str(wizard.query_one("#lens-detect").render())
