"""`rhino-lab sim scene [--lab6] [--json]`: the simulated world's truth, to check a calibration against.

Prints every block of a fresh simulator (its id and the centre of its bottom
face, world cm) and the synthetic camera's six parameters (appendix C.3) and
image size, and what the config's [camera] section adds to its picture (the
arm's shadow, a cable, uneven light, glare, JPEG). `sim` itself (`sim --pty`) lives in controller_cmds; this adds
`scene` below it. Also the one frame of the synthetic camera that `vision`
and `pick-place` read when no image is given (`synthetic_frame`).
"""

from __future__ import annotations

import argparse

from app.cli.context import CliContext, CliError

FRAME_SEED = 0  # the one frame's sensor noise: the same every run


def register(subparsers: argparse._SubParsersAction) -> None:
    sim = subparsers.choices["sim"]  # made by controller_cmds (sim --pty)
    below = sim.add_subparsers(dest="sim_command", metavar="WHAT")
    p = below.add_parser(
        "scene",
        help="the simulated world's truth: blocks (world cm) and the synthetic camera's parameters",
        description="Where every block of a fresh simulator stands (the centre of its bottom face, world "
        "cm) and the synthetic camera's calibration (appendix C.3: beta, theta, T_x, T_y, the principal "
        "point, the image size), so a calibration can be checked against the truth; also what the config's "
        "[camera] section adds to the picture (arm_shadow, cable, light_corner_gain, glare, jpeg_quality).",
    )
    p.add_argument("--lab6", action="store_true",
                   help="the blocks as the world wizard's set-out (L) places them for lab 6's steps: "
                   "the second single block on the first's line parallel to the world y axis")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run_scene)


def simulated_view(config, simulator):
    from vision.sim_view import SimulatedView

    return SimulatedView(simulator, config)


def synthetic_frame(config, simulator=None):
    """(image, view): one frame of the synthetic camera over `simulator` (a fresh one at its start)."""
    from rhino.sim import create_simulator, forget_simulator
    from vision.sources import SyntheticCamera

    own = simulator is None
    sim = create_simulator(config, clock="fast") if own else simulator
    try:
        view = simulated_view(config, sim)
        image = SyntheticCamera(view.scene, seed=FRAME_SEED).read().image
    finally:
        if own:
            forget_simulator(sim.name)
    return image, view


def clutter_payload(camera_config) -> dict:
    """What the synthetic camera adds to its picture, from the config's [camera] section."""
    return {
        "arm_shadow": camera_config.arm_shadow,
        "cable": camera_config.cable,
        "light_corner_gain": camera_config.light_corner_gain,
        "glare": camera_config.glare,
        "jpeg_quality": camera_config.jpeg_quality,
    }


def clutter_text(clutter: dict) -> str:
    """One line for `sim scene`: the clutter that is on, or that there is none.

    >>> clutter_text({"arm_shadow": True, "cable": False, "light_corner_gain": 0.5, "glare": True,
    ...               "jpeg_quality": 0})
    "clutter: the arm's shadow, uneven light (darkest corner at 50 %), glare on every block"
    """
    parts = []
    if clutter["arm_shadow"]:
        parts.append("the arm's shadow")
    if clutter["cable"]:
        parts.append("a cable across the table")
    if clutter["light_corner_gain"] < 1.0:
        parts.append(f"uneven light (darkest corner at {clutter['light_corner_gain']:.0%})".replace("%", " %"))
    if clutter["glare"]:
        parts.append("glare on every block")
    if clutter["jpeg_quality"]:
        parts.append(f"JPEG frames (quality {clutter['jpeg_quality']})")
    return "clutter: " + (", ".join(parts) if parts else "none (the config's [camera] section can add some)")


def scene_payload(truth, camera, camera_config=None) -> dict:
    """The JSON of `sim scene`: blocks (id, world_cm), the camera (appendix C.3 names), the clutter."""
    from rhino.config.sections import CameraConfig

    return {
        "blocks": [{"id": b.block_id, "world_cm": [round(float(v), 6) for v in b.position_world_cm]}
                   for b in truth.blocks],
        "camera": {
            "beta_px_per_cm": camera.beta_px_per_cm,
            "theta_deg": camera.theta_deg,
            "tx_cm": round(camera.tx_cm, 6),
            "ty_cm": round(camera.ty_cm, 6),
            "origin_rc": [camera.origin_row_px, camera.origin_col_px],
            "rows_px": camera.rows_px,
            "cols_px": camera.cols_px,
        },
        "clutter": clutter_payload(camera_config or CameraConfig()),
    }


def set_out_lab6(sim, scene) -> str:
    """The fresh simulator's blocks set out for lab 6 (`rhino.sim.lab6`), as the wizard's L does;
    why not, or ""."""
    from rhino.sim.lab6 import lab6_single_blocks

    singles = lab6_single_blocks(scene)
    if isinstance(singles, str):
        return singles
    return sim.reset_scene(scene.tower_start_base, scene.tower_block_count, singles) or ""


def run_scene(args: argparse.Namespace, ctx: CliContext) -> int:
    from rhino.sim import create_simulator, forget_simulator

    sim = create_simulator(ctx.config, clock="fast")
    try:
        if args.lab6:
            problem = set_out_lab6(sim, ctx.config.scene)
            if problem:
                raise CliError(f"sim scene --lab6: {problem}")
        payload = scene_payload(sim.ground_truth(), simulated_view(ctx.config, sim).camera, ctx.config.camera)
    finally:
        forget_simulator(sim.name)
    cam = payload["camera"]
    lines = ["blocks (centre of the bottom face, world cm):"]
    lines += [f"  {b['id']:10} ({b['world_cm'][0]:7.2f}, {b['world_cm'][1]:7.2f}, {b['world_cm'][2]:6.2f})"
              for b in payload["blocks"]]
    lines += [
        f"camera: {cam['rows_px']}x{cam['cols_px']} pixels, looking straight down (appendix C.3)",
        f"  beta = {cam['beta_px_per_cm']} px/cm, theta = {cam['theta_deg']} deg, "
        f"T_x = {cam['tx_cm']:.4f} cm, T_y = {cam['ty_cm']:.4f} cm, "
        f"(O_r, O_c) = ({cam['origin_rc'][0]}, {cam['origin_rc'][1]})",
        clutter_text(payload["clutter"]),
    ]
    return ctx.emit(payload, "\n".join(lines))
