"""Peers that flood, trickle, cut off or talk nonsense: every wait on the line ends, with a clear error.

Each driver call runs under a deadline in a helper thread, so a regression
fails the test instead of hanging the suite.
"""

import threading
import time
from dataclasses import replace

import pytest

from rhino.controller import ControllerError, DeviceLost, ProtocolError, Timeout, open_controller
from rhino.sim.noisy_peer import NoisyPeer, answer, flood, reads

DEADLINE_S = 15.0


def bounded(fn, deadline_s=DEADLINE_S):
    """Run `fn` in a thread; fail if it has not returned or raised within `deadline_s`."""
    out = {}

    def run():
        try:
            out["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            out["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    started = time.monotonic()
    thread.start()
    thread.join(deadline_s)
    assert not thread.is_alive(), f"still waiting on the line after {deadline_s} s"
    out["elapsed_s"] = time.monotonic() - started
    return out


def quick(config):
    """The config with a short reply timeout, so slow peers fail fast."""
    return replace(config, controller=replace(config.controller, reply_timeout_s=0.1))


def _open_and(url, protocol, config, act):
    c = open_controller(url, protocol, config)
    try:
        return act(c)
    finally:
        c.close()


@pytest.mark.parametrize("payload", [bytes(range(256)), b"\r\n", b"\r"], ids=["garbage", "crlf", "cr"])
@pytest.mark.parametrize("act", ["status", "move"])
def test_a_flooding_peer_fails_with_the_noise_shown(protocol, config, payload, act):
    def go(c):
        return c.status() if act == "status" else c.move_to({"F": 50})

    with NoisyPeer(flood(payload)) as peer:
        out = bounded(lambda: _open_and(peer.url, protocol, config, go))
    error = out.get("error")
    assert isinstance(error, ProtocolError), out
    text = str(error)
    assert "bytes of noise arrived" in text
    assert set(error.raw) <= set(payload) and len(error.raw) <= 1024  # what came, and a bounded amount
    assert repr(error.raw[:40]) in text  # shown...
    assert len(text) < 400  # ...cut short


def test_the_noise_message_names_the_command_and_the_count(config):
    with NoisyPeer(flood(b"\x13")) as peer:
        out = bounded(lambda: _open_and(peer.url, "mark3", config, lambda c: c.status()))
    text = str(out["error"])
    assert text.startswith("no reply to b'A?\\r' within 0.5 s: ")
    assert "1024 bytes of noise arrived without a pause" in text
    assert "b'\\x13\\x13\\x13" in text and "(the first 40 of 1024 bytes)" in text


def test_a_peer_that_trickles_its_answer_times_out(config):
    # "123\r" a byte every 0.08 s: a valid answer, far too slow for a 0.1 s reply timeout.
    with NoisyPeer(answer(b"123\r", byte_gap_s=0.08)) as peer:
        out = bounded(lambda: _open_and(peer.url, "mark4", quick(config), lambda c: c.status()))
    assert isinstance(out["error"], ProtocolError | Timeout), out


def test_a_peer_that_closes_mid_reply_is_a_lost_device(protocol, config):
    with NoisyPeer(answer(b"123\r", cut_after=1)) as peer:
        out = bounded(lambda: _open_and(peer.url, protocol, config, lambda c: c.status()))
    assert isinstance(out["error"], DeviceLost | ProtocolError), out
    assert "lost the controller" in str(out["error"]) or "raw bytes" in str(out["error"])


def test_an_answer_too_long_for_a_line_is_a_protocol_error(config):
    with NoisyPeer(answer(b"1" * 40 + b"\r")) as peer:
        out = bounded(lambda: _open_and(peer.url, "mark4", quick(config), lambda c: c.status()))
    assert isinstance(out["error"], ProtocolError)
    assert "runs past 16 bytes without a CR" in str(out["error"])


def test_a_controller_error_is_what_the_cli_catches(config):
    # The CLI maps RhinoError to exit 2: the flood's error must be one.
    with NoisyPeer(flood(b"\r")) as peer:
        out = bounded(lambda: _open_and(peer.url, "mark4", config, lambda c: c.status()))
    assert isinstance(out["error"], ControllerError)


def test_a_position_beyond_any_travel_is_a_protocol_error(config):
    # Valid form (7 digits and CR), absurd value: not believed, not shown as the arm's place.
    with NoisyPeer(reads({b"SS": b"0\r", b"PA": b"9999999\r"})) as peer:
        out = bounded(lambda: _open_and(peer.url, "mark4", quick(config), lambda c: c.read_counts()))
    assert isinstance(out["error"], ProtocolError)
    assert "is 9999999, beyond any motor's travel" in str(out["error"])


def test_a_huge_jog_is_refused_even_without_joint_limits(sim, protocol, config):
    from rhino.errors import RhinoError

    free = replace(config, limits_deg=None)  # as with --dh FILE: no joint limits to refuse it
    c = open_controller(sim.url(protocol), protocol, free)
    try:
        out = bounded(lambda: c.jog("F", 10**12), deadline_s=5)
        assert isinstance(out["error"], RhinoError)
        assert "beyond any motor's travel" in str(out["error"]) and "nothing sent" in str(out["error"])
        assert c.read_counts()["F"] == 0
    finally:
        c.close()
