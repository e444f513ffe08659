"""Pick and place (lab 6.4.3): the pure checks one by one, the plan's targets, and runs on the simulator."""

import math

import pytest

from rhino.tasks.hanoi_bases import clear_height_cm, grip_height_cm, place_height_cm
from rhino.tasks.pick_checks import (
    check_pick,
    check_pick_level,
    check_place,
    check_request,
    level_under,
    place_conflict,
)
from rhino.tasks.pick_place import HOME_POSE, PickPlace, check_reach, targets_for
from rhino.topics.bus import PICK_PLACE_OUTCOME, PICK_PLACE_REQUEST, PROGRAM, Bus
from rhino.topics.messages import PickPlaceRequest

SINGLE1 = (30.0, -8.0)  # a block of the default scene, on the table
TOWER = (41.0, -4.0)  # the Hanoi tower: three blocks, the top one at level 3
FREE = (34.0, 4.0)


def pick(xy=SINGLE1, object_id=1, level=1, **kw):
    return PickPlaceRequest("pick", *xy, 200.0, 150.0, object_id=object_id, level=level, **kw)


def place(xy=FREE, occupied=()):
    return PickPlaceRequest("place", *xy, 250.0, 330.0, occupied_world_cm=tuple(occupied))


# ---------------------------------------------------------------- the pure checks
def test_a_malformed_request_is_refused_naming_the_field():
    assert check_request(PickPlaceRequest("drop", 1.0, 2.0, 0.0, 0.0)) == "refused: kind 'drop': expected pick or place"
    assert "y_cm = inf is not a finite number" in check_request(pick((30.0, math.inf)))
    assert "level 0: expected a whole number 1..20" in check_request(pick(level=0))
    assert "occupied spot" in check_request(place(occupied=[(math.nan, 1.0)]))
    assert check_request(pick()) is None and check_request(place()) is None


def test_a_click_on_no_object_is_refused():
    problem = check_pick(pick(object_id=None), holding=False, busy=None, estopped=False)
    assert problem == "pick refused: no object at pixel (200.0, 150.0): click on a block"


def test_a_pick_while_holding_and_a_place_while_holding_nothing_are_refused():
    assert "already holds a block: place it first" in check_pick(pick(), holding=True, busy=None, estopped=False)
    assert "no block is held: pick one first" in check_place(place(), holding=False, busy=None, estopped=False,
                                                             block_size_cm=3.8)


def test_a_request_while_another_run_is_on_or_under_the_estop_is_refused():
    for req, check in ((pick(), check_pick), (place(), check_place)):
        extra = {"block_size_cm": 3.8} if check is check_place else {}
        busy = check(req, holding=req.kind == "place", busy="Hanoi", estopped=False, **extra)
        assert busy == f"{req.kind} refused: Hanoi is running on the arm (stop it or let it finish); nothing moved"
        stopped = check(req, holding=req.kind == "place", busy=None, estopped=True, **extra)
        assert stopped == f"{req.kind} refused: the e-stop is on (clear it first); nothing moved"


def test_a_place_on_or_within_a_block_width_of_another_block_is_refused():
    on = check_place(place(occupied=[(34.5, 4.0)]), holding=True, busy=None, estopped=False, block_size_cm=3.8)
    assert "is on the block at (34.50, 4.00) cm" in on
    near = check_place(place(occupied=[(40.0, 4.0)]), holding=True, busy=None, estopped=False, block_size_cm=3.8)
    assert "is 6.00 cm from the block at (40.00, 4.00) cm" in near and "at least 7.60 cm" in near
    # Two block widths centre to centre leaves a block width between them: allowed.
    assert check_place(place(occupied=[(34.0 + 7.6, 4.0)]), holding=True, busy=None, estopped=False,
                       block_size_cm=3.8) is None
    assert place_conflict(34.0, 4.0, [(50.0, 4.0), (36.0, 4.0), (35.0, 4.0)], 3.8) == (1.0, (35.0, 4.0))


def test_a_point_out_of_reach_or_below_the_table_is_refused_by_ik_saying_which(config):
    far = check_reach(config, place((90.0, 0.0)))
    assert far.startswith("place refused: the arm cannot reach (90.00, 0.00) cm above the spot") and "beyond reach" in far
    axis = check_reach(config, pick((11.0, 11.0)))
    assert "waist axis" in axis
    below = check_reach(config, place(), block_top_cm=-12.0)
    assert "below the table" in below
    assert check_reach(config, pick()) is None


def test_targets_follow_hanois_height_rules(config):
    scene = config.scene
    t = targets_for(config, pick(TOWER, level=3))
    assert t.heights_cm == (clear_height_cm(scene, 3), grip_height_cm(scene, 3))
    t = targets_for(config, place())
    assert t.heights_cm == (clear_height_cm(scene, 3), place_height_cm(scene, 1))
    assert sorted(t.at) == ["B", "C", "D", "E", "F"]
    # A calibration's block-top plane sets the blocks' height.
    assert targets_for(config, pick(), block_top_cm=5.0).heights_cm[1] == pytest.approx(5.0 + scene.peg_height_cm / 2)


# ---------------------------------------------------------------- runs on the simulator


def outcomes_of(bus):
    got = []
    bus.subscribe(PICK_PLACE_OUTCOME, lambda e: got.append(e.message))
    return got


