"""The calibration file (TOML): the world model, the intrinsics, and what they were made for.

One file holds what lab 6 measured: the image size, the block-top height the
world model maps (assumption 2), the date, the lab model or the homography
with the points it was fitted to (their residuals and RMS are recomputed from
them on load, so they always agree with the model), and the camera intrinsics.
It is written atomically (rhino.files) and never over an existing file unless
asked; a file that does not parse names the key that is wrong.

>>> import tempfile, pathlib
>>> from vision.calibration.world import fit_lab_model
>>> fit = fit_lab_model([(240, 320), (240, 460)], [(30, 0), (30, 10)], 480, 640)
>>> cal = new_calibration(fit, 480, 640, block_top_cm=3.8, created="2025-01-31T10:00:00+00:00")
>>> path = pathlib.Path(tempfile.mkdtemp()) / "calibration.toml"
>>> save_calibration(cal, path)
>>> load_calibration(path) == cal, [round(v, 6) for v in cal.image_to_world(240, 390)]
(True, [30.0, 5.0])
>>> save_calibration(cal, path)
Traceback (most recent call last):
...
vision.calibration.errors.CalibrationError: ...calibration.toml: a calibration file is already there; choose another file or allow overwriting it (--force)
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rhino.config.reader import TomlReader
from rhino.errors import ConfigError
from rhino.files import parse_toml, read_text_file, save_text_file, toml_string
from rhino.numbers import ANGLE_DEG, LENGTH_CM, LENGTH_LIMIT_CM, Range
from rhino.topics.bus import CAMERA_CALIBRATION, TABLE_CALIBRATION, TABLE_HOMOGRAPHY
from rhino.topics.vision_messages import TableCalibration, TableHomography
from vision.calibration.errors import CalibrationError
from vision.calibration.intrinsics import Intrinsics
from vision.calibration.world import PIXEL_RC, WorldFit, check_image_size, homography_problem
from vision.camera_model import CameraModel
from vision.image_header import MAX_IMAGE_SIDE_PX

FORMAT_VERSION = 1
FILE_NAME = "calibration.toml"
WHAT = "the calibration"
EXPECTED = "a rhino-lab calibration file (TOML, made by rhino-lab calibrate)"

_SIDE = Range(1, MAX_IMAGE_SIDE_PX, "px", "a whole number of pixels")
_HEIGHT = Range(0.0, LENGTH_LIMIT_CM, "cm", "a height")
_BETA = Range(0.0, 1e6, "px/cm", "a scale", low_open=True)
_PIXEL = PIXEL_RC
_ANY = Range(-1e12, 1e12, "", "a number")
_NONNEG = Range(0.0, 1e12, "", "a number")


@dataclass(frozen=True)
class Calibration:
    """What a session maps pixels with: the world fit (or None) and the intrinsics (or None).

    Pixels are those of the images the world fit was made from (undistorted
    ones when the pipeline undistorts), at `rows_px` x `cols_px`.
    """

    rows_px: int
    cols_px: int
    block_top_cm: float  # the plane mapped (assumption 2): the blocks' top
    created: str  # ISO date-time
    world: WorldFit | None
    intrinsics: Intrinsics | None = None

    def image_to_world(self, row, col) -> tuple:
        """World (x_w, y_w) in cm on the block-top plane; floats or numpy arrays."""
        if self.world is None:
            raise CalibrationError(
                "this calibration has no pixel -> world model; make one with "
                "rhino-lab calibrate world --pairs FILE.csv --out FILE"
            )
        return self.world.image_to_world(row, col)

    def block_edge_px(self, block_size_cm: float) -> float | None:
        """A block's edge of `block_size_cm` in pixels (None without a pixel -> world model).

        The lab model's beta (px/cm) times the edge; a homography's scale at the
        frame's centre (the mean of a block's two sides mapped back to pixels).

        >>> from vision.calibration.world import fit_homography
        >>> px = [(100, 100), (100, 500), (400, 100), (400, 500)]
        >>> fit = fit_homography(px, [(0, 0), (0, 40), (30, 0), (30, 40)])
        >>> round(Calibration(480, 640, 3.8, "", fit).block_edge_px(3.8), 2)
        38.0
        >>> Calibration(480, 640, 3.8, "", None).block_edge_px(3.8) is None
        True
        """
        world = self.world
        if world is None:
            return None
        if world.camera is not None:
            return float(world.camera.beta_px_per_cm * block_size_cm)
        x_cm, y_cm = world.image_to_world((self.rows_px - 1) / 2, (self.cols_px - 1) / 2)
        r, c = world.world_to_image(np.array([x_cm, x_cm + block_size_cm, x_cm]),
                                    np.array([y_cm, y_cm, y_cm + block_size_cm]))
        sides = np.hypot(np.asarray(r)[1:] - r[0], np.asarray(c)[1:] - c[0])
        return float(np.mean(sides))


def now_iso() -> str:
    """The current date-time, ISO 8601 with the UTC offset, to the second."""
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def new_calibration(
    world: WorldFit | None,
    rows_px: int,
    cols_px: int,
    block_top_cm: float,
    intrinsics: Intrinsics | None = None,
    created: str | None = None,
) -> Calibration:
    """A Calibration dated now (or `created`), its sizes checked."""
    check_image_size(rows_px, cols_px)
    if not _HEIGHT.contains(block_top_cm):
        raise CalibrationError(_HEIGHT.problem("block_top_cm", block_top_cm))
    return Calibration(rows_px, cols_px, float(block_top_cm), created or now_iso(), world, intrinsics)


def default_calibration_path() -> Path:
    """The calibration the app loads at start: the user config folder's calibration.toml."""
    from platformdirs import user_config_path

    from rhino.about import APP_NAME

    return user_config_path(APP_NAME, appauthor=False) / FILE_NAME


