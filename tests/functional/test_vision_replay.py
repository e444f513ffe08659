"""The Vision pane in a replay shows what it showed live (issue 15, part V).

A live session (simulator camera, a calibration, a chosen noise threshold and
colour mode) is recorded; its replay, started with ANOTHER calibration file in
the settings (the user's current one), is sought to a noted moment: the
pane's status (source line, threshold, objects, noise numbers, modes), its
object table (with the world points) and its calibration line are the live
ones, not recomputed from the JPEG frames nor mapped with today's calibration.
"""

from app.lab.settings import AppSettings
from app.main import make_app
from app.panes.vision import VisionPane
from vision.calibration.file import new_calibration, save_calibration
from vision.calibration.world import fit_lab_model
from vision.sim_view import table_camera


def _calibration(config, shift_x_cm: float):
    camera = table_camera(config.scene)
    world = [(25.0, -10.0), (45.0, -10.0), (25.0, 30.0), (45.0, 30.0)]
    pixels = [tuple(float(v) for v in camera.world_to_image(x, y)) for x, y in world]
    fit = fit_lab_model(pixels, [(x + shift_x_cm, y) for x, y in world], camera.rows_px, camera.cols_px)
    return new_calibration(fit, camera.rows_px, camera.cols_px, block_top_cm=config.scene.block_size_cm)


def _shown(app) -> dict:
    pane = app.query_one(VisionPane)
    table = app.query_one("#vision-objects")
    return {
        "status": str(app.query_one("#vision-status").render()),
        "objects": [tuple(str(c) for c in table.get_row_at(i)) for i in range(table.row_count)],
        "calibration": str(app.query_one("#vision-calibration").render()),
        "histogram": str(app.query_one("#vision-histogram").render()),
        "noise field": app.query_one("#vision-min-area").value,
        "shown": pane.shown_count > 0,
    }


async def test_the_vision_pane_replays_what_it_showed_live(make_test_app, wait_for, tmp_path, config):
    recorded_cal, current_cal = tmp_path / "recorded.toml", tmp_path / "current.toml"
    save_calibration(_calibration(config, 0.0), recorded_cal)
    save_calibration(_calibration(config, 80.0), current_cal)  # the user's calibration today
    live = make_test_app(record=True, record_dir=tmp_path, calibration_path=recorded_cal)
    async with live.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: live.robot.latest is not None)
        await pilot.press("f3")
        await wait_for(pilot, lambda: live.query_one("#vision-objects").row_count > 0, what="camera frames")
        # Colour mode on, the noise threshold chosen by hand (the actions of "c" and "+": a key
        # press waits for the app to be idle, which it is not while the camera runs).
        vision = live.query_one(VisionPane)
        vision.action_toggle_color()
        vision.action_min_area(1)
        vision.action_min_area(1)
        await wait_for(pilot, lambda: "colour mode on" in _shown(live)["status"], what="colour mode")
        await pilot.pause(0.5)  # frames made with the new settings
        # The camera's next frame must not change the text between noting it and its time.
        live.main_screen.camera.pause()
        await pilot.pause(0.2)
        t_ns, expected = live.robot.session.bus.clock_ns(), _shown(live)
        await pilot.press("ctrl+q")
        await pilot.pause(0.2)
        if type(live.screen).__name__ == "ConfirmScreen":
            await pilot.press("y")
    assert "(auto)" not in expected["status"] and "colour mode on" in expected["status"]
    assert "x_w" not in expected["objects"][0] and expected["objects"][0][5].strip() != "-"
    (path,) = tmp_path.glob("*.mcap")

    app = make_app(config, AppSettings(record=False, calibration_path=current_cal), replay=path)
    async with app.run_test(size=(120, 40)) as pilot:
        app.robot.replay.clock.pause()
        await pilot.press("f3")
        app.robot.replay.seek_to(t_ns)
        await wait_for(pilot, lambda: _shown(app)["shown"], what="the recorded frame")
        await pilot.pause(0.3)
        got = _shown(app)
        assert got == expected
        assert "replay" not in got["status"]
        app.query_one(VisionPane).action_toggle_color()  # the pane's own key: the recorded settings stay
        await pilot.pause(0.2)
        assert _shown(app)["status"] == expected["status"]
        assert "this is a replay" in str(app.query_one("#vision-problem").render())
