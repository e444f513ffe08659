"""Hostile image and video input: no hang, no traceback, no huge allocation, a clear message."""

import os
import re
import struct
import subprocess
import sys
import zlib

import cv2
import numpy as np
import pytest
from no_hang import call_within

from app.cli import main
from vision import sources
from vision.errors import VisionError
from vision.image_header import read_image_header
from vision.sources import (
    DeviceCamera,
    ImageFolderSource,
    RecordedFrameSource,
    VideoFileSource,
    load_image,
    open_source,
)

TOO_BIG = "50000 x 50000 px is larger than any camera this lab uses (limit 8192 x 8192)"


def _png_header(width, height, bit_depth=8, colour_type=2):
    ihdr = b"IHDR" + struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + ihdr + struct.pack(">I", zlib.crc32(ihdr))


# Just the bytes that give the size: a few bytes on disk, 7.5 GB once decoded.
HUGE_HEADERS = {
    "png": _png_header(50000, 50000),
    "jpg": b"\xff\xd8\xff\xc0\x00\x11\x08" + struct.pack(">HH", 50000, 50000) + b"\x03" + bytes(9),
    "bmp": b"BM" + bytes(12) + struct.pack("<Iii", 40, 50000, -50000) + bytes(28),
    "gif": b"GIF89a" + struct.pack("<HH", 50000, 50000) + bytes(8),
    "ppm": b"P6\n# made by hand\n50000 50000\n255\n" + bytes(8),
    "tif": b"II*\x00" + struct.pack("<I", 8) + struct.pack("<H", 2)
    + struct.pack("<HHII", 256, 4, 1, 50000) + struct.pack("<HHII", 257, 4, 1, 50000) + bytes(4),
    "webp": b"RIFF" + struct.pack("<I", 30) + b"WEBPVP8X" + struct.pack("<I", 10) + bytes(4)
    + (49999).to_bytes(3, "little") * 2,
}


@pytest.fixture
def no_decoding(monkeypatch):
    """Fail the test if OpenCV is asked to decode."""
    def refuse(*_args, **_kwargs):
        raise AssertionError("the image was decoded")

    monkeypatch.setattr(sources.cv2, "imdecode", refuse)


@pytest.mark.parametrize("ext", sorted(HUGE_HEADERS))
def test_a_huge_image_is_refused_from_its_header_before_decoding(tmp_path, ext, no_decoding):
    path = tmp_path / f"huge.{ext}"
    path.write_bytes(HUGE_HEADERS[ext])
    with pytest.raises(VisionError) as exc:
        load_image(path)
    assert str(exc.value) == f"{path}: {TOO_BIG}"


def test_the_cli_says_so_too(tmp_path, capsys):
    path = tmp_path / "huge.png"
    path.write_bytes(HUGE_HEADERS["png"])
    assert main(["vision", str(path)]) == 2
    assert capsys.readouterr().err == f"rhino-lab: {path}: {TOO_BIG}\n"


@pytest.mark.parametrize(
    "ext", [".png", ".jpg", ".bmp", ".tiff", ".pgm", ".ppm", ".pbm", ".pam", ".webp", ".gif"]
)
def test_the_header_readers_read_what_opencv_writes(ext):
    if not cv2.haveImageWriter("x" + ext):
        pytest.skip(f"this OpenCV writes no {ext}")
    image = np.random.default_rng(0).integers(0, 256, (23, 37, 3), dtype=np.uint8)
    if ext in (".pgm", ".pbm"):
        image = image[:, :, 0]
    data = cv2.imencode(ext, image)[1].tobytes()
    header = read_image_header(data)
    assert (header.width_px, header.height_px, header.truncated) == (37, 23, False)
    assert load_image_bytes(data).shape[:2] == (23, 37)


def load_image_bytes(data):
    return sources.decode_image(data, "test")