# ------------------------------------------------------------------ writing
def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v + 0.0)  # shortest round trip; -0.0 as 0.0
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def _table(name: str | None, rows: list[tuple[str, Any]]) -> list[str]:
    lines = [f"\n[{name}]"] if name else []
    return lines + [f"{k} = {_value(v)}" for k, v in rows]


def calibration_to_toml(cal: Calibration) -> str:
    """The file's text: a comment, the top-level keys, then [world] and [intrinsics]."""
    lines = [
        "# rhino-lab calibration (lab 6, appendix C.3): edit with care; residuals are recomputed on load.",
        *_table(None, [
            ("format", FORMAT_VERSION), ("created", cal.created), ("rows_px", cal.rows_px),
            ("cols_px", cal.cols_px), ("block_top_cm", float(cal.block_top_cm)),
        ]),
    ]
    w = cal.world
    if w is not None:
        rows: list[tuple[str, Any]] = [("model", w.model)]
        if w.camera is not None:
            c = w.camera
            rows += [
                ("beta_px_per_cm", c.beta_px_per_cm), ("theta_deg", c.theta_deg), ("tx_cm", c.tx_cm),
                ("ty_cm", c.ty_cm), ("origin_rc", [c.origin_row_px, c.origin_col_px]),
            ]
        else:
            rows.append(("homography", list(w.homography or ())))
        rows += [
            ("pixels_rc", [list(p) for p in w.pixels_rc]), ("world_cm", [list(p) for p in w.world_cm]),
            ("residuals_cm", list(w.residuals_cm)), ("rms_cm", w.rms_cm), ("worst_point", w.worst_index + 1),
        ]
        lines += _table("world", rows)
    i = cal.intrinsics
    if i is not None:
        lines += _table("intrinsics", [
            ("cols_px", i.cols_px), ("rows_px", i.rows_px), ("camera_matrix", [float(v) for v in i.camera_matrix]),
            ("distortion", [float(v) for v in i.distortion]), ("rms_px", float(i.rms_px)),
        ])
    return "\n".join(lines) + "\n"


def save_calibration(cal: Calibration, path: str | Path, overwrite: bool = False) -> None:
    """Write `cal` to `path` atomically; an existing file is replaced only with `overwrite`.

    The text is read back by the loader's own check first: a calibration that
    would not load again (a world point at 1e300 cm) is refused, nothing written.
    """
    p = Path(path)
    if not overwrite and (p.exists() or p.is_symlink()):
        raise CalibrationError(
            f"{p}: a calibration file is already there; choose another file or allow overwriting it (--force)"
        )
    text = calibration_to_toml(cal)
    try:
        calibration_from_dict(parse_toml(text, p.name, EXPECTED, ConfigError), p.name)
    except ConfigError as exc:
        raise CalibrationError(f"{p}: not written: it would not load again ({exc})") from None
    save_text_file(p, text, WHAT, CalibrationError)


