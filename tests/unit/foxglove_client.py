"""A small client of the Foxglove WebSocket protocol (`foxglove.sdk.v1`) for the live-server tests.

It speaks the protocol itself over the `websockets` package (a dev dependency):
the SDK has no client of its own. JSON text frames for control (serverInfo,
advertise, subscribe, client advertise), binary frames for data: server
message data (op 1: subscription id, log time, payload), client message data
(op 1: channel id, payload), service call request (op 2) and response (op 3).
"""

from __future__ import annotations

import json
import struct
import time

from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"


class FoxgloveClient:
    def __init__(self, url: str, timeout_s: float = 5.0, origin: str | None = None) -> None:
        """`origin`: the Origin header a browser page would send (None: none, as a local tool)."""
        self._connection = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=timeout_s, close_timeout=1,
                                   origin=origin)
        self.ws = self._connection.__enter__()  # websockets wants the context-manager form
        self.timeout_s = timeout_s
        self.channels: dict[str, dict] = {}  # topic -> the server's advertisement
        self.services: dict[str, dict] = {}
        self.subscriptions: dict[int, str] = {}  # subscription id -> topic
        self.info = self._next_json("serverInfo")

    def close(self) -> None:
        self._connection.__exit__(None, None, None)

    def __enter__(self) -> FoxgloveClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ receiving
    def _take(self, frame) -> tuple[str, int, bytes] | None:
        """Note a control message; return (topic, log_time_ns, payload) of a data message."""
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg["op"] == "advertise":
                self.channels.update({c["topic"]: c for c in msg["channels"]})
            elif msg["op"] == "advertiseServices":
                self.services.update({s["name"]: s for s in msg["services"]})
            self._last_json = msg
            return None
        if frame[0] == 1:
            sub_id, log_time_ns = struct.unpack_from("<IQ", frame, 1)
            return (self.subscriptions.get(sub_id, "?"), log_time_ns, bytes(frame[13:]))
        if frame[0] == 3:
            self._last_response = bytes(frame[1:])
        return None

    def _next_json(self, op: str) -> dict:
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            self._last_json = None
            self._take(self.ws.recv(timeout=max(0.01, deadline - time.monotonic())))
            if self._last_json is not None and self._last_json["op"] == op:
                return self._last_json
        raise TimeoutError(f"no {op} within {self.timeout_s} s")

    def wait_channels(self, *topics: str) -> None:
        deadline = time.monotonic() + self.timeout_s
        while not all(t in self.channels for t in topics):
            if time.monotonic() > deadline:
                raise TimeoutError(f"not advertised: {set(topics) - set(self.channels)}")
            self._take(self.ws.recv(timeout=self.timeout_s))

    def message(self, predicate=lambda topic, t, payload: True, timeout_s: float | None = None):
        """The next data message that fits `predicate`: (topic, log_time_ns, payload, received_ns)."""
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no matching message")
            got = self._take(self.ws.recv(timeout=left))
            received_ns = time.time_ns()
            if got is not None and predicate(*got):
                return (*got, received_ns)

    # ------------------------------------------------------------ sending
    def subscribe(self, *topics: str) -> None:
        self.wait_channels(*topics)
        subs = []
        for topic in topics:
            sub_id = len(self.subscriptions) + 1
            self.subscriptions[sub_id] = topic
            subs.append({"id": sub_id, "channelId": self.channels[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def advertise(self, channel_id: int, topic: str, schema_name: str = "geometry_msgs/PointStamped") -> None:
        self.ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": channel_id, "topic": topic, "encoding": "json", "schemaName": schema_name}]}))

    def publish(self, channel_id: int, message: dict) -> None:
        self.ws.send(bytes([1]) + struct.pack("<I", channel_id) + json.dumps(message).encode())

    def call_service(self, name: str, payload: bytes = b"{}", call_id: int = 1) -> bytes:
        """Call a service and return the response payload."""
        deadline = time.monotonic() + self.timeout_s
        while name not in self.services:
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name} not advertised")
            self._take(self.ws.recv(timeout=self.timeout_s))
        encoding = b"json"
        self.ws.send(bytes([2]) + struct.pack("<III", self.services[name]["id"], call_id, len(encoding))
                     + encoding + payload)
        self._last_response = None
        while self._last_response is None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no response from {name}")
            frame = self.ws.recv(timeout=left)
            if isinstance(frame, str) and json.loads(frame)["op"] == "serviceCallFailure":
                raise RuntimeError(json.loads(frame)["message"])
            self._take(frame)
        _service_id, _call_id, enc_len = struct.unpack_from("<III", self._last_response, 0)
        return self._last_response[12 + enc_len:]
