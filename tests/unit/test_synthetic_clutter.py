"""What real tables add to the synthetic camera: the arm's shadow, a cable, uneven light, glare, JPEG.

Each is off by default (today's scenes stay bit for bit what they were), and
none moves a block's pixels: the scene's block_centroids_rc() stays the truth.
"""

import hashlib
import json
from dataclasses import replace
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

import vision.synthetic as synthetic
from rhino.config import default_config_text, parse_config
from rhino.errors import ConfigError
from vision.camera_model import Lens
from vision.clutter import GLARE_ANGLE_DEG, cable_points_cm, shadow_gain
from vision.projection import Projection, pixel_world_cm
from vision.scene import ArmShadow, cluttered_scene, default_scene
from vision.sim_view import SimulatedView, board_roi_rc
from vision.synthetic import render_scene, render_static

CLUTTER_ON = {"arm_shadow": "true", "cable": "true", "light_corner_gain": "0.5", "glare": "true",
              "jpeg_quality": "70"}


def _short_hash(image) -> str:
    return hashlib.sha256(np.ascontiguousarray(image).tobytes()).hexdigest()[:16]


def _config(**camera):
    """The shipped config with some [camera] keys changed (values as TOML text)."""
    text = default_config_text()
    for key, value in camera.items():
        lines = [line for line in text.split("\n") if line.startswith(f"{key} = ")]
        assert len(lines) == 1, key
        text = text.replace(lines[0], f"{key} = {value}")
    return parse_config(text, "xr4.toml")


class FakeSimulator:
    """The little of rhino.sim a SimulatedView reads: the ground truth, with a tool we move."""

    def __init__(self, tool_cm):
        self.tool_cm = tool_cm

    def ground_truth(self):
        return SimpleNamespace(blocks=(), tool_position_world_cm=self.tool_cm, roll_deg=0.0,
                               gripper_opening_cm=3.0)


# sha256 (first 16 hex digits) of the frames the synthetic camera drew before issue 13.
BEFORE_ISSUE_13 = {
    "static": "753acb7c50cfeb07",
    "frame": "1d48b9f711b6827e",
    "tilted": "0823109d7569a3d8",
    "sim": "46c58fa202d22bb9",
}


def test_the_default_scenes_are_unchanged_bit_for_bit(config):
    from rhino.sim import create_simulator, forget_simulator

    assert _short_hash(render_static(default_scene())) == BEFORE_ISSUE_13["static"]
    assert _short_hash(render_scene(default_scene(), np.random.default_rng(7))) == BEFORE_ISSUE_13["frame"]
    tilted = replace(default_scene(), lens=Lens(tilt_deg=20.0, distortion=(-0.2, 0.05, 0, 0, 0)))
    assert _short_hash(render_static(tilted)) == BEFORE_ISSUE_13["tilted"]
    sim = create_simulator(config, clock="fast")
    try:
        view = SimulatedView(sim, config)
        scene = view.scene()
        assert _short_hash(render_static(scene)) == BEFORE_ISSUE_13["sim"]
    finally:
        forget_simulator(sim.name)
    assert (scene.shadow, scene.cables, scene.spotlight, scene.jpeg_quality) == (None, (), None, None)
    assert not any(b.glossy for b in scene.blocks)


def test_no_clutter_painter_runs_for_a_plain_scene(monkeypatch):
    def refuse(*_args, **_kwargs):
        raise AssertionError("a clutter painter ran for a scene without clutter")

    for name in ("apply_shadow", "paint_cable", "spot_gain", "glare_inside", "jpeg_round_trip"):
        monkeypatch.setattr(synthetic, name, refuse)
    render_scene(replace(default_scene(), light_falloff=0.2, noise_sigma=1.0), np.random.default_rng(0))


def _quiet(scene):
    return replace(scene, noise_sigma=0.0)


