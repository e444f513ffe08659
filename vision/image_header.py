"""An image's size from its header, read before decoding, so a hostile file costs nothing.

A 50000 x 50000 PNG of one colour is a few MB on disk and 7.5 GB once
decoded; OpenCV would try. `check_image_bytes` reads the width and height
from the header of the formats OpenCV decodes (PNG, JPEG, BMP, GIF,
PBM/PGM/PPM/PAM/PFM, TIFF, WebP) and refuses an image larger than any camera
of the lab, one with no pixels, or (PNG, JPEG) a file cut short. Pure Python
on bytes: nothing is decoded here. For other formats, OpenCV's own limits
are set to the same size.
"""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass

from vision.errors import VisionError

MAX_IMAGE_SIDE_PX = 8192
"""No camera of the lab comes near this (the overhead camera is 640 x 480); 8K video is 7680."""
MIN_IMAGE_SIDE_PX = 16
"""The fewest pixels a side the pipeline and the chessboard search work on. OpenCV's
chessboard search thresholds in a window a tenth of the side, odd and at least 3 px
(15 px or more); the colour mode's median filter fails on one pixel. A block is
about 40 px on the lab's camera."""


def check_image_side(rows_px: int, cols_px: int, what: str) -> None:
    """Refuse (VisionError) an image, or a region of one, under MIN_IMAGE_SIDE_PX a side.

    >>> check_image_side(480, 640, "frame")
    >>> check_image_side(8, 640, "tiny.png")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: tiny.png: 640 x 8 px is too small to analyse; expected at least 16 x 16 px
    """
    if rows_px < MIN_IMAGE_SIDE_PX or cols_px < MIN_IMAGE_SIDE_PX:
        raise VisionError(f"{what}: {cols_px} x {rows_px} px is too small to analyse; expected at least "
                          f"{MIN_IMAGE_SIDE_PX} x {MIN_IMAGE_SIDE_PX} px")

# The backstop for formats not read here: OpenCV reads these limits once, when
# cv2 is first imported (not at each decode), so vision/__init__.py imports
# this module before anything imports cv2.
for _name, _limit in (
    ("OPENCV_IO_MAX_IMAGE_WIDTH", MAX_IMAGE_SIDE_PX),
    ("OPENCV_IO_MAX_IMAGE_HEIGHT", MAX_IMAGE_SIDE_PX),
    ("OPENCV_IO_MAX_IMAGE_PIXELS", MAX_IMAGE_SIDE_PX * MAX_IMAGE_SIDE_PX),
):
    os.environ.setdefault(_name, str(_limit))


@dataclass(frozen=True)
class ImageHeader:
    """What the header says: the format, the size, and whether the file holds all of it."""

    format: str
    width_px: int
    height_px: int
    truncated: bool = False


def _u16(data: bytes, at: int, order: str = ">") -> int:
    return struct.unpack_from(order + "H", data, at)[0]


def _u32(data: bytes, at: int, order: str = ">") -> int:
    return struct.unpack_from(order + "I", data, at)[0]


def _png(data: bytes) -> ImageHeader | None:
    if not data.startswith(b"\x89PNG\r\n\x1a\n") or len(data) < 24 or data[12:16] != b"IHDR":
        return None
    # Walk the chunks to IEND: a file cut short ends inside one.
    at, ended = 8, False
    while at + 8 <= len(data):
        length, kind = _u32(data, at), data[at + 4 : at + 8]
        at += 12 + length
        if kind == b"IEND":
            ended = at <= len(data)
            break
    return ImageHeader("PNG", _u32(data, 16), _u32(data, 20), truncated=not ended)


_JPEG_SOF = set(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}  # start-of-frame markers


def _jpeg(data: bytes) -> ImageHeader | None:
    if not data.startswith(b"\xff\xd8"):
        return None
    at, size = 2, None
    while at + 4 <= len(data):
        if data[at] != 0xFF:
            return ImageHeader("JPEG", *(size or (0, 0)), truncated=True)  # not a marker: broken
        marker = data[at + 1]
        if marker == 0xFF:  # fill byte
            at += 1
            continue
        if marker == 0x01 or 0xD0 <= marker <= 0xD8:  # markers without a length
            at += 2
            continue
        length = _u16(data, at + 2)
        if marker in _JPEG_SOF and at + 9 <= len(data):
            size = (_u16(data, at + 7), _u16(data, at + 5))  # width, height
        if marker == 0xDA:  # start of scan: compressed data up to the end-of-image marker
            if size is None:
                return None
            # 0xFF in the compressed data is stuffed (FF 00), so FF D9 is only the real end.
            return ImageHeader("JPEG", *size, truncated=b"\xff\xd9" not in data[at:])
        at += 2 + length
    return ImageHeader("JPEG", *(size or (0, 0)), truncated=True)


def _bmp(data: bytes) -> ImageHeader | None:
    if not data.startswith(b"BM") or len(data) < 26:
        return None
    if _u32(data, 14, "<") == 12:  # the old OS/2 header: 16-bit sizes
        return ImageHeader("BMP", _u16(data, 18, "<"), _u16(data, 20, "<"))
    width, height = struct.unpack_from("<ii", data, 18)
    return ImageHeader("BMP", abs(width), abs(height))  # negative height: stored top-down


def _gif(data: bytes) -> ImageHeader | None:
    if data[:6] not in (b"GIF87a", b"GIF89a") or len(data) < 10:
        return None
    return ImageHeader("GIF", _u16(data, 6, "<"), _u16(data, 8, "<"))


