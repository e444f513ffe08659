"""Lab 6 in the Vision pane: world coordinates, click to pick and place, the keyboard path, refusals.

On the simulator (fast clock) with a calibration fitted to what its camera
truly sees (`SimulatedView.camera`, the lab model of the synthetic camera),
so a clicked pixel's world point is the simulator's ground truth.

The camera thread is off (`camera="off"`): `show_frame` puts one seeded frame of
the simulated world as it is now through the pane, as the camera would, and again
after the world changed. A camera analysing frames at 10 Hz keeps the process busy,
and Pilot waits up to a second for an idle process after every key and click.
The tests that are about the camera itself (undistort) run it on a still image.
"""

import math
from dataclasses import replace

import cv2
import pytest
from textual import events
from textual.widgets import DataTable, Static

from app.panes.vision import VisionPane
from app.widgets.image_view import RIGHT_BUTTON, ImageView, cell_to_pixel, pixel_to_cell
from rhino.tasks.pick_checks import PLACE_TOLERANCE_CM
from rhino.tasks.pick_place import check_reach
from rhino.topics.bus import PICK_PLACE_OUTCOME, PICK_PLACE_REQUEST
from rhino.topics.messages import PickPlaceRequest
from vision.calibration.file import new_calibration, save_calibration
from vision.calibration.world import fit_lab_model
from vision.pipeline import VisionParams, analyze
from vision.sim_view import SimulatedView
from vision.sources import SyntheticCamera

RUN_TIMEOUT_S = 30.0
# The robot's status every 0.1 s (the app's default): polled every 0.02 s it keeps the process
# too busy for Pilot to see it idle, and each key or click waits a second.
POLL_S = 0.1


def start_app(make_test_app, **settings):
    """The app on the simulator with its camera thread off (see the module docstring)."""
    return make_test_app(camera="off", poll_s=POLL_S, **settings)


def true_camera(app):
    return SimulatedView(app.robot.controller.simulator, app.config).camera


def truth_calibration(config, camera, shift_x_cm: float = 0.0):
    """The lab model fitted to exact correspondences of the true camera (optionally shifted in x)."""
    world = [(25.0, -10.0), (45.0, -10.0), (25.0, 30.0), (45.0, 30.0)]
    pixels = [tuple(float(v) for v in camera.world_to_image(x, y)) for x, y in world]
    fit = fit_lab_model(pixels, [(x + shift_x_cm, y) for x, y in world], camera.rows_px, camera.cols_px)
    return new_calibration(fit, camera.rows_px, camera.cols_px, block_top_cm=config.scene.block_size_cm)


@pytest.fixture
def calibration_file(config, tmp_path):
    """A calibration file of the simulator's true camera (its geometry depends only on the config)."""
    from vision.sim_view import table_camera

    path = tmp_path / "calibration.toml"
    save_calibration(truth_calibration(config, table_camera(config.scene)), path)
    return path


def pane(app) -> VisionPane:
    return app.query_one(VisionPane)


def text_of(app, selector: str) -> str:
    return str(app.query_one(selector, Static).render())


def show_frame(app):
    """What the camera sees now (one seeded frame of the simulated world), through the pane."""
    view = SimulatedView(app.robot.controller.simulator, app.config)
    image = SyntheticCamera(view.scene, seed=1).read().image
    pane(app).show_result(analyze(image, VisionParams(roi_rc=view.board_roi_rc())))
    return pane(app).result


async def open_vision(app, pilot, wait_for):
    await pilot.press("f3")
    if app.robot.settings.camera == "off":
        show_frame(app)
        await pilot.pause()
    await wait_for(pilot, lambda: pane(app).result is not None, what="a processed frame")
    return pane(app)


def single_blocks(app):
    """The blocks standing alone on the table (not in the tower), from the simulator's truth."""
    blocks = app.robot.controller.simulator.ground_truth().blocks
    return [b for b in blocks if not b.is_tower_block and not b.held]


def object_of_block(result, camera, block, tol_px=2.0):
    r, c = camera.world_to_image(*block.position_world_cm[:2])
    return next((o for o in result.objects
                 if abs(o.centroid_rc[0] - r) <= tol_px and abs(o.centroid_rc[1] - c) <= tol_px), None)


def seen_single_blocks(app, result, camera):
    """The single blocks the pipeline finds (a grey threshold loses the pale yellow one)."""
    return [b for b in single_blocks(app) if object_of_block(result, camera, b) is not None]


def cell_on(view: ImageView, result, obj) -> tuple[int, int]:
    """A cell of the view whose pixel falls on the object (as a click would)."""
    fit = view.fit
    r0, c0, r1, c1 = obj.bbox_rc
    rc = obj.centroid_rc
    cells = sorted({pixel_to_cell(fit, r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)},
                   key=lambda cell: math.dist(cell_to_pixel(fit, *cell), rc))
    return next(cell for cell in cells if result.object_at(*cell_to_pixel(fit, *cell)) == obj)


