"""The objects view greys the dropped ones: a labelled one filled, a split-off part (label 0) a box."""

import numpy as np
import pytest

from vision.objects import DroppedObject, VisionObject
from vision.render import DROPPED_BOX_BGR, DROPPED_FILL_BGR, objects_image

RED = (0, 0, 255)


def scene(big: bool):
    """Label 1 a block, label 2 a cable (dropped), label 3 a hole (noise, not dropped here)."""
    labels = np.zeros((60, 80), np.int32)
    if big:  # most of the frame: the whole-frame lookup path
        labels[:, :50] = 1
    else:
        labels[5:15, 5:15] = 1
    labels[40:43, 55:79] = 2
    labels[55, 2] = 3
    block = VisionObject(1, 1, int((labels == 1).sum()), (10.0, 10.0),
                         (0, 0, 59, 49) if big else (5, 5, 14, 14), RED)
    cable = DroppedObject(1, 2, 72, (41.0, 66.5), (40, 55, 42, 78), "elongated")
    shadow = DroppedObject(2, 0, 30, (30.0, 60.0), (25, 52, 35, 70), "shadow")
    return labels, block, cable, shadow


@pytest.mark.parametrize("big", [False, True])
def test_dropped_ones_are_grey_and_the_objects_keep_their_colour(big):
    labels, block, cable, shadow = scene(big)
    image = objects_image(labels, [block], 3, crosshairs=False, dropped=[cable, shadow])
    assert tuple(image[12, 12]) == RED
    assert (image[labels == 2] == DROPPED_FILL_BGR).all()
    assert tuple(image[55, 2]) == (255, 255, 255)  # noise stays background
    assert tuple(image[25, 60]) == DROPPED_BOX_BGR and tuple(image[30, 52]) == DROPPED_BOX_BGR
    assert tuple(image[30, 60]) == (255, 255, 255)  # a box, not filled


def test_without_dropped_ones_the_view_is_the_labs():
    labels, block, _, _ = scene(False)
    plain = objects_image(labels, [block], 3)
    assert (objects_image(labels, [block], 3, dropped=()) == plain).all()
    assert set(map(tuple, plain.reshape(-1, 3).tolist())) <= {RED, (255, 255, 255), (0, 0, 0)}
