"""Hostile numbers and inconsistent files: refused when read, with the line or key
and the accepted range; never a traceback, never NaN or Infinity in JSON (issue 10)."""

import json
import math

import pytest

from app.cli import main
from app.cli.context import CliError, json_text
from rhino.config import default_config_text, load_default_config, parse_config
from rhino.errors import AngleRangeError, ConfigError, RoboticaError
from rhino.model.arm import table_fk
from rhino.model.dh import tool_transform
from rhino.model.encoders import angles_to_counts
from rhino.model.robotica import from_dh_table, parse_robotica, to_dh_table, write_robotica
from rhino.numbers import MAX_FILE_CHARS, fixed, parse_decimal, short

XR4_DH = write_robotica(from_dh_table(load_default_config().dh))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


def _config(old, new):
    text = default_config_text()
    assert old in text, old
    return text.replace(old, new, 1)


def _dh(old, new):
    assert old in XR4_DH, old
    return XR4_DH.replace(old, new, 1)


# ------------------------------------------------------------ config numbers


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("a_cm = 22.86", "a_cm = nan", "dh[1].a_cm: expected a length from -1000 to 1000 cm, got nan"),
        ("d_cm = 26.04", "d_cm = inf", "dh[0].d_cm: expected a length from -1000 to 1000 cm, got inf"),
        ("d_cm = 26.04", "d_cm = 1e300", "dh[0].d_cm: expected a length from -1000 to 1000 cm, got 1e+300"),
        ("alpha_deg = 90.0", "alpha_deg = -inf", "dh[0].alpha_deg: expected an angle from -3600 to 3600 deg"),
        ("d_cm = 26.04", "d_cm = 26.04\ntheta_offset_deg = nan", "dh[0].theta_offset_deg: expected an angle"),
        ("home_deg = [0.0, 125.0", "home_deg = [inf, 125.0", "joints.home_deg[0]: expected an angle"),
        ("[-160.0, 160.0]", "[-160.0, nan]", "joints.limits_deg[0][1]: expected an angle from -3600 to 3600"),
        ("counts_per_deg = 3.2", "counts_per_deg = nan", "motors.B.counts_per_deg: expected a non-zero number"),
        ("counts_per_deg = 3.2", "counts_per_deg = 0.0", "motors.B.counts_per_deg: expected a non-zero number"),
        ("counts_per_deg = 3.2", "counts_per_deg = 1e9", "<= |value| <= 1000 counts/deg, got 1e+09"),
        ("speed_counts_per_s = 120.0", "speed_counts_per_s = inf", "motors.B.speed_counts_per_s: expected a speed"),
        ("base_origin_cm = [11.0, 11.0, 0.0]", "base_origin_cm = [11.0, nan, 0.0]",
         "world.base_origin_cm[1]: expected a length from -1000 to 1000 cm, got nan"),
        ("closed_counts = 50", "closed_counts = 9000000000", "gripper.closed_counts: expected a whole number"),
        ("reply_timeout_s = 0.5", "reply_timeout_s = 1e9", "controller.reply_timeout_s: expected a time greater"),
        ("step_s = 0.004", "step_s = nan", "sim.step_s: expected a time step"),
        ("tower_block_count = 3", "tower_block_count = 1000", "scene.tower_block_count: expected a whole number"),
        ("[[41.0, -4.0],", "[[41.0, inf],", "scene.tower_bases_world_cm[0][1]: expected a length"),
    ],
)
def test_config_refuses_non_finite_and_absurd_numbers_naming_the_key(old, new, message):
    with pytest.raises(ConfigError) as info:
        parse_config(_config(old, new), "bad.toml")
    assert str(info.value).startswith("bad.toml: ")
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('motor = "A"', 'motor = "B"',
         'gripper.motor = "B" is a joint motor (motors.B.drives = "wrist roll"); a motor has one role'),
        ('motor = "A"', 'motor = "Q"', 'gripper.motor: expected the gripper\'s motor letter "A", got "Q"'),
        ("[motors.B]", '[motors.A]\ndrives = "x"\nfollows = [5]\ncounts_per_deg = 1.0\n'
         "speed_counts_per_s = 1.0\n[motors.B]", "motors.A: not a joint motor (it drives the gripper"),
        ("[motors.B]", '[motors.G]\ndrives = "x"\n[motors.B]', "motors.G: not a joint motor; expected [motors.X]"),
        ('drives = "wrist pitch"', 'drives = "elbow"',
         'motors.C.drives and motors.D.drives are both "elbow"; each motor drives its own joint'),
        ("follows = [2, 3, 4]", "follows = [2, 2, 3, 4]", "motors.C.follows: expected a list of different joint"),
        ("open_counts = 0", "open_counts = 50", "gripper.open_counts and gripper.closed_counts are both 50"),
    ],
)
def test_config_motor_roles_must_be_consistent(old, new, message):
    with pytest.raises(ConfigError, match="^bad.toml: ") as info:
        parse_config(_config(old, new), "bad.toml")
    assert message in str(info.value)


