"""Issue 26 in the app and the CLI: a place that lands off its target is a failure that says how far
off and where the block is (the simulator's world), in the pane, the Log and the exit code; and the
app's pick of a stack's top asks that block's level (it used to ask level 1 and was refused)."""

import json
import math
import re

from app.cli import main
from app.widgets.image_view import RIGHT_BUTTON, ImageView
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.pick_checks import PLACE_TOLERANCE_CM
from tests.functional.test_pick_place_cli import calibration_file, true_camera  # noqa: F401 - a fixture
from tests.functional.test_vision_pick_place import (
    block_by_id,
    cell_on,
    free_cell,
    object_of_block,
    open_vision,
    seen_single_blocks,
    show_frame,
    start_app,
    text_of,
    wait_run,
)
from tests.functional.test_vision_pick_place import (
    calibration_file as app_calibration_file,  # noqa: F401 - a fixture
)
from tests.functional.test_vision_pick_place import true_camera as app_true_camera

# Mark IV `AC` sets an encoder where the link stands: the waist's counts then lie by this many (as after
# a slip), and a place 30-odd cm from the waist lands more than a cm off its target.
WAIST_LIE_COUNTS = 15
MISS = re.compile(r"placed (\d+\.\d\d) cm from the target \(.+\) cm: the block is at \((-?\d+\.\d\d), (-?\d+\.\d\d)\) cm "
                  r"\(the simulator's world; at most 0\.50 cm allowed\)")


def log_text(app) -> str:
    """The Log's lines as written (the main screen's activity log)."""
    return "\n".join(app.main_screen.activity.lines)


async def test_a_place_off_its_target_fails_in_the_pane_and_the_log_saying_how_far(
        make_test_app, wait_for, app_calibration_file):  # noqa: F811
    app = start_app(make_test_app, calibration_path=app_calibration_file, protocol="mark4")
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = app_true_camera(app)
        sim = app.robot.controller.simulator
        block = seen_single_blocks(app, vp.result, camera)[0]
        view = app.query_one("#view-objects", ImageView)
        cell = cell_on(view, vp.result, object_of_block(vp.result, camera, block))
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))
        await wait_run(pilot, wait_for, vp)
        sim.rhino.set_encoder("F", sim.rhino.position("F") + WAIST_LIE_COUNTS)  # the arm is at rest
        show_frame(app)
        spot = free_cell(app, view, camera, away_from=[block.position_world_cm[:2]])
        await pilot.click(view, offset=(spot[0] + 1, spot[1] + 1), button=RIGHT_BUTTON)
        await wait_run(pilot, wait_for, vp, state="failed")
        place = app.robot.pick_place.last_outcome
        seen = MISS.search(place.message)
        assert place.state == "failed" and seen, place.message
        x, y = block_by_id(app, block.block_id).position_world_cm[:2]
        assert (float(seen[2]), float(seen[3])) == (round(x, 2), round(y, 2)) and float(seen[1]) > PLACE_TOLERANCE_CM
        await wait_for(pilot, lambda: seen[0] in log_text(app), what="the failure in the Log")
        assert f"place failed: {seen[0]}" in log_text(app)
        pane_line = " ".join(text_of(app, "#vision-pick").split())
        assert pane_line.startswith("failed") and " ".join(seen[0].split()) in pane_line, pane_line


async def test_the_apps_pick_of_a_towers_top_asks_its_level(make_test_app, wait_for, app_calibration_file):  # noqa: F811
    app = start_app(make_test_app, calibration_path=app_calibration_file)
    async with app.run_test(size=(120, 40)) as pilot:
        vp = await open_vision(app, pilot, wait_for)
        camera = app_true_camera(app)
        blocks = app.robot.controller.simulator.ground_truth().blocks
        top = max((b for b in blocks if b.is_tower_block), key=lambda b: b.position_world_cm[2])
        obj = object_of_block(vp.result, camera, top)
        view = app.query_one("#view-objects", ImageView)
        cell = cell_on(view, vp.result, obj)
        await pilot.click(view, offset=(cell[0] + 1, cell[1] + 1))
        await wait_run(pilot, wait_for, vp)
        assert app.robot.controller.simulator.ground_truth().held_block == top.block_id


def test_the_cli_exits_non_zero_with_the_distance_when_a_place_lands_off_target(capsys, config, calibration_file):  # noqa: F811
    path, scene = calibration_file
    camera = true_camera(scene)
    sim = create_simulator(config, name="place-off-target", clock="fast")
    try:
        # The waist's counts lie before the run: the pick still takes the block (its peg is wide enough
        # for the miss), and the place sets it down as far off as the lie carries it.
        sim.rhino.set_encoder("F", sim.rhino.position("F") + 10)
        block = next(b for b in sim.ground_truth().blocks if b.block_id == "single1")
        pick_rc = [round(v) for v in camera.world_to_image(*block.position_world_cm[:2])]
        place_rc = [round(v) for v in camera.world_to_image(34.0, 4.0)]
        code = main(["--port", "rhinosim://place-off-target?clock=fast&protocol=mark4", "--protocol", "mark4",
                     "--no-record", "pick-place", "--pick", "{},{}".format(*pick_rc), "--place",
                     "{},{}".format(*place_rc), "--calibration", str(path), "--json"])
        out, _ = capsys.readouterr()
        result = json.loads(out)
        assert code == 2, result
        seen = MISS.search(result["error"])
        assert result["error"].startswith("pick-place: placed ") and seen, result["error"]
        final = result["block_final_world_cm"]
        assert (float(seen[2]), float(seen[3])) == (round(final[0], 2), round(final[1], 2))
        target = result["placed"]["world_cm"]
        assert float(seen[1]) == round(math.dist(final[:2], target), 2) > PLACE_TOLERANCE_CM
    finally:
        forget_simulator(sim.name)
