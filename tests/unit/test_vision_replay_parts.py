"""The Vision pane's replay (issue 15, part V): what is recorded with the objects, and read back."""

import json

import numpy as np
import pytest

from app.lab.camera import vision_message
from app.lab.replay_camera import ReplayFrameSource, VisionIndex, replay_params, shown_params
from recordings.codec import decode, encode
from rhino.topics.bus import CAMERA_IMAGE, TABLE_CALIBRATION, TABLE_HOMOGRAPHY, VISION_OBJECTS
from rhino.topics.vision_messages import (
    CameraFrame,
    DetectedObject,
    TableCalibration,
    TableHomography,
    VisionObjects,
)
from tests.functional.timeline_recording import T0, S, write_messages
from vision.background import Background
from vision.pipeline import VisionParams, analyze

SETTINGS = dict(source="synthetic camera (simulator)", min_area_px=157, min_area_auto=False, noise_count=179,
                threshold_mode="otsu", objects_filter="blocks", color_mode=True, roi_rc=(10, 20, 400, 600),
                undistort=False, fixed_threshold=None, max_area_px=9000, block_edge_px=43.7,
                histogram=tuple(range(256)))


def _objects(threshold: int = 146, **settings) -> VisionObjects:
    return VisionObjects((DetectedObject(1, 100.0, 200.5, 1500, "#ff0000", (30.0, 2.5)),), threshold, **settings)


def test_the_pane_settings_round_trip_through_the_recording():
    message = _objects(**SETTINGS)
    back = decode("rhino.VisionObjects", encode("rhino.VisionObjects", message, 5))
    assert back == message and back.settings_recorded


def test_an_older_objects_message_reads_with_the_defaults():
    old = json.dumps({"timestamp": {"sec": 0, "nsec": 5}, "threshold": 97, "objects": []}).encode()
    back = decode("rhino.VisionObjects", old)
    assert (back.threshold, back.source, back.min_area_px, back.roi_rc) == (97, "", None, None)
    assert not back.settings_recorded


def test_an_older_table_calibration_reads_without_its_size():
    old = json.dumps({"timestamp": {"sec": 0, "nsec": 5}, "o_row": 240.0, "o_col": 320.0, "beta_px_per_cm": 7.5,
                      "theta_deg": 1.5, "tx_cm": 12.0, "ty_cm": -4.0}).encode()
    back = decode("rhino.TableCalibration", old)
    assert (back.rows_px, back.block_top_cm) == (0, 0.0)


def test_the_live_message_names_the_source_and_the_numbers_the_pane_shows():
    img = np.full((60, 80, 3), 230, np.uint8)
    img[10:30, 5:35] = 30
    img[50, 70] = 30  # a speck: noise
    result = analyze(img, VisionParams(roi_rc=(0, 0, 59, 79), min_area_px=5))
    m = vision_message(result, source="camera 0")
    assert (m.source, m.threshold, m.min_area_px, m.min_area_auto, m.noise_count, m.roi_rc) == (
        "camera 0", result.threshold, 5, False, 1, (0, 0, 59, 79))


def test_replay_redoes_a_frame_with_the_recorded_settings():
    p = replay_params(_objects(**SETTINGS), VisionParams())
    assert (p.fixed_threshold, p.min_area_px, p.roi_rc, p.color_mode, p.objects, p.block_edge_px) == (
        146, 157, (10, 20, 400, 600), True, "blocks", 43.7)
    shown = shown_params(_objects(**SETTINGS), p)
    assert shown.mode_text == "global Otsu + colour, blocks" and shown.min_area_px == 157


def test_a_background_mode_frame_without_the_background_uses_the_recorded_threshold():
    rec = _objects(**{**SETTINGS, "threshold_mode": "background"})
    p = replay_params(rec, VisionParams())
    assert (p.threshold_mode, p.fixed_threshold) == ("otsu", 146)
    learned = VisionParams(background=Background.from_frame(np.zeros((4, 4, 3), np.uint8)))
    assert replay_params(rec, learned).threshold_mode == "background"


def test_a_frame_is_shown_with_its_objects_and_a_seek_back_forgets_a_held_one():
    source = ReplayFrameSource(wait_s=0.01)
    source.hold(np.zeros((4, 6, 3), np.uint8), 5)
    source.put_held(_objects(99))
    frame = source.read()
    assert frame.t_ns == 5 and source.recorded_for(frame).threshold == 99
    source.hold(np.zeros((4, 6, 3), np.uint8), 7)
    source.take()  # a seek back before that frame's objects came
    source.put_held(_objects())
    source.close()
    assert source.read() is None  # nothing was put: closed, read() returns at once


@pytest.fixture
def recording(tmp_path):
    frame = CameraFrame(np.full((48, 64, 3), 200, np.uint8), "camera")
    later = CameraFrame(np.full((48, 64, 3), 90, np.uint8), "camera")
    messages = [
        (0.5, TABLE_CALIBRATION, TableCalibration(240.0, 320.0, 11.5, 0.0, 30.0, 0.0, 48, 64, 3.8, 0.05)),
        (1.0, CAMERA_IMAGE, frame), (1.01, VISION_OBJECTS, _objects(120, **SETTINGS)),
        (2.0, TABLE_HOMOGRAPHY, TableHomography((0.1, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0), 0.2, 3.8)),
        (3.0, CAMERA_IMAGE, later), (3.01, VISION_OBJECTS, _objects(80, **SETTINGS)),
    ]
    path = tmp_path / "vision.mcap"
    with open(path, "wb") as f:
        write_messages(f, messages)
    return path


def test_the_index_pairs_each_frame_with_the_objects_published_after_it(recording):
    index = VisionIndex(recording)
    try:
        assert index.at(T0 + S) is None  # the first frame, its objects not yet published
        shown = index.at(T0 + int(3.005 * S))  # the second frame is out, its objects are not: the first
        assert shown.objects.threshold == 120 and int(shown.image_bgr[0, 0, 0]) == 200
        assert index.at(T0 + 4 * S).objects.threshold == 80
        assert index.first_source == "synthetic camera (simulator)" and index.missing == ""
        lab = index.calibration_at(T0 + S)
        assert (lab.world.model, lab.block_top_cm, lab.rows_px, lab.world.rms_cm) == ("lab", 3.8, 48, 0.05)
        assert index.calibration_at(T0 + 4 * S).world.model == "homography"  # the newer one
        assert index.calibration_at(T0) is None
    finally:
        index.close()


def test_an_older_recording_says_what_its_vision_replay_lacks(tmp_path):
    path = tmp_path / "old.mcap"
    with open(path, "wb") as f:
        write_messages(f, [(1.0, CAMERA_IMAGE, CameraFrame(np.zeros((8, 8, 3), np.uint8), "camera")),
                           (1.01, VISION_OBJECTS, _objects(120))])
    index = VisionIndex(path)
    try:
        assert "no pipeline settings" in index.missing and index.first_source == ""
        assert index.at(T0 + 2 * S).objects.threshold == 120
    finally:
        index.close()
