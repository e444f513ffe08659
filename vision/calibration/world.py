"""Pixels to the table: the lab's model (appendix C.3) or a homography, fitted to correspondences.

The lab's model is `vision.scene.CameraModel` (its `world_to_image` and
`image_to_world` are the appendix C.3 equations, with O the image centre);
this module only finds its beta, theta, T_x, T_y by least squares from N >= 2
points whose pixel (row, col) and world (x_w, y_w) are both known. Every point
gets its residual in cm, so a mistyped coordinate stands out as the worst one.

The homography (N >= 4) drops the lab's assumptions 1 and 3 (camera straight
down, square pixels): [x_w, y_w, 1] ~ H [row, col, 1]. `compare_models` fits
both and says whether the lab's assumptions hold for these points.

Both map the plane the points were measured on: the blocks' top (assumption 2).

>>> from vision.scene import CameraModel
>>> truth = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=20.0)
>>> world = [(25.0, -8.0), (35.0, -8.0), (25.0, 8.0), (35.0, 8.0)]
>>> pixels = [truth.world_to_image(x, y) for x, y in world]
>>> fit = fit_lab_model(pixels, world, 480, 640)
>>> round(fit.camera.beta_px_per_cm, 6), round(fit.camera.theta_deg, 6), fit.rms_cm < 1e-9
(14.0, 20.0, True)
>>> [round(v, 6) for v in fit.image_to_world(240.0, 320.0)]
[30.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rhino.numbers import fixed
from vision.calibration.errors import CalibrationError
from vision.image_header import MAX_IMAGE_SIDE_PX
from vision.scene import CameraModel

__all__ = [
    "CalibrationError",
    "LAB_MIN_POINTS",
    "HOMOGRAPHY_MIN_POINTS",
    "WorldFit",
    "ModelComparison",
    "fit_lab_model",
    "fit_homography",
    "compare_models",
    "check_correspondences",
    "check_image_size",
]

LAB_MIN_POINTS = 2
HOMOGRAPHY_MIN_POINTS = 4
# Points whose spread across their best line is below this fraction of their
# extent are taken as on one line: a homography through them is a guess.
COLLINEAR_TOLERANCE = 1e-3
# compare_models: the lab's assumptions fail when the homography's RMS is below
# this fraction of the lab's and the gain is at least LAB_FAILS_GAIN_CM.
LAB_FAILS_RATIO = 0.5
LAB_FAILS_GAIN_CM = 0.2

Points = Sequence[Sequence[float]]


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

    def with_residuals(self) -> WorldFit:
        """The same map with residuals, RMS and worst point recomputed from its points."""
        return _finish(self.model, self.camera, self.homography, self.pixels_rc, self.world_cm)


@dataclass(frozen=True)
class ModelComparison:
    """Both fits on the same points and what they say about the lab's assumptions."""

    lab: WorldFit
    homography: WorldFit | None  # None: fewer than 4 points, or points that do not fix one
    lab_assumptions_hold: bool
    verdict: str


def _apply_homography(h: np.ndarray, a, b) -> tuple:
    scalar = np.ndim(a) == 0 and np.ndim(b) == 0
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    w = h[2, 0] * a + h[2, 1] * b + h[2, 2]
    u = (h[0, 0] * a + h[0, 1] * b + h[0, 2]) / w
    v = (h[1, 0] * a + h[1, 1] * b + h[1, 2]) / w
    return (float(u), float(v)) if scalar else (u, v)