def test_the_shadow_keeps_the_boards_colour_and_darkens_it_to_about_half():
    # The arm from (10, -30) to (30, 0) cm: a band 5 cm wide with a 1 cm soft edge.
    shadow = ArmShadow((10.0, -30.0), (30.0, 0.0), width_cm=5.0, gain=0.55, soft_cm=1.0)
    scene = _quiet(default_scene())
    plain = render_static(scene).astype(np.float64)
    shaded = render_static(replace(scene, shadow=shadow)).astype(np.float64)
    x, y = pixel_world_cm(Projection(scene.camera, scene.lens))
    t = np.clip(((x - 10.0) * 20.0 + (y + 30.0) * 30.0) / (20.0**2 + 30.0**2), 0.0, 1.0)
    distance_cm = np.hypot(x - 10.0 - 20.0 * t, y + 30.0 - 30.0 * t)
    board = (plain > 180).all(axis=2)  # the white board, not its holes or the blocks
    ratio = shaded.sum(axis=2) / np.maximum(plain.sum(axis=2), 1)
    inside = board & (distance_cm <= 2.0)
    assert inside.sum() > 5000  # 4 cm wide, 20+ cm long, at 14 px/cm
    assert 0.45 <= ratio[inside].min() and ratio[inside].max() <= 0.65
    chroma_plain = plain[inside] / plain[inside].sum(axis=1, keepdims=True)
    chroma_shaded = shaded[inside] / shaded[inside].sum(axis=1, keepdims=True)
    assert np.abs(chroma_plain - chroma_shaded).max() < 0.01  # the same colour, darker
    soft = ratio[board & (distance_cm > 2.2) & (distance_cm < 2.8)]  # the soft edge, ~1 cm
    assert soft.size > 1000 and 0.6 < soft.min() and soft.max() < 0.97
    assert (shaded[distance_cm >= 3.0] == plain[distance_cm >= 3.0]).all()  # nothing changes outside


def test_the_shadow_moves_with_the_simulated_arm():
    config = _config(arm_shadow="true")
    sim = FakeSimulator((35.0, 0.0, 20.0))  # high enough that its shadow falls beside the gripper
    view = SimulatedView(sim, config)
    first = view.scene()
    sim.tool_cm = (35.0, 20.0, 20.0)
    second = view.scene()
    assert first.shadow != second.shadow
    projection = Projection(view.camera, view.base.lens)
    frames = [render_static(_quiet(s)).astype(np.float64) for s in (first, second)]
    plain = render_static(_quiet(replace(first, shadow=None))).astype(np.float64)
    for scene, frame, other in ((first, *frames), (second, *frames[::-1])):
        tip = np.add(scene.shadow.to_xy_cm, scene.shadow.offset_xy_cm)  # the gripper's shadow
        r, c = (int(round(float(v))) for v in projection.world_to_image(*tip))
        assert frame[r, c].sum() < 0.65 * plain[r, c].sum()  # dark under this arm ...
        assert other[r, c].sum() > 0.9 * plain[r, c].sum()  # ... lit where the other arm is


def test_the_shadow_does_not_move_the_blocks_and_touches_one():
    scene = _quiet(cluttered_scene())
    assert scene.block_centroids_rc() == default_scene().block_centroids_rc()

    def block_pixels(s):
        return (render_static(s) != render_static(replace(s, blocks=()))).any(axis=2)

    plain = _quiet(default_scene())
    assert (block_pixels(scene) == block_pixels(plain)).all()  # only their colour changes
    win, gain = shadow_gain(Projection(scene.camera, scene.lens), scene.shadow)
    darkened = np.zeros(block_pixels(scene).shape, bool)
    darkened[win] = gain[:, :, 0] < 0.7
    assert (darkened & block_pixels(scene)).sum() > 100


def _cable_pixels(scene):
    """Where the cable is: pixels the cable darkens (lit cable colour, far darker than the board)."""
    with_cable = render_static(_quiet(scene)).astype(int)
    without = render_static(_quiet(replace(scene, cables=()))).astype(int)
    return (with_cable != without).any(axis=2) & (with_cable.max(axis=2) < 60)


