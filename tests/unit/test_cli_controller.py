"""`rhino-lab status|move|jog|grip|ungrip|home|sim` as a user runs them."""

import json
import subprocess
import sys

import pytest

from app.cli import main

FAST = ["--sim-clock", "fast"]
CLI = [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())"]


def run(capsys, *argv):
    code = main([*argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
def test_status_json(capsys, protocol):
    code, out, _ = run(capsys, *FAST, "--protocol", protocol, "status", "--json")
    assert code == 0
    payload = json.loads(out)
    assert payload == {
        "counts": {m: 0 for m in "ABCDEF"},
        "moving": [],
        "stalled": [],
        "limit_switches": {m: True for m in "ABCDEF"},
        "error": None,
        "counts_source": "host" if protocol == "mark3" else "controller",
    }


def test_move_prints_the_status_after_it(capsys):
    code, out, _ = run(capsys, *FAST, "move", "10", "-20", "-300", "400", "-50", "--json")
    assert code == 0
    assert json.loads(out)["counts"] == {"A": 0, "B": 10, "C": -20, "D": -300, "E": 400, "F": -50}


def test_a_refused_move_exits_2_and_says_why(capsys):
    code, out, _ = run(capsys, *FAST, "move", "0", "0", "0", "-400", "0", "--json")
    assert code == 2
    assert "theta2" in json.loads(out)["error"] and "nothing sent" in json.loads(out)["error"]
    code, _, err = run(capsys, *FAST, "jog", "G", "5")
    assert code == 2 and "unknown motor" in err


def test_jog_grip_ungrip_and_home(capsys):
    code, out, _ = run(capsys, *FAST, "--protocol", "mark4", "jog", "f", "-25", "--json")
    assert code == 0 and json.loads(out)["counts"]["F"] == -25
    code, out, _ = run(capsys, *FAST, "grip")
    assert code == 0 and "A=50" in out
    code, out, _ = run(capsys, *FAST, "ungrip", "--json")
    assert code == 0 and json.loads(out)["counts"]["A"] == 0
    for how in ("--hard", "--soft"):
        code, out, _ = run(capsys, *FAST, "home", how, "--json")
        assert code == 0 and json.loads(out)["counts"] == {m: 0 for m in "ABCDEF"}


def test_a_port_that_does_not_exist(capsys):
    code, _, err = run(capsys, "--port", "/dev/does-not-exist", "status")
    assert code == 2 and "/dev/does-not-exist: no such device (is the controller plugged in" in err


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
def test_sim_pty_prints_the_tty_and_serves_another_process():
    server = subprocess.Popen(
        [*CLI, "--sim-clock", "fast", "sim", "--protocol", "mark4", "--pty"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        tty = server.stdout.readline().strip()
        assert tty.startswith("/dev/")
        client = [*CLI, "--port", tty, "--protocol", "mark4"]
        moved = subprocess.run([*client, "move", "0", "0", "-100", "150", "60", "--json"],
                               capture_output=True, text=True, timeout=60)
        assert moved.returncode == 0, moved.stderr
        # The controller behind the pty lives on: a second process reads what the first did.
        status = subprocess.run([*client, "status", "--json"], capture_output=True, text=True, timeout=60)
        assert json.loads(status.stdout)["counts"]["E"] == 150
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.mark.parametrize(("protocol", "source"), [("mark3", "host"), ("mark4", "controller")])
def test_status_says_whose_counts_they_are(capsys, protocol, source):
    assert main(["--no-record", "--sim-clock", "fast", "--protocol", protocol, "status", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["counts_source"] == source
    assert main(["--no-record", "--sim-clock", "fast", "--protocol", protocol, "status"]) == 0
    text = capsys.readouterr().out
    assert ("a Mark III reports no positions: these counts are the host's" in text) == (protocol == "mark3")
