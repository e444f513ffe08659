"""The simulated world: blocks, grasping by the peg, dropping, Hanoi rules, collisions."""

import pytest

from rhino.controller import MotorStalled, open_controller
from rhino.sim.world import World


def test_default_scene_has_the_tower_at_base_one_and_single_blocks(config):
    world = World.from_scene(config.scene)
    towers = world.tower_blocks()
    base = config.scene.tower_bases_world_cm[0]
    assert [b.lab_number for b in towers] == [1, 2, 3]
    assert all(b.position_world_cm[:2] == base for b in towers)
    assert towers[0].position_world_cm[2] == pytest.approx(2 * config.scene.block_size_cm)
    singles = [b for b in world.snapshot() if not b.is_tower_block]
    assert len(singles) == len(config.scene.single_blocks_world_cm)
    assert all(b.position_world_cm[2] == 0.0 and b.lab_number is None for b in singles)
    assert len({b.colour for b in world.snapshot()}) == len(world.snapshot())


class Bench:
    """Pick and place by world coordinates through a real driver."""

    def __init__(self, controller, arm, scene):
        self.c, self.arm, self.scene = controller, arm, scene

    def go(self, x, y, z):
        self.c.move_to(self.arm.counts(self.arm.ik(x, y, z, 0, 0).solution.angles_deg))

    def peg_z(self, bottom_z):
        return bottom_z + self.scene.block_size_cm + self.scene.peg_height_cm / 2

    def carry(self, block, to_xy, to_bottom_z):
        x, y, z = block.position_world_cm
        self.go(x, y, self.peg_z(z) + 9)
        self.go(x, y, self.peg_z(z))
        self.c.grip()
        self.go(x, y, self.peg_z(z) + 9)
        self.go(*to_xy, self.peg_z(to_bottom_z) + 9)
        self.go(*to_xy, self.peg_z(to_bottom_z) + 0.3)
        self.c.ungrip()
        self.go(*to_xy, self.peg_z(to_bottom_z) + 9)


def _blocks(sim):
    return {b.block_id: b for b in sim.ground_truth().blocks}


@pytest.fixture
def bench(sim, config, arm):
    c = open_controller(sim.url("mark4"), "mark4", config)
    yield Bench(c, arm, config.scene)
    c.close()


def test_a_legal_hanoi_move_is_not_flagged(bench, sim, config):
    sim.start_hanoi()
    bases = config.scene.tower_bases_world_cm
    bench.carry(_blocks(sim)["tower1"], bases[2], 0.0)
    bench.carry(_blocks(sim)["tower2"], bases[1], 0.0)
    bench.carry(_blocks(sim)["tower1"], bases[1], config.scene.block_size_cm)
    truth = sim.ground_truth()
    assert truth.violations == ()
    moved = _blocks(sim)
    assert moved["tower1"].position_world_cm[2] == pytest.approx(config.scene.block_size_cm)
    assert moved["tower1"].position_world_cm[:2] == pytest.approx(bases[1], abs=0.3)


def test_a_block_on_a_smaller_one_and_a_block_off_the_bases_are_flagged(bench, sim, config):
    sim.start_hanoi()
    bases = config.scene.tower_bases_world_cm
    bench.carry(_blocks(sim)["tower1"], bases[1], 0.0)
    bench.carry(_blocks(sim)["tower2"], bases[1], config.scene.block_size_cm)  # 2 on 1: illegal
    bench.carry(_blocks(sim)["tower2"], (35.0, 2.0), 0.0)  # on the table, off the bases
    rules = [(v.block_number, v.rule) for v in sim.hanoi_violations()]
    assert rules == [(2, 2), (2, 1)]
    assert "block 2 put on block 1" in sim.hanoi_violations()[0].message


def test_no_violations_are_flagged_outside_a_run(bench, sim, config):
    bench.carry(_blocks(sim)["tower1"], (35.0, 2.0), 0.0)
    assert sim.hanoi_violations() == ()


def test_driving_into_a_block_stalls_and_is_a_collision(bench, sim, config):
    x, y, z = _blocks(sim)["single1"].position_world_cm
    bench.go(x + 1.0, y + 1.0, 10)  # over the block, off its peg
    with pytest.raises(MotorStalled):
        bench.go(x + 1.0, y + 1.0, 1.0)
    hit = sim.ground_truth().collisions[-1]
    assert hit.obstacle == "block single1"
    assert hit.tool_position_world_cm[2] >= config.scene.block_size_cm - 0.2
