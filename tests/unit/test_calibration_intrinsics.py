"""Camera intrinsics: corners, OpenCV's calibration, per-view errors, dropping views, undistortion."""

import doctest

import cv2
import numpy as np
import pytest

import vision.calibration.intrinsics as intrinsics_module
from rhino.topics.vision_messages import CameraIntrinsics
from vision.calibration.errors import CalibrationError
from vision.calibration.intrinsics import (
    BoardSpec,
    Intrinsics,
    calibrate_intrinsics,
    coverage_grid,
    drop_views,
    find_corners,
    parse_board,
    project_board,
    undistort,
)

BOARD = BoardSpec(9, 6, 25.0)
TRUTH = Intrinsics.pinhole(520.0, 640, 480, (-0.25, 0.08, 0.0, 0.0, 0.0))
POSES = [  # (Rodrigues rotation, board origin in mm)
    ((0.4, 0.0, 0.0), (-150.0, -80.0, 550.0)),
    ((0.0, 0.45, 0.1), (-60.0, -120.0, 500.0)),
    ((-0.35, 0.2, 0.0), (-200.0, -20.0, 620.0)),
    ((0.2, -0.4, -0.1), (-20.0, -40.0, 480.0)),
    ((-0.3, -0.3, 0.2), (-100.0, -100.0, 700.0)),
    ((0.5, 0.3, 0.0), (-220.0, -150.0, 650.0)),
]


def views(truth=TRUTH):
    return [project_board(BOARD, truth, r, t) for r, t in POSES]


def test_docstring_examples():
    assert doctest.testmod(intrinsics_module, optionflags=doctest.ELLIPSIS).failed == 0


def test_calibration_recovers_a_known_camera_with_distortion():
    fit = calibrate_intrinsics(views(), BOARD, 640, 480)
    got = fit.intrinsics
    assert np.allclose(got.camera_matrix, TRUTH.camera_matrix, rtol=1e-4, atol=1e-3)
    assert np.allclose(got.distortion, TRUTH.distortion, atol=1e-4)
    assert got.rms_px < 1e-3 and len(fit.view_errors_px) == len(POSES)
    assert (got.cols_px, got.rows_px) == (640, 480)


def test_a_bad_view_stands_out_and_dropping_it_restores_the_fit():
    sets = views()
    sets[2] = sets[2] + np.float32(1.5) * np.sin(np.arange(sets[2].size, dtype=np.float32)).reshape(-1, 2)
    fit = calibrate_intrinsics(sets, BOARD, 640, 480)
    assert fit.worst_view == 2 and fit.views_above(0.5) == (2,)
    rerun = drop_views(fit, sets, [2])
    assert rerun.views == (0, 1, 3, 4, 5)
    assert rerun.intrinsics.rms_px < 1e-3 < fit.intrinsics.rms_px
    assert calibrate_intrinsics(sets, BOARD, 640, 480, views=[0, 1, 3, 4, 5]).intrinsics == rerun.intrinsics


@pytest.mark.parametrize("count", [0, 1, 2])
def test_too_few_views_are_refused_saying_how_many_are_needed(count):
    with pytest.raises(CalibrationError, match=f"{count} views? of the board; calibration needs at least 3"):
        calibrate_intrinsics(views()[:count], BOARD, 640, 480)


def test_dropping_down_to_two_views_is_refused():
    sets = views()[:3]
    fit = calibrate_intrinsics(sets, BOARD, 640, 480)
    with pytest.raises(CalibrationError, match="needs at least 3"):
        drop_views(fit, sets, [0])


def test_a_view_of_another_board_is_refused():
    sets = views()
    sets[1] = sets[1][:40]
    with pytest.raises(CalibrationError, match="view 1: 40 corners; a 9x6 board has 54"):
        calibrate_intrinsics(sets, BOARD, 640, 480)


def test_a_view_from_a_larger_image_is_refused():
    sets = views()
    sets[3] = sets[3] * 2
    with pytest.raises(CalibrationError, match="view 3: corners outside the 640x480 image"):
        calibrate_intrinsics(sets, BOARD, 640, 480)


def test_an_unknown_view_index_is_refused():
    with pytest.raises(CalibrationError, match="view 9: no such view; there are 6"):
        calibrate_intrinsics(views(), BOARD, 640, 480, views=[0, 1, 9])


