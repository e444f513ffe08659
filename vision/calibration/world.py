"""Pixels to the table: the lab's model (appendix C.3) or a homography, fitted to correspondences.

The lab's model is `vision.camera_model.CameraModel` (its `world_to_image` and
`image_to_world` are the appendix C.3 equations, with O the image centre);
this module only finds its beta, theta, T_x, T_y by least squares from N >= 2
points whose pixel (row, col) and world (x_w, y_w) are both known. Every point
gets its residual in cm, so a mistyped coordinate stands out as the worst one.

The homography (N >= 4) drops the lab's assumptions 1 and 3 (camera straight
down, square pixels): [x_w, y_w, 1] ~ H [row, col, 1]. `compare_models` fits
both and says whether the lab's assumptions hold for these points.

Both map the plane the points were measured on: the blocks' top (assumption 2).

>>> from vision.camera_model import CameraModel
>>> truth = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=20.0)
>>> world = [(25.0, -8.0), (35.0, -8.0), (25.0, 8.0), (35.0, 8.0)]
>>> pixels = [truth.world_to_image(x, y) for x, y in world]
>>> fit = fit_lab_model(pixels, world, 480, 640)
>>> round(fit.camera.beta_px_per_cm, 6), round(fit.camera.theta_deg, 6), fit.rms_cm < 1e-9
(14.0, 20.0, True)
>>> [round(v, 6) + 0.0 for v in fit.image_to_world(240.0, 320.0)]
[30.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from rhino.numbers import LENGTH_CM, Range, fixed
from vision.calibration.errors import CalibrationError
from vision.camera_model import CameraModel
from vision.cv_types import f64
from vision.image_header import MAX_IMAGE_SIDE_PX

__all__ = [
    "CalibrationError",
    "LAB_MIN_POINTS",
    "HOMOGRAPHY_MIN_POINTS",
    "WorldFit",
    "WorstPoint",
    "ModelComparison",
    "fit_lab_model",
    "fit_homography",
    "compare_models",
    "check_correspondences",
    "check_image_size",
    "homography_problem",
    "PIXEL_RC",
]

LAB_MIN_POINTS = 2
HOMOGRAPHY_MIN_POINTS = 4
# Points whose spread across their best line is below this fraction of their
# extent are taken as on one line: a homography through them is a guess.
COLLINEAR_TOLERANCE = 1e-3
# A pixel coordinate a calibration may hold: far outside any image, finite.
PIXEL_RC = Range(-1e6, 1e6, "px", "a pixel coordinate")
# A fitted homography (pixels -> cm) has a condition number of about 1e4; one
# near 1e10 maps a whole table to a line, and its inverse (world -> pixels) is noise.
HOMOGRAPHY_MAX_CONDITION = 1e10
# compare_models: the lab's assumptions fail when the homography's RMS is below
# this fraction of the lab's and the gain is at least LAB_FAILS_GAIN_CM.
LAB_FAILS_RATIO = 0.5
LAB_FAILS_GAIN_CM = 0.2
# WorldFit.worst_point: off the others' fit by this much, and this many times their RMS,
# the worst point is a suspect, not noise.
STANDS_OUT_CM = 0.3
STANDS_OUT_RATIO = 3.0

Points = Sequence[Sequence[float]] | NDArray[np.floating]


@dataclass(frozen=True)
class WorldFit:
    """A fitted pixel -> world map with the residual of every point it was fitted to.

    `camera` is the lab model (model "lab"), `homography` the 9 numbers of H,
    row-major, with [x_w, y_w, 1] ~ H [row, col, 1] (model "homography").
    `residuals_cm[i]` is |map(pixel i) - world i|; `worst_index` the largest.
    """

    model: str
    camera: CameraModel | None
    homography: tuple[float, ...] | None
    pixels_rc: tuple[tuple[float, float], ...]
    world_cm: tuple[tuple[float, float], ...]
    residuals_cm: tuple[float, ...]
    rms_cm: float
    worst_index: int

    def image_to_world(self, row, col) -> tuple:
        """World (x_w, y_w) in cm of pixel(s) (row, col): floats or numpy arrays."""
        if self.camera is not None:
            return self.camera.image_to_world(row, col)
        return _apply_homography(self._h(), row, col)

    def world_to_image(self, x_cm, y_cm) -> tuple:
        """Pixel(s) (row, col) of world point(s) (x_w, y_w) on the calibrated plane."""
        if self.camera is not None:
            return self.camera.world_to_image(x_cm, y_cm)
        return _apply_homography(np.linalg.inv(self._h()), x_cm, y_cm)

    def _h(self) -> np.ndarray:
        return np.asarray(self.homography, dtype=float).reshape(3, 3)

    def worst_point(self) -> WorstPoint | None:
        """The worst point judged against the others: the fit refitted without it.

        A mistyped coordinate pulls a least-squares fit towards itself, so its own
        residual understates it; fitted without it, the others agree to their noise
        and it lies far off. None when too few points remain to judge (the lab
        model needs 4 points, a homography 6).
        """
        n = len(self.pixels_rc)
        needed = (LAB_MIN_POINTS if self.camera is not None else HOMOGRAPHY_MIN_POINTS) + 2
        if n < needed:
            return None
        i = self.worst_index
        p = np.delete(np.asarray(self.pixels_rc, dtype=float), i, axis=0)
        w = np.delete(np.asarray(self.world_cm, dtype=float), i, axis=0)
        try:
            if self.camera is not None:
                others = fit_lab_model(p, w, self.camera.rows_px, self.camera.cols_px)
            else:
                others = fit_homography(p, w)
        except CalibrationError:
            return None
        x, y = others.image_to_world(*self.pixels_rc[i])
        alone = math.hypot(x - self.world_cm[i][0], y - self.world_cm[i][1])
        stands_out = alone > STANDS_OUT_CM and alone > STANDS_OUT_RATIO * others.rms_cm
        return WorstPoint(i, self.residuals_cm[i], alone, others.rms_cm, stands_out)

    def with_residuals(self) -> WorldFit:
        """The same map with residuals, RMS and worst point recomputed from its points."""
        p = np.asarray(self.pixels_rc, dtype=float).reshape(-1, 2)
        w = np.asarray(self.world_cm, dtype=float).reshape(-1, 2)
        return _finish(self.model, self.camera, self.homography, p, w)


@dataclass(frozen=True)
class WorstPoint:
    """The worst point of a fit, and how far off it is from the fit of all the others."""

    index: int
    residual_cm: float  # in the fit of all points
    off_others_cm: float  # from the fit of the other points
    others_rms_cm: float  # how well the others agree among themselves
    stands_out: bool  # most likely a mistyped or mismeasured coordinate, not noise


@dataclass(frozen=True)
class ModelComparison:
    """Both fits on the same points and what they say about the lab's assumptions."""

    lab: WorldFit
    homography: WorldFit | None  # None: fewer than 4 points, or points that do not fix one
    lab_assumptions_hold: bool
    verdict: str


