"""`rhino-lab pick-place --pick R,C --place R,C [--calibration FILE] [--json]`: lab 6.4.3, headless.

One camera frame (on the simulator, the default: its synthetic camera over
a fresh world), the pipeline's objects, the calibration's pixel -> world map
(on the block-top plane): the block under the --pick pixel is picked by its
centroid and set down at the world point under the --place pixel, then the
arm goes to soft home. The request and its outcome go on the bus
(`/vision/pick_place`, `/rhino/pick_place`), which the session records.
Every check is made before anything moves: a pixel outside the image, on no
object, a place spot on or beside another block, a point out of reach.
Exits 0 only when the block was placed; prints where it ended (the
simulator's truth; null on a real robot). Ctrl-C, SIGTERM or SIGHUP stop the
arm and exit 128 + the signal number, as the other robot commands do.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from functools import partial

from app.cli.context import CliContext, CliError, printable
from rhino.errors import RhinoError


def _pixel(text: str) -> tuple[float, float]:
    """`R,C`: a pixel's row and column (numbers).

    >>> _pixel("120,340.5")
    (120.0, 340.5)
    """
    from rhino.numbers import parse_decimal

    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        row, col = (parse_decimal(p, "pixel") for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected R,C (the pixel's row and column, two numbers, "
                                         "e.g. 240,320)") from None
    return (float(row), float(col))


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "pick-place",
        help="pick the block under one pixel and place it at another (lab 6.4.3)",
        description="Lab 6.4.3 on one camera frame: the block under --pick is gripped by its centroid's world "
        "point and set down at the world point under --place, then soft home. On the simulator by default.",
    )
    p.add_argument("--pick", type=_pixel, required=True, metavar="R,C", help="a pixel on the block to pick")
    p.add_argument("--place", type=_pixel, required=True, metavar="R,C", help="the pixel of a free spot")
    p.add_argument("--pick-level", type=int, default=1, metavar="N",
                   help="the picked block's level in a stack (1 = on the table, the default)")
    p.add_argument("--calibration", metavar="FILE",
                   help="the calibration file (TOML); default: the one in the user config folder")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run_pick_place)


def _load_calibration(path: str | None):
    from vision.calibration.file import default_calibration_path, load_calibration

    if path is None:
        default = default_calibration_path()
        if not default.exists():
            raise CliError(
                f"pick-place: no calibration at {default}: make one with `rhino-lab calibrate world --pairs "
                f"FILE.csv --out {default}` (or the calibration wizard in the app), or give --calibration FILE; "
                "nothing was moved")
        path = str(default)
    try:
        cal = load_calibration(path)
        if cal.world is None:
            raise CliError(f"pick-place: {path} holds no pixel -> world model (only intrinsics): calibrate the "
                           "table first with `rhino-lab calibrate world`; nothing was moved")
    except RhinoError as exc:
        raise CliError(f"pick-place: {exc}; nothing was moved") from None
    return cal


def _inside(what: str, rc: tuple[float, float], shape) -> None:
    rows, cols = shape[:2]
    r, c = rc
    if not (0 <= r <= rows - 1 and 0 <= c <= cols - 1):
        raise CliError(f"pick-place: {what} pixel ({r:g}, {c:g}) is outside the image ({rows} x {cols} pixels: "
                       f"rows 0..{rows - 1}, cols 0..{cols - 1}); nothing was moved")


def _world(cal, rc) -> tuple[float, float]:
    x, y = cal.image_to_world(float(rc[0]), float(rc[1]))
    return (float(x), float(y))


def _world_rc(cal, row: float, col: float) -> tuple[float, float]:
    return _world(cal, (row, col))


def run_pick_place(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.lab_session import cli_session, cli_settings, port_url
    from app.cli.signals import Interrupted, exit_status, say
    from app.cli.sim_cmds import synthetic_frame
    from app.lab.headless import WAIT_STEP_S, own_simulator
    from rhino.sim import forget_simulator
    from rhino.tasks.pick_checks import check_pick_level, check_place, check_request, level_under
    from rhino.tasks.pick_place import check_reach
    from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS
    from rhino.topics.vision_messages import CameraFrame, DetectedObject, VisionObjects
    from vision.pick_rule import NotABlock, pick_place_request
    from vision.pipeline import VisionParams, analyze

    cal = _load_calibration(args.calibration)
    # The calibration's frame size: a pixel outside it is refused before a simulator opens.
    _inside("the --pick", args.pick, (cal.rows_px, cal.cols_px))
    _inside("the --place", args.place, (cal.rows_px, cal.cols_px))
    config = ctx.config
    if args.port is not None and not args.port.startswith("rhinosim://"):
        raise CliError("pick-place: on a real robot the camera frame comes from the app's Vision pane; "
                       "headless pick-place runs on the simulator (leave out --port)")
    url = port_url(args)
    own_sim = own_simulator(config, cli_settings(args))  # the session's own: forgotten when it ends
    try:
        sim = own_sim
        if sim is None:
            from rhino.sim import get_simulator

            sim = get_simulator(url)
        image, view = synthetic_frame(config, sim)
        result = analyze(image, VisionParams(roi_rc=view.board_roi_rc(), color_mode=True))
        _inside("the --pick", args.pick, image.shape)
        _inside("the --place", args.place, image.shape)
        # The one rule by which a pixel becomes a request (vision/pick_rule.py), as in the app.
        to_world = partial(_world_rc, cal)
        try:
            pick = pick_place_request("pick", *args.pick, result.objects, to_world, cal.block_top_cm,
                                      object_at=result.object_at, level=args.pick_level)
        except NotABlock as exc:
            raise CliError(f"pick-place: {exc}; nothing was moved") from None
        target = next((o for o in result.objects if o.id == pick.object_id), None)
        pick_rc = (pick.row, pick.col)
        pick_xy = (pick.x_cm, pick.y_cm)
        place = replace(pick_place_request("place", *args.place, result.objects, to_world, cal.block_top_cm),
                        occupied_world_cm=pick.occupied_world_cm)  # the place keeps clear of the same blocks
        place_xy = (place.x_cm, place.y_cm)
        # Every check before anything moves (the place as if the block were held).
        problem = (check_request(pick) or check_request(place)
                   or (None if target is not None else
                       f"pick refused: no object at pixel ({args.pick[0]:g}, {args.pick[1]:g}): give a pixel on a "
                       f"block (`rhino-lab --camera synthetic vision` lists them)")
                   or check_pick_level(pick, level_under(sim.ground_truth().blocks, *pick_xy,
                                                         config.scene.block_size_cm))
                   or check_reach(config, pick, cal.block_top_cm)
                   or check_place(place, holding=True, busy=None, estopped=False,
                                  block_size_cm=cal.block_top_cm)
                   or check_reach(config, place, cal.block_top_cm))
        if problem is not None:
            raise CliError(f"pick-place: {problem}; nothing was moved")
    except RhinoError as exc:
        if own_sim is not None:
            forget_simulator(own_sim.name)
        raise CliError(f"pick-place: {exc}; nothing was moved") from None
    except CliError:
        if own_sim is not None:
            forget_simulator(own_sim.name)
        raise
    outcomes: dict[str, object] = {}
    command = f"pick-place --pick {args.pick[0]:g},{args.pick[1]:g} --place {args.place[0]:g},{args.place[1]:g}"
    with cli_session(ctx, config, command=command, source="pick_place", busy="a pick and place",
                     failed=lambda exc: f"pick-place: {exc}; nothing was moved", simulator=own_sim,
                     pick_place=True, calibration=cal) as opened:
        lab, watch = opened.lab, opened.watch
        lab.bus.publish(CAMERA_IMAGE, CameraFrame(image, captured=True))
        lab.bus.publish(VISION_OBJECTS, VisionObjects(tuple(
            DetectedObject(o.id, *o.centroid_rc, o.area_px, world_xy_cm=_world(cal, o.centroid_rc))
            for o in result.objects), result.threshold))
        for req in (pick, place):
            if watch.signum is not None:
                break
            lab.submit_pick_place(req)  # on /vision/pick_place: the session's PickPlace runs it (lab 6.4.3 step 2)
            try:
                while (final := lab.wait_pick_place(WAIT_STEP_S)) is None:
                    pass
            except Interrupted:
                lab.pick_place_control("stop")
                final = lab.wait_pick_place(10)
            outcomes[req.kind] = final
            if final is None or final.state != "done":
                break
    placed = outcomes.get("place")
    final_xyz = getattr(placed, "final_world_cm", None) if placed is not None else None
    payload = {
        "picked": {"object_id": target.id, "pixel_rc": [round(v, 3) for v in pick_rc],
                   "world_cm": [round(v, 4) for v in pick_xy]},
        "placed": {"pixel_rc": list(args.place), "world_cm": [round(v, 4) for v in place_xy]},
        "block_final_world_cm": [round(v, 4) for v in final_xyz] if final_xyz is not None else None,
        "place_outcome": getattr(placed, "message", None),
    }
    ok = placed is not None and placed.state == "done"
    if not ok:
        last = placed or outcomes.get("pick")
        why = getattr(last, "message", "") or "stopped before the run began"
        if watch.signum is not None:
            payload["error"] = f"pick-place: {watch.name}: stopped the arm ({why})"
            ctx.emit(payload, "") if ctx.json else say(payload["error"])
            return exit_status(watch.signum)
        payload["error"] = f"pick-place: {why}"
        if ctx.json:
            ctx.emit(payload, "")
        else:
            print(f"rhino-lab: {printable(payload['error'])}", file=sys.stderr)
        return 2
    p, q = payload["picked"], payload["placed"]
    text = [
        f"picked object {p['object_id']} at pixel ({p['pixel_rc'][0]:.1f}, {p['pixel_rc'][1]:.1f}) = "
        f"({p['world_cm'][0]:.2f}, {p['world_cm'][1]:.2f}) cm (world, on the block-top plane)",
        f"placed at pixel ({q['pixel_rc'][0]:g}, {q['pixel_rc'][1]:g}) = ({q['world_cm'][0]:.2f}, "
        f"{q['world_cm'][1]:.2f}) cm",
        f"place done: {printable(placed.message)}",  # what was checked: "within ..." or "not verified"
    ]
    if final_xyz is not None:
        text.append("the block now stands at ({:.2f}, {:.2f}, {:.2f}) cm (the simulator's truth)".format(*final_xyz))
    return ctx.emit(payload, "\n".join(text))
