"""Issue 26: a program's grip that closes on nothing is a failed step (the play stops there,
unless the student chose to go on); a grip on a block is not. Judged by the gripper's counts
(what a real host reads), checked here against the simulator's world."""

from rhino.model.arm import Arm
from rhino.tasks.pick_place import PickPlaceRequest, targets_for
from rhino.tasks.player import ProgramPlayer
from rhino.tasks.program import Program, Step

SINGLE1 = (30.0, -8.0)  # a single block of the default scene


def test_a_grip_on_nothing_fails_its_step_and_nothing_after_it_runs(robot):
    service, sim = robot
    program = Program("empty grip", (Step.grip(), Step.move({"F": 40})))
    player = ProgramPlayer(service, program)
    player.play()
    final = player.wait(timeout=30)
    assert final.state == "failed", final
    assert final.message.startswith("step 1 of 2 (close gripper) failed at grip: the grip closed on nothing")
    assert final.index == 0 and service.snapshot().status.counts["F"] == 0  # step 2 never ran
    assert sim.ground_truth().held_block is None


def test_going_on_after_a_missed_grip_is_the_students_choice_and_is_said(robot):
    service, _ = robot
    notes = []
    program = Program("empty grip", (Step.grip(), Step.move({"F": 40})))
    player = ProgramPlayer(service, program, go_on_after_missed_grip=True, on_note=notes.append)
    player.play()
    final = player.wait(timeout=30)
    assert final.state == "done" and service.snapshot().status.counts["F"] == 40
    assert len(notes) == 1 and "step 1 of 2 (close gripper) failed: the grip closed on nothing" in notes[0]
    assert "1 grip closed on nothing" in final.message and not final.message.startswith("done: all")


def test_a_grip_on_a_block_is_not_a_failed_step(robot, config):
    service, sim = robot
    t = targets_for(config, PickPlaceRequest("pick", *SINGLE1, 0.0, 0.0, 1), arm=Arm(config))
    program = Program("pick", (Step.move(t.above), Step.move(t.at), Step.grip(), Step.move(t.above)))
    player = ProgramPlayer(service, program)
    player.play()
    final = player.wait(timeout=60)
    assert final.state == "done", final
    assert final.message == "done: all 4 steps played"
    assert sim.ground_truth().held_block == "single1"
