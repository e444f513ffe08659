"""Grayscale, histogram, Otsu's threshold (ours against OpenCV's) and binarizing."""

import cv2
import numpy as np
import pytest

from vision.errors import VisionError
from vision.scene import default_scene
from vision.synthetic import render_scene
from vision.threshold import (
    between_class_variance,
    binarize,
    gray_histogram,
    object_mask,
    otsu_threshold,
    to_grayscale,
)


def _hist(**counts):
    hist = np.zeros(256, np.int64)
    for key, n in counts.items():
        hist[int(key[1:])] = n
    return hist


def test_grayscale_uses_opencv_weights():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (50, 70, 3), dtype=np.uint8)
    b, g, r = (img[:, :, i].astype(float) for i in range(3))
    expected = 0.299 * r + 0.587 * g + 0.114 * b
    # OpenCV rounds fixed-point weights: within a hair over half a level.
    assert np.abs(to_grayscale(img).astype(float) - expected).max() <= 0.51
    gray = img[:, :, 0]
    assert to_grayscale(gray) is gray


def test_histogram_counts_every_pixel():
    rng = np.random.default_rng(4)
    gray = rng.integers(0, 256, (37, 91), dtype=np.uint8)
    hist = gray_histogram(gray)
    assert hist.shape == (256,) and hist.sum() == gray.size
    assert np.array_equal(hist, np.bincount(gray.ravel(), minlength=256))


@pytest.mark.parametrize(
    "hist, expected",
    [
        (_hist(z0=10, z255=10), 127),  # q0 jumps from 0 to 1/2 and stays: a plateau 0..254
        (_hist(z0=5, z1=5), 0),  # the only split: q0(0) = 1/2, q0(1) = 1
        (_hist(z254=3, z255=9), 254),
        (_hist(z0=1, z100=1, z200=1000), 149),  # 0 and 100 against 200: the gap 100..199
    ],
)
def test_otsu_where_q0_is_zero_or_one_does_not_divide_by_zero(hist, expected):
    with np.errstate(all="raise"):
        assert otsu_threshold(hist) == expected
        var_b = between_class_variance(hist)
    # Below the first value q0 = 0, from the last value on q0 = 1: no split there.
    values = np.flatnonzero(hist)
    assert np.isnan(var_b[: values[0]]).all() and np.isnan(var_b[values[-1] :]).all()
    assert not np.isnan(var_b[values[0] : values[-1]]).any()


@pytest.mark.parametrize("value", [0, 1, 128, 254, 255])
def test_single_valued_histogram_has_no_threshold(value):
    with np.errstate(all="raise"):
        assert otsu_threshold(_hist(**{f"z{value}": 1000})) is None


def test_empty_histogram_has_no_threshold_and_bad_ones_are_refused():
    assert otsu_threshold(np.zeros(256, np.int64)) is None
    with pytest.raises(VisionError):
        otsu_threshold(np.ones(255))
    with pytest.raises(VisionError):
        otsu_threshold(np.full(256, -1))


def _varied_images():
    rng = np.random.default_rng(11)
    images = {}
    for i, (w0, m0, m1, s) in enumerate(
        [(0.5, 60, 190, 15), (0.05, 40, 220, 8), (0.9, 100, 140, 20), (0.3, 20, 60, 30)]
    ):
        n = 200 * 300
        dark = rng.random(n) < w0
        vals = np.where(dark, rng.normal(m0, s, n), rng.normal(m1, s, n))
        images[f"bimodal{i}"] = np.clip(vals, 0, 255).astype(np.uint8).reshape(200, 300)
    images["uniform_noise"] = rng.integers(0, 256, (120, 160), dtype=np.uint8)
    images["gradient"] = np.tile(np.arange(256, dtype=np.uint8), (50, 1))
    images["two_values"] = np.where(rng.random((64, 64)) < 0.3, 30, 200).astype(np.uint8)
    images["three_values"] = rng.choice(np.array([10, 90, 250], np.uint8), (80, 80))
    images["tiny"] = np.array([[0, 255], [3, 250]], np.uint8)
    images["narrow"] = rng.integers(100, 104, (40, 40), dtype=np.uint8)
    images["scene"] = cv2.cvtColor(render_scene(default_scene(), np.random.default_rng(0)),
                                   cv2.COLOR_BGR2GRAY)
    scene_rgb = default_scene(240, 320)
    images["scene_small"] = cv2.cvtColor(render_scene(scene_rgb, np.random.default_rng(1)),
                                         cv2.COLOR_BGR2GRAY)
    return images


@pytest.mark.parametrize("name, gray", list(_varied_images().items()))
def test_our_otsu_splits_like_opencv(name, gray):
    """Same partition of the pixels as cv2.threshold(..., THRESH_OTSU).

    The threshold numbers may differ, and only where it does not matter: on
    an empty gap of the histogram every level gives the same split and the
    same between-class variance; OpenCV takes the gap's lowest level and we
    take its middle. So the test compares the partition, and where the
    numbers differ it checks both are optimal and no pixel lies between them.
    """
    ours = otsu_threshold(gray_histogram(gray))
    theirs, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    theirs = int(theirs)
    assert ours is not None
    assert np.array_equal(gray <= ours, gray <= theirs), (name, ours, theirs)
    if ours != theirs:
        lo, hi = sorted((ours, theirs))
        assert not ((gray > lo) & (gray <= hi)).any()
        var_b = between_class_variance(gray_histogram(gray))
        assert var_b[ours] == pytest.approx(var_b[theirs], rel=1e-9)


def test_otsu_separates_two_clear_modes_in_the_middle_of_the_gap():
    gray = np.array([[20] * 30 + [200] * 70], np.uint8)
    t = otsu_threshold(gray_histogram(gray))
    assert 20 <= t < 200 and t == (20 + 199) // 2


def test_objects_are_at_or_below_the_threshold_and_drawn_black():
    gray = np.array([[0, 99, 100, 101, 255]], np.uint8)
    mask = object_mask(gray, 100)
    assert mask.tolist() == [[True, True, True, False, False]]
    assert binarize(mask).tolist() == [[0, 0, 0, 255, 255]]
    assert not object_mask(gray, None).any()


@pytest.mark.parametrize(
    "bad", [np.zeros((0, 5), np.uint8), np.zeros((4, 4), np.float32), "not an image",
            np.zeros((2, 2, 2), np.uint8)]
)
def test_bad_images_are_refused_with_a_message(bad):
    with pytest.raises(VisionError):
        to_grayscale(bad)