def test_grip_cannot_drive_a_joint_through_the_cli(tmp_path, capsys):
    path = tmp_path / "gripB.toml"
    path.write_text(_config('motor = "A"', 'motor = "B"'))
    code, out, err = run(capsys, "--robot", path, "config", "show")
    assert code == 2 and out == ""
    assert 'gripper.motor = "B" is a joint motor' in err


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("d_cm = 26.04", "d_cm = 26.04\ntheta_ofset_deg = 90.0",
         "dh[0].theta_ofset_deg: unknown key; expected one of a_cm, alpha_deg, d_cm, theta_offset_deg"),
        ('name = "Rhino XR-4"', 'name = "Rhino XR-4"\nnmae = "x"', "(top level).nmae: unknown key"),
        ("reply_timeout_s = 0.5", "reply_timout_s = 0.5", "controller.reply_timout_s: unknown key"),
    ],
)
def test_config_unknown_keys_are_refused_not_defaulted(old, new, message):
    with pytest.raises(ConfigError) as info:
        parse_config(_config(old, new), "bad.toml")
    assert message in str(info.value)


def test_config_limits_and_hard_home_must_agree():
    with pytest.raises(ConfigError, match=r"joints.limits_deg\[1\]: expected a pair \[low, high\] with low < high"):
        parse_config(_config("[-35.0, 135.0]", "[135.0, -35.0]"), "bad.toml")
    with pytest.raises(ConfigError, match=r"joints.home_deg\[1\] = 140 deg is outside joints.limits_deg\[1\] = "
                       r"\[-35, 135\] deg"):
        parse_config(_config("home_deg = [0.0, 125.0", "home_deg = [0.0, 140.0"), "bad.toml")


def test_config_duplicate_keys_and_huge_files_are_refused():
    with pytest.raises(ConfigError, match="bad.toml: not valid TOML"):
        parse_config(_config("a_cm = 22.86", "a_cm = 22.86\na_cm = 1.0"), "bad.toml")
    with pytest.raises(ConfigError, match="too large for a robot config"):
        parse_config("#" * (MAX_FILE_CHARS + 1), "bad.toml")


def test_config_with_a_byte_order_mark_loads():
    assert parse_config("\ufeff" + default_config_text(), "bom.toml").name == "Rhino XR-4"


def test_long_bad_values_are_quoted_short():
    with pytest.raises(ConfigError) as info:
        parse_config(_config('name = "Rhino XR-4"', "name = " + str(list(range(2000)))), "bad.toml")
    assert len(str(info.value)) < 200


# ------------------------------------------------------------ Robotica numbers


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("a2 = 22.86", "a2 = 1e999", "line 9: a2 = '1e999': inf is not a finite number; expected a length "
         "from -1000 to 1000 cm"),
        ("a2 = 22.86", "a2 = 1e308*10", "line 9: a2 = '1e308*10': inf is not a finite number"),
        ("a2 = 22.86", "a2 = 5000", "line 9: a2 = '5000': 5000 cm is out of range"),
        ("alpha1 = Pi/2", "alpha1 = Pi/1e-320", "line 5: alpha1 = 'Pi/1e-320': inf is not a finite number"),
        ("alpha1 = Pi/2", "alpha1 = 1e300 Degree", "line 5: alpha1 = '1e300 Degree': 1e+300 deg is out of range; "
         "expected an angle from -3600 to 3600 deg"),
        ("theta2 = q2", "theta2 = q2 + 1" + "0" * 400, "line 12: theta2 = '"),
    ],
)
def test_robotica_refuses_non_finite_and_absurd_values_naming_the_line(old, new, message):
    with pytest.raises(RoboticaError) as info:
        parse_robotica(_dh(old, new), "bad.txt")
    assert str(info.value).startswith("bad.txt: ")
    assert message in str(info.value)
    assert len(str(info.value)) < 300


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("DOF=" + "9" * 5000, "expected DOF to be a whole number of joints from 1 to 20"),
        ("DOF=²", "expected DOF to be a whole number of joints from 1 to 20"),
        ("DOF=5\nDOF=6\njoint1 = revolute", "line 2: 'DOF=6': DOF is given twice (first on line 1)"),
        ("DOF=1\nx\na" + "1" * 5000 + " = 3", "is outside 1..1 (DOF=1)"),
        ("#" * (MAX_FILE_CHARS + 1), "too large for a DH file"),
    ],
)
def test_robotica_odd_headers_and_sizes_get_a_message(text, message):
    with pytest.raises(RoboticaError) as info:
        parse_robotica(text, "bad.txt")
    assert message in str(info.value)
    assert len(str(info.value)) < 300


