"""The compatibility suite's simulator: a real pseudo-terminal served by `PtyServer` in a thread."""

import sys
import threading

import pytest

from rhino.sim import create_simulator, forget_simulator

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")


@pytest.fixture
def serve(config):
    """serve(protocol, clock) -> (tty path, simulator); everything stops at the end of the test."""
    from rhino.sim.pty_server import PtyServer

    started = []

    def start(protocol: str, clock: str = "fast"):
        sim = create_simulator(config, clock=clock)
        server = PtyServer(sim, protocol)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        started.append((server, thread, sim))
        return server.path, sim

    yield start
    for server, thread, sim in started:
        server.stop_event.set()
        thread.join(timeout=5)
        forget_simulator(sim.name)
