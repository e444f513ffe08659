"""A misbehaving serial peer on loopback TCP (`socket://`), for tests and for trying by hand.

Each peer serves one behaviour to every client: `flood(b"\\r")` sends blank
lines without end, `answer(b"9999999\\r")` answers every command line with the
same reply (optionally one byte at a time, or cut short and the connection
closed). A peer stops by itself after `lifetime_s`, so a test that forgets it
cannot leave traffic running.

>>> import serial
>>> with NoisyPeer(answer(b"42\\r")) as peer:
...     port = serial.serial_for_url(peer.url, timeout=1.0)
...     _ = port.write(b"SE\\r")
...     port.read(3)
b'42\\r'
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable

Behaviour = Callable[[socket.socket, threading.Event], None]


def flood(payload: bytes) -> Behaviour:
    """Send `payload` over and over, whatever the client says."""

    def serve(conn: socket.socket, stop: threading.Event) -> None:
        block = payload * max(1, 4096 // max(1, len(payload)))
        while not stop.is_set():
            conn.sendall(block)

    return serve


def _received(conn: socket.socket, stop: threading.Event):
    """What the client sends, chunk by chunk, until it hangs up or the peer stops."""
    conn.settimeout(0.05)
    while not stop.is_set():
        try:
            data = conn.recv(4096)
        except TimeoutError:
            continue
        if not data:
            return
        yield data


def answer(reply: bytes, byte_gap_s: float = 0.0, cut_after: int | None = None) -> Behaviour:
    """Answer each CR-ended command with `reply`, `byte_gap_s` between its bytes;
    with `cut_after`, close the connection after that many bytes of the first reply."""

    def serve(conn: socket.socket, stop: threading.Event) -> None:
        for data in _received(conn, stop):
            for _ in range(data.count(b"\r")):
                out = reply if cut_after is None else reply[:cut_after]
                for i in range(len(out)):
                    if stop.wait(byte_gap_s) if byte_gap_s else stop.is_set():
                        return
                    conn.sendall(out[i : i + 1])
                if cut_after is not None:
                    return

    return serve


def reads(replies: dict[bytes, bytes]) -> Behaviour:
    """A Mark IV that answers only reads: a command line whose first two letters are a
    key of `replies` (e.g. b"SS") gets that reply; every other line gets nothing."""

    def serve(conn: socket.socket, stop: threading.Event) -> None:
        pending = b""
        for data in _received(conn, stop):
            pending += data
            *lines, pending = pending.split(b"\r")
            for line in lines:
                reply = replies.get(line[:2].upper())
                if reply is not None:
                    conn.sendall(reply)

    return serve


class NoisyPeer:
    """Listens on 127.0.0.1 (a free port); `url` is its `socket://` URL."""

    def __init__(self, behaviour: Behaviour, lifetime_s: float = 20.0) -> None:
        self.behaviour = behaviour
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.listener.settimeout(0.05)
        self.url = f"socket://127.0.0.1:{self.listener.getsockname()[1]}"
        self.stop_event = threading.Event()
        self.deadline = time.monotonic() + lifetime_s
        self.thread = threading.Thread(target=self._serve, name="noisy-peer", daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        threading.Thread(target=self._expire, daemon=True).start()
        while not self.stop_event.is_set():
            try:
                conn, _ = self.listener.accept()
            except (TimeoutError, OSError):
                continue
            threading.Thread(target=self._one, args=(conn,), daemon=True).start()

    def _expire(self) -> None:
        self.stop_event.wait(max(0.0, self.deadline - time.monotonic()))
        self.stop_event.set()

    def _one(self, conn: socket.socket) -> None:
        with conn:
            try:
                self.behaviour(conn, self.stop_event)
            except OSError:  # the client went away
                pass

    def close(self) -> None:
        self.stop_event.set()
        self.thread.join(timeout=2)
        self.listener.close()

    def __enter__(self) -> NoisyPeer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