def test_views_all_in_one_pose_are_refused():
    # OpenCV would return a camera with a tiny RMS and a focal length far from the truth.
    sets = views()
    same = [sets[0], sets[0] + np.float32(0.2), sets[1], sets[0]]
    with pytest.raises(CalibrationError, match="4 views but only 2 different poses of the board; .*at least 3"):
        calibrate_intrinsics(same, BOARD, 640, 480)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: BoardSpec(1, 6), "board: 1 inner-corner columns; expected a whole number from 2 to 50"),
        (lambda: BoardSpec(9, 6, -3.0), "square size: -3 mm"),
        (lambda: BoardSpec(9, 6, float("nan")), "square size: nan mm"),
        (lambda: parse_board("1x6"), "board: '1x6' is not COLSxROWS"),
        (lambda: parse_board("9x6", square_mm=0.0), "square size: 0 mm"),
    ],
)
def test_bad_boards_are_refused(make, message):
    with pytest.raises(CalibrationError, match=message.replace("(", r"\(")):
        make()


def _drawn_board(square_px=30, origin=(95, 140)):
    """A fronto-parallel 9x6 board (10x7 squares) on white, drawn exactly."""
    image = np.full((480, 640), 255, np.uint8)
    r0, c0 = origin
    for i in range(7):
        for j in range(10):
            if (i + j) % 2 == 0:
                image[r0 + i * square_px : r0 + (i + 1) * square_px, c0 + j * square_px : c0 + (j + 1) * square_px] = 0
    return image


def test_find_corners_returns_the_inner_corners_in_x_col_y_row_order():
    corners = find_corners(cv2.cvtColor(_drawn_board(), cv2.COLOR_GRAY2BGR), BOARD)
    assert corners is not None and corners.shape == (54, 2) and corners.dtype == np.float32
    # Corners sit between pixels 94.5|95.5 etc.: the inner ones at origin + k * square - 0.5.
    xs = np.sort(np.unique(np.round(corners[:, 0])))
    ys = np.sort(np.unique(np.round(corners[:, 1])))
    assert len(xs) == 9 and len(ys) == 6
    assert np.allclose(np.diff(xs), 30) and np.allclose(np.diff(ys), 30)
    assert abs(xs[0] - (140 + 30 - 0.5)) <= 1 and abs(ys[0] - (95 + 30 - 0.5)) <= 1


def test_find_corners_is_none_without_a_board_or_with_another_board():
    assert find_corners(np.full((480, 640, 3), 90, np.uint8), BOARD) is None
    assert find_corners(_drawn_board(), BoardSpec(7, 4)) is None


def test_coverage_grid_counts_every_corner_once():
    grid = coverage_grid(views(), 640, 480)
    assert grid.shape == (6, 8) and grid.sum() == 54 * len(POSES)
    assert coverage_grid([], 640, 480).sum() == 0


def test_undistort_straightens_a_distorted_projection_and_caches_its_maps():
    intrinsics_module._undistort_maps.cache_clear()
    frame = np.zeros((480, 640, 3), np.uint8)
    frame[::40] = 255
    out = undistort(frame, TRUTH)
    assert out.shape == frame.shape and out.dtype == np.uint8
    undistort(frame, TRUTH)
    assert intrinsics_module._undistort_maps.cache_info().hits == 1
    # A point seen through the lens lands where the ideal camera would see it.
    ideal = Intrinsics.pinhole(520.0, 640, 480)
    seen = project_board(BOARD, TRUTH, (0.0, 0.0, 0.0), (150.0, 100.0, 500.0))[0]
    straight = project_board(BOARD, ideal, (0.0, 0.0, 0.0), (150.0, 100.0, 500.0))[0]
    dot = np.zeros((480, 640), np.uint8)
    cv2.circle(dot, (int(round(seen[0] * 16)), int(round(seen[1] * 16))), 3 * 16, 255, -1, cv2.LINE_AA, 4)
    moments = cv2.moments(undistort(dot, TRUTH))
    centre = (moments["m10"] / moments["m00"], moments["m01"] / moments["m00"])
    assert np.hypot(*(np.array(centre) - straight)) < 0.5 < np.hypot(*(seen - straight))


def test_the_calibration_message_round_trips():
    message = TRUTH.to_message()
    assert isinstance(message, CameraIntrinsics)
    assert message.distortion_model == "plumb_bob" and message.d == TRUTH.distortion
    assert len(message.k) == 9 and len(message.p) == 12 and len(message.r) == 9
    assert Intrinsics.from_message(message) == TRUTH


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"camera_matrix": (1.0,) * 8}, "8 camera-matrix and 5 distortion numbers"),
        ({"distortion": (0.0,) * 3}, "9 camera-matrix and 3 distortion numbers"),
        ({"camera_matrix": (float("inf"),) + (0.0,) * 8}, "must be finite"),
        ({"camera_matrix": (-5.0, 0, 1, 0, 5.0, 1, 0, 0, 1)}, "focal lengths fx = -5"),
    ],
)
def test_malformed_intrinsics_are_refused(kwargs, message):
    base = {"cols_px": 640, "rows_px": 480, "camera_matrix": TRUTH.camera_matrix}
    with pytest.raises(CalibrationError, match=message):
        Intrinsics(**{**base, **kwargs})