def test_robotica_symbols_without_a_value_and_shared_variables_name_the_line():
    with pytest.raises(RoboticaError, match=r"bad.txt: line 9: a2 = L2: the symbol L2 is never given a value"):
        to_dh_table(parse_robotica(_dh("a2 = 22.86", "a2 = L2"), "bad.txt"))
    with pytest.raises(RoboticaError, match=r"line 12: theta2 = q1: q1 is already the variable of joint 1"):
        to_dh_table(parse_robotica(_dh("theta2 = q2", "theta2 = q1"), "bad.txt"))


def test_robotica_tolerates_a_byte_order_mark():
    assert parse_robotica("\ufeff" + XR4_DH, "bom.txt").dof == 5


def test_a_dh_file_with_a_bom_works_through_the_cli(tmp_path, capsys):
    path = tmp_path / "bom.txt"
    path.write_bytes(b"\xef\xbb\xbf" + XR4_DH.encode())
    code, out, err = run(capsys, "--dh", path, "fk", "--json", 0, 90, -90, 0, 0)
    assert code == 0, err
    assert _strict_json(out)["position_cm"]["world"] == pytest.approx([34.81, 11.0, 32.07])


@pytest.mark.parametrize("dof", [4, 6])
def test_a_dh_file_of_another_dof_is_refused_as_the_robots_but_shown(tmp_path, capsys, dof):
    rows = XR4_DH.split("joint")
    text = (rows[0] + "joint" + "joint".join(rows[1:dof + 1]) if dof < 5 else
            XR4_DH + "joint6 = revolute\na6 = 1\nalpha6 = 0\nd6 = 0\ntheta6 = q6\n")
    path = tmp_path / "other.txt"
    path.write_text(text.replace("DOF=5", f"DOF={dof}"))
    code, out, err = run(capsys, "--dh", path, "fk", 0, 90, -90, 0, 0)
    assert code == 2
    assert f"other.txt: DOF={dof}, but Rhino XR-4 has 5 joints" in err
    code, out, _ = run(capsys, "dh", "show", "--json", "--dh", path)
    assert code == 0 and len(_strict_json(out)["rows"]) == dof


def test_dh_export_writes_only_what_its_reader_takes(tmp_path, capsys):
    src = tmp_path / "odd.txt"
    src.write_text(_dh("a2 = 22.86", "a2 = 1e-300").replace("d1 = 26.04", "d1 = 999.999999999"))
    out_path = tmp_path / "out.txt"
    code, _, err = run(capsys, "--dh", src, "dh", "export", out_path)
    assert code == 0, err
    assert to_dh_table(parse_robotica(out_path.read_text())).rows[0].d_cm == pytest.approx(999.999999999)
    src.write_text(_dh("a2 = 22.86", "a2 = 1e999"))
    code, _, err = run(capsys, "--dh", src, "dh", "export", tmp_path / "never.txt")
    assert code == 2 and "line 9" in err and not (tmp_path / "never.txt").exists()


# ------------------------------------------------------------ FK for any table


def _alpha0_table(tmp_path):
    path = tmp_path / "alpha0.txt"
    path.write_text(_dh("alpha1 = Pi/2", "alpha1 = 0"))
    return path


