"""Global options work before or after the command, as people type them."""

import json

import pytest

from app.cli import build_parser, main
from rhino.config import load_default_config
from rhino.model.robotica import from_dh_table, write_robotica

# Every global option with a value to give it, and the attribute it sets.
GLOBALS = [
    (["--robot", "r.toml"], "robot", "r.toml"),
    (["--dh", "t.txt"], "dh", "t.txt"),
    (["--record-dir", "/tmp/rec"], "record_dir", "/tmp/rec"),
    (["--no-record"], "no_record", True),
    (["--port", "loop://"], "port", "loop://"),
    (["--protocol", "mark4"], "protocol", "mark4"),
    (["--sim-clock", "fast"], "sim_clock", "fast"),
    (["--camera", "off"], "camera", "off"),
    (["--live", "9000"], "live", 9000),
    (["--live-host", "0.0.0.0"], "live_host", "0.0.0.0"),
    (["--live-control"], "live_control", True),
    (["--live-token", "s3cret-lab"], "live_token", "s3cret-lab"),
    (["--live-origin", "https://lab.example.org"], "live_origin", ["https://lab.example.org"]),
    (["--station", "bench3"], "station", "bench3"),
    (["--zenoh", "tcp/127.0.0.1:7447"], "zenoh", "tcp/127.0.0.1:7447"),
    (["--zenoh-config", "lab.json5"], "zenoh_config", "lab.json5"),
    (["--station-camera-hz", "4"], "station_camera_hz", 4.0),
]
COMMANDS = [["fk", "0", "90", "-90", "0", "0"], ["status"], ["dh", "show"], ["sim"], ["hanoi", "--from", "1", "--to", "3"]]


def test_every_global_option_is_tested_here():
    parser = build_parser()
    # --calibration is the app's own (`rhino-lab [app] --calibration FILE`): vision and pick-place have theirs.
    top = {s for a in parser._actions for s in a.option_strings} - {"-h", "--help", "--version", "--calibration"}
    assert top == {opt[0] for opt, _, _ in GLOBALS}


@pytest.mark.parametrize(("option", "dest", "value"), GLOBALS)
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c[:2]))
def test_a_global_option_before_or_after_the_command_means_the_same(option, dest, value, command):
    parser = build_parser()
    before = parser.parse_args([*option, *command])
    after = parser.parse_args([*command, *option])
    assert getattr(before, dest) == getattr(after, dest) == value


def test_not_given_after_the_command_keeps_the_default_or_the_value_given_before():
    parser = build_parser()
    assert parser.parse_args(["status"]).protocol == "mark3"
    assert parser.parse_args(["--protocol", "mark4", "status"]).protocol == "mark4"
    assert parser.parse_args(["--protocol", "mark3", "status", "--protocol", "mark4"]).protocol == "mark4"


@pytest.fixture
def table(tmp_path):
    path = tmp_path / "table.txt"
    path.write_text(write_robotica(from_dh_table(load_default_config().dh)))
    return str(path)


@pytest.mark.parametrize("where", ["before", "after"])
def test_fk_with_a_dh_file_in_either_position(capsys, table, where):
    angles = ["0", "90", "-90", "0", "0"]
    argv = ["--dh", table, "fk", "--json", *angles] if where == "before" else ["fk", "--dh", table, "--json", *angles]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["angles_deg"] == [0.0, 90.0, -90.0, 0.0, 0.0]


def test_status_with_the_clock_and_json_after_the_command(capsys, tmp_path):
    assert main(["status", "--sim-clock", "fast", "--json", "--record-dir", str(tmp_path)]) == 0
    assert json.loads(capsys.readouterr().out)["counts"]["F"] == 0
    assert len(list(tmp_path.glob("*.mcap"))) == 1


def test_sim_takes_the_protocol_without_a_pty_flag():
    args = build_parser().parse_args(["sim", "--protocol", "mark4"])
    assert args.protocol == "mark4" and args.pty is False and args.handler.__name__ == "run_sim"


@pytest.mark.parametrize(("argv", "port", "command"), [
    (["--live", "status"], 8765, "status"),
    (["--live", "9000", "status"], 9000, "status"),
    (["status", "--live"], 8765, "status"),
    (["status"], None, "status"),
])
def test_live_takes_a_port_only_when_digits_follow(argv, port, command):
    from app.cli.live_cmds import attach_live_port

    args = build_parser().parse_args(attach_live_port(argv))
    assert args.live == port and args.command == command
