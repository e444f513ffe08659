"""The drivers work unchanged through a real pseudo-terminal served by the simulator."""

import sys
import threading

import pytest

from rhino.controller import DeviceLost, open_controller

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")


@pytest.fixture
def pty_server(sim, protocol):
    from rhino.sim.pty_server import PtyServer

    server = PtyServer(sim, protocol)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server
    server.stop_event.set()
    thread.join(timeout=5)


def test_driver_through_the_pty(pty_server, sim, protocol, config):
    assert pty_server.path.startswith("/dev/")
    c = open_controller(pty_server.path, protocol, config)
    c.move_to({"F": 90, "E": 120})
    c.jog("B", 15)
    status = c.status()
    truth = sim.ground_truth()
    assert status.counts["F"] == 90 and status.counts["B"] == 15
    assert truth.true_counts["F"] == pytest.approx(90, abs=1)
    assert truth.true_counts["E"] == pytest.approx(120, abs=1)
    c.close()


def test_a_closed_pty_is_device_lost(pty_server, protocol, config):
    c = open_controller(pty_server.path, protocol, config)
    pty_server.stop_event.set()
    with pytest.raises(DeviceLost):
        for _ in range(50):  # the server notices within its idle wait
            c.move_to({"F": 30})
            c.move_to({"F": 0})
    c.close()
