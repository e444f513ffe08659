"""MarkCommander's routines (ported in markcommander.py) against the simulated Mark IV on a real pty.

MarkCommander concludes nothing after a hard home or a move (it reads nothing): those tests
read the state themselves, with the commands of the Mark IV reference, the way a careful host would.
"""

import select
import time

import pytest
from markcommander import (
    ANSWERING,
    Terminal,
    go_to_kinematic_home,
    go_to_position,
    hard_home,
    read_configuration,
)

ARM = "BCDEF"
TIMEOUT_S = 2.0


@pytest.fixture
def terminal():
    t = Terminal(cmd_timeout_s=TIMEOUT_S)
    yield t
    t.disconnect()


def _read(terminal: Terminal, cmd: str) -> int:
    reply = terminal.send_sync(cmd)
    assert reply.lstrip("-").isdigit(), f"{cmd!r} answered {reply!r}"
    return int(reply)


def _wait_idle(terminal: Terminal, timeout_s: float = 20.0) -> int:
    """Poll SS until bit 7 (a motor busy) clears; the last SS value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ss = _read(terminal, "ss")
        if not ss & 0x80:
            return ss
    raise AssertionError(f"SS still busy after {timeout_s} s")


def test_the_silent_commands_answer_nothing(serve, terminal):
    path, _ = serve("mark4")
    terminal.connect(path)
    for cmd in ("th", "pd,f,40", "mc", "hh"):
        assert not terminal.send_async(cmd)
    # Waiting with select: changing the port's timeout would reconfigure it (row 9).
    assert select.select([terminal.port.fd], [], [], 0.3)[0] == []  # a reply would corrupt the next read
    assert "TH" not in ANSWERING


def test_configuration_after_th_is_host_mode(serve, terminal):
    path, _ = serve("mark4")
    terminal.connect(path)
    before = read_configuration(terminal)
    assert before is not None and before["host_mode"] == 0  # powers up under the pendant
    terminal.send_async("th")
    after = read_configuration(terminal)
    assert after is not None and after["host_mode"] == 1
    assert after["xyz"] == 0  # MarkCommander's decode of bit 2 is always 0


def test_status_reads_at_rest_and_while_moving(serve, terminal):
    path, _ = serve("mark4")
    terminal.connect(path)
    terminal.send_async("th")
    assert _read(terminal, "ss") & 0xC0 == 0  # not busy, no error
    assert _read(terminal, "sa") == 0
    assert _read(terminal, "se") == 0
    assert [_read(terminal, f"pa,{m.lower()}") for m in ARM] == [0] * 5
    rl = _read(terminal, "rl")
    assert 0 <= rl <= 255
    assert rl & 0b1100_0000 == 0b1100_0000  # G and H: no switch reads 1 (open)
    assert rl & 0b0011_1110 == 0  # B..F on their switches at hard home
    go_to_position(terminal, 0, 0, 0, 0, 400)
    assert _read(terminal, "ss") & 0x80  # busy at once after mc
    assert _read(terminal, "sa") & (1 << 5)  # F moving
    assert _wait_idle(terminal) & 0x40 == 0
    assert _read(terminal, "pa,f") == 400
    assert _read(terminal, "rl") & (1 << 5)  # F left its switch
    assert _read(terminal, "se") == 0


def test_hard_home_homes_the_arm(serve, terminal, config):
    path, sim = serve("mark4")
    terminal.connect(path)
    go_to_position(terminal, 200, -400, 600, 800, -600)
    _wait_idle(terminal)
    hard_home(terminal)  # th, hh: nothing read
    _wait_idle(terminal, timeout_s=30.0)
    assert _read(terminal, "se") == 0  # no error stacked: the hard home succeeded
    assert [_read(terminal, f"pa,{m.lower()}") for m in ARM] == [0] * 5
    assert _read(terminal, "rl") & 0b0011_1110 == 0  # every arm switch closed
    truth = sim.ground_truth().true_counts
    assert all(abs(truth[m]) <= config.sim.switch_halfwidth_counts for m in ARM), truth


def test_kinematic_home_waits_for_the_move_then_zeroes_e(serve, terminal, config):
    path, sim = serve("mark4", clock="real")
    terminal.connect(path)
    polls = go_to_kinematic_home(terminal)
    assert polls > 0  # SS answered exactly 128 while moving: the loop waited
    assert "E" not in sim.ground_truth().moving  # so `ac,e` came after the move
    scale = config.controller.mark4_count_scale
    assert sim.ground_truth().true_counts["E"] == pytest.approx(1200 / scale, abs=1)
    assert _read(terminal, "pa,e") == 0  # ac,e: this pose is E = 0
    assert _read(terminal, "se") == 0
