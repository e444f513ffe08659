"""Automatic calibration on the robot: the arm moves a block, the camera finds it, the fit runs.

No typing at all (lab 6.4.2 done by the robot): the arm picks a block from a
known place, sets it down at four or more world points through IK (the
pick-and-place run of `rhino.tasks.pick_place`), and after each placement
`locate()` returns where the camera sees the block, (row, col). The world
point of each placement is the forward kinematics of the encoder counts at
the release (the robot as the ruler), which is what the arm really reached.
The pairs go to the lab model's least-squares fit (`world.fit_lab_model`).
At the end the block is carried back to where it started.

`locate` is any callable; `MovedBlockLocator` is the usual one: from the
centroids of a frame (the vision pipeline on a camera frame) it returns the
one object that is new since the last look, so it needs no model of the
camera (the table's dark corners, the arm at home and the other blocks do
not move between looks). Progress (which point, what was found) goes to
`on_progress`; `stop()` from another thread halts the arm and ends the run.

>>> loc = MovedBlockLocator(iter([[(10.0, 10.0), (50.0, 60.0)], [(10.2, 9.9), (200.0, 300.0)]]).__next__)
>>> loc()   # the block at (50, 60) went to (200, 300); the other object stayed
(200.0, 300.0)
>>> len(default_points_world_cm())
5
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from vision.calibration.errors import CalibrationError
from vision.threshold import BgrImage

Point = tuple[float, float]

MIN_POINTS = 4
MOVED_TOLERANCE_PX = 4.0  # an object's centroid moves less than this between frames when nothing moved it


def default_points_world_cm(centre_cm: Point = (35.0, 11.0), spread_cm: float = 6.0) -> tuple[Point, ...]:
    """Five spots on the table around `centre_cm`: a cross, clear of the default scene's blocks.

    >>> default_points_world_cm((30.0, 10.0), 5.0)
    ((30.0, 10.0), (35.0, 10.0), (30.0, 15.0), (25.0, 10.0), (30.0, 5.0))
    """
    x, y = centre_cm
    d = spread_cm
    return ((x, y), (x + d, y), (x, y + d), (x - d, y), (x, y - d))


class MovedBlockLocator:
    """`locate()` for the automatic calibration: the one object that is new since the last look.

    `centroids()` gives the (row, col) of every object in a fresh frame. The
    first look is taken when the locator is made (before the arm moves a
    block); each call compares a new look with the previous one. Objects
    larger than `max_area_px` (the table's corners) are left out when
    `centroids` returns (row, col, area) triples. `problem` says why the last
    call returned None.
    """

    def __init__(self, centroids: Callable[[], Sequence[Sequence[float]]],
                 tolerance_px: float = MOVED_TOLERANCE_PX) -> None:
        self._centroids = centroids
        self.tolerance_px = tolerance_px
        self.problem = ""
        self._previous = self._look()

    def _look(self) -> list[Point]:
        return [(float(p[0]), float(p[1])) for p in self._centroids()]

    def __call__(self) -> Point | None:
        now = self._look()
        new = [p for p in now
               if all(math.hypot(p[0] - q[0], p[1] - q[1]) > self.tolerance_px for q in self._previous)]
        self._previous = now
        if len(new) == 1:
            self.problem = ""
            return new[0]
        self.problem = ("no object moved in the camera's view" if not new else
                        f"{len(new)} objects moved: " + ", ".join(f"({p[0]:.1f}, {p[1]:.1f})" for p in new))
        return None


def vision_centroids(read_image: Callable[[], BgrImage], params=None, max_area_px: int = 20_000):
    """`centroids()` for `MovedBlockLocator`: the pipeline's objects in a fresh frame, big regions left out.

    `read_image()` returns a BGR frame; `params` are the pipeline's
    VisionParams (default: colour-aware, the whole frame, so the light blocks count).
    """
    from vision.pipeline import VisionParams, analyze

    params = params or VisionParams(color_mode=True)

    def centroids() -> list[Point]:
        result = analyze(read_image(), params)
        return [o.centroid_rc for o in result.objects if o.area_px <= max_area_px]

    return centroids


@dataclass(frozen=True)
class AutoCalProgress:
    """Where the automatic calibration is: point `point` of `total` (0 = the first pick)."""

    point: int
    total: int
    world_cm: Point | None
    found_rc: Point | None
    message: str


@dataclass(frozen=True)
class AutoCalResult:
    fit: object  # vision.calibration.world.WorldFit
    pixels_rc: tuple[Point, ...]
    world_cm: tuple[Point, ...]


class AutoCalibration:
    """One automatic calibration: `run()` does it (blocking), `stop()` ends it from any thread.

    `pick_place` is a `rhino.tasks.pick_place.PickPlace` on the robot;
    `start_world_cm` is where the block stands (at `level`, 1 = on the
    table); `points_world_cm` are the spots (>= 4) it is set down at;
    `occupied_world_cm` the other blocks, which the spots must keep clear of.
    """

    def __init__(
        self,
        pick_place,
        locate: Callable[[], Point | None],
        start_world_cm: Point,
        points_world_cm: Sequence[Point],
        rows_px: int,
        cols_px: int,
        *,
        level: int = 1,
        occupied_world_cm: Sequence[Point] = (),
        on_progress: Callable[[AutoCalProgress], None] | None = None,
        return_block: bool = True,
        timeout_s: float = 120.0,
    ) -> None:
        self.pick_place = pick_place
        self.locate = locate
        self.start = (float(start_world_cm[0]), float(start_world_cm[1]))
        self.points = tuple((float(x), float(y)) for x, y in points_world_cm)
        self.rows_px, self.cols_px = rows_px, cols_px
        self.level = level
        self.occupied = tuple((float(x), float(y)) for x, y in occupied_world_cm)
        self.on_progress = on_progress
        self.return_block = return_block
        self.timeout_s = timeout_s
        self._stop = threading.Event()

    def stop(self) -> None:
        self._stop.set()
        self.pick_place.stop()

    def _say(self, point: int, world: Point | None, found: Point | None, message: str) -> None:
        if self.on_progress is not None:
            self.on_progress(AutoCalProgress(point, len(self.points), world, found, message))

    def _request(self, kind: str, xy: Point, level: int = 1):
        from rhino.topics.messages import PickPlaceRequest

        # The robot's own block: no click, so the object id is 0 (known, not seen).
        return PickPlaceRequest(kind, xy[0], xy[1], 0.0, 0.0, object_id=0 if kind == "pick" else None,
                                occupied_world_cm=self.occupied, level=level)

    def _check(self) -> None:
        """Refuse before anything moves: too few points, spots too close, unreachable ones."""
        from rhino.tasks.pick_place import check_reach

        if len(self.points) < MIN_POINTS:
            raise CalibrationError(f"automatic calibration: {len(self.points)} points given; it needs at least "
                                   f"{MIN_POINTS} world points to set the block down at")
        size = self.pick_place.block_size_cm
        for i, p in enumerate(self.points, 1):
            if p in self.points[: i - 1]:
                raise CalibrationError(f"automatic calibration: point {i} {p} is given twice; each point must differ")
            problem = check_reach(self.pick_place.config, self._request("place", p), self.pick_place.block_top_cm)
            problem = problem or _conflict_text(p, self.occupied, size)
            if problem is not None:
                raise CalibrationError(f"automatic calibration: point {i}: {problem}; nothing moved")
        problem = check_reach(self.pick_place.config, self._request("pick", self.start, self.level),
                              self.pick_place.block_top_cm)
        if problem is not None:
            raise CalibrationError(f"automatic calibration: the start {self.start}: {problem}; nothing moved")

    def _move(self, kind: str, xy: Point, point: int, level: int = 1) -> None:
        if self._stop.is_set():
            raise CalibrationError(f"automatic calibration stopped before point {point} of {len(self.points)}")
        first = self.pick_place.request(self._request(kind, xy, level))
        if first.state == "refused":
            raise CalibrationError(f"automatic calibration, point {point}: {first.message}")
        final = self.pick_place.wait(self.timeout_s)
        if final is None:
            self.pick_place.stop()
            raise CalibrationError(f"automatic calibration, point {point}: the {kind} did not end within "
                                   f"{self.timeout_s:g} s; the arm was stopped")
        if final.state != "done":
            raise CalibrationError(f"automatic calibration, point {point}: {final.message}")

    def run(self) -> AutoCalResult:
        """Carry out the calibration; CalibrationError says which point failed and why."""
        from vision.calibration.world import fit_lab_model

        self._check()
        pixels: list[Point] = []
        worlds: list[Point] = []
        here, level = self.start, self.level
        for i, p in enumerate(self.points, 1):
            self._say(i, p, None, f"point {i} of {len(self.points)}: moving the block to ({p[0]:.2f}, {p[1]:.2f}) cm")
            self._move("pick", here, i, level)
            self._move("place", p, i)
            here, level = p, 1
            released = self.pick_place.release_world_cm
            world = (released[0], released[1]) if released is not None else p
            found = self.locate()
            if found is None:
                why = getattr(self.locate, "problem", "") or "the camera found no block there"
                raise CalibrationError(f"automatic calibration, point {i} at ({p[0]:.2f}, {p[1]:.2f}) cm: {why}")
            pixels.append((float(found[0]), float(found[1])))
            worlds.append(world)
            self._say(i, world, pixels[-1], f"point {i} of {len(self.points)}: the block at "
                      f"({world[0]:.2f}, {world[1]:.2f}) cm is seen at pixel ({found[0]:.2f}, {found[1]:.2f})")
        fit = fit_lab_model(pixels, worlds, self.rows_px, self.cols_px)
        if self.return_block:
            self._say(len(self.points), None, None, "carrying the block back to where it started")
            self._move("pick", here, len(self.points))
            self._move("place", self.start, len(self.points))
        self._say(len(self.points), None, None, f"fit done: RMS {fit.rms_cm:.3f} cm over {len(pixels)} points")
        return AutoCalResult(fit, tuple(pixels), tuple(worlds))


def _conflict_text(p: Point, occupied: Sequence[Point], size: float) -> str | None:
    from rhino.tasks.pick_checks import place_conflict

    conflict = place_conflict(*p, occupied, size)
    if conflict is None:
        return None
    return f"({p[0]:.2f}, {p[1]:.2f}) cm is {conflict[0]:.2f} cm from the block at {conflict[1]}"


def run_auto_calibration(pick_place, locate, start_world_cm, points_world_cm, rows_px, cols_px, **options):
    """`AutoCalibration(...).run().fit`: the fitted WorldFit (see AutoCalibration for the options)."""
    return AutoCalibration(pick_place, locate, start_world_cm, points_world_cm, rows_px, cols_px, **options).run().fit


__all__ = ["AutoCalProgress", "AutoCalResult", "AutoCalibration", "MovedBlockLocator", "default_points_world_cm",
           "run_auto_calibration", "vision_centroids"]
