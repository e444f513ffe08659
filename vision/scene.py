"""A description of what the camera over the table sees, for the synthetic camera.

Frozen dataclasses, filled by hand (see `default_scene`) or, later, from the
simulated Rhino's world. World coordinates are the robot's world frame in cm
(z up, the table at z = 0); the camera looks straight down, unless a `Lens`
tilts it or bends its rays (vision.projection draws through it).

The camera follows appendix C.3 of the manual:

    r = beta * x_c + O_r        [x_c]   [cos th  -sin th] [x_w]   [T_x]
    c = beta * y_c + O_c        [y_c] = [sin th   cos th] [y_w] + [T_y]

so rows grow with x_c and columns with y_c. Knowing these six numbers is what
lets calibration (lab 6.4.2) be checked against the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

Bgr = tuple[int, int, int]


@dataclass(frozen=True)
class CameraModel:
    """The six parameters of appendix C.3 plus the image size.

    >>> cam = CameraModel.looking_at(30.0, 0.0, theta_deg=0.0)
    >>> cam.world_to_image(30.0, 0.0), cam.world_to_image(31.0, 0.0)
    ((240.0, 320.0), (254.0, 320.0))
    >>> [round(v, 9) for v in cam.image_to_world(254.0, 320.0)]
    [31.0, 0.0]
    """

    rows_px: int = 480
    cols_px: int = 640
    origin_row_px: float = 240.0  # O_r, the principal point
    origin_col_px: float = 320.0  # O_c
    beta_px_per_cm: float = 14.0
    theta_deg: float = 0.0
    tx_cm: float = 0.0  # origin of the world frame in the camera frame
    ty_cm: float = 0.0

    @classmethod
    def looking_at(
        cls,
        x_cm: float,
        y_cm: float,
        beta_px_per_cm: float = 14.0,
        theta_deg: float = 0.0,
        rows_px: int = 480,
        cols_px: int = 640,
    ) -> CameraModel:
        """A camera whose image centre (O_r, O_c) = (rows/2, cols/2) sees world point (x, y)."""
        th = math.radians(theta_deg)
        # The point maps to (x_c, y_c) = (0, 0): T = -Rz(theta) [x, y].
        tx = -(math.cos(th) * x_cm - math.sin(th) * y_cm)
        ty = -(math.sin(th) * x_cm + math.cos(th) * y_cm)
        return cls(rows_px, cols_px, rows_px / 2, cols_px / 2, beta_px_per_cm, theta_deg, tx, ty)

    def world_to_image(self, x_cm, y_cm):
        """(row, col) in pixels of world point(s) (x_w, y_w) on the table (floats or arrays)."""
        th = math.radians(self.theta_deg)
        xc = math.cos(th) * x_cm - math.sin(th) * y_cm + self.tx_cm
        yc = math.sin(th) * x_cm + math.cos(th) * y_cm + self.ty_cm
        return (
            self.beta_px_per_cm * xc + self.origin_row_px,
            self.beta_px_per_cm * yc + self.origin_col_px,
        )

    def image_to_world(self, row, col):
        """World (x_w, y_w) in cm of pixel(s) (row, col): the inverse of world_to_image."""
        th = math.radians(self.theta_deg)
        xc = (row - self.origin_row_px) / self.beta_px_per_cm - self.tx_cm
        yc = (col - self.origin_col_px) / self.beta_px_per_cm - self.ty_cm
        return (math.cos(th) * xc + math.sin(th) * yc, -math.sin(th) * xc + math.cos(th) * yc)

    def resized(self, rows_px: int, cols_px: int) -> CameraModel:
        """The same view of the table at another resolution (beta and O scale with the width).

        >>> CameraModel().resized(960, 1280).beta_px_per_cm
        28.0
        """
        scale = cols_px / self.cols_px
        return replace(
            self,
            rows_px=rows_px,
            cols_px=cols_px,
            origin_row_px=self.origin_row_px * rows_px / self.rows_px,
            origin_col_px=self.origin_col_px * scale,
            beta_px_per_cm=self.beta_px_per_cm * scale,
        )


@dataclass(frozen=True)
class Lens:
    """The real camera behind the lab model: how far it is, how it is tilted, its lens distortion.

    The camera looks at the point of the block-top plane that the lab model
    puts at the principal point (O_r, O_c), from `height_cm` away (its height
    when it looks straight down), its optical axis tilted `tilt_deg` from the
    vertical about an axis in the plane at `tilt_axis_deg` from the image's row
    axis (x_c). Its focal length is beta * height_cm, so at the image centre
    it sees the table at the lab model's scale. `distortion` is OpenCV's
    k1, k2, p1, p2, k3. The default is the ideal camera of appendix C.3.

    >>> Lens().ideal, Lens(tilt_deg=10.0).ideal
    (True, False)
    """

    height_cm: float = 100.0
    tilt_deg: float = 0.0
    tilt_axis_deg: float = 0.0
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def ideal(self) -> bool:
        """Straight down and undistorted: exactly the lab model (appendix C.3)."""
        return self.tilt_deg == 0 and not any(self.distortion)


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
        from vision.projection import Projection  # projection builds on this module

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
