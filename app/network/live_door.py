"""The front door of `--live`: the WebSocket handshake's Origin checked before the Foxglove SDK.

A browser lets any web page open a WebSocket to localhost, and the Foxglove SDK's
server checks no Origin, so `Door` listens on the user's port, reads each
handshake itself and passes on only the allowed ones to the SDK, which listens
on a free port of 127.0.0.1. Allowed: no Origin header (local tools: the
Foxglove desktop app, scripts), the Foxglove web app (`FOXGLOVE_ORIGINS`),
any port of localhost, 127.0.0.1 or [::1], and the origins the user names
(`--live-origin`). Any other is answered HTTP 403 with the reason.

Each passed connection gets a secret name (`door_topic`): the door advertises
it, as a client channel, on the client's behalf before any byte of the client,
so the server learns which SDK client came through the door (a client that
reached the SDK's own port around the door never advertises it). When either
side closes, `on_close(name)` tells the server the client left.

>>> origin_refusal(None, ())
''
>>> origin_refusal("https://app.foxglove.dev", ())
''
>>> origin_refusal("http://localhost:5173", ())
''
>>> origin_refusal("http://[::1]:8080", ())
''
>>> origin_refusal("http://evil.example.com", ())
"origin 'http://evil.example.com' may not connect; allowed: no Origin (local tools), https://app.foxglove.dev, https://studio.foxglove.dev, http(s)://localhost, 127.0.0.1 or [::1] on any port, and each --live-origin ORIGIN"
>>> origin_refusal("http://lab-pc:8080/", ("http://lab-pc:8080",))
''
>>> parse_origin("https://Lab.Example.org:8443/")
'https://lab.example.org:8443'
>>> parse_origin("lab.example.org")
Traceback (most recent call last):
ValueError: 'lab.example.org' is not an origin; expected scheme://host[:port] such as https://lab.example.org or http://10.0.0.5:8080
"""

from __future__ import annotations

import contextlib
import logging
import secrets
import socket
import threading
from collections.abc import Callable, Iterable
from urllib.parse import urlsplit

from rhino.text import visible_name

_log = logging.getLogger(__name__)

# The Foxglove web app's own origins (its desktop app sends no Origin): no other host.
FOXGLOVE_ORIGINS = ("https://app.foxglove.dev", "https://studio.foxglove.dev")
LOCAL_HOSTS = ("localhost", "127.0.0.1", "::1")
DOOR_TOPIC_PREFIX = "/rhino/_door/"
DOOR_CHANNEL_ID = 0xFFFF_FFFF  # the last channel id: a client's own start at 0 or 1
MAX_HEAD_BYTES = 16 * 1024  # a handshake is a few hundred bytes
HANDSHAKE_TIMEOUT_S = 5.0  # a client that sends half a handshake holds a thread no longer
MAX_CONNECTIONS = 32
_ALLOWED_TEXT = ("no Origin (local tools), " + ", ".join(FOXGLOVE_ORIGINS)
                 + ", http(s)://localhost, 127.0.0.1 or [::1] on any port, and each --live-origin ORIGIN")
_EXPECTED_ORIGIN = "expected scheme://host[:port] such as https://lab.example.org or http://10.0.0.5:8080"


def parse_origin(text: str) -> str:
    """An origin as a browser sends it (lower case, no path), or ValueError saying what is expected."""
    try:
        parts = urlsplit(text.strip())
        port = parts.port
    except ValueError:
        parts, port = None, None
    if parts is None or parts.scheme.lower() not in ("http", "https") or not parts.hostname \
            or parts.path not in ("", "/") or parts.query or parts.fragment or parts.username:
        raise ValueError(f"'{visible_name(text)}' is not an origin; {_EXPECTED_ORIGIN}")
    host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
    return f"{parts.scheme.lower()}://{host}" + (f":{port}" if port is not None else "")


