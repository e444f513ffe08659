"""The Vision pane on the simulator's synthetic camera: objects, noise threshold, clicks, sources, bus."""

import cv2
import numpy as np
import pytest
from textual.widgets import ContentSwitcher, DataTable, Static

from app.lab.camera import camera_plan
from app.panes.vision import VisionPane
from app.widgets.image_view import ImageView, cell_to_pixel, pixel_to_cell
from recordings.reader import open_recording
from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS
from vision.pipeline import analyze
from vision.sim_view import SimulatedView


def pane(app) -> VisionPane:
    return app.query_one(VisionPane)


async def open_vision(app, pilot, wait_for):
    await pilot.press("f3")
    await wait_for(pilot, lambda: pane(app).result is not None, what="a processed frame")
    return pane(app)


async def open_vision_held(app, pilot, wait_for):
    """The Vision pane on one frame, the camera held still: a test of what the pane does with a
    frame (clicks, the walk-through) need not wait for the UI to draw ten frames a second."""
    vp = await open_vision(app, pilot, wait_for)
    app.main_screen.camera.pause()
    await pilot.pause(0.2)  # a frame in flight lands
    return vp


def expected_centroids(app):
    """Where the truth says each visible block's peg is in the image, by colour."""
    sim = app.robot.controller.simulator
    view = SimulatedView(sim, app.config)
    truth = sim.ground_truth()
    tops = {}
    for block in sorted(truth.blocks, key=lambda b: b.position_world_cm[2]):
        tops[block.position_world_cm[:2]] = block  # the top of a stack is what shows
    return {
        b.colour: tuple(float(v) for v in view.camera.world_to_image(*b.position_world_cm[:2]))
        for b in tops.values()
    }


def matching(result, rc, tol_px=1.5):
    return [o for o in result.objects
            if abs(o.centroid_rc[0] - rc[0]) <= tol_px and abs(o.centroid_rc[1] - rc[1]) <= tol_px]


