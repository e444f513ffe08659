"""`rhinosim://` for pyserial: a serial port whose far end is the simulated Rhino.

URL: ``rhinosim://[NAME]?protocol=mark3|mark4&clock=real|fast`` plus optional
fault injection ``&drop=0.01&corrupt=0.01&delay=0.01&delay_ms=50&seed=1``.
NAME picks a running simulator from `rhino.sim` (made on first use), so a
reconnect reaches the same arm; with no NAME each open makes a new one. The
port's `simulator` attribute is the `rhino.sim.Simulator`, for ground truth.

>>> import serial, rhino.sim
>>> port = serial.serial_for_url("rhinosim://?protocol=mark3&clock=fast", timeout=0.2)
>>> port.write(b"A?\\r"); port.read(1)
3
b' '
>>> port.simulator.ground_truth().held_block is None
True
>>> port.close()
"""

from __future__ import annotations

from dataclasses import dataclass, field
from urllib.parse import parse_qs, parse_qsl, urlencode, urlsplit

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from rhino.config.sections import PROTOCOLS
from rhino.sim.link import LineDisconnected, SimLink, char_time_s
from rhino.sim.simulator import Simulator, create_simulator, get_simulator

_PARITY = {"N": "N", "E": "E", "O": "O", "M": "M", "S": "S"}


KNOWN_OPTIONS = ("protocol", "clock", "drop", "corrupt", "delay", "delay_ms", "seed")
FORM = "rhinosim://[NAME][?protocol=mark3|mark4&clock=real|fast]"


@dataclass(frozen=True)
class UrlOptions:
    name: str | None
    protocol: str
    clock: str
    protocol_given: bool
    faults: dict = field(default_factory=dict)  # FaultInjector.configure's fractions; {} for none
    seed: int | None = None


def with_options(url: str, *, replace: bool = True, **options: str) -> str:
    """`url` with query options set; with `replace=False` only those it does not give already.

    >>> with_options("rhinosim://lab?clock=fast", protocol="mark4")
    'rhinosim://lab?clock=fast&protocol=mark4'
    >>> with_options("rhinosim://lab?clock=fast", replace=False, clock="real")
    'rhinosim://lab?clock=fast'
    >>> with_options("rhinosim://", clock="fast")
    'rhinosim://?clock=fast'
    """
    base, _, query_text = url.partition("?")
    query = dict(parse_qsl(query_text, keep_blank_values=True))
    for key, value in options.items():
        if replace or key not in query:
            query[key] = value
    # Not urlunsplit: it would write "rhinosim://?..." with no name as "rhinosim:?...".
    return f"{base}?{urlencode(query)}" if query else base


def parse_url(url: str) -> UrlOptions:
    """The options of a `rhinosim://` URL; ValueError says what is wrong and what is expected.

    >>> parse_url("rhinosim://lab?clock=fast").clock
    'fast'
    >>> parse_url("rhinosim://?protocol=mark9")
    Traceback (most recent call last):
    ValueError: rhinosim://?protocol=mark9: protocol must be "mark3" or "mark4", got "mark9"
    """
    parts = urlsplit(url)
    if parts.scheme != "rhinosim":
        raise ValueError(f"expected {FORM}, got {url!r}")
    query = {k: v[-1] for k, v in parse_qs(parts.query, keep_blank_values=True).items()}
    unknown = sorted(set(query) - set(KNOWN_OPTIONS))
    if unknown:
        raise ValueError(f"{url}: unknown option {unknown[0]!r} (known: {', '.join(sorted(KNOWN_OPTIONS))})")
    protocol = query.get("protocol", "mark3")
    if protocol not in PROTOCOLS:
        raise ValueError(f'{url}: protocol must be "mark3" or "mark4", got "{protocol}"')
    clock = query.get("clock", "real")
    if clock not in ("real", "fast"):
        raise ValueError(f'{url}: clock must be "real" or "fast", got "{clock}"')
    try:
        fractions = {
            "drop_fraction": float(query.get("drop", 0)),
            "corrupt_fraction": float(query.get("corrupt", 0)),
            "delay_fraction": float(query.get("delay", 0)),
        }
        delay_s = float(query.get("delay_ms", 50)) / 1000.0
        seed = int(query["seed"]) if "seed" in query else None
    except ValueError:
        raise ValueError(f"{url}: drop, corrupt, delay and delay_ms are numbers, seed a whole number") from None
    if not all(0.0 <= v <= 1.0 for v in fractions.values()) or not 0.0 <= delay_s < 3600:
        raise ValueError(f"{url}: drop, corrupt and delay must be between 0 and 1, delay_ms at least 0")
    faults = {**fractions, "delay_s": delay_s} if any(fractions.values()) or seed is not None else {}
    return UrlOptions(parts.netloc or None, protocol, clock, "protocol" in query, faults, seed)


class Serial(SerialBase):
    """pyserial's SerialBase over a `SimLink`."""

    BAUDRATES = (300, 600, 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200)

    def __init__(self, *args, **kwargs) -> None:
        self.simulator: Simulator | None = None
        self.link: SimLink | None = None
        super().__init__(*args, **kwargs)

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self.port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.simulator, protocol = self._from_url(self.port)
        self.link = self.simulator.attach(protocol, self._char_s())
        self.is_open = True

    def _char_s(self) -> float:
        return char_time_s(self.baudrate, self.bytesize, _PARITY.get(self.parity, "E"), self.stopbits)

    def _reconfigure_port(self, *args, **kwargs) -> None:
        if self.link is not None:
            self.link.char_ns = int(self._char_s() * 1e9)

    def _from_url(self, url: str) -> tuple[Simulator, str]:
        try:
            options = parse_url(url)
        except ValueError as exc:
            raise SerialException(str(exc)) from None
        sim = get_simulator(options.name) if options.name else None
        if sim is None:
            sim = create_simulator(name=options.name, clock=options.clock)
        if options.faults:
            try:
                sim.faults.configure(**options.faults, seed=options.seed)
            except ValueError as exc:
                raise SerialException(f"{url}: {exc}") from None
        return sim, options.protocol

    def close(self) -> None:
        if self.link is not None:
            self.link.close()
        self.is_open = False

    def _link(self) -> SimLink:
        if not self.is_open or self.link is None:
            raise PortNotOpenError()
        return self.link

    @property
    def in_waiting(self) -> int:
        try:
            return self._link().in_waiting()
        except LineDisconnected as exc:
            raise SerialException(str(exc)) from None

    def read(self, size: int = 1) -> bytes:
        try:
            return self._link().read(size, self.timeout)
        except LineDisconnected as exc:
            raise SerialException(str(exc)) from None

    def write(self, data) -> int:
        data = bytes(data)
        try:
            self._link().write(data)
        except LineDisconnected as exc:
            raise SerialException(str(exc)) from None
        return len(data)

    def reset_input_buffer(self) -> None:
        self._link().discard_input()

    def reset_output_buffer(self) -> None:
        """Nothing to drop: bytes written to the simulated line are already on their way."""

    def flush(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass
