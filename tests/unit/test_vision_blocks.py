"""Issue 13: the blocks preset, shadows, glare, cables, uneven light, background difference.

Each filter is tested on a synthetic scene that needs it: the lab's global Otsu
("any") is shown to be fooled by the scene, and the preset (or mode) to report
exactly the scene's blocks, each centroid within 0.5 px of the truth.
"""

from dataclasses import replace

import cv2
import numpy as np
import pytest

from vision.background import Background, difference_mask, shadow_pixels
from vision.errors import VisionError
from vision.objects import ELONGATED, HOLLOW, ON_EDGE, SHADOW, TOO_BIG, TOO_SMALL
from vision.pipeline import VisionParams, analyze
from vision.scene import Block, Cable, Spotlight, arm_shadow, cluttered_scene, default_scene
from vision.synthetic import render_scene
from vision.threshold import gray_histogram, otsu_threshold, to_grayscale

BLOCKS = VisionParams(objects="blocks", color_mode=True)
BASE = default_scene()
TRUTH = BASE.block_centroids_rc()


def _frame(scene, seed=1):
    return render_scene(scene, np.random.default_rng(seed))


def _errors_px(result, truth=TRUTH):
    """For each true centroid, the distance to the nearest reported object (inf if none)."""
    return [min((float(np.hypot(o.centroid_rc[0] - r, o.centroid_rc[1] - c)) for o in result.objects),
                default=float("inf")) for r, c in truth]


def _exactly_the_blocks(result, truth=TRUTH, tol_px=0.5):
    errors = _errors_px(result, truth)
    assert result.object_count == len(truth), (result.object_count, [o.centroid_rc for o in result.objects])
    assert max(errors) <= tol_px, errors


def _shadow_scene():
    blue = BASE.blocks[0]
    return replace(BASE, shadow=arm_shadow((0.0, -30.0), (blue.x_cm + 4.0, blue.y_cm - 3.0, 10.0)))


@pytest.mark.parametrize("jpeg_quality", [None, 70])
def test_cluttered_scene_blocks_and_colour_report_exactly_the_blocks(jpeg_quality):
    scene = cluttered_scene(jpeg_quality=jpeg_quality)
    result = analyze(_frame(scene), BLOCKS)
    _exactly_the_blocks(result, scene.block_centroids_rc())
    reasons = {d.reason for d in result.dropped}
    assert SHADOW in reasons and ON_EDGE in reasons  # the arm's shadow; the cable off the bottom edge


def test_the_labs_default_mode_on_the_cluttered_scene_is_the_manuals_procedure():
    frame = _frame(cluttered_scene())
    result = analyze(frame)
    gray = to_grayscale(frame)
    assert result.threshold == otsu_threshold(gray_histogram(gray))
    # Every 4-connected component of z <= threshold with the noise threshold's size or more.
    count, _, stats, _ = cv2.connectedComponentsWithStats((gray <= result.threshold).view(np.uint8),
                                                          connectivity=4)
    sizes = sorted(stats[1:, cv2.CC_STAT_AREA][stats[1:, cv2.CC_STAT_AREA] >= result.min_area_px])
    assert sorted(o.area_px for o in result.objects) == sizes
    assert result.object_count != len(TRUTH)  # and so it is fooled: the shadow, the cable, split blocks


def test_shadow_over_a_block_is_split_off_and_dropped_as_a_shadow():
    frame = _frame(_shadow_scene())
    plain = analyze(frame)
    assert _errors_px(plain)[0] > 5  # the lab's mode: the blue block is one object with the shadow
    result = analyze(frame, BLOCKS)
    _exactly_the_blocks(result)
    shadows = [d for d in result.dropped if d.reason == SHADOW]
    assert len(shadows) == 1 and shadows[0].area_px > 5 * result.objects[0].area_px


def test_shadow_pixels_keep_the_tables_chromaticity_and_black_blocks_are_not_shadows():
    board = BASE.board.color_bgr
    half = tuple(int(v * 0.55) for v in board)
    pixels = np.array([[half, (45, 45, 45), (120, 40, 15), board]], np.uint8)
    assert shadow_pixels(pixels, board).tolist() == [[True, False, False, False]]


def test_a_cable_across_the_board_is_dropped_as_elongated():
    scene = replace(BASE, cables=(Cable((20.0, -10.0), (25.0, 0.0), (22.0, 10.0)),))
    frame = _frame(scene)
    assert analyze(frame).object_count == 5  # the cable is an object; the two pale blocks are lost
    result = analyze(frame, BLOCKS)
    _exactly_the_blocks(result)
    assert [d.reason for d in result.dropped if d.area_px > 1000] == [ELONGATED]


def test_glare_that_splits_glossy_blocks_is_filled():
    scene = replace(BASE, blocks=tuple(replace(b, glossy=True) for b in BASE.blocks))
    frame = _frame(scene)
    assert analyze(frame).object_count > 6  # dark glossy blocks come apart at the highlight
    _exactly_the_blocks(analyze(frame, BLOCKS))