# ------------------------------------------------------------------ reading
def load_calibration(path: str | Path) -> Calibration:
    """The calibration in `path`, or CalibrationError naming the file and the key that is wrong."""
    p = Path(path)
    text = read_text_file(p, WHAT, EXPECTED, CalibrationError)
    data = parse_toml(text, p.name, EXPECTED, CalibrationError)
    try:
        return calibration_from_dict(data, p.name)
    except ConfigError as exc:
        raise CalibrationError(str(exc)) from None


def calibration_from_dict(data: dict, file_name: str) -> Calibration:
    """A Calibration from parsed TOML; ConfigError (via TomlReader) names the wrong key."""
    r = TomlReader(file_name)
    r.only(data, "calibration", ("format", "created", "rows_px", "cols_px", "block_top_cm", "world", "intrinsics"))
    version = r.integer(data, "format", "format")
    if version != FORMAT_VERSION:
        raise r.fail("format", f"{FORMAT_VERSION} (the format this rhino-lab reads)", version)
    created = r.text(data, "created", "created")
    rows = r.integer(data, "rows_px", "rows_px", _SIDE)
    cols = r.integer(data, "cols_px", "cols_px", _SIDE)
    top = r.number(data, "block_top_cm", "block_top_cm", _HEIGHT)
    world = _world(r, data["world"], rows, cols) if "world" in data else None
    intr = _intrinsics(r, data["intrinsics"], rows, cols) if "intrinsics" in data else None
    return Calibration(rows, cols, top, created, world, intr)


def _points(r: TomlReader, t: dict, key: str, bounds: Range) -> list[tuple[float, float]]:
    value = r.get(t, key, f"world.{key}")
    if not isinstance(value, list):
        raise r.fail(f"world.{key}", "a list of [a, b] number pairs", value)
    points = []
    for i in range(len(value)):
        a, b = r.numbers(dict(enumerate(value)), i, f"world.{key}[{i}]", 2, bounds)  # two: numbers checks
        points.append((a, b))
    return points


def _world(r: TomlReader, t: Any, rows: int, cols: int) -> WorldFit:
    lab_keys = ("beta_px_per_cm", "theta_deg", "tx_cm", "ty_cm", "origin_rc")
    common = ("model", "pixels_rc", "world_cm", "residuals_cm", "rms_cm", "worst_point")
    r.only(t, "world", (*common, *lab_keys, "homography"))
    model = r.text(t, "model", "world.model")
    if model not in ("lab", "homography"):
        raise r.fail("world.model", '"lab" or "homography"', model)
    pixels = _points(r, t, "pixels_rc", _PIXEL)
    world = _points(r, t, "world_cm", LENGTH_CM)
    if len(pixels) != len(world):
        raise r.fail("world.world_cm", f"{len(pixels)} points, one for each of world.pixels_rc", world)
    camera, hom = None, None
    if model == "lab":
        o_r, o_c = r.numbers(t, "origin_rc", "world.origin_rc", 2, _PIXEL)
        camera = CameraModel(
            rows, cols, o_r, o_c,
            r.number(t, "beta_px_per_cm", "world.beta_px_per_cm", _BETA),
            r.number(t, "theta_deg", "world.theta_deg", ANGLE_DEG),
            r.number(t, "tx_cm", "world.tx_cm", LENGTH_CM),
            r.number(t, "ty_cm", "world.ty_cm", LENGTH_CM),
        )
    else:
        hom = r.numbers(t, "homography", "world.homography", 9, _ANY)
        problem = homography_problem(hom)
        if problem:
            raise ConfigError(f"{r.file_name}: world.homography: {problem}; expected the homography "
                              "rhino-lab calibrate world --model homography fits to spread points")
    fit = WorldFit(model, camera, hom, tuple(pixels), tuple(world), (), 0.0, 0)
    return fit.with_residuals()


