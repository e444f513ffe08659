"""Lab 6's procedure on the default simulator, followed step by step as a student would (issue 26).

Step 3 needs two blocks on a line parallel to the world y axis and the default scene
has none: L sets them out (the simulator only), and blocks off the line are warned.
"""

import pytest

from tests.functional.test_world_wizard import choose, text_of, type_into
from tests.functional.wizard_frames import POLL_S


@pytest.fixture(autouse=True)
def _config_in_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


def row_of(wizard, x_cm: float, y_cm: float):
    """The objects table's row of the block the student sees at (x, y) (within 0.5 cm), or None."""
    from vision.sim_view import simulated_camera

    if wizard.frame is None:
        return None
    camera = simulated_camera(wizard.lab.robot.config, wizard.frame.rows_px, wizard.frame.cols_px)
    r, c = camera.world_to_image(x_cm, y_cm)
    near = 0.5 * camera.beta_px_per_cm
    for i, obj in enumerate(wizard.frame.objects):
        if abs(obj.centroid_row - r) < near and abs(obj.centroid_col - c) < near:
            return i
    return None


async def open_wizard(pilot, wait_for):
    from app.screens.world_wizard import WorldWizard

    await wait_for(pilot, lambda: pilot.app.robot.latest is not None, what="the first snapshot")
    await pilot.press("ctrl+l")
    await wait_for(pilot, lambda: isinstance(pilot.app.screen, WorldWizard), what="the wizard")
    wizard = pilot.app.screen
    await wait_for(pilot, lambda: wizard.frame is not None, what="a camera frame")
    return wizard


async def test_following_the_wizard_on_the_default_simulator_gives_the_true_theta(make_test_app, wait_for):
    from vision.sim_view import simulated_camera

    app = make_test_app(poll_s=POLL_S)  # the synthetic camera over the default scene
    truth = simulated_camera(app.config)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        await pilot.press("pagedown")  # step 2; its help says L sets the blocks out first
        help_text = " ".join(str(wizard.query("#step-beta .step-help").first().render()).split())
        assert "On the simulator, L first sets out two blocks that serve steps 2 to 4" in help_text
        await pilot.press("L")
        a, b = (30.0, -8.0), (30.0, 30.0)
        await wait_for(pilot, lambda: row_of(wizard, *a) is not None and row_of(wizard, *b) is not None,
                       what="a frame with the blocks set out")
        assert "set out for lab 6" in text_of(wizard, "wizard-status")
        blocks = {s.block_id: s.position_world_cm for s in app.robot.latest.truth.blocks}
        assert blocks["single2"][:2] == b and blocks["single1"][:2] == a
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        await type_into(pilot, wizard, "beta-distance", "38")  # the ruler: |dy_w|
        assert wizard.results["beta"].values["beta_px_per_cm"] == pytest.approx(truth.beta_px_per_cm, abs=0.05)
        await pilot.press("pagedown")
        assert wizard.step == "theta"
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        theta = wizard.results["theta"].values["theta_deg"]
        assert abs(theta - truth.theta_deg) < 0.2, f"theta {theta:.3f} deg, the truth {truth.theta_deg}"
        assert text_of(wizard, "theta-warning") == ""
        await pilot.press("pagedown")
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        for field, value in zip(("t-x1", "t-y1", "t-x2", "t-y2"), (*a, *b), strict=True):
            await type_into(pilot, wizard, field, str(value))
        t = wizard.results["translation"].values
        assert t["tx_cm"] == pytest.approx(truth.tx_cm, abs=0.15)
        assert t["ty_cm"] == pytest.approx(truth.ty_cm, abs=0.15)
        assert text_of(wizard, "translation-warning") == ""
        await pilot.press("pagedown")
        assert "x_w(r, c) = cos(theta)" in text_of(wizard, "inverse-text")