def test_the_cable_crosses_the_board_and_over_its_edges():
    view = SimulatedView(FakeSimulator((20.0, 0.0, 30.0)), _config(cable="true"))
    scene = view.scene()
    cable = _cable_pixels(scene)
    r0, c0, r1, c1 = board_roi_rc(scene)
    on_board = cable[r0:r1 + 1, c0:c1 + 1]
    assert on_board.any()
    assert cable[:, :c0].any() and cable[:, c1 + 1:].any()  # on the table beyond both side edges
    # ~0.6 cm wide: at 11.5 px/cm some 7 px in each column it crosses.
    widths = cable.sum(axis=0)[cable.any(axis=0)]
    assert 5 <= np.median(widths) <= 9
    assert cable.any(axis=0).sum() == scene.camera.cols_px  # across the whole view


def test_the_cluttered_scenes_cable_lies_on_the_board_between_the_blocks():
    scene = cluttered_scene()
    cable = _cable_pixels(scene)
    points = cable_points_cm(scene.cables[0])
    length_cm = np.hypot(*np.diff(points, axis=0).T).sum()
    beta = scene.camera.beta_px_per_cm
    seen = cable.sum() / (beta * beta * 0.6)  # cm of cable in view
    assert 0.5 * length_cm < seen <= 1.1 * length_cm
    plain = render_static(_quiet(default_scene()))
    blocks = (plain != render_static(_quiet(replace(default_scene(), blocks=())))).any(axis=2)
    grown = cv2.dilate(blocks.astype(np.uint8), np.ones((11, 11), np.uint8)) > 0
    assert not (grown & cable).any()  # at least ~5 px clear of every block


def test_glare_is_a_near_white_streak_that_splits_a_glossy_block_for_a_grey_threshold():
    scene = _quiet(cluttered_scene())
    image = render_static(scene)
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    bare = render_static(replace(scene, blocks=()))
    glossy = [b.glossy for b in scene.blocks]
    assert glossy.count(True) == 2
    for block, (r, c) in zip(scene.blocks, scene.block_centroids_rc(), strict=True):
        half = int(block.size_cm * scene.camera.beta_px_per_cm)  # a window around the block
        win = slice(int(r) - half, int(r) + half), slice(int(c) - half, int(c) + half)
        white = (image[win] >= 245).all(axis=2)
        if not block.glossy:
            assert not white.any()
            continue
        rows, cols = np.nonzero(white)
        points = np.column_stack([rows, cols]).astype(float)
        axis = np.linalg.svd(points - points.mean(axis=0))[2][0]
        length_px = np.ptp(points @ axis)
        assert 2.0 <= white.sum() / length_px <= 4.0  # the streak is 2-4 px wide
        dark = (grey[win] < 120) & (bare[win] != image[win]).any(axis=2)  # the block's dark top
        count, _ = cv2.connectedComponents(dark.astype(np.uint8), connectivity=8)
        assert count - 1 == 2  # the streak cuts it in two


def test_uneven_light_leaves_one_corner_at_about_half():
    def corner_ratio(scene):
        bare = replace(scene, blocks=(), shadow=None, cables=())
        image = render_static(_quiet(bare)).astype(float).sum(axis=2)
        board = image > 0.3 * image.max()  # not the holes
        corners = [image[rows, cols][board[rows, cols]].mean()
                   for rows in (slice(0, 40), slice(-40, None)) for cols in (slice(0, 40), slice(-40, None))]
        return min(corners) / max(corners)

    assert corner_ratio(default_scene()) > 0.85  # today's gentle 12 % gradient
    assert 0.4 <= corner_ratio(cluttered_scene()) <= 0.6


def test_jpeg_changes_the_pixels_but_not_much():
    plain = render_scene(cluttered_scene(), np.random.default_rng(3))
    jpeg = render_scene(cluttered_scene(jpeg_quality=70), np.random.default_rng(3))
    assert jpeg.shape == plain.shape and jpeg.dtype == np.uint8
    changed = (jpeg != plain).any(axis=2)
    assert changed.mean() > 0.3
    assert np.abs(jpeg.astype(int) - plain.astype(int)).mean() < 4.0
    assert cluttered_scene(jpeg_quality=70).block_centroids_rc() == default_scene().block_centroids_rc()


def test_the_moving_part_is_cached_by_the_arms_position():
    scene = cluttered_scene()
    view = Projection(scene.camera, scene.lens)
    assert shadow_gain(view, scene.shadow)[1] is shadow_gain(view, replace(scene.shadow))[1]
    assert render_static(scene) is render_static(replace(scene))


