"""A lab room on Zenoh: the key layout, the options, and opening a session (issue 17).

Every station publishes its bus under `rhino/<station>/<topic>` (the topic
without its leading slash), with the recording's encoding (`recordings.codec`):

    rhino/bench3/robot/joint_states        foxglove.JointStates JSON, as recorded
    rhino/bench3/camera/image/compressed   2 Hz JPEG thumbnails (the recording keeps every frame)
    rhino/bench3/station/status            rhino.StationStatus, 8 Hz: the heartbeat a tile shows
    rhino/bench3/station/estop             the station's queryable: the one remote command
    rhino/bench3                           the station's liveliness token (seen to come and go)

A station is a Zenoh peer that connects to the lab's router and retries in the
background, so it starts and keeps running without the network; a classroom
is a client of the router. `zenoh` is imported only when a session opens.

>>> topic_key("bench3", "/robot/joint_states")
'rhino/bench3/robot/joint_states'
>>> station_of_key("rhino/bench3/station/status"), topic_of_key("rhino/bench3/camera/image/compressed")
('bench3', '/camera/image/compressed')
>>> check_station_name("bench 3")
Traceback (most recent call last):
app.network.lab_net.NetError: station name 'bench 3': expected 1-32 letters, digits, '-' or '_' (e.g. bench3)
>>> check_endpoint("192.168.1.10:7447")
Traceback (most recent call last):
app.network.lab_net.NetError: Zenoh endpoint '192.168.1.10:7447': expected PROTOCOL/HOST:PORT, e.g. tcp/192.168.1.10:7447 (protocols: tcp, udp, tls, quic)
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from recordings.errors import RecordingError
from rhino.files import json5_depth

ROOT = "rhino"
STATUS_SUFFIX = "station/status"
ESTOP_SUFFIX = "station/estop"
DEFAULT_ROUTER_PORT = 7447  # Zenoh's own default port
DEFAULT_LISTEN = f"tcp/0.0.0.0:{DEFAULT_ROUTER_PORT}"  # a router given neither --listen nor listen.endpoints
THUMBNAIL_HZ = 2.0
THUMBNAIL_WIDTH_PX = 160
STATUS_HZ = 8.0  # the heartbeat: a tile updates at 5 Hz or more, with a margin
MAX_PAYLOAD_BYTES = 1_000_000  # larger payloads on a station's key are dropped (a thumbnail is ~5 kB)
# A Zenoh config is a few kB, nested five or six deep; Zenoh's own parser recurses without a
# bound (a 200 KB nest of '[' killed the process with SIGSEGV), so a file is checked first.
MAX_CONFIG_BYTES = 256_000
MAX_CONFIG_DEPTH = 32
_NAME = re.compile(r"[A-Za-z0-9_-]{1,32}")
_ENDPOINT = re.compile(r"(tcp|udp|tls|quic)/\S+:\d{1,5}")


class NetError(RecordingError):
    """A lab-room session cannot open or a name is malformed; the text says what is expected."""


@dataclass(frozen=True)
class NetOptions:
    """How a station or a classroom reaches the lab's network."""

    station: str | None = None  # this machine's station name (None: not a station)
    endpoint: str | None = None  # the router, "tcp/192.168.1.10:7447"
    config_path: Path | None = None  # a Zenoh config file (JSON5): credentials, TLS, endpoints
    thumbnail_hz: float = THUMBNAIL_HZ
    thumbnail_width_px: int = THUMBNAIL_WIDTH_PX

    @property
    def enabled(self) -> bool:
        return self.endpoint is not None or self.config_path is not None


def check_station_name(name: str) -> str:
    """`name` if it can be one chunk of a key (no '/', '*', spaces); NetError otherwise."""
    if not _NAME.fullmatch(name):
        raise NetError(f"station name {name!r}: expected 1-32 letters, digits, '-' or '_' (e.g. bench3)")
    return name


def check_endpoint(endpoint: str) -> str:
    """`endpoint` if it has Zenoh's locator form; NetError naming the expected form otherwise."""
    if not _ENDPOINT.fullmatch(endpoint):
        raise NetError(f"Zenoh endpoint {endpoint!r}: expected PROTOCOL/HOST:PORT, e.g. "
                       f"tcp/192.168.1.10:{DEFAULT_ROUTER_PORT} (protocols: tcp, udp, tls, quic)")
    return endpoint


def station_key(station: str) -> str:
    return f"{ROOT}/{station}"


def topic_key(station: str, topic: str) -> str:
    return f"{ROOT}/{station}/{topic.lstrip('/')}"


def status_key(station: str) -> str:
    return f"{ROOT}/{station}/{STATUS_SUFFIX}"


def estop_key(station: str | None) -> str:
    """One station's e-stop, or every station's (None)."""
    return f"{ROOT}/{station or '*'}/{ESTOP_SUFFIX}"


def station_of_key(key: str) -> str | None:
    parts = key.split("/")
    return parts[1] if len(parts) >= 2 and parts[0] == ROOT else None