def test_uneven_light_the_adaptive_threshold_keeps_the_dim_corner_out():
    scene = replace(BASE, spotlight=Spotlight((0.2, 0.85), 0.35))
    frame = _frame(scene)
    otsu = analyze(frame)
    block_px = max(o.area_px for o in analyze(_frame(BASE)).objects)
    assert max(o.area_px for o in otsu.objects) > 5 * block_px  # the dim corner joins the objects
    adaptive = analyze(frame, VisionParams(threshold_mode="adaptive"))
    dark = [t for t, b in zip(TRUTH, BASE.blocks, strict=True) if sum(b.color_bgr) < 400]
    assert adaptive.object_count == len(dark) and max(o.area_px for o in adaptive.objects) < 1.2 * block_px
    assert max(_errors_px(adaptive, dark)) <= 0.5
    _exactly_the_blocks(analyze(frame, replace(BLOCKS, threshold_mode="adaptive")), tol_px=1.5)


def test_background_difference_removes_the_holes_and_finds_pale_blocks_without_colour():
    empty = Background.from_frame(_frame(replace(BASE, blocks=()), seed=5))
    frame = _frame(BASE)
    assert analyze(frame).components.count > 100  # the pegboard's holes
    result = analyze(frame, VisionParams(threshold_mode="background", background=empty))
    assert result.components.count < 20 and result.threshold is None
    _exactly_the_blocks(result)
    assert difference_mask(frame, frame).sum() == 0


def test_a_learned_background_tells_the_shadow_from_the_blocks_in_each_mode():
    empty = Background.from_frame(_frame(replace(BASE, blocks=()), seed=5))
    frame = _frame(_shadow_scene())
    for params in (replace(BLOCKS, background=empty),
                   VisionParams(objects="blocks", threshold_mode="background", background=empty)):
        result = analyze(frame, params)
        _exactly_the_blocks(result)
        assert SHADOW in {d.reason for d in result.dropped}, params.mode_text


def test_touching_blocks_are_parted():
    a, b = BASE.blocks[1], BASE.blocks[3]
    # Side by side, the second half a block further along x: they touch along half an edge.
    pair = (replace(a, x_cm=30.0, y_cm=5.0, yaw_deg=0.0, peg=False),
            replace(b, x_cm=30.0 + a.size_cm * 0.5, y_cm=5.0 + a.size_cm * 0.98, yaw_deg=0.0, peg=False))
    scene = replace(BASE, blocks=pair + BASE.blocks[4:])
    truth = scene.block_centroids_rc()
    frame = _frame(scene)
    assert min(_errors_px(analyze(frame), truth)[:2]) > 5  # one object for the two
    result = analyze(frame, BLOCKS)
    assert result.object_count == len(truth)
    assert max(_errors_px(result, truth)) <= 2.0


def _drawn(shapes):
    img = np.full((200, 300, 3), 235, np.uint8)
    for draw in shapes:
        draw(img)
    return img


def test_each_reason_names_what_the_component_is():
    frame = _drawn([
        lambda im: cv2.rectangle(im, (20, 20), (59, 59), (40, 40, 160), -1),   # block
        lambda im: cv2.rectangle(im, (80, 20), (119, 59), (40, 160, 40), -1),  # block
        lambda im: cv2.circle(im, (180, 40), 22, (150, 40, 40), 4),            # a ring
        lambda im: cv2.rectangle(im, (20, 100), (140, 110), (30, 30, 30), -1),  # a bar
        lambda im: cv2.rectangle(im, (200, 100), (299, 199), (30, 30, 30), -1),  # off the edge
        lambda im: cv2.rectangle(im, (40, 140), (124, 190), (30, 30, 30), -1),  # a big slab
        lambda im: cv2.rectangle(im, (160, 150), (172, 162), (30, 30, 30), -1),  # a chip
    ])
    result = analyze(frame, VisionParams(objects="blocks", min_area_px=50))
    assert [o.bbox_rc for o in result.objects] == [(20, 20, 59, 59), (20, 80, 59, 119)]
    def reason_at(row, col):
        (reason,) = [d.reason for d in result.dropped if d.bbox_rc[0] <= row <= d.bbox_rc[2]
                     and d.bbox_rc[1] <= col <= d.bbox_rc[3]]
        return reason

    assert reason_at(40, 180) == HOLLOW
    assert reason_at(105, 80) == ELONGATED
    assert reason_at(150, 250) == ON_EDGE
    assert reason_at(165, 80) == TOO_BIG
    assert reason_at(156, 166) == TOO_SMALL
    # From the calibration: blocks of 30 px are expected, so the 40 px squares are too big.
    by_edge = analyze(frame, VisionParams(objects="blocks", min_area_px=50, block_edge_px=25.0))
    assert by_edge.object_count == 0 and TOO_BIG in {d.reason for d in by_edge.dropped}
    # A maximum by hand replaces the upper bound.
    assert analyze(frame, VisionParams(objects="blocks", min_area_px=50, max_area_px=1500)).object_count == 0