_PNM_TOKENS = re.compile(rb"(?:\s|#[^\n]*\n?)*(\d+)")


def _pnm(data: bytes) -> ImageHeader | None:
    if data[:2] == b"P7":  # PAM: WIDTH and HEIGHT lines up to ENDHDR
        head = data[: data.find(b"ENDHDR")] if b"ENDHDR" in data[:4096] else data[:4096]
        width = re.search(rb"\nWIDTH\s+(\d+)", head)
        height = re.search(rb"\nHEIGHT\s+(\d+)", head)
        if not (width and height):
            return None
        return ImageHeader("PAM", int(width[1]), int(height[1]))
    if data[:2] not in (b"P1", b"P2", b"P3", b"P4", b"P5", b"P6", b"PF", b"Pf"):
        return None
    first = _PNM_TOKENS.match(data, 2)
    second = first and _PNM_TOKENS.match(data, first.end())
    if not (first and second):
        return None
    return ImageHeader("PNM", int(first[1]), int(second[1]))


def _tiff(data: bytes) -> ImageHeader | None:
    order = {b"II": "<", b"MM": ">"}.get(data[:2])
    if order is None or len(data) < 16:
        return None
    version = _u16(data, 2, order)
    try:
        if version == 42:
            ifd, count_fmt, entry_fmt, entry_size = _u32(data, 4, order), "H", "HHI", 12
        elif version == 43:  # BigTIFF: 64-bit offsets and counts
            ifd, count_fmt, entry_fmt, entry_size = (
                struct.unpack_from(order + "Q", data, 8)[0], "Q", "HHQ", 20)
        else:
            return None
        count = struct.unpack_from(order + count_fmt, data, ifd)[0]
        first = ifd + struct.calcsize(count_fmt)
        sizes: dict[int, int] = {}
        for i in range(min(count, 4096)):
            at = first + i * entry_size
            tag, kind, _ = struct.unpack_from(order + entry_fmt, data, at)
            value_at = at + struct.calcsize(entry_fmt)
            if tag in (256, 257):  # ImageWidth, ImageLength
                fmt = {3: "H", 4: "I", 16: "Q"}.get(kind)
                if fmt is None:
                    return None
                sizes[tag] = struct.unpack_from(order + fmt, data, value_at)[0]
    except struct.error:  # an offset past the end of the file
        return ImageHeader("TIFF", 0, 0, truncated=True)
    if 256 not in sizes or 257 not in sizes:
        return None
    return ImageHeader("TIFF", sizes[256], sizes[257])


def _webp(data: bytes) -> ImageHeader | None:
    if data[:4] != b"RIFF" or data[8:12] != b"WEBP" or len(data) < 30:
        return None
    chunk = data[12:16]
    if chunk == b"VP8 ":
        return ImageHeader("WebP", _u16(data, 26, "<") & 0x3FFF, _u16(data, 28, "<") & 0x3FFF)
    if chunk == b"VP8L":
        bits = _u32(data, 21, "<")
        return ImageHeader("WebP", (bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1)
    if chunk == b"VP8X":
        width = int.from_bytes(data[24:27], "little") + 1
        return ImageHeader("WebP", width, int.from_bytes(data[27:30], "little") + 1)
    return None


_READERS = (_png, _jpeg, _bmp, _gif, _pnm, _tiff, _webp)


def read_image_header(data: bytes) -> ImageHeader | None:
    """The header of an image file's bytes; None for a format not read here.

    >>> import struct, zlib
    >>> ihdr = b"IHDR" + struct.pack(">IIBBBBB", 50000, 50000, 8, 2, 0, 0, 0)
    >>> png = b"\\x89PNG\\r\\n\\x1a\\n" + struct.pack(">I", 13) + ihdr + struct.pack(">I", zlib.crc32(ihdr))
    >>> read_image_header(png)
    ImageHeader(format='PNG', width_px=50000, height_px=50000, truncated=True)
    >>> read_image_header(b"P5 # a comment\\n640 480\\n255\\n")
    ImageHeader(format='PNM', width_px=640, height_px=480, truncated=False)
    >>> read_image_header(b"not an image") is None
    True
    """
    for reader in _READERS:
        try:
            header = reader(data)
        except (struct.error, IndexError, ValueError):
            continue
        if header is not None:
            return header
    return None


def check_image_bytes(data: bytes, name: str) -> ImageHeader | None:
    """Refuse (VisionError) an image too large for any camera of the lab, empty, or cut short.

    >>> check_image_bytes(b"P6 50000 50000 255\\n", "big.ppm")
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: big.ppm: 50000 x 50000 px is larger than any camera this lab uses (limit 8192 x 8192)
    """
    header = read_image_header(data)
    if header is None:
        return None
    w, h = header.width_px, header.height_px
    if w > MAX_IMAGE_SIDE_PX or h > MAX_IMAGE_SIDE_PX:
        raise VisionError(
            f"{name}: {w} x {h} px is larger than any camera this lab uses "
            f"(limit {MAX_IMAGE_SIDE_PX} x {MAX_IMAGE_SIDE_PX})"
        )
    if w == 0 or h == 0:
        raise VisionError(f"{name}: a {w} x {h} px image has no pixels")
    if header.truncated:
        raise VisionError(f"{name}: truncated: the {header.format} file ends before its image does")
    return header