def _intrinsics(r: TomlReader, t: Any, rows: int, cols: int) -> Intrinsics:
    r.only(t, "intrinsics", ("cols_px", "rows_px", "camera_matrix", "distortion", "rms_px"))
    i_cols = r.integer(t, "cols_px", "intrinsics.cols_px", _SIDE)
    i_rows = r.integer(t, "rows_px", "intrinsics.rows_px", _SIDE)
    if (i_cols, i_rows) != (cols, rows):
        raise r.fail("intrinsics.cols_px", f"the calibration's image size {cols}x{rows}", f"{i_cols}x{i_rows}")
    matrix = r.numbers(t, "camera_matrix", "intrinsics.camera_matrix", 9, _ANY)
    dist_value = r.get(t, "distortion", "intrinsics.distortion")
    length = len(dist_value) if isinstance(dist_value, list) and len(dist_value) in (4, 5, 8, 12, 14) else 5
    distortion = r.numbers(t, "distortion", "intrinsics.distortion", length, _ANY)
    rms = r.number(t, "rms_px", "intrinsics.rms_px", _NONNEG)
    try:
        return Intrinsics(i_cols, i_rows, matrix, distortion, rms)
    except CalibrationError as exc:  # a singular camera matrix, say: named with the file
        raise ConfigError(f"{r.file_name}: {exc}") from None


# ------------------------------------------------------------------ the bus
def calibration_messages(cal: Calibration) -> list[tuple[str, object]]:
    """(topic, message) pairs that record what this calibration is, for the bus.

    >>> from vision.calibration.world import fit_lab_model
    >>> fit = fit_lab_model([(240, 320), (240, 460)], [(30, 0), (30, 10)], 480, 640)
    >>> [(topic, type(m).__name__) for topic, m in calibration_messages(new_calibration(fit, 480, 640, 3.8))]
    [('/vision/table_calibration', 'TableCalibration')]
    """
    out: list[tuple[str, object]] = []
    if cal.intrinsics is not None:
        out.append((CAMERA_CALIBRATION, cal.intrinsics.to_message()))
    w = cal.world
    if w is not None and w.camera is not None:
        c = w.camera
        out.append((TABLE_CALIBRATION, TableCalibration(
            c.origin_row_px, c.origin_col_px, c.beta_px_per_cm, c.theta_deg, c.tx_cm, c.ty_cm,
            cal.rows_px, cal.cols_px, cal.block_top_cm, w.rms_cm,
        )))
    elif w is not None and w.homography is not None:
        out.append((TABLE_HOMOGRAPHY, TableHomography(tuple(w.homography), w.rms_cm, cal.block_top_cm)))
    return out


def calibration_from_messages(
    table: TableCalibration | None,
    homography: TableHomography | None,
    intrinsics: Any = None,
    frame_shape: tuple[int, int] | None = None,
) -> Calibration | None:
    """`calibration_messages`' inverse, for a replay: the calibration a recording used (None: none).

    The messages hold the model, not the points it was fitted to (no residuals).
    An older recording's lab model lacks the image size and the plane's height:
    the frame's size (`frame_shape`, else 480x640) and 0 cm stand in.

    >>> from vision.calibration.world import fit_lab_model
    >>> fit = fit_lab_model([(240, 320), (240, 460)], [(30, 0), (30, 10)], 480, 640)
    >>> cal = new_calibration(fit, 480, 640, 3.8)
    >>> back = calibration_from_messages(calibration_messages(cal)[0][1], None)
    >>> back.rows_px, back.block_top_cm, [round(v, 6) for v in back.image_to_world(240, 390)]
    (480, 3.8, [30.0, 5.0])
    >>> calibration_from_messages(None, None) is None
    True
    """
    rows, cols = frame_shape or (480, 640)
    intr = None if intrinsics is None else Intrinsics.from_message(intrinsics)
    world: WorldFit | None = None
    block_top_cm = 0.0
    if table is not None:
        rows, cols = (table.rows_px, table.cols_px) if table.rows_px and table.cols_px else (rows, cols)
        camera = CameraModel(rows, cols, table.o_row, table.o_col, table.beta_px_per_cm, table.theta_deg,
                             table.tx_cm, table.ty_cm)
        world = WorldFit("lab", camera, None, (), (), (), table.rms_cm, 0)
        block_top_cm = table.block_top_cm
    elif homography is not None:
        problem = homography_problem(homography.h)
        if problem:
            raise CalibrationError(f"the recorded homography: {problem}")
        world = WorldFit("homography", None, tuple(homography.h), (), (), (), homography.rms_cm, 0)
        block_top_cm = homography.block_top_cm
    if world is None and intr is None:
        return None
    if intr is not None and world is None:
        rows, cols = intr.rows_px, intr.cols_px
    return Calibration(int(rows), int(cols), float(block_top_cm), "", world, intr)
