"""Starting the terminal app: one `make_app()` for the CLI and the tests.

Everything the app drives is made here and passed in: the robot config, the
controller (the simulator unless a port is given) and the settings.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rhino.config import RobotConfig

if TYPE_CHECKING:
    from app.cli.context import CliContext
    from app.rhino_app import RhinoLabApp
    from rhino.controller import Controller


@dataclass(frozen=True)
class AppSettings:
    """How the app reaches its robot and where it records."""

    port_url: str | None = None  # None: the built-in simulator
    protocol: str = "mark3"
    sim_clock: str = "real"
    record_dir: Path | None = None  # None: the user data folder
    record: bool = True
    poll_s: float = 0.1
    # The Vision pane's camera: "synthetic" (the simulator's world), a device
    # index or path, an image folder, an image, a video, a recording; "off": none.
    camera: str = "synthetic"

    @property
    def robot_label(self) -> str:
        if self.port_url is None or self.port_url.startswith("rhinosim://"):
            return f"simulator ({self.protocol})"
        return f"{self.port_url} ({self.protocol})"


def robot_url(port_url: str | None, sim_clock: str) -> str:
    """The port to open: `port_url`, or the simulator; a simulator gets the clock asked
    for unless its URL names one (the protocol is added when it is opened).

    >>> robot_url(None, "fast"), robot_url("rhinosim://lab?protocol=mark4", "real")
    ('rhinosim://?clock=fast', 'rhinosim://lab?protocol=mark4&clock=real')
    """
    url = port_url or "rhinosim://"
    if url.startswith("rhinosim://") and "clock=" not in url:
        url += ("&" if "?" in url else "?") + f"clock={sim_clock}"
    return url


def controller_url(settings: AppSettings) -> str:
    return robot_url(settings.port_url, settings.sim_clock)


def open_robot(config: RobotConfig, settings: AppSettings) -> Controller:
    from rhino.controller import open_controller

    return open_controller(controller_url(settings), settings.protocol, config)


def make_app(
    config: RobotConfig,
    settings: AppSettings | None = None,
    controller: Controller | None = None,
    replay: Path | None = None,
) -> RhinoLabApp:
    """The app for a robot config; opens the controller unless one is given.

    With `replay`, the app shows that recording instead of a robot.
    """
    from app.rhino_app import RhinoLabApp

    settings = settings or AppSettings()
    if replay is None:
        controller = controller or open_robot(config, settings)
    return RhinoLabApp(config=config, settings=settings, controller=controller, replay_path=replay)


def settings_from_args(ctx: CliContext) -> AppSettings:
    args = ctx.args
    record_dir = getattr(args, "record_dir", None)
    return AppSettings(
        port_url=getattr(args, "port", None),
        protocol=getattr(args, "protocol", None) or "mark3",
        sim_clock=getattr(args, "sim_clock", None) or "real",
        record_dir=Path(record_dir) if record_dir else None,
        record=not getattr(args, "no_record", False),
        camera=getattr(args, "camera", None) or "synthetic",
    )


def run_app(ctx: CliContext, replay: Path | None = None) -> int:
    from app.cli.context import CliError
    from recordings.errors import RecordingError
    from rhino.errors import RhinoError

    settings = settings_from_args(ctx)
    try:
        app = make_app(ctx.config, settings, replay=replay)
    except RecordingError as exc:
        raise CliError(f"cannot replay: {exc}") from None
    except RhinoError as exc:
        raise CliError(f"cannot open the robot at {controller_url(settings)}: {exc}") from None
    from app.cli.signals import exit_app_on_signals

    exit_app_on_signals(app)  # SIGTERM/SIGHUP quit as q does: the arm stopped, the recording finished
    app.run()
    if app.exit_message:
        print(app.exit_message)
    return app.return_code or 0
