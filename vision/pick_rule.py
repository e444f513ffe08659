"""The one rule by which a pixel becomes a pick-and-place request (lab 6.4.3 step 1).

The app's Vision pane (a click, or enter on the object table) and the headless
`rhino-lab pick-place` both turn a pixel into a `PickPlaceRequest` here:

1. A pick takes the object under the pixel: the object asked for by id, else
   the one whose mask covers the pixel (`object_at`), else, when the pixel is
   in an object's box but off its mask (a click on a block's peg, a light hole
   in its mask), the box's object nearest the pixel. It is gripped at its
   centroid's world point. An object smaller than half a block's face seen from
   above (the gripper, a speck) is no block: `NotABlock` is raised, nothing is
   asked. No object at all gives a request with no `object_id` (the motion
   side's check refuses it, with the pixel).
2. A place goes to the world point under the pixel.
3. The spots a place must keep clear of (`occupied_world_cm`) are the other
   block-sized objects in view: not the picked one, not what is smaller than a
   block, and not, while a block is carried (`carried_xy_cm`, the tool's world
   x, y), what the camera sees within a block's size of the tool (that block
   and the gripper, off its x, y since it is above the block-top plane).

Pure functions: no textual, no robot; the world map is the caller's (the
calibration's pixel -> world on the block-top plane).

>>> from vision.objects import VisionObject
>>> block = VisionObject(1, 1, 400, (100.0, 200.0), (90, 190, 110, 210), (0, 0, 255))
>>> other = VisionObject(2, 2, 400, (500.0, 600.0), (490, 590, 510, 610), (0, 255, 0))
>>> speck = VisionObject(3, 3, 4, (300.0, 300.0), (299, 299, 300, 300), (255, 0, 0))
>>> to_world = lambda r, c: (r / 10, c / 10)  # 0.1 cm a pixel: a 20 x 20 px block is 2 cm
>>> req = pick_place_request("pick", 95.0, 195.0, (block, other, speck), to_world, 2.0)
>>> req.object_id, (req.x_cm, req.y_cm), req.occupied_world_cm
(1, (10.0, 20.0), ((50.0, 60.0),))
>>> place = pick_place_request("place", 300.0, 400.0, (block, other), to_world, 2.0, carried_xy_cm=(10.5, 20.0))
>>> (place.x_cm, place.y_cm), place.occupied_world_cm
((30.0, 40.0), ((50.0, 60.0),))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

from rhino.topics.messages import PickPlaceRequest
from vision.errors import VisionError

Point = tuple[float, float]
ToWorld = Callable[[float, float], Point]
BLOCK_FACE_SHARE = 0.5  # an object is a block's top when it covers at least this share of a block's face


class SeenObject(Protocol):
    """What the rule reads of a vision object (`vision.objects.VisionObject` has it)."""

    @property
    def id(self) -> int: ...
    @property
    def area_px(self) -> int: ...
    @property
    def centroid_rc(self) -> tuple[float, float]: ...
    @property
    def bbox_rc(self) -> tuple[int, int, int, int]: ...


class NotABlock(VisionError):
    """The object under a pick's pixel is smaller than a block's top (the gripper, a speck)."""


def world_point(to_world: ToWorld, row: float, col: float) -> Point:
    x_cm, y_cm = to_world(float(row), float(col))
    return float(x_cm), float(y_cm)


def footprint_cm2(obj: SeenObject, to_world: ToWorld) -> float:
    """An object's area on the block-top plane (cm^2), through the map's local scale at its centroid.

    >>> from vision.objects import VisionObject
    >>> obj = VisionObject(1, 1, 400, (100.0, 200.0), (90, 190, 110, 210), (0, 0, 255))
    >>> round(footprint_cm2(obj, lambda r, c: (r / 10, c / 10)), 6)  # 400 px of 0.01 cm^2
    4.0
    """
    r, c = obj.centroid_rc
    x0, y0 = world_point(to_world, r, c)
    x1, y1 = world_point(to_world, r + 1.0, c)
    x2, y2 = world_point(to_world, r, c + 1.0)
    return obj.area_px * abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))


def is_block(obj: SeenObject, to_world: ToWorld, block_size_cm: float) -> bool:
    """A block's top, not the gripper seen from above or a speck: at least half a block's face."""
    return footprint_cm2(obj, to_world) >= BLOCK_FACE_SHARE * block_size_cm ** 2


def object_under(objects: Sequence[SeenObject], row: float, col: float,
                 object_at: Callable[[int, int], SeenObject | None] | None = None) -> SeenObject | None:
    """The object whose mask covers the pixel (`object_at`), else the nearest of those whose box holds it.

    >>> from vision.objects import VisionObject
    >>> ring = VisionObject(1, 1, 300, (100.0, 200.0), (90, 190, 110, 210), (0, 0, 255))
    >>> object_under([ring], 100.0, 200.0).id, object_under([ring], 50.0, 50.0)
    (1, None)
    """
    r, c = int(round(row)), int(round(col))
    if object_at is not None:
        obj = object_at(r, c)
        if obj is not None:
            return obj
    inside = [o for o in objects if o.bbox_rc[0] <= r <= o.bbox_rc[2] and o.bbox_rc[1] <= c <= o.bbox_rc[3]]
    return min(inside, key=lambda o: math.hypot(o.centroid_rc[0] - r, o.centroid_rc[1] - c)) if inside else None


def pick_place_request(
    kind: str, row: float, col: float, objects: Sequence[SeenObject], to_world: ToWorld, block_size_cm: float,
    *, object_id: int | None = None, object_at: Callable[[int, int], SeenObject | None] | None = None,
    carried_xy_cm: Point | None = None, level: int = 1,
) -> PickPlaceRequest:
    """The request for a pick or place at pixel (row, col); see the module docstring for the rule.

    Raises `NotABlock` for a pick of an object smaller than half a block's face (nothing asked).
    """
    target: SeenObject | None = None
    if kind == "pick":
        if object_id is not None:
            target = next((o for o in objects if o.id == object_id), None)
        if target is None:
            target = object_under(objects, row, col, object_at)
        if target is not None and not is_block(target, to_world, block_size_cm):
            raise NotABlock(
                f"pick refused: the object at pixel ({row:g}, {col:g}) is not a block "
                f"({footprint_cm2(target, to_world):.1f} cm^2 seen from above; a block's top is "
                f"{block_size_cm ** 2:.1f} cm^2; the gripper shows too)")
        if target is not None:
            row, col = (float(v) for v in target.centroid_rc)
    occupied: list[Point] = []
    for obj in objects:
        if obj is target or not is_block(obj, to_world, block_size_cm):
            continue
        spot = world_point(to_world, *obj.centroid_rc)
        if carried_xy_cm is not None and math.dist(spot, carried_xy_cm) < block_size_cm:
            continue  # the carried block (and the gripper), seen off its x, y
        occupied.append(spot)
    x_cm, y_cm = world_point(to_world, row, col)
    return PickPlaceRequest(kind, x_cm, y_cm, float(row), float(col),
                            target.id if target is not None else None, tuple(occupied), level)


__all__ = ["NotABlock", "SeenObject", "footprint_cm2", "is_block", "object_under", "pick_place_request"]
