"""Synthetic chessboard views: the intrinsics wizard's calibration recovers the simulated camera."""

import doctest

import cv2
import numpy as np
import pytest

import vision.calibration.chessboard as chessboard_module
from vision.calibration.chessboard import BOARD_POSES, BoardPose, ChessboardScene, render_chessboard
from vision.calibration.intrinsics import (
    BoardSpec,
    Intrinsics,
    calibrate_intrinsics,
    find_corners,
    project_board,
)
from vision.sim_view import SimulatedView
from vision.sources import SyntheticCamera
from vision.synthetic import render_static

TRUTH = Intrinsics.pinhole(500.0, 640, 480, (-0.25, 0.08, 0.0, 0.0, 0.0))


def test_docstring_examples():
    assert doctest.testmod(chessboard_module, optionflags=doctest.ELLIPSIS).failed == 0


def _seen_px(distortion, pixels):
    """Where the true camera matrix with `distortion` shows the points an ideal one shows at `pixels`."""


    normalized = cv2.undistortPoints(pixels.reshape(-1, 1, 2), TRUTH.matrix, None).reshape(-1, 2)
    rays = np.concatenate([normalized, np.ones((len(pixels), 1))], axis=1)
    seen, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), TRUTH.matrix, np.asarray(distortion))
    return seen.reshape(-1, 2)


def test_calibrating_from_the_tour_recovers_a_distorted_camera_within_one_percent():
    scene = ChessboardScene(TRUTH)
    camera = SyntheticCamera(scene, seed=5)
    corner_sets = []
    for _ in BOARD_POSES:
        corners = find_corners(camera.read().image, scene.board)
        assert corners is not None, scene.pose
        corner_sets.append(corners)
        scene.next_pose()
    assert scene.pose_index == 0
    fit = calibrate_intrinsics(corner_sets, scene.board, 640, 480)
    got = fit.intrinsics
    for name, value, true in zip(("fx", "fy", "cx", "cy"), (*got.focal_px, *got.principal_point_px),
                                 (*TRUTH.focal_px, *TRUTH.principal_point_px), strict=True):
        assert value == pytest.approx(true, rel=0.01), name
    assert got.focal_px[0] == pytest.approx(500.0, rel=0.002)
    assert got.distortion[0] == pytest.approx(-0.25, abs=0.02)
    # k2 and k3 trade off against each other; what the lens does to the image must agree.
    # (Over the part of the image the tour covers with corners: beyond it nothing pins the fit.)
    grid = np.stack(np.meshgrid(np.linspace(80, 560, 13), np.linspace(80, 400, 9)), axis=2).reshape(-1, 2)
    assert np.abs(_seen_px(got.distortion, grid) - _seen_px(TRUTH.distortion, grid)).max() < 0.3
    assert got.rms_px < 0.2 and max(fit.view_errors_px) < 0.3


def test_the_corners_found_are_where_the_camera_projects_them():
    board = BoardSpec()
    pose = BOARD_POSES[5]
    image = render_chessboard(TRUTH, board, pose)
    rotation, origin = pose.placement(TRUTH, board)


    expected = project_board(board, TRUTH, cv2.Rodrigues(rotation)[0].ravel(), origin)
    found = find_corners(image, board)
    assert found is not None
    # OpenCV may number the corners from the other end of the board.
    error = min(np.abs(found - expected).max(), np.abs(found[::-1] - expected).max())
    assert error < 0.15


def test_every_pose_shows_the_whole_board_inside_the_image():
    board = BoardSpec()
    for pose in BOARD_POSES:
        rotation, origin = pose.placement(TRUTH, board)
        import cv2

        margin = 2 * board.square_mm
        outline = np.array([[-margin, -margin, 0], [(board.inner_cols - 1) * board.square_mm + margin, -margin, 0],
                            [-margin, (board.inner_rows - 1) * board.square_mm + margin, 0],
                            [(board.inner_cols - 1) * board.square_mm + margin,
                             (board.inner_rows - 1) * board.square_mm + margin, 0]])
        seen, _ = cv2.projectPoints(outline, cv2.Rodrigues(rotation)[0], origin, TRUTH.matrix, TRUTH.dist_coeffs)
        seen = seen.reshape(-1, 2)
        assert (seen >= 0).all() and (seen[:, 0] < 640).all() and (seen[:, 1] < 480).all(), pose
    tilts = [max(abs(p.tilt_x_deg), abs(p.tilt_y_deg)) for p in BOARD_POSES]
    assert sum(20 <= t <= 35 for t in tilts) >= 10


def test_the_simulated_world_shows_the_board_over_its_table(config):
    view = SimulatedView(None, config)
    table = render_static(view.base)
    scene = ChessboardScene(view.intrinsics, background=lambda: table, noise_sigma=0.0)
    image = scene.render()
    assert np.array_equal(image[0, 0], table[0, 0])  # the board leaves the image's corner to the table
    assert find_corners(image, scene.board) is not None


def test_a_board_edge_on_to_the_camera_draws_no_board():
    image = render_chessboard(TRUTH, BoardSpec(), BoardPose(89.9, 0.0), None)
    assert find_corners(image, BoardSpec()) is None
