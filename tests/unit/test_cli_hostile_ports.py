"""`rhino-lab` against ports that are wrong or peers that misbehave: exit 2, one clear line, no traceback."""

import subprocess
import sys

import pytest

from rhino.sim.noisy_peer import NoisyPeer, flood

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
    assert len(lines) == 1 and lines[0].startswith("rhino-lab: no reply to ")
    assert "bytes of noise arrived" in lines[0] and "(the first 40 of " in lines[0]
