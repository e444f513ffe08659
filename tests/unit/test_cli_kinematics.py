"""The headless `rhino-lab fk|ik|dh|config` commands."""

import json
import subprocess
import sys

import pytest

from app.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_fk_json_shape(capsys):
    code, out, _ = run(capsys, "fk", "--json", "0", "-30", "45", "90", "0")
    assert code == 0
    data = json.loads(out)
    assert set(data["position_cm"]) == {"base", "world"}
    assert len(data["position_cm"]["base"]) == 3
    assert data["pitch_deg"] == pytest.approx(105.0)
    assert set(data["encoders"]) == {"B", "C", "D", "E", "F"}
    assert data["position_cm"]["world"][1] == pytest.approx(11.0)


def test_negative_numbers_and_double_dash_as_positionals(capsys):
    code, out, _ = run(capsys, "fk", "0", "-30", "45", "90", "0")
    assert code == 0 and "world frame" in out
    code, out, _ = run(capsys, "ik", "--json", "--", "30", "11", "5", "0", "0")
    assert code == 0
    assert json.loads(out)["solution"]["label"] == "front elbow-up"


def test_fk_matrices_and_symbolic(capsys):
    code, out, _ = run(capsys, "fk", "--matrices", "--symbolic", "0", "0", "0", "0", "0")
    assert code == 0
    assert "A1 =" in out and "A5 =" in out and "T_0^5 =" in out
    assert "c1 (a2 c2 + a3 c23 + a4 c234 + d5 s234)" in out


def test_ik_all_lists_every_solution(capsys):
    code, out, _ = run(capsys, "ik", "--all", "--json", "30", "11", "5", "0", "0")
    data = json.loads(out)
    labels = [s["label"] for s in data["solutions"]]
    assert labels == ["front elbow-up", "front elbow-down", "back elbow-up", "back elbow-down"]
    assert data["solution"]["encoders"]["F"] == 0


def test_ik_round_trips_through_fk(capsys):
    _, out, _ = run(capsys, "fk", "--json", "20", "60", "-100", "30", "10")
    fk = json.loads(out)
    x, y, z = fk["position_cm"]["world"]
    _, out, _ = run(capsys, "ik", "--json", "--", str(x), str(y), str(z), str(fk["pitch_deg"]), "10")
    ik = json.loads(out)
    assert ik["solution"]["angles_deg"] == pytest.approx([20, 60, -100, 30, 10], abs=1e-6)
    assert ik["solution"]["encoders"] == fk["encoders"]


def test_errors_exit_2_with_a_message(capsys):
    code, out, err = run(capsys, "ik", "--json", "300", "0", "0", "0", "0")
    assert code == 2
    assert "beyond reach" in json.loads(out)["error"]
    code, out, err = run(capsys, "fk", "0", "0", "0", "300", "0")
    assert code == 2 and out == ""
    assert "theta4 = 300 deg is outside the lab's input range [-90, 270] deg" in err


def test_fk_warns_beyond_joint_limits(capsys):
    code, out, _ = run(capsys, "fk", "0", "170", "0", "0", "0")
    assert code == 0
    assert "warning: theta2 = 170.00 deg is 35.00 deg beyond the joint limit" in out


def test_dh_export_then_use_it_with_dh(tmp_path, capsys):
    path = tmp_path / "rhino.txt"
    code, out, _ = run(capsys, "dh", "export", str(path))
    assert code == 0 and path.read_text().startswith("DOF=5\n")
    code, out, _ = run(capsys, "--dh", str(path), "dh", "show", "--json")
    assert [r["a_cm"] for r in json.loads(out)["rows"]] == [0, 22.86, 22.86, 0.95, 0]
    # With --dh there are no joint limits: no warning at theta2 = 170.
    code, out, _ = run(capsys, "--dh", str(path), "fk", "0", "170", "0", "0", "0")
    assert code == 0 and "warning" not in out


def test_dh_export_refuses_a_missing_folder(tmp_path, capsys):
    code, _, err = run(capsys, "dh", "export", str(tmp_path / "nope" / "x.txt"))
    assert code == 2 and "does not exist" in err


def test_bad_robot_and_dh_files(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 3\n")
    code, _, err = run(capsys, "--robot", str(bad), "fk", "0", "0", "0", "0", "0")
    assert code == 2 and "bad.toml: name: expected a string, got 3" in err
    badtxt = tmp_path / "bad.txt"
    badtxt.write_text("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = 0\nd1 = 0\ntheta1 = q1\n")
    code, _, err = run(capsys, "--dh", str(badtxt), "fk", "0", "0", "0", "0", "0")
    assert code == 2 and "5 joints" in err


def test_config_show_prints_the_active_config(capsys):
    code, out, _ = run(capsys, "config", "show")
    assert code == 0
    assert "active robot: Rhino XR-4" in out and "[motors.E]" in out


def test_console_script_runs_in_a_fresh_interpreter():
    out = subprocess.run(
        [sys.executable, "-m", "app.cli", "fk", "--json", "0", "0", "0", "0", "0"],
        capture_output=True, text=True, check=True,
    )
    assert json.loads(out.stdout)["position_cm"]["base"] == pytest.approx([46.67, 0, 9.21])
