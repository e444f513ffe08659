"""The Vision pane's parts without an app: cell <-> pixel, half-block strips, histogram, camera."""

import threading

import cv2
import numpy as np
import pytest

from app.lab.camera import CameraWorker, camera_plan, vision_message
from app.panes.vision_noise import parse_min_area, stepped_min_area
from app.widgets.image_view import (
    HALF_BLOCK,
    cell_to_pixel,
    fit_image,
    half_block_strips,
    pixel_to_cell,
)
from app.widgets.vision_text import crop_around, histogram_text, walkthrough_text
from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS, Bus
from vision.pipeline import analyze
from vision.sources import ImageFolderSource
from vision.teaching import labeling_walkthrough


@pytest.mark.parametrize("cells", [(40, 15), (41, 15), (98, 30), (20, 40)])
def test_a_click_maps_to_a_pixel_inside_the_cell_it_was_on(cells):
    fit = fit_image(480, 640, *cells)
    assert fit.width <= cells[0] and fit.height <= cells[1]
    assert abs(fit.width / fit.height_px - 640 / 480) < 0.1  # aspect kept
    px_per_cell_c = 640 / fit.width
    px_per_cell_r = 2 * 480 / fit.height_px
    for x in range(fit.x0, fit.x0 + fit.width, 7):
        for y in range(fit.y0, fit.y0 + fit.height, 3):
            row, col = cell_to_pixel(fit, x, y)
            assert pixel_to_cell(fit, row, col) == (x, y)
            # The pixel is the cell's centre, to within a pixel.
            assert abs(col - (x - fit.x0 + 0.5) * px_per_cell_c) <= 1
            assert abs(row - (y - fit.y0 + 0.5) * px_per_cell_r) <= 1
    assert cell_to_pixel(fit, fit.x0 - 1, fit.y0) is None
    assert cell_to_pixel(fit, fit.x0, fit.y0 + fit.height) is None


def test_half_block_strips_carry_the_top_and_bottom_pixel_colours():
    image = np.zeros((2, 2, 3), np.uint8)
    image[0, :] = (255, 0, 0)  # blue on top (BGR)
    image[1, :] = (0, 0, 255)  # red below
    fit = fit_image(2, 2, 2, 1)  # 2 x 2 pixels: one cell row
    (strip,) = half_block_strips(image, fit, 2)
    (segment,) = list(strip)
    assert segment.text == HALF_BLOCK * 2
    assert segment.style.color.triplet == (0, 0, 252)  # 64 levels a channel
    assert segment.style.bgcolor.triplet == (252, 0, 0)


def test_the_histogram_marks_the_threshold_and_darkens_the_object_side():
    hist = np.zeros(256, np.int64)
    hist[30], hist[220] = 500, 50_000
    text = histogram_text(hist, 100, 32, 4)
    lines = text.plain.splitlines()
    assert len(lines) == 5 and "t=100" in lines[-1]
    t_col = int(100 * 32 / 256)
    assert all(line[t_col] == "│" for line in lines[:-1])
    styles = {str(span.style) for span in text.spans}
    assert "bold red" in styles and "grey50" in styles


def test_noise_threshold_field_and_steps():
    assert parse_min_area("42") == 42 and parse_min_area("AUTO") is None
    with pytest.raises(ValueError, match="pixel count"):
        parse_min_area("ten")
    assert stepped_min_area(2, True) == 3 and stepped_min_area(3, False) == 2


def test_walkthrough_text_shows_both_scans_and_each_equivalence():
    # A U shape: its arms get labels 1 and 2 in scan one, joined at the bottom.
    mask = np.array([[1, 0, 1], [1, 0, 1], [1, 1, 1]], bool)
    trace = labeling_walkthrough(mask, (10, 20))
    text = walkthrough_text(trace).plain
    assert "crop rows 10-12, cols 20-22: 2 labels, 1 equivalences, 1 object" in text
    assert " 1 · 2     1 · 1" in text
    assert "( 2,  2) left 1, above 2: label 2 joins 1" in text
    assert crop_around((0, 0), (5, 5), 16, 18) == (0, 0, 4, 4)


def _folder(tmp_path, n):
    for i in range(n):
        img = np.full((60, 80, 3), 230, np.uint8)
        img[10:20, 10 + 5 * i : 30 + 5 * i] = 10
        cv2.imwrite(str(tmp_path / f"f{i}.png"), img)
    return tmp_path


