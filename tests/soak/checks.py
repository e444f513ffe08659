"""The soak's invariants: each a small function of the run that names what is wrong, or None.

They are checked after every action, once the arm is still and the app has shown the world
as it is (`driver.settle`): what the app shows is then compared with the simulator's ground
truth, and every "done" the app said since the last check is checked in the world.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from app.panes.hanoi import HanoiPane
from app.panes.pendant import MotorTable, PendantPane
from app.panes.vision import VisionPane
from rhino.tasks.hanoi import towers_from_blocks
from tests.functional.test_vision_pick_place import true_camera
from tests.soak.session import SoakRun
from vision.scene import SHADOW_SLOPE_XY

OBJECT_TOLERANCE_CM = 1.5  # a seen object's world centre from its block's (the camera's pixels, the calibration)
BLOCK_AREA_RANGE = (0.6, 1.5)  # a block-sized object's area, in block faces seen from the camera
SLIP_WORDS = ("slipped", "stalled")  # what the Log or the pendant says of a slip


def no_exception(run: SoakRun) -> str | None:
    """The app is running, and no handler or thread left a traceback in the Log."""
    app = run.app
    if app._exception is not None:
        return f"the app raised {app._exception!r}"
    if not app.is_running:
        return "the app is no longer running"
    broken = [line for line in run.new_log_lines() if "Traceback" in line or "internal error" in line.lower()]
    return f"the Log shows an error of the app itself: {broken[0]}" if broken else None


def held_block_kept(run: SoakRun) -> str | None:
    """A block gripped is held until something released it (an ungrip, a place, a home, a reset)."""
    held = run.truth().held_block
    if run.expected_held is not None and held != run.expected_held:
        if run.releases > run.releases_at_grip:  # let go by an action that opens the gripper
            run.expected_held = None
            return None
        return f"block {run.expected_held} was gripped and not released, but the gripper holds {held}"
    return None


def pendant_counts_agree(run: SoakRun) -> str | None:
    """The pendant's counts column shows the simulator's encoder counts from the host's zero:
    the encoder where the last hard home zeroed the counts (`run.home_encoder`; a slip since
    moves the encoder, and so the counts, off the arm's true pose, as on the real arm)."""
    table = run.app.query_one(MotorTable)
    host = run.host_counts(run.truth())
    wrong = {m: (table.get_cell(m, "counts"), n) for m, n in host.items() if table.get_cell(m, "counts") != str(n)}
    return f"the pendant's counts (shown, the encoder's from the host's zero) disagree: {wrong}" if wrong else None


def hanoi_held_shown(run: SoakRun) -> str | None:
    """The Hanoi pane's held block is the one in the gripper."""
    truth = run.truth()
    held = next((b for b in truth.blocks if b.held), None)
    hanoi = run.app.query_one(HanoiPane)
    if hanoi.held_block != (held.lab_number if held else None):
        return f"the Hanoi pane shows block {hanoi.held_block} held; the gripper holds {truth.held_block}"
    return None


def pick_place_holding_agrees(run: SoakRun) -> str | None:
    """Pick and place's "holding" (whether the Vision pane offers a place or a pick) is the
    gripper's truth."""
    held = run.truth().held_block
    pick_place = run.app.robot.pick_place
    if pick_place is not None and pick_place.holding != (held is not None):
        return (f"pick and place believes it {'holds a block' if pick_place.holding else 'holds nothing'}; "
                f"the gripper holds {held}")
    if run.app.query_one(VisionPane).holding and held is None:
        return "the Vision pane says a block is held (it offers a place); the gripper holds nothing"
    return None


def towers_shown(run: SoakRun) -> str | None:
    """The Hanoi pane's towers (and the blocks at no base) are the simulator's."""
    scene = run.app.config.scene
    towers, astray = towers_from_blocks(run.truth().blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
    pane = run.app.query_one(HanoiPane)
    if (pane.sim_towers, pane.astray) != (towers, astray):
        return f"the Hanoi pane shows towers {pane.sim_towers} (astray {pane.astray}); the world has {towers} ({astray})"
    return None


def objects_shown(run: SoakRun) -> str | None:
    """Every object the Vision pane lists is a block of the world where the world has it, or
    the arm (the gripper and the arm's shadow, which the camera sees too); checked on the frame
    the driver last showed, of the world as it stands. A carried block is seen off its x, y
    (above the block-top plane): within a block's size, as the app itself reckons it
    (app/screens/vision_routes.py `pick_place_request`). Only block-sized objects are checked."""
    pane = run.app.query_one(VisionPane)
    if pane.result is None or not run.frame_is_fresh:
        return None
    size_cm = run.app.config.scene.block_size_cm
    spots = [(xy, size_cm if held else OBJECT_TOLERANCE_CM) for xy, held in _block_tops_xy(run)]
    arm = _arm_segments_xy(run)
    camera = true_camera(run.app)
    for obj in pane.result.objects:
        world = pane.world_of(*obj.centroid_rc)
        if world is None or any(_segment_distance_cm(world, *seg) <= size_cm for seg in arm):
            continue
        edge_px = math.dist(camera.world_to_image(*world), camera.world_to_image(world[0] + size_cm, world[1]))
        if not BLOCK_AREA_RANGE[0] <= obj.area_px / edge_px**2 <= BLOCK_AREA_RANGE[1]:
            continue  # not block-sized: the table's clutter (a cable, glare) a global threshold may pick up
        if not any(math.dist(world, xy) <= tolerance_cm for xy, tolerance_cm in spots):
            nearest = min((math.dist(world, xy) for xy, _ in spots), default=math.inf)
            return (f"the Vision pane lists object {obj.id} at world ({world[0]:.1f}, {world[1]:.1f}) cm, "
                    f"{nearest:.1f} cm from every block and clear of the arm")
    return None


def _arm_segments_xy(run: SoakRun) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The arm seen from above, base to tool, and its shadow (vision/scene.py `arm_shadow`)."""
    base = tuple(run.app.config.base_origin_cm[:2])
    x, y, z = run.truth().tool_position_world_cm
    dx, dy = (slope * max(0.0, z) for slope in SHADOW_SLOPE_XY)
    return [(base, (x, y)), ((base[0] + dx, base[1] + dy), (x + dx, y + dy))]


def _segment_distance_cm(point, a, b) -> float:
    """The distance from `point` to the segment a-b (world x, y)."""
    ax, ay = a
    vx, vy = b[0] - ax, b[1] - ay
    length2 = vx * vx + vy * vy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((point[0] - ax) * vx + (point[1] - ay) * vy) / length2))
    return math.dist(point, (ax + t * vx, ay + t * vy))


def _block_tops_xy(run: SoakRun) -> list[tuple[tuple[float, float], bool]]:
    """The world x, y of the blocks the camera can see (none under another), and whether held."""
    blocks = run.truth().blocks
    size = run.app.config.scene.block_size_cm
    return [(b.position_world_cm[:2], b.held) for b in blocks
            if not any(o is not b and math.dist(o.position_world_cm[:2], b.position_world_cm[:2]) < size / 2
                       and o.position_world_cm[2] > b.position_world_cm[2] for o in blocks)]


def every_done_is_true(run: SoakRun) -> str | None:
    """Each "done" the app said since the last check is true in the world."""
    truth = run.truth()
    claims, run.claims = run.claims, []
    for what, check in claims:
        problem = check(truth)
        if problem:
            return f'the app said "{what}" but {problem}'
    return None


def every_slip_reported(run: SoakRun) -> str | None:
    """Each new collision in the world (a motor slipped against an obstacle) was said: in the
    Log, or on the pendant's slip warning."""
    collisions = run.truth().collisions
    new = collisions[run.collisions_seen:]
    lines = run.new_log_lines()
    run.collisions_seen, run.log_mark = len(collisions), len(run.app.activity.lines)
    if not new:
        return None
    said = any(word in line for line in lines for word in SLIP_WORDS)
    if said or run.app.query_one(PendantPane).slip_text:
        return None
    first = new[0]
    return (f"{len(new)} slip(s) unreported: motor {first.motor} against {first.obstacle} at "
            f"{tuple(round(v, 1) for v in first.tool_position_world_cm)} cm; the Log said: {lines[-3:]}")


INVARIANTS: tuple[Callable[[SoakRun], str | None], ...] = (
    no_exception, held_block_kept, pendant_counts_agree, hanoi_held_shown, pick_place_holding_agrees,
    towers_shown, objects_shown, every_done_is_true, every_slip_reported,
)

# Invariants the app is known to break, found by this soak and reported (the fix is in files
# other engineers are changing): noted and counted in the report, not failed, unless
# SOAK_STRICT=1 is set. Empty once they are fixed.
KNOWN_BROKEN: dict[str, str] = {}


def broken_invariants(run: SoakRun) -> list[tuple[str, str]]:
    """(invariant, what it finds wrong) for each broken now (the slip check last: it moves
    the Log's mark)."""
    return [(check.__name__, problem) for check in INVARIANTS if (problem := check(run))]