def free_cell(app, view: ImageView, camera, away_from) -> tuple[int, int]:
    """A cell whose world point is reachable and well clear of every other block and of `away_from`."""
    fit = view.fit
    keep_cm = 3 * app.config.scene.block_size_cm
    blocks = [b.position_world_cm[:2] for b in app.robot.controller.simulator.ground_truth().blocks]
    for cy in range(fit.y0 + 2, fit.y0 + fit.height - 2):
        for cx in range(fit.x0 + 2, fit.x0 + fit.width - 2):
            x, y = camera.image_to_world(*cell_to_pixel(fit, cx, cy))
            if all(math.dist((x, y), p) > keep_cm for p in [*blocks, *away_from]) and check_reach(
                    app.config, PickPlaceRequest("place", x, y, 0, 0)) is None:
                return cx, cy
    raise AssertionError("no free spot in view")


async def wait_run(pilot, wait_for, vp, state="done"):
    await wait_for(pilot, lambda: vp.pick_progress is not None and vp.pick_progress.finished,
                   timeout_s=RUN_TIMEOUT_S, what="the pick-and-place run to end")
    assert vp.pick_progress.state == state, vp.pick_progress.message


def block_by_id(app, block_id):
    return next(b for b in app.robot.controller.simulator.ground_truth().blocks if b.block_id == block_id)


async def test_world_column_and_a_real_mouse_pick_and_place(make_test_app, wait_for, calibration_file):
    app = start_app(make_test_app, calibration_path=calibration_file)
    requests, outcomes = [], []
    app.session.bus.subscribe(PICK_PLACE_REQUEST, lambda e: requests.append(e.message))
    app.session.bus.subscribe(PICK_PLACE_OUTCOME, lambda e: outcomes.append(e.message))
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = true_camera(app)
        assert "calibration: lab, beta 11.50 px/cm" in text_of(app, "#vision-calibration")
        assert "block-top plane" in text_of(app, "#vision-calibration")
        block = seen_single_blocks(app, vp.result, camera)[0]
        obj = object_of_block(vp.result, camera, block)
        # The object table has the block's world centre beside its (row, col).
        table = app.query_one("#vision-objects", DataTable)
        row = [str(v) for v in table.get_row_at(vp.result.objects.index(obj))]
        assert [float(v) for v in row[5:7]] == pytest.approx(block.position_world_cm[:2], abs=0.1)
        # A left click on the block: the click reports pixel and world, and the arm picks it.
        view = app.query_one("#view-objects", ImageView)
        cell = cell_on(view, vp.result, obj)
        pixel = cell_to_pixel(view.fit, *cell)
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))  # +1: the border
        x, y = camera.image_to_world(*pixel)
        assert f"world ({x:.1f}, {y:.1f}) cm" in text_of(app, "#vision-click")
        await wait_run(pilot, wait_for, vp)
        truth = app.robot.controller.simulator.ground_truth()
        assert truth.held_block == block.block_id and vp.holding
        assert requests[0].kind == "pick" and requests[0].object_id == obj.id
        show_frame(app)  # the block is in the gripper now
        # A right click on a free spot: the block ends under the click.
        spot = free_cell(app, view, camera, away_from=[block.position_world_cm[:2]])
        await pilot.click(view, offset=(spot[0] + 1, spot[1] + 1), button=RIGHT_BUTTON)
        await wait_run(pilot, wait_for, vp)
        target = camera.image_to_world(*cell_to_pixel(view.fit, *spot))
        final = block_by_id(app, block.block_id).position_world_cm
        assert math.dist(final[:2], target) <= PLACE_TOLERANCE_CM
        assert final[2] == pytest.approx(0.0, abs=0.1)
        place = requests[-1]
        assert place.kind == "place" and (place.x_cm, place.y_cm) == pytest.approx(target, abs=1e-6)
        assert [o.state for o in outcomes] == ["started", "done", "started", "done"]


