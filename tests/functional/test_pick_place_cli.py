"""Issue 12's done-when, through the CLI: a calibration made from what the simulator's camera sees, then
every block of the default scene picked by its pixel and placed at a clicked free spot ends within 0.5 cm
of the world point under the click (the true camera's inverse).

The calibration: the centroids `rhino-lab --camera synthetic vision --json` finds, each paired with the
block `rhino-lab sim scene --json` says stands there, fitted by the lab model and saved as the file
`pick-place --calibration` reads. One simulator lives through the whole test (`--port rhinosim://NAME`),
so the tower is taken down block by block.
"""

import json
import math

import pytest

from app.cli import main
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.pick_checks import PLACE_TOLERANCE_CM
from vision.calibration.file import new_calibration, save_calibration
from vision.calibration.world import fit_lab_model
from vision.camera_model import CameraModel


def run(capsys, *argv):
    code = main([*argv])
    out, err = capsys.readouterr()
    return code, out, err


def true_camera(scene) -> CameraModel:
    cam = scene["camera"]
    return CameraModel(cam["rows_px"], cam["cols_px"], *cam["origin_rc"], cam["beta_px_per_cm"], cam["theta_deg"],
                       cam["tx_cm"], cam["ty_cm"])


@pytest.fixture
def calibration_file(capsys, tmp_path):
    code, out, _ = run(capsys, "sim", "scene", "--json")
    assert code == 0
    scene = json.loads(out)
    code, out, _ = run(capsys, "--camera", "synthetic", "vision", "--color", "--json")
    assert code == 0
    objects = json.loads(out)["objects"]
    camera = true_camera(scene)
    # What a student does: measure where each block seen stands (the top of a stack is what shows).
    pixels, worlds = [], []
    for obj in objects:
        r, c = obj["centroid_rc"]
        near = [b["world_cm"][:2] for b in scene["blocks"]
                if math.dist(camera.world_to_image(*b["world_cm"][:2]), (r, c)) < 3.0]
        if near:
            pixels.append((r, c))
            worlds.append(tuple(near[0]))
    assert len(pixels) == 3  # the tower's top and the two single blocks (the gripper is not a block)
    fit = fit_lab_model(pixels, worlds, 480, 640)
    path = tmp_path / "calibration.toml"
    save_calibration(new_calibration(fit, 480, 640, 3.8), path)
    return path, scene


def test_every_block_of_the_default_scene_lands_within_half_a_cm_of_the_click(capsys, config, calibration_file):
    path, scene = calibration_file
    camera = true_camera(scene)
    sim = create_simulator(config, name="pickplace-done-when", clock="fast")
    port = "rhinosim://pickplace-done-when?clock=fast"
    # (block, its level when picked, the free spot clicked for it)
    plan = [("tower1", 3, (34.0, 4.0)), ("tower2", 2, (34.0, 18.0)), ("tower3", 1, (28.5, 11.0)),
            ("single1", 1, (42.0, 12.0)), ("single2", 1, (40.0, 26.0))]
    errors = {}
    try:
        for block_id, level, spot in plan:
            block = next(b for b in sim.ground_truth().blocks if b.block_id == block_id)
            pick_rc = [round(v) for v in camera.world_to_image(*block.position_world_cm[:2])]
            place_rc = [round(v) for v in camera.world_to_image(*spot)]
            code, out, err = run(capsys, "--port", port, "--no-record", "pick-place", "--pick",
                                 "{},{}".format(*pick_rc), "--place", "{},{}".format(*place_rc),
                                 "--pick-level", str(level), "--calibration", str(path), "--json")
            assert code == 0, (block_id, out, err)
            result = json.loads(out)
            under_click = camera.image_to_world(*place_rc)
            final = result["block_final_world_cm"]
            errors[block_id] = math.dist(final[:2], under_click)
            assert final[2] == 0.0
            assert "cm from it (the simulator's world)" in result["place_outcome"], result  # checked, not assumed
            truth = next(b for b in sim.ground_truth().blocks if b.block_id == block_id)
            assert truth.position_world_cm == pytest.approx(final, abs=1e-3)
    finally:
        forget_simulator(sim.name)
    print("placement errors (cm):", {k: round(v, 3) for k, v in errors.items()})
    assert max(errors.values()) <= PLACE_TOLERANCE_CM, errors


def test_refusals_name_the_problem_and_move_nothing(capsys, config, calibration_file):
    path, scene = calibration_file
    camera = true_camera(scene)
    tower = "{},{}".format(*[round(v) for v in camera.world_to_image(41.0, -4.0)])
    single = "{},{}".format(*[round(v) for v in camera.world_to_image(30.0, -8.0)])
    free = "{},{}".format(*[round(v) for v in camera.world_to_image(34.0, 4.0)])
    common = ["--sim-clock", "fast", "--no-record", "pick-place", "--calibration", str(path)]
    cases = [
        (["--pick", free, "--place", single], "pick refused: no object at pixel"),
        (["--pick", single, "--place", tower], "place refused: "),
        (["--pick", single, "--place", "479,639"], "place refused: the arm cannot reach"),
        (["--pick", single, "--place", "480,20"], "pixel (480, 20) is outside the image (480 x 640 pixels"),
        # The blocks actually there (issue 25: level 3 on a single block moved, then failed at the grip).
        (["--pick", single, "--place", free, "--pick-level", "3"], "level 3: the block at (30.0"),
        (["--pick", single, "--place", free, "--pick-level", "3"], "cm is at level 1 (1 = on the table); expected "
         "level 1"),
        (["--pick", tower, "--place", free], "cm is at level 3 (1 = on the table); expected level 3"),
    ]
    for extra, message in cases:
        code, out, err = run(capsys, *common, *extra)
        assert code == 2 and out == "", (extra, out, err)
        assert err.startswith("rhino-lab: pick-place: ") and message in err and "nothing was moved" in err, err
    code, out, _ = run(capsys, *common, "--pick", single, "--place", tower, "--json")
    assert code == 2 and "is on the block at" in json.loads(out)["error"]
