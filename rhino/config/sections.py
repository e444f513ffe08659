"""The optional config sections: [controller], [sim], [scene] and [camera].

Each has defaults, so an older robot file without them still loads; a value
that is there but wrong is an error naming the file and key, like the rest of
`rhino.config`.

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> cfg.controller.mark4_count_scale, cfg.controller.chunk_max_counts
(4, 95)
>>> cfg.controller.line("mark3").describe(), cfg.controller.line("mark4").describe()
('9600 baud 7E2', '9600 baud 7E2 with RTS/CTS')
>>> cfg.scene.block_size_cm, len(cfg.scene.tower_bases_world_cm)
(3.8, 3)
>>> cfg.camera.tilt_deg, cfg.camera.distortion
(0.0, (0.0, 0.0, 0.0, 0.0, 0.0))
>>> cfg.camera.arm_shadow, cfg.camera.cable, cfg.camera.light_corner_gain, cfg.camera.jpeg_quality
(False, False, 1.0, 0)
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.config.line_settings import MARK3_LINE, MARK4_LINE, LineSettings, parse_line_settings
from rhino.config.reader import TomlReader
from rhino.numbers import COUNTS, LENGTH_CM, MAX_BLOCKS, POSITIVE_LENGTH_CM, Range

# The controllers rhino-lab speaks to (rhino.controller has a driver for each).
PROTOCOLS = ("mark3", "mark4")


@dataclass(frozen=True)
class ControllerConfig:
    """What the drivers need beyond the motors.

    Counts at the `Controller` API are config counts (the units of
    `counts_per_deg`, Mark III counts); the Mark IV reads `mark4_count_scale`
    times as many on the wire.
    """

    mark4_count_scale: int = 4
    chunk_max_counts: int = 95
    reply_timeout_s: float = 0.5
    query_retries: int = 3
    # No progress for this much time on the line (characters x character time) is a stall.
    stall_line_s: float = 0.25
    # Limit switches must read the same this many times in a row before the host believes them.
    switch_confirm_reads: int = 2
    # Hard home gives up on a motor after this many counts of search.
    home_search_counts: int = 3000
    # Each controller's serial line ([controller.mark3] / [controller.mark4]; rhino.config.line_settings).
    mark3_line: LineSettings = MARK3_LINE
    mark4_line: LineSettings = MARK4_LINE

    def line(self, protocol: str) -> LineSettings:
        """The serial settings of `protocol` ("mark3" or "mark4")."""
        return self.mark4_line if protocol == "mark4" else self.mark3_line


@dataclass(frozen=True)
class SimConfig:
    """The simulated Rhino's physics beyond the motors' speeds."""

    # A blocked joint's motor keeps turning (its clutch slips) this far before it stalls.
    slip_counts: float = 40.0
    # A limit switch reads closed within this many counts of the true hard home.
    switch_halfwidth_counts: float = 5.0
    gripper_max_opening_cm: float = 5.0
    # Motion is integrated in steps of at most this much time.
    step_s: float = 0.004


@dataclass(frozen=True)
class SceneConfig:
    """The default world: a Hanoi tower at base 1, a few single blocks (world cm)."""

    block_size_cm: float = 3.8
    peg_diameter_cm: float = 1.2
    peg_height_cm: float = 2.0
    tower_bases_world_cm: tuple[tuple[float, float], ...] = ((41.0, -4.0), (44.0, 11.0), (41.0, 26.0))
    tower_start_base: int = 1
    # How many blocks the tower has (lab 2: three).
    tower_block_count: int = 3
    single_blocks_world_cm: tuple[tuple[float, float], ...] = ((30.0, -8.0), (28.0, 30.0))
    # A tower block set down farther than this from every base is off the bases.
    base_tolerance_cm: float = 1.5
    tower_colours: tuple[str, ...] = ("red", "green", "blue")
    single_colours: tuple[str, ...] = ("yellow", "orange", "purple", "white")


@dataclass(frozen=True)
class CameraConfig:
    """The simulated overhead camera beyond its lab model (vision.camera_model.Lens draws it).

    By default it looks straight down through an ideal lens, as appendix C.3
    assumes. `theta_deg` turns it about the vertical (the lab model's theta);
    `tilt_deg` tilts its optical axis from the vertical about an axis in the
    table at `tilt_axis_deg` from the image's row axis, turning about the point
    it looks at; `height_cm` is its distance from that point (its height above
    the block tops when straight); `distortion` is OpenCV's k1, k2, p1, p2, k3.

    What a real table adds, each off by default (vision.clutter draws them):
    `arm_shadow` (the arm's shadow, following it), `cable` (one across the
    table), `light_corner_gain` (a lamp's spot leaving the darkest corner at
    this fraction of the light; 1.0 is even light), `glare` (every block
    glossy) and `jpeg_quality` (each frame re-encoded as a JPEG, 1-100; 0 is
    off).
    """

    height_cm: float = 100.0
    theta_deg: float = 2.0
    tilt_deg: float = 0.0
    tilt_axis_deg: float = 0.0
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    arm_shadow: bool = False
    cable: bool = False
    light_corner_gain: float = 1.0
    glare: bool = False
    jpeg_quality: int = 0


# Upper bounds: a reply timeout of 1e9 s would be a hang, a tower of 1000 blocks
# 2**1000 moves. Lengths and counts use the ranges every reader shares.
_SECONDS = Range(0.0, 60.0, "s", "a time", low_open=True)
_STEP_S = Range(0.0, 1.0, "s", "a time step", low_open=True)
_POSITIVE_COUNTS = Range(0.0, COUNTS.high, "counts", "a count", low_open=True)
_FEW = 100  # retries, confirming reads, the Mark IV's count scale
# A camera over a lab table: 10 cm to 10 m away, tilted less than 60 degrees (more sees the
# horizon), turned at most half a turn; distortion coefficients of real lenses are well within 5.
_CAMERA_HEIGHT_CM = Range(10.0, LENGTH_CM.high, "cm", "a height")
_TILT_DEG = Range(-60.0, 60.0, "deg", "a tilt")
_TURN_DEG = Range(-180.0, 180.0, "deg", "an angle")
_DISTORTION = Range(-5.0, 5.0, "", "a distortion coefficient")
# Below a fifth of the light a corner is black to any camera; JPEG quality is OpenCV's 0-100 (0: off).
_CORNER_GAIN = Range(0.2, 1.0, "", "a fraction of the light")
_JPEG_QUALITY = 100


def _positive(r: TomlReader, table: dict, key: str, path: str, default: float, bounds: Range) -> float:
    if key not in table:
        return default
    return r.number(table, key, path, bounds)


def _positive_int(r: TomlReader, table: dict, key: str, path: str, default: int, high: int = _FEW) -> int:
    if key not in table:
        return default
    return r.integer(table, key, path, Range(1, high))


def _flag(r: TomlReader, table: dict, key: str, path: str, default: bool) -> bool:
    if key not in table:
        return default
    if not isinstance(table[key], bool):
        raise r.fail(path, "true or false", table[key])
    return table[key]


def _table(r: TomlReader, data: dict, key: str, allowed: tuple[str, ...]) -> dict:
    value = data.get(key, {})
    r.only(value, key, allowed)
    return value


def _points(r: TomlReader, table: dict, key: str, path: str, default, count: int | None):
    if key not in table:
        return default
    raw = table[key]
    expected = "a list of [x, y] pairs of numbers (world cm)"
    if count is not None:
        expected = f"a list of {count} [x, y] pairs of numbers (world cm)"
    ok = isinstance(raw, list) and (count is None or len(raw) == count)
    ok = ok and all(isinstance(p, list) and len(p) == 2 for p in raw)
    if not ok:
        raise r.fail(path, expected, raw)
    return tuple(
        (r.number(dict(enumerate(p)), 0, f"{path}[{i}][0]", LENGTH_CM),
         r.number(dict(enumerate(p)), 1, f"{path}[{i}][1]", LENGTH_CM))
        for i, p in enumerate(raw)
    )


def parse_controller(r: TomlReader, data: dict) -> ControllerConfig:
    d = ControllerConfig()
    keys = tuple(k for k in d.__dataclass_fields__ if not k.endswith("_line"))
    t = _table(r, data, "controller", (*keys, *PROTOCOLS))
    return ControllerConfig(
        mark4_count_scale=_positive_int(r, t, "mark4_count_scale", "controller.mark4_count_scale", d.mark4_count_scale),
        chunk_max_counts=_positive_int(
            r, t, "chunk_max_counts", "controller.chunk_max_counts", d.chunk_max_counts, int(COUNTS.high)
        ),
        reply_timeout_s=_positive(r, t, "reply_timeout_s", "controller.reply_timeout_s", d.reply_timeout_s, _SECONDS),
        query_retries=_positive_int(r, t, "query_retries", "controller.query_retries", d.query_retries),
        stall_line_s=_positive(r, t, "stall_line_s", "controller.stall_line_s", d.stall_line_s, _SECONDS),
        switch_confirm_reads=_positive_int(
            r, t, "switch_confirm_reads", "controller.switch_confirm_reads", d.switch_confirm_reads
        ),
        home_search_counts=_positive_int(
            r, t, "home_search_counts", "controller.home_search_counts", d.home_search_counts, int(COUNTS.high)
        ),
        mark3_line=parse_line_settings(r, t, "mark3", d.mark3_line),
        mark4_line=parse_line_settings(r, t, "mark4", d.mark4_line),
    )


def parse_sim(r: TomlReader, data: dict) -> SimConfig:
    d = SimConfig()
    t = _table(r, data, "sim", tuple(d.__dataclass_fields__))
    return SimConfig(
        slip_counts=_positive(r, t, "slip_counts", "sim.slip_counts", d.slip_counts, _POSITIVE_COUNTS),
        switch_halfwidth_counts=_positive(
            r, t, "switch_halfwidth_counts", "sim.switch_halfwidth_counts", d.switch_halfwidth_counts,
            _POSITIVE_COUNTS,
        ),
        gripper_max_opening_cm=_positive(
            r, t, "gripper_max_opening_cm", "sim.gripper_max_opening_cm", d.gripper_max_opening_cm,
            POSITIVE_LENGTH_CM,
        ),
        step_s=_positive(r, t, "step_s", "sim.step_s", d.step_s, _STEP_S),
    )


def parse_scene(r: TomlReader, data: dict) -> SceneConfig:
    d = SceneConfig()
    t = _table(r, data, "scene", tuple(k for k in d.__dataclass_fields__ if not k.endswith("colours")))
    start = d.tower_start_base
    if "tower_start_base" in t:
        start = r.integer(t, "tower_start_base", "scene.tower_start_base")
        if start not in (1, 2, 3):
            raise r.fail("scene.tower_start_base", "1, 2 or 3", t["tower_start_base"])
    scene = SceneConfig(
        block_size_cm=_positive(r, t, "block_size_cm", "scene.block_size_cm", d.block_size_cm, POSITIVE_LENGTH_CM),
        peg_diameter_cm=_positive(r, t, "peg_diameter_cm", "scene.peg_diameter_cm", d.peg_diameter_cm, POSITIVE_LENGTH_CM),
        peg_height_cm=_positive(r, t, "peg_height_cm", "scene.peg_height_cm", d.peg_height_cm, POSITIVE_LENGTH_CM),
        tower_bases_world_cm=_points(
            r, t, "tower_bases_world_cm", "scene.tower_bases_world_cm", d.tower_bases_world_cm, 3
        ),
        tower_start_base=start,
        tower_block_count=_positive_int(
            r, t, "tower_block_count", "scene.tower_block_count", d.tower_block_count, MAX_BLOCKS
        ),
        single_blocks_world_cm=_points(
            r, t, "single_blocks_world_cm", "scene.single_blocks_world_cm", d.single_blocks_world_cm, None
        ),
        base_tolerance_cm=_positive(r, t, "base_tolerance_cm", "scene.base_tolerance_cm", d.base_tolerance_cm,
                                    POSITIVE_LENGTH_CM),
    )
    if scene.peg_diameter_cm >= scene.block_size_cm:
        raise r.fail("scene.peg_diameter_cm", "a number smaller than scene.block_size_cm", scene.peg_diameter_cm)
    return scene


def parse_camera(r: TomlReader, data: dict) -> CameraConfig:
    d = CameraConfig()
    t = _table(r, data, "camera", tuple(d.__dataclass_fields__))
    distortion = d.distortion
    if "distortion" in t:
        k1, k2, p1, p2, k3 = r.numbers(t, "distortion", "camera.distortion", 5, _DISTORTION)
        distortion = (k1, k2, p1, p2, k3)
    return CameraConfig(
        height_cm=_positive(r, t, "height_cm", "camera.height_cm", d.height_cm, _CAMERA_HEIGHT_CM),
        theta_deg=_positive(r, t, "theta_deg", "camera.theta_deg", d.theta_deg, _TURN_DEG),
        tilt_deg=_positive(r, t, "tilt_deg", "camera.tilt_deg", d.tilt_deg, _TILT_DEG),
        tilt_axis_deg=_positive(r, t, "tilt_axis_deg", "camera.tilt_axis_deg", d.tilt_axis_deg, _TURN_DEG),
        distortion=distortion,
        arm_shadow=_flag(r, t, "arm_shadow", "camera.arm_shadow", d.arm_shadow),
        cable=_flag(r, t, "cable", "camera.cable", d.cable),
        light_corner_gain=_positive(
            r, t, "light_corner_gain", "camera.light_corner_gain", d.light_corner_gain, _CORNER_GAIN
        ),
        glare=_flag(r, t, "glare", "camera.glare", d.glare),
        jpeg_quality=(
            r.integer(t, "jpeg_quality", "camera.jpeg_quality", Range(0, _JPEG_QUALITY))
            if "jpeg_quality" in t else d.jpeg_quality
        ),
    )