async def test_the_keyboard_picks_a_table_row_and_places_at_the_cursor(make_test_app, wait_for,
                                                                        calibration_file):
    app = start_app(make_test_app, calibration_path=calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = true_camera(app)
        block = seen_single_blocks(app, vp.result, camera)[-1]
        index = vp.result.objects.index(object_of_block(vp.result, camera, block))
        table = app.query_one("#vision-objects", DataTable)
        table.focus()
        await pilot.pause()
        await pilot.press(*(["down"] * index), "enter")
        await wait_run(pilot, wait_for, vp)
        assert app.robot.controller.simulator.ground_truth().held_block == block.block_id
        show_frame(app)  # the block's old spot is free now
        assert vp.has_focus and vp.cursor_rc is not None  # the cursor starts on the picked block
        assert all(v.cursor_rc == vp.cursor_rc for v in app.query(ImageView))
        # Eight cells down with shift (x5) and a few to the side: a free spot below the block.
        start = vp.cursor_rc
        await pilot.press("shift+down", "right", "right")
        assert vp.cursor_rc[0] > start[0] + 40 and vp.cursor_rc[1] > start[1]
        target = camera.image_to_world(*vp.cursor_rc)
        assert "cursor (row" in text_of(app, "#vision-click")
        await pilot.press("enter")
        await wait_run(pilot, wait_for, vp)
        final = block_by_id(app, block.block_id).position_world_cm
        assert math.dist(final[:2], target) <= PLACE_TOLERANCE_CM


async def test_refusals_each_say_why_and_nothing_moves(make_test_app, wait_for, calibration_file):
    app = start_app(make_test_app, calibration_path=calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = true_camera(app)
        view = app.query_one("#view-objects", ImageView)
        counts = dict(app.robot.latest.status.counts)
        pick_line = lambda: text_of(app, "#vision-pick")  # noqa: E731

        async def refused(click, expected: str) -> None:
            await click()
            await wait_for(pilot, lambda: expected in pick_line(), what=expected)
            assert dict(app.robot.latest.status.counts) == counts and not app.robot.pick_place_running

        # A click on no object (a corner of the view is the table around the board).
        await refused(lambda: pilot.click(view, offset=(1 + view.fit.x0, 1 + view.fit.y0)),
                      "no block under the click")
        # A place with nothing held.
        await refused(lambda: pilot.click(view, offset=(1 + view.fit.x0, 1 + view.fit.y0), button=RIGHT_BUTTON),
                      "no block is held")
        block = seen_single_blocks(app, vp.result, camera)[0]
        # The e-stop (its banner takes a line: the views shrink, so the block's cell is found after).
        await pilot.press("ctrl+e")
        await wait_for(pilot, lambda: app.query_one("#estop-banner").display, what="the banner")
        await pilot.pause(0.1)
        cell = cell_on(view, vp.result, object_of_block(vp.result, camera, block))
        await refused(lambda: pilot.click(view, offset=(cell[0] + 1, cell[1] + 1)), "the e-stop is on")
        await pilot.press("ctrl+r")
        await wait_for(pilot, lambda: not app.robot.latest.estopped, what="the e-stop cleared")
        await pilot.pause(0.1)
        cell = cell_on(view, vp.result, object_of_block(vp.result, camera, block))
        # A pick while another run (a program) is on the arm.
        app.programs.player = type("Playing", (), {"state": type("S", (), {"state": "running"})()})()
        await refused(lambda: pilot.click(view, offset=(cell[0] + 1, cell[1] + 1)), "a program is running")
        app.programs.player = None
        # Pick one, then a place on another block.
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))
        await wait_run(pilot, wait_for, vp)
        show_frame(app)
        counts = dict(app.robot.latest.status.counts)
        blocks = app.robot.controller.simulator.ground_truth().blocks
        other = max((b for b in blocks if b.is_tower_block), key=lambda b: b.position_world_cm[2])  # its top
        other_cell = cell_on(view, vp.result, object_of_block(vp.result, camera, other))
        await refused(lambda: pilot.click(view, offset=(other_cell[0] + 1, other_cell[1] + 1), button=RIGHT_BUTTON),
                      "from every other block")
        # Out of reach: a calibration that puts the table 80 cm further away.
        app.main_screen.post_message(_changed(truth_calibration(app.config, camera, shift_x_cm=80.0)))
        await wait_for(pilot, lambda: vp.calibration.world.camera.tx_cm != camera.tx_cm, what="the new one")
        spot = free_cell(app, view, camera, away_from=[block.position_world_cm[:2]])
        await refused(lambda: pilot.click(view, offset=(spot[0] + 1, spot[1] + 1), button=RIGHT_BUTTON),
                      "cannot reach")
        # Below the table: a block-top plane under it.
        below = replace(truth_calibration(app.config, camera), block_top_cm=-12.0)
        app.main_screen.post_message(_changed(below))
        await wait_for(pilot, lambda: vp.calibration.block_top_cm == -12.0, what="the new one")
        await refused(lambda: pilot.click(view, offset=(spot[0] + 1, spot[1] + 1), button=RIGHT_BUTTON),
                      "below the table")


def _changed(calibration):
    from app.screens.messages import CalibrationChanged

    return CalibrationChanged(calibration)