def test_the_config_switches_each_on_for_the_simulator():
    view = SimulatedView(FakeSimulator((35.0, 0.0, 5.0)), _config(**CLUTTER_ON))
    scene = view.scene()
    assert scene.shadow is not None and len(scene.cables) == 1
    assert scene.spotlight.corner_gain == 0.5 and scene.jpeg_quality == 70
    frame = render_scene(scene, np.random.default_rng(0))
    assert frame.shape == (480, 640, 3)


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("glare", '"yes"', 'xr4.toml: camera.glare: expected true or false, got "yes"'),
        ("arm_shadow", "1", "xr4.toml: camera.arm_shadow: expected true or false, got 1"),
        ("cable", "0", "xr4.toml: camera.cable: expected true or false, got 0"),
        ("jpeg_quality", "101", "xr4.toml: camera.jpeg_quality: expected a whole number from 0 to 100, got 101"),
        ("jpeg_quality", "80.5", "xr4.toml: camera.jpeg_quality: expected a whole number, got 80.5"),
        ("light_corner_gain", "0.1",
         "xr4.toml: camera.light_corner_gain: expected a fraction of the light from 0.2 to 1, got 0.1"),
        ("light_corner_gain", "1.5",
         "xr4.toml: camera.light_corner_gain: expected a fraction of the light from 0.2 to 1, got 1.5"),
    ],
)
def test_bad_clutter_options_name_file_key_and_what_is_expected(key, value, message):
    with pytest.raises(ConfigError) as info:
        _config(**{key: value})
    assert str(info.value) == message


def test_sim_scene_lists_the_clutter(capsys, tmp_path):
    from app.cli import main

    path = tmp_path / "robot.toml"
    text = default_config_text()
    for key, value in CLUTTER_ON.items():
        text = text.replace(next(line for line in text.split("\n") if line.startswith(f"{key} = ")),
                            f"{key} = {value}")
    path.write_text(text)
    assert main(["--robot", str(path), "sim", "scene", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["clutter"] == {
        "arm_shadow": True, "cable": True, "light_corner_gain": 0.5, "glare": True, "jpeg_quality": 70}
    assert main(["--robot", str(path), "sim", "scene"]) == 0
    assert "clutter: the arm's shadow, a cable across the table, uneven light (darkest corner at 50 %)" \
        in capsys.readouterr().out
    assert main(["sim", "scene"]) == 0
    assert "clutter: none" in capsys.readouterr().out


def test_the_cluttered_scene_needs_the_filters_a_global_otsu_sees_shadow_cable_and_split_blocks():
    scene = cluttered_scene()
    grey = cv2.cvtColor(render_scene(scene, np.random.default_rng(0)), cv2.COLOR_BGR2GRAY)
    _, dark = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(dark, connectivity=8)
    block_px = (scene.blocks[0].size_cm * scene.camera.beta_px_per_cm) ** 2
    blue = tuple(int(round(v)) for v in scene.block_centroids_rc()[0])
    # The peg is light: take the component just beside the blue block's peg.
    shadow_and_blue = labels[blue[0], blue[1] - 12]
    assert stats[shadow_and_blue, cv2.CC_STAT_AREA] > 5 * block_px  # the arm's shadow took the block in
    cable_rows = np.nonzero(_cable_pixels(scene)[:, 320])[0]
    cable = labels[int(np.median(cable_rows)), 320]
    assert cable and stats[cable, cv2.CC_STAT_WIDTH] > 0.5 * scene.camera.cols_px
    # Either side of the streak (across the block at 30 deg to its edge, 0.8 cm from its centre).
    block = scene.blocks[1]
    normal_uv = (-np.sin(np.radians(GLARE_ANGLE_DEG)), np.cos(np.radians(GLARE_ANGLE_DEG)))
    sides = [scene.camera.world_to_image(block.x_cm + k * normal_uv[0], block.y_cm + k * normal_uv[1])
             for k in (1.25, -1.0)]
    red_parts = {labels[int(round(r)), int(round(c))] for r, c in sides} - {0}
    assert len(red_parts) == 2  # the glare cut the red block in two
