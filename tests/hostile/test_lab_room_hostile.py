"""Hostile input to a lab room (issue 25): a Zenoh config nested to crash Zenoh's parser, e-stop
payloads that are not requests, a recorded e-stop sent after the station restarted, and a flood
of e-stop queries. Each is refused with a sentence; nothing crashes, hangs or floods the log."""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

import pytest

from app.network.estop_proof import make_request
from app.network.lab_net import NetOptions, open_session
from app.network.station import ESTOP_LINES_PER_S, StationPublisher
from rhino.topics.bus import Bus
from tests.lab_room import free_port

REPO = Path(__file__).resolve().parents[2]
SECRET = "lab-s3cret"


@pytest.fixture
def deep_config(tmp_path) -> Path:
    path = tmp_path / "deep.json5"
    path.write_text("{a: " + "[" * 100_000 + "]" * 100_000 + "}")  # 200 KB: exit 139 before the check
    return path


@pytest.mark.parametrize("argv", [
    ["--station", "b1", "--zenoh-config", "{c}", "station", "--demo", "idle", "--camera", "off"],
    ["--zenoh-config", "{c}", "router", "--listen", "tcp/127.0.0.1:{port}"],
    ["--zenoh-config", "{c}", "classroom"],
], ids=["station", "router", "classroom"])
def test_a_deeply_nested_zenoh_config_is_refused_not_a_segfault(argv, deep_config, tmp_path):
    argv = [a.format(c=deep_config, port=free_port()) for a in argv]
    done = subprocess.run([sys.executable, "-m", "app.cli", "--record-dir", str(tmp_path / "rec"), *argv],
                          capture_output=True, text=True, timeout=120, cwd=REPO, stdin=subprocess.DEVNULL)
    assert done.returncode == 2, (done.returncode, done.stderr[-500:])
    assert "expected objects and arrays at most 32 deep" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and done.stderr.startswith("rhino-lab")
    assert not (tmp_path / "rec").exists() or not any((tmp_path / "rec").iterdir())


def test_an_oversized_zenoh_config_is_refused(tmp_path):
    from app.network.lab_net import NetError, session_config

    big = tmp_path / "big.json5"
    big.write_text("{ metadata: { x: \"" + "a" * 300_000 + "\" } }")
    with pytest.raises(NetError, match="too large for a Zenoh config file"):
        session_config(NetOptions(config_path=big), "peer")


class FakeQuery:
    """What `_on_estop` reads of a Zenoh query, and what it answers."""

    def __init__(self, payload: bytes, key: str = "rhino/bench1/station/estop") -> None:
        self.payload = type("P", (), {"to_bytes": lambda _self: payload})()
        self.key_expr = key
        self.answers: list[bytes] = []

    def reply(self, key: str, data: bytes) -> None:
        self.answers.append(data)


def lab_config(folder: Path, endpoint: str) -> Path:
    path = folder / "lab.json5"
    path.write_text(f'{{connect: {{endpoints: ["{endpoint}"]}}, scouting: {{multicast: {{enabled: false}}}}, '
                    f'transport: {{auth: {{usrpwd: {{user: "rhino-lab", password: "{SECRET}"}}}}}}}}')
    return path


def publisher(config: Path, now_ns: list[int], now_s: list[float] | None = None,
              logs: list[str] | None = None, stops: list[str] | None = None) -> StationPublisher:
    return StationPublisher(Bus(), NetOptions(station="bench1", config_path=config), robot="simulator",
                            estop=(stops if stops is not None else []).append,
                            log=lambda text, level: (logs if logs is not None else []).append(text),
                            clock_ns=lambda: now_ns[0], log_clock_s=lambda: (now_s or [0.0])[0])


