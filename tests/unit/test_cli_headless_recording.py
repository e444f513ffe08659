"""A headless robot command records the arm as the app does: joint states, /tf and the tool pose."""

import json

import numpy as np
import pytest

from app.cli import main
from recordings.codec import decode
from recordings.reader import Recording
from rhino.config import load_default_config
from rhino.model.arm import Arm
from rhino.model.encoders import counts_to_angles
from rhino.model.frames import link_frames


@pytest.mark.parametrize("protocol", ["mark3", "mark4"])
def test_a_move_recording_has_joint_states_and_tf_of_the_angles_the_status_reports(capsys, tmp_path, protocol):
    argv = ["--record-dir", str(tmp_path), "--sim-clock", "fast", "--protocol", protocol,
            "move", "20", "-60", "80", "-70", "90", "--json"]
    assert main(argv) == 0
    status = json.loads(capsys.readouterr().out)
    config = load_default_config()
    angles = counts_to_angles(config, {m: status["counts"][m] for m in "BCDEF"})
    (path,) = tmp_path.glob("*.mcap")
    with Recording.open(path) as rec:
        topics = rec.summary.topics
        assert {"/robot/joint_states", "/tf", "/robot/tool_pose", "/rhino/encoders"} <= set(topics)
        assert topics["/robot/joint_states"].count >= 2  # before, (during,) and after the move
        last = {}
        for m in rec.iter_messages(["/robot/joint_states", "/tf", "/robot/tool_pose"]):
            last[m.topic] = decode(m.schema_name, m.data)
    assert np.allclose(last["/robot/joint_states"].angles_deg, angles, atol=1e-6)
    expected_tf = link_frames(config, angles)
    for got, want in zip(last["/tf"].transforms, expected_tf.transforms, strict=True):
        assert got.child_frame == want.child_frame
        assert np.allclose(got.translation_cm, want.translation_cm, atol=1e-6)
    pose = Arm(config).fk(angles)
    assert np.allclose(last["/robot/tool_pose"].position_cm, pose.position_world_cm, atol=1e-6)


def test_a_full_disk_during_a_command_is_said_at_once_and_the_command_still_ends_well(capsys, tmp_path,
                                                                                      monkeypatch):
    from tests.full_disk import install

    disk = install(monkeypatch)
    disk.writes_left, disk.freed_bytes = 5, 100  # the recording starts; its first chunk finds the disk full
    argv = ["--record-dir", str(tmp_path), "--sim-clock", "fast", "move", "20", "-60", "80", "-70", "90", "--json"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["counts"]  # the command's own result, whole
    (path,) = tmp_path.glob("*.mcap")
    assert "recording stopped: disk full (No space left on device); the command goes on" in err
    assert f"the recording stopped early: disk full (No space left on device); {path} holds what was" in err
    assert list(tmp_path.glob("*.part")) == []
    with Recording.open(path) as rec:  # finished and readable, its metadata kept
        assert rec.summary.finished and rec.metadata()
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["finished"] is True and not info["problem"]


def test_a_disk_full_at_the_start_of_a_command_is_refused_before_anything_moves(capsys, tmp_path, monkeypatch):
    from tests.full_disk import install

    install(monkeypatch).room_bytes = 0
    assert main(["--record-dir", str(tmp_path), "--sim-clock", "fast", "jog", "F", "10"]) == 2
    assert "cannot start the recording: disk full" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
