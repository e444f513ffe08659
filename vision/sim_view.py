"""The simulated world as the overhead camera sees it: ground truth -> `Scene`.

The simulator (rhino.sim) knows where every block and the gripper are; this
module turns that truth into the `Scene` the synthetic camera draws, so the
camera shows the live world (a carried block moves with the gripper). The
camera's six parameters (appendix C.3) are chosen here from the table's
layout and are known exactly, so a calibration (lab 6.4.2) can be checked
against them.

The view is orthographic (a block's height does not change its size in the
image), blocks are drawn lowest first so the top of a stack is what shows,
and the gripper is drawn last: it is between the camera and the table.

The config's [camera] section can add what a real table has (`table_clutter`):
the arm's shadow (it follows the arm), a cable, a lamp's spot, glossy blocks
and JPEG frames; all are off by default.

Worked example, the default world of the simulator:

>>> from rhino.config import load_default_config
>>> from rhino.sim.world import World
>>> config = load_default_config()
>>> camera = table_camera(config.scene)
>>> camera.beta_px_per_cm, camera.theta_deg
(11.5, 2.0)
>>> scene = scene_from_truth(World.from_scene(config.scene).snapshot(), camera)
>>> [round(v) for v in scene.block_centroids_rc()[-1]]  # the tower's top block
[303, 150]
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

from rhino.config.sections import CameraConfig, SceneConfig
from vision.calibration.intrinsics import Intrinsics
from vision.camera_model import CameraModel, Lens
from vision.projection import Projection
from vision.scene import (
    LIGHT_PINK_BGR,
    PALE_YELLOW_BGR,
    ArmShadow,
    Bgr,
    Block,
    Cable,
    Gripper,
    Pegboard,
    Scene,
    Spotlight,
    arm_shadow,
)

# The simulator names colours; the camera needs BGR. Yellow and white are the
# light blocks that a grey threshold loses against the white board.
COLOUR_BGR: dict[str, Bgr] = {
    "red": (35, 30, 160),
    "green": (30, 90, 15),
    "blue": (120, 40, 15),
    "yellow": PALE_YELLOW_BGR,
    "orange": (30, 120, 235),
    "purple": (110, 35, 100),
    "pink": LIGHT_PINK_BGR,
    "black": (45, 45, 45),
    "white": (246, 246, 246),
}
UNKNOWN_BGR: Bgr = (128, 128, 128)

SIM_THETA_DEG = CameraConfig().theta_deg  # a small, known turn of the camera about the vertical
SIM_MARGIN_CM = 6.0  # camera: view this far beyond the blocks and bases, on every side
BOARD_MARGIN_CM = 3.5  # the pegboard reaches this far beyond them: the table shows around it


@dataclass(frozen=True)
class GripperTruth:
    """Where the gripper is, seen from above: tool point (world cm), roll, opening."""

    x_cm: float
    y_cm: float
    z_cm: float
    roll_deg: float
    opening_cm: float


def colour_bgr(name: str) -> Bgr:
    """The camera colour of a simulator colour name (grey for a name it does not know).

    >>> colour_bgr("red"), colour_bgr("Red") == colour_bgr("red"), colour_bgr("teal")
    ((35, 30, 160), True, (128, 128, 128))
    """
    return COLOUR_BGR.get(name.strip().lower(), UNKNOWN_BGR)


def table_camera(
    scene: SceneConfig,
    rows_px: int = 480,
    cols_px: int = 640,
    theta_deg: float = SIM_THETA_DEG,
    margin_cm: float = SIM_MARGIN_CM,
) -> CameraModel:
    """The overhead camera over the simulated table: every base and block in view.

    Centred on the middle of the tower bases and single blocks, with beta the
    largest half-integer (px per cm) that keeps them `margin_cm` inside the image.

    >>> cam = table_camera(SceneConfig())
    >>> cam.rows_px, cam.cols_px, cam.origin_row_px, cam.origin_col_px
    (480, 640, 240.0, 320.0)
    """
    points = list(scene.tower_bases_world_cm) + list(scene.single_blocks_world_cm)
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    span_x = max(xs) - min(xs) + 2 * margin_cm + scene.block_size_cm
    span_y = max(ys) - min(ys) + 2 * margin_cm + scene.block_size_cm
    beta = math.floor(2 * min(rows_px / span_x, cols_px / span_y)) / 2
    return CameraModel.looking_at(
        (max(xs) + min(xs)) / 2,
        (max(ys) + min(ys)) / 2,
        beta_px_per_cm=max(beta, 0.5),
        theta_deg=theta_deg,
        rows_px=rows_px,
        cols_px=cols_px,
    )


def table_board(scene: SceneConfig, margin_cm: float = BOARD_MARGIN_CM) -> Pegboard:
    """The pegboard under the simulated blocks: their bounding box and a margin.

    Smaller than the camera's view, so the (dark) table shows around it, as in
    the lab, and a region of interest has something to leave out.

    >>> b = table_board(SceneConfig()); (b.x_min_cm, b.x_max_cm, b.y_min_cm, b.y_max_cm)
    (22.6, 49.4, -13.4, 35.4)
    """
    points = list(scene.tower_bases_world_cm) + list(scene.single_blocks_world_cm)
    reach = margin_cm + scene.block_size_cm / 2
    return replace(
        Pegboard(),
        x_min_cm=round(min(p[0] for p in points) - reach, 6),
        x_max_cm=round(max(p[0] for p in points) + reach, 6),
        y_min_cm=round(min(p[1] for p in points) - reach, 6),
        y_max_cm=round(max(p[1] for p in points) + reach, 6),
    )


def table_lens(camera: CameraConfig) -> Lens:
    """The simulated camera's lens and tilt, from the [camera] section of the config.

    >>> table_lens(CameraConfig()).ideal
    True
    """
    k1, k2, p1, p2, k3 = map(float, camera.distortion)
    return Lens(
        height_cm=camera.height_cm,
        tilt_deg=camera.tilt_deg,
        tilt_axis_deg=camera.tilt_axis_deg,
        distortion=(k1, k2, p1, p2, k3),
    )


# The lamp of the simulated table stands over the image's top-left part.
SIM_SPOT_CENTER_FRAC = (0.3, 0.3)
CABLE_ACROSS_FRAC = 0.45  # the cable crosses the board this far down its x span
CABLE_BEYOND_CM = 4.0  # and runs this far past its edges, onto the table


def table_cable(board: Pegboard) -> Cable:
    """A cable across the simulated table: over both side edges of the board, gently bent.

    >>> table_cable(table_board(SceneConfig())).start_xy_cm
    (34.66, -17.4)
    """
    x = round(board.x_min_cm + CABLE_ACROSS_FRAC * (board.x_max_cm - board.x_min_cm), 6)
    mid_y = (board.y_min_cm + board.y_max_cm) / 2
    return Cable(
        (x, round(board.y_min_cm - CABLE_BEYOND_CM, 6)),
        (round(x - 1.0, 6), round(mid_y, 6)),
        (round(x + 1.0, 6), round(board.y_max_cm + CABLE_BEYOND_CM, 6)),
    )


def table_clutter(camera: CameraConfig, base: Scene) -> Scene:
    """`base` with what the [camera] section adds that does not move: the cable, the spot, JPEG.

    (The arm's shadow and the glare go with the blocks and the arm: `SimulatedView.scene`.)

    >>> plain = Scene(); table_clutter(CameraConfig(), plain) == plain
    True
    >>> table_clutter(CameraConfig(light_corner_gain=0.5, jpeg_quality=80), plain).jpeg_quality
    80
    """
    return replace(
        base,
        cables=(table_cable(base.board),) if camera.cable else base.cables,
        spotlight=(Spotlight(SIM_SPOT_CENTER_FRAC, camera.light_corner_gain)
                   if camera.light_corner_gain < 1.0 else base.spotlight),
        jpeg_quality=camera.jpeg_quality or base.jpeg_quality,
    )


def gripper_from_truth(truth, base_xy_cm: Sequence[float] = (0.0, 0.0)) -> GripperTruth:
    """The gripper part of a simulator GroundTruth.

    Seen from above, the fingers' axis points away from the base (theta1)
    and turns with the wrist's roll.
    """
    x, y, z = truth.tool_position_world_cm
    heading = math.degrees(math.atan2(y - base_xy_cm[1], x - base_xy_cm[0]))
    return GripperTruth(x, y, z, heading + truth.roll_deg, truth.gripper_opening_cm)


def scene_from_truth(
    blocks: Iterable,
    camera: CameraModel,
    gripper: GripperTruth | None = None,
    peg_diameter_cm: float = 1.2,
    base: Scene | None = None,
    glossy: bool = False,
    shadow: ArmShadow | None = None,
) -> Scene:
    """The Scene the camera sees: the truth's blocks (BlockState-like) and the gripper.

    `blocks` need `position_world_cm` (bottom face centre), `colour` and
    `size_cm`; `base` gives the board, lighting, noise and what does not move
    (default: Scene()); `glossy` gives every block glare, `shadow` is the arm's.

    >>> from types import SimpleNamespace as B
    >>> cam = CameraModel.looking_at(30.0, 0.0)
    >>> low, high = B(position_world_cm=(30, 0, 3.8), colour="red", size_cm=3.8), \\
    ...     B(position_world_cm=(30, 0, 0), colour="blue", size_cm=3.8)
    >>> [b.color_bgr for b in scene_from_truth([low, high], cam).blocks]  # lowest first
    [(120, 40, 15), (35, 30, 160)]
    """
    ordered = sorted(blocks, key=lambda b: b.position_world_cm[2])
    drawn = tuple(
        Block(
            float(b.position_world_cm[0]),
            float(b.position_world_cm[1]),
            colour_bgr(b.colour),
            size_cm=float(b.size_cm),
            peg_diameter_cm=peg_diameter_cm,
            glossy=glossy,
        )
        for b in ordered
    )
    grip = None
    if gripper is not None:
        grip = Gripper(gripper.x_cm, gripper.y_cm, roll_deg=gripper.roll_deg,
                       opening_cm=max(0.0, gripper.opening_cm))
    return replace(base or Scene(), camera=camera, blocks=drawn, gripper=grip, shadow=shadow)


class SimulatedView:
    """The live scene of a simulator: `scene()` reads its ground truth now.

    Pass `view.scene` to `SyntheticCamera` as the scene callable. `camera` is
    the lab model (appendix C.3) that calibration should find; `projection`
    the camera as it draws, with the lens and tilt of the config's [camera]
    section; `intrinsics` its true camera matrix and distortion. `theta_deg`
    (default: the config's) turns the camera about the vertical (the automatic
    calibration's tests turn it by 10-30 degrees).
    """

    def __init__(self, simulator, config, rows_px: int = 480, cols_px: int = 640,
                 theta_deg: float | None = None) -> None:
        self._simulator = simulator
        self._base_xy = tuple(config.base_origin_cm[:2])
        self._peg_cm = config.scene.peg_diameter_cm
        camera_config = getattr(config, "camera", CameraConfig())
        self.camera = simulated_camera(config, rows_px, cols_px, theta_deg)
        self.projection = Projection(self.camera, table_lens(camera_config))
        self.base = table_clutter(
            camera_config,
            Scene(camera=self.camera, board=table_board(config.scene), lens=self.projection.lens),
        )
        self._glossy = camera_config.glare
        self._arm_shadow = camera_config.arm_shadow

    @property
    def intrinsics(self) -> Intrinsics:
        """The true camera matrix and distortion of the simulated camera (what calibration should find)."""
        return self.projection.intrinsics()

    def scene(self) -> Scene:
        truth = self._simulator.ground_truth()
        shadow = arm_shadow(self._base_xy, truth.tool_position_world_cm) if self._arm_shadow else None
        return scene_from_truth(
            truth.blocks, self.camera, gripper_from_truth(truth, self._base_xy), self._peg_cm,
            self.base, glossy=self._glossy, shadow=shadow,
        )

    def board_roi_rc(self) -> tuple[int, int, int, int]:
        """The image rectangle inside the pegboard (rows, cols, inclusive)."""
        return board_roi_rc(self.base)


def simulated_camera(config, rows_px: int = 480, cols_px: int = 640, theta_deg: float | None = None) -> CameraModel:
    """The lab model (appendix C.3) of the simulator's camera for `config` (theta: the config's
    [camera] one unless given): what a world calibration on the simulator should find.

    >>> from rhino.config import load_default_config
    >>> simulated_camera(load_default_config()).theta_deg
    2.0
    """
    camera_config = getattr(config, "camera", CameraConfig())
    theta = camera_config.theta_deg if theta_deg is None else theta_deg
    return table_camera(config.scene, rows_px, cols_px, theta_deg=theta)


def board_roi_rc(scene: Scene) -> tuple[int, int, int, int]:
    """The largest image rectangle (r0, c0, r1, c1) inside the pegboard: "ignore what is off the table".

    The board is turned by theta in the image, so the rectangle is bounded by
    the inner of each pair of corners (exact enough for the small tilt of a
    camera over a table), one pixel in.

    >>> board_roi_rc(Scene(camera=CameraModel.looking_at(30.0, 0.0)))  # the board fills the view
    (0, 0, 479, 639)
    >>> board_roi_rc(Scene(camera=table_camera(SceneConfig()), board=table_board(SceneConfig())))
    (97, 46, 383, 594)
    """
    cam, board = scene.camera, scene.board
    view = Projection(cam, scene.lens)
    corners = [
        view.world_to_image(x, y)
        for x in (board.x_min_cm, board.x_max_cm)
        for y in (board.y_min_cm, board.y_max_cm)
    ]
    rows = sorted(float(r) for r, _ in corners)
    cols = sorted(float(c) for _, c in corners)
    r0 = max(0, math.ceil(rows[1]) + 1)
    c0 = max(0, math.ceil(cols[1]) + 1)
    r1 = min(cam.rows_px - 1, math.floor(rows[2]) - 1)
    c1 = min(cam.cols_px - 1, math.floor(cols[2]) - 1)
    return (r0, c0, r1, c1)
