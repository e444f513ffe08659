"""`rhino-lab calibrate ...`: lab 6's calibrations, headless.

`calibrate world --pairs FILE.csv` fits the lab's model (appendix C.3) or a
homography to measured correspondences and can write the calibration file;
`calibrate camera` (the intrinsics, app/cli/calibrate_camera.py) plugs into
the same group.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from app.cli.calibrate_camera import add_camera_parser
from app.cli.context import CliContext, CliError, refuse_output_conflict
from rhino.errors import RhinoError

_SIZE = re.compile(r"\s*(\d{1,6})\s*[xX]\s*(\d{1,6})\s*", re.ASCII)


def image_size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT in pixels, e.g. 640x480, as (cols, rows).

    >>> image_size("640x480")
    (640, 480)
    >>> image_size("0x480")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '0x480': expected WIDTHxHEIGHT in pixels, each from 1 to 8192 (e.g. 640x480)
    """
    from vision.image_header import MAX_IMAGE_SIDE_PX

    match = _SIZE.fullmatch(text)
    if match:
        cols, rows = int(match[1]), int(match[2])
        if 1 <= cols <= MAX_IMAGE_SIDE_PX and 1 <= rows <= MAX_IMAGE_SIDE_PX:
            return cols, rows
    from rhino.numbers import clip

    raise argparse.ArgumentTypeError(
        f"'{clip(text)}': expected WIDTHxHEIGHT in pixels, each from 1 to {MAX_IMAGE_SIDE_PX} (e.g. 640x480)"
    )


def height_cm(text: str) -> float:
    """A height in cm for --block-top-cm: a plain decimal from 0 to the length limit.

    >>> height_cm("3.8"), height_cm("0")
    (3.8, 0.0)
    """
    from rhino.numbers import LENGTH_LIMIT_CM, parse_decimal

    try:
        value = parse_decimal(text, "--block-top-cm")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--block-top-cm: ")) from None
    if not 0.0 <= value <= LENGTH_LIMIT_CM:
        raise argparse.ArgumentTypeError(f"{value:g} cm: expected a height from 0 to {LENGTH_LIMIT_CM:g} cm")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    calibrate = subparsers.add_parser(
        "calibrate",
        help="lab 6's calibrations: pixels -> world on the table, the camera's intrinsics",
        description="Lab 6 calibrations. `world`: the lab's model (appendix C.3) or a homography "
        "from measured (row, col) <-> (x_cm, y_cm) pairs; `camera`: the lens (camera matrix and "
        "distortion) from chessboard photographs.",
    )
    sub = calibrate.add_subparsers(dest="calibrate_command", metavar="WHAT", required=True)
    _register_world(sub)
    add_camera_parser(sub)


def _register_world(sub: argparse._SubParsersAction) -> None:
    world = sub.add_parser(
        "world",
        help="fit pixels -> world (x_w, y_w) from measured pairs (lab 6.4.2)",
        description="Fit the lab's model r = beta x_c + O_r, c = beta y_c + O_c, [x_c, y_c] = "
        "Rz(theta) [x_w, y_w] + [T_x, T_y] (O the image centre) by least squares, or a "
        "homography, to N measured block centres. The CSV has the header row,col,x_cm,y_cm. "
        "Every point's residual is shown; the worst is marked (a mistyped coordinate stands out).",
    )
    world.add_argument("--pairs", required=True, metavar="FILE.csv", help="the measured pairs (CSV: row,col,x_cm,y_cm)")
    world.add_argument(
        "--image-size", type=image_size, default=(640, 480), metavar="WxH",
        help="the size of the images the pixels come from (default 640x480); O = its centre",
    )
    world.add_argument(
        "--model", choices=("lab", "homography"), default="lab",
        help="the lab's model (needs 2 points; default) or a homography (needs 4, camera at any tilt)",
    )
    world.add_argument(
        "--block-top-cm", type=height_cm, metavar="Z",
        help="the height of the plane the points were measured on (default: the config's block size, "
        "the blocks' top: assumption 2)",
    )
    world.add_argument("--out", metavar="FILE", help="write the calibration file (TOML) there")
    world.add_argument("--force", action="store_true", help="let --out replace a file that exists")
    world.add_argument("--json", action="store_true", help="print one JSON object")
    world.set_defaults(handler=run_world)


def _check_out(target: Path, pairs: Path, force: bool) -> None:
    """Refuse, before any work, an --out that would lose a file or cannot be written."""
    refuse_output_conflict(target, force, "the calibration", pairs, "the pairs file")


def _kept_intrinsics(target: Path, rows_px: int, cols_px: int):
    """The intrinsics of the calibration being replaced, if it has some for this image size."""
    from vision.calibration.file import load_calibration

    try:
        old = load_calibration(target)
    except RhinoError:
        return None
    i = old.intrinsics
    return i if i is not None and (i.rows_px, i.cols_px) == (rows_px, cols_px) else None


