"""A line-by-line Python port of MarkCommander's Mark IV routines (jonancm/MarkCommander, 2013).

Written by us from what the sources were found to do (docs/ARCHITECTURE.md, "Protocol fidelity"), not from their text.
`Terminal` is terminal.cpp's transport (send_async = sendCmdAndTellMustWait, send_sync =
sendCmdSynchronous); the module functions are mainwindow.cpp's actions, with their
commands in MarkCommander's order and case.

Deviations:
- send_sync waits `cmd_timeout_s` (MarkCommander: 10 s in whole seconds of time());
  the tests pass a shorter one so a silent simulator fails fast;
- the asynchronous reply poll (a Qt timer) is not ported: the routines below never wait
  on an async reply (all their commands are silent);
- go_to_kinematic_home's `while ss == "128"` loop is capped at `max_polls`, so a
  simulator that answers 128 forever fails the test instead of hanging it.
"""

from __future__ import annotations

import time

import serial

# mustWaitResponseFromCmd: the commands after which MarkCommander reads one CR-ended reply.
ANSWERING = frozenset(
    "SE SA SC SM SP SS SU SV SZ AR DR GS HR PA PW PZ RL UA UH UO UT UY VA VR VX XR FT RA RB RC IB IP IX OR".split()
)
CMD_TIMEOUT_S = 10.0
KINEMATIC_HOME_E = 1200  # "kinematic home ~ 1196"


def must_wait(cmd: str) -> bool:
    """MarkCommander compares the first two characters, all upper or all lower case."""
    head = cmd[:2]
    return head.upper() in ANSWERING and head in (head.upper(), head.lower())


class Terminal:
    def __init__(self, cmd_timeout_s: float = CMD_TIMEOUT_S) -> None:
        self.port: serial.Serial | None = None
        self.buffer = b""
        self.cmd_timeout_s = cmd_timeout_s
        self.sent: list[str] = []

    def connect(self, path: str, parity: str = "E") -> None:
        """9600 7E2, RTS/CTS ("RoboTalk manual: even / Mark IV manual: odd"); nothing sent or read."""
        self.port = serial.Serial(path, 9600, bytesize=7, parity=parity, stopbits=2, rtscts=True, timeout=0)

    def disconnect(self) -> None:
        if self.port is not None:
            self.port.close()
            self.port = None

    def _write(self, cmd: str) -> None:
        self.sent.append(cmd)
        self.port.write(cmd.encode("ascii"))  # two writes, nothing between them
        self.port.write(b"\r")

    def send_async(self, cmd: str) -> bool:
        """Write the command; True if MarkCommander would then poll for a reply."""
        self._write(cmd)
        return must_wait(cmd)

    def send_sync(self, cmd: str) -> str:
        """Write the command and, if it answers, return the text before the first CR ("" if none yet)."""
        self._write(cmd)
        if not must_wait(cmd):
            return ""
        start = time.monotonic()
        while self.port.in_waiting == 0:  # busy-wait, as the original
            if time.monotonic() - start >= self.cmd_timeout_s:
                return ""  # "== TIMEOUT: Mark IV Controller has not responded yet, continuing... =="
        self.buffer += self.port.read(self.port.in_waiting)  # everything available, once
        if b"\r" not in self.buffer:
            return ""  # a partial reply stays in the buffer
        reply, self.buffer = self.buffer.split(b"\r", 1)
        return reply.decode("ascii", errors="replace")


# ------------------------------------------------------------ mainwindow.cpp's actions
def hard_home(terminal: Terminal) -> None:
    """on_actionHardHome_triggered: `th`, `hh`; no wait and no check (MarkCommander concludes nothing)."""
    terminal.send_async("th")
    terminal.send_async("hh")


def go_to_position(terminal: Terminal, b: int, c: int, d: int, e: int, f: int) -> None:
    """The "go to position" buttons: `th`, then the generated `pd` lines and `mc`, back to back."""
    terminal.send_async("th")
    for letter, steps in zip("bcdef", (b, c, d, e, f), strict=True):
        terminal.send_async(f"pd,{letter},{int(steps)}")
    terminal.send_async("mc")


def dirkin_steps(t1: float, t2: float, t3: float, t4: float, t5: float) -> tuple[int, int, int, int, int]:
    """updateDirkin: joint angles (deg; t1 base .. t5 wrist roll) to the B..F targets."""
    inc_e = (t2 - 90) * 35.2736
    sign = 1 if t2 == 90 else -1
    inc_d = sign * ((t3 + 90) * 35.2736 + inc_e)
    b = (t5 - 180) * 12.8
    c = t4 * 35.2736 + inc_d
    d = (t3 + 90) * 35.2736 + inc_e
    e = (t2 - 90) * 35.2736
    f = (t1 - 90) * 17.6368
    return int(b), int(c), int(d), int(e), int(f)


def soft_home(terminal: Terminal) -> None:
    """on_actionSoftHome_triggered: PD to 0 and MC (not HG); no wait."""
    go_to_position(terminal, 0, 0, 0, 0, 0)


def go_to_kinematic_home(terminal: Terminal, max_polls: int = 100_000) -> int:
    """on_actionGoToKinHome_triggered, the one routine that waits; returns how many SS said 128."""
    go_to_position(terminal, 0, 0, 0, KINEMATIC_HOME_E, 0)
    polls = 0
    while terminal.send_sync("ss") == "128" and polls < max_polls:  # equality, not bit 7
        polls += 1
    terminal.send_async("ac,e")  # this pose becomes E = 0
    return polls


def read_configuration(terminal: Terminal) -> dict[str, int] | None:
    """The configuration dialog's `sc` read and decode (bits 7..3; bit 2 as MarkCommander's bug)."""
    reply = terminal.send_sync("sc")
    try:
        config_byte = int(reply)
    except ValueError:  # QString::toInt gives 0 on failure; we say so instead
        return None
    return {
        "host_mode": (config_byte & 128) >> 7,
        "pendant_enabled": (config_byte & 64) >> 6,
        "generic": (config_byte & 32) >> 5,
        "scara": (config_byte & 16) >> 4,
        "gripper_disabled": (config_byte & 8) >> 3,
        "xyz": (config_byte & 2) >> 2,  # MarkCommander's bug: always 0 (it meant & 4)
    }
