"""The whole pipeline on drawn and synthetic images: objects, noise, ROI, colour mode, views."""

from dataclasses import replace

import numpy as np
import pytest

from vision.colors import ColorMemory, assign_colors
from vision.errors import VisionError
from vision.objects import auto_min_area, split_sizes
from vision.pipeline import VisionParams, VisionPipeline, analyze
from vision.scene import LIGHT_PINK_BGR, PALE_YELLOW_BGR, Gripper, default_scene
from vision.synthetic import render_scene

BOARD = 225
RECTS = [(10, 12, 29, 41), (50, 70, 79, 89), (5, 100, 14, 104)]


def _drawn(shape=(100, 130), rects=RECTS, value=30, specks=()):
    img = np.full(shape + (3,), BOARD, np.uint8)
    for r0, c0, r1, c1 in rects:
        img[r0 : r1 + 1, c0 : c1 + 1] = value
    for r, c in specks:
        img[r, c] = value
    return img


@pytest.mark.parametrize("engine", ["numpy", "opencv"])
def test_drawn_rectangles_give_exact_centroids_largest_first(engine):
    res = analyze(_drawn(specks=[(90, 5), (95, 120)]), VisionParams(engine=engine, min_area_px=5))
    assert res.threshold is not None and 30 <= res.threshold < BOARD
    areas = [(r1 - r0 + 1) * (c1 - c0 + 1) for r0, c0, r1, c1 in RECTS]
    assert [o.area_px for o in res.objects] == sorted(areas, reverse=True)
    assert [o.id for o in res.objects] == [1, 2, 3]
    by_box = {o.bbox_rc: o for o in res.objects}
    for r0, c0, r1, c1 in RECTS:
        assert by_box[(r0, c0, r1, c1)].centroid_rc == ((r0 + r1) / 2, (c0 + c1) / 2)
    assert res.noise_count == 2 and res.object_count == 3


def test_json_form_matches_the_cli_contract():
    data = analyze(_drawn(), VisionParams(min_area_px=1)).to_json()
    assert set(data) == {"mode", "threshold", "object_count", "objects", "dropped"}
    assert data["mode"] == "global Otsu, any objects" and data["dropped"] == []
    assert data["object_count"] == len(data["objects"]) == 3
    first = data["objects"][0]
    assert set(first) == {"id", "area_px", "centroid_rc", "bbox_rc", "fill_ratio", "aspect_ratio",
                          "angle_deg", "mean_bgr"}
    assert first["centroid_rc"] == [19.5, 26.5] and first["bbox_rc"] == [10, 12, 29, 41]


def test_blank_image_has_no_threshold_and_no_objects():
    res = analyze(np.full((60, 80, 3), 255, np.uint8))
    assert res.threshold is None and res.object_count == 0 and res.components.count == 0
    assert (res.thresholded == 255).all() and (res.objects_view == 255).all()


@pytest.mark.parametrize("value", [0, 77, 200])
def test_single_valued_image_has_nothing_to_separate(value):
    res = analyze(np.full((40, 50), value, np.uint8))
    assert res.threshold is None and res.object_count == 0
    assert res.to_json() == {"mode": "global Otsu, any objects", "threshold": None, "object_count": 0,
                             "objects": [], "dropped": []}


@pytest.mark.parametrize("engine", ["numpy", "opencv"])
def test_all_object_image_is_one_object_centred(engine):
    res = analyze(np.full((41, 61), 20, np.uint8), VisionParams(engine=engine, fixed_threshold=100))
    assert res.object_count == 1
    obj = res.objects[0]
    assert obj.area_px == 41 * 61 and obj.centroid_rc == (20.0, 30.0)
    assert obj.bbox_rc == (0, 0, 40, 60) and (res.thresholded == 0).all()


def test_bad_frames_and_parameters_are_refused_with_a_message():
    with pytest.raises(VisionError, match="empty"):
        analyze(np.zeros((0, 10, 3), np.uint8))
    with pytest.raises(VisionError, match="uint8"):
        analyze(np.zeros((10, 10), np.float64))
    with pytest.raises(VisionError):
        VisionParams(min_area_px=0)
    with pytest.raises(VisionError):
        VisionParams(engine="magic")
    with pytest.raises(VisionError, match="outside"):
        analyze(_drawn(), VisionParams(roi_rc=(200, 200, 300, 300)))
    with pytest.raises(VisionError, match="r0 <= r1"):
        analyze(_drawn(), VisionParams(roi_rc=(50, 0, 10, 10)))


