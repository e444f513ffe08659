"""The drivers open any pyserial URL: here socket:// to a simulator bridged over loopback TCP."""

import socket
import threading

import pytest

from rhino.controller import open_controller


def _bridge(listener, link, clock, stop):
    conn, _ = listener.accept()
    conn.settimeout(0.05)
    conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    with conn:
        while not stop.is_set():
            try:
                data = conn.recv(4096)
            except TimeoutError:
                data = None
            if data == b"":
                return
            if data:
                link.write(data)
            out = b""
            while (upcoming := link.next_event_ns()) is not None:
                clock.wait_until_ns(upcoming)
                out += link.read(4096, timeout_s=0.0)
            if out:
                conn.sendall(out)


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
def test_driver_over_socket_url(sim, protocol, config):
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    stop = threading.Event()
    link = sim.attach(protocol)
    thread = threading.Thread(target=_bridge, args=(listener, link, sim.clock, stop), daemon=True)
    thread.start()
    try:
        c = open_controller(f"socket://127.0.0.1:{port}", protocol, config)
        c.move_to({"F": -60, "D": 45})
        assert c.read_counts()["F"] == -60
        assert sim.ground_truth().true_counts["D"] == pytest.approx(45, abs=1)
        c.close()
    finally:
        stop.set()
        thread.join(timeout=5)
        listener.close()
