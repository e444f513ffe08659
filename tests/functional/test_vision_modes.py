"""The Vision pane's modes: threshold mode, objects filter, learned background, dropped ones, block edge.

The camera worker is the app's own, but never started: each test shows a fixed
frame of the simulated world (analysed with the parameters the camera holds),
so what the keys send is read back from the camera's parameters.
"""

import dataclasses

import cv2
import numpy as np
import pytest
from textual.widgets import DataTable, Static

from app.lab.camera import CameraWorker
from app.panes.vision import VisionPane
from app.widgets.image_view import ImageView, pixel_to_cell
from vision.background import default_background_path
from vision.calibration.file import new_calibration, save_calibration
from vision.calibration.world import fit_lab_model
from vision.objects import DroppedObject
from vision.pipeline import analyze
from vision.sim_view import SimulatedView, table_camera
from vision.sources import SyntheticCamera


@pytest.fixture(autouse=True)
def idle_camera(monkeypatch):
    """The camera is made and takes parameters, but reads no frames (the test shows them)."""
    monkeypatch.setattr(CameraWorker, "start", lambda self: None)


def frame(app):
    view = SimulatedView(app.robot.controller.simulator, app.config)
    return SyntheticCamera(view.scene, seed=1).read().image


async def show_frame(app, pilot, image=None):
    """One frame through the pipeline with the camera's parameters, shown in the pane."""
    image = frame(app) if image is None else image
    vp = app.query_one(VisionPane)
    vp.show_result(analyze(image, app.main_screen.camera.params))
    await pilot.pause()  # the pane's VisionControl messages reach the camera
    return vp


def text(app, selector) -> str:
    return str(app.query_one(selector, Static).render())


async def test_the_keys_send_the_threshold_mode_the_filter_and_a_learned_background(make_test_app):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        camera = app.main_screen.camera
        vp = await show_frame(app, pilot)
        assert (camera.params.threshold_mode, camera.params.objects, camera.params.background) == (
            "otsu", "any", None)
        table = app.query_one("#vision-objects", DataTable)
        assert table.border_title == "global Otsu, any objects"
        await pilot.press("t")
        assert camera.params.threshold_mode == "adaptive"
        assert "threshold adaptive (t)" in text(app, "#vision-status")
        await pilot.press("t")  # no background learned: back to the lab's
        assert camera.params.threshold_mode == "otsu"
        assert "learn the background first" in text(app, "#vision-background")
        await pilot.press("o")
        assert camera.params.objects == "blocks" and "objects blocks (o)" in text(app, "#vision-status")
        # Learn: the shown frame is the empty table's, used at once and saved.
        path = default_background_path()
        assert not path.parent.exists()
        await pilot.press("B")
        assert camera.params.background is not None and camera.params.background.learned
        assert np.array_equal(camera.params.background.image_bgr, vp.result.color)
        assert np.array_equal(cv2.imread(str(path)), vp.result.color)
        assert [p.name for p in path.parent.iterdir()] == ["background.png"]  # no temporary left
        assert "background: learned 640x480, saved" in text(app, "#vision-background")
        await pilot.press("t", "t")
        assert camera.params.threshold_mode == "background"
        await show_frame(app, pilot)
        assert table.border_title == "background difference, blocks"
        await pilot.press("t")
        assert camera.params.threshold_mode == "otsu"


async def test_a_saved_background_is_used_if_it_fits_the_frames(make_test_app):
    path = default_background_path()
    path.parent.mkdir(parents=True)
    image = np.full((480, 640, 3), (190, 200, 210), np.uint8)
    cv2.imwrite(str(path), image)
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        assert app.main_screen.camera.params.background is None  # not before a frame shows the size
        await show_frame(app, pilot, image)
        background = app.main_screen.camera.params.background
        assert background is not None and np.array_equal(background.image_bgr, image)
        assert "background: loaded 640x480" in text(app, "#vision-background")
        await pilot.press("t", "t")
        assert app.main_screen.camera.params.threshold_mode == "background"


