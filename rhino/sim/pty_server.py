"""The simulated Rhino on a pseudo-terminal, for any serial program (POSIX only).

`PtyServer(simulator, "mark3").path` is a tty such as /dev/pts/7: open it
like a real port (9600 7E2; a pty ignores the line settings). Bytes cross
the emulated line at its character rate on the real clock, and each reply
is written in one piece once its last character is in; on the virtual
clock ("fast") the replies go out at once and the arm moves only as the
traffic advances the clock.

A client may reconfigure the port after opening it (see `_rearm`: on Linux
the master is in packet mode, so each termios change of the slave wakes the
server). The server must act between two of the client's calls: calls less
than about a millisecond apart may still fail with EINVAL (docs/host-programs.md).
"""

from __future__ import annotations

import fcntl
import os
import select
import struct
import termios
import threading
import tty

from rhino.sim.clock import NS_PER_S
from rhino.sim.simulator import Simulator

_IDLE_WAIT_S = 0.05
_HOLD_MAX_S = 0.02
# Linux values (the termios module lacks them): the slave's "external processing" flag makes
# the kernel tell a packet-mode master about every termios change of the slave.
_EXTPROC = getattr(termios, "EXTPROC", 0o200000)
_TIOCPKT_IOCTL = 0x40
# Flags a client sets (2 stop bits; modem lines ignored) that we clear after each change, so
# its next request changes c_cflag and the C library accepts it (see `_rearm`).
_REARM_CFLAGS = termios.CSTOPB | termios.CLOCAL


class PtyServer:
    def __init__(self, simulator: Simulator, protocol: str) -> None:
        self.simulator = simulator
        self.master_fd, self._slave_fd = os.openpty()
        tty.setraw(self._slave_fd)
        # Keeping our end of the slave open means a client may close and reopen the tty.
        self.path = os.ttyname(self._slave_fd)
        self.link = simulator.attach(protocol)
        self.stop_event = threading.Event()
        self._closed = False
        self._armed_cflag = -1
        self._held = bytearray()  # reply bytes not yet written (real clock)
        self._held_since_ns = 0
        self.packet_mode = self._enter_packet_mode()

    def _enter_packet_mode(self) -> bool:
        try:
            fcntl.ioctl(self.master_fd, termios.TIOCPKT, struct.pack("i", 1))
        except (OSError, AttributeError):
            return False
        self._rearm()
        return True

    def _rearm(self) -> None:
        """Leave the slave's c_cflag where a client's next request will change it.

        Linux ptys force CS8 without parity, and the C library's tcsetattr reports EINVAL
        when the parity or character size asked for did not take and c_cflag came back
        unchanged. So a client's 7E2 configuration works once, and the same request again
        (pyserial sets each attribute with its own call) fails. After every change we clear
        CLOCAL and CSTOPB (which clients set) and flip HUPCL (which they leave alone): the
        next request changes c_cflag again, and if we act before the library reads c_cflag
        back, it still differs from what the library saw before the call.
        """
        try:
            attrs = termios.tcgetattr(self._slave_fd)
            if attrs[2] == self._armed_cflag and attrs[3] & _EXTPROC:
                return  # our own change, or nothing changed
            cflag = (attrs[2] & ~_REARM_CFLAGS & ~termios.HUPCL) | (~self._armed_cflag & termios.HUPCL)
            attrs[2], attrs[3] = cflag, attrs[3] | _EXTPROC
            termios.tcsetattr(self._slave_fd, termios.TCSANOW, attrs)
            self._armed_cflag = cflag
        except (termios.error, OSError):
            pass

    def _deliver(self) -> None:
        clock = self.simulator.clock
        while True:
            if clock.is_virtual:
                upcoming = self.link.next_event_ns()
                if upcoming is None:
                    return
                clock.wait_until_ns(upcoming)
            data = self.link.read(4096, timeout_s=0.0)
            if clock.is_virtual:
                if data:
                    os.write(self.master_fd, data)
                continue
            self._pass_on_real_clock(data)
            return

    def _pass_on_real_clock(self, data: bytes) -> None:
        """Write a reply once its last character is in, not character by character.

        A host reading "whatever has arrived" (MarkCommander reads once and gives up
        without a CR) would otherwise see `1` of `128\r`; a real port's UART FIFO or USB
        adapter hands over a short reply in one piece too. A reply is held while the next
        character is due within two character times, and never longer than `_HOLD_MAX_S`.
        """
        now_ns = self.simulator.clock.now_ns()
        if data:
            if not self._held:
                self._held_since_ns = now_ns
            self._held += data
        if not self._held:
            return
        upcoming = self.link.next_event_ns()
        soon = upcoming is not None and upcoming - now_ns <= 2 * self.link.char_ns
        if soon and now_ns - self._held_since_ns < _HOLD_MAX_S * NS_PER_S:
            return
        os.write(self.master_fd, bytes(self._held))
        self._held.clear()

    def _wait_s(self) -> float:
        upcoming = self.link.next_event_ns()
        if upcoming is None or self.simulator.clock.is_virtual:
            return _IDLE_WAIT_S
        return max(0.0, min(_IDLE_WAIT_S, (upcoming - self.simulator.clock.now_ns()) / NS_PER_S))

    def serve_forever(self) -> None:
        """Serve until `stop_event` is set (or KeyboardInterrupt)."""
        try:
            while not self.stop_event.is_set():
                ready, _, _ = select.select([self.master_fd], [], [], self._wait_s())
                if ready:
                    try:
                        data = os.read(self.master_fd, 4096)
                    except OSError:
                        data = b""
                    if data and self.packet_mode:
                        if data[0] & _TIOCPKT_IOCTL:
                            self._rearm()
                        data = data[1:] if data[0] == termios.TIOCPKT_DATA else b""
                    if data:
                        self.link.write(data)
                else:  # without packet mode, this is the only re-arming
                    self._rearm()
                self._deliver()
        finally:
            self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for fd in (self.master_fd, self._slave_fd):
            try:
                os.close(fd)
            except OSError:
                pass
        self.link.close()
