"""The UIUC ECE 470 host code (ported in uiuc_rhino.py) against the simulated Mark III on a real pty.

Each test asserts what the real program concludes (its return values and messages) and
that the simulator's truth agrees with it.
"""

import os
import subprocess
import sys

import pytest
from uiuc_rhino import MOTORS, UiucRhino

ARM = "BCDEF"


@pytest.fixture
def rhino():
    host = UiucRhino()
    yield host
    host.rhino_closecomm()


def _halfwidth(config) -> float:
    return config.sim.switch_halfwidth_counts


def test_opencomm_establishes_the_connection_and_homes_the_gripper(serve, rhino):
    path, sim = serve("mark3", clock="real")  # the real clock: WIN's 600 ms reads are real
    assert rhino.rhino_opencomm(path) == 0
    assert rhino.messages[-1] == "Connection established."
    assert rhino.positions == [0] * 8
    assert "A" not in sim.ground_truth().moving  # the gripper homing ended (it "has to stall")


def test_every_inquiry_answers_nothing_to_go_at_rest(serve, rhino):
    path, _ = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    assert [rhino.rhino_inquire(m) for m in MOTORS] == [0] * 8
    assert rhino.rhino_inquire("Z") == -1 and rhino.messages[-1] == "Illegal motor"  # refused before sending


def test_ammove_reaches_every_destination(serve, rhino):
    path, sim = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    dest = [15, -40, 60, -80, 90]
    assert rhino.rhino_ammove(dest) == 0
    assert rhino.positions[1:6] == dest
    truth = sim.ground_truth().true_counts
    assert [truth[m] for m in ARM] == pytest.approx(dest, abs=1)
    assert [rhino.rhino_inquire(m) for m in ARM] == [0] * 5  # nothing left to go


def test_move_of_one_joint_goes_through_ammove(serve, rhino):
    path, sim = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    assert rhino.rhino_move("F", -70) == 0
    assert rhino.positions[1:6] == [0, 0, 0, 0, -70]
    assert sim.ground_truth().true_counts["F"] == pytest.approx(-70, abs=1)


def test_switches_read_closed_at_hard_home_and_open_away_from_it(serve, rhino):
    path, _ = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    assert [rhino.rhino_switch(m) for m in ARM] == [1] * 5  # the simulator starts at hard home
    assert [rhino.rhino_switch(m) for m in "GH"] == [0, 0]  # no switch: the bit reads open
    assert rhino.rhino_ammove([30, 40, 50, -60, 70]) == 0
    assert [rhino.rhino_switch(m) for m in ARM] == [0] * 5
    assert rhino.rhino_softhome() == 0
    assert [rhino.rhino_switch(m) for m in ARM] == [1] * 5


@pytest.mark.parametrize("motor, offset", [("E", -37), ("D", -50), ("F", -23), ("B", -19), ("C", -30)])
def test_home_finds_the_switch_of_a_motor_that_slipped(serve, rhino, config, motor, offset):
    """The arm is not where the host believes (a slipped clutch): the +20 probes find the switch."""
    path, sim = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    sim.rhino.add_relative(motor, offset)  # behind the host's back
    sim.run_for(1.0)
    assert rhino.rhino_switch(motor) == 0
    assert rhino.rhino_home(motor) == 0
    assert rhino.rhino_switch(motor) == 1
    assert abs(sim.ground_truth().true_counts[motor]) <= _halfwidth(config)
    assert rhino.positions[1 + "BCDEF".index(motor)] == 0


def test_hardhome_leaves_every_switch_found(serve, rhino, config):
    path, sim = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0
    assert rhino.rhino_ammove([20, -30, 40, -50, 60]) == 0
    for motor, offset in zip(ARM, (-5, -12, -31, -44, -18), strict=True):
        sim.rhino.add_relative(motor, offset)  # slipped since
    sim.run_for(1.0)
    assert rhino.rhino_hardhome() == 0
    assert rhino.positions == [0] * 8
    assert [rhino.rhino_switch(m) for m in ARM] == [1] * 5
    truth = sim.ground_truth().true_counts
    assert all(abs(truth[m]) <= _halfwidth(config) for m in ARM), truth


def test_grip_closes_and_ungrip_opens_the_fingers(serve, rhino, config):
    path, sim = serve("mark3")
    assert rhino.rhino_opencomm(path) == 0  # homes the gripper: closed to its stop, then 50 open
    opened_cm = sim.ground_truth().gripper_opening_cm
    width = rhino.rhino_grip()
    assert 0 <= width <= 2  # nothing between the fingers: they close fully
    assert sim.ground_truth().gripper_opening_cm < 0.1 * config.sim.gripper_max_opening_cm
    assert rhino.rhino_ungrip() == 0
    assert sim.ground_truth().gripper_opening_cm == pytest.approx(opened_cm, abs=0.05)
    assert opened_cm > 0.5 * config.sim.gripper_max_opening_cm


def test_the_ros_port_against_rhino_lab_sim_pty(tmp_path):
    """`rhino-lab sim --pty` as its own process; rhino_ros opens with one setting per call (row 9)."""
    exe = os.path.join(os.path.dirname(sys.executable), "rhino-lab")
    proc = subprocess.Popen(
        [exe, "--no-record", "--protocol", "mark3", "--sim-clock", "fast", "sim", "--pty"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    host = UiucRhino()
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), path
        assert host.rhino_opencomm(path, ros=True) == 0
        assert host.messages == ["in out buffer flushed", "Connection established."]
        assert host.rhino_ammove([25, 20, -30, 40, -50]) == 0
        assert [host.rhino_switch(m) for m in ARM] == [0] * 5  # the arm really left its switches
        assert host.rhino_ammove([0] * 5) == 0
        assert [host.rhino_switch(m) for m in ARM] == [1] * 5  # and is back on them
    finally:
        host.rhino_closecomm()
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
