"""Issue 26: a place into an obstacle stops the pick-and-place run, and a Hanoi move into a
block stops the Hanoi run, with the slip's message (which motor, where, hard home to
re-zero); the simulator's truth confirms the collision."""

from rhino.tasks.hanoi_bases import ComputedBase, TowerBases, default_bases, resolve_positions
from rhino.tasks.hanoi_runner import HanoiRunner
from rhino.tasks.pick_place import PickPlace
from rhino.topics.messages import PickPlaceRequest

SINGLE1 = (30.0, -8.0)
TOWER = (41.0, -4.0)  # three blocks: the camera missed it, so the place goes down into it
HINT = "the counts no longer match the arm; hard home (H) to re-zero"


def test_a_place_into_the_tower_stops_the_run_with_the_slip(robot, config):
    service, sim = robot
    mover = PickPlace(service, config)
    mover.request(PickPlaceRequest("pick", *SINGLE1, 200.0, 150.0, object_id=1, level=1))
    assert mover.wait(timeout=60).state == "done"
    phases = []
    mover.on_progress = lambda p: phases.append(p.phase)
    assert mover.request(PickPlaceRequest("place", *TOWER, 250.0, 330.0)).state == "started"
    final = mover.wait(timeout=60)
    assert final.state == "failed", final
    assert "slipped against an obstacle" in final.message and HINT in final.message, final.message
    assert "descend" in final.message  # the phase it stopped in
    assert "release" not in phases and "soft home" not in phases  # nothing after the slip
    assert sim.ground_truth().collisions
    mover.close()


def test_a_hanoi_move_onto_a_block_stops_the_run_with_the_slip(robot, config):
    """Base 3 taught where the single block stands: move 1 sets block 1 down into it."""
    service, sim = robot
    b = default_bases(config.scene).bases
    onto_single = TowerBases((b[0], b[1], ComputedBase(28.0, 30.0)))
    runner = HanoiRunner(service, resolve_positions(onto_single, config, 3), 3, 1, 3)
    runner.start()
    state = runner.wait(timeout=60)
    assert state.state == "failed", state.message
    assert state.message.startswith("move 1 of 7 (block 1 from base 1 to base 3), descend to place failed: motor")
    assert "slipped against an obstacle" in state.message and HINT in state.message, state.message
    assert state.moves_done == 0 and sim.ground_truth().collisions
