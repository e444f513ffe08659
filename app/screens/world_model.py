"""The world wizard's plain parts: its steps, the blocks chosen, the correspondences and their fits.

No widgets here: the screen (`world_wizard.py`) shows what these compute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vision.calibration.errors import CalibrationError
from vision.calibration.lab_steps import origin_step
from vision.calibration.world import (
    HOMOGRAPHY_MIN_POINTS,
    WorldFit,
    compare_models,
    fit_homography,
    fit_lab_model,
)

STEPS: tuple[tuple[str, str], ...] = (
    ("model", "the model"),
    ("beta", "beta"),
    ("theta", "theta"),
    ("translation", "T_x, T_y"),
    ("inverse", "x_w(r, c), y_w(r, c)"),
    ("fit", "beyond the lab: least squares, homography, the robot as the ruler"),
)
PAIR_STEPS = ("beta", "theta", "translation")


@dataclass(frozen=True)
class Pick:
    """A block chosen in the held frame: its label there and its centroid (row, col)."""

    label: int
    row: float
    col: float

    def describe(self) -> str:
        return f"#{self.label} (r {self.row:.1f}, c {self.col:.1f})"


@dataclass(frozen=True)
class Point:
    """One correspondence: a block's centroid and its world point, and where the point came from."""

    label: int
    row: float
    col: float
    x_cm: float
    y_cm: float
    source: str  # "typed", "robot" or "auto"


@dataclass
class Fits:
    """What the correspondences give: each model or the reason it could not be fitted."""

    lab: WorldFit | None = None
    lab_problem: str = ""
    homography: WorldFit | None = None
    homography_problem: str = ""
    verdict: str = ""
    chosen: list[str] = field(default_factory=list)


def block_under(pick: Pick, blocks, camera, size_cm: float) -> tuple[float, float] | None:
    """The world (x, y) cm of the simulator's block the pick shows: the nearest one where the
    true camera puts it, within a block's size in the image (None: no block there).

    >>> from vision.camera_model import CameraModel
    >>> from rhino.sim.world import BlockState
    >>> cam = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=10.0)
    >>> r, c = cam.world_to_image(30.0, 8.0)
    >>> blocks = [BlockState("a", (30.0, 8.0, 0.0), "red", False, None, 3.8, False)]
    >>> block_under(Pick(1, r + 3, c), blocks, cam, 3.8)
    (30.0, 8.0)
    >>> block_under(Pick(1, r + 90, c), blocks, cam, 3.8) is None
    True
    """
    best, best_px = None, camera.beta_px_per_cm * size_cm
    for block in blocks:
        x, y = block.position_world_cm[:2]
        r, c = camera.world_to_image(x, y)
        d = math.hypot(r - pick.row, c - pick.col)
        if d <= best_px:
            best, best_px = (float(x), float(y)), d
    return best


def fit_points(points: list[Point], rows_px: int, cols_px: int) -> Fits:
    """Both models fitted to the points (each refusal kept as its reason)."""
    pixels = [(p.row, p.col) for p in points]
    world = [(p.x_cm, p.y_cm) for p in points]
    fits = Fits()
    try:
        fits.lab = fit_lab_model(pixels, world, rows_px, cols_px)
    except CalibrationError as exc:
        fits.lab_problem = str(exc)
    if len(points) < HOMOGRAPHY_MIN_POINTS:
        fits.homography_problem = (f"the homography needs at least {HOMOGRAPHY_MIN_POINTS} points; "
                                   f"{len(points)} given")
    else:
        try:
            fits.homography = fit_homography(pixels, world)
        except CalibrationError as exc:
            fits.homography_problem = str(exc)
    if fits.lab is not None and fits.homography is not None:
        fits.verdict = compare_models(pixels, world, rows_px, cols_px).verdict
    return fits


def model_text(rows_px: int, cols_px: int, block_top_cm: float) -> str:
    """Step 1: the model as appendix C.3 writes it, and the principal point from the image size."""
    return (
        "[b]The lab's camera model[/] (appendix C.3)\n\n"
        "  intrinsic:  r = β x_c + O_r        c = β y_c + O_c\n"
        "  extrinsic:  [x_c, y_c] = Rz(θ) [x_w, y_w] + [T_x, T_y]\n"
        "              Rz(θ) = [[cos θ, -sin θ], [sin θ, cos θ]]\n\n"
        "Rows grow with x_c, columns with y_c; z_c points up, out of the table (figure 6.1).\n"
        "The camera looks straight down (assumption 1), pixels are square (assumption 3).\n\n"
        f"[b]The plane mapped is the blocks' top[/], {block_top_cm:g} cm above the table: the blocks all have\n"
        "the same height (assumption 2), so one β holds for every block. Calibrate with blocks,\n"
        "and the map gives the world point of a block's top (its peg), not of the bare table.\n\n"
        "Six unknowns: O_r, O_c, β, θ, T_x, T_y. The principal point is the image centre:\n"
        f"  {origin_step(rows_px, cols_px).equation}\n\n"
        "The next steps find β, θ and T as the lab does (pagedown)."
    )


def fit_text(fits: Fits, n: int) -> str:
    """Step 6's summary: each model's numbers and RMS (or why it could not be fitted), the verdict."""
    if n == 0:
        return "no points yet: the lab model needs 2, the homography 4"
    lines = []
    if fits.lab is not None:
        cam = fits.lab.camera
        lines.append(f"[b]lab model[/] (least squares, {n} points): β {cam.beta_px_per_cm:.3f} px/cm, "
                     f"θ {cam.theta_deg:.3f}°, T ({cam.tx_cm:.3f}, {cam.ty_cm:.3f}) cm")
        lines.append(f"  RMS {fits.lab.rms_cm:.3f} cm, worst point {fits.lab.worst_index + 1} "
                     f"({fits.lab.residuals_cm[fits.lab.worst_index]:.3f} cm)")
        worst = fits.lab.worst_point()
        if worst is not None and worst.stands_out:
            lines.append(f"  [red]point {worst.index + 1} stands out[/]: {worst.off_others_cm:.2f} cm off the fit of "
                         f"the others (they agree to {worst.others_rms_cm:.3f} cm): check its coordinates")
    else:
        lines.append(f"[red]lab model: {fits.lab_problem}[/]")
    if fits.homography is not None:
        lines.append(f"[b]homography[/]: RMS {fits.homography.rms_cm:.3f} cm, worst point "
                     f"{fits.homography.worst_index + 1}")
    else:
        lines.append(f"[red]homography: {fits.homography_problem}[/]" if n >= HOMOGRAPHY_MIN_POINTS
                     else f"homography: {fits.homography_problem}")
    if fits.verdict:
        lines.append(f"[b]verdict:[/] {fits.verdict}")
    return "\n".join(lines)