def homography_problem(homography: Sequence[float] | NDArray[np.floating]) -> str:
    """"" when the 9 numbers are a homography to map with (finite, invertible, well
    conditioned), else what is wrong with them: the one check of a fit and of a file.

    >>> homography_problem([0.08, -0.01, 13.6, 0.002, 0.07, -22.3, 0.0003, -0.0003, 1.0])
    ''
    >>> homography_problem([1, 0, 0, 2, 0, 0, 0, 0, 1])
    'it is singular (it maps the table onto a line or a point, and has no inverse)'
    """
    h = np.asarray(homography, dtype=float)
    if h.size != 9 or not np.isfinite(h).all():
        return "it is not 9 finite numbers"
    with np.errstate(all="ignore"):
        condition = float(np.linalg.cond(h.reshape(3, 3)))
    if not math.isfinite(condition) or condition > 1e15:
        return "it is singular (it maps the table onto a line or a point, and has no inverse)"
    if condition > HOMOGRAPHY_MAX_CONDITION:
        return (f"it is ill-conditioned (condition number {condition:.2g}, at most "
                f"{HOMOGRAPHY_MAX_CONDITION:.0g}): it maps the table nearly onto a line")
    return ""


def _apply_homography(h: np.ndarray, a, b) -> tuple:
    scalar = np.ndim(a) == 0 and np.ndim(b) == 0
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    w = h[2, 0] * a + h[2, 1] * b + h[2, 2]
    u = (h[0, 0] * a + h[0, 1] * b + h[0, 2]) / w
    v = (h[1, 0] * a + h[1, 1] * b + h[1, 2]) / w
    return (float(u), float(v)) if scalar else (u, v)


