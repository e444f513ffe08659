"""The simulated camera with a tilt and lens distortion: config, drawing, undistorting in the pipeline."""

import math
from dataclasses import replace

import numpy as np
import pytest

from rhino.config import default_config_text, parse_config
from rhino.config.sections import CameraConfig
from rhino.errors import ConfigError
from rhino.sim import create_simulator, forget_simulator
from vision.calibration.errors import CalibrationError
from vision.calibration.intrinsics import Intrinsics
from vision.camera_model import CameraModel, Lens
from vision.pipeline import VisionParams, VisionPipeline, analyze
from vision.projection import Projection, pixel_world_cm
from vision.scene import default_scene
from vision.sim_view import SimulatedView
from vision.synthetic import render_static

DISTORTED = (-0.25, 0.08, 0.0, 0.0, 0.0)


def config_with(lines):
    return parse_config(default_config_text().split("\n[camera]")[0] + "\n[camera]\n" + lines + "\n", "xr4.toml")


def test_the_shipped_config_has_the_straight_undistorted_camera(config):
    assert config.camera == CameraConfig()
    assert SimulatedView(None, config).projection.ideal


def test_the_camera_section_is_read():
    cfg = config_with("height_cm = 80\ntilt_deg = 20\ntilt_axis_deg = 90\ntheta_deg = 15\n"
                      "distortion = [-0.25, 0.08, 0, 0, 0]")
    assert cfg.camera == CameraConfig(80.0, 15.0, 20.0, 90.0, DISTORTED)
    view = SimulatedView(None, cfg)
    assert view.camera.theta_deg == 15.0 and view.projection.lens.tilt_deg == 20.0
    assert view.intrinsics.camera_matrix[0] == pytest.approx(view.camera.beta_px_per_cm * 80.0)


@pytest.mark.parametrize(
    "line, message",
    [
        ("tilt_deg = 75", "camera.tilt_deg: expected a tilt from -60 to 60 deg, got 75"),
        ("height_cm = 5", "camera.height_cm: expected a height from 10 to 1000 cm, got 5"),
        ("distortion = [0.1, 0.0]", "camera.distortion: expected a list of 5 numbers"),
        ("distortion = [0.1, 0.0, 0.0, 0.0, 99]", "camera.distortion[4]: expected a distortion coefficient from -5 to 5"),
        ('theta_deg = "ten"', 'camera.theta_deg: expected an angle from -180 to 180 deg, got "ten"'),
        ("tilt = 10", "camera.tilt: unknown key; expected one of height_cm, theta_deg, tilt_deg"),
    ],
)
def test_bad_camera_values_name_file_and_key(line, message):
    with pytest.raises(ConfigError) as info:
        config_with(line)
    assert str(info.value).startswith("xr4.toml: " + message)


def test_the_ideal_lens_is_the_lab_model_to_the_last_bit():
    cam = default_scene().camera
    x, y = pixel_world_cm(Projection(cam))
    rows, cols = np.mgrid[0:480, 0:640].astype(np.float64)
    ex, ey = cam.image_to_world(rows, cols)
    assert np.array_equal(x, ex) and np.array_equal(y, ey)


@pytest.mark.parametrize("lens", [Lens(tilt_deg=25.0, tilt_axis_deg=30.0), Lens(height_cm=60.0, distortion=DISTORTED),
                                  Lens(height_cm=70.0, tilt_deg=-15.0, distortion=(-0.1, 0.02, 0.001, -0.002, 0.0))])
def test_projection_round_trips_and_keeps_the_image_centre(lens):
    view = Projection(CameraModel.looking_at(30.0, 0.0, 12.0, theta_deg=10.0), lens)
    assert view.world_to_image(30.0, 0.0) == pytest.approx((240.0, 320.0), abs=1e-9)
    xs, ys = np.meshgrid(np.linspace(15, 45, 7), np.linspace(-20, 20, 9))
    r, c = view.world_to_image(xs, ys)
    back = view.image_to_world(r, c)
    assert np.allclose(back, (xs, ys), atol=1e-7)


