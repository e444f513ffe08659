"""`rhino-lab calibrate camera IMAGE...`: the camera matrix and lens distortion from chessboard photos.

Each image is searched for the board's inner corners; the images where the
whole board is found are calibrated together (OpenCV's model: fx, fy, cx,
cy and k1, k2, p1, p2, k3). An image without the board, one that cannot be
read, or one of another size is listed with the reason and left out; the
command fails (exit 2) only when fewer than three images remain.

The `calibrate` command group (app/cli/calibrate_cmds.py) adds this command
with `add_camera_parser(its_subparsers)`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from app.cli.context import CliContext, CliError, refuse_output_conflict
from rhino.errors import RhinoError


def add_camera_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add `camera` to the `calibrate` group's subparsers."""
    camera = subparsers.add_parser(
        "camera",
        help="camera matrix and lens distortion from photographs of a chessboard",
        description="Find a chessboard's inner corners in each image and calibrate the camera "
        "with OpenCV (camera matrix, distortion k1 k2 p1 p2 k3, reprojection RMS). Images without "
        "the board are listed and left out. Use 10-20 photos, the board tilted and near the corners.",
    )
    camera.add_argument("IMAGE", nargs="+", help="chessboard photographs, all from the camera at one size")
    camera.add_argument("--board", default="9x6", metavar="COLSxROWS",
                        help="inner corners of the board, columns x rows (default 9x6)")
    camera.add_argument("--square-mm", type=float, default=25.0, metavar="MM",
                        help="side of a square in mm (default 25; the camera matrix does not depend on it)")
    camera.add_argument("--out", metavar="FILE", help="write a calibration file (TOML) with the intrinsics")
    camera.add_argument("--force", action="store_true", help="let --out replace a file that exists")
    camera.add_argument("--json", action="store_true", help="print one JSON object")
    camera.set_defaults(handler=run_calibrate_camera)
    return camera


def _check_out(target: Path, force: bool) -> Path:
    """Refuse, before any work, an --out that would lose a file or cannot be written."""
    refuse_output_conflict(target, force, "the calibration")
    return target


def _corner_sets(paths: list[str], board) -> tuple[list, list[str], list[dict[str, str]], tuple[int, int] | None]:
    """(corner sets, images used, images rejected with the reason, (cols, rows) of the images)."""
    from vision.calibration.intrinsics import find_corners
    from vision.image_header import check_image_side
    from vision.sources import load_image

    sets, used, rejected = [], [], []
    size: tuple[int, int] | None = None
    for path in paths:
        try:
            image = load_image(path)
            check_image_side(*image.shape[:2], path)
        except RhinoError as exc:
            # The reason without the file's name, which "image" gives.
            rejected.append({"image": path, "reason": str(exc).removeprefix(f"{path}: ")})
            continue
        shape = (image.shape[1], image.shape[0])
        if size is not None and shape != size:
            rejected.append({"image": path, "reason": f"{shape[0]}x{shape[1]} px, but the first image is "
                             f"{size[0]}x{size[1]}: all images must come from the camera at one size"})
            continue
        corners = find_corners(image, board)
        if corners is None:
            rejected.append({"image": path, "reason": f"no {board.inner_cols}x{board.inner_rows} chessboard "
                             "found (all inner corners must be in view)"})
            continue
        size = shape
        sets.append(corners)
        used.append(path)
    return sets, used, rejected, size


def run_calibrate_camera(args: argparse.Namespace, ctx: CliContext) -> int:
    from vision.calibration.intrinsics import MIN_VIEWS, calibrate_intrinsics, parse_board

    try:
        board = parse_board(args.board, args.square_mm)
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    out = _check_out(Path(args.out), args.force) if args.out else None
    sets, used, rejected, size = _corner_sets(list(args.IMAGE), board)
    if len(sets) < MIN_VIEWS:
        why = "; ".join(f"{r['image']}: {r['reason']}" for r in rejected[:3])
        more = f" (and {len(rejected) - 3} more)" if len(rejected) > 3 else ""
        found = "no image shows" if not sets else f"only {len(sets)} image{'s' if len(sets) > 1 else ''} show"
        raise CliError(f"{found} the {board.inner_cols}x{board.inner_rows} board; calibration needs at least "
                       f"{MIN_VIEWS}" + (f". Rejected: {why}{more}" if rejected else ""))
    assert size is not None
    try:
        fit = calibrate_intrinsics(sets, board, size[0], size[1])
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    if out is not None:
        _save(out, fit.intrinsics, ctx, args.force)
    payload = _payload(fit, used, rejected)
    return ctx.emit(payload, _text(payload, board, args.out))


def _save(out: Path, intrinsics, ctx: CliContext, force: bool) -> None:
    from vision.calibration.file import new_calibration, save_calibration

    try:
        # Intrinsics only: the block-top plane is the config's block height (assumption 2).
        cal = new_calibration(None, intrinsics.rows_px, intrinsics.cols_px, ctx.config.scene.block_size_cm,
                              intrinsics=intrinsics)
        save_calibration(cal, out, overwrite=force)
    except RhinoError as exc:
        raise CliError(str(exc)) from None


def _payload(fit, used: list[str], rejected: list[dict[str, str]]) -> dict[str, Any]:
    k = fit.intrinsics
    m = [float(v) for v in k.camera_matrix]
    return {
        "camera_matrix": [m[0:3], m[3:6], m[6:9]],
        "distortion": [float(v) for v in k.distortion],
        "rms_px": float(k.rms_px),
        "image_size": [k.cols_px, k.rows_px],
        "images_used": used,
        "images_rejected": rejected,
        "view_errors_px": [float(e) for e in fit.view_errors_px],
    }


def _text(p: dict[str, Any], board, out: str | None) -> str:
    (fx, _, cx), (_, fy, cy), _ = p["camera_matrix"]
    lines = [
        f"{len(p['images_used'])} images of the {board.inner_cols}x{board.inner_rows} board "
        f"({board.square_mm:g} mm squares), {p['image_size'][0]}x{p['image_size'][1]} px",
        f"camera matrix: fx = {fx:.3f}  fy = {fy:.3f}  cx = {cx:.3f}  cy = {cy:.3f} (px)",
        "distortion: k1 = {:.6f}  k2 = {:.6f}  p1 = {:.6f}  p2 = {:.6f}  k3 = {:.6f}".format(*p["distortion"][:5]),
        f"reprojection RMS: {p['rms_px']:.4f} px",
        "per image (px):",
    ]
    lines += [f"  {e:7.4f}  {name}" for name, e in zip(p["images_used"], p["view_errors_px"], strict=True)]
    if p["images_rejected"]:
        lines.append(f"left out ({len(p['images_rejected'])}):")
        lines += [f"  {r['image']}: {r['reason']}" for r in p["images_rejected"]]
    if out:
        lines.append(f"wrote {out}")
    return "\n".join(lines)


def register(subparsers: argparse._SubParsersAction) -> None:
    """A `calibrate` group holding only `camera`: for testing this command alone.

    The app's CLI registers app/cli/calibrate_cmds.py's group instead, which calls
    `add_camera_parser`.
    """
    group = subparsers.add_parser("calibrate", help="calibration (lab 6)")
    add_camera_parser(group.add_subparsers(dest="calibrate_command", metavar="WHAT", required=True))