def check_correspondences(
    pixels_rc: Points, world_cm: Points, needed: int, model: str, labels: Sequence[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The points as two (N, 2) float arrays, or CalibrationError saying what is wrong.

    `labels` name the points in messages ("line 3" for a CSV file); "point 1"... by default.

    >>> check_correspondences([(1, 2), (1, 2)], [(0, 0), (1, 0)], 2, "the lab model")
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: point 1 and point 2 have the same pixel (row 1, col 2): each point needs its own block position; move one block and measure again
    """
    try:
        p = np.asarray(pixels_rc, dtype=float)
        w = np.asarray(world_cm, dtype=float)
    except (TypeError, ValueError):
        raise CalibrationError("points: expected pairs of numbers, (row, col) and (x_cm, y_cm)") from None
    if p.ndim != 2 or p.shape[-1] != 2 or w.ndim != 2 or w.shape[-1] != 2:
        if p.size == 0 or w.size == 0:
            p, w = p.reshape(0, 2), w.reshape(0, 2)
        else:
            raise CalibrationError("points: expected pairs of numbers, (row, col) and (x_cm, y_cm)")
    if len(p) != len(w):
        raise CalibrationError(
            f"{len(p)} pixels but {len(w)} world points: each pixel (row, col) needs its world point (x_cm, y_cm)"
        )
    if len(p) < needed:
        raise CalibrationError(
            f"{len(p)} point{'s' if len(p) != 1 else ''} given; {model} needs at least {needed} "
            f"(a pixel and its measured world point each)"
        )
    for name, arr in (("pixel", p), ("world point", w)):
        if np.isfinite(arr).all():
            continue
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        if bad.size:
            raise CalibrationError(
                f"{_labels(labels, len(p))[bad[0]]}: the {name} {tuple(arr[bad[0]].tolist())} is not finite; expected real numbers"
            )
    for name, arr, bounds, columns in (("pixel", p, PIXEL_RC, ("row", "col")),
                                       ("world point", w, LENGTH_CM, ("x_cm", "y_cm"))):
        # The loader's ranges (vision.calibration.file): a fit of these points must load again.
        bad = np.flatnonzero(~((arr >= bounds.low) & (arr <= bounds.high)).all(axis=1))
        if bad.size:
            column = next(k for k in (0, 1) if not bounds.contains(float(arr[bad[0], k])))
            raise CalibrationError(f"{_labels(labels, len(p))[bad[0]]}: the {name}'s "
                                   f"{bounds.problem(columns[column], float(arr[bad[0], column]))}")
    for name, arr, shown in (("pixel", p, "row {:g}, col {:g}"), ("world point", w, "x {:g} cm, y {:g} cm")):
        i, j = _first_duplicate(arr)
        if i >= 0:
            names = _labels(labels, len(p))
            raise CalibrationError(
                f"{names[i]} and {names[j]} have the same {name} ({shown.format(*arr[i])}): each point needs "
                f"its own block position; move one block and measure again"
            )
    return p, w


def _labels(labels: Sequence[str] | None, n: int) -> list[str]:
    if labels is not None and len(labels) == n:
        return [str(x) for x in labels]
    return [f"point {i + 1}" for i in range(n)]


def _first_duplicate(arr: np.ndarray) -> tuple[int, int]:
    """Indices (i < j) of the first two equal rows, or (-1, -1)."""
    # Fast path: each row as one complex number, sorted; equal neighbours mean a duplicate.
    z = np.sort(np.ascontiguousarray(arr, dtype=float).view(np.complex128).ravel())
    if not (z[1:] == z[:-1]).any():
        return (-1, -1)
    order = np.lexsort((arr[:, 1], arr[:, 0]))
    s = arr[order]
    same = np.flatnonzero((s[1:] == s[:-1]).all(axis=1))
    if same.size == 0:
        return (-1, -1)
    value = s[same[0]]
    hits = np.flatnonzero((arr == value).all(axis=1))
    return (int(hits[0]), int(hits[1]))


def _finish(model, camera, homography, p: np.ndarray, w: np.ndarray) -> WorldFit:
    """The fit with its residuals; `p`, `w` are (N, 2) float arrays."""
    if camera is not None:
        x, y = camera.image_to_world(p[:, 0], p[:, 1])
    else:
        x, y = _apply_homography(np.asarray(homography, dtype=float).reshape(3, 3), p[:, 0], p[:, 1])
    res = np.hypot(x - w[:, 0], y - w[:, 1])
    return WorldFit(
        model=model,
        camera=camera,
        homography=homography,
        pixels_rc=tuple(map(tuple, p.tolist())),
        world_cm=tuple(map(tuple, w.tolist())),
        residuals_cm=tuple(res.tolist()),
        rms_cm=math.sqrt(float(res @ res) / res.size) if res.size else 0.0,
        worst_index=int(np.argmax(res)) if res.size else 0,
    )


def fit_lab_model(
    pixels_rc: Points, world_cm: Points, rows_px: int, cols_px: int, labels: Sequence[str] | None = None
) -> WorldFit:
    """Least-squares beta, theta, T_x, T_y of the lab model from N >= 2 correspondences.

    (O_r, O_c) = (rows/2, cols/2), as lab 6.4.2 step 3 says. The inverse map of
    appendix C.3, x_w = (cos th (r - O_r) + sin th (c - O_c)) / beta - (cos th T_x + sin th T_y)
    and y_w = (-sin th (r - O_r) + cos th (c - O_c)) / beta - (-sin th T_x + cos th T_y),
    is linear in a = cos th / beta, b = sin th / beta and the two offsets; solving
    for those minimises the residuals in cm that the fit reports.

    >>> fit = fit_lab_model([(240, 320), (240, 460)], [(30, 0), (30, 10)], 480, 640)
    >>> cam = fit.camera; round(cam.beta_px_per_cm, 9), round(cam.theta_deg, 9), round(cam.tx_cm, 9)
    (14.0, 0.0, -30.0)
    >>> fit_lab_model([(240, 320)], [(30, 0)], 480, 640)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: 1 point given; the lab model needs at least 2 (a pixel and its measured world point each)
    """
    check_image_size(rows_px, cols_px)
    p, w = check_correspondences(pixels_rc, world_cm, LAB_MIN_POINTS, "the lab model", labels)
    o_r, o_c = rows_px / 2, cols_px / 2
    n = len(p)
    # x_w = a dr + b dc + u,  y_w = -b dr + a dc + v  (dr = r - O_r, dc = c - O_c). About the
    # centroids the normal equations decouple: a S = sum(dr x + dc y), b S = sum(dc x - dr y),
    # S = sum(dr^2 + dc^2): the closed form of this least squares.
    mean_p, mean_w = p.sum(axis=0) / n, w.sum(axis=0) / n
    dr, dc = (p - mean_p).T
    x, y = (w - mean_w).T
    s = float(dr @ dr + dc @ dc)
    a = float(dr @ x + dc @ y) / s
    b = float(dc @ x - dr @ y) / s
    mr, mc = float(mean_p[0]) - o_r, float(mean_p[1]) - o_c
    u = float(mean_w[0]) - a * mr - b * mc
    v = float(mean_w[1]) + b * mr - a * mc
    scale = math.hypot(a, b)  # 1 / beta
    if not scale > 0 or not math.isfinite(scale):
        raise CalibrationError("the points do not fix a scale: the pixels and world points must each be distinct")
    beta = 1.0 / scale
    th = math.atan2(b, a)
    # [u, v] = -Rz(-th) T  =>  T = -Rz(th) [u, v]
    tx = -(math.cos(th) * u - math.sin(th) * v)
    ty = -(math.sin(th) * u + math.cos(th) * v)
    camera = CameraModel(rows_px, cols_px, o_r, o_c, beta, math.degrees(th), tx + 0.0, ty + 0.0)
    return _finish("lab", camera, None, p, w)


def check_image_size(rows_px: int, cols_px: int) -> None:
    """CalibrationError unless both sides are whole numbers of pixels from 1 to MAX_IMAGE_SIDE_PX.

    >>> check_image_size(0, 640)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: image size: rows_px = 0; expected a whole number of pixels from 1 to 8192
    """
    for name, v in (("rows_px", rows_px), ("cols_px", cols_px)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 1 <= v <= MAX_IMAGE_SIDE_PX:
            raise CalibrationError(
                f"image size: {name} = {v!r}; expected a whole number of pixels from 1 to {MAX_IMAGE_SIDE_PX}"
            )


def _spread_ratio(sxx: float, syy: float, sxy: float) -> float:
    """Spread across the best line over the spread along it (0: on one line).

    The square root of the eigenvalue ratio of the scatter matrix [[sxx, sxy], [sxy, syy]].
    """
    half_gap = math.hypot((sxx - syy) / 2, sxy)
    big, small = (sxx + syy) / 2 + half_gap, max((sxx + syy) / 2 - half_gap, 0.0)
    return math.sqrt(small / big) if big > 0 else 0.0


def _spreads(p: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """`_spread_ratio` of the pixels and of the world points, from one 4x4 scatter matrix."""
    both = np.concatenate((p, w), axis=1)
    centred = both - both.sum(axis=0) / len(both)
    s = (centred.T @ centred).tolist()
    return _spread_ratio(s[0][0], s[1][1], s[0][1]), _spread_ratio(s[2][2], s[3][3], s[2][3])


def _check_not_collinear(p: np.ndarray, w: np.ndarray, labels: Sequence[str] | None) -> None:
    for name, arr, spread in zip(("pixels", "world points"), (p, w), _spreads(p, w), strict=True):
        if spread < COLLINEAR_TOLERANCE:
            raise CalibrationError(
                f"all {len(arr)} {name} lie on one line: a homography needs points spread over the "
                f"table (at least 4, no 3 of 4 on a line); add blocks off that line"
            )
        if len(arr) == HOMOGRAPHY_MIN_POINTS:
            for skip in range(4):
                trio = np.delete(arr, skip, axis=0)
                if _spreads(trio, trio)[0] < COLLINEAR_TOLERANCE:
                    names = _labels(labels, len(p))
                    trio_names = ", ".join(names[i] for i in range(4) if i != skip)
                    raise CalibrationError(
                        f"the {name} of {trio_names} lie on one line: with 4 points a homography needs no 3 "
                        f"on a line; move one of them or add more points"
                    )


def fit_homography(pixels_rc: Points, world_cm: Points, labels: Sequence[str] | None = None) -> WorldFit:
    """The homography [x_w, y_w, 1] ~ H [row, col, 1] from N >= 4 points (cv2.findHomography, method 0).

    Refuses points all on one line, and with exactly 4 points any 3 on a line.

    >>> px = [(100, 100), (100, 500), (400, 100), (400, 500)]
    >>> fit = fit_homography(px, [(0, 0), (0, 40), (30, 0), (30, 40)])
    >>> [round(v, 6) + 0.0 for v in fit.image_to_world(250, 300)], fit.rms_cm < 1e-9
    ([15.0, 20.0], True)
    >>> fit_homography(px[:3] + [(250, 300)], [(0, 0), (0, 40), (30, 0), (15, 20)])
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: the pixels of point 2, point 3, point 4 lie on one line: with 4 points a homography needs no 3 on a line; move one of them or add more points
    """
    p, w = check_correspondences(pixels_rc, world_cm, HOMOGRAPHY_MIN_POINTS, "a homography", labels)
    _check_not_collinear(p, w, labels)
    # OpenCV's least squares over all points (method 0: no RANSAC), refined by
    # Levenberg-Marquardt on the residuals in world cm, the ones reported.
    h, _ = cv2.findHomography(p, w, 0)
    if h is None or homography_problem(f64(h).reshape(-1)):
        raise CalibrationError("the points do not fix a homography: spread at least 4 of them over the table")
    if abs(h[2, 2]) > 1e-12 * np.abs(h).max():
        h = h / h[2, 2]
    else:
        h = h / np.linalg.norm(h)
    return _finish("homography", None, tuple(float(v) + 0.0 for v in h.reshape(-1)), p, w)


def compare_models(
    pixels_rc: Points, world_cm: Points, rows_px: int, cols_px: int, labels: Sequence[str] | None = None
) -> ModelComparison:
    """The lab model and (with 4 or more points) the homography, and a one-line verdict.

    The lab's assumptions fail when the homography fits much better: its RMS
    below half the lab's and at least 0.2 cm lower.

    >>> from vision.camera_model import CameraModel
    >>> cam = CameraModel.looking_at(30.0, 0.0, theta_deg=10.0)
    >>> world = [(x, y) for x in (24, 30, 36) for y in (-10, 0, 10)]
    >>> pixels = [cam.world_to_image(x, y) for x, y in world]
    >>> cmp = compare_models(pixels, world, 480, 640)
    >>> cmp.lab_assumptions_hold, cmp.verdict
    (True, 'the lab model fits (RMS 0.00 cm, homography 0.00 cm): its assumptions hold for these points')
    """
    lab = fit_lab_model(pixels_rc, world_cm, rows_px, cols_px, labels)
    n = len(lab.pixels_rc)
    if n < HOMOGRAPHY_MIN_POINTS:
        return ModelComparison(
            lab, None, True,
            f"lab model only (RMS {fixed(lab.rms_cm)} cm): a homography needs at least "
            f"{HOMOGRAPHY_MIN_POINTS} points, {n} given",
        )
    try:
        hom = fit_homography(pixels_rc, world_cm, labels)
    except CalibrationError as exc:
        return ModelComparison(lab, None, True, f"lab model only (RMS {fixed(lab.rms_cm)} cm): {exc}")
    both = f"RMS {fixed(lab.rms_cm)} cm, homography {fixed(hom.rms_cm)} cm"
    if n == HOMOGRAPHY_MIN_POINTS:
        return ModelComparison(
            lab, hom, True,
            f"lab model {both}; 4 points fit a homography exactly, so its residuals say nothing: "
            f"add points to compare the models",
        )
    if hom.rms_cm < LAB_FAILS_RATIO * lab.rms_cm and lab.rms_cm - hom.rms_cm >= LAB_FAILS_GAIN_CM:
        # A homography also fits a mirror image, which no camera makes: a swapped or negated
        # coordinate (the lab's rows grow with x_c, columns with y_c).
        mirrored = np.asarray(lab.world_cm) * (1.0, -1.0)
        flipped = fit_lab_model(lab.pixels_rc, mirrored, rows_px, cols_px)
        if flipped.rms_cm < LAB_FAILS_RATIO * lab.rms_cm and flipped.rms_cm < hom.rms_cm + LAB_FAILS_GAIN_CM:
            return ModelComparison(
                lab, hom, False,
                f"the points look mirrored (lab {both}, mirrored {fixed(flipped.rms_cm)} cm): x_cm and y_cm "
                f"swapped, or one of them negated? Rows grow with x_c, columns with y_c (appendix C.3)",
            )
        return ModelComparison(
            lab, hom, False,
            f"the lab's assumptions fail (lab {both}): the camera does not look straight down or its "
            f"pixels are not square; use the homography",
        )
    if lab.rms_cm - hom.rms_cm < LAB_FAILS_GAIN_CM and lab.rms_cm < LAB_FAILS_GAIN_CM:
        return ModelComparison(lab, hom, True, f"the lab model fits ({both}): its assumptions hold for these points")
    return ModelComparison(
        lab, hom, True,
        f"both models fit alike ({both}): the error is in the points, not the lab's assumptions; "
        f"check {_labels(labels, n)[lab.worst_index]}, the worst",
    )
