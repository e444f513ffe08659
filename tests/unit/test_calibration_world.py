"""vision.calibration.world: the lab model and the homography fitted to correspondences, and bad input."""

import math

import numpy as np
import pytest

from vision.calibration.errors import CalibrationError
from vision.calibration.world import compare_models, fit_homography, fit_lab_model
from vision.camera_model import CameraModel

GRID = [(x, y) for x in (20.0, 28.0, 36.0) for y in (-12.0, 0.0, 12.0)]


def _pixels(cam, world):
    return [tuple(float(v) for v in cam.world_to_image(x, y)) for x, y in world]


@pytest.mark.parametrize("theta_deg", [-30.0, -7.0, 0.0, 3.0, 10.0, 20.0, 30.0])
@pytest.mark.parametrize("beta", [8.0, 14.0, 22.5])
@pytest.mark.parametrize("n_points", [2, 9])
def test_exact_recovery_of_the_lab_model(theta_deg, beta, n_points):
    cam = CameraModel.looking_at(31.0, -4.0, beta_px_per_cm=beta, theta_deg=theta_deg)
    world = GRID[:: 4][:n_points] if n_points == 2 else GRID
    fit = fit_lab_model(_pixels(cam, world), world, 480, 640)
    got = fit.camera
    assert got.beta_px_per_cm == pytest.approx(beta, rel=1e-12)
    assert got.theta_deg == pytest.approx(theta_deg, abs=1e-9)
    assert (got.tx_cm, got.ty_cm) == pytest.approx((cam.tx_cm, cam.ty_cm), abs=1e-9)
    assert (got.origin_row_px, got.origin_col_px) == (240.0, 320.0)
    assert fit.rms_cm < 1e-9 and len(fit.residuals_cm) == n_points
    # The numbers put back into appendix C.3 give the world points.
    for (r, c), (x, y) in zip(fit.pixels_rc, world, strict=True):
        assert got.image_to_world(r, c) == pytest.approx((x, y), abs=1e-9)


def test_noise_stays_within_the_issue_tolerances():
    cam = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=17.0)
    rng = np.random.default_rng(3)
    world = np.column_stack((rng.uniform(18, 42, 30), rng.uniform(-18, 18, 30)))
    r, c = cam.world_to_image(world[:, 0], world[:, 1])
    pixels = np.column_stack((r, c)) + rng.normal(0, 0.5, (30, 2))
    fit = fit_lab_model(pixels, world, 480, 640)
    assert fit.camera.beta_px_per_cm == pytest.approx(14.0, rel=0.01)
    assert fit.camera.theta_deg == pytest.approx(17.0, abs=0.5)
    assert math.hypot(fit.camera.tx_cm - cam.tx_cm, fit.camera.ty_cm - cam.ty_cm) < 0.3
    assert 0.01 < fit.rms_cm < 0.1  # half a pixel at 14 px/cm is about 0.05 cm
    assert not fit.worst_point().stands_out


def test_a_mistyped_coordinate_is_the_worst_point_by_a_wide_margin():
    cam = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=12.0)
    rng = np.random.default_rng(1)
    world = [(x, y) for x, y in GRID[:8]]
    pixels = [(r + rng.normal(0, 0.3), c + rng.normal(0, 0.3)) for r, c in _pixels(cam, world)]
    typed = list(world)
    typed[5] = (world[5][0], world[5][1] + 3.0)  # 3 cm off: a slip of the pen
    fit = fit_lab_model(pixels, typed, 480, 640)
    res = sorted(fit.residuals_cm)
    assert fit.worst_index == 5 and res[-1] > 2 * res[-2]
    worst = fit.worst_point()
    assert worst.index == 5 and worst.stands_out
    # Fitted without it, the others agree to their noise and it is the 3 cm off it was typed.
    assert worst.off_others_cm == pytest.approx(3.0, abs=0.2)
    assert worst.off_others_cm > 30 * worst.others_rms_cm
    clean = fit_lab_model(pixels, world, 480, 640).worst_point()
    assert not clean.stands_out and clean.off_others_cm < 0.1


def test_vectorised_map_equals_the_point_by_point_map():
    cam = CameraModel.looking_at(30.0, 2.0, theta_deg=25.0)
    fit = fit_lab_model(_pixels(cam, GRID), GRID, 480, 640)
    rows, cols = np.linspace(0, 479, 50), np.linspace(0, 639, 50)
    xs, ys = fit.image_to_world(rows, cols)
    assert xs.shape == (50,)
    for i in (0, 17, 49):
        assert fit.image_to_world(float(rows[i]), float(cols[i])) == pytest.approx((xs[i], ys[i]))
    assert fit.world_to_image(*fit.image_to_world(100.0, 200.0)) == pytest.approx((100.0, 200.0))


def _tilted(world):
    """Pixels of a camera looking obliquely at the table: a projective map, not a similarity."""
    h = np.array([[14.0, 1.5, 20.0], [-0.8, 13.0, 330.0], [0.004, -0.0015, 1.0]])
    pts = np.column_stack((np.asarray(world), np.ones(len(world)))) @ h.T
    return [(float(a), float(b)) for a, b in pts[:, :2] / pts[:, 2:]]


