"""The scene's camera model, the synthetic camera and the other frame sources."""


import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vision.camera_model import CameraModel
from vision.errors import VisionError
from vision.scene import Block, Pegboard, Scene, default_scene
from vision.sources import (
    DeviceCamera,
    ImageFolderSource,
    RecordedFrameSource,
    SyntheticCamera,
    VideoFileSource,
    load_image,
    open_source,
)
from vision.synthetic import render_scene, render_static


@given(
    st.floats(-50, 50), st.floats(-50, 50), st.floats(-180, 180), st.floats(2, 60),
    st.floats(-40, 40), st.floats(-40, 40),
)
def test_image_to_world_inverts_world_to_image(x, y, theta, beta, tx, ty):
    cam = CameraModel(theta_deg=theta, beta_px_per_cm=beta, tx_cm=tx, ty_cm=ty)
    r, c = cam.world_to_image(x, y)
    assert cam.image_to_world(r, c) == pytest.approx((x, y), abs=1e-9)


def test_camera_follows_appendix_c3():
    # theta = 90 deg: x_c = -y_w + Tx, y_c = x_w + Ty; r = beta x_c + Or, c = beta y_c + Oc.
    cam = CameraModel(origin_row_px=240, origin_col_px=320, beta_px_per_cm=10, theta_deg=90,
                      tx_cm=1.0, ty_cm=-2.0)
    assert cam.world_to_image(3.0, 4.0) == pytest.approx((240 + 10 * (-4 + 1), 320 + 10 * (3 - 2)))
    looking = CameraModel.looking_at(25.0, -5.0, theta_deg=7.0)
    assert looking.world_to_image(25.0, -5.0) == pytest.approx((240.0, 320.0))
    big = looking.resized(1080, 1920)
    assert big.world_to_image(25.0, -5.0) == pytest.approx((540.0, 960.0))


def test_rendered_scene_has_board_holes_blocks_and_a_lighting_gradient():
    scene = default_scene()
    static = render_static(scene)
    assert static.shape == (480, 640, 3) and not static.flags.writeable
    gray = cv2.cvtColor(static, cv2.COLOR_BGR2GRAY)
    assert np.median(gray) > 200  # mostly white board
    assert (gray < 60).mean() > 0.01  # dark holes and blocks
    # Brighter at the top-left than the bottom-right.
    assert np.median(gray[:100, :100]) > np.median(gray[-100:, -100:]) + 10
    for block, (r, c) in zip(scene.blocks, scene.block_centroids_rc(), strict=True):
        # A little off the peg, the block's own colour (dimmed by the light).
        pixel = static[round(r) + 8, round(c) + 8].astype(int)
        assert np.abs(pixel - np.array(block.color_bgr) * 0.85).max() < 0.2 * 255
    a, b = render_scene(scene, np.random.default_rng(0)), render_scene(scene, np.random.default_rng(1))
    assert not np.array_equal(a, b) and np.abs(a.astype(int) - static).mean() < 3


def test_a_block_off_the_board_sits_on_the_table_and_holes_stay_on_the_board():
    board = Pegboard(x_min_cm=20, x_max_cm=40, y_min_cm=-10, y_max_cm=10)
    scene = Scene(camera=CameraModel.looking_at(30, 0), board=board,
                  blocks=(Block(30.0, 0.0, (0, 0, 200), peg=False),), light_falloff=0.0)
    img = render_static(scene)
    assert tuple(img[0, 0]) == scene.table_bgr
    assert tuple(img[240, 320]) == (0, 0, 200)


def test_synthetic_camera_frames_count_up_and_follow_the_scene():
    times = iter(range(0, 10**9, 10**8))
    scenes = [default_scene(), Scene(blocks=())]
    cam = SyntheticCamera(scene=lambda: scenes[0], seed=0, clock_ns=lambda: next(times))
    f0, f1 = cam.read(), cam.read()
    assert (f0.index, f1.index, f0.t_ns, f1.t_ns) == (0, 1, 0, 10**8)
    assert f0.image.shape == (480, 640, 3) and cam.rate_hz == 10.0
    scenes[0] = scenes[1]
    empty = cam.read().image
    assert cv2.cvtColor(empty, cv2.COLOR_BGR2GRAY).min() > 0  # no block: board and holes only


