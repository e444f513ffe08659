"""Encoders (angles <-> counts), range checks, and robot config files."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rhino.config import default_config_text, load_config, parse_config
from rhino.errors import AngleRangeError, ConfigError, JointLimitError
from rhino.model.encoders import (
    angles_to_counts,
    angles_to_counts_batch,
    check_joint_limits,
    check_lab_ranges,
    counts_to_angles,
)


def test_hard_home_is_zero_counts(config):
    assert angles_to_counts(config, config.home_deg) == {"B": 0, "C": 0, "D": 0, "E": 0, "F": 0}


def test_counts_follow_the_coupling_through_the_shoulder(config):
    """Moving only the shoulder (t2) by +10 deg, with t3 compensating so the forearm
    keeps its absolute angle, moves only encoder E: D follows t2 + t3, C follows t2 + t3 + t4."""
    home = list(config.home_deg)
    moved = [home[0], home[1] + 10, home[2] - 10, home[3], home[4]]
    counts = angles_to_counts(config, moved)
    assert counts == {"B": 0, "C": 0, "D": 0, "E": -87, "F": 0}
    # The elbow joint alone: D and C change, E does not.
    bent = [home[0], home[1], home[2] + 10, home[3], home[4]]
    assert angles_to_counts(config, bent) == {"B": 0, "C": 87, "D": 87, "E": 0, "F": 0}


@settings(max_examples=300, deadline=None)
@given(
    q=st.tuples(
        st.floats(-180, 180), st.floats(-180, 180), st.floats(-180, 180),
        st.floats(-90, 270), st.floats(-720, 720),
    )
)
def test_angles_counts_angles_round_trip(config, q):
    counts = angles_to_counts(config, q)
    back = counts_to_angles(config, counts)
    # Quantization: half a count on each encoder, through the coupling sums.
    steps = [abs(config.motors[m].counts_per_deg) for m in "FEDCB"]
    assert abs(back[0] - q[0]) <= 0.5 / steps[0] + 1e-9
    assert abs(back[4] - q[4]) <= 0.5 / steps[4] + 1e-9
    for i in (1, 2, 3):
        assert abs(back[i] - q[i]) <= 2 * 0.5 / 8.7 + 1e-9
    assert angles_to_counts(config, back) == counts


def test_batch_counts_agree_with_single(config):
    import numpy as np

    q = np.array([[0, 0, 0, 0, 0], [10, 20, -30, 40, 50], list(config.home_deg)], dtype=float)
    batch = angles_to_counts_batch(config, q)
    for row, counts in zip(q, batch, strict=True):
        assert list(angles_to_counts(config, row).values()) == counts.tolist()


def test_lab_ranges_are_checked_with_joint_value_and_range():
    check_lab_ranges([180, -180, 0, 270, 3600])  # theta5 is free within ten turns
    with pytest.raises(AngleRangeError, match=r"theta4 = 271 deg is outside the lab's input range \[-90, 270\]"):
        check_lab_ranges([0, 0, 0, 271, 0])
    with pytest.raises(AngleRangeError, match=r"theta1 = -181 deg .*; theta3 = 200 deg"):
        check_lab_ranges([-181, 0, 200, 0, 0])
    with pytest.raises(AngleRangeError, match="not a finite number"):
        check_lab_ranges([0, float("nan"), 0, 0, 0])


def test_joint_limits_are_checked_separately(config):
    check_joint_limits(config, config.home_deg)
    with pytest.raises(JointLimitError, match=r"theta2 = 140.00 deg is 5.00 deg beyond the joint limit \[-35, 135\]"):
        check_joint_limits(config, [0, 140, 0, 0, 0])


def _bad(text_old: str, text_new: str) -> str:
    text = default_config_text()
    assert text_old in text
    return text.replace(text_old, text_new, 1)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "counts_per_deg = -8.7",
            'counts_per_deg = "abc"',
            'xr4.toml: motors.E.counts_per_deg: expected a non-zero number with 0.001 <= |value| <= 1000 '
            'counts/deg, got "abc"',
        ),
        ("home_deg = [0.0, 125.0, -125.0, 0.0, 0.0]", "home_deg = [0.0, 125.0]",
         "xr4.toml: joints.home_deg: expected a list of 5 numbers, got [0.0, 125.0]"),
        ('drives = "elbow"\nfollows = [2, 3]', 'drives = "elbow"\nfollows = [2]',
         "xr4.toml: motors: the `follows` lists do not determine every joint angle"),
        ("base_origin_cm = [11.0, 11.0, 0.0]", "base_origin_cm = 3",
         "xr4.toml: world.base_origin_cm: expected a list of 3 numbers, got 3"),
        ("d_cm = 16.83", "d_cm = true", "xr4.toml: dh[4].d_cm: expected a length from -1000 to 1000 cm, got True"),
        ('name = "Rhino XR-4"', 'name = "Rhino XR-4', "xr4.toml: not valid TOML"),
    ],
)
def test_bad_config_names_file_key_and_expected_form(old, new, message):
    with pytest.raises(ConfigError) as info:
        parse_config(_bad(old, new), "xr4.toml")
    assert message in str(info.value)


def test_missing_key_is_named():
    text = default_config_text().replace("[gripper]\nmotor = \"A\"\n", "[gripper]\n")
    with pytest.raises(ConfigError, match="xr4.toml: gripper.motor: expected a value, got nothing"):
        parse_config(text, "xr4.toml")


def test_load_config_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the robot config"):
        load_config(tmp_path / "nope.toml")


def test_a_custom_config_changes_the_model(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(default_config_text().replace("a_cm = 22.86", "a_cm = 20.0", 1))
    cfg = load_config(path)
    assert cfg.dh.rows[1].a_cm == 20.0
    assert cfg.source == "mine.toml"


def test_atomic_writes_get_a_normal_file_mode(tmp_path):
    import os
    import stat

    from rhino.files import write_text_atomically

    old = os.umask(0o022)
    try:
        write_text_atomically(tmp_path / "new.txt", "x")
        assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o644
        (tmp_path / "kept.txt").write_text("old")
        os.chmod(tmp_path / "kept.txt", 0o600)
        write_text_atomically(tmp_path / "kept.txt", "new")
        assert stat.S_IMODE((tmp_path / "kept.txt").stat().st_mode) == 0o600
        assert (tmp_path / "kept.txt").read_text() == "new"
    finally:
        os.umask(old)
