"""FK and IK of the Rhino: hand-worked poses and properties (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rhino.config import load_default_config
from rhino.errors import DHError, JointLimitError, OnBaseAxisError, UnreachableError
from rhino.model.dh import DHRow, DHTable, geometric_jacobian, tool_position_cm, tool_transform
from rhino.model.kinematics import ArmGeometry, fk, fk_batch, ik_batch, ik_solutions

D1, A2, A3, A4, D5 = 26.04, 22.86, 22.86, 0.95, 16.83


def flipped_table() -> DHTable:
    """The XR-4 with alpha1 and alpha4 of the other sign, as some texts write it."""
    cfg = load_default_config()
    rows = list(cfg.dh.rows)
    rows[0] = DHRow(rows[0].a_cm, -90.0, rows[0].d_cm)
    rows[3] = DHRow(rows[3].a_cm, -90.0, rows[3].d_cm)
    return DHTable(rows=tuple(rows), source="flipped")


def odd_table() -> DHTable:
    """Other link lengths, a shoulder offset a1 and theta offsets."""
    return DHTable(
        rows=(
            DHRow(2.0, 90.0, 30.0, 0.0),
            DHRow(25.0, 0.0, 0.0, 10.0),
            DHRow(18.0, 0.0, 0.0, -20.0),
            DHRow(1.5, 90.0, 0.0, 0.0),
            DHRow(0.0, 0.0, 12.0, 0.0),
        ),
        source="odd",
    )


GEOMETRIES = {
    "xr4": ArmGeometry.from_table(load_default_config().dh),
    "flipped": ArmGeometry.from_table(flipped_table()),
    "odd": ArmGeometry.from_table(odd_table()),
}
TABLES = {"xr4": load_default_config().dh, "flipped": flipped_table(), "odd": odd_table()}


def angle_close(a: float, b: float, tol: float = 1e-7) -> bool:
    return abs((a - b + 180.0) % 360.0 - 180.0) < tol


def test_fk_at_the_zero_pose(arm):
    """t = 0: upper arm and forearm horizontal, wrist at a right angle: gripper down.

    rho = a2 + a3 + a4 = 46.67, z = d1 - d5 = 9.21, pitch 0.
    """
    pose = arm.fk([0, 0, 0, 0, 0])
    assert pose.position_base_cm == pytest.approx((A2 + A3 + A4, 0.0, D1 - D5), abs=1e-12)
    assert pose.pitch_deg == pytest.approx(0.0, abs=1e-12)
    assert pose.position_world_cm == pytest.approx((A2 + A3 + A4 + 11.0, 11.0, D1 - D5))


def test_fk_at_hard_home(arm):
    """Hard home: t2 = 125, t3 = -125 (forearm horizontal), t4 = 0 (gripper down).

    rho = a2 cos125 + a3 + a4 = -13.112 + 23.81 = 10.698; z = d1 + a2 sin125 - d5 = 27.935.
    """
    pose = arm.fk(load_default_config().home_deg)
    c, s = math.cos(math.radians(125)), math.sin(math.radians(125))
    assert pose.position_base_cm == pytest.approx((A2 * c + A3 + A4, 0.0, D1 + A2 * s - D5))
    assert pose.pitch_deg == pytest.approx(0.0, abs=1e-9)


def test_fk_hand_worked_pose(arm):
    """t = (90, 90, -90, 90, 30): waist turned to +y, upper arm up, forearm out,
    wrist turned up so the gripper points away horizontally (pitch 90).

    rho = a3 + d5 = 39.69 (a4 along x4, which now points up); z = d1 + a2 + a4 = 49.85;
    the arm plane is the y axis: base (0, 39.69, 49.85).
    """
    pose = arm.fk([90, 90, -90, 90, 30])
    assert pose.position_base_cm == pytest.approx((0.0, A3 + D5, D1 + A2 + A4), abs=1e-9)
    assert pose.pitch_deg == pytest.approx(90.0)
    assert pose.roll_deg == 30.0


@pytest.mark.parametrize("name", sorted(TABLES))
def test_closed_form_fk_matches_the_dh_product(name):
    rng = np.random.default_rng(1)
    for q in rng.uniform(-180, 180, size=(50, 5)):
        assert fk(GEOMETRIES[name], q).position_cm == pytest.approx(tool_position_cm(TABLES[name], q), abs=1e-9)


@pytest.mark.parametrize("name", sorted(TABLES))
def test_pitch_is_the_angle_of_the_approach_axis_from_down(name):
    rng = np.random.default_rng(2)
    for q in rng.uniform(-180, 180, size=(50, 5)):
        t = tool_transform(TABLES[name], q)
        approach = t[:3, 2]
        pitch = fk(GEOMETRIES[name], q).pitch_deg
        # cos(pitch) = approach . down
        assert math.cos(math.radians(pitch)) == pytest.approx(-approach[2], abs=1e-9)
        radial = t[:2, 3] / np.linalg.norm(t[:2, 3])
        assert math.sin(math.radians(pitch)) == pytest.approx(float(approach[:2] @ radial), abs=1e-9)
        assert -90.0 < pitch <= 270.0


def test_jacobian_matches_finite_differences(config):
    q = np.array([10.0, 40.0, -80.0, 20.0, 5.0])
    jac = geometric_jacobian(config.dh, q)
    assert jac.shape == (6, 5)
    eps = 1e-6
    for i in range(5):
        dq = np.zeros(5)
        dq[i] = eps
        numeric = (tool_position_cm(config.dh, q + dq) - tool_position_cm(config.dh, q - dq)) / (
            2 * math.radians(eps)
        )
        assert jac[:3, i] == pytest.approx(numeric, abs=1e-5)
    assert jac[3:, 0] == pytest.approx([0, 0, 1])


reachable_angles = st.tuples(
    st.floats(-170, 170),
    st.floats(-170, 170),
    st.floats(-170, 170),
    st.floats(-85, 265),
    st.floats(-360, 360),
)


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
@settings(max_examples=300, deadline=None)
@given(q=reachable_angles)
def test_fk_of_every_ik_solution_is_the_target(name, q):
    g = GEOMETRIES[name]
    pose = fk(g, q)
    assume(math.hypot(*pose.position_cm[:2]) > 1e-3)
    solutions = ik_solutions(g, *pose.position_cm, pose.pitch_deg, pose.roll_deg)
    assert {s.label for s in solutions} <= {"front elbow-up", "front elbow-down", "back elbow-up", "back elbow-down"}
    found = False
    for s in solutions:
        again = fk(g, s.angles_deg)
        assert again.position_cm == pytest.approx(pose.position_cm, abs=1e-9)
        assert angle_close(again.pitch_deg, pose.pitch_deg)
        assert again.roll_deg == pose.roll_deg
        assert all(math.isfinite(a) for a in s.angles_deg)
        # Near full stretch the angles are ill-conditioned (sqrt of rounding): 1e-4 deg.
        if all(angle_close(a, b, 1e-4) for a, b in zip(s.angles_deg, q, strict=False)):
            found = True
    assert found, f"{q} not among {solutions}"


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-80, 80), y=st.floats(-80, 80), z=st.floats(-60, 90),
    pitch=st.floats(-89.9, 269.9), roll=st.floats(-180, 180),
)
def test_ik_either_solves_exactly_or_raises(name, x, y, z, pitch, roll):
    g = GEOMETRIES[name]
    try:
        solutions = ik_solutions(g, x, y, z, pitch, roll)
    except UnreachableError as exc:
        assert "cm" in str(exc) or "axis" in str(exc)
        return
    for s in solutions:
        pose = fk(g, s.angles_deg)
        assert pose.position_cm == pytest.approx((x, y, z), abs=1e-9)
        assert angle_close(pose.pitch_deg, pitch)


def test_elbow_up_has_the_elbow_above_the_shoulder_wrist_line(arm):
    result = arm.ik(30, 11, 5, 0, 0)
    up = result.solution
    assert up.label == "front elbow-up"
    t2, t3 = up.angles_deg[1], up.angles_deg[2]
    elbow_z = D1 + A2 * math.sin(math.radians(t2))
    wrist_z = D1 + A2 * math.sin(math.radians(t2)) + A3 * math.sin(math.radians(t2 + t3))
    # The shoulder-wrist line at the elbow's radius is below the elbow.
    elbow_r = A2 * math.cos(math.radians(t2))
    wrist_r = elbow_r + A3 * math.cos(math.radians(t2 + t3))
    line_z = D1 + (wrist_z - D1) * elbow_r / wrist_r
    assert elbow_z > line_z


def test_unreachable_target_says_by_how_much(arm):
    with pytest.raises(UnreachableError, match=r"cm beyond reach") as info:
        arm.ik(111, 11, 9.21, 0, 0)  # 100 cm out along x from the base, gripper down
    # wrist centre at 100 - 0.95 = 99.05 cm from the axis, same height as the shoulder
    assert "53.33 cm beyond reach" in str(info.value)


def test_target_on_the_base_axis_is_refused(arm):
    with pytest.raises(OnBaseAxisError, match="waist axis"):
        arm.ik(11, 11, 20, 0, 0)


def test_solution_outside_the_joint_limits_is_refused_naming_the_joint(arm):
    # High in front, gripper tilted up past vertical: theta4 = 210.13 > 200.
    with pytest.raises(JointLimitError, match=r"theta4 = 210.13 deg is 10.13 deg beyond the joint limit") as info:
        arm.ik(11 + 35, 11, 50, 200, 0)
    assert "within limits: front elbow-down" in str(info.value)


def test_non_finite_target_raises(arm):
    with pytest.raises(UnreachableError, match="not a finite number"):
        arm.ik(float("nan"), 0, 0, 0, 0)


def test_tables_of_another_shape_are_refused_with_the_reason():
    cfg = load_default_config()
    rows = list(cfg.dh.rows)
    rows[2] = DHRow(22.86, 0.0, 3.0)
    with pytest.raises(DHError, match="d3 = 3 cm offsets the arm out of its plane"):
        ArmGeometry.from_table(DHTable(tuple(rows)))
    rows = list(cfg.dh.rows)
    rows[1] = DHRow(22.86, 45.0, 0.0)
    with pytest.raises(DHError, match="alpha2 = 45 deg"):
        ArmGeometry.from_table(DHTable(tuple(rows)))
    with pytest.raises(DHError, match="5 joints"):
        ArmGeometry.from_table(DHTable(tuple(rows[:3])))


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_batched_forms_agree_with_the_single_calls(name):
    g = GEOMETRIES[name]
    rng = np.random.default_rng(3)
    q = rng.uniform(-170, 170, size=(400, 5))
    q[:, 3] = rng.uniform(-85, 265, size=400)
    positions, pitch, roll = fk_batch(g, q)
    for i in range(0, 400, 37):
        single = fk(g, q[i])
        assert positions[i] == pytest.approx(single.position_cm, abs=1e-9)
        assert pitch[i] == pytest.approx(single.pitch_deg, abs=1e-9)
    targets = np.column_stack([positions, pitch, roll])
    targets[::50, :3] += 500.0  # some unreachable rows
    angles, ok = ik_batch(g, targets)
    assert not np.isnan(angles).any()
    assert not ok[::50].any()
    assert (angles[~ok] == 0).all()
    for i in np.flatnonzero(ok)[::23]:
        single = ik_solutions(g, *targets[i])
        chosen = next(s for s in single if s.label == "front elbow-up")
        assert angles[i] == pytest.approx(chosen.angles_deg, abs=1e-7)
    back, pitch_back, _ = fk_batch(g, angles[ok])
    assert back == pytest.approx(positions[ok], abs=1e-8)
