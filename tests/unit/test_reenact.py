"""`rhino-lab replay FILE --reenact`: the recorded commands again, on a fresh simulator, compared."""

import json

import pytest

from app.cli import main
from recordings.recorder import Recorder
from rhino.topics.bus import COMMAND, JOINT_STATES, SIM_WORLD, Bus
from rhino.topics.messages import ControllerCommand, JointStates, SimBlock, SimWorld

T0 = 10**9


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def hanoi_recording(tmp_path_factory):
    """A recorded `rhino-lab hanoi` run (two blocks, base 1 to 3, the fast clock) and its final towers."""
    folder = tmp_path_factory.mktemp("hanoi")
    code = main(["--sim-clock", "fast", "--record-dir", str(folder), "hanoi", "--from", "1", "--to", "3",
                 "--blocks", "2", "--json"])
    assert code == 0
    (path,) = folder.glob("*.mcap")
    return path


def test_the_reenactment_of_a_recorded_hanoi_run_reproduces_its_final_towers(capsys, hanoi_recording):
    code, out, err = run(capsys, "replay", hanoi_recording, "--reenact", "--json")
    report = json.loads(out)
    assert code == 0, report
    assert report["matches"] is True and report["final_differences"] == []
    assert report["recorded_towers"] == report["reenacted_towers"] == [[], [], [2, 1]]
    assert report["worlds_checked"] > 10 and report["commands_sent"] > 100


def test_the_text_report_names_the_towers_and_the_first_differences():
    from rhino.tasks.reenact import Difference, ReenactReport, report_lines

    report = ReenactReport(120, 2, "at 1.000 s: F? answered 'a', recorded 'b'", 12, 1,
                           (Difference(2 * 10**9, "tower1 is 3.00 cm from its recorded place"),),
                           ("tower1 is 3.00 cm from its recorded place",), ((), (), (2, 1)), ((), (2,), (1,)))
    lines = report_lines(report)
    assert lines[0] == "sent 120 recorded commands; 2 replies differed (first at 1.000 s: F? answered 'a', recorded 'b')"
    assert "compared 12 recorded /sim/world states: 1 differ" in lines
    assert "  at 2.000 s: tower1 is 3.00 cm from its recorded place" in lines
    assert "re-enacted towers: base 1: (empty); base 2: 2; base 3: 1" in lines
    assert lines[-1].startswith("at the end the re-enacted world differs: tower1")
    assert not report.matches


