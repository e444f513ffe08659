"""Tower bases are checked before the first motion: spacing, the robot's own base, reach (issue 25)."""

import math

import pytest

from rhino.config import load_default_config
from rhino.model.arm import Arm
from rhino.model.urdf import LinkShapes
from rhino.tasks.hanoi import HanoiError
from rhino.tasks.hanoi_bases import (
    ComputedBase,
    TaughtBase,
    TowerBases,
    base_spacing_cm,
    block_reach_cm,
    check_base_layout,
    default_bases,
    grip_height_cm,
    resolve_positions,
)

CFG = load_default_config()


def _bases(*xy):
    return TowerBases(tuple(ComputedBase(x, y) for x, y in xy))


def test_the_spacing_comes_from_the_block_and_the_tolerance_not_a_number_of_its_own():
    scene = CFG.scene
    assert base_spacing_cm(scene) == pytest.approx(scene.block_size_cm * math.sqrt(2) + 2 * scene.base_tolerance_cm)
    wide = type(scene)(block_size_cm=6.0)
    assert base_spacing_cm(wide) > base_spacing_cm(scene)


@pytest.mark.parametrize("xy, words", [
    (((41, -4), (41, -4), (41, 26)), "base 1 and base 2 are 0.0 cm apart"),
    (((41, -4), (41, -2.6), (41, 26)), "base 1 and base 2 are 1.4 cm apart"),
    (((41, -4), (44, 11), (44, 11 + 8.3)), "base 2 and base 3 are 8.3 cm apart"),
    (((41, -4), (0, 0), (41, 26)), r"base 2 at \(0.0, 0.0\) cm puts its blocks on the robot's base"),
    (((41, -4), (11, 11), (41, 26)), "base 2 at .* on the robot's base"),
    (((41, -4), (22 + 4.0, 11), (41, 26)), "base 2 at .* on the robot's base"),
])
def test_bases_whose_blocks_would_collide_or_stand_on_the_robot_are_refused(xy, words):
    with pytest.raises(HanoiError, match=words):
        resolve_positions(_bases(*xy), CFG, 3)


def test_bases_just_far_enough_apart_and_off_the_robot_are_accepted():
    spacing = base_spacing_cm(CFG.scene)
    edge = LinkShapes().base_side_cm / 2 + block_reach_cm(CFG.scene)
    bases = _bases((41, -4), (41, -4 + spacing + 0.01), (CFG.base_origin_cm[0] + edge + 0.01, 11))
    check_base_layout(bases, CFG)
    assert resolve_positions(default_bases(CFG.scene), CFG, 3).grip


def test_taught_bases_are_placed_by_forward_kinematics():
    arm = Arm(CFG)
    z = grip_height_cm(CFG.scene, 1)
    counts = [arm.counts(arm.ik(41.0, y, z, 0.0, 0.0).solution.angles_deg) for y in (-4.0, -2.0)]
    base1 = TaughtBase.of([counts[0]] * 3)
    base2 = TaughtBase.of([counts[1]] * 3)
    with pytest.raises(HanoiError, match="base 1 and base 2 are 2.0 cm apart"):
        check_base_layout(TowerBases((base1, base2, ComputedBase(41.0, 26.0))), CFG)


def test_taught_counts_beyond_a_joint_limit_are_refused_before_any_motion():
    ok = default_bases(CFG.scene)
    arm = Arm(CFG)
    counts = arm.counts(arm.ik(44.0, 11.0, grip_height_cm(CFG.scene, 1), 0.0, 0.0).solution.angles_deg)
    beyond = dict(counts, F=counts["F"] + 4000)  # the waist 900 deg round
    taught = TaughtBase.of([counts, counts, counts], above=beyond)
    with pytest.raises(HanoiError, match="above base 2: the taught counts cannot be reached"):
        resolve_positions(TowerBases((ok.bases[0], taught, ok.bases[2])), CFG, 3)
