"""Serial drivers for the Rhino's Mark III and Mark IV controllers.

>>> from rhino.config import load_default_config
>>> arm = open_controller("rhinosim://?clock=fast", "mark4", load_default_config())
>>> arm.move_to({"F": 100}); arm.status().counts["F"]
100
>>> arm.close()

`open_controller(url, protocol, config)` opens any pyserial URL (a device
path, `socket://`, `rfc2217://`, `loop://`, `rhinosim://`) with the serial
settings of its protocol (`config.controller.line(protocol)`: 9600 baud 7E2,
the Mark IV with RTS/CTS) and returns a connected `Controller`. Importing this package registers the
`rhinosim://` handler (the module itself loads only when such a URL is opened).
"""

from __future__ import annotations

import rhino.sim.urlhandlers  # noqa: E402, F401 - registers rhinosim:// with pyserial
from rhino.config import RobotConfig
from rhino.config.sections import PROTOCOLS
from rhino.controller.base import Controller, ControllerStatus, limit_problems
from rhino.controller.errors import (
    ControllerError,
    DeviceLost,
    LimitRefused,
    MotorStalled,
    ProtocolError,
    Stopped,
    Timeout,
)
from rhino.controller.ports import PortUrlError, check_port_url, open_port


def controller_class(protocol: str) -> type[Controller]:
    if protocol == "mark3":
        from rhino.controller.mark3 import Mark3Controller

        return Mark3Controller
    if protocol == "mark4":
        from rhino.controller.mark4 import Mark4Controller

        return Mark4Controller
    raise ControllerError(f'unknown controller protocol "{protocol}": expected {" or ".join(PROTOCOLS)}')


def open_controller(url: str, protocol: str, config: RobotConfig) -> Controller:
    """Open the port and connect; the caller closes it (or reconnects by calling again)."""
    cls = controller_class(protocol)
    port = open_port(url, protocol, config)
    controller = cls(port, config)
    try:
        controller.connect()
    except BaseException:
        controller.close()
        raise
    return controller


__all__ = [
    "Controller",
    "ControllerError",
    "ControllerStatus",
    "DeviceLost",
    "LimitRefused",
    "MotorStalled",
    "PortUrlError",
    "ProtocolError",
    "Stopped",
    "Timeout",
    "controller_class",
    "limit_problems",
    "open_controller",
    "check_port_url",
    "open_port",
]
