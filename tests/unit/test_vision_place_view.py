"""Issue 26: where the camera sees a placed block, on a synthetic frame of the simulator's table."""

import math

import numpy as np
import pytest

from rhino.sim import create_simulator, forget_simulator
from vision.pipeline import VisionParams
from vision.place_view import block_seen_near, nearest_seen
from vision.sim_view import SimulatedView
from vision.sources import SyntheticCamera


@pytest.fixture
def table(config):
    """The default scene's frame and its true pixel -> world map (the block-top plane)."""
    sim = create_simulator(config, clock="fast")
    try:
        view = SimulatedView(sim, config)
        image = SyntheticCamera(view.scene, seed=1).read().image
        blocks = {b.block_id: b.position_world_cm[:2] for b in sim.ground_truth().blocks}
    finally:
        forget_simulator(sim.name)
    params = VisionParams(roi_rc=view.board_roi_rc(), color_mode=True)
    return image, view.camera.image_to_world, params, blocks


def test_a_block_standing_near_the_target_is_seen_where_it_stands(table, config):
    image, to_world, params, blocks = table
    single = blocks["single1"]
    target = (single[0] + 0.8, single[1] - 0.3)  # a place aimed a little beside it
    seen = block_seen_near(image, to_world, target, config.scene.block_size_cm, params)
    assert seen is not None and math.dist(seen, single) < 0.3


def test_no_block_near_the_target_is_not_seen(table, config):
    image, to_world, params, _ = table
    assert block_seen_near(image, to_world, (34.0, 4.0), config.scene.block_size_cm, params) is None
    empty = np.full_like(image, 200)
    assert block_seen_near(empty, to_world, (34.0, 4.0), config.scene.block_size_cm) is None


def test_the_nearest_of_several_points_within_reach_is_taken():
    assert nearest_seen([(0.0, 0.0), (1.0, 0.0), (0.4, 0.0)], (0.5, 0.0), 1.0) == (0.4, 0.0)
    assert nearest_seen([], (0.5, 0.0), 1.0) is None
