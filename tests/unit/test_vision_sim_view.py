"""The synthetic camera of the simulated world: truth -> scene -> image -> objects."""

import math

import numpy as np
import pytest

from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator
from vision.camera_model import CameraModel
from vision.pipeline import VisionParams, analyze
from vision.sim_view import (
    SimulatedView,
    board_roi_rc,
    colour_bgr,
    scene_from_truth,
    table_camera,
)
from vision.sources import SyntheticCamera
from vision.synthetic import render_scene


@pytest.fixture
def sim(config):
    simulator = create_simulator(config, clock="fast")
    yield simulator
    forget_simulator(simulator.name)


def objects_near(result, rc, tol_px=1.5):
    return [o for o in result.objects
            if math.dist(o.centroid_rc, rc) <= tol_px]


def test_the_camera_sees_every_base_and_block_with_its_parameters_known(config):
    cam = table_camera(config.scene)
    assert (cam.origin_row_px, cam.origin_col_px) == (240.0, 320.0)
    points = list(config.scene.tower_bases_world_cm) + list(config.scene.single_blocks_world_cm)
    half = config.scene.block_size_cm / 2 * cam.beta_px_per_cm
    for x, y in points:
        r, c = cam.world_to_image(x, y)
        assert half <= r <= cam.rows_px - half and half <= c <= cam.cols_px - half
        # The six parameters invert exactly: what calibration must find.
        assert cam.image_to_world(r, c) == pytest.approx((x, y))


def test_each_visible_block_is_found_at_its_true_centroid(sim, config):
    view = SimulatedView(sim, config)
    frame = SyntheticCamera(view.scene, seed=3).read()
    result = analyze(frame.image, VisionParams(roi_rc=view.board_roi_rc(), color_mode=True))
    truth = sim.ground_truth()
    tops = {}
    for b in sorted(truth.blocks, key=lambda b: b.position_world_cm[2]):
        tops[b.position_world_cm[:2]] = b
    for block in tops.values():
        rc = view.camera.world_to_image(*block.position_world_cm[:2])
        assert len(objects_near(result, rc)) == 1, block.block_id


def test_a_carried_block_moves_in_the_image(sim, config, arm):
    view = SimulatedView(sim, config)
    params = VisionParams(roi_rc=view.board_roi_rc())
    c = open_controller(sim.url("mark4"), "mark4", config)
    try:
        red = next(b for b in sim.ground_truth().blocks if b.colour == "red")
        x, y, z = red.position_world_cm
        peg_z = z + config.scene.block_size_cm + config.scene.peg_height_cm / 2

        def go(px, py, pz):
            c.move_to(arm.counts(arm.ik(px, py, pz, 0, 0).solution.angles_deg))

        before = analyze(render_scene(view.scene(), np.random.default_rng(0)), params)
        start_rc = view.camera.world_to_image(x, y)
        assert len(objects_near(before, start_rc)) == 1
        go(x, y, peg_z + 9)
        go(x, y, peg_z)
        c.grip()
        go(x, y, peg_z + 9)
        go(x - 6.0, y + 8.0, peg_z + 9)
        truth = sim.ground_truth()
        held = next(b for b in truth.blocks if b.colour == "red")
        assert held.held
        scene = view.scene()
        new_rc = view.camera.world_to_image(*held.position_world_cm[:2])
        assert math.dist(new_rc, start_rc) > 100  # 10 cm at 11.5 px/cm
        # The camera draws the block where the truth has it now (under the gripper).
        assert scene.blocks[-1].color_bgr == colour_bgr("red")
        assert (scene.blocks[-1].x_cm, scene.blocks[-1].y_cm) == pytest.approx(held.position_world_cm[:2])
        assert scene.gripper is not None
        image = render_scene(scene, np.random.default_rng(0))
        b, g, r = (image[:, :, k].astype(int) for k in range(3))
        red_px, green_px = (r > 110) & (g < 70) & (b < 80), (g > 60) & (r < 60) & (b < 50)

        def around(mask, rc):
            half = round(config.scene.block_size_cm / 2 * view.camera.beta_px_per_cm)
            rr, cc = round(rc[0]), round(rc[1])
            return int(mask[rr - half : rr + half + 1, cc - half : cc + half + 1].sum())

        # Red went with the gripper (partly under it); the tower now shows green.
        assert around(red_px, start_rc) == 0 and around(green_px, start_rc) > 1000
        assert around(red_px, new_rc) > 300
    finally:
        c.close()


def test_a_stack_shows_its_top_block_and_unknown_colours_are_grey():
    from types import SimpleNamespace as B

    cam = CameraModel.looking_at(30.0, 0.0)
    blocks = [B(position_world_cm=(30, 0, 3.8), colour="red", size_cm=3.8),
              B(position_world_cm=(30, 0, 0.0), colour="teal", size_cm=3.8)]
    scene = scene_from_truth(blocks, cam)
    assert [b.color_bgr for b in scene.blocks] == [(128, 128, 128), colour_bgr("red")]
    image = render_scene(scene, np.random.default_rng(0))
    r, c = (round(v) for v in cam.world_to_image(30.0 + 1.2, 0.0))  # beside the peg
    assert np.abs(image[r, c].astype(int) - colour_bgr("red")).max() < 40


def test_the_board_roi_leaves_the_table_out(config):
    view = SimulatedView(create_simulator(config, name="roi-test", clock="fast"), config)
    try:
        r0, c0, r1, c1 = view.board_roi_rc()
        assert 0 < r0 < r1 < 479 and 0 < c0 < c1 < 639
        frame = SyntheticCamera(view.scene, seed=0).read().image
        # Inside the ROI all is board (light) but for blocks and holes; outside, the dark table.
        assert frame[r0:r1 + 1, c0:c1 + 1].mean() > 180
        assert frame[: r0 - 12].mean() < 130
        assert board_roi_rc(view.base) == (r0, c0, r1, c1)
    finally:
        forget_simulator("roi-test")