def test_a_pick_and_a_place_requested_on_the_bus_move_the_block_and_publish_each_outcome(robot, config):
    service, sim = robot
    bus = Bus()
    outcomes = outcomes_of(bus)
    topics = []
    bus.subscribe_all(lambda e: topics.append((e.log_time_ns, e.topic)))
    mover = PickPlace(service, config, bus)
    bus.publish(PICK_PLACE_REQUEST, pick())
    done = mover.wait(timeout=30)
    assert done.state == "done" and mover.holding
    assert sim.ground_truth().held_block == "single1"
    assert service.snapshot().status.counts["F"] == HOME_POSE["F"]  # the intermediate position
    bus.publish(PICK_PLACE_REQUEST, place())
    done = mover.wait(timeout=30)
    assert done.state == "done" and not mover.holding, done
    block = next(b for b in sim.ground_truth().blocks if b.block_id == "single1")
    assert math.dist(block.position_world_cm[:2], FREE) < 0.2 and block.position_world_cm[2] == 0.0
    assert done.final_world_cm == block.position_world_cm
    assert math.dist(mover.release_world_cm[:2], block.position_world_cm[:2]) < 0.01  # FK is the ruler
    assert [(o.kind, o.state) for o in outcomes] == [("pick", "started"), ("pick", "done"),
                                                     ("place", "started"), ("place", "done")]
    # In log time (the order a recording reads back), each request comes before its outcome.
    in_time = [topic for _, topic in sorted(topics)]
    assert in_time.index(PICK_PLACE_REQUEST) < in_time.index(PICK_PLACE_OUTCOME) and PROGRAM in in_time
    mover.close()


def test_refusals_are_published_and_move_nothing(robot, config):
    service, _ = robot
    bus = Bus()
    outcomes = outcomes_of(bus)
    mover = PickPlace(service, config, bus, busy=lambda: None)
    before = dict(service.snapshot().status.counts)
    assert mover.request(place()).message.startswith("place refused: no block is held")
    assert mover.request(pick(object_id=None)).state == "refused"
    assert mover.request(pick((90.0, 0.0))).message.startswith("pick refused: the arm cannot reach")
    service.estop()
    assert "e-stop is on" in mover.request(pick()).message
    service.clear_estop()
    hanoi = PickPlace(service, config, busy=lambda: "Hanoi")
    assert "Hanoi is running" in hanoi.request(pick()).message
    assert [o.state for o in outcomes] == ["refused"] * 4 and not any(o.accepted for o in outcomes)
    assert dict(service.snapshot().status.counts) == before and mover.runner is None


def test_a_failed_grip_stops_the_run_with_the_reason(robot, config):
    service, sim = robot
    mover = PickPlace(service, config)
    assert mover.request(pick(FREE)).state == "started"  # a click said "block" where none stands
    final = mover.wait(timeout=30)
    assert final.state == "failed" and not final.accepted
    assert "the grip closed on nothing: no block is held at (34.00, 4.00) cm" in final.message
    assert not mover.holding and sim.ground_truth().held_block is None


def test_a_second_request_while_one_runs_is_refused_and_stop_halts_the_run(robot, config):
    service, sim = robot
    phases = []
    mover = PickPlace(service, config, on_progress=lambda p: phases.append(p.phase))
    assert mover.request(pick(TOWER, level=3)).state == "started"
    assert "the pick request is running" in mover.request(pick()).message
    mover.stop()
    final = mover.wait(timeout=30)
    assert final.state == "stopped" and "stopped" in final.message
    assert "soft home" not in phases


def test_picking_down_a_tower_level_by_level(robot, config):
    service, sim = robot
    mover = PickPlace(service, config)
    for level, spot in ((3, (34.0, 4.0)), (2, (34.0, 18.0))):
        mover.request(pick(TOWER, level=level))
        assert mover.wait(timeout=30).state == "done"
        mover.request(place(spot, occupied=[TOWER, SINGLE1]))
        final = mover.wait(timeout=30)
        assert final.state == "done" and math.dist(final.final_world_cm[:2], spot) < 0.2
    assert [b.block_id for b in sim.ground_truth().blocks if b.position_world_cm[:2] == TOWER] == ["tower3"]


def test_a_pick_level_that_is_not_the_top_of_the_stack_there_is_refused_before_any_motion(robot, config):
    """Issue 25: `--pick-level 3` on a single block moved the arm and failed at the grip."""
    service, sim = robot
    blocks = sim.ground_truth().blocks
    size = config.scene.block_size_cm
    assert level_under(blocks, *TOWER, size) == 3 and level_under(blocks, *SINGLE1, size) == 1
    assert level_under(blocks, *FREE, size) is None
    assert check_pick_level(pick(SINGLE1, level=1), 1) is None
    before = dict(service.snapshot().status.counts)
    mover = PickPlace(service, config)
    for request, words in ((pick(SINGLE1, level=3), "level 3: the block at (30.00, -8.00) cm is at level 1"),
                           (pick(TOWER, level=1), "level 1: the block at (41.00, -4.00) cm is at level 3")):
        outcome = mover.request(request)
        assert outcome.state == "refused" and words in outcome.message
    assert mover.runner is None and dict(service.snapshot().status.counts) == before
