"""Calibrations that cannot be used are refused where they are made and where they are read (issue 25).

A singular or ill-conditioned homography in a file was a LinAlgError at the first
world -> pixel map; `calibrate world` with a world point at 1e300 cm wrote a file
its own loader refused. Now the loader's checks are the writer's.
"""

import dataclasses

import pytest

from rhino.topics.vision_messages import TableHomography
from vision.calibration.errors import CalibrationError
from vision.calibration.file import (
    calibration_from_messages,
    calibration_to_toml,
    load_calibration,
    new_calibration,
    save_calibration,
)
from vision.calibration.world import (
    HOMOGRAPHY_MAX_CONDITION,
    check_correspondences,
    fit_homography,
    fit_lab_model,
    homography_problem,
)

PIXELS = [(240, 320), (240, 460), (380, 320), (380, 460), (300, 400)]
WORLD = [(30, 0), (30, 10), (40, 0), (40, 10), (35, 5)]


def _homography_file(tmp_path, h):
    cal = new_calibration(fit_homography(PIXELS, WORLD), 480, 640, 3.8)
    cal = dataclasses.replace(cal, world=dataclasses.replace(cal.world, homography=tuple(float(v) for v in h)))
    path = tmp_path / "calibration.toml"
    path.write_text(calibration_to_toml(cal))
    return path


@pytest.mark.parametrize("h, words", [
    ((1, 0, 0, 2, 0, 0, 0, 0, 1), "singular"),
    ((0,) * 9, "singular"),
    ((1, 0, 0, 1, 1e-13, 0, 0, 0, 1), "ill-conditioned"),
], ids=["rank 2", "all zero", "nearly singular"])
def test_a_singular_or_ill_conditioned_homography_is_refused_on_load(tmp_path, h, words):
    path = _homography_file(tmp_path, h)
    with pytest.raises(CalibrationError, match=rf"calibration.toml: world.homography: it is {words}.*expected"):
        load_calibration(path)


def test_a_fitted_homography_is_far_from_the_limit():
    fit = fit_homography(PIXELS, WORLD)
    assert homography_problem(fit.homography) == ""
    import numpy as np

    assert np.linalg.cond(np.reshape(fit.homography, (3, 3))) < HOMOGRAPHY_MAX_CONDITION / 1e4


def test_a_recorded_singular_homography_is_refused_not_used():
    with pytest.raises(CalibrationError, match="singular"):
        calibration_from_messages(None, TableHomography((1.0, 0, 0, 2.0, 0, 0, 0, 0, 1.0), 0.1, 3.8))


@pytest.mark.parametrize("pixels, world, words", [
    (PIXELS, [(30, 0), (30, 1e300), (40, 0), (40, 10), (35, 5)], "point 2: the world point's y_cm = 1e+300 cm"),
    (PIXELS, [(-1001, 0), (30, 10), (40, 0), (40, 10), (35, 5)], "point 1: the world point's x_cm = -1001 cm"),
    ([(240, 320), (240, 4e6), (380, 320), (380, 460), (300, 400)], WORLD, "point 2: the pixel's col = 4e+06 px"),
])
def test_points_the_file_could_not_hold_are_refused_before_fitting(pixels, world, words):
    with pytest.raises(CalibrationError, match=words.replace("+", r"\+") + ".*expected"):
        check_correspondences(pixels, world, 2, "the lab model")


def test_a_calibration_that_would_not_load_again_is_not_written(tmp_path):
    fit = fit_lab_model(PIXELS, WORLD, 480, 640)
    bad = dataclasses.replace(fit, world_cm=((30.0, 0.0),) * 4 + ((35.0, 2e300),))
    path = tmp_path / "calibration.toml"
    with pytest.raises(CalibrationError, match="not written: it would not load again.*world_cm"):
        save_calibration(new_calibration(bad, 480, 640, 3.8), path)
    assert list(tmp_path.iterdir()) == []
    save_calibration(new_calibration(fit, 480, 640, 3.8), path)
    assert load_calibration(path).world == fit.with_residuals()


@pytest.mark.parametrize("matrix, words", [
    ((1e-300, 0.0, 320.0, 0.0, 1e-300, 240.0, 0.0, 0.0, 1.0), "focal lengths fx = 1e-300, fy = 1e-300 px; expected both "
                                                              "at least 1 px"),
    ((500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 1.0, 0.0), "the camera matrix's last row is 0, 1, 0; expected 0, 0, 1"),
], ids=["a focal of 1e-300 px", "another last row"])
def test_a_camera_matrix_opencv_cannot_invert_is_refused_on_load(tmp_path, matrix, words):
    """Before, it loaded, and undistorting each frame was a cv2.error in initUndistortRectifyMap (issue 25)."""
    from vision.calibration.intrinsics import Intrinsics

    cal = new_calibration(None, 480, 640, 3.8, intrinsics=Intrinsics.pinhole(500.0, 640, 480))
    good = "camera_matrix = [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0]"
    text = calibration_to_toml(cal)
    assert good in text
    path = tmp_path / "calibration.toml"
    path.write_text(text.replace(good, f"camera_matrix = [{', '.join(map(repr, matrix))}]"))
    with pytest.raises(CalibrationError, match=f"calibration.toml: intrinsics: {words}"):
        load_calibration(path)
