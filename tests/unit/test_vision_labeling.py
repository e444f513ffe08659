"""4-connected labeling: the numpy two-pass engine, OpenCV's, and the walk-through."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vision.errors import VisionError
from vision.labeling import ENGINES, label_components, resolve_equivalences, same_partition
from vision.scene import default_scene
from vision.synthetic import render_scene
from vision.teaching import MAX_CROP_PX, labeling_walkthrough
from vision.threshold import gray_histogram, object_mask, otsu_threshold, to_grayscale


def _rects(shape, rects):
    mask = np.zeros(shape, bool)
    for r0, c0, r1, c1 in rects:
        mask[r0 : r1 + 1, c0 : c1 + 1] = True
    return mask


RECTS = [(3, 4, 12, 30), (20, 2, 20, 2), (15, 40, 44, 47), (0, 55, 49, 59)]


@pytest.mark.parametrize("engine", ENGINES)
def test_rectangles_have_their_exact_centroid_area_and_box(engine):
    comps = label_components(_rects((50, 60), RECTS), engine)
    assert comps.count == len(RECTS)
    found = {tuple(b): (a, tuple(c)) for b, a, c in
             zip(comps.bbox_rc.tolist(), comps.area_px.tolist(), comps.centroid_rc.tolist(), strict=True)}
    for r0, c0, r1, c1 in RECTS:
        area, centroid = found[(r0, c0, r1, c1)]
        assert area == (r1 - r0 + 1) * (c1 - c0 + 1)
        assert centroid == ((r0 + r1) / 2, (c0 + c1) / 2)


@pytest.mark.parametrize("engine", ENGINES)
def test_blank_mask_has_no_objects(engine):
    comps = label_components(np.zeros((30, 40), bool), engine)
    assert comps.count == 0 and not comps.labels.any()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("shape", [(1, 1), (1, 17), (23, 1), (31, 45)])
def test_all_object_mask_is_one_object(engine, shape):
    comps = label_components(np.ones(shape, bool), engine)
    assert comps.count == 1 and (comps.labels == 1).all()
    assert comps.area_px[0] == shape[0] * shape[1]
    assert comps.centroid_rc[0].tolist() == [(shape[0] - 1) / 2, (shape[1] - 1) / 2]
    assert comps.bbox_rc[0].tolist() == [0, 0, shape[0] - 1, shape[1] - 1]


@pytest.mark.parametrize("engine", ENGINES)
def test_diagonal_neighbours_are_separate_objects(engine):
    checker = (np.add.outer(np.arange(6), np.arange(7)) % 2 == 0)
    comps = label_components(checker, engine)
    assert comps.count == checker.sum() and (comps.area_px == 1).all()


@pytest.mark.parametrize("engine", ENGINES)
def test_shapes_that_need_equivalences_are_one_object(engine):
    u_shape = _rects((10, 10), [(0, 0, 9, 1), (0, 8, 9, 9), (8, 0, 9, 9)])
    # A comb whose teeth meet only at the bottom, and a spiral.
    comb = _rects((9, 15), [(0, c, 8, c) for c in range(0, 15, 2)] + [(8, 0, 8, 14)])
    spiral = _rects((11, 11), [(0, 0, 0, 10), (0, 10, 10, 10), (10, 0, 10, 10), (2, 0, 10, 0),
                               (2, 0, 2, 8), (2, 8, 8, 8), (8, 2, 8, 8), (4, 2, 8, 2), (4, 2, 4, 6)])
    for mask in (u_shape, comb, spiral):
        comps = label_components(mask, engine)
        assert comps.count == 1 and comps.area_px[0] == mask.sum()


def _random_masks():
    rng = np.random.default_rng(5)
    masks = [rng.random((97, 113)) < p for p in (0.05, 0.3, 0.45, 0.55, 0.59, 0.7, 0.95)]
    masks.append(rng.random((1, 300)) < 0.5)
    masks.append(rng.random((300, 1)) < 0.5)
    scene = render_scene(default_scene(), np.random.default_rng(2))
    gray = to_grayscale(scene)
    masks.append(object_mask(gray, otsu_threshold(gray_histogram(gray))))
    return masks


@pytest.mark.parametrize("mask", _random_masks())
def test_both_engines_give_the_same_partition_and_statistics(mask):
    a = label_components(mask, "numpy")
    b = label_components(mask, "opencv")
    assert a.count == b.count
    assert same_partition(a.labels, b.labels)
    # Match objects through a shared pixel, then compare their statistics.
    first_pixel = {}
    for lab_a, lab_b in zip(a.labels[mask].tolist(), b.labels[mask].tolist(), strict=True):
        first_pixel.setdefault(lab_a, lab_b)
    ia = np.array(sorted(first_pixel)) - 1
    ib = np.array([first_pixel[k] for k in sorted(first_pixel)]) - 1
    assert np.array_equal(a.area_px[ia], b.area_px[ib])
    assert np.array_equal(a.bbox_rc[ia], b.bbox_rc[ib])
    assert np.allclose(a.centroid_rc[ia], b.centroid_rc[ib], atol=1e-9)


def test_same_partition_sees_a_merge_or_a_split():
    a = np.array([[1, 0, 2, 2]])
    assert same_partition(a, np.array([[7, 0, 3, 3]]))
    assert not same_partition(a, np.array([[1, 0, 1, 1]]))
    assert not same_partition(a, np.array([[1, 0, 2, 3]]))
    assert not same_partition(a, np.array([[1, 1, 2, 2]]))


def test_equivalences_resolve_to_the_smallest_label_through_chains():
    root = resolve_equivalences(6, np.array([4, 2, 1]), np.array([5, 4, 3]))
    assert root.tolist() == [0, 1, 2, 1, 2, 2]


def test_labeling_refuses_what_is_not_a_boolean_mask():
    with pytest.raises(VisionError):
        label_components(np.ones((3, 3), np.uint8))
    with pytest.raises(VisionError):
        label_components(np.ones((3, 3), bool), "scipy")


def test_walkthrough_shows_the_manuals_two_scans():
    mask = np.array(
        [[0, 1, 0, 1],
         [0, 1, 0, 1],
         [1, 1, 1, 1]], bool)
    trace = labeling_walkthrough(mask, origin_rc=(10, 20))
    assert trace.first_pass.tolist() == [[0, 1, 0, 2], [0, 1, 0, 2], [3, 1, 1, 1]]
    # (2, 1): left 3 meets above 1; (2, 3): left 1 meets above 2.
    assert [(e.row, e.col, e.left, e.above, e.kept, e.merged) for e in trace.equivalences] == [
        (2, 1, 3, 1, 1, 3),
        (2, 3, 1, 2, 1, 2),
    ]
    assert trace.second_pass.tolist() == [[0, 1, 0, 1], [0, 1, 0, 1], [1, 1, 1, 1]]
    assert trace.provisional_count == 3 and trace.origin_rc == (10, 20)


def test_walkthrough_follows_chains_the_pointer_table_would_lose():
    # Labels 1, 2, 3 start in three columns; 2 and 3 merge first (2 is kept),
    # then 1 meets 3 again: 2's group must follow to 1.
    mask = np.array(
        [[1, 0, 1, 0, 1],
         [1, 0, 1, 1, 1],
         [1, 1, 1, 1, 1]], bool)
    trace = labeling_walkthrough(mask)
    assert len(trace.equivalences) == 2
    assert set(np.unique(trace.second_pass[mask])) == {1}


@pytest.mark.parametrize("seed", range(6))
def test_walkthrough_partition_matches_the_engines(seed):
    mask = np.random.default_rng(seed).random((40, 50)) < 0.55
    trace = labeling_walkthrough(mask)
    assert same_partition(trace.second_pass, label_components(mask, "numpy").labels)
    assert trace.first_pass.max() == trace.provisional_count


def test_walkthrough_refuses_large_or_empty_crops():
    with pytest.raises(VisionError, match="too large"):
        labeling_walkthrough(np.ones((65, 64), bool))
    assert 64 * 64 == MAX_CROP_PX
    with pytest.raises(VisionError):
        labeling_walkthrough(np.ones((0, 3), bool))


@settings(max_examples=150, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 24), st.integers(1, 24))))
def test_engines_and_walkthrough_agree_on_any_small_mask(mask):
    a = label_components(mask, "numpy")
    b = label_components(mask, "opencv")
    assert same_partition(a.labels, b.labels) and a.count == b.count
    assert np.array_equal(np.sort(a.area_px), np.sort(b.area_px))
    assert same_partition(labeling_walkthrough(mask).second_pass, a.labels)


@pytest.mark.parametrize("seed", range(6))
def test_replace_components_equals_labeling_the_cut_mask_again(seed):
    """Cutting pixels out of some components (emptying others) and labeling only their boxes
    gives the same partition and statistics as labeling the whole cut mask again."""
    from vision.labeling import replace_components

    rng = np.random.default_rng(seed)
    mask = rng.random((60, 80)) < 0.55
    before = label_components(mask)
    cut = mask.copy()
    kept = {}
    for i in rng.choice(before.count, size=min(8, before.count), replace=False).tolist():
        r0, c0, r1, c1 = before.bbox_rc[i].tolist()
        pixels = before.labels[r0 : r1 + 1, c0 : c1 + 1] == i + 1
        keep = pixels & (rng.random(pixels.shape) < (0.0 if i % 3 == 0 else 0.6))
        kept[i] = keep
        cut[r0 : r1 + 1, c0 : c1 + 1] &= ~(pixels & ~keep)
    after, changed = replace_components(before, kept)
    again = label_components(cut)
    assert same_partition(after.labels, again.labels)
    # Same statistics, matched by each component's label at its first pixel.
    order = [int(after.labels.ravel()[np.flatnonzero(again.labels.ravel() == k + 1)[0]]) - 1
             for k in range(again.count)]
    assert sorted(order) == list(range(after.count))
    np.testing.assert_array_equal(after.area_px[order], again.area_px)
    np.testing.assert_allclose(after.centroid_rc[order], again.centroid_rc)
    np.testing.assert_array_equal(after.bbox_rc[order], again.bbox_rc)
    assert changed <= set(range(after.count))