def check_correspondences(pixels_rc: Points, world_cm: Points, needed: int, model: str) -> tuple[np.ndarray, np.ndarray]:
    """The points as two (N, 2) float arrays, or CalibrationError saying what is wrong.

    >>> check_correspondences([(1, 2), (1, 2)], [(0, 0), (1, 0)], 2, "the lab model")
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: points 1 and 2 have the same pixel (row 1, col 2): each point needs its own block position; move one block and measure again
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
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        if bad.size:
            raise CalibrationError(
                f"point {bad[0] + 1}: the {name} {tuple(arr[bad[0]].tolist())} is not finite; expected real numbers"
            )
    for name, arr, shown in (("pixel", p, "row {:g}, col {:g}"), ("world point", w, "x {:g} cm, y {:g} cm")):
        i, j = _first_duplicate(arr)
        if i >= 0:
            raise CalibrationError(
                f"points {i + 1} and {j + 1} have the same {name} ({shown.format(*arr[i])}): each point needs "
                f"its own block position; move one block and measure again"
            )
    return p, w


def _first_duplicate(arr: np.ndarray) -> tuple[int, int]:
    """Indices (i < j) of the first two equal rows, or (-1, -1)."""
    order = np.lexsort((arr[:, 1], arr[:, 0]))
    s = arr[order]
    same = np.flatnonzero((s[1:] == s[:-1]).all(axis=1))
    if same.size == 0:
        return (-1, -1)
    value = s[same[0]]
    hits = np.flatnonzero((arr == value).all(axis=1))
    return (int(hits[0]), int(hits[1]))


def _finish(model, camera, homography, pixels, world) -> WorldFit:
    p = np.asarray(pixels, dtype=float).reshape(-1, 2)
    w = np.asarray(world, dtype=float).reshape(-1, 2)
    if camera is not None:
        x, y = camera.image_to_world(p[:, 0], p[:, 1])
    else:
        x, y = _apply_homography(np.asarray(homography, dtype=float).reshape(3, 3), p[:, 0], p[:, 1])
    res = np.hypot(np.asarray(x) - w[:, 0], np.asarray(y) - w[:, 1])
    return WorldFit(
        model=model,
        camera=camera,
        homography=homography,
        pixels_rc=tuple((float(r), float(c)) for r, c in p),
        world_cm=tuple((float(a), float(b)) for a, b in w),
        residuals_cm=tuple(float(v) for v in res),
        rms_cm=float(np.sqrt(np.mean(res**2))) if res.size else 0.0,
        worst_index=int(np.argmax(res)) if res.size else 0,
    )


def fit_lab_model(pixels_rc: Points, world_cm: Points, rows_px: int, cols_px: int) -> WorldFit:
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
    p, w = check_correspondences(pixels_rc, world_cm, LAB_MIN_POINTS, "the lab model")
    o_r, o_c = rows_px / 2, cols_px / 2
    dr, dc = p[:, 0] - o_r, p[:, 1] - o_c
    n = len(p)
    a_mat = np.zeros((2 * n, 4))
    # x_w = a dr + b dc + u ;  y_w = -b dr + a dc + v
    a_mat[0::2] = np.column_stack((dr, dc, np.ones(n), np.zeros(n)))
    a_mat[1::2] = np.column_stack((dc, -dr, np.zeros(n), np.ones(n)))
    rhs = w.reshape(-1)
    solution, *_ = np.linalg.lstsq(a_mat, rhs, rcond=None)
    a, b, u, v = (float(t) for t in solution)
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


def _spread_ratio(points: np.ndarray) -> float:
    """Spread across the best line over the spread along it (0: on one line)."""
    centred = points - points.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    return float(s[1] / s[0]) if s[0] > 0 else 0.0


def _check_not_collinear(p: np.ndarray, w: np.ndarray) -> None:
    for name, arr in (("pixels", p), ("world points", w)):
        if _spread_ratio(arr) < COLLINEAR_TOLERANCE:
            raise CalibrationError(
                f"all {len(arr)} {name} lie on one line: a homography needs points spread over the "
                f"table (at least 4, no 3 of 4 on a line); add blocks off that line"
            )
        if len(arr) == HOMOGRAPHY_MIN_POINTS:
            for skip in range(4):
                trio = np.delete(arr, skip, axis=0)
                if _spread_ratio(trio) < COLLINEAR_TOLERANCE:
                    nums = ", ".join(str(i + 1) for i in range(4) if i != skip)
                    raise CalibrationError(
                        f"{name} of points {nums} lie on one line: with 4 points a homography needs no 3 "
                        f"on a line; move one of them or add more points"
                    )


def _normaliser(points: np.ndarray) -> np.ndarray:
    """Hartley's normalisation: centroid to 0, mean distance sqrt(2)."""
    centre = points.mean(axis=0)
    dist = np.sqrt(((points - centre) ** 2).sum(axis=1)).mean()
    s = math.sqrt(2) / dist
    return np.array([[s, 0, -s * centre[0]], [0, s, -s * centre[1]], [0, 0, 1.0]])


