"""Issue 26: outcomes checked, not assumed. A place is "done" only when the block stands within
`PLACE_TOLERANCE_CM` of the target (the simulator's world; else the camera's view; else "placed, not
verified"); a grip on nothing fails the pick or the Hanoi move by the gripper's counts (`grip_missed`),
what a real host knows; a Hanoi run without a simulator does not claim the towers stand."""

import math
import re
from dataclasses import replace

import pytest

from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator
from rhino.tasks.hanoi_bases import default_bases, resolve_positions
from rhino.tasks.hanoi_runner import HanoiRunner
from rhino.tasks.pick_checks import PLACE_TOLERANCE_CM, place_miss
from rhino.tasks.pick_place import NoCameraView, PickPlace
from rhino.tasks.service import RobotService
from rhino.topics.messages import PickPlaceRequest

SINGLE1 = (30.0, -8.0)  # a block of the default scene, on the table
FREE = (34.0, 4.0)
FREE2 = (34.0, 18.0)
# Mark IV `AC` sets an encoder where the link stands: the waist's counts then lie by this many
# (a slip's mismatch), and the place lands about 1.4 cm off its target at FREE.
WAIST_LIE_COUNTS = 15


def pick(xy=SINGLE1, object_id=1):
    return PickPlaceRequest("pick", *xy, 200.0, 150.0, object_id=object_id)


def place(xy=FREE):
    return PickPlaceRequest("place", *xy, 250.0, 330.0)


@pytest.fixture
def rig(config):
    """A started robot service on a fast simulator of its own, per protocol; closed afterwards."""
    made = []

    def make(protocol="mark3", cfg=None):
        cfg = cfg or config
        sim = create_simulator(cfg, clock="fast")
        service = RobotService(open_controller(sim.url(protocol), protocol, cfg), cfg, poll_s=0.02)
        service.start()
        made.append((sim, service))
        return sim, service

    yield make
    for sim, service in made:
        service.close()
        forget_simulator(sim.name)


def run(mover, req):
    assert mover.request(req).state == "started"
    return mover.wait(timeout=60)


def block_xy(sim, block_id="single1"):
    return next(b.position_world_cm[:2] for b in sim.ground_truth().blocks if b.block_id == block_id)


def test_the_tolerance_is_half_a_cm_and_a_miss_says_how_far_and_where():
    assert PLACE_TOLERANCE_CM == 0.5
    assert place_miss((33.5, 14.12), (32.11, 13.95), "the simulator's world") == (
        "placed 1.40 cm from the target (33.50, 14.12) cm: the block is at (32.11, 13.95) cm "
        "(the simulator's world; at most 0.50 cm allowed)")
    assert place_miss((1.0, 1.0), (1.3, 1.4), "the camera") is None  # 0.50 cm: within


def test_a_place_within_the_tolerance_in_the_simulators_world_is_done_saying_how_close(rig, config):
    sim, service = rig()
    mover = PickPlace(service, config)
    assert run(mover, pick()).state == "done"
    final = run(mover, place())
    assert final.state == "done" and final.accepted, final.message
    off = math.dist(block_xy(sim), FREE)
    assert off <= PLACE_TOLERANCE_CM
    assert final.message == f"placed at (34.00, 4.00) cm: the block is {off:.2f} cm from it (the simulator's world); soft home"


def test_a_place_that_lands_off_target_in_the_simulators_world_fails_saying_how_far_off(rig, config):
    sim, service = rig("mark4")
    mover = PickPlace(service, config)
    assert run(mover, pick()).state == "done"
    sim.rhino.set_encoder("F", sim.rhino.position("F") + WAIST_LIE_COUNTS)  # the arm is at rest
    final = run(mover, place())
    assert final.state == "failed" and not final.accepted
    x, y = block_xy(sim)
    off = math.dist((x, y), FREE)
    assert 1.0 < off < 2.0  # the waist's lie, at 34 cm from its axis
    assert final.message == (f"placed {off:.2f} cm from the target (34.00, 4.00) cm: the block is at "
                             f"({x:.2f}, {y:.2f}) cm (the simulator's world; at most 0.50 cm allowed)")
    assert final.final_world_cm[:2] == (x, y) and not mover.holding