@pytest.mark.parametrize("bad", ["small", "broken"])
async def test_a_saved_background_that_does_not_fit_or_load_is_not_used(make_test_app, bad):
    path = default_background_path()
    path.parent.mkdir(parents=True)
    if bad == "small":
        cv2.imwrite(str(path), np.full((240, 320, 3), 200, np.uint8))
    else:
        path.write_bytes(b"\x89PNG not really")
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        await show_frame(app, pilot)
        line = text(app, "#vision-background")
        if bad == "small":
            assert f"background not used: the saved background {path} is 320x240 pixels, the frame 640x480" in line
        else:
            assert "background not loaded: " in line and "not an image" in line
        assert app.main_screen.camera.params.background is None
        await pilot.press("t", "t")
        assert app.main_screen.camera.params.threshold_mode == "otsu"  # never the background mode
    assert path.exists()  # the file is left as it was


async def test_the_table_lists_the_dropped_ones_greyed_with_their_reason(make_test_app):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        vp = app.query_one(VisionPane)
        result = analyze(frame(app), app.main_screen.camera.params)
        shadow = DroppedObject(0, 0, 9000, (200.0, 300.0), (150, 250, 250, 350), "shadow")
        cable = DroppedObject(0, 0, 4000, (100.0, 300.0), (90, 100, 110, 500), "elongated")
        vp.show_result(dataclasses.replace(result, rejected=(shadow, cable)))
        await pilot.pause()
        table = app.query_one("#vision-objects", DataTable)
        assert table.row_count == result.object_count + 2
        rows = [[str(cell) for cell in table.get_row_at(i)] for i in range(table.row_count)]
        assert "shadow" in rows[result.object_count][5] and "grey50" in rows[result.object_count][5]
        assert "elongated" in rows[result.object_count + 1][5]
        assert "dropped: 1 elongated, 1 shadow" in text(app, "#vision-status")
        # A click on the shadow says why it is no object.
        view = app.query_one("#view-objects", ImageView)
        assert vp.result.object_at(200, 300) is None
        x, y = pixel_to_cell(view.fit, 200, 300)
        await pilot.click(view, offset=(x + 1, y + 1), button=2)  # middle: a report, no pick
        assert "dropped (shadow), 9000 px" in text(app, "#vision-click")
        # Enter on a dropped row picks nothing.
        table.focus()
        table.move_cursor(row=result.object_count)
        await pilot.press("enter")
        assert vp.pick_line == ""


async def test_the_calibration_gives_the_blocks_edge_in_pixels(make_test_app, config, tmp_path):
    camera = table_camera(config.scene)
    world = [(25.0, -10.0), (45.0, -10.0), (25.0, 30.0), (45.0, 30.0)]
    fit = fit_lab_model([camera.world_to_image(x, y) for x, y in world], world, 480, 640)
    path = tmp_path / "calibration.toml"
    save_calibration(new_calibration(fit, 480, 640, block_top_cm=config.scene.block_size_cm), path)
    app = make_test_app(calibration_path=path)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        edge = app.main_screen.camera.params.block_edge_px
        assert edge == pytest.approx(fit.camera.beta_px_per_cm * config.scene.block_size_cm)
        await show_frame(app, pilot)
        assert app.main_screen.camera.params.block_edge_px == pytest.approx(edge)
        # Frames of another size than the calibration's: no block size from it.
        await show_frame(app, pilot, np.full((240, 320, 3), 230, np.uint8))
        assert app.main_screen.camera.params.block_edge_px is None


async def test_a_background_that_cannot_be_saved_is_used_and_the_message_says_so(
        make_test_app, monkeypatch, tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the config folder would be")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(blocker))
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        await show_frame(app, pilot)
        await pilot.press("B")
        assert app.main_screen.camera.params.background.learned
        assert "not saved: " in text(app, "#vision-background")
    assert blocker.read_text() == "a file where the config folder would be"