def origin_refusal(origin: str | None, extra: Iterable[str]) -> str:
    """"" if a handshake with this Origin header (None: none) may connect, else why not."""
    if origin is None:
        return ""
    try:
        normal = parse_origin(origin)
    except ValueError:
        normal = None  # "null" (a sandboxed page, a file), garbage: no origin we know
    if normal is not None:
        if normal in FOXGLOVE_ORIGINS or normal in {parse_origin(o) for o in extra}:
            return ""
        if urlsplit(normal).hostname in LOCAL_HOSTS:
            return ""
    return f"origin '{visible_name(origin)}' may not connect; allowed: {_ALLOWED_TEXT}"


def _header_values(head: bytes, name: bytes) -> list[str]:
    """Every value of header `name` (lower case) in an HTTP request head."""
    values = []
    for line in head.split(b"\r\n")[1:]:
        key, sep, value = line.partition(b":")
        if sep and key.strip().lower() == name:
            values.append(value.strip().decode("latin-1"))
    return values


def presented_token(head: bytes) -> str | None:
    """The `--live-token` a handshake presents: `?token=` in its URL or `Authorization: Bearer`.

    >>> presented_token(b"GET /?token=s3cret-lab HTTP/1.1\\r\\nHost: x\\r\\n\\r\\n")
    's3cret-lab'
    >>> presented_token(b"GET / HTTP/1.1\\r\\nAuthorization: Bearer abc\\r\\n\\r\\n")
    'abc'
    >>> presented_token(b"GET / HTTP/1.1\\r\\n\\r\\n") is None
    True
    """
    from urllib.parse import parse_qs

    request = head.split(b"\r\n", 1)[0].decode("latin-1").split(" ")
    if len(request) == 3:
        tokens = parse_qs(urlsplit(request[1]).query).get("token")
        if tokens:
            return tokens[0]
    for value in _header_values(head, b"authorization"):
        scheme, _, credential = value.partition(" ")
        if scheme.lower() == "bearer" and credential.strip():
            return credential.strip()
    return None


def _read_head(sock: socket.socket) -> tuple[bytes, bytes]:
    """(the request head up to its blank line, what came after it); ValueError if none."""
    data = b""
    while b"\r\n\r\n" not in data:
        if len(data) > MAX_HEAD_BYTES:
            raise ValueError(f"a handshake longer than {MAX_HEAD_BYTES} bytes")
        chunk = sock.recv(4096)
        if not chunk:
            raise ValueError("the connection closed during the handshake")
        data += chunk
    head, _, rest = data.partition(b"\r\n\r\n")
    return head + b"\r\n\r\n", rest


def _http_refusal(status: str, reason: str) -> bytes:
    body = (reason + "\n").encode("ascii", "backslashreplace")
    return (f"HTTP/1.1 {status}\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: {len(body)}\r\n"
            "Connection: close\r\n\r\n").encode() + body


def door_advertise_frame(topic: str) -> bytes:
    """A masked WebSocket text frame (mask 0: the payload as it is) advertising `topic` for the client."""
    import json

    payload = json.dumps({"op": "advertise", "channels": [
        {"id": DOOR_CHANNEL_ID, "topic": topic, "encoding": "json", "schemaName": "rhino.Door"}]}).encode()
    size = len(payload)
    length = bytes([0x80 | size]) if size < 126 else bytes([0x80 | 126]) + size.to_bytes(2, "big")
    return bytes([0x81]) + length + b"\0\0\0\0" + payload