def test_homography_recovers_a_tilted_camera_and_the_verdict_says_the_lab_fails():
    pixels = _tilted(GRID)
    hom = fit_homography(pixels, GRID)
    assert hom.model == "homography" and hom.camera is None and len(hom.homography) == 9
    assert hom.rms_cm < 1e-4
    for (r, c), (x, y) in zip(pixels, GRID, strict=True):
        assert hom.image_to_world(r, c) == pytest.approx((x, y), abs=1e-4)
        assert hom.world_to_image(x, y) == pytest.approx((r, c), abs=1e-4)
    xs, ys = hom.image_to_world(np.array([p[0] for p in pixels]), np.array([p[1] for p in pixels]))
    assert np.allclose(xs, [w[0] for w in GRID], atol=1e-4)
    cmp = compare_models(pixels, GRID, 480, 640)
    assert not cmp.lab_assumptions_hold
    assert cmp.lab.rms_cm > 0.3 and cmp.homography.rms_cm < 1e-4
    assert "the lab's assumptions fail" in cmp.verdict and "homography" in cmp.verdict


def test_the_verdict_for_a_straight_down_camera_and_for_few_points():
    cam = CameraModel.looking_at(30.0, 0.0, theta_deg=-20.0)
    cmp = compare_models(_pixels(cam, GRID), GRID, 480, 640)
    assert cmp.lab_assumptions_hold and "assumptions hold" in cmp.verdict
    three = compare_models(_pixels(cam, GRID[:3:2] + GRID[4:5]), GRID[:3:2] + GRID[4:5], 480, 640)
    assert three.homography is None and "needs at least 4 points" in three.verdict
    corners = [GRID[0], GRID[2], GRID[6], GRID[8]]
    four = compare_models(_pixels(cam, corners), corners, 480, 640)
    assert "4 points fit a homography exactly" in four.verdict


@pytest.mark.parametrize(
    ("pixels", "world", "needed"),
    [
        ([], [], "0 points given; the lab model needs at least 2"),
        ([(1.0, 2.0)], [(3.0, 4.0)], "1 point given; the lab model needs at least 2"),
        ([(1.0, 2.0), (5.0, 6.0)], [(3.0, 4.0)], "2 pixels but 1 world points"),
        ([(1.0, 2.0), (1.0, 2.0)], [(3.0, 4.0), (5.0, 4.0)], "point 1 and point 2 have the same pixel"),
        ([(1.0, 2.0), (9.0, 2.0)], [(3.0, 4.0), (3.0, 4.0)], "have the same world point (x 3 cm, y 4 cm)"),
        ([(1.0, float("nan")), (9.0, 2.0)], [(3.0, 4.0), (5.0, 4.0)], "point 1: the pixel"),
        ([(1.0, 2.0), (9.0, 2.0)], [(3.0, 4.0), (float("inf"), 4.0)], "point 2: the world point"),
        ([(1.0, 2.0, 3.0), (9.0, 2.0, 1.0)], [(3.0, 4.0), (5.0, 4.0)], "expected pairs of numbers"),
        ([("a", 2.0), (9.0, 2.0)], [(3.0, 4.0), (5.0, 4.0)], "expected pairs of numbers"),
    ],
)
def test_degenerate_input_to_the_lab_model_is_refused_with_the_reason(pixels, world, needed):
    with pytest.raises(CalibrationError, match=None) as err:
        fit_lab_model(pixels, world, 480, 640)
    assert needed in str(err.value)


@pytest.mark.parametrize("size", [(0, 640), (480, -1), (480, 640.0), (True, 640), (480, 10**6)])
def test_a_bad_image_size_is_refused(size):
    with pytest.raises(CalibrationError, match="image size"):
        fit_lab_model([(1, 2), (3, 4)], [(0, 0), (1, 1)], *size)


def test_degenerate_input_to_the_homography_is_refused_with_the_reason():
    line = [(float(i), 2.0 * i) for i in range(6)]
    with pytest.raises(CalibrationError, match="3 points given; a homography needs at least 4"):
        fit_homography(line[:3], GRID[:3])
    with pytest.raises(CalibrationError, match="all 6 pixels lie on one line"):
        fit_homography([(100.0 + 10 * i, 50.0 + 20 * i) for i in range(6)], GRID[:6])
    with pytest.raises(CalibrationError, match="all 6 world points lie on one line"):
        fit_homography(_tilted(GRID[:6]), [(10.0 + i, 5.0 + i) for i in range(6)])
    four_px = [(100.0, 100.0), (100.0, 300.0), (100.0, 500.0), (400.0, 300.0)]
    with pytest.raises(CalibrationError, match="the pixels of point 1, point 2, point 3 lie on one line"):
        fit_homography(four_px, [(0, 0), (0, 20), (5, 40), (30, 20)])
    with pytest.raises(CalibrationError, match="line 3 and line 7 have the same pixel"):
        fit_homography([(1, 1), (2, 5), (9, 9), (2, 5)], GRID[:4], labels=["line 2", "line 3", "line 5", "line 7"])


def test_five_points_with_three_on_a_line_still_fit():
    world = [(0.0, 0.0), (0.0, 20.0), (0.0, 40.0), (30.0, 0.0), (30.0, 40.0)]
    fit = fit_homography(_tilted(world), world)
    assert fit.rms_cm < 1e-4


def test_swapped_world_coordinates_are_called_mirrored_not_a_tilted_camera():
    cam = CameraModel.looking_at(30.0, 0.0, theta_deg=8.0)
    swapped = [(y, x) for x, y in GRID]
    cmp = compare_models(_pixels(cam, GRID), swapped, 480, 640)
    assert not cmp.lab_assumptions_hold
    assert "mirrored" in cmp.verdict and "swapped" in cmp.verdict
