"""The URDF of the arm (issue 16): an independent reader's FK equals ours; `rhino-lab urdf`."""

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from app.cli import main
from rhino.config import load_default_config
from rhino.model.dh import DHRow, DHTable, tool_transform
from rhino.model.urdf import urdf_text
from rhino.topics.messages import JOINT_NAMES

CM_PER_M = 100.0


def _ikpy_chain(text: str, tmp_path):
    from ikpy.chain import Chain

    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ikpy warns that fixed links are in its mask
        return Chain.from_urdf_file(str(path), base_elements=["world"], symbolic=False)


def _ours_world_m(config, angles_deg):
    t = tool_transform(config.dh, angles_deg)
    t[:3, 3] = (t[:3, 3] + np.asarray(config.base_origin_cm)) / CM_PER_M
    return t


def _check_fk(config, chain, rng, count=20):
    moving = [i for i, link in enumerate(chain.links) if link.joint_type != "fixed"]
    assert [chain.links[i].name for i in moving] == list(JOINT_NAMES)
    lows, highs = zip(*(config.limits_deg or [(-180.0, 180.0)] * 5), strict=True)
    for _ in range(count):
        angles_deg = rng.uniform(lows, highs)
        q = np.zeros(len(chain.links))
        q[moving] = np.radians(angles_deg)
        theirs = chain.forward_kinematics(q)
        ours = _ours_world_m(config, angles_deg)
        assert np.abs(theirs[:3, 3] - ours[:3, 3]).max() < 1e-6, angles_deg   # the tool point, m
        assert np.abs(theirs[:3, :3] - ours[:3, :3]).max() < 1e-9, angles_deg  # and its orientation


def test_ikpy_fk_equals_ours_at_20_random_poses(tmp_path):
    config = load_default_config()
    _check_fk(config, _ikpy_chain(urdf_text(config), tmp_path), np.random.default_rng(16))


def test_ikpy_fk_equals_ours_for_a_table_with_theta_offsets(tmp_path):
    table = DHTable((DHRow(1.5, -90.0, 20.0, 30.0), DHRow(20.0, 10.0, 2.0, -45.0), DHRow(18.0, 0.0, 0.0),
                     DHRow(1.0, 90.0, 0.5, 90.0), DHRow(0.3, 0.0, 15.0, 12.0)), "tilted")
    config = load_default_config().with_dh(table)  # no joint limits: continuous joints
    text = urdf_text(config)
    assert {j.get("type") for j in ET.fromstring(text).iter("joint")} == {"fixed", "continuous"}
    _check_fk(config, _ikpy_chain(text, tmp_path), np.random.default_rng(7), count=5)


def test_urdf_limits_and_shapes():
    config = load_default_config()
    robot = ET.fromstring(urdf_text(config))
    for name, (low_deg, high_deg) in zip(JOINT_NAMES, config.limits_deg, strict=True):
        limit = robot.find(f"joint[@name='{name}']/limit")
        assert float(limit.get("lower")) == pytest.approx(np.radians(low_deg))
        assert float(limit.get("upper")) == pytest.approx(np.radians(high_deg))
    upper_arm = robot.find("link[@name='xr4_link2']/visual/geometry/box")
    assert float(upper_arm.get("size").split()[0]) == pytest.approx(0.2286)  # a2 in metres
    fingers = [v for v in robot.iter("visual") if v.get("name", "").startswith("finger")]
    assert len(fingers) == 2


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_urdf_prints_writes_and_refuses_to_overwrite(capsys, tmp_path):
    code, out, _ = run(capsys, "urdf")
    assert code == 0 and ET.fromstring(out.split("\n", 1)[1]).get("name") == "Rhino XR-4"
    target = tmp_path / "arm.urdf"
    code, out, _ = run(capsys, "urdf", "--out", str(target))
    assert code == 0 and "wrote" in out and target.read_text().startswith("<?xml")
    target.write_text("mine")
    code, out, err = run(capsys, "urdf", "--out", str(target))
    assert code == 2 and out == ""
    assert err.strip() == f"rhino-lab: {target}: already exists; give --force to replace it"
    assert target.read_text() == "mine"
    code, _, _ = run(capsys, "urdf", "--out", str(target), "--force")
    assert code == 0 and "<robot" in target.read_text()


def test_cli_urdf_missing_folder(capsys, tmp_path):
    target = tmp_path / "nope" / "arm.urdf"
    code, _, err = run(capsys, "urdf", "--out", str(target))
    assert code == 2 and "does not exist" in err and not target.parent.exists()


def test_a_new_recording_carries_the_urdf_and_info_lists_it(capsys, tmp_path):
    import json

    from recordings.reader import Recording
    from recordings.session import SessionInfo, start_session_recording
    from rhino.topics.bus import Bus

    config = load_default_config()
    path = start_session_recording(tmp_path, Bus(), config, SessionInfo(protocol="sim"), recover=False).stop()
    with Recording.open(path) as rec:
        urdf = {a.name: a for a in rec.attachments()}["robot.urdf"]
    assert urdf.media_type == "application/xml" and urdf.data.decode() == urdf_text(config)
    code, out, _ = run(capsys, "info", str(path))
    listed = [line.split() for line in out.splitlines() if line.startswith("  robot.")]
    assert code == 0 and "attachments: 2" in out
    assert [row[:2] for row in listed] == [["robot.toml", "application/toml"], ["robot.urdf", "application/xml"]]
    code, out, _ = run(capsys, "info", "--json", str(path))
    sizes = {a["name"]: a["size_bytes"] for a in json.loads(out)["attachments"]}
    assert sizes["robot.urdf"] == len(urdf.data)


def test_with_dh_keeps_the_camera_section():
    from rhino.config import parse_config
    from rhino.config.robot import default_config_text

    config = parse_config(default_config_text().replace("height_cm = 100.0", "height_cm = 80.0"), "tilted.toml")
    assert config.with_dh(config.dh).camera.height_cm == 80.0  # a --dh table used to reset [camera]