def test_fk_works_for_a_table_the_closed_form_does_not_cover(tmp_path, capsys):
    path = _alpha0_table(tmp_path)
    angles = [10, 90, -90, 20, 30]
    code, out, err = run(capsys, "--dh", path, "fk", "--json", "--matrices", *angles)
    assert code == 0, err
    data = _strict_json(out)
    table = to_dh_table(parse_robotica(path.read_text(), "alpha0.txt"))
    assert data["position_cm"]["base"] == pytest.approx(tool_transform(table, angles)[:3, 3].tolist())
    assert data["pitch_deg"] is None and data["roll_deg"] is None
    assert "alpha1 = 0 deg" in data["note"]
    cfg = load_default_config().with_dh(table)
    assert data["encoders"] == angles_to_counts(cfg, angles)
    assert len(data["A"]) == 5
    assert data["T05"][0] == pytest.approx(tool_transform(table, angles)[0].tolist())
    code, out, _ = run(capsys, "--dh", path, "fk", *angles)
    assert code == 0 and "pitch, roll         not defined for this table" in out


def test_only_ik_refuses_a_table_the_closed_form_does_not_cover(tmp_path, capsys):
    code, _, err = run(capsys, "--dh", _alpha0_table(tmp_path), "ik", 30, 11, 5, 0, 0)
    assert code == 2 and "cannot solve in closed form: alpha1 = 0 deg" in err


def test_table_fk_agrees_with_the_closed_form_on_the_rhino():
    cfg = load_default_config()
    pose = table_fk(cfg, [0, 90, -90, 0, 0])
    assert pose.note == "" and pose.pitch_deg == pytest.approx(0.0)
    assert pose.position_world_cm == pytest.approx((34.81, 11.0, 32.07))


# ------------------------------------------------------------ CLI arguments


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e999", "-1e999", "1_000", "0x10", "\u0663", "", "1e5e5"])
@pytest.mark.parametrize("command", ["fk", "ik"])
def test_cli_numbers_must_be_plain_finite_decimals(capsys, command, value):
    args = [value, 90, -90, 0, 0] if command == "fk" else [30, value, 5, 0, 0]
    name = "theta1" if command == "fk" else "y"
    code, out, err = run(capsys, command, *args)
    assert code == 2 and out == ""
    assert err.startswith(f"rhino-lab: {name}: '") and "expected a decimal number" in err
    code, out, err = run(capsys, command, "--json", *args)
    assert code == 2
    assert "expected a decimal number" in _strict_json(out)["error"]