def test_load_image_reports_each_kind_of_bad_file(tmp_path):
    with pytest.raises(VisionError, match="No such file"):
        load_image(tmp_path / "missing.png")
    with pytest.raises(VisionError, match="folder"):
        load_image(tmp_path)
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(VisionError, match="empty"):
        load_image(tmp_path / "empty.png")
    (tmp_path / "junk.png").write_bytes(b"this is not a picture")
    with pytest.raises(VisionError, match="not an image"):
        load_image(tmp_path / "junk.png")
    good = np.random.default_rng(0).integers(0, 256, (12, 9, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "good.png"), good)
    assert np.array_equal(load_image(tmp_path / "good.png"), good)


def test_image_folder_in_name_order_skipping_past_a_broken_file(tmp_path):
    for i, name in enumerate(["b.png", "a.png", "d.jpg"]):
        cv2.imwrite(str(tmp_path / name), np.full((8, 8, 3), 40 * i, np.uint8))
    (tmp_path / "c.png").write_bytes(b"broken")
    (tmp_path / "notes.txt").write_text("not an image")
    src = ImageFolderSource(tmp_path)
    assert [p.name for p in src.files] == ["a.png", "b.png", "c.png", "d.jpg"]
    assert src.read().image[0, 0, 0] == 40
    assert src.read().index == 1
    with pytest.raises(VisionError, match="c.png"):
        src.read()
    last = src.read()
    assert last.index == 3 and src.read() is None
    with pytest.raises(VisionError, match="no images"):
        ImageFolderSource(_empty_dir(tmp_path))
    with pytest.raises(VisionError, match="no such folder"):
        ImageFolderSource(tmp_path / "nope")


def _empty_dir(tmp_path):
    d = tmp_path / "empty"
    d.mkdir()
    return d


def test_video_file_frames_and_a_broken_video(tmp_path):
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (32, 24))
    for i in range(4):
        writer.write(np.full((24, 32, 3), 60 * i, np.uint8))
    writer.release()
    src = open_source(str(path))
    assert isinstance(src, VideoFileSource)
    frames = []
    while (f := src.read()) is not None:
        frames.append(f)
    src.close()
    assert [f.index for f in frames] == [0, 1, 2, 3]
    assert [f.t_ns for f in frames] == [0, 100_000_000, 200_000_000, 300_000_000]
    (tmp_path / "bad.mp4").write_bytes(b"junk")
    with pytest.raises(VisionError, match="not a video"):
        VideoFileSource(tmp_path / "bad.mp4")


def test_missing_camera_gives_a_message():
    with pytest.raises(VisionError, match="no such device"):
        DeviceCamera("/dev/video-not-there")
    with pytest.raises(VisionError, match="cannot be opened"):
        DeviceCamera(97)


def test_recorded_frames_decode_and_a_bad_one_is_reported():
    img = np.full((6, 6, 3), 90, np.uint8)
    png = cv2.imencode(".png", img)[1].tobytes()
    src = RecordedFrameSource([(5, png), (7, b"garbage"), (9, png)])
    first = src.read()
    assert first.t_ns == 5 and np.array_equal(first.image, img)
    with pytest.raises(VisionError, match="frame 1"):
        src.read()
    assert src.read().t_ns == 9 and src.read() is None


def test_open_source_by_name(tmp_path):
    assert isinstance(open_source("synthetic"), SyntheticCamera)
    cv2.imwrite(str(tmp_path / "one.png"), np.zeros((4, 4, 3), np.uint8))
    single = open_source(str(tmp_path / "one.png"))
    assert single.read().image.shape == (4, 4, 3) and single.read() is None
    assert isinstance(open_source(str(tmp_path)), ImageFolderSource)
    with pytest.raises(VisionError):
        open_source(str(tmp_path / "nothing"))