def test_without_a_simulator_or_a_camera_a_place_is_placed_not_verified(rig, config):
    sim, service = rig()
    mover = PickPlace(service, config)
    mover.simulator = None  # checked as a real host would be: no truth
    picked = run(mover, pick())
    assert picked.state == "done" and mover.holding and picked.final_world_cm is None
    final = run(mover, place())
    assert final.state == "done" and not mover.holding
    assert final.message == "placed, not verified (no camera view): at (34.00, 4.00) cm; soft home"


def test_a_camera_verifier_decides_the_place_when_there_is_no_simulator(rig, config):
    sim, service = rig()
    seen = {}

    def camera(x_cm, y_cm):
        seen["asked"] = (x_cm, y_cm)
        answer = seen["answer"]
        if isinstance(answer, Exception):
            raise answer
        return answer(x_cm, y_cm)

    mover = PickPlace(service, config, place_verifier=camera)
    mover.simulator = None
    spots = [FREE, FREE2]
    cases = [
        (lambda x, y: (x + 0.2, y), "done", "placed at {xy}: the block is 0.20 cm from it (the camera); soft home"),
        (lambda x, y: (x + 1.0, y), "failed", "placed 1.00 cm from the target {xy}: the block is at {off} "
                                              "(the camera; at most 0.50 cm allowed)"),
        (lambda x, y: None, "failed", "the block is not seen at the target {xy} (the camera sees no block near it)"),
        (NoCameraView("no frame since the place"), "done",
         "placed, not verified (no camera view: no frame since the place): at {xy}; soft home"),
    ]
    at = SINGLE1
    for i, (answer, state, words) in enumerate(cases):
        spot = spots[i % 2]
        assert run(mover, pick(at)).state == "done", i
        seen["answer"] = answer
        final = run(mover, place(spot))
        xy = f"({spot[0]:.2f}, {spot[1]:.2f}) cm"
        assert final.state == state, (i, final.message)
        assert final.message == words.format(xy=xy, off=f"({spot[0] + 1:.2f}, {spot[1]:.2f}) cm")
        assert seen["asked"] == spot and not mover.holding
        at = spot  # the block stands there now (the simulator's world is right)


def test_a_grip_on_nothing_fails_the_pick_by_the_grippers_counts_on_a_host_without_truth(rig, config):
    sim, service = rig()
    mover = PickPlace(service, config)
    mover.simulator = None
    final = run(mover, pick(FREE))  # a click said "block" where none stands
    assert final.state == "failed"
    assert re.search(r"failed at grip: the grip closed on nothing: the fingers closed fully \(motor A at \d+ counts, "
                     r"closed is 50\)", final.message), final.message
    assert not mover.holding  # a failed grip holds nothing: the next pick is not refused
    assert run(mover, pick()).state == "done"


# ---------------------------------------------------------------- Hanoi
def hanoi(service, cfg, blocks=3):
    return HanoiRunner(service, resolve_positions(default_bases(cfg.scene), cfg, blocks), blocks, 1, 3)


def test_a_hanoi_run_without_a_simulator_says_the_towers_are_not_verified(rig, config):
    cfg = replace(config, scene=replace(config.scene, tower_block_count=2))
    sim, service = rig(cfg=cfg)
    runner = hanoi(service, cfg, 2)
    runner._plan.simulator = None  # a real robot: no truth to compare the towers with
    runner.start()
    state = runner.wait(timeout=60)
    assert state.state == "done", state.message
    assert state.message == "done: 3 moves made to base 3; the towers are not verified (no simulator, and no camera check)"


def test_a_hanoi_grip_on_nothing_fails_the_move_by_the_grippers_counts_without_a_simulator(rig, config):
    cfg = replace(config, scene=replace(config.scene, tower_block_count=2))
    sim, service = rig(cfg=cfg)
    runner = hanoi(service, cfg, 3)  # three blocks planned, two stand: move 1 grips at level 3, on air
    runner._plan.simulator = None
    runner.start()
    state = runner.wait(timeout=60)
    assert state.state == "failed" and state.moves_done == 0
    assert state.message.startswith("move 1 of 7 (block 1 from base 1 to base 3) failed at grip: "
                                    "the grip closed on nothing: the fingers closed fully"), state.message