def test_roi_ignores_what_is_off_the_table():
    img = _drawn()
    img[:, 115:] = 60  # a dark floor beyond the table's right edge
    whole = analyze(img, VisionParams(min_area_px=20))
    assert max(o.area_px for o in whole.objects) == 100 * 15  # the floor is the largest "object"
    roi = (0, 0, 99, 110)
    res = analyze(img, VisionParams(min_area_px=20, roi_rc=roi))
    assert res.histogram.sum() == 100 * 111
    assert sorted(o.bbox_rc for o in res.objects) == sorted(RECTS)
    # Coordinates stay in the full frame; the mask is empty outside the ROI.
    off = analyze(img, VisionParams(min_area_px=20, roi_rc=(45, 60, 99, 110)))
    assert [o.centroid_rc for o in off.objects] == [(64.5, 79.5)]
    assert not off.mask[:45].any() and off.labels.shape == img.shape[:2]


def test_object_at_reports_the_object_under_a_pixel():
    img = _drawn(specks=[(90, 5)])
    res = analyze(img, VisionParams(min_area_px=5))
    big = res.object_at(20, 20)
    assert big is not None and big.bbox_rc == RECTS[0]
    assert res.object_at(0, 0) is None  # background
    assert res.object_at(90, 5) is None  # noise
    assert res.object_at(-1, 5) is None and res.object_at(5, 500) is None
    inner = analyze(img, VisionParams(min_area_px=5, roi_rc=(40, 60, 99, 129)))
    assert inner.object_at(20, 20) is None and inner.object_at(60, 80).bbox_rc == RECTS[1]


def test_noise_threshold_can_change_without_relabeling_and_colours_stay():
    res = analyze(_drawn(specks=[(90, 5), (95, 120)]), VisionParams(min_area_px=5))
    more = res.with_min_area(1)
    assert more.object_count == 5 and more.components is res.components
    keep = {o.bbox_rc: o.color_bgr for o in res.objects}
    assert all(keep[o.bbox_rc] == o.color_bgr for o in more.objects if o.bbox_rc in keep)
    fewer = res.with_min_area(400)
    assert [o.bbox_rc for o in fewer.objects] == [RECTS[0], RECTS[1]]
    # Dropped objects are painted as background in the objects view.
    r0, c0, r1, c1 = RECTS[2]
    assert (fewer.objects_view[r0 : r1 + 1, c0 : c1 + 1] == 255).all()


def test_four_views_and_the_objects_view_colours():
    res = analyze(_drawn(), VisionParams(min_area_px=1))
    views = res.views()
    assert set(views) == {"color", "gray", "thresholded", "objects"}
    assert views["gray"].shape == (100, 130) and views["objects"].shape == (100, 130, 3)
    assert np.array_equal(views["thresholded"] == 0, res.mask)
    colors = {o.color_bgr for o in res.objects}
    assert len(colors) == 3 and (255, 255, 255) not in colors
    obj = res.objects[0]
    assert tuple(views["objects"][obj.bbox_rc[0], obj.bbox_rc[1]]) == obj.color_bgr
    r, c = (round(v) for v in obj.centroid_rc)
    assert tuple(views["objects"][r, c]) == (0, 0, 0)  # the crosshair
    annotated = res.annotated()
    assert annotated.shape == (100, 130, 3) and not np.array_equal(annotated, res.color)


def test_walkthrough_of_a_crop_of_the_frame():
    res = analyze(_drawn(), VisionParams(min_area_px=1))
    trace = res.walkthrough((8, 10, 20, 20))
    assert trace.origin_rc == (8, 10) and trace.second_pass.shape == (13, 11)
    assert np.array_equal(trace.second_pass > 0, res.mask[8:21, 10:21])


def test_sizes_split_holes_from_blocks():
    holes = np.full(200, 63)
    holes[:30] = np.arange(5, 35)  # holes cut by the edge of the view
    blocks = np.array([1860, 1870, 2100, 2200])
    assert split_sizes(np.concatenate([holes, blocks])) == 1860
    # Objects of 0.1% of the searched area or more are never noise...
    assert auto_min_area(np.array([400, 1600]), 640 * 480) == 307
    # ...and a view of small things only is all noise.
    assert auto_min_area(holes, 640 * 480) == 307
    assert auto_min_area(np.array([], np.int64), 100) == 1 and split_sizes(np.array([9])) == 1


