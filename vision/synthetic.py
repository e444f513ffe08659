"""Drawing a `Scene` as the overhead camera would see it: board, holes, blocks, gripper.

Each pixel shows what lies under its centre on the block-top plane, found
through the scene's lens (vision.projection): the lab model's straight-down
camera by default, or a tilted camera with lens distortion.

The static picture (everything but the sensor noise) is drawn once per scene
and cached, so a 10 Hz synthetic camera only pays for the noise. Pixels are
painted where their centre falls inside a shape (no anti-aliasing), which
keeps the expected centroids exact.

What real tables add (vision.clutter), each off unless the scene asks: the
cable and the lamp's spot belong to the cached board; the glare is painted
with each block; the arm's shadow moves with the arm, so it is applied with
the blocks and the gripper (its gain cached by position); JPEG re-encodes
each frame after the noise.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from vision.camera_model import CameraModel
from vision.clutter import (
    GLARE_BGR,
    apply_shadow,
    glare_inside,
    jpeg_round_trip,
    paint_cable,
    spot_gain,
)
from vision.projection import Projection, pixel_world_cm
from vision.scene import PEG_BGR, Block, Cable, Gripper, Pegboard, Scene, Spotlight
from vision.threshold import BgrImage


def _window(view: Projection, x_cm: float, y_cm: float, radius_cm: float):
    """The (row, col) slices of the image that can contain a disc around (x, y)."""
    if view.ideal:
        camera = view.camera
        r, c = camera.world_to_image(x_cm, y_cm)
        half = radius_cm * camera.beta_px_per_cm + 2
        r0, r1 = max(0, int(r - half)), min(camera.rows_px, int(r + half) + 1)
        c0, c1 = max(0, int(c - half)), min(camera.cols_px, int(c + half) + 1)
    else:
        # Through a tilted, distorted lens: the box around the disc's outline, seen.
        a = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
        rows, cols = view.world_to_image(x_cm + radius_cm * np.cos(a), y_cm + radius_cm * np.sin(a))
        if not (np.isfinite(rows).all() and np.isfinite(cols).all()):
            return None
        r0, r1 = max(0, int(rows.min()) - 2), min(view.rows_px, int(rows.max()) + 3)
        c0, c1 = max(0, int(cols.min()) - 2), min(view.cols_px, int(cols.max()) + 3)
    if r0 >= r1 or c0 >= c1:
        return None
    return slice(r0, r1), slice(c0, c1)


def _paint(image, gain, win, inside, color) -> None:
    """Paint `color`, dimmed by the lighting gain, where `inside` holds in window `win`."""
    target = image[win]
    if gain is None:
        target[inside] = color
    else:
        # The same float64 product and truncation as lighting the whole frame at once.
        lit = gain[win][inside][:, None] * np.asarray(color, np.float64)
        target[inside] = np.clip(lit, 0, 255).astype(np.uint8)


def _paint_rect(image, gain, x, y, center_cm, size_cm, angle_deg, color, view) -> None:
    """Paint a rectangle (size along, across) rotated by angle about its centre."""
    cx, cy = center_cm
    win = _window(view, cx, cy, math.hypot(*size_cm) / 2)
    if win is None:
        return
    wx, wy = x[win] - cx, y[win] - cy
    a = math.radians(angle_deg)
    u = math.cos(a) * wx + math.sin(a) * wy
    v = -math.sin(a) * wx + math.cos(a) * wy
    inside = (np.abs(u) <= size_cm[0] / 2) & (np.abs(v) <= size_cm[1] / 2)
    _paint(image, gain, win, inside, color)


def _paint_disc(image, gain, x, y, center_cm, radius_cm, color, view) -> None:
    win = _window(view, center_cm[0], center_cm[1], radius_cm)
    if win is None:
        return
    inside = np.hypot(x[win] - center_cm[0], y[win] - center_cm[1]) <= radius_cm
    _paint(image, gain, win, inside, color)


def _paint_block(image, gain, x, y, block: Block, view: Projection) -> None:
    center = (block.x_cm, block.y_cm)
    _paint_rect(image, gain, x, y, center, (block.size_cm, block.size_cm), block.yaw_deg,
                block.color_bgr, view)
    if block.peg:
        _paint_disc(image, gain, x, y, center, block.peg_diameter_cm / 2, PEG_BGR, view)
    if block.glossy:
        win = _window(view, block.x_cm, block.y_cm, block.size_cm * math.sqrt(0.5))
        if win is not None:
            image[win][glare_inside(x[win] - block.x_cm, y[win] - block.y_cm, block)] = GLARE_BGR


def _paint_gripper(image, gain, x, y, g: Gripper, view: Projection) -> None:
    across, along = g.body_cm
    _paint_rect(image, gain, x, y, (g.x_cm, g.y_cm), (along, across), g.roll_deg, g.color_bgr,
                view)
    # The fingers stand out either side of the body, across the opening.
    a = math.radians(g.roll_deg)
    for side in (-1, 1):
        off = side * (g.opening_cm / 2 + 0.4)
        fx = g.x_cm - math.sin(a) * off
        fy = g.y_cm + math.cos(a) * off
        _paint_rect(image, gain, x, y, (fx, fy), (along * 0.4, 0.8), g.roll_deg, (40, 40, 45),
                    view)


@lru_cache(maxsize=4)
def _light_gain(
    camera: CameraModel, falloff: float, spot: Spotlight | None = None
) -> NDArray[np.float64] | None:
    """The lighting per pixel: a gradient from 1.0 at the top-left corner to 1 - falloff at the
    other, times the lamp's spot if there is one."""
    if not falloff and spot is None:
        return None
    rows, cols = camera.rows_px, camera.cols_px
    gain = 1.0 - falloff * (
        np.arange(rows)[:, None] / (2 * rows) + np.arange(cols)[None, :] / (2 * cols)
    )
    if spot is not None:
        gain = gain * spot_gain(camera, spot)
    gain.setflags(write=False)
    return gain


