"""The world calibration wizard on the simulator: the lab's steps, the fits, bad input, saving."""

import math

import pytest
from textual.widgets import DataTable, Input

from tests.functional.wizard_frames import BLOCKS_WORLD_CM, POLL_S, fixed_frame, true_camera


@pytest.fixture(autouse=True)
def _config_in_tmp(tmp_path, monkeypatch):
    """The wizard saves into the user config folder: keep it in the test's tmp."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


async def open_wizard(pilot, wait_for):
    from app.screens.world_wizard import WorldWizard

    await wait_for(pilot, lambda: pilot.app.robot.latest is not None, 10, "the first snapshot")
    await pilot.press("ctrl+l")
    await wait_for(pilot, lambda: isinstance(pilot.app.screen, WorldWizard), 5, "the wizard")
    wizard = pilot.app.screen
    wizard.hold_frame(fixed_frame())
    await pilot.pause()
    return wizard


async def choose(pilot, wizard, first: int, second: int) -> None:
    """Blocks by their row in the objects table, with the keys 1 and 2."""
    table = wizard.query_one("#wizard-objects", DataTable)
    table.focus()
    table.move_cursor(row=first)
    await pilot.press("1")
    table.move_cursor(row=second)
    await pilot.press("2")
    await pilot.pause()


async def type_into(pilot, wizard, field_id: str, text: str) -> None:
    wizard.query_one(f"#{field_id}", Input).value = text
    await pilot.pause()


def text_of(wizard, widget_id: str) -> str:
    return str(wizard.query_one(f"#{widget_id}").render())


async def test_the_lab_steps_recover_the_true_camera(make_test_app, wait_for):
    truth = true_camera()
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        assert "O_r = height / 2 = 480 / 2 = 240.0 px" in text_of(wizard, "model-text")
        assert "blocks' top" in text_of(wizard, "model-text")
        await pilot.press("pagedown")
        assert wizard.step == "beta"
        await choose(pilot, wizard, 0, 1)
        await type_into(pilot, wizard, "beta-distance", "18")
        assert f"= {truth.beta_px_per_cm:.2f} px/cm" in text_of(wizard, "beta-equation")
        await pilot.press("pagedown")
        await choose(pilot, wizard, 0, 1)
        assert f"= {truth.theta_deg:.2f} deg" in text_of(wizard, "theta-equation")
        await pilot.press("pagedown")
        await choose(pilot, wizard, 0, 2)
        for field, value in zip(("t-x1", "t-y1", "t-x2", "t-y2"),
                                (*BLOCKS_WORLD_CM[0], *BLOCKS_WORLD_CM[2]), strict=True):
            await type_into(pilot, wizard, field, str(value))
        t = wizard.results["translation"].values
        assert t["tx_cm"] == pytest.approx(truth.tx_cm, abs=1e-6)
        assert t["ty_cm"] == pytest.approx(truth.ty_cm, abs=1e-6)
        await pilot.press("pagedown")
        assert "x_w(r, c) = cos(theta)" in text_of(wizard, "inverse-text")
        # Every block's world point, through the steps' model, in the objects table.
        table = wizard.query_one("#wizard-objects", DataTable)
        for label, (x, y) in enumerate(BLOCKS_WORLD_CM, start=1):
            shown = table.get_cell(str(label), "world")
            assert shown == f"{x:.2f}, {y:.2f}"
        await pilot.press("pagedown")
        assert wizard.step == "fit"
        await pilot.press("pagedown")  # the last step stays the last
        assert wizard.step == "fit"


BAD_RULER_DISTANCES = (("0", "out of range"), ("abc", "is not a number"), ("", "type the distance"))


async def test_a_bad_ruler_distance_or_the_same_block_twice_is_refused(make_test_app, wait_for):
    """One app for the bad inputs of steps 2 and 3 (each case is checked on its own and named)."""
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        await pilot.press("pagedown")
        await choose(pilot, wizard, 0, 1)
        for distance, expected in BAD_RULER_DISTANCES:
            await type_into(pilot, wizard, "beta-distance", "18")
            assert "beta" in wizard.results, "a good distance first, so each bad one has a result to undo"
            await type_into(pilot, wizard, "beta-distance", distance)
            shown = text_of(wizard, "beta-equation")
            assert expected in shown, f"distance {distance!r}: expected {expected!r} in {shown!r}"
            assert "beta" not in wizard.results, f"distance {distance!r} was taken"
            wizard.show_step(3)
            shown = text_of(wizard, "translation-equation")
            assert "β and θ first" in shown, f"distance {distance!r}: step 4 showed {shown!r}"
            wizard.show_step(1)
        # Step 3: the same block as both points.
        await pilot.press("pagedown")
        await choose(pilot, wizard, 1, 1)
        assert "the same block" in text_of(wizard, "theta-equation")
        assert "theta" not in wizard.results


async def add_typed(pilot, wizard, row: int, x_cm: float, y_cm: float) -> None:
    wizard.query_one("#wizard-objects", DataTable).move_cursor(row=row)
    await type_into(pilot, wizard, "fit-x", str(x_cm))
    wizard.query_one("#fit-y", Input).value = str(y_cm)
    wizard.query_one("#fit-y", Input).focus()
    await pilot.press("enter")
    await pilot.pause()


async def test_least_squares_marks_a_mistyped_point_and_compares_the_homography(make_test_app, wait_for):
    truth = true_camera()
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.show_step(5)
        await add_typed(pilot, wizard, 0, *BLOCKS_WORLD_CM[0])
        assert "needs at least 2" in text_of(wizard, "fit-result")  # too few points
        assert wizard.fits.lab is None
        await add_typed(pilot, wizard, 1, *BLOCKS_WORLD_CM[1])
        assert wizard.fits.lab.camera.beta_px_per_cm == pytest.approx(truth.beta_px_per_cm, rel=1e-6)
        assert "needs at least 4 points" in text_of(wizard, "fit-result")
        for row in (2, 3):
            await add_typed(pilot, wizard, row, *BLOCKS_WORLD_CM[row])
        x, y = BLOCKS_WORLD_CM[4]
        await add_typed(pilot, wizard, 4, x + 3.0, y)  # a mistyped x
        fits = wizard.fits
        assert fits.lab.worst_index == 4 and fits.homography is not None
        assert "◀ worst" in str(wizard.query_one("#fit-points", DataTable).get_row_at(4))
        assert "verdict" in text_of(wizard, "fit-result")
        assert "point 5 stands out" in text_of(wizard, "fit-result")
        # Remove the bad point: the fit is exact again.
        wizard.query_one("#fit-points", DataTable).move_cursor(row=4)
        await pilot.press("delete")
        assert len(wizard.points) == 4 and wizard.fits.lab.rms_cm < 1e-6


async def test_a_homography_through_collinear_points_is_refused(make_test_app, wait_for):
    from app.screens.wizard_common import HeldFrame
    from rhino.topics.vision_messages import DetectedObject

    camera = true_camera()
    line = [(26.0 + 4 * i, 0.0) for i in range(4)]
    objects = tuple(DetectedObject(i + 1, *(float(v) for v in camera.world_to_image(x, y)), 1400)
                    for i, (x, y) in enumerate(line))
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.hold_frame(HeldFrame(fixed_frame().image, objects))
        wizard.show_step(5)
        for row, (x, y) in enumerate(line):
            await add_typed(pilot, wizard, row, x, y)
        assert wizard.fits.homography is None
        assert "homography" in text_of(wizard, "fit-result")
        assert "line" in wizard.fits.homography_problem or "collinear" in wizard.fits.homography_problem
        assert wizard.fits.lab is not None  # the lab model needs no spread across the line


async def test_the_robot_is_the_ruler(make_test_app, wait_for):
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.show_step(5)
        x, y = BLOCKS_WORLD_CM[2]
        angles = app.robot.arm.ik(x, y, 12.0, 0.0, 0.0).solution.angles_deg
        app.robot.move_to_angles(angles)

        def arrived():
            snap = app.robot.latest
            return snap is not None and not app.robot.moving and snap.pose is not None and math.hypot(
                snap.pose.position_world_cm[0] - x, snap.pose.position_world_cm[1] - y) < 0.5

        await wait_for(pilot, arrived, 20, "the gripper over the block")
        wizard.query_one("#wizard-objects", DataTable).move_cursor(row=2)
        await pilot.press("r")
        point = wizard.points[0]
        assert point.source == "robot" and point.label == 3
        assert (point.x_cm, point.y_cm) == pytest.approx((x, y), abs=0.5)


async def test_the_pendant_keys_jog_over_the_wizard(make_test_app, wait_for):
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        await open_wizard(pilot, wait_for)
        await pilot.press("a")
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 10, 10, "the waist jogged")


async def test_save_writes_the_file_and_asks_before_replacing_it(make_test_app, wait_for, tmp_path):
    from app.screens.confirm import ConfirmScreen
    from vision.calibration.file import default_calibration_path, load_calibration

    truth = true_camera()
    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        await pilot.press("ctrl+s")
        assert not default_calibration_path().exists()  # nothing to save yet
        wizard.show_step(5)
        for row in range(3):
            await add_typed(pilot, wizard, row, *BLOCKS_WORLD_CM[row])
        await pilot.press("ctrl+s")
        await pilot.pause()
        path = default_calibration_path()
        saved = load_calibration(path)
        assert saved.world.camera.beta_px_per_cm == pytest.approx(truth.beta_px_per_cm, rel=1e-6)
        # The main screen heard: the new calibration is in use (the Vision pane maps with it).
        in_use = app.main_screen.calibration.calibration
        assert in_use is not None and in_use.world.camera == saved.world.camera
        assert any("a new one is in use" in line for line in app.activity.lines)
        before = path.read_bytes()
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: isinstance(app.screen, ConfirmScreen), 5, "the question")
        await pilot.press("n")
        await pilot.pause()
        assert path.read_bytes() == before
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: isinstance(app.screen, ConfirmScreen), 5, "the question")
        await pilot.press("y")
        await pilot.pause()
        assert load_calibration(path).world is not None


async def test_the_automatic_calibration_starts_on_a_thread_and_escape_stops_it(make_test_app, wait_for,
                                                                                world_hold):
    app = make_test_app(poll_s=POLL_S)  # the synthetic camera: the calibration looks at its frames
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        # The world held: the run says its first point, then waits in the first pick, however
        # fast or loaded the machine (on the running clock it could be past point 1 already).
        world = world_hold(app)
        world.hold()
        await pilot.press("A")
        await wait_for(pilot, lambda: "point 1 of 5" in text_of(wizard, "fit-result"), what="the first point")
        assert wizard.auto.running
        await pilot.press("escape")  # stops the run; the wizard stays open
        world.release()
        await wait_for(pilot, lambda: not wizard.auto.running, what="the run to end")
        assert app.screen is wizard
        assert "automatic calibration" in text_of(wizard, "fit-result") and wizard.fits.lab is None
        await pilot.press("escape")
        assert app.screen is not wizard


async def test_the_automatic_calibration_is_refused_under_the_estop(make_test_app, wait_for):
    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        await pilot.press("ctrl+e")
        await pilot.press("A")
        await pilot.pause(0.2)
        assert not wizard.auto.running
        assert any("e-stop is on" in n.message for n in app._notifications)