async def test_blocks_off_the_line_are_warned_with_how_far_off(make_test_app, wait_for):
    """The issue's trial: the default scene's single blocks, 2 cm apart in x_w (theta came out 5.04)."""
    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        app.main_screen.camera.set_params(color_mode=True)  # as c in the Vision pane: the yellow block is found
        wizard.action_new_frame()
        a, b = (30.0, -8.0), (28.0, 30.0)
        await wait_for(pilot, lambda: row_of(wizard, *a) is not None and row_of(wizard, *b) is not None,
                       what="a frame with both single blocks")
        wizard.show_step(1)
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        await type_into(pilot, wizard, "beta-distance", "38.05")
        wizard.show_step(2)
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        assert wizard.results["theta"].values["theta_deg"] == pytest.approx(5.04, abs=0.2)
        warning = " ".join(text_of(wizard, "theta-warning").split())
        for expected in ("x_w 30.00 and 28.00 cm", "2.00 cm apart", "off by about 3.01 deg",
                         "parallel to the world y axis", "L sets the simulator's blocks out"):
            assert expected in warning, f"{expected!r} not in {warning!r}"
        wizard.show_step(3)
        await choose(pilot, wizard, row_of(wizard, *a), row_of(wizard, *b))
        for field, value in zip(("t-x1", "t-y1", "t-x2", "t-y2"), (*a, *b), strict=True):
            await type_into(pilot, wizard, field, str(value))
        warning = " ".join(text_of(wizard, "translation-warning").split())
        assert "the two blocks give T 2.00 cm apart" in warning and "parallel to the world y axis" in warning


async def test_setting_out_the_blocks_is_refused_on_a_real_robot_with_what_to_do(make_test_app, wait_for):
    app = make_test_app(poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        wizard = await open_wizard(pilot, wait_for)
        wizard.show_step(2)
        before = app.robot.latest.truth.blocks
        controller, app.robot.controller = app.robot.controller, None  # as on a real robot: no simulator
        try:
            wizard.action_set_out()  # what L calls (at once: no await while the controller is away)
        finally:
            app.robot.controller = controller
        await pilot.pause()
        message = " ".join(n.message for n in app._notifications)
        assert "works on the simulator only" in message and "with the arm or by hand" in message
        assert any("simulator only" in line for line in app.activity.lines)
        assert app.robot.latest.truth.blocks == before  # nothing moved
        assert app.screen is wizard


async def test_on_a_real_robot_step_3_checks_the_blocks_by_the_points_typed_in_step_4(make_test_app, wait_for):
    """No simulator's world to look at: the x_w typed for the same blocks in step 4 is what step 3 checks."""
    from app.screens.world_wizard import WorldWizard
    from tests.functional.wizard_frames import BLOCKS_WORLD_CM, fixed_frame

    app = make_test_app(camera="off", poll_s=POLL_S)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="the first snapshot")
        await pilot.press("ctrl+l")
        await wait_for(pilot, lambda: isinstance(app.screen, WorldWizard), what="the wizard")
        wizard = app.screen
        wizard.hold_frame(fixed_frame())
        controller, app.robot.controller = app.robot.controller, None  # as on a real robot: no simulator
        try:
            wizard.show_step(1)
            await choose(pilot, wizard, 0, 2)  # (30, -8) and (42, 2): not on a line parallel to y
            await type_into(pilot, wizard, "beta-distance", "15.62")
            wizard.show_step(2)
            await choose(pilot, wizard, 0, 2)
            assert text_of(wizard, "theta-warning") == ""  # nothing known yet about their x_w
            wizard.show_step(3)
            await choose(pilot, wizard, 0, 2)
            for field, value in zip(("t-x1", "t-y1", "t-x2", "t-y2"), (*BLOCKS_WORLD_CM[0], *BLOCKS_WORLD_CM[2]),
                                    strict=True):
                await type_into(pilot, wizard, field, str(value))
            warning = " ".join(text_of(wizard, "theta-warning").split())
            assert "x_w 30.00 and 42.00 cm: 12.00 cm apart over 10.00 cm of y_w" in warning
            assert "L sets" not in warning  # no simulator to set out
            assert "the two blocks give T" in text_of(wizard, "translation-warning")
        finally:
            app.robot.controller = controller