def test_shapes_of_objects_in_the_labs_mode_and_the_json():
    frame = _drawn([lambda im: cv2.rectangle(im, (20, 30), (99, 49), (40, 40, 160), -1)])
    result = analyze(frame)
    (obj,) = result.measured_objects
    assert obj.shape.aspect_ratio == pytest.approx(4.0) and obj.shape.fill_ratio == pytest.approx(1.0)
    assert obj.shape.angle_deg == pytest.approx(90.0) and not obj.shape.touches_edge
    assert obj.shape.mean_bgr == pytest.approx((40.0, 40.0, 160.0))
    data = result.to_json()
    assert data["objects"][0]["mean_bgr"] == [40.0, 40.0, 160.0] and data["objects"][0]["aspect_ratio"] == 4.0
    turned = cv2.boxPoints(((150.0, 100.0), (40.0, 40.0), 30.0)).astype(np.int32)
    square = analyze(_drawn([lambda im: cv2.fillPoly(im, [turned], (40, 40, 160))])).measured_objects[0]
    assert square.shape.aspect_ratio < 1.1 and square.shape.fill_ratio > 0.9


def test_a_new_noise_threshold_redoes_the_preset():
    result = analyze(_frame(_shadow_scene()), BLOCKS)
    again = result.with_min_area(result.min_area_px)
    assert [o.centroid_rc for o in again.objects] == [o.centroid_rc for o in result.objects]
    assert analyze(_frame(BASE), BLOCKS).with_min_area(5000).object_count == 0


def test_bad_parameters_and_backgrounds_are_refused():
    with pytest.raises(VisionError, match="below the noise threshold"):
        VisionParams(min_area_px=100, max_area_px=50)
    with pytest.raises(VisionError, match="learned frame of the empty table"):
        VisionParams(threshold_mode="background")
    with pytest.raises(VisionError, match="learned frame"):
        VisionParams(threshold_mode="background", background=Background((1, 2, 3)))
    with pytest.raises(VisionError, match="unknown threshold mode"):
        VisionParams(threshold_mode="local")
    with pytest.raises(VisionError, match="unknown object filter"):
        VisionParams(objects="cubes")
    small = Background.from_frame(np.zeros((10, 20, 3), np.uint8))
    with pytest.raises(VisionError, match="20x10 pixels, the frame 640x480"):
        analyze(_frame(BASE), VisionParams(objects="blocks", background=small))


def test_a_blocks_only_view_keeps_every_block_the_automatic_range_adapts():
    big = tuple(replace(b, size_cm=4.0) for b in BASE.blocks)  # 1.56 times the area
    scene = replace(BASE, blocks=big)
    _exactly_the_blocks(analyze(_frame(scene), BLOCKS), scene.block_centroids_rc())
    one = replace(BASE, blocks=(Block(*BASE.board.hole_cm(8, 0), (35, 30, 160)),))
    _exactly_the_blocks(analyze(_frame(one), BLOCKS), one.block_centroids_rc())


def test_background_difference_finds_a_pale_block_in_the_dim_corner_and_no_specks():
    scene = cluttered_scene()
    empty = Background.from_frame(_frame(replace(scene, blocks=()), seed=5))
    result = analyze(_frame(scene), VisionParams(threshold_mode="background", background=empty,
                                                 objects="blocks"))
    # The pink block sits where the lamp leaves about half the light: 21 levels off, not 38.
    _exactly_the_blocks(result, scene.block_centroids_rc())
    assert result.components.count < 20  # sensor noise on both frames makes no specks


@pytest.mark.parametrize("mode", ["otsu", "adaptive", "background"])
@pytest.mark.parametrize("objects", ["any", "blocks"])
@pytest.mark.parametrize("color", [False, True])
def test_the_four_views_and_the_walkthrough_work_in_every_mode(mode, objects, color):
    scene = cluttered_scene()
    empty = Background.from_frame(_frame(replace(scene, blocks=()), seed=5))
    result = analyze(_frame(scene), VisionParams(threshold_mode=mode, background=empty, objects=objects,
                                                 color_mode=color))
    views = result.views()
    assert set(views) == {"color", "gray", "thresholded", "objects"}
    assert all(views[name].shape[:2] == (480, 640) for name in views)
    # The thresholded view is the mask that was labeled; the walk-through labels a crop of it.
    r, c = (int(v) for v in TRUTH[0])
    trace = result.walkthrough((r - 6, c - 6, r + 6, c + 6))
    assert trace is not None and result.thresholded[r, c] == 0
    assert result.object_at(r, c) is not None
    assert result.params.mode_text in result.to_json()["mode"]
