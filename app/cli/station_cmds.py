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
    from rhino.topics.messages import CameraFrame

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
    from app.cli.controller_cmds import _port_url
    from app.cli.live_cmds import service_controls
    from app.cli.recording_session import record_session
    from app.cli.signals import SignalStop, exit_status, say
    from app.lab.session_bus import recorded_service
    from rhino.controller import open_controller
    from rhino.sim import create_simulator, forget_simulator
    from rhino.tasks.hanoi_bases import default_bases, resolve_positions
    from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
    from rhino.tasks.hanoi_runner import HanoiRunner
    from rhino.topics.bus import PROGRAM
    from rhino.topics.messages import RunListing

    if args.demo == "hanoi" and args.port is not None and not args.port.startswith("rhinosim://"):
        raise CliError("station --demo hanoi runs on the simulator only (a real arm's bases must be taught: "
                       "use `hanoi --bases FILE`)")
    config = ctx.config
    own_sim = None
    if args.port is None:
        scene = replace(config.scene, tower_start_base=1, tower_block_count=DEMO_BLOCKS)
        config = replace(config, scene=scene)
        own_sim = create_simulator(config, clock=args.sim_clock)
        url = own_sim.url(args.protocol)
    else:
        url = _port_url(args)
    try:
        controller = open_controller(url, args.protocol, config)
        positions = resolve_positions(default_bases(config.scene), config, DEMO_BLOCKS)
    except RhinoError as exc:
        if own_sim is not None:
            forget_simulator(own_sim.name)
        raise CliError(f"station: {exc}; nothing was moved") from None
    session, service = recorded_service(controller, config, args.protocol, "station")
    ended = threading.Event()
    runners: list[HanoiRunner] = []

    def stop_all() -> None:
        ended.set()
        for runner in runners:
            runner.stop()

    def estop() -> None:
        service.estop()
        for runner in runners:
            runner.stop()

    controls = service_controls(service, lambda: "the station's demo")
    controls = replace(controls, estop=estop)
    watch = SignalStop(stop_all)
    try:
        with watch, record_session(ctx, session.bus, protocol=args.protocol, port=args.port or "simulator",
                                   command=f"station --demo {args.demo}", controls=controls):
            service.start()
            if controller.simulator is not None and getattr(args, "camera", None) != "off":
                from app.network.lab_net import THUMBNAIL_HZ
                from vision.sim_view import SimulatedView
                from vision.sources import SyntheticCamera

                rate_hz = getattr(args, "station_camera_hz", None) or THUMBNAIL_HZ
                camera_thread(SyntheticCamera(SimulatedView(controller.simulator, config).scene), session.bus,
                              rate_hz, ended)
            start, destination = 1, 3
            while not ended.is_set():
                if args.demo == "idle" or service.estopped:
                    ended.wait(0.2)
                    continue
                runner = HanoiRunner(service, positions, DEMO_BLOCKS, start, destination,
                                     lambda state: session.bus.publish(PROGRAM, state.program_run()))
                runners[:] = [runner]
                # Listed as the app lists a run: a watched station's (and a replay's) Hanoi pane shows it.
                session.run_listing(RunListing("hanoi", HANOI_NAME, (), DEMO_BLOCKS, start, destination))
                runner.start()
                while not (state := runner.wait(timeout=0.1)).finished:
                    pass
                if state.state == "done":
                    start, destination = destination, start
                elif not service.estopped and not ended.is_set():
                    say(f"station: the demo stopped: {state.message}")
                    break
                if service.estopped and not ended.is_set():
                    say("station: e-stopped; the arm stays stopped until this command ends (Ctrl-C)")
    finally:
        service.close()
        if own_sim is not None:
            forget_simulator(own_sim.name)
    if watch.signum is not None:
        return exit_status(watch.signum)
    print("rhino-lab: station ended", file=sys.stderr)
    return 0
