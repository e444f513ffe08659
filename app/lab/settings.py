"""How the app reaches its robot and where it records: settings apart from the UI.

Plain Python (nothing from textual, nothing else from `app`), so the CLI, the
app and the tests can all import it without pulling in the other.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rhino.config import RobotConfig
    from rhino.controller import Controller


@dataclass(frozen=True)
class AppSettings:
    """How the app reaches its robot and where it records.

    >>> AppSettings().robot_label, AppSettings(port_url="/dev/ttyUSB0").robot_label
    ('simulator (mark3)', '/dev/ttyUSB0 (mark3)')
    """

    port_url: str | None = None  # None: the built-in simulator
    protocol: str = "mark3"
    sim_clock: str = "real"
    record_dir: Path | None = None  # None: the user data folder
    record: bool = True
    poll_s: float = 0.1
    # The Vision pane's camera: "synthetic" (the simulator's world), a device
    # index or path, an image folder, an image, a video, a recording; "off": none.
    camera: str = "synthetic"
    # The pixels -> world calibration (lab 6) loaded at start; None: the default
    # file in the user config folder (no file there: no calibration).
    calibration_path: Path | None = None

    @property
    def robot_label(self) -> str:
        if self.port_url is None or self.port_url.startswith("rhinosim://"):
            return f"simulator ({self.protocol})"
        return f"{self.port_url} ({self.protocol})"

    @property
    def controller_url(self) -> str:
        """The port these settings open (see `robot_url`)."""
        return robot_url(self.port_url, self.sim_clock)


def robot_url(port_url: str | None, sim_clock: str) -> str:
    """The port to open: `port_url`, or the simulator; a simulator gets the clock asked
    for unless its URL names one (the protocol is added when it is opened).

    >>> robot_url(None, "fast"), robot_url("rhinosim://lab?protocol=mark4", "real")
    ('rhinosim://?clock=fast', 'rhinosim://lab?protocol=mark4&clock=real')
    """
    url = "rhinosim://" if port_url is None else port_url
    if url.startswith("rhinosim://"):
        from rhino.sim.urlhandlers.protocol_rhinosim import with_options

        url = with_options(url, replace=False, clock=sim_clock)
    return url


def open_robot(config: RobotConfig, settings: AppSettings) -> Controller:
    """The controller the settings name (RhinoError when it cannot be opened)."""
    from rhino.controller import open_controller

    return open_controller(settings.controller_url, settings.protocol, config)