def test_colours_are_unique_and_stay_with_objects_that_stay_put():
    c1, mem = assign_colors(np.array([[10.0, 10.0], [50.0, 80.0], [90.0, 20.0]]))
    assert len(set(c1)) == 3
    # Same objects, jittered and listed in another order, plus a new one.
    c2, mem2 = assign_colors(np.array([[90.4, 19.6], [200.0, 200.0], [10.2, 9.9]]), mem)
    assert c2[0] == c1[2] and c2[2] == c1[0] and c2[1] not in c1
    assert mem2.next_index == 4
    c3, _ = assign_colors(np.array([[60.0, 100.0]]), mem2)  # moved too far: a new colour
    assert c3[0] not in c1 + c2
    assert assign_colors(np.zeros((0, 2)), ColorMemory())[0] == []


def test_synthetic_scene_centroids_match_the_truth_and_colours_hold_across_frames():
    scene = default_scene()
    truth = scene.block_centroids_rc()
    light = {i for i, b in enumerate(scene.blocks) if b.color_bgr in (PALE_YELLOW_BGR, LIGHT_PINK_BGR)}
    pipe = VisionPipeline()
    rng = np.random.default_rng(7)
    first = pipe.process(render_scene(scene, rng))
    second = pipe.process(render_scene(scene, rng))
    for res in (first, second):
        # The grey threshold finds the dark blocks and loses the light ones.
        assert res.object_count == len(truth) - len(light)
        for i, (r, c) in enumerate(truth):
            obj = res.object_at(round(r) + 6, round(c) + 6)
            assert (obj is None) == (i in light)
            if obj is not None:
                assert obj.centroid_rc == pytest.approx((r, c), abs=0.3)
    colors = lambda res: {(round(o.centroid_rc[0]), round(o.centroid_rc[1])): o.color_bgr  # noqa: E731
                          for o in res.objects}
    assert colors(first) == colors(second)


@pytest.mark.parametrize("engine", ["numpy", "opencv"])
def test_colour_mode_finds_the_light_blocks_too(engine):
    scene = default_scene()
    res = analyze(render_scene(scene, np.random.default_rng(3)),
                  VisionParams(color_mode=True, engine=engine))
    assert res.object_count == len(scene.blocks)
    for r, c in scene.block_centroids_rc():
        obj = res.object_at(round(r) + 6, round(c) + 6)
        assert obj is not None and obj.centroid_rc == pytest.approx((r, c), abs=0.5)


def test_gripper_in_view_is_seen_and_engines_agree_on_the_scene():
    scene = default_scene()
    with_gripper = type(scene)(camera=scene.camera, blocks=scene.blocks,
                               gripper=Gripper(31.0, -3.0, roll_deg=30.0))
    frame = render_scene(with_gripper, np.random.default_rng(0))
    a = analyze(frame, VisionParams(engine="numpy"))
    b = analyze(frame, VisionParams(engine="opencv"))
    assert a.object_count == b.object_count == 4 + 3  # body and two fingers
    assert [o.to_json() for o in a.objects] == [o.to_json() for o in b.objects]


def test_pipeline_keeps_parameters_and_redoes_the_last_frame():
    pipe = VisionPipeline(VisionParams(min_area_px=1))
    assert pipe.set_min_area(5) is None
    pipe.process(_drawn(specks=[(90, 5)]))
    redone = pipe.set_min_area(1)
    assert redone is pipe.last and redone.object_count == 4
    pipe.set_params(engine="numpy", roi_rc=(0, 0, 40, 60))
    assert pipe.process(_drawn()).object_count == 1


def test_grey_and_four_channel_frames_work_like_colour_ones():
    bgr = _drawn()
    expected = analyze(bgr, VisionParams(min_area_px=1)).to_json()
    gray = bgr[:, :, 0].copy()
    bgra = np.dstack([bgr, np.full(bgr.shape[:2], 255, np.uint8)])
    for frame in (gray, gray[:, :, None], bgra):
        res = analyze(frame, VisionParams(min_area_px=1))
        assert res.to_json() == expected and res.color.shape == bgr.shape


def test_automatic_noise_threshold_on_an_empty_board_and_on_blocks_only():
    scene = default_scene()
    empty = analyze(render_scene(replace(scene, blocks=()), np.random.default_rng(0)))
    assert empty.components.count > 200 and empty.object_count == 0  # holes only
    no_holes = replace(scene, board=replace(scene.board, hole_diameter_cm=0.0))
    blocks_only = analyze(render_scene(no_holes, np.random.default_rng(0)))
    assert blocks_only.object_count == 4 and blocks_only.noise_count == 0
