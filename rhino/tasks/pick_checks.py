"""Pick and place's pure checks (lab 6.4.3): why a request must not run, or None.

Each check takes a `PickPlaceRequest` and the arm's state as plain values
(holding a block, another run's name, the e-stop) and returns the reason as
a sentence, or None; nothing here moves the arm or reads a device.
`rhino.tasks.pick_place` runs them in order, then `check_reach` (IK).

>>> pick = PickPlaceRequest("pick", 30.0, -8.0, 250.0, 180.0, object_id=None)
>>> check_pick(pick, holding=False, busy=None, estopped=False)
'pick refused: no object at pixel (250.0, 180.0): click on a block'
>>> place = PickPlaceRequest("place", 34.0, 3.0, 0.0, 0.0, occupied_world_cm=((39.0, 3.0),))
>>> check_place(place, holding=True, busy=None, estopped=False, block_size_cm=3.8)
'place refused: (34.00, 3.00) cm is 5.00 cm from the block at (39.00, 3.00) cm: a place spot must be at least 7.60 cm (two block widths) from every other block'
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from rhino.config.robot import GripperConfig
from rhino.controller.slips import gripper_holds
from rhino.numbers import fixed
from rhino.topics.messages import PICK_PLACE_KINDS, PickPlaceRequest

PLACE_SPACING_BLOCKS = 2.0  # centre to centre: the gap between two blocks is at least a block width
MAX_LEVEL = 20
# A place is done only when the block stands within this of the target (centre to the clicked point).
PLACE_TOLERANCE_CM = 0.5


def holding_now(gripper: GripperConfig, counts, truth) -> bool:
    """Whether the gripper holds a block now, whatever moved it last (a pick, the pendant's
    ungrip, a home, a reset scene): `truth` (the simulator's world, with its `held_block`)
    where there is one, else the gripper's `counts` stopped part-way closed (`gripper_holds`).

    >>> from rhino.config import load_default_config
    >>> g = load_default_config().gripper
    >>> holding_now(g, {"A": 38}, None), holding_now(g, {"A": 0}, None)
    (True, False)
    """
    if truth is not None:
        return truth.held_block is not None
    return gripper_holds(gripper, counts[gripper.motor])


def xy_text(x_cm: float, y_cm: float) -> str:
    """A world point as the messages print it.

    >>> xy_text(30.0, -8.0)
    '(30.00, -8.00) cm'
    """
    return f"({fixed(x_cm)}, {fixed(y_cm)}) cm"


def check_request(req: PickPlaceRequest) -> str | None:
    """What is malformed in a request (kind, numbers, level), or None.

    >>> check_request(PickPlaceRequest("throw", 1.0, 2.0, 0.0, 0.0))
    "refused: kind 'throw': expected pick or place"
    >>> check_request(PickPlaceRequest("pick", float("nan"), 2.0, 0.0, 0.0, object_id=1))
    'pick refused: x_cm = nan is not a finite number'
    """
    if req.kind not in PICK_PLACE_KINDS:
        return f"refused: kind {req.kind!r}: expected pick or place"
    for name in ("x_cm", "y_cm", "row", "col"):
        value = getattr(req, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            return f"{req.kind} refused: {name} = {value!r} is not a finite number"
    for x, y in req.occupied_world_cm:
        if not (math.isfinite(x) and math.isfinite(y)):
            return f"{req.kind} refused: an occupied spot ({x!r}, {y!r}) is not a finite point"
    if isinstance(req.level, bool) or not isinstance(req.level, int) or not 1 <= req.level <= MAX_LEVEL:
        return f"{req.kind} refused: level {req.level!r}: expected a whole number 1..{MAX_LEVEL} (1 = on the table)"
    return None


def _common(kind: str, busy: str | None, estopped: bool) -> str | None:
    if estopped:
        return f"{kind} refused: the e-stop is on (clear it first); nothing moved"
    if busy:
        return f"{kind} refused: {busy} is running on the arm (stop it or let it finish); nothing moved"
    return None


def check_pick(req: PickPlaceRequest, *, holding: bool, busy: str | None, estopped: bool) -> str | None:
    """Why this pick must not start, or None. `busy` names another run on the arm.

    >>> req = PickPlaceRequest("pick", 30.0, -8.0, 250.0, 180.0, object_id=2)
    >>> check_pick(req, holding=True, busy=None, estopped=False)
    'pick refused: the gripper already holds a block: place it first (right click a free spot)'
    >>> check_pick(req, holding=False, busy="Hanoi", estopped=False)
    'pick refused: Hanoi is running on the arm (stop it or let it finish); nothing moved'
    >>> check_pick(req, holding=False, busy=None, estopped=False) is None
    True
    """
    if (problem := _common("pick", busy, estopped)) is not None:
        return problem
    if holding:
        return "pick refused: the gripper already holds a block: place it first (right click a free spot)"
    if req.object_id is None:
        return f"pick refused: no object at pixel ({fixed(req.row, 1)}, {fixed(req.col, 1)}): click on a block"
    return None


def level_under(blocks: Sequence, x_cm: float, y_cm: float, block_size_cm: float) -> int | None:
    """The level (1 = on the table) of the top resting block whose footprint holds (x, y), or None.

    `blocks` are the simulator's truth (`position_world_cm` of the block's bottom, `held`).

    >>> from types import SimpleNamespace as B
    >>> tower = [B(position_world_cm=(41.0, -4.0, k * 3.8), held=False) for k in range(3)]
    >>> level_under(tower, 41.3, -4.2, 3.8), level_under(tower, 30.0, 0.0, 3.8)
    (3, None)
    """
    half = block_size_cm / 2
    tops = [round(b.position_world_cm[2] / block_size_cm) + 1 for b in blocks
            if not b.held and abs(b.position_world_cm[0] - x_cm) <= half and abs(b.position_world_cm[1] - y_cm) <= half]
    return max(tops) if tops else None


def check_pick_level(req: PickPlaceRequest, top_level: int | None) -> str | None:
    """Why a pick's level is not the top of the stack there (`level_under`), or None.

    The gripper can take only a stack's top block: it grips at the request's level,
    and a lower or higher level closes on a block's side or on air.

    >>> check_pick_level(PickPlaceRequest("pick", 30.0, -8.0, 250.0, 180.0, object_id=2, level=3), 1)
    'pick refused: level 3: the block at (30.00, -8.00) cm is at level 1 (1 = on the table); expected level 1'
    """
    if top_level is None or req.kind != "pick" or req.level == top_level:
        return None
    return (f"pick refused: level {req.level}: the block at {xy_text(req.x_cm, req.y_cm)} is at level {top_level} "
            f"(1 = on the table); expected level {top_level}")


def place_conflict(x_cm: float, y_cm: float, occupied_world_cm: Sequence[tuple[float, float]],
                   block_size_cm: float) -> tuple[float, tuple[float, float]] | None:
    """The nearest other block too close to a place spot: (distance cm, its centre), or None.

    >>> place_conflict(30.0, 0.0, [(40.0, 0.0), (33.0, 0.0)], 3.8)
    (3.0, (33.0, 0.0))
    >>> place_conflict(30.0, 0.0, [(40.0, 0.0)], 3.8) is None
    True
    """
    keep = PLACE_SPACING_BLOCKS * block_size_cm
    near = [(math.hypot(x_cm - ox, y_cm - oy), (ox, oy)) for ox, oy in occupied_world_cm]
    near = [n for n in near if n[0] < keep]
    return min(near) if near else None


def check_place(req: PickPlaceRequest, *, holding: bool, busy: str | None, estopped: bool,
                block_size_cm: float) -> str | None:
    """Why this place must not start, or None: nothing held, or the spot on or beside a block.

    >>> req = PickPlaceRequest("place", 34.0, 3.0, 0.0, 0.0)
    >>> check_place(req, holding=False, busy=None, estopped=False, block_size_cm=3.8)
    'place refused: no block is held: pick one first (left click on a block)'
    >>> check_place(req, holding=True, busy=None, estopped=True, block_size_cm=3.8)
    'place refused: the e-stop is on (clear it first); nothing moved'
    """
    if (problem := _common("place", busy, estopped)) is not None:
        return problem
    if not holding:
        return "place refused: no block is held: pick one first (left click on a block)"
    conflict = place_conflict(req.x_cm, req.y_cm, req.occupied_world_cm, block_size_cm)
    if conflict is not None:
        distance, (ox, oy) = conflict
        what = "on" if distance < block_size_cm else f"{fixed(distance)} cm from"
        return (f"place refused: {xy_text(req.x_cm, req.y_cm)} is {what} the block at {xy_text(ox, oy)}: a place spot "
                f"must be at least {fixed(PLACE_SPACING_BLOCKS * block_size_cm)} cm (two block widths) "
                "from every other block")
    return None


def place_miss(target_xy_cm: tuple[float, float], block_xy_cm: tuple[float, float], seen_by: str,
               tolerance_cm: float = PLACE_TOLERANCE_CM) -> str | None:
    """Why a placed block is not at its target (how far off, where it is), or None within `tolerance_cm`.

    `seen_by` names what saw the block ("the simulator's world", "the camera").

    >>> place_miss((33.5, 14.12), (32.11, 13.95), "the simulator's world")
    "placed 1.40 cm from the target (33.50, 14.12) cm: the block is at (32.11, 13.95) cm (the simulator's world; at most 0.50 cm allowed)"
    >>> place_miss((33.5, 14.12), (33.6, 14.0), "the camera") is None
    True
    """
    off_cm = math.dist(target_xy_cm, block_xy_cm)
    if off_cm <= tolerance_cm:
        return None
    return (f"placed {fixed(off_cm)} cm from the target {xy_text(*target_xy_cm)}: the block is at "
            f"{xy_text(*block_xy_cm)} ({seen_by}; at most {fixed(tolerance_cm)} cm allowed)")


__all__ = [
    "MAX_LEVEL", "PLACE_SPACING_BLOCKS", "PLACE_TOLERANCE_CM", "place_miss", "check_pick", "check_pick_level", "check_place", "check_request",
    "level_under", "place_conflict", "xy_text",
]
