"""`rhino-lab vision IMAGE`: the lab 5/6 pipeline on one image file."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.cli.context import CliContext, CliError, refuse_output_conflict
from rhino.errors import RhinoError

NEGATIVE_VALUE_OPTIONS = ("--roi",)
"""Options whose value may start with "-" (`--roi -10,0,99,99`); see app.cli.main."""


MASK_TEXT = {"adaptive": "local (adaptive): objects are the pixels darker than their neighbourhood",
             "background": "none (background difference): objects are the pixels that differ "
                           "from the empty table"}


def _roi(text: str) -> tuple[int, int, int, int]:
    parts = text.split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected R0,C0,R1,C1 (four integers, inclusive pixel rows and cols)"
        )
    r0, c0, r1, c1 = values
    if r0 > r1 or c0 > c1:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected R0,C0,R1,C1 with R0 <= R1 and C0 <= C1 "
            "(first row, first col, last row, last col; inclusive)"
        )
    return r0, c0, r1, c1


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a pixel count >= 1")
    return value


def add_global_options(parser: argparse.ArgumentParser) -> None:
    """`--camera SOURCE`, given before the command like `--robot`."""
    parser.add_argument(
        "--camera",
        metavar="SOURCE",
        help="the Vision pane's camera: synthetic (the simulator's, default), a device index "
        "or /dev/video path, an image folder, an image, a video file, a recording (.mcap), "
        "or off",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    vision = subparsers.add_parser(
        "vision",
        help="find the objects in an image: Otsu threshold, labeling, centroids",
        description="Lab 5 and 6 on one image: grayscale, histogram, Otsu's threshold (objects "
        "are the pixels at or below it), 4-connected two-pass labeling, noise elimination, "
        "centroids (row, col) and bounding boxes (inclusive), largest object first.",
    )
    vision.add_argument("IMAGE", nargs="?",
                        help="an image file (PNG, JPEG, BMP, TIFF, ...); without it, `--camera synthetic` "
                        "gives one frame of the simulator's camera (the world at its start)")
    vision.add_argument(
        "--min-area", type=_positive, metavar="N",
        help="drop objects under N pixels as noise (default: chosen automatically)",
    )
    vision.add_argument(
        "--roi", type=_roi, metavar="R0,C0,R1,C1",
        help="search only rows R0..R1 and cols C0..C1 (inclusive), e.g. the table",
    )
    vision.add_argument(
        "--color", action="store_true",
        help="also find light-coloured blocks a grey threshold loses against a white board",
    )
    vision.add_argument(
        "--objects", choices=("any", "blocks"), default="any",
        help="any: every component of the minimum area or more (the lab's, default); blocks: "
        "block-like ones only (compact, near-square, of the blocks' size, not a shadow); "
        "the others are listed as dropped with their reason",
    )
    vision.add_argument(
        "--max-area", type=_positive, metavar="N",
        help="drop objects over N pixels as too big (default: no limit; with --objects blocks, "
        "from the sizes seen or the calibration's beta)",
    )
    vision.add_argument(
        "--threshold", choices=("otsu", "adaptive"),
        help="otsu: the lab's global threshold (default); adaptive: a local one, for uneven light. "
        "Without it, --background makes the mask the difference from the empty table",
    )
    vision.add_argument(
        "--background", metavar="EMPTY_IMAGE",
        help="a photograph of the empty table by the same camera, at the same size: the objects "
        "are what differs from it (with --threshold, it only tells shadows from blocks)",
    )
    vision.add_argument(
        "--engine", choices=("numpy", "opencv"), default="opencv",
        help="labeling engine: the lab's two-pass algorithm in numpy, or OpenCV's (default)",
    )
    vision.add_argument(
        "--out", metavar="FILE",
        help="write the image annotated with boxes, ids and crosshairs (PNG, JPEG, ...)",
    )
    vision.add_argument(
        "--force", action="store_true", help="let --out replace a file that exists (never IMAGE)"
    )
    vision.add_argument(
        "--calibration", metavar="FILE",
        help="a calibration file (rhino-lab calibrate world --out): adds each centroid's world (x, y) in cm",
    )
    vision.add_argument("--json", action="store_true", help="print one JSON object")
    vision.set_defaults(handler=run_vision)


def run_vision(args: argparse.Namespace, ctx: CliContext) -> int:
    from vision.background import load_background
    from vision.pipeline import VisionParams, analyze, check_roi
    from vision.sources import load_image

    if args.max_area is not None and args.min_area is not None and args.max_area < args.min_area:
        raise CliError(f"--max-area {args.max_area} is below --min-area {args.min_area}: expected "
                       "--max-area >= --min-area (the largest object, the noise threshold; pixels)")
    source, image, roi = _frame(args, ctx)
    out = _check_out(Path(args.out), Path(source), args.force) if args.out else None
    calibration = _load_calibration(args.calibration) if args.calibration else None
    try:
        background = load_background(args.background) if args.background else None
        image = load_image(args.IMAGE) if image is None else image
        if args.roi is not None:
            check_roi(args.roi, image.shape)
        if background is not None:
            background.check_fits(image.shape, f"--background {args.background}")
        params = VisionParams(
            engine=args.engine, min_area_px=args.min_area, roi_rc=args.roi or roi, color_mode=args.color,
            threshold_mode=args.threshold or ("background" if background is not None else "otsu"),
            background=background, objects=args.objects, max_area_px=args.max_area,
            block_edge_px=None if calibration is None else calibration.block_edge_px(
                ctx.config.scene.block_size_cm),
        )
        result = analyze(image, params)
    except RhinoError as exc:
        raise CliError(str(exc).replace("frame: ", f"{source}: ", 1)) from None
    world = _world_points(calibration, result, args.calibration) if calibration is not None else None
    if out is not None:
        _write_image(out, result.annotated())
    rows, cols = result.gray.shape
    payload = result.to_json()
    if world is not None:
        for obj, xy in zip(payload["objects"], world, strict=True):
            obj["world_cm"] = xy
    lines = [
        f"{source}: {rows}x{cols} pixels, search area rows {result.roi_rc[0]}..{result.roi_rc[2]}"
        f" cols {result.roi_rc[1]}..{result.roi_rc[3]}"
        + (", colour-aware" if args.color else ""),
        f"mode: {params.mode_text}"
        + (f" (background {args.background})" if background is not None else ""),
        "threshold: "
        + (MASK_TEXT[params.threshold_mode] if params.threshold_mode in MASK_TEXT
           else "none (a single grey value: nothing to separate)" if result.threshold is None
           else f"{result.threshold} (objects are grey values <= {result.threshold})"),
        f"objects: {result.object_count} "
        f"(noise: {result.noise_count} under {result.min_area_px} px"
        + (", chosen automatically)" if result.min_area_auto else ")"),
    ]
    if result.objects:
        lines.append("  id   area_px   centroid (row, col)    bbox (r0, c0, r1, c1)"
                     + ("    world (x, y) cm" if world is not None else ""))
        for i, obj in enumerate(result.objects):
            r, c = obj.centroid_rc
            lines.append(
                f"{obj.id:4}  {obj.area_px:8}   ({r:8.2f}, {c:8.2f})    {obj.bbox_rc}"
                + (f"    ({world[i][0]:7.2f}, {world[i][1]:7.2f})" if world is not None else "")
            )
    lines += _dropped_lines(result)
    if calibration is not None:
        lines.append(f"world: {args.calibration}, on the blocks' top plane (z = {calibration.block_top_cm:g} cm)")
    if args.out:
        lines.append(f"wrote {args.out}")
    return ctx.emit(payload, "\n".join(lines))


def _dropped_lines(result) -> list[str]:
    """The counts by reason, and each one dropped but the noise (they are few)."""
    from app.panes.vision_modes import dropped_counts_text, filter_drops

    if not result.dropped:
        return []
    lines = [f"dropped: {len(result.dropped)} ({dropped_counts_text(result.dropped)})"]
    shown = filter_drops(result)
    if shown:
        lines.append("  id   area_px   centroid (row, col)    reason")
        for d in shown:
            r, c = d.centroid_rc
            lines.append(f"{d.id:4}  {d.area_px:8}   ({r:8.2f}, {c:8.2f})    {d.reason}")
    return lines


def _load_calibration(path: str):
    from vision.calibration.file import load_calibration

    try:
        cal = load_calibration(path)
    except RhinoError as exc:
        raise CliError(str(exc)) from None
    if cal.world is None:
        raise CliError(f"{path}: has no pixel -> world model; make one with rhino-lab calibrate world --out FILE")
    return cal


def _world_points(cal, result, path: str) -> list[list[float]]:
    """Each object's centroid in world cm (one vectorised map), if the image is the calibrated size."""
    import numpy as np

    rows, cols = result.gray.shape
    if (rows, cols) != (cal.rows_px, cal.cols_px):
        raise CliError(
            f"{path}: made for {cal.cols_px}x{cal.rows_px} images, this one is {cols}x{rows}; "
            f"calibrate at this size (rhino-lab calibrate world --image-size {cols}x{rows})"
        )
    rc = np.array([obj.centroid_rc for obj in result.objects], dtype=float).reshape(-1, 2)
    xs, ys = cal.image_to_world(rc[:, 0], rc[:, 1])
    return [[float(x), float(y)] for x, y in zip(xs, ys, strict=True)]


