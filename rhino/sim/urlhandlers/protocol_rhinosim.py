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

from urllib.parse import parse_qs, urlsplit

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from rhino.sim.link import LineDisconnected, SimLink, char_time_s
from rhino.sim.simulator import Simulator, create_simulator, get_simulator

_PARITY = {"N": "N", "E": "E", "O": "O", "M": "M", "S": "S"}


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
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.simulator, protocol = self._from_url(self.port)
        self.link = self.simulator.attach(protocol, self._char_s())
        self.is_open = True

    def _char_s(self) -> float:
        return char_time_s(self._baudrate, self._bytesize, _PARITY.get(self._parity, "E"), self._stopbits)

    def _reconfigure_port(self, *args, **kwargs) -> None:
        if self.link is not None:
            self.link.char_ns = int(self._char_s() * 1e9)

    def _from_url(self, url: str) -> tuple[Simulator, str]:
        parts = urlsplit(url)
        if parts.scheme != "rhinosim":
            raise SerialException(f'expected a URL "rhinosim://[NAME]?protocol=mark3", got {url!r}')
        try:
            query = {k: v[-1] for k, v in parse_qs(parts.query, keep_blank_values=True).items()}
        except ValueError as exc:
            raise SerialException(f"{url}: {exc}") from None
        known = {"protocol", "clock", "drop", "corrupt", "delay", "delay_ms", "seed"}
        unknown = sorted(set(query) - known)
        if unknown:
            raise SerialException(f"{url}: unknown option {unknown[0]!r} (known: {', '.join(sorted(known))})")
        protocol = query.get("protocol", "mark3")
        if protocol not in ("mark3", "mark4"):
            raise SerialException(f'{url}: protocol must be "mark3" or "mark4", got "{protocol}"')
        clock = query.get("clock", "real")
        if clock not in ("real", "fast"):
            raise SerialException(f'{url}: clock must be "real" or "fast", got "{clock}"')
        name = parts.netloc or None
        sim = get_simulator(name) if name else None
        if sim is None:
            sim = create_simulator(name=name, clock=clock)
        try:
            faults = {
                "drop_fraction": float(query.get("drop", 0)),
                "corrupt_fraction": float(query.get("corrupt", 0)),
                "delay_fraction": float(query.get("delay", 0)),
                "delay_s": float(query.get("delay_ms", 50)) / 1000.0,
            }
            seed = int(query["seed"]) if "seed" in query else None
            if any(v for k, v in faults.items() if k != "delay_s") or seed is not None:
                sim.faults.configure(**faults, seed=seed)
        except ValueError as exc:
            raise SerialException(f"{url}: {exc}") from None
        return sim, protocol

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
            return self._link().read(size, self._timeout)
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
