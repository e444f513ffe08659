"""The camera's check of a place (issue 26): where the live camera sees the block after it.

`CameraPlaceView` is the `PickPlace.place_verifier` the app gives the motion side
when a camera looks at the table: called on the run's thread once the arm is
back at soft home, it waits for frames analysed after the call (the camera worker
publishes each frame's objects, with their world points once a calibration maps
pixels, on `/vision/objects`) and returns the world point seen nearest the target
(`vision.place_view.nearest_seen`), or None when no block is seen near it. With
no camera or calibration, or no fresh frame in time, it raises `NoCameraView` and
the place is "placed, not verified". (On the simulator its world decides.)
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from rhino.tasks.pick_place import NoCameraView
from rhino.topics.bus import VISION_OBJECTS, Bus
from rhino.topics.vision_messages import VisionObjects
from vision.place_view import nearest_seen

FRESH_FRAMES = 2  # the first frame published after the call may have been captured before it
FRAME_WAIT_S = 5.0


class CameraPlaceView:
    """Where the camera sees a block near a target; `cannot_look()` says why it cannot (or None)."""

    def __init__(self, bus: Bus, within_cm: float, cannot_look: Callable[[], str | None],
                 wait_s: float = FRAME_WAIT_S) -> None:
        self.within_cm = within_cm
        self.cannot_look = cannot_look
        self.wait_s = wait_s
        self._seen = threading.Condition()
        self._count = 0
        self._latest: VisionObjects | None = None
        self._subscription = bus.subscribe(VISION_OBJECTS, self._on_objects)

    def _on_objects(self, envelope) -> None:
        with self._seen:
            self._latest, self._count = envelope.message, self._count + 1
            self._seen.notify_all()

    def __call__(self, x_cm: float, y_cm: float) -> tuple[float, float] | None:
        with self._seen:
            start = self._count
            why = self.cannot_look()
            if why:
                raise NoCameraView(why)
            if not self._seen.wait_for(lambda: self._count >= start + FRESH_FRAMES, self.wait_s):
                raise NoCameraView(f"no camera frame within {self.wait_s:g} s of the place")
            latest = self._latest
            objects = latest.objects if latest is not None else ()
        points = [o.world_xy_cm for o in objects if o.world_xy_cm is not None]
        if not points and objects:
            raise NoCameraView("the camera's objects have no world points (no calibration)")
        return nearest_seen(points, (x_cm, y_cm), self.within_cm)

    def close(self) -> None:
        self._subscription.close()
