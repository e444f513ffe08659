"""A controller port: its URL checked before anything is opened (the CLI and the app), then opened.

`open_port` opens a checked URL with the line settings of its protocol; a
controller's reconnect opens its port again through it.

pyserial's own messages for a bad URL are its internals (`'<=' not supported
between 'int' and 'NoneType'` for `socket://`); these say what is wrong and
what a valid one looks like.

>>> check_port_url("socket://localhost:7777")
>>> check_port_url("socket://")
Traceback (most recent call last):
rhino.controller.ports.PortUrlError: socket://: expected socket://HOST:PORT, e.g. socket://localhost:7777
>>> check_port_url("rfc2217://host:99999")
Traceback (most recent call last):
rhino.controller.ports.PortUrlError: rfc2217://host:99999: port must be 1-65535
"""

from __future__ import annotations

import errno
import math
import os
import stat
import sys
from typing import TYPE_CHECKING
from urllib.parse import parse_qs, urlsplit

import serial

from rhino.controller.errors import ControllerError, DeviceLost

if TYPE_CHECKING:
    from rhino.config import RobotConfig


ACCEPTED = (
    "a device path (e.g. /dev/ttyUSB0), socket://HOST:PORT, rfc2217://HOST:PORT, loop://, "
    "rhinosim://[NAME][?protocol=mark3|mark4&clock=real|fast]"
)
_LOG_LEVELS = ("debug", "info", "warning", "error")
# pyserial's own options, kept: `logging` shows its traffic log on stderr, rfc2217's tune the link.
_OPTIONS = {
    "socket": ("logging",),
    "loop": ("logging",),
    "rfc2217": ("logging", "timeout", "ign_set_control", "poll_modem"),
}
_EXAMPLES = {"socket": "socket://localhost:7777", "rfc2217": "rfc2217://localhost:2217"}

try:  # pyserial lets a refused tcsetattr through as termios.error
    import termios

    _TERMIOS_ERRORS: tuple[type[Exception], ...] = (termios.error,)
except ImportError:  # pragma: no cover - not POSIX
    _TERMIOS_ERRORS = ()
# What opening a port can raise: each is told as the port being lost.
_OPEN_ERRORS: tuple[type[Exception], ...] = (serial.SerialException, OSError, ValueError, KeyError, *_TERMIOS_ERRORS)


class PortUrlError(ControllerError):
    """A port URL that cannot name a controller; nothing was opened."""


def check_port_url(url: str, protocol: str | None = None) -> None:
    """Raise PortUrlError unless `url` is a port the drivers can open (with `protocol`, if given)."""
    if not url or not url.strip():
        raise PortUrlError(f"the port is empty: expected {ACCEPTED}")
    if "://" not in url:
        _check_device(url)
        return
    scheme = url.split("://", 1)[0].lower()
    if scheme == "rhinosim":
        _check_rhinosim(url, protocol)
        return
    if scheme not in _OPTIONS:
        raise PortUrlError(f"{url}: unknown kind of port {scheme + '://'!r}: expected {ACCEPTED}")
    parts = urlsplit(url)
    if scheme in _EXAMPLES:
        _check_host_port(url, parts, scheme)
    elif parts.netloc or parts.path:
        raise PortUrlError(f"{url}: expected loop:// (nothing after it but ?logging=LEVEL)")
    try:
        query = parse_qs(parts.query, keep_blank_values=True, strict_parsing=bool(parts.query))
    except ValueError:
        raise PortUrlError(f"{url}: the options after ? are not NAME=VALUE&...") from None
    for name, values in query.items():
        if name not in _OPTIONS[scheme]:
            raise PortUrlError(f"{url}: {scheme}:// takes only the options {', '.join(_OPTIONS[scheme])}, "
                               f"not {name!r}")
        if name == "logging" and values[-1] not in _LOG_LEVELS:
            raise PortUrlError(f"{url}: logging must be one of {'|'.join(_LOG_LEVELS)}")
        if name == "timeout" and not _positive_number(values[-1]):
            raise PortUrlError(f"{url}: timeout must be a number of seconds above 0")


