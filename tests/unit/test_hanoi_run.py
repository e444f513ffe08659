"""The Hanoi executor on the simulator (virtual clock): every start to every destination,
failed grips and broken rules named by move, pause/resume, and a stop that leaves
the robot and the recording sane."""

import json
import threading
from dataclasses import replace

import pytest

from app.lab.session_bus import SessionBus
from recordings.reader import Recording
from recordings.session import SessionInfo, start_session_recording
from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.hanoi import towers_from_blocks
from rhino.tasks.hanoi_bases import ComputedBase, TowerBases, default_bases, resolve_positions
from rhino.tasks.hanoi_runner import HanoiRunner
from rhino.tasks.service import RobotService
from rhino.topics.bus import PROGRAM


@pytest.fixture
def rig(config):
    """A simulator, its controller and a started robot service; closed afterwards."""
    made = []

    def make(start_base=1, blocks=3, protocol="mark3"):
        cfg = replace(config, scene=replace(config.scene, tower_start_base=start_base, tower_block_count=blocks))
        sim = create_simulator(cfg, clock="fast")
        service = RobotService(open_controller(sim.url(protocol), protocol, cfg), cfg, poll_s=0.02)
        service.start()
        made.append((sim, service))
        return sim, service, cfg

    yield make
    for sim, service in made:
        service.close()
        forget_simulator(sim.name)


def sim_towers(sim, cfg):
    scene = cfg.scene
    return towers_from_blocks(sim.ground_truth().blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)


def test_three_blocks_go_from_every_start_to_every_destination_in_order_with_no_violation(rig):
    # One simulator, six runs in a row: each starts where the last one left the tower.
    sim, service, cfg = rig()
    positions = resolve_positions(default_bases(cfg.scene), cfg, 3)
    chain = [(1, 2), (2, 3), (3, 1), (1, 3), (3, 2), (2, 1)]
    for start, dest in chain:
        seen = []
        runner = HanoiRunner(service, positions, 3, start, dest, seen.append)
        runner.start()
        state = runner.wait(timeout=60)
        assert state.state == "done", state.message
        towers, astray = sim_towers(sim, cfg)
        expected = [(), (), ()]
        expected[dest - 1] = (3, 2, 1)
        assert towers == tuple(expected) and astray == ()
        truth = sim.ground_truth()
        assert truth.violations == () and truth.collisions == ()
        assert truth.held_block is None
        assert all(v == 0 for v in truth.encoder_counts.values())  # soft home at the end
        assert [s.moves_done for s in seen if s.phase == "approach"] == list(range(7))
        assert any(s.message.startswith("move 4 of 7 (block 3") for s in seen)


def test_a_grip_on_nothing_stops_the_run_naming_the_move(rig):
    sim, service, cfg = rig()
    b = default_bases(cfg.scene).bases
    wrong = TowerBases((ComputedBase(44.5, -4.0), b[1], b[2]))  # 3.5 cm beside the tower
    runner = HanoiRunner(service, resolve_positions(wrong, cfg, 3), 3, 1, 3)
    runner.start()
    state = runner.wait(timeout=30)
    assert state.state == "failed"
    assert state.message == (
        "move 1 of 7 (block 1 from base 1 to base 3) failed at grip: the grip closed on nothing: no block is held"
    )
    assert state.moves_done == 0
    assert sim.ground_truth().moving == ()  # nothing more was sent


def test_a_broken_rule_stops_the_run_with_the_simulators_reason(rig):
    sim, service, cfg = rig()
    b = default_bases(cfg.scene).bases
    astray = TowerBases((b[0], b[1], ComputedBase(41.0, 30.0)))  # 4 cm from the real base 3
    runner = HanoiRunner(service, resolve_positions(astray, cfg, 3), 3, 1, 3)
    runner.start()
    state = runner.wait(timeout=30)
    assert state.state == "failed"
    assert state.message.startswith("move 1 of 7 (block 1 from base 1 to base 3) failed at release: block 1 set on "
                                    "the table at (41.0, 30.0) cm, 4.0 cm from the nearest tower base")
    assert len(sim.hanoi_violations()) == 1


def test_a_tower_that_is_not_at_the_start_is_refused_before_any_motion(rig):
    sim, service, cfg = rig(start_base=2)
    runner = HanoiRunner(service, resolve_positions(default_bases(cfg.scene), cfg, 3), 3, 1, 3)
    runner.start()
    state = runner.wait(timeout=10)
    assert state.state == "failed" and state.message.startswith("not started: the simulator's tower blocks stand at "
                                                                "base 1: [], base 2: [3, 2, 1]")
    assert all(v == 0 for v in sim.ground_truth().true_counts.values())


