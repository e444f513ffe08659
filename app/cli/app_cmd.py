"""`rhino-lab` (or `rhino-lab app`) and `rhino-lab replay FILE`: the terminal app.

The command line becomes `AppSettings` here; `app.main.make_app` builds the
app from them (imported when the app is run, so the headless commands never
load textual).
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from app.cli.context import CliContext, CliError, printable
from app.lab.settings import AppSettings


def add_calibration_option(parser: argparse.ArgumentParser, suppress: bool = False) -> None:
    """`--calibration FILE` for the app (`rhino-lab [app]`): the file loaded at start.

    Not a global option: `vision` and `pick-place` have their own `--calibration`.
    """
    parser.add_argument(
        "--calibration", metavar="FILE", **({"default": argparse.SUPPRESS} if suppress else {}),
        help="the app's pixels -> world calibration (TOML, lab 6); default: calibration.toml in the "
        "user config folder, if there is one (a file that does not load is shown in the Vision pane)",
    )


def settings_from_args(ctx: CliContext) -> AppSettings:
    args = ctx.args
    record_dir = getattr(args, "record_dir", None)
    calibration = getattr(args, "calibration", None)
    return AppSettings(
        port_url=getattr(args, "port", None),
        protocol=getattr(args, "protocol", None) or "mark3",
        sim_clock=getattr(args, "sim_clock", None) or "real",
        record_dir=Path(record_dir) if record_dir else None,
        record=not getattr(args, "no_record", False),
        camera=getattr(args, "camera", None) or "synthetic",
        calibration_path=Path(calibration).expanduser() if calibration else None,
    )


def run_app(ctx: CliContext, replay: Path | None = None) -> int:
    from app.main import make_app
    from recordings.errors import RecordingError
    from rhino.errors import RhinoError

    settings = settings_from_args(ctx)
    if replay is not None and getattr(ctx.args, "station", None):
        raise CliError("--station: a replay is not a station (it drives no robot); give --station to the app "
                       "or a robot command")
    from app.cli.station_session import check_station_options

    check_station_options(ctx)  # before the app opens the robot or records anything
    try:
        app = make_app(ctx.config, settings, replay=replay)
    except RecordingError as exc:
        raise CliError(f"cannot replay: {exc}") from None
    except RhinoError as exc:
        raise CliError(f"cannot open the robot at {settings.controller_url}: {exc}") from None
    from app.cli.live_cmds import app_controls, live_session
    from app.cli.signals import exit_app_on_signals

    exit_app_on_signals(app)  # SIGTERM/SIGHUP quit as q does: the arm stopped, the recording finished
    from app.widgets import pixel_view

    pixel_view.detect()  # asks the terminal for image support: before Textual reads stdin
    from app.cli.station_session import station_session

    controls = app_controls(app)

    def recording_name() -> str:
        recording = app.session.recording
        return recording.label if recording is not None else ""

    def station_log(text: str, level: str) -> None:
        """A remote e-stop, taken or refused: in the Log pane (and the recording) and a notice.
        From Zenoh's thread: call_from_thread waits for the UI, so a thread of its own."""
        import threading

        from app.safe_text import shown

        def show() -> None:  # the sender's name came from the network
            app.main_screen.log_line(shown(text), level)
            app.main_screen.notify(shown(text), title="lab room", severity="error" if "e-stop from" in text else "warning")

        threading.Thread(target=lambda: app.call_from_thread(show), daemon=True, name="station-log").start()

    with live_session(ctx, app.session.bus, controls), station_session(
        ctx, app.session.bus, robot=settings.robot_label, estop=lambda sender: controls.estop(),
        recording=recording_name, log=station_log,
    ):
        app.run()
    if app.exit_message:
        # The terminal may be gone (a dropped SSH session): the recording is finished all the same.
        with contextlib.suppress(OSError, ValueError):
            print(printable(app.exit_message))
    return app.return_code or 0
