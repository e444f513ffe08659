"""A description of what the camera over the table sees, for the synthetic camera.

Frozen dataclasses, filled by hand (see `default_scene`) or, later, from the
simulated Rhino's world. World coordinates are the robot's world frame in cm
(z up, the table at z = 0). The camera that sees the scene is
vision.camera_model's: the lab model of appendix C.3 and the `Lens` that may
tilt it or bend its rays (vision.projection draws through both).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from vision.camera_model import CameraModel, Lens
from vision.projection import Projection

Bgr = tuple[int, int, int]


@dataclass(frozen=True)
class Block:
    """A square block seen from above, centred at (x, y), with its wooden peg in the middle."""

    x_cm: float
    y_cm: float
    color_bgr: Bgr
    size_cm: float = 3.2
    yaw_deg: float = 0.0
    peg: bool = True
    peg_diameter_cm: float = 0.95
    glossy: bool = False  # a near-white streak of glare across its top (vision.clutter)


@dataclass(frozen=True)
class Gripper:
    """The gripper seen from above when it is over the table: a dark body and two fingers."""

    x_cm: float
    y_cm: float
    roll_deg: float = 0.0
    opening_cm: float = 3.5
    body_cm: tuple[float, float] = (2.5, 6.0)  # across, along the fingers' axis
    color_bgr: Bgr = (70, 70, 75)


@dataclass(frozen=True)
class Pegboard:
    """The white pegboard: a grid of dark holes, one at (hole_x0, hole_y0)."""

    x_min_cm: float = 5.0
    x_max_cm: float = 55.0
    y_min_cm: float = -35.0
    y_max_cm: float = 35.0
    pitch_cm: float = 2.54
    hole_diameter_cm: float = 0.64
    hole_x0_cm: float = 5.0 + 1.27
    hole_y0_cm: float = 1.27
    color_bgr: Bgr = (236, 238, 240)
    hole_color_bgr: Bgr = (45, 42, 40)

    def hole_cm(self, i: int, j: int) -> tuple[float, float]:
        """World (x, y) of hole (i, j) of the grid, counted from hole (hole_x0, hole_y0).

        >>> Pegboard().hole_cm(2, -1)
        (11.35, -1.27)
        """
        return (
            round(self.hole_x0_cm + i * self.pitch_cm, 6),
            round(self.hole_y0_cm + j * self.pitch_cm, 6),
        )


@dataclass(frozen=True)
class ArmShadow:
    """The arm's shadow on the table: a soft dark band from the base toward the gripper.

    The arm runs from `from_xy_cm` (its base) to `to_xy_cm` (the tool point),
    seen from above; the light throws its shadow `offset_xy_cm` sideways. The
    band is `width_cm` wide; inside it the light is multiplied by `gain` (the
    table's colour, darker), across a soft edge `soft_cm` wide.

    >>> s = arm_shadow((0.0, 0.0), (30.0, 5.0, 10.0)); s.to_xy_cm, s.offset_xy_cm
    ((30.0, 5.0), (-1.5, 2.0))
    """

    from_xy_cm: tuple[float, float]
    to_xy_cm: tuple[float, float]
    offset_xy_cm: tuple[float, float] = (0.0, 0.0)
    width_cm: float = 5.0
    gain: float = 0.55
    soft_cm: float = 1.0


# Where the lamp throws shadows: this far sideways (x, y) per cm of height above the table.
SHADOW_SLOPE_XY: tuple[float, float] = (-0.15, 0.2)


def arm_shadow(base_xy_cm, tool_xyz_cm, slope_xy: tuple[float, float] = SHADOW_SLOPE_XY) -> ArmShadow:
    """The shadow of an arm from its base to the tool point: thrown farther the higher the tool is."""
    height_cm = max(0.0, float(tool_xyz_cm[2]))
    return ArmShadow(
        (float(base_xy_cm[0]), float(base_xy_cm[1])),
        (float(tool_xyz_cm[0]), float(tool_xyz_cm[1])),
        (round(slope_xy[0] * height_cm, 6), round(slope_xy[1] * height_cm, 6)),
    )


@dataclass(frozen=True)
class Cable:
    """A cable lying on the table: a dark band `width_cm` wide along a smooth curve.

    The curve is the quadratic Bezier through `start_xy_cm` and `end_xy_cm`
    pulled toward `bend_xy_cm` (world cm).
    """

    start_xy_cm: tuple[float, float]
    bend_xy_cm: tuple[float, float]
    end_xy_cm: tuple[float, float]
    width_cm: float = 0.6
    color_bgr: Bgr = (38, 36, 34)


@dataclass(frozen=True)
class Spotlight:
    """Uneven light: a lamp's spot, brightest at `center_frac` (row, col as fractions of the image).

    The light falls off with the square of the distance from there, down to
    `corner_gain` at the farthest corner of the image.
    """

    center_frac: tuple[float, float] = (0.3, 0.3)
    corner_gain: float = 0.5


TABLE_BGR: Bgr = (80, 100, 125)
PEG_BGR: Bgr = (120, 170, 205)


@dataclass(frozen=True)
class Scene:
    """Everything the synthetic camera draws.

    `light_falloff` dims the image linearly from the top-left corner (1.0)
    to the bottom-right (1 - falloff); `noise_sigma` is the sensor's Gaussian
    noise in grey levels.

    What real tables have, each off by default (vision.clutter draws them):
    `spotlight` (uneven light, over the gradient), `cables` on the table,
    `shadow` (the arm's), glossy blocks (`Block.glossy`), and `jpeg_quality`
    (each frame re-encoded as a JPEG of that quality, 1-100). None of them
    moves a block's pixels, only their colour: block_centroids_rc() stays
    the truth.
    """

    camera: CameraModel = CameraModel()
    board: Pegboard = Pegboard()
    blocks: tuple[Block, ...] = ()
    gripper: Gripper | None = None
    table_bgr: Bgr = TABLE_BGR
    light_falloff: float = 0.12
    noise_sigma: float = 2.0
    lens: Lens = Lens()
    spotlight: Spotlight | None = None
    cables: tuple[Cable, ...] = ()
    shadow: ArmShadow | None = None
    jpeg_quality: int | None = None

    def block_centroids_rc(self) -> list[tuple[float, float]]:
        """Where each block's centre (its peg) lands in the image: the centroid to expect.

        (Through a tilted or distorted lens that is where the peg is seen, near the centroid.)
        """
        view = Projection(self.camera, self.lens)
        return [(float(x), float(y)) for x, y in (view.world_to_image(b.x_cm, b.y_cm) for b in self.blocks)]


# Light-coloured blocks: their grey value is within a few levels of the board's.
PALE_YELLOW_BGR: Bgr = (150, 235, 250)
LIGHT_PINK_BGR: Bgr = (215, 200, 250)


def default_scene(rows_px: int = 480, cols_px: int = 640) -> Scene:
    """Six blocks on the pegboard, two of them light-coloured, seen at 640x480 by default.

    Each block's peg stands in a hole of the board, as in the lab, so the
    neighbouring holes stay clear of the block's edges.

    >>> s = default_scene(); len(s.blocks), s.camera.rows_px, s.gripper is None
    (6, 480, True)
    """
    camera = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=3.0)
    if (rows_px, cols_px) != (camera.rows_px, camera.cols_px):
        camera = camera.resized(rows_px, cols_px)
    hole = Pegboard().hole_cm
    blocks = (
        Block(*hole(7, -4), (120, 40, 15)),  # dark blue
        Block(*hole(11, 3), (35, 30, 160)),  # red
        Block(*hole(13, -2), (30, 90, 15), yaw_deg=20.0),  # green, turned
        Block(*hole(5, 4), (45, 45, 45)),  # black
        Block(*hole(8, 6), PALE_YELLOW_BGR),
        Block(*hole(12, -7), LIGHT_PINK_BGR),
    )
    return Scene(camera=camera, blocks=blocks)


def cluttered_scene(rows_px: int = 480, cols_px: int = 640, jpeg_quality: int | None = None) -> Scene:
    """default_scene's blocks on a real table: the arm's shadow, a cable, uneven light, glare.

    The arm reaches in from its base beyond the image's top-left corner; its
    shadow crosses the board and ends over the dark blue block (for the lab's
    global Otsu the two are one dark object, bigger than any block). A cable
    comes in over the image's bottom edge and runs below the blocks; a lamp's
    spot near the top-right corner leaves the bottom-left one at about half
    the light; the red and the green block are glossy (their glare cuts each
    in two for a grey threshold). The blocks stand where default_scene puts
    them, so its truth holds.

    >>> s = cluttered_scene(); s.block_centroids_rc() == default_scene().block_centroids_rc()
    True
    >>> [b.glossy for b in s.blocks].count(True), len(s.cables), s.shadow is not None
    (2, 1, True)
    """
    scene = default_scene(rows_px, cols_px)
    glossy = {1, 2}  # red, green
    blocks = tuple(replace(b, glossy=i in glossy) for i, b in enumerate(scene.blocks))
    blue = scene.blocks[0]
    # The arm comes from a base at (0, -30) over the blue block; its shadow lands on it.
    shadow = arm_shadow((0.0, -30.0), (blue.x_cm + 4.0, blue.y_cm - 3.0, 10.0))
    cable = Cable((47.0, -22.0), (40.0, -4.0), (47.0, 16.0))
    return replace(
        scene,
        blocks=blocks,
        spotlight=Spotlight((0.2, 0.85), 0.55),
        cables=(cable,),
        shadow=shadow,
        jpeg_quality=jpeg_quality,
    )