def test_the_camera_worker_publishes_every_frame_and_counts_them(tmp_path):
    bus = Bus()
    frames, objects = [], []
    bus.subscribe(CAMERA_IMAGE, lambda env: frames.append(env.message))
    bus.subscribe(VISION_OBJECTS, lambda env: objects.append(env.message))
    delivered, problems = threading.Semaphore(0), []
    folder = _folder(tmp_path, 3)
    worker = CameraWorker(lambda: ImageFolderSource(folder), bus, delivered.release,
                          problems.append, rate_hz=100.0)
    worker.start()
    taken = []
    for _ in range(3):
        assert delivered.acquire(timeout=5)
        taken.append(worker.take())
    worker.set_params(min_area_px=500)  # the folder has ended: its last frame is redone
    assert delivered.acquire(timeout=5)
    redone = worker.take()
    worker.stop()
    assert [t.frame.index for t in taken] == [0, 1, 2]
    assert len(frames) == 4 and frames[0].image_bgr.shape == (60, 80, 3)
    assert [len(o.objects) for o in objects] == [1, 1, 1, 0]  # 200 px < 500
    assert redone.frame.index == 2 and redone.result.object_count == 0
    stats = worker.stats()
    assert (stats.produced, stats.processed, stats.taken, stats.dropped) == (3, 4, 4, 0)
    assert problems == [f"{folder}: end of the frames; showing the last one"]


def test_a_camera_that_cannot_open_is_reported_and_the_thread_ends():
    problems, done = [], threading.Event()

    def problem(text):
        problems.append(text)
        done.set()

    plan = camera_plan("/no/such/camera", None, None)
    worker = CameraWorker(plan.open, None, lambda: None, problem)
    worker.start()
    assert done.wait(5)
    worker.stop()
    assert not worker.running
    assert problems == ["no camera: /no/such/camera: no camera, folder, image or video of that name"]


def test_a_recording_without_frames_is_refused_by_name(tmp_path):
    from recordings.session import SessionInfo, start_session_recording
    from rhino.config import load_default_config

    bus = Bus()
    rec = start_session_recording(tmp_path, bus, load_default_config(), SessionInfo("mark3", "t", "test"))
    path = rec.stop()
    plan = camera_plan(str(path), None, None)
    with pytest.raises(Exception, match="no camera frames"):
        plan.open()


def test_vision_message_lists_the_objects_with_their_colours():
    img = np.full((40, 60, 3), 230, np.uint8)
    img[10:20, 5:25] = 30
    msg = vision_message(analyze(img))
    (obj,) = msg.objects
    assert (obj.label, obj.area_px, obj.centroid_row, obj.centroid_col) == (1, 200, 14.5, 14.5)
    assert obj.colour.startswith("#") and len(obj.colour) == 7 and msg.threshold == 129


def test_every_key_of_the_pane_is_on_the_help_screen():
    from app import keymap
    from app.panes.vision import VisionPane

    help_text = keymap.KEYMAP_MARKDOWN.split("## Vision")[1].split("\n## ")[0]
    for binding in VisionPane.BINDINGS:
        first = binding.key.split(",")[0]
        shown = {"plus": "+", "minus": "-"}.get(first, first)
        if first.startswith("shift+"):  # one example stands for the four (shift+up ...)
            shown = "shift+up"
        assert f"`{shown}`" in help_text, binding.key


def test_a_frame_the_pipeline_cannot_take_is_reported_and_the_next_one_goes_on(tmp_path):
    # An empty (0-byte) image in a folder: the source says which file, the worker goes on.
    cv2.imwrite(str(tmp_path / "a.png"), np.full((20, 30, 3), 200, np.uint8))
    (tmp_path / "b.png").write_bytes(b"")
    cv2.imwrite(str(tmp_path / "c.png"), np.full((20, 30, 3), 200, np.uint8))
    delivered, problems = threading.Semaphore(0), []
    worker = CameraWorker(lambda: ImageFolderSource(tmp_path), None, delivered.release,
                          problems.append, rate_hz=100.0)
    worker.start()
    assert delivered.acquire(timeout=5) and delivered.acquire(timeout=5)
    worker.stop()
    assert worker.stats().produced == 2
    assert problems[0] == f"{tmp_path / 'b.png'}: the file is empty (expected an image file)"
