"""The serial line settings of each controller: `[controller.mark3]` and `[controller.mark4]`.

Both Rhino controllers talk 9600 baud, 7 data bits, 2 stop bits. The Mark III
host code (UIUC `rhino.c`) opens 7E2 without flow control; MarkCommander, a
host program written for a real Mark IV, opens 7E2 with RTS/CTS and notes
`// RoboTalk manual: even / Mark IV manual: odd` beside the parity. So the
Mark IV's parity is a setting ("even" by default, as that working host used).

>>> s = LineSettings(rts_cts=True)
>>> s.describe(), s.pyserial_options()["parity"], s.pyserial_options()["rtscts"]
('9600 baud 7E2 with RTS/CTS', 'E', True)
>>> LineSettings(parity="odd").describe()
'9600 baud 7O2'
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.config.reader import TomlReader

PARITIES = {"even": "E", "odd": "O"}
FLOW_CONTROLS = {"none": False, "rts_cts": True}
BAUD_RATES = (1200, 2400, 4800, 9600, 19200)


@dataclass(frozen=True)
class LineSettings:
    """One controller's line: 7 data bits and 2 stop bits always; rate, parity, flow control set."""

    baud_rate: int = 9600
    parity: str = "even"
    rts_cts: bool = False
    data_bits: int = 7
    stop_bits: int = 2

    def pyserial_options(self) -> dict:
        return {
            "baudrate": self.baud_rate,
            "bytesize": self.data_bits,
            "parity": PARITIES[self.parity],
            "stopbits": self.stop_bits,
            "rtscts": self.rts_cts,
        }

    def describe(self) -> str:
        flow = " with RTS/CTS" if self.rts_cts else ""
        return f"{self.baud_rate} baud {self.data_bits}{PARITIES[self.parity]}{self.stop_bits}{flow}"


# The real defaults (see the module docstring for the sources).
MARK3_LINE = LineSettings()
MARK4_LINE = LineSettings(rts_cts=True)


def parse_line_settings(r: TomlReader, table: dict, protocol: str, default: LineSettings) -> LineSettings:
    """`[controller.<protocol>]`: baud_rate, parity ("even" | "odd"), flow_control ("none" | "rts_cts")."""
    path = f"controller.{protocol}"
    t = table.get(protocol, {})
    r.only(t, path, ("baud_rate", "parity", "flow_control"))
    baud = default.baud_rate
    if "baud_rate" in t:
        baud = t["baud_rate"]
        if isinstance(baud, bool) or not isinstance(baud, int) or baud not in BAUD_RATES:
            raise r.fail(f"{path}.baud_rate", "one of " + ", ".join(map(str, BAUD_RATES)), baud)
    parity = t.get("parity", default.parity)
    if not isinstance(parity, str) or parity not in PARITIES:
        raise r.fail(f"{path}.parity", '"even" or "odd"', parity)
    flow = t.get("flow_control", "rts_cts" if default.rts_cts else "none")
    if not isinstance(flow, str) or flow not in FLOW_CONTROLS:
        raise r.fail(f"{path}.flow_control", '"none" or "rts_cts"', flow)
    return LineSettings(baud_rate=baud, parity=parity, rts_cts=FLOW_CONTROLS[flow])
