"""Starting the terminal app: one `make_app()` for the CLI and the tests.

The lab session (app/lab/session.py) the app drives is made here, from the
robot config, the controller (the simulator unless a port is given) and the
settings, and handed to the app. The
command line's side (`rhino-lab`, `rhino-lab replay FILE`) is in
`app/cli/app_cmd.py`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from app.lab.session import LabSession
from app.lab.settings import AppSettings, open_robot
from app.rhino_app import RhinoLabApp
from app.safe_text import markup_plain
from rhino.config import RobotConfig
from rhino.controller import Controller

if TYPE_CHECKING:
    from app.lab.remote import RemoteStation


def make_app(
    config: RobotConfig,
    settings: AppSettings | None = None,
    controller: Controller | None = None,
    replay: Path | None = None,
    remote: RemoteStation | None = None,
) -> RhinoLabApp:
    """The app for a robot config; opens the controller unless one is given.

    With `replay`, the app shows that recording instead of a robot; with `remote`, a station
    of the lab room watched from the classroom, live and read-only (app/lab/remote.py): no
    controller is opened and nothing is recorded here.
    """
    settings = settings or AppSettings()
    if remote is not None:
        settings = replace(settings, record=False)  # the station records itself
    elif replay is None:
        controller = controller or open_robot(config, settings)
    # RecordingError (a bad replay file) or RhinoError here, before the app runs.
    lab = LabSession(config, settings, controller, replay, remote, plain=markup_plain)  # outside text escaped
    return RhinoLabApp(lab)
