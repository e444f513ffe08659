"""Issue 26: the app's camera check of a place waits for frames analysed after it asks, and says
why it cannot look (the place is then "placed, not verified")."""

import threading

import pytest

from app.lab.place_camera import FRESH_FRAMES, CameraPlaceView
from rhino.tasks.pick_place import NoCameraView
from rhino.topics.bus import VISION_OBJECTS, Bus
from rhino.topics.vision_messages import DetectedObject, VisionObjects


def objects(*world_points):
    return VisionObjects(tuple(DetectedObject(i + 1, 0.0, 0.0, 100, world_xy_cm=p) for i, p in enumerate(world_points)))


def ask_after(view, bus, target, frames):
    """Call the view on a thread; publish `frames` once it has asked (it counts frames from then)."""
    asked, answer = threading.Event(), {}
    looking = view.cannot_look
    view.cannot_look = lambda: (asked.set(), looking())[1]

    def call():
        try:
            answer["seen"] = view(*target)
        except NoCameraView as exc:
            answer["why"] = str(exc)

    thread = threading.Thread(target=call)
    thread.start()
    assert asked.wait(10)
    for frame in frames:
        bus.publish(VISION_OBJECTS, frame)
    thread.join(10)
    return answer


def test_the_block_nearest_the_target_in_a_frame_after_the_call_is_where_it_is_seen():
    bus = Bus()
    view = CameraPlaceView(bus, 3.8, lambda: None)
    bus.publish(VISION_OBJECTS, objects((34.0, 4.0)))  # before the place: not looked at
    stale = objects((50.0, 0.0))
    fresh = objects((10.0, 0.0), (34.3, 4.1), (36.0, 4.0))
    assert ask_after(view, bus, (34.0, 4.0), [stale] * (FRESH_FRAMES - 1) + [fresh]) == {"seen": (34.3, 4.1)}
    assert ask_after(view, bus, (20.0, 4.0), [fresh] * FRESH_FRAMES) == {"seen": None}  # no block near it
    view.close()


def test_without_a_camera_view_it_says_why():
    bus = Bus()
    view = CameraPlaceView(bus, 3.8, lambda: "the camera is off")
    with pytest.raises(NoCameraView, match="the camera is off"):
        view(34.0, 4.0)
    view = CameraPlaceView(bus, 3.8, lambda: None, wait_s=0.0)
    with pytest.raises(NoCameraView, match="no camera frame within 0 s of the place"):
        view(34.0, 4.0)
    uncalibrated = objects(None)
    assert ask_after(CameraPlaceView(bus, 3.8, lambda: None), bus, (34.0, 4.0), [uncalibrated] * FRESH_FRAMES) == {
        "why": "the camera's objects have no world points (no calibration)"}