def test_cli_minus_zero_and_negative_exponents_are_numbers(capsys):
    code, out, _ = run(capsys, "fk", "--json", "-0", 90, -90, 0, "-1e1")
    assert code == 0
    data = _strict_json(out)
    assert data["angles_deg"] == [0.0, 90.0, -90.0, 0.0, -10.0]
    assert math.copysign(1.0, data["angles_deg"][0]) == 1.0  # not -0.0
    code, _, err = run(capsys, "ik", 30, 11, 5, 0, "-1e300")
    assert code == 2 and err.startswith("rhino-lab: roll = -1e+300 deg is out of range")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ik", 30, 11, 5, 0, "1e300"], "roll = 1e+300 deg is out of range; expected an angle from -3600 to 3600"),
        (["ik", "1e300", 11, 5, 0, 0], "target x = 1e+300 cm is out of range; expected a length from -1000"),
        (["ik", 30, 11, "1e300", 0, 0], "target z = 1e+300 cm is out of range"),
        (["ik", 30, 11, 5, "1e300", 0], "pitch = 1e+300 deg is outside the lab's range"),
        (["fk", 0, 90, -90, 0, "1e308"], "theta5 = 1e+308 deg is outside the lab's input range [-3600, 3600]"),
        (["fk", "1e300", 90, -90, 0, 0], "theta1 = 1e+300 deg is outside the lab's input range"),
        (["ik", 999, 11, 5, 0, 0], "cm (world) at pitch 0 deg is 941.34 cm beyond reach"),
    ],
)
def test_messages_show_huge_numbers_in_short_form(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err
    assert len(err) < 300


def test_ik_without_joint_limits_keeps_counts_finite(tmp_path, capsys):
    path = tmp_path / "xr4.txt"
    path.write_text(XR4_DH)
    code, out, _ = run(capsys, "--dh", path, "ik", "--json", 30, 11, 5, 0, 3600)
    assert code == 0
    assert abs(_strict_json(out)["solution"]["encoders"]["B"]) < 20_000


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_encoder_counts_of_non_finite_angles_are_an_error_not_a_crash():
    with pytest.raises(AngleRangeError, match="no encoder counts"):
        angles_to_counts(load_default_config(), [0, 0, 0, 0, float("inf")])


# ------------------------------------------------------------ JSON is strict


def test_json_output_never_holds_nan_or_infinity(capsys):
    with pytest.raises(CliError, match="not a finite number"):
        json_text({"x": [1.0, float("inf")]})
    assert _strict_json(json_text({"error": "x"})) == {"error": "x"}


_FILES = {
    "xr4.toml": default_config_text(),
    "nan.toml": _config("a_cm = 22.86", "a_cm = nan"),
    "dinf.toml": _config("d_cm = 26.04", "d_cm = inf"),
    "world.toml": _config("base_origin_cm = [11.0, 11.0, 0.0]", "base_origin_cm = [1e999, 0.0, 0.0]"),
    "gain.toml": _config("counts_per_deg = 3.2", "counts_per_deg = -1e400"),
    "far.toml": _config("a_cm = 22.86", "a_cm = 1000.0"),
}
_DH_FILES = {
    None: None,
    "xr4.txt": XR4_DH,
    "inf.txt": _dh("a2 = 22.86", "a2 = 1e999"),
    "alpha0.txt": _dh("alpha1 = Pi/2", "alpha1 = 0"),
    "prismatic.txt": _dh("joint3 = revolute", "joint3 = prismatic").replace("theta3 = q3", "theta3 = 0")
    .replace("d3 = 0", "d3 = q3"),
}
_COMMANDS = [
    ["fk", "--json", "--matrices", 0, 90, -90, 0, 0],
    ["fk", "--json", 180, -180, 180, 270, 3600],
    ["fk", "--json", 0, 0, 0, 0, "1e-300"],
    ["ik", "--json", "--all", 30, 11, 5, 0, 0],
    ["ik", "--json", 1000, 1000, 1000, 270, -3600],
    ["ik", "--json", 11, 11, 0, 0, 0],
    ["dh", "show", "--json"],
]


def _walk_finite(value):
    if isinstance(value, dict):
        for v in value.values():
            _walk_finite(v)
    elif isinstance(value, list):
        for v in value:
            _walk_finite(v)
    elif isinstance(value, float):
        assert math.isfinite(value)


# A bad robot file fails whatever the DH file: pair those with none.
_PAIRS = [(robot, dh) for robot in ("xr4.toml", "far.toml") for dh in _DH_FILES] + [
    (robot, None) for robot in _FILES if robot not in ("xr4.toml", "far.toml")]


@pytest.mark.parametrize(("robot", "dh"), _PAIRS)
def test_every_fk_ik_dh_output_is_strict_json_or_an_error(tmp_path, capsys, robot, dh):
    """Walk hostile robot files x DH files x commands: exit 0 with strict JSON, every
    number finite, or exit 2 with {"error"}; never a traceback."""
    argv = ["--robot", tmp_path / robot]
    (tmp_path / robot).write_text(_FILES[robot])
    if dh is not None:
        (tmp_path / dh).write_text(_DH_FILES[dh])
        argv += ["--dh", tmp_path / dh]
    for command in _COMMANDS:
        code, out, _ = run(capsys, *argv, *command)
        data = _strict_json(out)
        assert (code, "error" in data) in ((0, False), (2, True)), (command, out)
        _walk_finite(data)


def test_every_number_of_a_loaded_config_is_finite():
    cfg = load_default_config()
    values = [v for row in cfg.dh.rows for v in (row.a_cm, row.alpha_deg, row.d_cm, row.theta_offset_deg)]
    values += list(cfg.home_deg) + [v for pair in cfg.limits_deg for v in pair] + list(cfg.base_origin_cm)
    values += [v for m in cfg.motors.values() for v in (m.counts_per_deg, m.speed_counts_per_s)]
    assert all(math.isfinite(v) for v in values)


# ------------------------------------------------------------ the helpers


def test_one_short_form_for_numbers_in_messages():
    assert short(1e300) == "1e+300" and short(-0.0) == "0" and short(30) == "30" and short(22.86) == "22.86"
    assert fixed(942.3412) == "942.34" and fixed(float("nan")) == "nan" and fixed(-1e300) == "-1e+300"
    assert parse_decimal(" 1.5e2 ", "x") == 150.0
    with pytest.raises(ValueError, match="x: 'infinity' is not a finite number"):
        parse_decimal("infinity", "x")
