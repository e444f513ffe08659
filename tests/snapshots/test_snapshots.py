"""The look of each pane at 120x40, pinned (pytest-textual-snapshot).

Run `pytest tests/snapshots --snapshot-update` after an intended change of look,
and review the SVGs in tests/snapshots/__snapshots__/.
"""

import pytest

from app.lab.settings import AppSettings
from app.main import make_app
from tests.functional.wizard_frames import POLL_S
from tests.pilot_waits import HANG_S, tap, wait_until


@pytest.fixture
def app(config):
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=0.02, record=False))
    app.activity.stamp = lambda: "12:00:00"  # the log's times would change the picture
    return app


async def _settle(pilot, predicate=lambda: True, timeout_s: float = HANG_S) -> None:
    """The app's first snapshot in and `predicate()` true (a hang fails, never a picture taken
    of a state not reached), then a moment for the redraw."""
    from textual.widgets import Input

    for field in pilot.app.query(Input):
        field.cursor_blink = False  # a blinking cursor is a different picture half the time
    await wait_until(pilot, lambda: pilot.app.robot.latest is not None and predicate(), "the pictured state",
                     timeout_s)
    await pilot.pause(0.3)


def test_pendant_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await tap(pilot, "a", "a", "s")
        await _settle(pilot, lambda: pilot.app.robot.latest.status.counts["E"] == 10)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_kinematics_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("f2")
        await _settle(pilot, lambda: "computing" not in str(pilot.app.query_one("#fk-symbolic").render()))

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_log_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("h")  # open the gripper: a logged action
        await _settle(pilot)
        pilot.app.main_screen.action_show_pane("log")
        await _settle(pilot)
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_help_screen(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("question_mark")
        await pilot.pause(0.3)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_hanoi_pane(snap_compare, app):
    async def run_before(pilot):
        await _settle(pilot)
        pilot.app.main_screen.action_show_pane("hanoi")
        await _settle(pilot, lambda: pilot.app.query_one("#hanoi-moves").row_count == 7)
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


# ---------------------------------------------------------------- the calibration wizards (lab 6)
@pytest.fixture
def wizard_app(config, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=POLL_S, record=False, camera="off"))
    app.activity.stamp = lambda: "12:00:00"
    return app


async def _world_wizard_at(pilot, step: int) -> None:
    """The world wizard on the fixed frame, the lab's steps done with the true numbers, at `step`."""
    from textual.widgets import DataTable

    from tests.functional.wizard_frames import BLOCKS_WORLD_CM, fixed_frame

    await _settle(pilot)
    await pilot.press("ctrl+l")
    await pilot.pause(0.3)
    wizard = pilot.app.screen
    wizard.hold_frame(fixed_frame())
    table = wizard.query_one("#wizard-objects", DataTable)
    for index, (first, second) in ((1, (0, 1)), (2, (0, 1)), (3, (0, 2))):
        wizard.show_step(index)
        for slot, row in enumerate((first, second)):
            table.move_cursor(row=row)
            wizard.action_choose(slot)
    wizard.query_one("#beta-distance").value = "18"
    for field, value in zip(("t-x1", "t-y1", "t-x2", "t-y2"), (*BLOCKS_WORLD_CM[0], *BLOCKS_WORLD_CM[2]),
                            strict=True):
        wizard.query_one(f"#{field}").value = str(value)
    wizard.show_step(5)
    for row, (x, y) in enumerate(BLOCKS_WORLD_CM):
        table.move_cursor(row=row)
        wizard.query_one("#fit-x").value = str(x + (3.0 if row == 4 else 0.0))  # one mistyped x
        wizard.query_one("#fit-y").value = str(y)
        wizard.action_add_point()
    wizard.show_step(step)
    table.move_cursor(row=0)
    table.focus()
    await _settle(pilot)


@pytest.mark.parametrize("step", range(6))
def test_world_wizard_step(snap_compare, wizard_app, step):
    async def run_before(pilot):
        await _world_wizard_at(pilot, step)

    assert snap_compare(wizard_app, terminal_size=(120, 40), run_before=run_before)


@pytest.mark.parametrize("stage", ["live", "calibrated"])
def test_intrinsics_wizard(snap_compare, config, tmp_path, monkeypatch, stage):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=POLL_S, record=False))
    app.activity.stamp = lambda: "12:00:00"

    async def run_before(pilot):
        await _settle(pilot)
        await pilot.press("ctrl+b")
        await pilot.pause(0.3)
        wizard = pilot.app.screen
        if stage == "calibrated":
            for _ in range(6):
                wizard.action_capture()
            wizard.action_calibrate()
        wizard.query_one("#lens-views").focus()
        await _settle(pilot)

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)


def test_vision_pane_with_a_calibration(snap_compare, config, tmp_path):
    """The world column, the calibration lines and a click's report (one seeded frame: no camera noise
    from frame to frame, no frame counts)."""
    from app.widgets.image_view import ImageView, pixel_to_cell
    from vision.calibration.file import new_calibration, save_calibration
    from vision.calibration.world import fit_lab_model
    from vision.pipeline import VisionParams, analyze
    from vision.sim_view import SimulatedView, table_camera
    from vision.sources import SyntheticCamera

    camera = table_camera(config.scene)
    world = [(25.0, -10.0), (45.0, -10.0), (25.0, 30.0), (45.0, 30.0)]
    fit = fit_lab_model([camera.world_to_image(x, y) for x, y in world], world, 480, 640)
    path = tmp_path / "calibration.toml"
    save_calibration(new_calibration(fit, 480, 640, block_top_cm=config.scene.block_size_cm,
                                     created="2025-01-31T10:00:00+00:00"), path)
    # Polled at the app's default 0.1 s: at 0.02 s the process is never idle, and each Pilot pause waits 1 s.
    app = make_app(config, AppSettings(sim_clock="fast", poll_s=0.1, record=False, camera="off",
                                       calibration_path=path))

    async def run_before(pilot):
        from app.panes.vision import VisionPane

        await _settle(pilot)
        pilot.app.main_screen.action_show_pane("vision")
        view = SimulatedView(pilot.app.robot.controller.simulator, pilot.app.config)
        result = analyze(SyntheticCamera(view.scene, seed=1).read().image,
                         VisionParams(roi_rc=view.board_roi_rc()))
        pane = pilot.app.query_one(VisionPane)
        pane.set_source("synthetic camera (seed 1)", view.board_roi_rc(), True, False)
        pane.query_one("#vision-problem").update("")
        pane.show_result(result)
        await _settle(pilot)
        image = pilot.app.query_one("#view-objects", ImageView)
        cell = pixel_to_cell(image.fit, *result.objects[0].centroid_rc)
        await pilot.click(image, offset=(cell[0] + 1, cell[1] + 1), button=2)  # middle: a report, no pick
        await pilot.pause(1.0)  # the tab underline slides for a moment after a switch

    assert snap_compare(app, terminal_size=(120, 40), run_before=run_before)
