"""The lab's own calibration procedure (lab 6.4.2 steps 2-6), each step with its numbers put in.

Each step returns a `LabStep`: its values and the equation as a student writes
it in the report, with the measured numbers substituted. The conventions are
appendix C.3's: rows grow with x_c, columns with y_c, and

    r = beta x_c + O_r,  c = beta y_c + O_c,  [x_c, y_c] = Rz(theta) [x_w, y_w] + [T_x, T_y].

A line parallel to the world y axis runs along Rz(theta) [0, 1] = (-sin theta,
cos theta) in (row, col): between two blocks on it dr = -beta sin(theta) dy_w and
dc = beta cos(theta) dy_w, so theta = atan(-dr / dc).

>>> from vision.camera_model import CameraModel
>>> cam = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=14.0, theta_deg=7.0)
>>> a, b = cam.world_to_image(25.0, -5.0), cam.world_to_image(25.0, 5.0)
>>> beta = beta_step(a, b, 10.0); round(beta.values["beta_px_per_cm"], 6)
14.0
>>> theta = theta_step(a, b); round(theta.values["theta_deg"], 6)
7.0
>>> p = [cam.world_to_image(25.0, -5.0), cam.world_to_image(35.0, 8.0)]
>>> t = translation_step(14.0, 7.0, (240.0, 320.0), p, [(25.0, -5.0), (35.0, 8.0)])
>>> round(t.values["tx_cm"] - cam.tx_cm, 9), round(t.values["ty_cm"] - cam.ty_cm, 9)
(0.0, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from rhino.numbers import POSITIVE_LENGTH_CM
from vision.calibration.errors import CalibrationError
from vision.calibration.world import check_image_size
from vision.camera_model import CameraModel


@dataclass(frozen=True)
class LabStep:
    """One step of lab 6.4.2: its name ("O", "beta", "theta", "T"), values and worked equation."""

    name: str
    values: dict[str, float] = field(hash=False)
    equation: str


def _n(v: float, places: int = 2) -> str:
    """A number as the report shows it; a negative one in brackets where it is substituted."""
    text = f"{v + 0.0:.{places}f}"
    return f"({text})" if text.startswith("-") else text


def _point(p: Sequence[float], what: str) -> tuple[float, float]:
    try:
        r, c = (float(v) for v in p)
    except (TypeError, ValueError):
        raise CalibrationError(f"{what}: expected a pixel (row, col)") from None
    if not (math.isfinite(r) and math.isfinite(c)):
        raise CalibrationError(f"{what}: ({r:g}, {c:g}) is not a finite pixel; expected real numbers")
    return r, c


def _two(p1_rc, p2_rc) -> tuple[float, float, float, float, float, float]:
    r1, c1 = _point(p1_rc, "block 1")
    r2, c2 = _point(p2_rc, "block 2")
    if (r1, c1) == (r2, c2):
        raise CalibrationError(
            f"both blocks are at pixel (row {r1:g}, col {c1:g}): the step needs two blocks apart; "
            f"move one and find the centroids again"
        )
    return r1, c1, r2, c2, r2 - r1, c2 - c1


def origin_step(rows_px: int, cols_px: int) -> LabStep:
    """Step 3: the principal point is the image centre.

    >>> origin_step(480, 640).equation
    'O_r = height / 2 = 480 / 2 = 240.0 px;  O_c = width / 2 = 640 / 2 = 320.0 px'
    """
    check_image_size(rows_px, cols_px)
    o_r, o_c = rows_px / 2, cols_px / 2
    return LabStep(
        "O", {"o_row_px": o_r, "o_col_px": o_c},
        f"O_r = height / 2 = {rows_px} / 2 = {o_r:.1f} px;  O_c = width / 2 = {cols_px} / 2 = {o_c:.1f} px",
    )


def beta_step(p1_rc: Sequence[float], p2_rc: Sequence[float], distance_cm: float) -> LabStep:
    """Step 4: beta from two blocks' centroids and their distance measured with a ruler.

    >>> beta_step((200.0, 180.0), (212.0, 330.2), 10.0).equation
    'beta = sqrt(dr^2 + dc^2) / d = sqrt(12.0^2 + 150.2^2) px / 10.00 cm = 15.07 px/cm'
    >>> beta_step((200.0, 180.0), (212.0, 330.2), 0.0)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: the ruler distance = 0 cm is out of range; expected a length greater than 0 and at most 1000 cm
    """
    if not POSITIVE_LENGTH_CM.contains(distance_cm):
        raise CalibrationError(POSITIVE_LENGTH_CM.problem("the ruler distance", distance_cm))
    *_, dr, dc = _two(p1_rc, p2_rc)
    d_px = math.hypot(dr, dc)
    beta = d_px / distance_cm
    return LabStep(
        "beta", {"beta_px_per_cm": beta, "distance_px": d_px, "distance_cm": float(distance_cm)},
        f"beta = sqrt(dr^2 + dc^2) / d = sqrt({abs(dr):.1f}^2 + {abs(dc):.1f}^2) px / "
        f"{distance_cm:.2f} cm = {beta:.2f} px/cm",
    )


def theta_step(p1_rc: Sequence[float], p2_rc: Sequence[float]) -> LabStep:
    """Step 5: theta from two blocks on a line parallel to the world y axis.

    Either block may come first: theta = atan(-dr / dc) is the same both ways
    (|theta| < 90 deg: the image's columns run roughly along world y, as in the lab).

    >>> theta_step((240.0, 250.0), (228.0, 390.0)).equation
    'theta = atan(-dr / dc) = atan(-(-12.0) / 140.0) = 4.90 deg'
    """
    *_, dr, dc = _two(p1_rc, p2_rc)
    if dc == 0:
        raise CalibrationError(
            "the two blocks are in the same column: on a line parallel to the world y axis they "
            "should lie roughly along a row (|theta| < 90 deg); check the blocks' placement"
        )
    theta = math.degrees(math.atan(-dr / dc))
    return LabStep(
        "theta", {"theta_deg": theta + 0.0, "dr_px": dr, "dc_px": dc},
        f"theta = atan(-dr / dc) = atan(-{_n(dr, 1)} / {_n(dc, 1)}) = {theta + 0.0:.2f} deg",
    )


# Step 5's line may turn off the world y axis by this much before theta is called off (the
# done-when of issue 26: theta within 0.2 deg of the truth), and step 6's blocks may give T this
# far apart (centroids to a few tenths of a pixel agree to about 0.1 cm).
THETA_LINE_TOLERANCE_DEG = 0.2
T_SPREAD_TOLERANCE_CM = 0.3


def theta_line_problem(world1_cm: Sequence[float], world2_cm: Sequence[float],
                       tolerance_deg: float = THETA_LINE_TOLERANCE_DEG) -> str:
    """Why two blocks' world points break step 5's assumption (a line parallel to the world y
    axis), or "". The line's turn off y, atan(dx_w / dy_w), goes straight into theta.

    >>> theta_line_problem((30.0, -8.0), (30.0, 30.0))
    ''
    >>> print(theta_line_problem((30.0, -8.0), (28.0, 30.0)))
    the blocks are at x_w 30.00 and 28.00 cm: 2.00 cm apart over 38.00 cm of y_w, so theta is off by about 3.01 deg; step 3 expects two blocks on a line parallel to the world y axis (the same x_w, within 0.13 cm at this distance)
    """
    (x1, y1), (x2, y2) = _point(world1_cm, "block 1's world point"), _point(world2_cm, "block 2's world point")
    dx, dy = abs(x2 - x1), abs(y2 - y1)
    turn_deg = math.degrees(math.atan2(dx, dy))
    if turn_deg <= tolerance_deg:
        return ""
    allowed_cm = dy * math.tan(math.radians(tolerance_deg))
    return (f"the blocks are at x_w {x1:.2f} and {x2:.2f} cm: {dx:.2f} cm apart over {dy:.2f} cm of y_w, "
            f"so theta is off by about {turn_deg:.2f} deg; step 3 expects two blocks on a line parallel "
            f"to the world y axis (the same x_w, within {allowed_cm:.2f} cm at this distance)")


def translation_problem(step: LabStep, tolerance_cm: float = T_SPREAD_TOLERANCE_CM) -> str:
    """Why the blocks of step 6 disagree about T, or "" (one block, or they agree).

    >>> t = translation_step(11.5, 2.0, (240.0, 320.0), [(160.0, 100.0), (190.0, 300.0)],
    ...                      [(30.0, -8.0), (30.0, 10.0)])
    >>> print(translation_problem(t))
    the two blocks give T 3.29 cm apart (each block's T_x, T_y above); with beta and theta right they agree to about 0.1 cm: check that step 3's blocks are on a line parallel to the world y axis (the same x_w), step 2's ruler distance and the world points typed here
    """
    spread = step.values.get("spread_cm", 0.0)
    if spread <= tolerance_cm:
        return ""
    return (f"the two blocks give T {spread:.2f} cm apart (each block's T_x, T_y above); with beta and theta "
            "right they agree to about 0.1 cm: check that step 3's blocks are on a line parallel to the "
            "world y axis (the same x_w), step 2's ruler distance and the world points typed here")


def translation_step(
    beta: float,
    theta_deg: float,
    origin_rc: Sequence[float],
    pixels_rc: Sequence[Sequence[float]],
    world_cm: Sequence[Sequence[float]],
) -> LabStep:
    """Step 6: T_x, T_y from blocks whose world coordinates were measured, averaged over them.

    Each block solves the equations of step 2 for T: T_x = (r - O_r) / beta -
    (cos(theta) x_w - sin(theta) y_w), T_y = (c - O_c) / beta - (sin(theta) x_w + cos(theta) y_w).

    >>> t = translation_step(14.0, 0.0, (240.0, 320.0), [(100.0, 320.0)], [(20.0, 0.0)])
    >>> print(t.equation)
    block 1: T_x = (r - O_r) / beta - (cos(theta) x_w - sin(theta) y_w) = (100.0 - 240.0) / 14.00 - (1.0000 * 20.00 - 0.0000 * 0.00) = -30.00 cm
    block 1: T_y = (c - O_c) / beta - (sin(theta) x_w + cos(theta) y_w) = (320.0 - 320.0) / 14.00 - (0.0000 * 20.00 + 1.0000 * 0.00) = 0.00 cm
    """
    if not (isinstance(beta, int | float) and math.isfinite(beta) and beta > 0):
        raise CalibrationError(f"beta = {beta!r}; expected a scale above 0 px/cm (step 4)")
    if not (isinstance(theta_deg, int | float) and math.isfinite(theta_deg)):
        raise CalibrationError(f"theta = {theta_deg!r}; expected an angle in degrees (step 5)")
    o_r, o_c = _point(origin_rc, "the principal point O")
    if len(pixels_rc) != len(world_cm) or not pixels_rc:
        raise CalibrationError(
            f"{len(pixels_rc)} pixels and {len(world_cm)} world points: step 6 needs the measured world "
            f"point (x_cm, y_cm) of each block, at least one (the lab uses two)"
        )
    th = math.radians(theta_deg)
    co, si = math.cos(th), math.sin(th)
    txs, tys, lines = [], [], []
    for k, (p, w) in enumerate(zip(pixels_rc, world_cm, strict=True), start=1):
        r, c = _point(p, f"block {k}")
        x, y = _point(w, f"block {k}'s world point")
        tx = (r - o_r) / beta - (co * x - si * y)
        ty = (c - o_c) / beta - (si * x + co * y)
        txs.append(tx)
        tys.append(ty)
        lines.append(
            f"block {k}: T_x = (r - O_r) / beta - (cos(theta) x_w - sin(theta) y_w) = ({r:.1f} - {o_r:.1f}) / "
            f"{beta:.2f} - ({co:.4f} * {_n(x)} - {_n(si, 4)} * {_n(y)}) = {tx + 0.0:.2f} cm"
        )
        lines.append(
            f"block {k}: T_y = (c - O_c) / beta - (sin(theta) x_w + cos(theta) y_w) = ({c:.1f} - {o_c:.1f}) / "
            f"{beta:.2f} - ({_n(si, 4)} * {_n(x)} + {co:.4f} * {_n(y)}) = {ty + 0.0:.2f} cm"
        )
    tx, ty = sum(txs) / len(txs), sum(tys) / len(tys)
    if len(txs) > 1:
        n = len(txs)
        lines.append(f"average of {n} blocks: T_x = ({' + '.join(_n(v) for v in txs)}) / {n} = {tx + 0.0:.2f} cm")
        lines.append(f"average of {n} blocks: T_y = ({' + '.join(_n(v) for v in tys)}) / {n} = {ty + 0.0:.2f} cm")
    values = {"tx_cm": tx + 0.0, "ty_cm": ty + 0.0}
    if len(txs) > 1:
        values["spread_cm"] = math.hypot(max(txs) - min(txs), max(tys) - min(tys))
    return LabStep("T", values, "\n".join(lines))


def lab_model_from_steps(beta: LabStep, theta: LabStep, translation: LabStep, rows_px: int, cols_px: int) -> CameraModel:
    """The CameraModel the lab's steps found, with O the image centre (step 3).

    >>> b = LabStep("beta", {"beta_px_per_cm": 14.0}, "")
    >>> th = LabStep("theta", {"theta_deg": 3.0}, "")
    >>> t = LabStep("T", {"tx_cm": -30.0, "ty_cm": 1.5}, "")
    >>> lab_model_from_steps(b, th, t, 480, 640).world_to_image(30.0, 0.0)[0] > 0
    True
    """
    o = origin_step(rows_px, cols_px).values
    return CameraModel(
        rows_px, cols_px, o["o_row_px"], o["o_col_px"], beta.values["beta_px_per_cm"],
        theta.values["theta_deg"], translation.values["tx_cm"], translation.values["ty_cm"],
    )


def inverse_equations(camera: CameraModel) -> tuple[str, str]:
    """Step 2's x_w(r, c) and y_w(r, c), with this model's numbers put in and multiplied out.

    Solving appendix C.3 for the world point: x_c = (r - O_r) / beta, y_c = (c - O_c) / beta,
    [x_w, y_w] = Rz(-theta) ([x_c, y_c] - [T_x, T_y]).

    >>> x, y = inverse_equations(CameraModel(theta_deg=0.0, tx_cm=-30.0, ty_cm=0.0))
    >>> print(x); print(y)
    x_w(r, c) = cos(theta) ((r - O_r) / beta - T_x) + sin(theta) ((c - O_c) / beta - T_y) = 1.0000 ((r - 240.0) / 14.00 - (-30.00)) + 0.0000 ((c - 320.0) / 14.00 - 0.00) = 0.071429 r + 0.000000 c + 12.8571 cm
    y_w(r, c) = -sin(theta) ((r - O_r) / beta - T_x) + cos(theta) ((c - O_c) / beta - T_y) = 0.0000 ((r - 240.0) / 14.00 - (-30.00)) + 1.0000 ((c - 320.0) / 14.00 - 0.00) = 0.000000 r + 0.071429 c - 22.8571 cm
    """
    th = math.radians(camera.theta_deg)
    co, si, b = math.cos(th), math.sin(th), camera.beta_px_per_cm
    o_r, o_c, tx, ty = camera.origin_row_px, camera.origin_col_px, camera.tx_cm, camera.ty_cm
    # Multiplied out: x_w = A r + B c + C (the same map CameraModel.image_to_world computes).
    x0, y0 = camera.image_to_world(0.0, 0.0)
    x_r, y_r = co / b, -si / b
    x_c, y_c = si / b, co / b

    def linear(a: float, bb: float, c0: float) -> str:
        sign = "-" if c0 < 0 else "+"
        return f"{a + 0.0:.6f} r {'-' if bb < 0 else '+'} {abs(bb):.6f} c {sign} {abs(c0):.4f} cm"

    sub_r = f"((r - {o_r:.1f}) / {b:.2f} - {_n(tx)})"
    sub_c = f"((c - {o_c:.1f}) / {b:.2f} - {_n(ty)})"
    x_eq = (
        "x_w(r, c) = cos(theta) ((r - O_r) / beta - T_x) + sin(theta) ((c - O_c) / beta - T_y) = "
        f"{co:.4f} {sub_r} + {_n(si, 4)} {sub_c} = {linear(x_r, x_c, x0)}"
    )
    y_eq = (
        "y_w(r, c) = -sin(theta) ((r - O_r) / beta - T_x) + cos(theta) ((c - O_c) / beta - T_y) = "
        f"{-si + 0.0:.4f} {sub_r} + {co:.4f} {sub_c} = {linear(y_r, y_c, y0)}"
    )
    return x_eq, y_eq
