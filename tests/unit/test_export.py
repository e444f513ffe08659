"""`rhino-lab export`: CSV rows that agree with `rhino-lab cat`, frames as PNG, and every refusal."""

import base64
import csv
import json
import math
import os

import cv2
import numpy as np
import pytest
from recording_samples import sample_messages, scene_image

from app.cli import main
from recordings.export import export_window
from recordings.reader import Recording
from recordings.recorder import Recorder
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, LOG, SIM_WORLD, Bus
from rhino.topics.messages import JointStates
from rhino.topics.vision_messages import CameraFrame

T0 = 10**9


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """Every topic once; three joint states; three camera frames (JPEG) 0.1 s apart. Read only."""
    bus = Bus()
    rec = Recorder(tmp_path_factory.mktemp("export") / "s.mcap")
    rec.start(bus)
    for k, (topic, message) in enumerate(sample_messages().items()):
        bus.publish(topic, message, log_time_ns=T0 + k * 1000)
    for i in range(3):
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([i, 90, -90, 45.5, 0]), log_time_ns=2 * T0 + i * 10**8)
        bus.publish(CAMERA_IMAGE, CameraFrame(scene_image(48, 64, seed=i)), log_time_ns=2 * T0 + i * 10**8 + 1)
    return rec.stop()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def flat(value, prefix=""):
    if isinstance(value, dict):
        pairs = value.items()
    elif isinstance(value, list):
        pairs = enumerate(value)
    else:
        return {prefix: value}
    out = {}
    for k, v in pairs:
        out.update(flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def same_value(cell: str, value) -> bool:
    if value is None:
        return cell == ""
    if isinstance(value, bool):
        return cell == ("true" if value else "false")
    if isinstance(value, float):
        return float(cell) == value
    if isinstance(value, int):
        return int(cell) == value
    return cell == value


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_every_topic_round_trips_cat_and_the_csv_agree(capsys, tmp_path, recording):
    start_ns = Recording.open(recording).summary.start_ns
    topics = [t for t in sample_messages() if t != CAMERA_IMAGE]
    code, out, err = run(capsys, "export", recording, *sum((["--topic", t] for t in topics), []),
                         "--csv", tmp_path / "csv")
    assert code == 0, err
    for topic in topics:
        code, cat_out, _ = run(capsys, "cat", recording, "--topic", topic)
        messages = [json.loads(line) for line in cat_out.splitlines()]
        rows = read_csv(tmp_path / "csv" / (topic.strip("/").replace("/", "_") + ".csv"))
        assert len(rows) == len(messages) > 0, topic
        for m, row in zip(messages, rows, strict=True):
            assert int(row["log_time_ns"]) == m["log_time_ns"]
            assert round(float(row["time_s"]) * 1e9) == m["log_time_ns"] - start_ns
            fields = flat(m["data"])
            for key, value in fields.items():
                if topic == JOINT_STATES and key.endswith((".position", ".velocity")):
                    key, value = key.replace(".position", ".position_deg").replace(".velocity", ".velocity_deg_s"), \
                        math.degrees(value)
                    assert float(row[key]) == pytest.approx(value, abs=1e-9), (topic, key)
                else:
                    assert same_value(row[key], value), (topic, key, row[key], value)
            mine = set(fields) if topic != JOINT_STATES else {
                k.replace(".position", ".position_deg").replace(".velocity", ".velocity_deg_s") for k in fields}
            # Columns of other messages of the topic are empty in this row.
            assert all(row[k] == "" for k in set(row) - mine - {"time_s", "log_time_ns"}), (topic, row)


def test_joint_states_one_file_in_degrees_with_a_time_column(capsys, tmp_path, recording):
    out_csv = tmp_path / "joints.csv"
    code, out, _ = run(capsys, "export", recording, "--topic", JOINT_STATES, "--csv", out_csv)
    assert code == 0 and "wrote 4 rows" in out and str(out_csv) in out
    rows = read_csv(out_csv)
    assert list(rows[0])[:2] == ["time_s", "log_time_ns"]
    last = rows[-1]
    assert [float(last[f"joints.{i}.position_deg"]) for i in range(5)] == pytest.approx([2, 90, -90, 45.5, 0])
    assert float(last["time_s"]) == pytest.approx(1.2, abs=1e-3)
    assert "joints.0.position" not in last  # radians are not the lab's unit


def test_a_time_window_keeps_only_its_messages(capsys, tmp_path, recording):
    out_csv = tmp_path / "w.csv"
    code, _, err = run(capsys, "export", recording, "--topic", JOINT_STATES, "--csv", out_csv,
                       "--start", "1.05", "--end", "1.15")
    assert code == 0, err
    assert [float(r["joints.0.position_deg"]) for r in read_csv(out_csv)] == [1.0]


def test_frames_are_png_named_by_time_with_an_index(capsys, tmp_path, recording):
    frames = tmp_path / "frames"
    code, out, err = run(capsys, "export", recording, "--frames", frames)
    assert code == 0, err
    assert "wrote 4 frames" in out
    umask = os.umask(0)
    os.umask(umask)
    assert frames.stat().st_mode & 0o777 == 0o777 & ~umask  # a folder like mkdir's, not mkdtemp's private one
    assert not list(tmp_path.glob(".*export"))  # no temporary folder left
    index = read_csv(frames / "index.csv")
    assert [r["file"] for r in index] == sorted(p.name for p in frames.glob("*.png"))
    assert index[1]["file"] == "frame_00001.000s_00001.png" and index[1]["format"] == "jpeg"
    # Each PNG holds the recorded (decoded) pixels.
    with Recording.open(recording) as rec:
        stored = [json.loads(m.data) for m in rec.iter_messages([CAMERA_IMAGE])]
    for row, d in zip(index, stored, strict=True):
        want = cv2.imdecode(np.frombuffer(base64.b64decode(d["data"]), np.uint8), cv2.IMREAD_COLOR)
        got = cv2.imread(str(frames / row["file"]), cv2.IMREAD_COLOR)
        assert got.shape == want.shape and np.array_equal(got, want)
        assert (int(row["width"]), int(row["height"])) == (want.shape[1], want.shape[0])


def test_the_app_window_export_writes_the_main_topics_and_the_frames(tmp_path, recording):
    with Recording.open(recording) as rec:
        csvs, frames = export_window(rec, tmp_path / "window", 2 * T0, 2 * T0 + 10**8)
    by_topic = {r.topic: r for r in csvs}
    assert by_topic[JOINT_STATES].rows == 2 and by_topic[LOG].rows == 0 and SIM_WORLD in by_topic
    assert frames is not None and frames.count == 1
    assert (tmp_path / "window" / "frames" / "index.csv").exists()
    with Recording.open(recording) as rec, pytest.raises(Exception, match="already holds"):
        export_window(rec, tmp_path / "window", 2 * T0, 3 * T0)


# ------------------------------------------------------------------ refusals
def test_an_existing_csv_is_kept_unless_force(capsys, tmp_path, recording):
    target = tmp_path / "j.csv"
    target.write_text("mine\n")
    code, out, err = run(capsys, "export", recording, "--topic", JOINT_STATES, "--csv", target)
    assert (code, out) == (2, "") and "already exists" in err and "--force" in err
    assert target.read_text() == "mine\n"
    code, _, _ = run(capsys, "export", recording, "--topic", JOINT_STATES, "--csv", target, "--force")
    assert code == 0 and target.read_text().startswith("time_s,")


def test_an_existing_frames_folder_is_kept_unless_force(capsys, tmp_path, recording):
    frames = tmp_path / "f"
    assert run(capsys, "export", recording, "--frames", frames)[0] == 0
    (frames / "index.csv").write_text("mine\n")
    code, _, err = run(capsys, "export", recording, "--frames", frames)
    assert code == 2 and "already holds index.csv" in err and (frames / "index.csv").read_text() == "mine\n"
    assert run(capsys, "export", recording, "--frames", frames, "--force")[0] == 0
    assert (frames / "index.csv").read_text().startswith("index,file,time_s")


def test_unknown_topic_lists_the_files_topics(capsys, tmp_path, recording):
    code, _, err = run(capsys, "export", recording, "--topic", "/nope", "--csv", tmp_path / "x.csv")
    assert code == 2 and "no topic /nope" in err and JOINT_STATES in err and LOG in err
    assert not (tmp_path / "x.csv").exists()


def test_json_errors_are_one_object_on_stdout(capsys, tmp_path, recording):
    code, out, err = run(capsys, "export", recording, "--topic", "/nope", "--csv", tmp_path / "x.csv", "--json")
    assert code == 2 and "no topic /nope" in json.loads(out)["error"]


def test_a_truncated_recording_says_so_and_what_recover_does(capsys, tmp_path, recording):
    cut = tmp_path / "cut.mcap"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    code, _, err = run(capsys, "export", cut, "--topic", JOINT_STATES, "--csv", tmp_path / "x.csv")
    assert code == 2 and "truncated recording" in err and f"rhino-lab recover {cut}" in err and "kept" in err
    assert not (tmp_path / "x.csv").exists()


def test_no_frames(capsys, tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "j.mcap")
    rec.start(bus)
    bus.publish(JOINT_STATES, JointStates.from_angles_deg([0, 90, -90, 0, 0]), log_time_ns=T0)
    path = rec.stop()
    code, _, err = run(capsys, "export", path, "--frames", tmp_path / "f")
    assert code == 2 and "no frames" in err and JOINT_STATES in err and not (tmp_path / "f").exists()


@pytest.mark.parametrize("argv, says", [
    ([], "nothing to write"),
    (["--csv", "{tmp}/x.csv"], "--csv needs --topic T"),
    (["--topic", JOINT_STATES], "--topic needs --csv"),
    (["--topic", JOINT_STATES, "--csv", "{tmp}/no/such/x.csv"], "does not exist"),
    (["--topic", JOINT_STATES, "--topic", LOG, "--csv", "{tmp}/no/such"], "does not exist"),
    (["--topic", JOINT_STATES, "--topic", LOG, "--csv", "{tmp}/file.txt"], "is a file, not a folder"),
    (["--topic", JOINT_STATES, "--csv", "{rec}", "--force"], "the recording itself"),
    (["--topic", JOINT_STATES, "--csv", "/dev/null"], "not a file"),
    (["--frames", "{tmp}/file.txt"], "is a file, not a folder"),
    (["--frames", "{tmp}/no/such"], "does not exist"),
    (["--topic", JOINT_STATES, "--csv", "{tmp}/x.csv", "--start", "2", "--end", "1"], "is after --end"),
    (["--topic", JOINT_STATES, "--csv", "{tmp}/x.csv", "--start", "nan"], "expected seconds"),
    (["--topic", JOINT_STATES, "--csv", "{tmp}/x.csv", "--end", "-1"], "expected seconds"),
])
def test_bad_command_lines_are_refused_and_write_nothing(capsys, tmp_path, recording, argv, says):
    (tmp_path / "file.txt").write_text("keep")
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = [a.format(tmp=tmp_path, rec=recording) for a in argv]
    code, out, err = run(capsys, "export", recording, *argv)
    assert code == 2 and out == "" and says in err, err
    assert err.startswith("rhino-lab: ") and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "file.txt").read_text() == "keep"


def test_a_missing_or_non_mcap_file(capsys, tmp_path):
    code, _, err = run(capsys, "export", tmp_path / "none.mcap", "--frames", tmp_path / "f")
    assert code == 2 and "none.mcap" in err
    (tmp_path / "t.mcap").write_text("not mcap")
    code, _, err = run(capsys, "export", tmp_path / "t.mcap", "--frames", tmp_path / "f")
    assert code == 2 and "t.mcap" in err and not (tmp_path / "f").exists()