def topic_of_key(key: str) -> str | None:
    """The bus topic a station's key carries ('/robot/joint_states'), None for the station's own keys."""
    parts = key.split("/", 2)
    if len(parts) < 3 or parts[0] != ROOT or parts[2].startswith("station/"):
        return None
    return "/" + parts[2]


def _checked_config_text(path: Path) -> None:
    """NetError unless `path` is small and shallow enough to hand to Zenoh's parser."""
    size = path.stat().st_size
    if size > MAX_CONFIG_BYTES:
        raise NetError(f"{path}: {size} bytes is too large for a Zenoh config file "
                       f"(expected at most {MAX_CONFIG_BYTES}; a lab's is a few kB)")
    text = path.read_bytes().decode("utf-8", "replace")
    depth = json5_depth(text)
    if depth > MAX_CONFIG_DEPTH:
        raise NetError(f"{path}: nested {depth} deep, not a Zenoh config file "
                       f"(expected objects and arrays at most {MAX_CONFIG_DEPTH} deep)")


def _load_config(options: NetOptions) -> Any:
    import zenoh

    if options.config_path is None:
        return zenoh.Config()
    path = options.config_path
    if not path.is_file():
        raise NetError(f"{path}: no such Zenoh config file (expected a JSON5 file, see docs/ARCHITECTURE.md)")
    try:
        _checked_config_text(path)
    except OSError as exc:
        raise NetError(f"{path}: cannot read the Zenoh config file: {exc.strerror or exc}") from None
    try:
        return zenoh.Config.from_file(str(path))
    except Exception as exc:  # zenoh raises ZError with the parser's words
        raise NetError(f"{path}: not a Zenoh config file: {str(exc).splitlines()[0]}") from None


def session_config(options: NetOptions, mode: str) -> Any:
    """The Zenoh config for a station ("peer") or a classroom / router ("client" / "router").

    With only an endpoint: that router and nothing else (no multicast scouting, no
    peer mesh). With a config file, the file decides all but the mode and an
    endpoint given on the command line.
    """
    config = _load_config(options)
    config.insert_json5("mode", json.dumps(mode))
    if options.config_path is None:
        config.insert_json5("scouting/multicast/enabled", "false")
        config.insert_json5("scouting/gossip/enabled", "false")
    if options.endpoint is not None:
        key = "listen/endpoints" if mode == "router" else "connect/endpoints"
        config.insert_json5(key, json.dumps([check_endpoint(options.endpoint)]))
    elif mode == "router" and not listen_endpoints(config):
        # The file says nothing of where to listen: ours, said aloud (Zenoh's is tcp/[::]:7447).
        config.insert_json5("listen/endpoints", json.dumps([DEFAULT_LISTEN]))
    if mode == "peer":
        # Never wait for the router: open at once and keep retrying in the background.
        config.insert_json5("connect/timeout_ms", json.dumps({"router": -1, "peer": -1, "client": 0}))
        config.insert_json5("connect/exit_on_failure", json.dumps({"router": False, "peer": False, "client": False}))
    return config


def listen_endpoints(config: Any) -> list[str]:
    """The endpoints a config listens on as it says them ([] when it leaves them to Zenoh)."""
    try:
        endpoints = json.loads(config.get_json("listen/endpoints"))
    except Exception:
        return []
    if not isinstance(endpoints, list):  # Zenoh's default, per mode: the file set none
        return []
    return [e for e in endpoints if isinstance(e, str)] if isinstance(endpoints, list) else []


def open_session(options: NetOptions, mode: str) -> Any:
    """An open Zenoh session (NetError with what went wrong: the router unreachable or refusing us)."""
    import zenoh

    config = session_config(options, mode)
    try:
        return zenoh.open(config)
    except Exception as exc:
        where = options.endpoint or f"the endpoints of {options.config_path}"
        reason = str(exc).split(" at /")[0]
        raise NetError(f"cannot join the lab's network at {where}: {reason} (is the router running "
                       "(`rhino-lab router`)? do the user/password or certificates match the router's?)") from None


def lab_secret(options: NetOptions) -> bytes | None:
    """The key of the e-stop proof (`app.network.estop_proof`); None without one.

    `metadata.rhino_lab.estop_secret` of the config file when it has one (a room where each
    member has its own user/password, docs/lab-room/); otherwise the password of its
    `transport.auth.usrpwd` (a room that shares one user/password).
    """
    if options.config_path is None:
        return None
    config = _load_config(options)
    candidates = []
    try:  # Zenoh reads no deeper into the free-form `metadata` than the section itself
        metadata = json.loads(config.get_json("metadata"))
        ours = metadata.get("rhino_lab") if isinstance(metadata, dict) else None
        candidates.append(ours.get("estop_secret") if isinstance(ours, dict) else None)
    except Exception:
        pass
    try:
        candidates.append(json.loads(config.get_json("transport/auth/usrpwd/password")))
    except Exception:
        pass
    for secret in candidates:
        if isinstance(secret, str) and secret:
            return secret.encode()
    return None