def _frame(args: argparse.Namespace, ctx: CliContext):
    """(name, image or None, default ROI): IMAGE, or one frame of `--camera synthetic` (the board's ROI)."""
    if args.IMAGE is not None:
        return args.IMAGE, None, None
    camera = getattr(args, "camera", None)
    if camera != "synthetic":
        raise CliError("vision: give an IMAGE file, or `--camera synthetic` for one frame of the simulator's "
                       "camera" + (f" (--camera {camera} is for the app)" if camera else ""))
    from app.cli.sim_cmds import synthetic_frame

    image, view = synthetic_frame(ctx.config)
    return "synthetic camera (simulator)", image, view.board_roi_rc()


def _check_out(target: Path, image_path: Path, force: bool) -> Path:
    """Refuse, before any work, an --out that would lose a file or cannot be written."""
    import cv2

    if not cv2.haveImageWriter("x" + (target.suffix.lower() or ".png")):
        raise CliError(f"{target}: cannot write that image format; use .png or .jpg")
    refuse_output_conflict(target, force, "the annotated image", image_path, "the input image")
    return target


def _write_image(target: Path, image) -> None:
    import cv2

    from rhino.files import save_bytes_file

    ok, data = cv2.imencode(target.suffix.lower() or ".png", image)
    if not ok:
        raise CliError(f"{target}: cannot encode the annotated image in that format")
    # Atomic: a failed write (a full disk) leaves no half image and any old file whole.
    save_bytes_file(target, data.tobytes(), "the annotated image", CliError)