def test_pause_holds_after_the_current_motion_and_resume_finishes(rig):
    sim, service, cfg = rig(blocks=2, protocol="mark4")
    paused = threading.Event()
    runner = None

    def on_state(state):
        if state.moves_done == 1 and state.phase == "approach" and not paused.is_set():
            paused.set()
            runner.pause()

    runner = HanoiRunner(service, resolve_positions(default_bases(cfg.scene), cfg, 2), 2, 1, 2, on_state)
    runner.start()
    assert paused.wait(30)
    sim.run_for(5.0)
    assert runner.wait(timeout=0.5).state == "paused"
    assert runner.state.moves_done == 1 and sim.ground_truth().moving == ()
    runner.resume()
    assert runner.wait(timeout=30).state == "done"
    assert sim_towers(sim, cfg)[0] == ((), (2, 1), ())


def test_a_stop_in_the_middle_leaves_the_robot_and_the_recording_sane(rig, tmp_path):
    sim, service, cfg = rig()
    session = SessionBus(cfg, "mark3")
    service.add_listener(session.robot_event)
    recording = start_session_recording(tmp_path, session.bus, cfg, SessionInfo("mark3", sim.url(), "test"))

    def on_state(state):
        session.bus.publish(PROGRAM, state.program_run())
        if state.moves_done == 2 and state.phase == "carry":
            threading.Thread(target=runner.stop).start()  # as the UI would, from another thread

    runner = HanoiRunner(service, resolve_positions(default_bases(cfg.scene), cfg, 3), 3, 1, 3, on_state)
    runner.start()
    state = runner.wait(timeout=30)
    assert state.state == "stopped"
    assert state.message.startswith("stopped in move 3 of 7 (block 1 from base 3 to base 2)")
    assert state.moves_done == 2
    # The robot: nothing moves, nothing is sent after the stop, and it still obeys.
    truth = sim.ground_truth()
    assert truth.moving == () and truth.collisions == () and truth.violations == ()
    service.soft_home().result(timeout=30)
    truth = sim.ground_truth()
    assert all(v == 0 for v in truth.encoder_counts.values())
    assert truth.slip_counts == {m: 0 for m in truth.slip_counts}  # counts still tell the truth
    # The recording: a finished file whose program topic starts and ends the run.
    path = recording.stop()
    with Recording.open(path) as rec:
        assert rec.summary.finished
        events = [json.loads(m.data)["event"] for m in rec.iter_messages([PROGRAM])]
    assert events[0] == "start" and events[-1] == "abort"
    assert not list(tmp_path.glob("*.part"))


def test_closing_fingers_centre_the_peg_so_blocks_do_not_wander(rig, arm):
    sim, service, cfg = rig()
    x, y = cfg.scene.tower_bases_world_cm[0]
    z = 2 * cfg.scene.block_size_cm + cfg.scene.block_size_cm + cfg.scene.peg_height_cm / 2

    def at(xw, yw, zw):
        counts = arm.counts(arm.ik(xw, yw, zw, 0, 0).solution.angles_deg)
        return {m: counts[m] for m in "BCDEF"}

    service.ungrip().result(timeout=10)
    service.move_to(at(x + 0.8, y, z + 5)).result(timeout=10)
    service.move_to(at(x + 0.8, y, z)).result(timeout=10)  # 0.8 cm off the peg's axis: still grips
    service.grip().result(timeout=10)
    service.move_to(at(x + 0.8, y, z + 5)).result(timeout=10)
    truth = sim.ground_truth()
    block = next(b for b in truth.blocks if b.held)
    tool = truth.tool_position_world_cm
    assert block.lab_number == 1
    assert abs(block.position_world_cm[0] - tool[0]) < 1e-6 and abs(block.position_world_cm[1] - tool[1]) < 1e-6


def test_the_e_stop_ends_the_run_as_stopped_and_nothing_more_is_sent(rig):
    sim, service, cfg = rig()

    def on_state(state):
        if state.moves_done == 1 and state.phase == "grip":
            threading.Thread(target=service.estop).start()

    runner = HanoiRunner(service, resolve_positions(default_bases(cfg.scene), cfg, 3), 3, 1, 3, on_state)
    runner.start()
    state = runner.wait(timeout=30)
    assert state.state == "stopped"
    assert state.message.startswith("stopped by the e-stop in move 2 of 7")
    sim.run_for(5.0)
    assert sim.ground_truth().moving == ()
