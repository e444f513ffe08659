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


def _reconfigure_one_by_one(port, gap_s: float) -> None:
    """As the lab's ROS node does: each line setting with its own call (pyserial: one tcsetattr each)."""
    import time

    for name, value in (("baudrate", 9600), ("bytesize", 7), ("parity", "E"), ("stopbits", 2), ("timeout", 0.6)):
        time.sleep(gap_s)
        setattr(port, name, value)


@pytest.mark.parametrize("protocol", ["mark3"])
def test_a_client_may_reconfigure_the_port_after_opening_it(pty_server):
    """Row 9 of issue 14: the same 7E2 settings again used to fail with EINVAL (the pty forces CS8)."""
    import serial

    for _ in range(3):  # and the next client may do the same at once
        port = serial.Serial(pty_server.path, 9600, bytesize=7, parity="E", stopbits=2, timeout=0.6)
        try:
            _reconfigure_one_by_one(port, gap_s=0.02)
            port.write(b"C?\r")
            assert port.read(1) == b" "  # the port still works: C has nothing to go
        finally:
            port.close()


def test_a_reply_reaches_the_host_in_one_piece_on_the_real_clock(config):
    """MarkCommander reads once what has arrived: `128\\r` must not come as `1`, `2`, `8`, CR."""
    import select

    import serial

    from rhino.sim import create_simulator, forget_simulator
    from rhino.sim.pty_server import PtyServer

    sim = create_simulator(config, clock="real")
    server = PtyServer(sim, "mark4")
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    port = serial.Serial(server.path, 9600, bytesize=7, parity="E", stopbits=2, rtscts=True, timeout=0.5)
    try:
        for _ in range(3):
            port.write(b"SC\r")
            assert select.select([port.fd], [], [], 2.0)[0], "no reply within 2 s"
            chunk = port.read(port.in_waiting)
            assert chunk.endswith(b"\r") and chunk[:-1].isdigit(), chunk
    finally:
        port.close()
        server.stop_event.set()
        thread.join(timeout=5)
        forget_simulator(sim.name)
