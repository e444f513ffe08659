"""The simulated Rhino on a pseudo-terminal, for any serial program (POSIX only).

`PtyServer(simulator, "mark3").path` is a tty such as /dev/pts/7: open it
like a real port (9600 7E2; a pty ignores the line settings). Bytes cross
the emulated line at its character rate on the real clock; on the virtual
clock ("fast") the replies go out at once and the arm moves only as the
traffic advances the clock.
"""

from __future__ import annotations

import os
import select
import termios
import threading
import tty

from rhino.sim.clock import NS_PER_S
from rhino.sim.simulator import Simulator

_IDLE_WAIT_S = 0.05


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

    def _deliver(self) -> None:
        clock = self.simulator.clock
        while True:
            if clock.is_virtual:
                upcoming = self.link.next_event_ns()
                if upcoming is None:
                    return
                clock.wait_until_ns(upcoming)
            data = self.link.read(4096, timeout_s=0.0)
            if data:
                os.write(self.master_fd, data)
            if not clock.is_virtual:
                return

    def _wait_s(self) -> float:
        upcoming = self.link.next_event_ns()
        if upcoming is None or self.simulator.clock.is_virtual:
            return _IDLE_WAIT_S
        return max(0.0, min(_IDLE_WAIT_S, (upcoming - self.simulator.clock.now_ns()) / NS_PER_S))

    def _let_the_next_client_in(self) -> None:
        """Clear the 2-stop-bit flag a client left on the pty.

        The Linux pty forces CS8 without parity; with CSTOPB also set, the next
        client's request for 7E2 is refused (EINVAL). A pty ignores all of it anyway.
        """
        try:
            attrs = termios.tcgetattr(self._slave_fd)
            if attrs[2] & termios.CSTOPB:
                attrs[2] &= ~termios.CSTOPB
                termios.tcsetattr(self._slave_fd, termios.TCSANOW, attrs)
        except (termios.error, OSError):
            pass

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
                    if data:
                        self.link.write(data)
                else:
                    self._let_the_next_client_in()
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
