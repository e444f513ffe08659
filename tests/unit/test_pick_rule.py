"""Issue 27: one rule turns a pixel into a pick-and-place request, for the app and the CLI alike
(vision/pick_rule.py)."""

import pytest

from vision.objects import VisionObject
from vision.pick_rule import NotABlock, object_under, pick_place_request


def to_world(row, col):
    return row / 10, col / 10


def obj(id_, centroid, side_px=20, area_px=None):
    r, c = centroid
    half = side_px // 2
    return VisionObject(id_, id_, area_px if area_px is not None else side_px * side_px, centroid,
                        (int(r) - half, int(c) - half, int(r) + half, int(c) + half), (0, 0, 255))


BLOCK = obj(1, (100.0, 200.0))  # 20 x 20 px: 2 x 2 cm, a block of 2 cm
OTHER = obj(2, (500.0, 600.0))
GRIPPER = obj(3, (300.0, 300.0), side_px=8)  # 0.64 cm^2: smaller than half a block's face


def test_a_pick_grips_the_object_asked_for_at_its_centroid_and_keeps_clear_of_the_other_blocks():
    req = pick_place_request("pick", 95.0, 195.0, (BLOCK, OTHER, GRIPPER), to_world, 2.0, object_id=1)
    assert (req.kind, req.object_id, req.row, req.col) == ("pick", 1, 100.0, 200.0)
    assert (req.x_cm, req.y_cm) == (10.0, 20.0)
    assert req.occupied_world_cm == ((50.0, 60.0),)  # not the picked one, not the gripper


def test_a_pixel_in_a_blocks_box_off_its_mask_picks_that_block():
    assert object_under((BLOCK, OTHER), 92.0, 192.0, object_at=lambda r, c: None) is BLOCK
    req = pick_place_request("pick", 92.0, 192.0, (BLOCK, OTHER), to_world, 2.0, object_at=lambda r, c: None)
    assert req.object_id == 1 and (req.row, req.col) == BLOCK.centroid_rc


def test_a_pick_of_no_object_is_asked_with_no_object_for_the_motion_side_to_refuse():
    req = pick_place_request("pick", 700.0, 50.0, (BLOCK,), to_world, 2.0)
    assert req.object_id is None and (req.row, req.col) == (700.0, 50.0)


def test_a_pick_of_something_smaller_than_a_block_is_refused():
    with pytest.raises(NotABlock, match=r"pick refused: the object at pixel \(300, 300\) is not a block"):
        pick_place_request("pick", 300.0, 300.0, (BLOCK, GRIPPER), to_world, 2.0, object_id=3)


def test_a_place_leaves_out_the_carried_block_and_the_gripper():
    carried = obj(4, (305.0, 300.0))  # the carried block, seen near the tool's x, y
    req = pick_place_request("place", 700.0, 100.0, (BLOCK, carried, GRIPPER), to_world, 2.0,
                             carried_xy_cm=(30.0, 30.0))
    assert (req.x_cm, req.y_cm) == (70.0, 10.0) and req.object_id is None
    assert req.occupied_world_cm == ((10.0, 20.0),)
    # Not carrying: the same block counts as one to keep clear of.
    free = pick_place_request("place", 700.0, 100.0, (BLOCK, carried), to_world, 2.0)
    assert free.occupied_world_cm == ((10.0, 20.0), (30.5, 30.0))