def run_world(args: argparse.Namespace, ctx: CliContext) -> int:
    from vision.calibration.file import new_calibration, save_calibration
    from vision.calibration.pairs import read_pairs_csv
    from vision.calibration.world import compare_models, fit_homography

    cols, rows = args.image_size
    pairs_path = Path(args.pairs)
    out = Path(args.out) if args.out else None
    if out is not None:
        _check_out(out, pairs_path, args.force)
    top = args.block_top_cm if args.block_top_cm is not None else ctx.config.scene.block_size_cm
    try:
        pairs = read_pairs_csv(pairs_path)
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    try:
        comparison = compare_models(pairs.pixels_rc, pairs.world_cm, rows, cols, pairs.labels)
        fit = comparison.lab
        if args.model == "homography":
            fit = fit_homography(pairs.pixels_rc, pairs.world_cm, pairs.labels)
    except RhinoError as exc:
        raise CliError(f"{pairs_path.name}: {exc}") from None
    kept = None
    if out is not None:
        kept = _kept_intrinsics(out, rows, cols) if args.force else None
        try:
            save_calibration(new_calibration(fit, rows, cols, top, intrinsics=kept), out, overwrite=args.force)
        except RhinoError as exc:
            raise CliError(str(exc)) from None
    text = world_text(fit, pairs.labels, rows, cols, top, comparison.verdict)
    if out is not None:
        text += f"\nwrote {out}" + (" (kept its camera intrinsics)" if kept is not None else "")
    return ctx.emit(world_json(fit), text)


def world_json(fit) -> dict:
    """The issue's JSON: the lab model in the manual's sign conventions, or H."""
    if fit.camera is not None:
        c = fit.camera
        return {
            "model": "lab", "beta_px_per_cm": c.beta_px_per_cm, "theta_deg": c.theta_deg, "tx_cm": c.tx_cm,
            "ty_cm": c.ty_cm, "origin_rc": [c.origin_row_px, c.origin_col_px], "rms_cm": fit.rms_cm,
            "residuals_cm": list(fit.residuals_cm),
        }
    h = list(fit.homography)
    return {"model": "homography", "H": [h[0:3], h[3:6], h[6:9]], "rms_cm": fit.rms_cm,
            "residuals_cm": list(fit.residuals_cm)}


def world_text(fit, labels, rows: int, cols: int, block_top_cm: float, verdict: str) -> str:
    """The fit for a person: the model, the equations, every point with the worst marked."""
    import numpy as np

    from vision.calibration.lab_steps import inverse_equations

    n = len(fit.pixels_rc)
    lines = [f"{n} points, image {cols}x{rows}; the plane mapped: the blocks' top, z = {block_top_cm:g} cm "
             "(assumption 2: all blocks the same height)"]
    if fit.camera is not None:
        c = fit.camera
        lines += [
            f"lab model (appendix C.3): beta = {c.beta_px_per_cm:.3f} px/cm, theta = {c.theta_deg:.3f} deg, "
            f"T_x = {c.tx_cm:.3f} cm, T_y = {c.ty_cm:.3f} cm, O = ({c.origin_row_px:g}, {c.origin_col_px:g})",
            *inverse_equations(c),
        ]
    else:
        h = fit.homography
        lines.append("homography: [x_w, y_w, 1] ~ H [row, col, 1], H =")
        lines += ["  [" + ", ".join(f"{v: .6g}" for v in h[i:i + 3]) + "]" for i in (0, 3, 6)]
    p = np.asarray(fit.pixels_rc)
    xs, ys = fit.image_to_world(p[:, 0], p[:, 1])
    lines.append(f"  {'point':>9}  {'row':>8} {'col':>8}  {'x_cm':>8} {'y_cm':>8}  {'fit x':>8} {'fit y':>8}  residual")
    for i, ((r, cc), (x, y)) in enumerate(zip(fit.pixels_rc, fit.world_cm, strict=True)):
        mark = "  <- worst" if i == fit.worst_index and n > 1 else ""
        lines.append(
            f"  {labels[i]:>9}  {r:8.2f} {cc:8.2f}  {x:8.2f} {y:8.2f}  {float(xs[i]):8.2f} {float(ys[i]):8.2f}  "
            f"{fit.residuals_cm[i]:6.3f} cm{mark}"
        )
    worst = fit.worst_point()
    line = f"RMS {fit.rms_cm:.3f} cm; worst {labels[fit.worst_index]}: {fit.residuals_cm[fit.worst_index]:.3f} cm"
    if worst is not None and worst.stands_out:
        line += (f"; it stands out: fitted without it, the others agree to {worst.others_rms_cm:.3f} cm RMS "
                 f"and it is {worst.off_others_cm:.2f} cm off: check its coordinates")
    lines.append(line)
    lines.append(f"models: {verdict}")
    return "\n".join(lines)