def test_malformed_e_stop_payloads_on_a_real_station_get_a_refusal_and_no_traceback(tmp_path, caplog):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    (tmp_path / "users.txt").write_text(f"rhino-lab:{SECRET}\n")
    router_config = tmp_path / "router.json5"
    router_config.write_text('{transport: {auth: {usrpwd: {dictionary_file: "%s"}}}, '
                             "scouting: {multicast: {enabled: false}}}" % (tmp_path / "users.txt"))
    router = open_session(NetOptions(endpoint=endpoint, config_path=router_config), "router")
    config = lab_config(tmp_path, endpoint)
    stops: list[str] = []
    station = publisher(config, [0], stops=stops)
    now_ns = [1_000 * 10**9]
    station.clock_ns = lambda: now_ns[0]
    station.start()
    caplog.set_level(logging.DEBUG)
    asker = open_session(NetOptions(config_path=config), "client")
    try:
        hostile = [b"[" * 4096, b"{" * 3000, b'{"sender": "ta", "time_ns": 1e400, "nonce": "n", "mac": "m"}',
                   b'{"sender": ["x"], "time_ns": 1, "nonce": "n"}', b'{"sender": "ta", "time_ns": true, "nonce": "n"}',
                   b'{"sender": "ta", "time_ns": NaN, "nonce": "n"}', b"\xff\xfe", b'"just a string"']
        for payload in hostile:
            replies = [r for r in asker.get("rhino/bench1/station/estop", payload=payload, timeout=5)
                       if r.ok is not None]
            assert len(replies) == 1, payload[:40]
            answer = replies[0].ok.payload.to_bytes().decode()
            assert answer.startswith("refused: an e-stop request needs JSON"), (payload[:40], answer)
        assert stops == [] and station.refused == len(hostile)
        assert "Traceback" not in caplog.text and not [r for r in caplog.records if r.exc_info]
    finally:
        asker.close()
        station.stop()
        router.close()


def test_a_request_from_before_the_station_started_is_refused_after_a_restart(tmp_path):
    """The nonces live in memory: the restarted station refuses every request older than its start."""
    config = lab_config(tmp_path, f"tcp/127.0.0.1:{free_port()}")
    secret = SECRET.encode()
    key = "rhino/bench1/station/estop"
    made_ns = 1_000 * 10**9
    request = make_request(secret, key, "ta-laptop", made_ns, "n1")
    first_stops: list[str] = []
    first = publisher(config, [made_ns - 10**9], stops=first_stops)
    first._checker.started_ns = made_ns - 10**9  # what start() sets: its start by its clock
    first.clock_ns = lambda: made_ns + 10**8
    query = FakeQuery(request)
    first._on_estop(query)
    assert first_stops == ["ta-laptop"] and query.answers[0].startswith(b"stopped")
    # Restarted 5 s later, well inside the request's 30 s of age: refused all the same.
    restarted_stops: list[str] = []
    restarted = publisher(config, [made_ns + 5 * 10**9], stops=restarted_stops)
    replay = FakeQuery(request)
    restarted._on_estop(replay)
    assert restarted_stops == []
    assert b"before this station started" in replay.answers[0], replay.answers


def test_three_thousand_e_stop_queries_write_a_few_log_lines_and_count_the_rest(tmp_path):
    config = lab_config(tmp_path, f"tcp/127.0.0.1:{free_port()}")
    logs: list[str] = []
    now_s = [0.0]
    station = publisher(config, [10**12], now_s=now_s, logs=logs)
    queries = [FakeQuery(b'{"sender": "x\\u001b[2J", "time_ns": 0, "nonce": "n%d"}' % i) for i in range(3000)]
    for query in queries:
        station._on_estop(query)
    assert all(q.answers for q in queries), "every query is answered"
    assert len(logs) == ESTOP_LINES_PER_S, logs
    now_s[0] = 1.0  # the next second: one more line, which says how many were dropped
    station._on_estop(FakeQuery(b"[]"))
    assert len(logs) == ESTOP_LINES_PER_S + 1
    assert f"({3000 - ESTOP_LINES_PER_S} more from refused dropped)" in logs[-1], logs[-1]
    assert not any("\x1b" in line for line in logs)