class Door:
    """Listens on host:port, checks each handshake's Origin, relays the allowed ones to the SDK.

    `on_pass(door_topic, holds_token)` is called before a connection's secret name is
    advertised (`holds_token`: it presented `token`, see `presented_token`),
    `on_refused(reason)` for each refused handshake (the server logs it),
    `on_close(door_topic)` when a passed connection ends. Threads: one accepting,
    two per connection (each direction); `stop()` ends them all.
    """

    def __init__(self, host: str, port: int, upstream_port: int, *, origins: Iterable[str] = (),
                 token: str | None = None,
                 on_pass: Callable[[str, bool], None] = lambda topic, holds_token: None,
                 on_refused: Callable[[str], None] = lambda reason: None,
                 on_close: Callable[[str], None] = lambda topic: None) -> None:
        self.origins = tuple(parse_origin(o) for o in origins)
        self._token = token
        self.upstream_port = upstream_port
        self.on_pass, self.on_refused, self.on_close = on_pass, on_refused, on_close
        self._listener = socket.create_server((host, port), family=socket.AF_INET6 if ":" in host
                                              else socket.AF_INET, backlog=MAX_CONNECTIONS)
        self.port = self._listener.getsockname()[1]
        self._open: set[socket.socket] = set()
        self._lock = threading.Lock()
        self._stopping = False
        self.refused = 0
        self._thread = threading.Thread(target=self._accept, name="live-door", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stopping = True
        with contextlib.suppress(OSError):
            self._listener.shutdown(socket.SHUT_RDWR)
        self._listener.close()
        with self._lock:
            open_now = list(self._open)
        for sock in open_now:
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)
        self._thread.join(timeout=5)

    def _accept(self) -> None:
        while not self._stopping:
            try:
                sock, _addr = self._listener.accept()
            except OSError:
                return  # closed by stop()
            with self._lock:
                full = len(self._open) >= 2 * MAX_CONNECTIONS
                if not full:
                    self._open.add(sock)
            if full:
                with contextlib.suppress(OSError):
                    sock.sendall(_http_refusal("503 Service Unavailable", f"more than {MAX_CONNECTIONS} clients"))
                sock.close()
                continue
            threading.Thread(target=self._serve, args=(sock,), name="live-door-client", daemon=True).start()

    def _forget(self, *socks: socket.socket) -> None:
        with self._lock:
            for sock in socks:
                self._open.discard(sock)
        for sock in socks:
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)
            sock.close()

    def _serve(self, client: socket.socket) -> None:
        try:
            client.settimeout(HANDSHAKE_TIMEOUT_S)
            head, rest = _read_head(client)
            origins = _header_values(head, b"origin")
            reason = ("more than one Origin header" if len(origins) > 1
                      else origin_refusal(origins[0] if origins else None, self.origins))
            if reason:
                self.refused += 1
                client.sendall(_http_refusal("403 Forbidden", f"rhino-lab --live: {reason}"))
                self.on_refused(reason)
                self._forget(client)
                return
            presented = presented_token(head)
            holds_token = self._token is not None and presented is not None \
                and secrets.compare_digest(presented.encode(), self._token.encode())
            upstream = socket.create_connection(("127.0.0.1", self.upstream_port), timeout=HANDSHAKE_TIMEOUT_S)
        except (OSError, ValueError):
            self._forget(client)  # a broken or endless handshake: nothing was passed on
            return
        with self._lock:
            self._open.add(upstream)
        topic = DOOR_TOPIC_PREFIX + secrets.token_hex(16)
        try:
            upstream.sendall(head)
            reply, after = _read_head(upstream)
            client.sendall(reply + after)
            if b" 101 " in reply.split(b"\r\n", 1)[0] + b" ":
                self.on_pass(topic, holds_token)
                upstream.sendall(door_advertise_frame(topic) + rest)
            client.settimeout(None)
            upstream.settimeout(None)
        except (OSError, ValueError):
            self._forget(client, upstream)
            return
        back = threading.Thread(target=self._relay, args=(upstream, client), name="live-door-out", daemon=True)
        back.start()
        self._relay(client, upstream)
        back.join()
        self._forget(client, upstream)
        try:
            self.on_close(topic)
        except Exception:  # the server's business; this thread only must not die with a traceback
            _log.exception("live: a client's leave failed")

    def _relay(self, source: socket.socket, sink: socket.socket) -> None:
        """Bytes from source to sink until either closes; then both directions end."""
        try:
            while chunk := source.recv(65536):
                sink.sendall(chunk)
        except OSError:
            pass
        for sock in (source, sink):
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)