@pytest.fixture
def odd_recording(tmp_path):
    """A recording whose world cannot come from its commands: a block moved while only queries were sent."""
    bus = Bus()
    rec = Recorder(tmp_path / "odd.mcap")
    rec.start(bus)
    fresh = SimWorld((0.0, 125.0, -125.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0,
                     blocks=(SimBlock("single1", (30.0, -8.0, 0.0), "yellow", 3.8),))
    bus.publish(SIM_WORLD, fresh, log_time_ns=T0)
    for i in range(3):
        bus.publish(COMMAND, ControllerCommand("A?", " ", "cli", "mark3"), log_time_ns=T0 + (i + 1) * 10**7)
    moved = SimWorld(fresh.true_angles_deg, (0.0, 0.0, 0.0), 0.0, 0.0,
                     blocks=(SimBlock("single1", (35.0, -8.0, 0.0), "yellow", 3.8),))
    bus.publish(SIM_WORLD, moved, log_time_ns=T0 + 10**8)
    return rec.stop()


def test_a_world_that_differs_is_reported_and_exits_2(capsys, odd_recording):
    code, out, err = run(capsys, "replay", odd_recording, "--reenact")
    assert code == 2
    assert "single1 is 5.00 cm from its recorded place" in out
    assert err.startswith("rhino-lab: re-enact: the re-enacted world differs") and len(err.splitlines()) == 1
    code, out, _ = run(capsys, "replay", odd_recording, "--reenact", "--json")
    assert code == 2 and "single1 is 5.00 cm" in json.loads(out)["error"]
    code, out, _ = run(capsys, "replay", odd_recording, "--reenact", "--tolerance-cm", "6")
    assert code == 0


def test_a_real_robot_needs_a_confirmation(capsys, odd_recording):
    # pytest's stdin is no terminal: without --yes nothing is opened or sent.
    code, out, err = run(capsys, "--port", "/dev/ttyUSB_rhino_none", "replay", odd_recording, "--reenact")
    assert code == 2 and out == ""
    assert "moves a robot" in err and "--yes" in err and "nothing was sent" in err


def test_with_yes_a_missing_port_is_refused_before_anything_is_sent(capsys, odd_recording):
    code, _, err = run(capsys, "--port", "/dev/ttyUSB_rhino_none", "replay", odd_recording, "--reenact", "--yes")
    assert code == 2 and "nothing was sent" in err


def test_a_recording_without_commands_has_nothing_to_reenact(capsys, tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "j.mcap")
    rec.start(bus)
    bus.publish(JOINT_STATES, JointStates.from_angles_deg([0, 90, -90, 0, 0]), log_time_ns=T0)
    code, _, err = run(capsys, "replay", rec.stop(), "--reenact")
    assert code == 2 and "no /rhino/command messages" in err and JOINT_STATES in err


@pytest.mark.parametrize("argv, says", [
    (["--yes"], "--yes goes with --reenact"),
    (["--reenact", "--tolerance-cm", "-1"], "--tolerance-cm -1"),
    (["--reenact", "--tolerance-deg", "nan"], "--tolerance-deg nan"),
])
def test_bad_options(capsys, odd_recording, argv, says):
    code, out, err = run(capsys, "replay", odd_recording, *argv)
    assert code == 2 and out == "" and says in err


def test_with_port_and_yes_the_commands_go_to_that_robot(capsys, tmp_path):
    """A "robot" on a real pseudo-terminal (a simulator behind it, on the real clock)."""
    import sys
    import threading
    import time

    from rhino.sim import create_simulator, forget_simulator
    from rhino.sim.pty_server import PtyServer

    if sys.platform == "win32":
        pytest.skip("pseudo-terminals are POSIX")
    bus = Bus()
    rec = Recorder(tmp_path / "jog.mcap")
    rec.start(bus)
    bus.publish(COMMAND, ControllerCommand("F?", " ", "pendant", "mark3"), log_time_ns=T0)
    bus.publish(COMMAND, ControllerCommand("F+20", "", "pendant", "mark3"), log_time_ns=T0 + 10**7)
    path = rec.stop()
    robot = create_simulator(clock="real")
    server = PtyServer(robot, "mark3")
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        code, out, err = run(capsys, "--port", server.path, "replay", path, "--reenact", "--yes", "--json")
        report = json.loads(out)
        assert code == 0, (out, err)
        assert report["target"] == server.path and report["commands_sent"] == 2
        assert report["replies_differed"] == 0 and report["worlds_checked"] == 0
        # The recorded jog moves it; a whole re-enactment does not halt the arm at its end.
        deadline = time.monotonic() + 5
        while robot.ground_truth().true_counts["F"] < 19 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert robot.ground_truth().true_counts["F"] == pytest.approx(20, abs=1)
    finally:
        server.stop_event.set()
        thread.join(timeout=5)
        forget_simulator(robot.name)


def test_a_stop_ends_the_run_between_two_commands():
    import threading

    from rhino.sim.clock import VirtualClock
    from rhino.tasks.reenact import RecordedCommand, Reenactor

    class Line:
        sent: list = []

        def send(self, command):
            self.sent.append(command)
            stop.set()  # as a SIGINT arriving now would

    stop = threading.Event()
    line = Line()
    commands = [RecordedCommand(i * 10**6, f"F+{i + 1}", "") for i in range(5)]
    report = Reenactor(line, VirtualClock(), "mark3", None, None, stop_event=stop).run(commands, [])
    assert line.sent == [b"F+1\r"] and report.stopped == "stopped after 1 of 5 commands" and not report.matches


def test_a_line_lost_during_a_query_is_told_as_lost_not_as_a_missing_attribute():
    """A lost port raises DeviceLost, which has no `raw`: it once became an AttributeError (found by mypy)."""
    from rhino.controller.errors import DeviceLost, Timeout
    from rhino.sim.clock import VirtualClock
    from rhino.tasks.reenact import RecordedCommand, Reenactor

    class Line:
        resyncs = 0

        def __init__(self, error):
            self.error = error

        def exchange_fixed(self, command, size):
            raise self.error

        def resync(self):
            self.resyncs += 1

    late = Line(Timeout("no answer", b"5"))
    report = Reenactor(late, VirtualClock(), "mark3", None, None).run([RecordedCommand(0, "A?", "5")], [], False)
    assert report.matches and late.resyncs == 1  # a late answer is the reply; the line resynchronised
    lost = Line(DeviceLost("lost the controller on /dev/ttyUSB0: unplugged"))
    with pytest.raises(DeviceLost, match="unplugged"):
        Reenactor(lost, VirtualClock(), "mark3", None, None).run([RecordedCommand(0, "A?", "5")], [], False)