async def test_the_pane_finds_the_blocks_of_the_simulated_world(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        expected = expected_centroids(app)
        assert set(expected) == {"red", "yellow", "orange"}  # the tower shows its top block
        result = vp.result
        # The dark blocks are found where the truth puts them; the pale yellow one
        # is lost against the white board by a grey threshold...
        assert len(matching(result, expected["red"])) == 1
        assert len(matching(result, expected["orange"])) == 1
        assert matching(result, expected["yellow"]) == []
        table = app.query_one("#vision-objects", DataTable)
        assert table.row_count == result.object_count
        assert f"objects {result.object_count}" in str(app.query_one("#vision-status", Static).render())
        # ... and found in colour mode.
        await pilot.press("c")
        await wait_for(pilot, lambda: vp.result.params.color_mode, what="a colour-mode frame")
        assert len(matching(vp.result, expected["yellow"])) == 1
        assert "colour mode on" in str(app.query_one("#vision-status", Static).render())
        # The four views hold the lab's four images of the same frame.
        # The pane's keys are in the footer while it has the focus.
        shown = {b.binding.description for b in app.screen.active_bindings.values() if b.binding.show}
        assert {"Noise +", "Noise -", "Auto noise", "ROI", "Colour mode", "Walk-through"} <= shown
        views = {v.view: v.image for v in app.query(ImageView)}
        assert views["gray"].ndim == 2 and views["color"].shape == (480, 640, 3)
        assert set(np.unique(views["thresholded"]).tolist()) <= {0, 255}


async def test_a_frame_processed_before_a_new_noise_threshold_is_shown_with_it(make_test_app, wait_for):
    # The camera thread may deliver a frame it processed with the old threshold
    # after the user typed a new one: the count must not flick back.
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        vp = pane(app)
        camera = camera_plan("synthetic", app.robot.controller.simulator, app.config).open()
        stale = analyze(camera.read().image)
        camera.close()
        areas = sorted(o.area_px for o in stale.objects)
        cut = (areas[0] + areas[1]) // 2
        vp.apply_min_area(cut)
        vp.show_result(stale)
        assert vp.result.params.min_area_px == cut
        assert vp.result.object_count == stale.object_count - 1


async def test_the_noise_threshold_changes_the_object_count(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        auto = vp.result
        assert auto.min_area_auto
        areas = sorted(o.area_px for o in auto.objects)
        field = app.query_one("#vision-min-area")
        # Between the smallest object and the next: one fewer object.
        cut = (areas[0] + areas[1]) // 2
        field.focus()
        await pilot.pause()  # focus is applied later: a frame meanwhile would rewrite the field
        field.value = str(cut)
        await pilot.press("enter")
        assert vp.result.object_count == auto.object_count - 1  # at once, on the shown frame
        await wait_for(pilot, lambda: vp.result.params.min_area_px == cut, what="camera uses it")
        assert vp.result.object_count == auto.object_count - 1
        app.main_screen.camera.pause()  # the rest is on the shown frame: no new ones needed
        await pilot.pause(0.2)
        # 1 px: every pegboard hole is an object too.
        field.focus()
        await pilot.pause()
        field.value = "1"
        await pilot.press("enter")
        assert vp.result.object_count > auto.object_count + 50
        # + raises it by half again; a for automatic gives the first count back.
        await pilot.press("plus")
        assert vp.result.min_area_px == 2 and not vp.result.min_area_auto
        await pilot.press("a")
        assert vp.result.min_area_auto and vp.result.object_count == auto.object_count
        # A bad value is refused with a message; nothing changes.
        field.focus()
        await pilot.pause()
        field.value = "-5"
        await pilot.press("enter")
        assert "not a pixel count" in str(app.query_one("#vision-problem", Static).render())
        assert vp.result.min_area_auto


async def test_a_click_reports_the_pixel_and_the_object_under_it(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision_held(app, pilot, wait_for)
        result = vp.result
        view = app.query_one("#view-objects", ImageView)
        fit = view.fit
        obj = result.objects[0]
        r0, c0, r1, c1 = obj.bbox_rc
        # A cell whose centre falls on the object (its centre pixel is the peg's hole).
        cell = next(
            pixel_to_cell(fit, r, c)
            for r in range(r0, r1 + 1)
            for c in range(c0, c1 + 1)
            if result.object_at(*cell_to_pixel(fit, *pixel_to_cell(fit, r, c))) == obj
        )
        row, col = cell_to_pixel(fit, *cell)
        assert r0 <= row <= r1 and c0 <= col <= c1
        await pilot.click("#view-objects", offset=(cell[0] + 1, cell[1] + 1))  # +1: the border
        await pilot.pause()
        assert f"(row {row}, col {col}): object {obj.id} " in vp.last_click
        # Every view marks the pixel, on the cell that was clicked.
        assert all(v.marker_rc == (row, col) for v in app.query(ImageView))
        assert view.render_line(cell[1]).text[cell[0]] == "╋"
        # A corner of the colour view is the table, outside the ROI: background.
        await pilot.click("#view-color", offset=(1 + fit.x0, 1 + fit.y0))
        await pilot.pause()
        assert vp.last_click.startswith("colour (row ") and vp.last_click.endswith("background")
        # The click chose the walk-through crop; w shows the two scans.
        await pilot.press("w")
        assert app.query_one("#vision-switcher", ContentSwitcher).current == "vision-walk"
        text = str(app.query_one("#vision-walk-text", Static).render())
        assert "after scan one" in text and "after scan two" in text
        await pilot.press("w")
        assert app.query_one("#vision-switcher", ContentSwitcher).current == "vision-views"


async def test_the_walkthrough_of_the_default_crop_notes_equivalences(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision_held(app, pilot, wait_for)
        await pilot.press("w")
        text = str(app.query_one("#vision-walk-text", Static).render())
        # Through the peg hole: two arms get two labels and meet below the hole.
        assert " 0 equivalences" not in text and "joins" in text
        assert vp.crop_center_rc is None  # the default crop: no click yet
        # Issue 15: the arrows move the crop; a click on a scan centres it there.
        r0, c0, r1, c1 = vp.walk_crop
        assert (r1 - r0 + 1, c1 - c0 + 1) == (16, 18)  # 78 columns left of the side panel
        await pilot.press("right", "down")
        assert vp.walk_crop[:2] == (r0 + 4, c0 + 4)
        assert f"crop rows {r0 + 4}-" in str(app.query_one("#vision-walk-text", Static).render())
        await pilot.click("#vision-walk-text", offset=(0, 2))  # the first scan's top-left pixel
        assert vp.walk_crop[:2] == (max(0, r0 + 4 - 8), max(0, c0 + 4 - 9))


async def test_the_noise_line_says_what_the_threshold_removed(make_test_app, wait_for):
    from app.panes.vision_noise import noise_line

    assert noise_line(179, 157, True) == "noise threshold 157 px (auto): 179 specks removed"
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        r = vp.result
        assert noise_line(r.noise_count, r.min_area_px, r.min_area_auto) in vp.status_text
        assert "under" not in vp.status_text


def _bad_image(tmp_path):
    path = tmp_path / "broken.png"
    path.write_bytes(b"not a png at all")
    return str(path)


@pytest.mark.parametrize(
    "source, message",
    [
        (lambda tmp: "/no/such/video.mp4", "/no/such/video.mp4: no camera, folder, image or video"),
        (_bad_image, "not an image OpenCV can read"),
        (lambda tmp: str(tmp), "no images"),  # an empty folder
    ],
)
async def test_a_bad_camera_source_gives_a_message_and_the_app_goes_on(
    make_test_app, wait_for, tmp_path, source, message
):
    app = make_test_app(camera=source(tmp_path))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("f3")
        problem = app.query_one("#vision-problem", Static)
        await wait_for(pilot, lambda: message in str(problem.render()), what="the message")
        assert any(message in n.message for n in app._notifications)
        assert pane(app).result is None
        # The rest of the app still works: jog a motor on the pendant.
        await pilot.press("f1")
        await wait_for(pilot, lambda: app.robot.latest is not None)
        await pilot.press("a")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 10, what="jog")


async def test_frames_and_objects_reach_the_bus_and_the_recording(make_test_app, wait_for, tmp_path):
    app = make_test_app(record=True, record_dir=tmp_path)
    frames, objects = [], []
    app.session.bus.subscribe(CAMERA_IMAGE, lambda env: frames.append(env.message))
    app.session.bus.subscribe(VISION_OBJECTS, lambda env: objects.append(env.message))
    async with app.run_test(size=(120, 40)) as pilot:
        await open_vision(app, pilot, wait_for)
        await wait_for(pilot, lambda: len(objects) >= 3, what="three frames on the bus")
        stats = app.main_screen.camera.stats()
        assert frames[0].image_bgr.shape == (480, 640, 3)
        assert len(objects[0].objects) == pane(app).result.object_count
        assert stats.processed >= 3 and stats.produced == stats.processed
    path = next(tmp_path.glob("*.mcap"))
    with open_recording(path) as rec:
        assert rec.summary.topics[CAMERA_IMAGE].count >= 3
        assert rec.summary.topics[VISION_OBJECTS].count >= 3


async def test_an_image_folder_plays_then_stays_on_its_last_frame(make_test_app, wait_for, tmp_path):
    image = np.full((120, 160, 3), 230, np.uint8)
    image[20:40, 30:60] = 20
    cv2.imwrite(str(tmp_path / "a.png"), image)
    image[70:100, 100:140] = 20
    cv2.imwrite(str(tmp_path / "b.png"), image)
    app = make_test_app(camera=str(tmp_path))
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        problem = app.query_one("#vision-problem", Static)
        await wait_for(pilot, lambda: "end of the frames" in str(problem.render()), what="the end")
        assert vp.result.object_count == 2
        assert [o.area_px for o in vp.result.objects] == [1200, 600]
        # The controls still act on the last frame.
        await pilot.press("r")  # ROI: a margin of 1/16 left out; both squares are inside
        await wait_for(pilot, lambda: vp.result.params.roi_rc == (7, 10, 112, 149), what="ROI")
        assert vp.result.object_count == 2


async def test_the_camera_rests_while_the_vision_pane_is_hidden(make_test_app, wait_for):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.main_screen.camera is not None)
        assert not app.main_screen.camera.active  # the app opens on the Pendant pane
        app.main_screen.action_show_pane("vision")
        await wait_for(pilot, lambda: app.main_screen.camera.stats().produced >= 3, what="frames while shown")
        app.main_screen.action_show_pane("pendant")
        await pilot.pause(0.2)
        resting = app.main_screen.camera.stats().produced
        await pilot.pause(0.5)
        assert not app.main_screen.camera.active
        assert app.main_screen.camera.stats().produced <= resting + 1


async def test_finer_views_draw_braille_dots(make_test_app, wait_for):
    from app.widgets.image_view import ImageView

    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        app.main_screen.action_show_pane("vision")
        view = app.query_one("#view-thresholded", ImageView)
        await wait_for(pilot, lambda: view.image is not None, what="a frame")
        app.main_screen.camera.pause()  # one frame, held: the views redraw it finer
        await pilot.press("f")
        await pilot.pause(0.3)
        assert all(v.fine for v in app.query(ImageView))
        text = "".join(strip.text for strip in view.build_strips())
        assert any(0x2800 < ord(ch) <= 0x28FF for ch in text)
        await pilot.press("f")
        await pilot.pause(0.1)
        assert "▀" in "".join(strip.text for strip in view.build_strips())
