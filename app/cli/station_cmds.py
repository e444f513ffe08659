"""`rhino-lab station [--demo hanoi|idle]`: a headless station of a lab room, until Ctrl-C
(registered with the lab room's other commands in app/cli/lab_cmds.py).

The arm stays connected and its session recorded; with `--station NAME
--zenoh ENDPOINT` it is published to the lab room. `--demo hanoi` (on the
simulator, the default) moves the Tower of Hanoi from base 1 to base 3 and
back, again and again: a room of stations that do something, for a
classroom to watch (and the lab-room benchmark's load). An e-stop, from the
classroom or a signal, stops the arm; it stays stopped until the command ends
(the e-stop clears only at the station: end it and start again).
"""

from __future__ import annotations

import argparse
import sys
import threading
from dataclasses import replace

from app.cli.context import CliContext, CliError
from rhino.errors import RhinoError

DEMO_BLOCKS = 3


def camera_thread(source, bus, rate_hz: float, ended: threading.Event) -> threading.Thread:
    """Frames of `source` on `bus` at `rate_hz` until `ended` (a headless station's camera: the
    network's thumbnails and the recording's frames; the app's own camera runs at 10 Hz)."""
    from rhino.topics.bus import CAMERA_IMAGE
    from rhino.topics.vision_messages import CameraFrame

    def run() -> None:
        try:
            while not ended.wait(1.0 / rate_hz):
                frame = source.read()
                if frame is not None:
                    bus.publish(CAMERA_IMAGE, CameraFrame(frame.image, "camera"))
        finally:
            source.close()

    thread = threading.Thread(target=run, name="station-camera", daemon=True)
    thread.start()
    return thread


def run_station(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.lab_session import cli_session, port_url
    from app.cli.live_cmds import session_controls
    from app.cli.signals import exit_status, say
    from app.lab.headless import WAIT_STEP_S
    from rhino.tasks.hanoi_bases import default_bases, resolve_positions

    if args.demo == "hanoi" and args.port is not None and not args.port.startswith("rhinosim://"):
        raise CliError("station --demo hanoi runs on the simulator only (a real arm's bases must be taught: "
                       "use `hanoi --bases FILE`)")
    config = ctx.config
    if args.port is None:
        scene = replace(config.scene, tower_start_base=1, tower_block_count=DEMO_BLOCKS)
        config = replace(config, scene=scene)
    else:
        port_url(args)  # a bad --port is refused before anything is opened
    try:
        positions = resolve_positions(default_bases(config.scene), config, DEMO_BLOCKS)
    except RhinoError as exc:
        raise CliError(f"station: {exc}; nothing was moved") from None
    ended = threading.Event()

    def controls(lab):
        def estop() -> None:  # the classroom's e-stop: the arm halted, the demo's run stopped
            lab.estop()
            lab.robot.hanoi_control("stop")

        return replace(session_controls(lab, lambda: "the station's demo"), estop=estop)

    with cli_session(ctx, config, command=f"station --demo {args.demo}", source="station", controls=controls,
                     also_stop=ended.set, failed=lambda exc: f"station: {exc}; nothing was moved") as opened:
        lab, watch = opened.lab, opened.watch
        service = lab.robot.service
        if opened.simulator is not None and getattr(args, "camera", None) != "off":
            from app.network.lab_net import THUMBNAIL_HZ
            from vision.sim_view import SimulatedView
            from vision.sources import SyntheticCamera

            rate_hz = getattr(args, "station_camera_hz", None) or THUMBNAIL_HZ
            camera_thread(SyntheticCamera(SimulatedView(opened.simulator, config).scene), lab.bus, rate_hz, ended)
        start, destination = 1, 3
        while not ended.is_set():
            if args.demo == "idle" or service.estopped:
                ended.wait(0.2)
                continue
            # Listed as the app lists a run: a watched station's (and a replay's) Hanoi pane shows it.
            runner = lab.run_hanoi(positions, DEMO_BLOCKS, start, destination)
            while not (state := runner.wait(timeout=WAIT_STEP_S)).finished:
                pass
            if state.state == "done":
                start, destination = destination, start
            elif not service.estopped and not ended.is_set():
                say(f"station: the demo stopped: {state.message}")
                break
            if service.estopped and not ended.is_set():
                say("station: e-stopped; the arm stays stopped until this command ends (Ctrl-C)")
        ended.set()  # the camera's thread ends with the session
    if watch.signum is not None:
        return exit_status(watch.signum)
    print("rhino-lab: station ended", file=sys.stderr)
    return 0
