"""The automatic calibration on the simulator: the arm moves a block, the camera finds it, the fit recovers
the synthetic camera (beta within 1%, theta within 0.5 deg, T within 0.3 cm), also with the camera turned."""

import math

import pytest

from rhino.tasks.pick_place import PickPlace
from vision.calibration.auto import (
    AutoCalibration,
    MovedBlockLocator,
    default_points_world_cm,
    run_auto_calibration,
    vision_centroids,
)
from vision.calibration.errors import CalibrationError
from vision.sim_view import SimulatedView
from vision.sources import SyntheticCamera


def camera_locator(sim, config, theta_deg):
    view = SimulatedView(sim, config, theta_deg=theta_deg)
    camera = SyntheticCamera(view.scene, seed=3)
    return view.camera, MovedBlockLocator(vision_centroids(lambda: camera.read().image))


@pytest.mark.parametrize("theta_deg", [2.0, 25.0])
def test_the_fit_recovers_the_synthetic_camera(robot, config, theta_deg):
    service, sim = robot
    truth, locate = camera_locator(sim, config, theta_deg)
    progress = []
    start = config.scene.single_blocks_world_cm[0]
    calibration = AutoCalibration(PickPlace(service, config), locate, start, default_points_world_cm(), 480, 640,
                                  on_progress=progress.append, return_block=theta_deg < 10)
    result = calibration.run()
    fit = result.fit.camera
    assert fit.beta_px_per_cm == pytest.approx(truth.beta_px_per_cm, rel=0.01)
    assert abs(fit.theta_deg - truth.theta_deg) < 0.5
    assert abs(fit.tx_cm - truth.tx_cm) < 0.3 and abs(fit.ty_cm - truth.ty_cm) < 0.3
    assert len(result.pixels_rc) == 5 and result.fit.rms_cm < 0.2
    found = [p for p in progress if p.found_rc is not None]
    assert [p.point for p in found] == [1, 2, 3, 4, 5] and all(p.total == 5 for p in found)
    assert "seen at pixel" in found[0].message and progress[-1].message.startswith("fit done")
    block = next(b for b in sim.ground_truth().blocks if b.block_id == "single1")
    expected = start if theta_deg < 10 else default_points_world_cm()[-1]
    assert math.dist(block.position_world_cm[:2], expected) < 0.2


def test_bad_points_are_refused_before_anything_moves(robot, config):
    service, sim = robot
    mover = PickPlace(service, config)
    before = dict(service.snapshot().status.counts)

    def never():
        raise AssertionError("nothing may be located")

    start = config.scene.single_blocks_world_cm[0]
    cases = [
        (default_points_world_cm()[:3], "3 points given; it needs at least 4"),
        ([(35.0, 11.0), (41.0, 11.0), (35.0, 11.0), (29.0, 11.0)], "point 3 (35.0, 11.0) is given twice"),
        ([(35.0, 11.0), (41.0, 11.0), (90.0, 0.0), (29.0, 11.0)], "point 3: place refused: the arm cannot reach"),
    ]
    for points, message in cases:
        with pytest.raises(CalibrationError, match=message.replace("(", r"\(").replace(")", r"\)")):
            run_auto_calibration(mover, never, start, points, 480, 640)
    with pytest.raises(CalibrationError, match="is 1.00 cm from the block at"):
        run_auto_calibration(mover, never, start, default_points_world_cm(), 480, 640,
                             occupied_world_cm=[(36.0, 11.0)])
    assert dict(service.snapshot().status.counts) == before


def test_a_block_the_camera_does_not_find_ends_the_run_naming_the_point(robot, config):
    service, sim = robot
    locate = MovedBlockLocator(lambda: [(100.0, 100.0)])  # a camera that never sees anything move
    with pytest.raises(CalibrationError, match=r"point 1 at \(35.00, 11.00\) cm: no object moved"):
        run_auto_calibration(PickPlace(service, config), locate, config.scene.single_blocks_world_cm[0],
                             default_points_world_cm(), 480, 640)


def test_stop_ends_the_calibration(robot, config):
    service, sim = robot
    _, locate = camera_locator(sim, config, 2.0)
    calibration = None

    def on_progress(p):
        if p.point == 2 and p.found_rc is None:
            calibration.stop()

    calibration = AutoCalibration(PickPlace(service, config), locate, config.scene.single_blocks_world_cm[0],
                                  default_points_world_cm(), 480, 640, on_progress=on_progress)
    with pytest.raises(CalibrationError, match="stopped"):
        calibration.run()


def test_the_locator_needs_exactly_one_moved_object():
    looks = iter([[(10.0, 10.0)], [(10.0, 10.0)], [(10.0, 10.0), (50.0, 50.0), (90.0, 90.0)]])
    locate = MovedBlockLocator(looks.__next__)
    assert locate() is None and locate.problem == "no object moved in the camera's view"
    assert locate() is None and locate.problem == "2 objects moved: (50.0, 50.0), (90.0, 90.0)"