def _positive_number(text: str) -> bool:
    try:
        value = float(text)
    except ValueError:
        return False
    return math.isfinite(value) and value > 0


def _check_host_port(url: str, parts, scheme: str) -> None:
    form = f"expected {scheme}://HOST:PORT, e.g. {_EXAMPLES[scheme]}"
    if parts.path not in ("", "/"):
        raise PortUrlError(f"{url}: {form}")
    try:
        port = parts.port
    except ValueError:
        port_text = parts.netloc.rsplit(":", 1)[-1]
        if port_text.isdigit():
            raise PortUrlError(f"{url}: port must be 1-65535") from None
        raise PortUrlError(f"{url}: the port {port_text!r} is not a number: {form}") from None
    if not parts.hostname or port is None:
        raise PortUrlError(f"{url}: {form}")
    if not 1 <= port <= 65535:
        raise PortUrlError(f"{url}: port must be 1-65535")


def _check_rhinosim(url: str, protocol: str | None) -> None:
    from rhino.sim.urlhandlers.protocol_rhinosim import parse_url

    try:
        options = parse_url(url)
    except ValueError as exc:
        raise PortUrlError(f"{exc}; expected rhinosim://[NAME][?protocol=mark3|mark4&clock=real|fast]") from None
    if protocol is not None and options.protocol_given and options.protocol != protocol:
        raise PortUrlError(
            f"{url} says protocol={options.protocol} but the controller protocol is {protocol}: "
            f"give --protocol {options.protocol} (and the URL's protocol= may go)"
        )


def _check_device(path: str) -> None:
    if sys.platform == "win32":  # COM3 and the like are no paths
        return
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise PortUrlError(
            f"{path}: no such device (is the controller plugged in and switched on? a port is {ACCEPTED})"
        ) from None
    except OSError as exc:
        raise PortUrlError(f"{path}: {exc.strerror}") from None
    if not stat.S_ISCHR(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a file"
        raise PortUrlError(f"{path} is {kind}, not a serial device: expected {ACCEPTED}")
    if not os.access(path, os.R_OK | os.W_OK):
        raise PortUrlError(_permission_text(path))


def _permission_text(path: str) -> str:
    return (f"{path}: permission denied: add yourself to the group that owns it "
            f"(often dialout: sudo usermod -aG dialout $USER, then log in again)")


def describe_open_error(url: str, exc: BaseException) -> str:
    """A failure to open a port that passed the check, said plainly (not pyserial's words)."""
    code = getattr(exc, "errno", None)
    if code is None and exc.args and isinstance(exc.args[0], int):
        code = exc.args[0]
    if code is None and exc.args and isinstance(exc.args[0], tuple) and exc.args[0]:
        code = exc.args[0][0]  # pyserial's "Could not configure port: (25, ...)"
    text = str(exc)
    if code == errno.ENOTTY or "Inappropriate ioctl" in text:
        return f"{url} is not a serial port (a terminal device is expected: {ACCEPTED})"
    if code in (errno.EACCES, errno.EPERM):
        return _permission_text(url)
    if code == errno.EBUSY or "busy" in text.lower():
        return f"{url} is busy: another program has it open (close it, then try again)"
    if code == errno.ECONNREFUSED or "Connection refused" in text:
        return f"{url}: nothing is listening there (connection refused)"
    if code == errno.ENOENT:
        return f"{url}: no such device (is the controller plugged in?)"
    return f"cannot open the controller port {url}: {text}"


def open_port(url: str, protocol: str, config: RobotConfig):
    """The pyserial port with the line settings of `protocol` (`config.controller.line`).

    The URL is checked first (`check_port_url`): a bad one raises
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
