"""vision.calibration.lab_steps: lab 6.4.2's procedure step by step, its signs, its numbers."""

import re

import pytest

from vision.calibration.errors import CalibrationError
from vision.calibration.lab_steps import (
    beta_step,
    inverse_equations,
    lab_model_from_steps,
    origin_step,
    theta_step,
    translation_step,
)
from vision.calibration.world import fit_lab_model
from vision.camera_model import CameraModel


def _camera(theta_deg: float) -> CameraModel:
    return CameraModel.looking_at(30.0, 2.0, beta_px_per_cm=14.0, theta_deg=theta_deg)


@pytest.mark.parametrize("theta_deg", [7.0, -7.0, 0.0, 25.0, -30.0])
def test_theta_sign_is_recovered_from_two_blocks_on_a_line_parallel_to_world_y(theta_deg):
    cam = _camera(theta_deg)
    a, b = cam.world_to_image(26.0, -6.0), cam.world_to_image(26.0, 9.0)
    step = theta_step(a, b)
    assert step.name == "theta"
    assert step.values["theta_deg"] == pytest.approx(theta_deg, abs=1e-9)
    # Either block may be given first.
    assert theta_step(b, a).values["theta_deg"] == pytest.approx(theta_deg, abs=1e-9)
    assert f"= {theta_deg + 0.0:.2f} deg" in step.equation


def test_plus_and_minus_seven_degrees_give_opposite_image_slopes():
    plus, minus = _camera(7.0), _camera(-7.0)
    a, b = plus.world_to_image(26.0, -6.0), plus.world_to_image(26.0, 9.0)
    c, d = minus.world_to_image(26.0, -6.0), minus.world_to_image(26.0, 9.0)
    # Rows grow with x_c: at +7 deg a line along +y_w climbs towards smaller rows.
    assert b[0] < a[0] and d[0] > c[0]
    assert theta_step(a, b).values["theta_deg"] == pytest.approx(7.0)
    assert theta_step(c, d).values["theta_deg"] == pytest.approx(-7.0)


def test_beta_from_a_ruler_distance_and_its_equation():
    step = beta_step((200.0, 180.0), (212.0, 330.2), 10.0)
    assert step.values["beta_px_per_cm"] == pytest.approx((12.0**2 + 150.2**2) ** 0.5 / 10.0)
    assert step.equation == "beta = sqrt(dr^2 + dc^2) / d = sqrt(12.0^2 + 150.2^2) px / 10.00 cm = 15.07 px/cm"


def test_origin_is_the_image_centre():
    step = origin_step(480, 640)
    assert step.values == {"o_row_px": 240.0, "o_col_px": 320.0}
    assert "480 / 2 = 240.0 px" in step.equation and "640 / 2 = 320.0 px" in step.equation


@pytest.mark.parametrize("theta_deg", [-20.0, 3.0, 12.0])
def test_the_lab_steps_equal_the_least_squares_model_on_exact_data(theta_deg):
    cam = _camera(theta_deg)
    y_line = [cam.world_to_image(24.0, -8.0), cam.world_to_image(24.0, 8.0)]
    beta = beta_step(*y_line, 16.0)
    theta = theta_step(*y_line)
    blocks_w = [(24.0, -8.0), (36.0, 10.0)]
    blocks_px = [cam.world_to_image(x, y) for x, y in blocks_w]
    t = translation_step(beta.values["beta_px_per_cm"], theta.values["theta_deg"], (240.0, 320.0), blocks_px, blocks_w)
    model = lab_model_from_steps(beta, theta, t, 480, 640)
    world = [(20.0, -10.0), (24.0, 8.0), (30.0, 0.0), (36.0, 10.0), (40.0, -5.0)]
    fit = fit_lab_model([cam.world_to_image(x, y) for x, y in world], world, 480, 640).camera
    for field in ("beta_px_per_cm", "theta_deg", "tx_cm", "ty_cm", "origin_row_px", "origin_col_px"):
        assert getattr(model, field) == pytest.approx(getattr(fit, field), abs=1e-9), field
    assert t.values["spread_cm"] == pytest.approx(0.0, abs=1e-9)
    assert "average of 2 blocks" in t.equation


def test_translation_equation_shows_each_block_and_the_average():
    t = translation_step(14.0, 3.0, (240, 320), [(100, 200), (300, 400)], [(20, -5), (35, 8)])
    lines = t.equation.splitlines()
    assert len(lines) == 6
    assert lines[0].startswith("block 1: T_x = (r - O_r) / beta") and "(100.0 - 240.0) / 14.00" in lines[0]
    assert lines[4] == "average of 2 blocks: T_x = ((-30.23) + (-30.25)) / 2 = -30.24 cm"
    assert t.values["tx_cm"] == pytest.approx(-30.24, abs=0.005)


@pytest.mark.parametrize("theta_deg", [-25.0, 0.0, 7.0])
def test_the_inverse_equations_written_out_give_the_world_point(theta_deg):
    cam = _camera(theta_deg)
    for text, index in zip(inverse_equations(cam), (0, 1), strict=True):
        a, sign_b, b, sign_c, c = re.search(
            r"= (-?[\d.]+) r ([+-]) ([\d.]+) c ([+-]) ([\d.]+) cm$", text
        ).groups()
        coef_r, coef_c = float(a), float(b) * (1 if sign_b == "+" else -1)
        const = float(c) * (1 if sign_c == "+" else -1)
        for r, col in ((0.0, 0.0), (240.0, 320.0), (400.0, 100.0)):
            assert coef_r * r + coef_c * col + const == pytest.approx(cam.image_to_world(r, col)[index], abs=0.01)
    x_eq, y_eq = inverse_equations(cam)
    assert x_eq.startswith("x_w(r, c) = ") and y_eq.startswith("y_w(r, c) = ")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: beta_step((1, 2), (1, 2), 10.0), "both blocks are at pixel"),
        (lambda: beta_step((1, 2), (5, 9), 0.0), "the ruler distance = 0 cm is out of range"),
        (lambda: beta_step((1, 2), (5, 9), float("nan")), "not a finite number"),
        (lambda: beta_step((1, float("inf")), (5, 9), 10.0), "not a finite pixel"),
        (lambda: theta_step((10, 20), (40, 20)), "the same column"),
        (lambda: theta_step((10, 20), (10, 20)), "both blocks are at pixel"),
        (lambda: translation_step(0.0, 0.0, (240, 320), [(1, 2)], [(3, 4)]), "beta = 0.0"),
        (lambda: translation_step(14.0, 0.0, (240, 320), [(1, 2)], []), "1 pixels and 0 world points"),
        (lambda: origin_step(0, 640), "image size"),
    ],
)
def test_bad_input_to_each_step_is_refused_with_the_reason(call, message):
    with pytest.raises(CalibrationError) as err:
        call()
    assert message in str(err.value)
