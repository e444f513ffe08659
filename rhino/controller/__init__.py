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

import serial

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
from rhino.controller.ports import PortUrlError, check_port_url, describe_open_error

try:  # pyserial lets a refused tcsetattr through as termios.error
    import termios

    _TERMIOS_ERRORS: tuple[type[Exception], ...] = (termios.error,)
except ImportError:  # pragma: no cover - not POSIX
    _TERMIOS_ERRORS = ()
# What opening a port can raise: each is told as the port being lost.
_OPEN_ERRORS: tuple[type[Exception], ...] = (serial.SerialException, OSError, ValueError, KeyError, *_TERMIOS_ERRORS)



def controller_class(protocol: str) -> type[Controller]:
    if protocol == "mark3":
        from rhino.controller.mark3 import Mark3Controller

        return Mark3Controller
    if protocol == "mark4":
        from rhino.controller.mark4 import Mark4Controller

        return Mark4Controller
    raise ControllerError(f'unknown controller protocol "{protocol}": expected {" or ".join(PROTOCOLS)}')


def open_port(url: str, protocol: str, config: RobotConfig):
    """The pyserial port with the line settings of `protocol` (`config.controller.line`).

    The URL is checked first (`rhino.controller.ports`): a bad one raises
    PortUrlError saying what a valid one looks like, and nothing is opened.
    """
    check_port_url(url, protocol)
    if url.startswith("rhinosim://"):
        from rhino.sim.urlhandlers.protocol_rhinosim import with_options

        url = _ensure_simulator(with_options(url, protocol=protocol), config)
    try:
        return serial.serial_for_url(
            url,
            **config.controller.line(protocol).pyserial_options(),
            timeout=config.controller.reply_timeout_s,
            write_timeout=2.0,
        )
    except _OPEN_ERRORS as exc:
        raise DeviceLost(describe_open_error(url, exc)) from None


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


def _ensure_simulator(url: str, config: RobotConfig) -> str:
    """The URL of a simulator running this config (made now if the URL names none yet)."""
    from rhino.sim import create_simulator, get_simulator
    from rhino.sim.urlhandlers.protocol_rhinosim import parse_url

    options = parse_url(url)  # checked already by check_port_url
    if options.name and get_simulator(options.name) is not None:
        return url
    sim = create_simulator(config, name=options.name, clock=options.clock)
    _, _, query = url.partition("?")
    return f"rhinosim://{sim.name}" + (f"?{query}" if query else "")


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