async def test_a_running_pick_refuses_a_program_or_hanoi_and_pauses_and_stops_from_the_pane(
        make_test_app, wait_for, world_hold, calibration_file):
    """While a pick runs: one run on the arm at a time, both ways (the pane refuses a pick while a
    program or Hanoi runs, in the refusals above; here a program or Hanoi is refused while a pick
    runs), then space pauses it and escape stops it (one app, one pick, for both)."""
    app = start_app(make_test_app, calibration_path=calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        world = world_hold(app)

        def first_motion() -> bool:
            run = app.robot.pick_place.runner if app.robot.pick_place is not None else None
            return (run is not None and run.progress.state == "running" and run.progress.index == 0
                    and run.progress.phase not in ("", "start"))

        # Held in the pick's first motion, so the pause lands in this pick however fast the
        # machine runs the arm.
        world.hold_when(first_motion)
        camera = true_camera(app)
        view = app.query_one("#view-objects", ImageView)
        cell = cell_on(view, vp.result, object_of_block(vp.result, camera, seen_single_blocks(app, vp.result, camera)[0]))
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))
        await world.arrived(pilot, "the pick's first motion")
        await wait_for(pilot, lambda: vp.pick_progress is not None and vp.pick_progress.state == "running",
                       what="the pick to run")
        main = app.main_screen
        assert main.arm_busy("a pick and place") is None  # its own run is not "another"
        for asking in ("a program", "the Tower of Hanoi"):
            assert "a pick and place is running" in main.arm_busy(asking), asking
        notices: list[str] = []
        main.notify = lambda text, **_: notices.append(text)
        main.player_control("play")
        assert main.programs.player is None and "a pick and place is running" in notices[0], notices
        # Keys posted as a terminal sends them.
        app.post_message(events.Key("space", " "))
        await wait_for(pilot, lambda: app.robot.pick_place.runner.pause_pending, what="the pause taken")
        world.release()
        await wait_for(pilot, lambda: vp.pick_progress.state == "paused", what="paused")
        assert "paused" in text_of(app, "#vision-pick")
        app.post_message(events.Key("escape", None))
        await wait_run(pilot, wait_for, vp, state="stopped")
        assert "stopped" in text_of(app, "#vision-pick")
        assert main.arm_busy("a program") is None  # the stopped pick no longer holds the arm


async def test_no_calibration_says_how_to_make_one_and_refuses_a_pick(make_test_app, wait_for, tmp_path,
                                                                      monkeypatch):
    # No default file (and not the user's own): simply no calibration, nothing wrong.
    monkeypatch.setattr("vision.calibration.file.default_calibration_path", lambda: tmp_path / "none.toml")
    app = start_app(make_test_app, calibration_path=None)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        await wait_for(pilot, lambda: "no calibration" in text_of(app, "#vision-calibration"), what="the hint")
        assert "rhino-lab calibrate world" in text_of(app, "#vision-calibration")
        assert "world: no calibration" not in text_of(app, "#vision-click")
        view = app.query_one("#view-objects", ImageView)
        obj = vp.result.objects[0]
        cell = cell_on(view, vp.result, obj)
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))
        assert "needs a calibration" in text_of(app, "#vision-pick")
        assert "world: no calibration" in text_of(app, "#vision-click")
        assert not app.robot.pick_place_running
        # Undistort needs intrinsics: refused, with the way to make them.
        await pilot.press("u")
        assert "no camera intrinsics" in text_of(app, "#vision-problem") and not vp.undistort_on


async def test_a_calibration_file_that_does_not_load_is_shown_and_the_app_goes_on(make_test_app, wait_for,
                                                                                  calibration_file):
    text = calibration_file.read_text().replace("beta_px_per_cm = ", "beta_px_per_cm = -")
    calibration_file.write_text(text)
    app = start_app(make_test_app, calibration_path=calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        await open_vision(app, pilot, wait_for)
        shown = text_of(app, "#vision-calibration")
        assert "calibration not loaded" in shown and "beta_px_per_cm" in shown
        assert app.calibration.calibration is None


async def test_undistort_toggles_the_pipeline_with_the_calibrations_intrinsics(make_test_app, wait_for, config,
                                                                               tmp_path):
    from vision.calibration.intrinsics import Intrinsics
    from vision.sim_view import table_camera

    intrinsics = Intrinsics(640, 480, (500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0))
    path = tmp_path / "calibration.toml"
    save_calibration(replace(truth_calibration(config, table_camera(config.scene)), intrinsics=intrinsics), path)
    # The real camera thread, on a still image: it processes the frame again when the parameters change.
    frame = tmp_path / "frame.png"
    assert cv2.imwrite(str(frame), SyntheticCamera(seed=1).read().image)
    app = make_test_app(calibration_path=path, camera=str(frame), poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = app.main_screen.camera
        await pilot.press("u")
        await wait_for(pilot, lambda: camera.params.undistort == intrinsics, what="the pipeline undistorts")
        assert vp.undistort_on and "undistort on" in text_of(app, "#vision-status")
        await pilot.press("u")
        await wait_for(pilot, lambda: camera.params.undistort is None, what="undistort off")