def fit_homography(pixels_rc: Points, world_cm: Points) -> WorldFit:
    """The homography [x_w, y_w, 1] ~ H [row, col, 1] from N >= 4 points (normalised DLT).

    Refuses points all on one line, and with exactly 4 points any 3 on a line.

    >>> px = [(100, 100), (100, 500), (400, 100), (400, 500)]
    >>> fit = fit_homography(px, [(0, 0), (0, 40), (30, 0), (30, 40)])
    >>> [round(v, 6) for v in fit.image_to_world(250, 300)], fit.rms_cm < 1e-9
    ([15.0, 20.0], True)
    >>> fit_homography(px[:3] + [(250, 300)], [(0, 0), (0, 40), (30, 0), (15, 20)])
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: pixels of points 2, 3, 4 lie on one line: with 4 points a homography needs no 3 on a line; move one of them or add more points
    """
    p, w = check_correspondences(pixels_rc, world_cm, HOMOGRAPHY_MIN_POINTS, "a homography")
    _check_not_collinear(p, w)
    tp, tw = _normaliser(p), _normaliser(w)
    pn = p @ tp[:2, :2].T + tp[:2, 2]
    wn = w @ tw[:2, :2].T + tw[:2, 2]
    n = len(p)
    one, zero = np.ones(n), np.zeros(n)
    r, c = pn[:, 0], pn[:, 1]
    x, y = wn[:, 0], wn[:, 1]
    a_mat = np.empty((2 * n, 9))
    a_mat[0::2] = np.column_stack((r, c, one, zero, zero, zero, -x * r, -x * c, -x))
    a_mat[1::2] = np.column_stack((zero, zero, zero, r, c, one, -y * r, -y * c, -y))
    _, s, vt = np.linalg.svd(a_mat)
    if s[-2] < 1e-9 * s[0]:
        raise CalibrationError("the points do not fix a homography: spread at least 4 of them over the table")
    hn = vt[-1].reshape(3, 3)
    h = np.linalg.inv(tw) @ hn @ tp
    if abs(h[2, 2]) > 1e-12 * np.abs(h).max():
        h = h / h[2, 2]
    else:
        h = h / np.linalg.norm(h)
    return _finish("homography", None, tuple(float(v) + 0.0 for v in h.reshape(-1)), p, w)


def compare_models(pixels_rc: Points, world_cm: Points, rows_px: int, cols_px: int) -> ModelComparison:
    """The lab model and (with 4 or more points) the homography, and a one-line verdict.

    The lab's assumptions fail when the homography fits much better: its RMS
    below half the lab's and at least 0.2 cm lower.

    >>> from vision.scene import CameraModel
    >>> cam = CameraModel.looking_at(30.0, 0.0, theta_deg=10.0)
    >>> world = [(x, y) for x in (24, 30, 36) for y in (-10, 0, 10)]
    >>> pixels = [cam.world_to_image(x, y) for x, y in world]
    >>> cmp = compare_models(pixels, world, 480, 640)
    >>> cmp.lab_assumptions_hold, cmp.verdict
    (True, 'the lab model fits (RMS 0.00 cm, homography 0.00 cm): its assumptions hold for these points')
    """
    lab = fit_lab_model(pixels_rc, world_cm, rows_px, cols_px)
    n = len(lab.pixels_rc)
    if n < HOMOGRAPHY_MIN_POINTS:
        return ModelComparison(
            lab, None, True,
            f"lab model only (RMS {fixed(lab.rms_cm)} cm): a homography needs at least "
            f"{HOMOGRAPHY_MIN_POINTS} points, {n} given",
        )
    try:
        hom = fit_homography(pixels_rc, world_cm)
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
        f"check point {lab.worst_index + 1}, the worst",
    )