def test_a_format_without_a_header_reader_meets_opencvs_limit_in_a_fresh_process(tmp_path):
    # OpenCV reads its limits when cv2 is imported: only a fresh process shows they are set.
    hdr = tmp_path / "big.hdr"
    hdr.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 9000 +X 9000\n" + bytes(64))
    script = (
        "import os, sys\n"
        "seen = []\n"
        "class Hook:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'cv2' and not seen:\n"
        "            seen.append(os.environ.get('OPENCV_IO_MAX_IMAGE_PIXELS'))\n"
        "sys.meta_path.insert(0, Hook())\n"
        "import app.rhino_app\n"
        "print(seen)\n"
        "from app.cli import main\n"
        "sys.exit(main(['vision', sys.argv[1]]))\n"
    )
    run = subprocess.run([sys.executable, "-c", script, str(hdr)], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 2, run.stderr
    assert run.stdout.splitlines()[0] == f"[{str(8192 * 8192)!r}]"  # set before cv2 came in
    assert run.stderr == f"rhino-lab: {hdr}: larger than any camera this lab uses (limit 8192 x 8192 px)\n"


def test_truncated_empty_and_junk_images_each_get_their_message(tmp_path):
    image = np.random.default_rng(1).integers(0, 256, (60, 80, 3), dtype=np.uint8)
    for ext in (".png", ".jpg"):
        data = cv2.imencode(ext, image)[1].tobytes()
        (tmp_path / f"cut{ext}").write_bytes(data[: len(data) // 2])
        with pytest.raises(VisionError, match=f"truncated: the {ext[1:].upper().replace('JPG', 'JPEG')} file ends"):
            load_image(tmp_path / f"cut{ext}")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(VisionError, match="empty.png: the file is empty .expected an image file"):
        load_image(tmp_path / "empty.png")
    (tmp_path / "noise.jpg").write_bytes(np.random.default_rng(2).bytes(4096))
    with pytest.raises(VisionError, match="noise.jpg: not an image OpenCV can read"):
        load_image(tmp_path / "noise.jpg")
    (tmp_path / "zero.png").write_bytes(_png_header(0, 0) + bytes(12))
    with pytest.raises(VisionError, match="a 0 x 0 px image has no pixels"):
        load_image(tmp_path / "zero.png")


def test_fifos_and_devices_are_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "shot.png"
    os.mkfifo(fifo)
    assert call_within(5, main, ["vision", str(fifo)])["value"] == 2
    assert capsys.readouterr().err == (
        f"rhino-lab: {fifo}: a named pipe (FIFO), not a file (expected an image file)\n"
    )
    assert main(["vision", "/dev/zero"]) == 2
    assert capsys.readouterr().err == (
        "rhino-lab: /dev/zero: a character device, not a file (expected an image file)\n"
    )
    video = tmp_path / "clip.mp4"
    os.mkfifo(video)
    for opener in (VideoFileSource, open_source):
        outcome = call_within(5, opener, str(video))
        assert "a named pipe (FIFO), not a file" in str(outcome["error"])
    # Under /dev/ but not a device: a FIFO would block OpenCV's open.
    outcome = call_within(5, DeviceCamera, str(fifo))
    assert str(outcome["error"]) == f"camera {fifo}: not a camera device (expected /dev/videoN)"


def test_an_image_folder_skips_past_a_fifo_a_folder_and_a_huge_image(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), np.full((8, 8, 3), 50, np.uint8))
    os.mkfifo(tmp_path / "b.png")
    (tmp_path / "c.png").mkdir()
    (tmp_path / "d.png").write_bytes(HUGE_HEADERS["png"])
    cv2.imwrite(str(tmp_path / "e.png"), np.full((8, 8, 3), 90, np.uint8))
    src = ImageFolderSource(tmp_path)
    assert src.read().image[0, 0, 0] == 50
    for expected in ("a named pipe (FIFO)", "a folder, not a file", TOO_BIG):
        outcome = call_within(5, src.read)
        assert expected in str(outcome["error"])
    assert src.read().image[0, 0, 0] == 90 and src.read() is None


def test_a_recorded_frame_with_a_huge_header_is_refused(no_decoding):
    src = RecordedFrameSource([(0, HUGE_HEADERS["jpg"])], "recording r.mcap")
    with pytest.raises(VisionError, match=re.escape(f"recording r.mcap: frame 0: {TOO_BIG}")):
        src.read()


class _FakeCapture:
    def __init__(self, width_px, height_px, frames):
        self.size, self.frames = (width_px, height_px), list(frames)

    def isOpened(self):  # noqa: N802 - OpenCV's name
        return True

    def get(self, prop):
        return {cv2.CAP_PROP_FRAME_WIDTH: self.size[0], cv2.CAP_PROP_FRAME_HEIGHT: self.size[1]}.get(prop, 0.0)

    def read(self):
        return (True, self.frames.pop(0)) if self.frames else (False, None)

    def release(self):
        pass


def test_a_video_with_absurd_frames_or_none_at_all_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "clip.avi"
    path.write_bytes(b"RIFF....AVI ")
    monkeypatch.setattr(sources.cv2, "VideoCapture", lambda *_a: _FakeCapture(50000, 50000, []))
    with pytest.raises(VisionError, match="50000 x 50000 px frames are larger than any camera"):
        VideoFileSource(path)
    monkeypatch.setattr(sources.cv2, "VideoCapture", lambda *_a: _FakeCapture(32, 24, []))
    with pytest.raises(VisionError, match="no frame could be decoded .a corrupt or empty video"):
        VideoFileSource(path).read()
    big_frame = np.zeros((9000, 2, 3), np.uint8)  # a stream that grows mid-way
    monkeypatch.setattr(sources.cv2, "VideoCapture", lambda *_a: _FakeCapture(32, 24, [big_frame]))
    with pytest.raises(VisionError, match="2 x 9000 px frames are larger"):
        VideoFileSource(path).read()


@pytest.mark.parametrize(
    ("image", "objects"),
    [
        (np.full((16, 16, 3), 9, np.uint8), 0),  # the least size the pipeline takes
        (np.full((20, 30), 200, np.uint8), 0),  # grey
        (np.full((20, 30, 3), 60000, np.uint16), 0),  # 16-bit
        (np.full((20, 30, 4), 200, np.uint8), 0),  # with alpha
    ],
    ids=["16x16", "grey", "16-bit", "rgba"],
)
def test_odd_but_valid_images_are_analyzed(tmp_path, capsys, image, objects):
    path = tmp_path / "odd.png"
    cv2.imwrite(str(path), image)
    assert main(["vision", str(path), "--json"]) == 0
    assert f'"object_count": {objects}' in capsys.readouterr().out


@pytest.mark.parametrize("rows, cols", [(1, 1), (8, 8), (15, 640), (480, 3)])
@pytest.mark.parametrize("mode", [[], ["--color"], ["--threshold", "adaptive"], ["--objects", "blocks"]],
                         ids=["otsu", "color", "adaptive", "blocks"])
def test_images_too_small_for_the_pipeline_are_refused_saying_the_least_size(tmp_path, capsys, rows, cols, mode):
    """Under 16 px a side OpenCV's median filter (colour mode) failed with a cv2.error (issue 25)."""
    path = tmp_path / "tiny.png"
    cv2.imwrite(str(path), np.full((rows, cols, 3), 120, np.uint8))
    assert main(["vision", str(path), *mode]) == 2
    assert f"tiny.png: {cols} x {rows} px is too small to analyse; expected at least 16 x 16 px" in capsys.readouterr().err


def test_a_region_of_interest_too_small_is_refused(tmp_path, capsys):
    path = tmp_path / "table.png"
    cv2.imwrite(str(path), np.full((120, 160, 3), 120, np.uint8))
    assert main(["vision", str(path), "--color", "--roi", "0,0,1,1"]) == 2
    assert "the region of interest: 2 x 2 px is too small" in capsys.readouterr().err