def test_a_tilted_camera_foreshortens_the_far_side():
    cam = CameraModel.looking_at(30.0, 0.0, 12.0, theta_deg=0.0)
    view = Projection(cam, Lens(height_cm=80.0, tilt_deg=25.0, tilt_axis_deg=90.0))
    # Tilting about the y_c axis: the rows are foreshortened (by about cos 25 deg), one side
    # comes closer and looks larger than the other; the columns through the centre keep the scale.
    a = abs(view.world_to_image(36.0, 0.0)[0] - 240.0)
    b = abs(view.world_to_image(24.0, 0.0)[0] - 240.0)
    assert (a + b) / 2 == pytest.approx(6 * 12 * math.cos(math.radians(25.0)), rel=0.03)
    assert not math.isclose(a, b, rel_tol=0.05)
    assert abs(view.world_to_image(30.0, 6.0)[1] - 320.0) == pytest.approx(6 * 12, rel=0.03)


def test_the_tilted_distorted_sim_camera_shows_each_block_where_the_projection_says(config):
    cfg = config_with("height_cm = 70\ntilt_deg = 15\ntilt_axis_deg = 40\ndistortion = [-0.25, 0.08, 0, 0, 0]")
    sim = create_simulator(cfg, name="projection-test", clock="fast")
    try:
        view = SimulatedView(sim, cfg)
        scene = replace(view.scene(), noise_sigma=0.0)
        result = analyze(render_static(scene), VisionParams(roi_rc=view.board_roi_rc(), color_mode=True))
        seen = [o.centroid_rc for o in result.objects]
        expected = [rc for rc, b in zip(scene.block_centroids_rc(), scene.blocks, strict=True)
                    if b.color_bgr not in ((246, 246, 246),)]
        # A block's top is not flat in the image any more, but its centre stays within a pixel or two.
        for rc in expected:
            assert min(math.dist(rc, s) for s in seen) < 2.0
    finally:
        forget_simulator(sim.name)


def test_undistorting_in_the_pipeline_puts_blocks_where_the_ideal_camera_sees_them():
    scene = replace(default_scene(), noise_sigma=0.0, light_falloff=0.0)
    bent = replace(scene, lens=Lens(height_cm=45.0, distortion=DISTORTED))
    truth = Projection(bent.camera, bent.lens).intrinsics()
    ideal = {tuple(round(v) for v in o.centroid_rc): o.centroid_rc for o in analyze(render_static(scene)).objects}
    raw = analyze(render_static(bent))
    fixed = analyze(render_static(bent), VisionParams(undistort=truth))
    assert fixed.params.undistort is truth and hash(fixed.params) == hash(VisionParams(undistort=truth))
    err_raw = max(min(math.dist(o.centroid_rc, c) for c in ideal.values()) for o in raw.objects)
    err_fixed = max(min(math.dist(o.centroid_rc, c) for c in ideal.values()) for o in fixed.objects)
    assert len(fixed.objects) == len(ideal) and err_fixed < 0.5 < err_raw


def test_the_pipeline_toggles_undistort_and_refuses_what_is_not_intrinsics():
    pipe = VisionPipeline()
    cam = Intrinsics.pinhole(400.0, 64, 48, DISTORTED)
    pipe.set_params(undistort=cam)
    assert pipe.params.undistort == cam
    pipe.set_params(undistort=None)
    assert pipe.params.undistort is None
    with pytest.raises(Exception, match="undistort takes the camera's Intrinsics or None, not str"):
        VisionParams(undistort="on")
    with pytest.raises(CalibrationError, match="the frame is 640x480 px but the calibration is for 64x48"):
        analyze(np.zeros((480, 640), np.uint8), VisionParams(undistort=cam))
