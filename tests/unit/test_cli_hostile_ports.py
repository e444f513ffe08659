"""`rhino-lab` against ports that are wrong or peers that misbehave: exit 2, one clear line, no traceback."""

import json
import subprocess
import sys

import pytest

from rhino.sim.noisy_peer import NoisyPeer, answer, flood

CLI = [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())"]


def cli(*argv, timeout_s=30):
    return subprocess.run([*CLI, "--no-record", *argv], capture_output=True, text=True, timeout=timeout_s)


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
@pytest.mark.parametrize("payload", [b"\x00\x13\xff", b"\r\n"], ids=["garbage", "blank-lines"])
def test_status_on_a_flooding_peer_exits_2_with_the_noise(protocol, payload):
    with NoisyPeer(flood(payload)) as peer:
        result = cli("--protocol", protocol, "--port", peer.url, "status")
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rhino-lab: no reply to "), result.stderr
    assert "bytes of noise arrived" in lines[0] and "(the first 40 of " in lines[0]


@pytest.mark.parametrize(
    "url, message",
    [
        ("socket://", "socket://: expected socket://HOST:PORT, e.g. socket://localhost:7777"),
        ("socket://localhost", "expected socket://HOST:PORT"),
        ("socket://localhost:99999", "socket://localhost:99999: port must be 1-65535"),
        ("socket://localhost:abc", "the port 'abc' is not a number"),
        ("rfc2217://host:99999", "rfc2217://host:99999: port must be 1-65535"),
        ("socket://localhost:7777?foo=1", "socket:// takes only the options logging, not 'foo'"),
        ("socket://localhost:7777?logging=loud", "logging must be one of debug|info|warning|error"),
        ("loop://?logging=bogus", "logging must be one of debug|info|warning|error"),
        ("rfc2217://localhost:2217?timeout=nan", "timeout must be a number of seconds above 0"),
        ("foo://x", "unknown kind of port 'foo://': expected a device path"),
        ("spy://x", "rhinosim://[NAME][?protocol=mark3|mark4&clock=real|fast]"),
        ("/dev/does-not-exist", "/dev/does-not-exist: no such device"),
        ("/etc/hostname", "is a file, not a serial device"),
        ("/dev/null", "/dev/null is not a serial port"),
        ("rhinosim://?protocol=mark9", 'protocol must be "mark3" or "mark4", got "mark9"'),
        ("rhinosim://?protocol=mark4", "says protocol=mark4 but the controller protocol is mark3"),
        ("rhinosim://?drop=nan", "must be between 0 and 1"),
    ],
)
def test_a_bad_port_url_says_what_a_valid_one_looks_like(url, message):
    from app.cli import main

    result = subprocess.run([*CLI, "--no-record", "--port", url, "status", "--json"],
                            capture_output=True, text=True, timeout=30) if url.startswith("loop") else None
    if result is not None:  # pyserial's loop:// raised a KeyError traceback before
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
        assert message in json.loads(result.stdout)["error"]
        return
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["--no-record", "--port", url, "status"])
    assert code == 2
    assert message in err.getvalue() and "NoneType" not in err.getvalue()


def test_the_app_uses_the_same_check(config):
    from app.lab.settings import AppSettings, open_robot
    from rhino.controller import PortUrlError

    with pytest.raises(PortUrlError, match="port must be 1-65535"):
        open_robot(config, AppSettings(port_url="socket://localhost:0"))


def test_a_good_url_with_a_pyserial_option_still_opens(config):
    from rhino.controller import open_controller

    with NoisyPeer(answer(b"0\r")) as peer:
        c = open_controller(peer.url + "?logging=error", "mark4", config)
        assert c.status().counts["F"] == 0
        c.close()