@lru_cache(maxsize=4)
def _lit_board(
    view: Projection,
    board: Pegboard,
    table_bgr: tuple[int, int, int],
    falloff: float,
    spot: Spotlight | None = None,
    cables: tuple[Cable, ...] = (),
) -> BgrImage:
    """Table, board, holes and cables under the lighting: what no block changes (cached).

    A moving arm changes the scene every frame; only the blocks and the gripper
    are painted again, so a live synthetic camera stays cheap.
    """
    camera = view.camera
    x, y = pixel_world_cm(view)
    image = np.empty((camera.rows_px, camera.cols_px, 3), np.uint8)
    image[:] = table_bgr
    on_board = (x >= board.x_min_cm) & (x <= board.x_max_cm) & (y >= board.y_min_cm) & (
        y <= board.y_max_cm
    )
    image[on_board] = board.color_bgr
    # Distance to the nearest hole centre of the grid.
    hx = x - board.hole_x0_cm
    hy = y - board.hole_y0_cm
    dx = hx - board.pitch_cm * np.round(hx / board.pitch_cm)
    dy = hy - board.pitch_cm * np.round(hy / board.pitch_cm)
    holes = on_board & (dx * dx + dy * dy <= (board.hole_diameter_cm / 2) ** 2)
    image[holes] = board.hole_color_bgr
    for cable in cables:
        paint_cable(image, view, cable)
    gain = _light_gain(camera, falloff, spot)
    if gain is not None:
        image = np.clip(image * gain[:, :, None], 0, 255).astype(np.uint8)
    image.setflags(write=False)
    return image


@lru_cache(maxsize=4)
def render_static(scene: Scene) -> BgrImage:
    """The scene without sensor noise (read-only, cached per scene).

    >>> from vision.scene import default_scene
    >>> render_static(default_scene()).shape
    (480, 640, 3)
    """
    view = Projection(scene.camera, scene.lens)
    x, y = pixel_world_cm(view)
    image = _lit_board(
        view, scene.board, scene.table_bgr, scene.light_falloff, scene.spotlight, scene.cables
    ).copy()
    gain = _light_gain(scene.camera, scene.light_falloff, scene.spotlight)
    for block in scene.blocks:
        _paint_block(image, gain, x, y, block, view)
    if scene.shadow is not None:  # on the table and the blocks, under the gripper (it is higher)
        apply_shadow(image, view, scene.shadow)
    if scene.gripper is not None:
        _paint_gripper(image, gain, x, y, scene.gripper, view)
    image.setflags(write=False)
    return image


def render_scene(scene: Scene, rng: np.random.Generator | None = None) -> BgrImage:
    """One camera frame of the scene: the static picture plus fresh sensor noise.

    >>> from vision.scene import default_scene
    >>> frame = render_scene(default_scene(), np.random.default_rng(0))
    >>> frame.shape, frame.dtype
    ((480, 640, 3), dtype('uint8'))
    """
    static = render_static(scene)
    if scene.noise_sigma <= 0:
        frame = static.copy()
    else:
        rng = rng or np.random.default_rng()
        noise = rng.standard_normal(static.shape, dtype=np.float32)
        noise *= scene.noise_sigma
        noise += static
        frame = np.clip(noise, 0, 255, out=noise).astype(np.uint8)
    if scene.jpeg_quality:
        frame = jpeg_round_trip(frame, scene.jpeg_quality)
    return frame
