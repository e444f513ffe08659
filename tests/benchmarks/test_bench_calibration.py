"""Calibration speed: pixels -> world for every object of a frame, and the fit of 100 points.

Goals on the 2-core machine (issue 12): each well under 1 ms, asserted on the
measured median (`make bench`). Each is measured beside a peer in the same
run: the map against a per-point Python loop over the same appendix C.3
equations; the lab fit against cv2.estimateAffinePartial2D (the same
four-parameter similarity, robustly); the homography fit, which calls
cv2.findHomography (method 0) itself, against that call alone: the price of
the checks and the residuals.
"""

import timeit

import cv2
import numpy as np
import pytest

from vision.calibration.world import fit_homography, fit_lab_model
from vision.camera_model import CameraModel

GOAL_S = 1e-3
N_OBJECTS = 30
N_FIT = 100
TRUTH = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=17.0)


def _points(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    world = np.column_stack((rng.uniform(15, 45, n), rng.uniform(-20, 20, n)))
    r, c = TRUTH.world_to_image(world[:, 0], world[:, 1])
    pixels = np.column_stack((r, c)) + rng.normal(0, 0.3, (n, 2))
    return pixels, world


def _best_per_call_s(fn, number: int = 200) -> float:
    """Best of 7 timings: the least disturbed by the rest of the machine."""
    return min(timeit.repeat(fn, number=number, repeat=7)) / number


def _goal(benchmark, report, what: str) -> None:
    if benchmark.disabled:
        return
    median_s = benchmark.stats.stats.median
    line = f"{what}: median {median_s * 1e6:.1f} us (goal {GOAL_S * 1e6:g} us)"
    report(line)
    assert median_s <= GOAL_S, line


@pytest.mark.peer
def test_map_all_objects_of_a_frame(benchmark, report):
    pixels, world = _points(N_OBJECTS)
    fit = fit_lab_model(pixels, world, TRUTH.rows_px, TRUTH.cols_px)
    rows, cols = pixels[:, 0].copy(), pixels[:, 1].copy()
    xs, ys = benchmark(fit.image_to_world, rows, cols)
    assert np.hypot(xs - world[:, 0], ys - world[:, 1]).max() < 0.2
    _goal(benchmark, report, f"pixel -> world of {N_OBJECTS} centroids")
    if benchmark.disabled:
        return
    cam = fit.camera

    def per_point_loop():
        return [cam.image_to_world(r, c) for r, c in zip(rows.tolist(), cols.tolist(), strict=True)]

    ours = _best_per_call_s(lambda: fit.image_to_world(rows, cols), 2000)
    loop = _best_per_call_s(per_point_loop, 2000)
    report(f"vectorised {ours * 1e6:.1f} us vs per-point Python loop {loop * 1e6:.1f} us ({loop / ours:.1f}x)")
    assert ours < loop


@pytest.mark.peer
def test_fit_lab_model_100_points(benchmark, report):
    pixels, world = _points(N_FIT, seed=1)
    fit = benchmark(fit_lab_model, pixels, world, TRUTH.rows_px, TRUTH.cols_px)
    assert abs(fit.camera.theta_deg - TRUTH.theta_deg) < 0.1
    _goal(benchmark, report, f"lab-model fit of {N_FIT} points")
    if benchmark.disabled:
        return
    src, dst = pixels.astype(np.float32), world.astype(np.float32)

    def opencv():
        return cv2.estimateAffinePartial2D(src, dst, method=cv2.LMEDS)

    ours = _best_per_call_s(lambda: fit_lab_model(pixels, world, TRUTH.rows_px, TRUTH.cols_px))
    peer = _best_per_call_s(opencv)
    report(f"ours {ours * 1e6:.1f} us vs cv2.estimateAffinePartial2D {peer * 1e6:.1f} us")


@pytest.mark.peer
def test_fit_homography_100_points(benchmark, report):
    pixels, world = _points(N_FIT, seed=2)
    fit = benchmark(fit_homography, pixels, world)
    assert fit.rms_cm < 0.1
    _goal(benchmark, report, f"homography fit of {N_FIT} points")
    if benchmark.disabled:
        return
    src, dst = pixels.astype(np.float64), world.astype(np.float64)
    h_cv, _ = cv2.findHomography(src, dst, 0)
    np.testing.assert_allclose(h_cv / h_cv[2, 2], np.reshape(fit.homography, (3, 3)), rtol=1e-2, atol=1e-6)
    ours = _best_per_call_s(lambda: fit_homography(pixels, world))
    peer = _best_per_call_s(lambda: cv2.findHomography(src, dst, 0))
    report(f"ours {ours * 1e6:.1f} us (checks, fit, residuals) vs cv2.findHomography(method 0) alone "
           f"{peer * 1e6:.1f} us")
