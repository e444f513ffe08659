"""`rhino-lab info|cat|recover` and the global --record-dir / --no-record."""

import json

import pytest
from mcap.writer import CompressionType, IndexType, Writer
from recording_samples import sample_messages

from app.cli import build_parser, main
from app.cli.context import CliContext
from app.cli.recording_session import record_dir_from_args, record_session
from recordings.recorder import Recorder
from recordings.session import default_record_dir
from rhino.topics.bus import JOINT_STATES, LOG, Bus
from rhino.topics.messages import JointStates, LogLine


@pytest.fixture
def recording(tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "s.mcap")
    rec.start(bus)
    for i in range(3):
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([i, 90, -90, 0, 0]), log_time_ns=10**9 + i * 10**8)
    bus.publish(LOG, LogLine("hello"), log_time_ns=10**9 + 5 * 10**7)
    return rec.stop()


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_text_lists_topics_counts_schemas_compression_chunks(capsys, recording):
    code, out, _ = run(capsys, "info", str(recording))
    assert code == 0
    assert "messages:    4" in out and "duration:    0.200 s" in out
    assert "compression: zstd: 1" in out and "chunks:      1" in out
    lines = {line.split()[0]: line for line in out.splitlines() if line.startswith("  /")}
    assert "3 msgs" in lines["/robot/joint_states"] and "foxglove.JointStates" in lines["/robot/joint_states"]
    assert "1 msgs" in lines["/log"] and "foxglove.Log" in lines["/log"]
    assert "state:       finished, indexed" in out


def test_info_json(capsys, recording):
    code, out, _ = run(capsys, "info", str(recording), "--json")
    payload = json.loads(out)
    assert code == 0
    assert payload["duration_s"] == pytest.approx(0.2)
    assert payload["message_count"] == 4
    assert payload["topics"] == {
        "/log": {"count": 1, "schema": "foxglove.Log"},
        "/robot/joint_states": {"count": 3, "schema": "foxglove.JointStates"},
    }


def test_cat_prints_json_lines_in_log_time_order(capsys, recording):
    code, out, _ = run(capsys, "cat", str(recording))
    rows = [json.loads(line) for line in out.splitlines()]
    assert code == 0
    assert [r["topic"] for r in rows] == [JOINT_STATES, LOG, JOINT_STATES, JOINT_STATES]
    assert [r["log_time_ns"] for r in rows] == sorted(r["log_time_ns"] for r in rows)
    assert rows[1]["data"]["message"] == "hello" and rows[1]["schema"] == "foxglove.Log"
    code, out, _ = run(capsys, "cat", str(recording), "--topic", LOG)
    assert [json.loads(line)["topic"] for line in out.splitlines()] == [LOG]


def test_cat_unknown_topic_is_an_error(capsys, recording):
    code, _, err = run(capsys, "cat", str(recording), "--topic", "/nope")
    assert code == 2 and "no topic /nope" in err


def test_cat_non_json_messages_as_base64(capsys, tmp_path):
    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4, index_types=IndexType.NONE)
        w.start()
        cid = w.register_channel("/raw", "protobuf", w.register_schema("p.M", "protobuf", b""))
        w.add_message(cid, 5, b"\x00\x01", 5)
        w.finish()
    code, out, _ = run(capsys, "cat", str(path))
    row = json.loads(out)
    assert code == 0 and row["data_base64"] == "AAE=" and row["encoding"] == "protobuf"
    code, out, _ = run(capsys, "info", str(path))
    assert code == 0 and "lz4: 1" in out and "p.M" in out


def test_recover_a_truncated_part(capsys, tmp_path, recording):
    data = recording.read_bytes()
    part = tmp_path / "crash.mcap.part"
    part.write_bytes(data[: len(data) - 300])  # the summary is gone, the chunk is whole
    code, out, _ = run(capsys, "info", str(part))
    assert code == 0 and "unfinished" in out and "rhino-lab recover" in out
    code, out, _ = run(capsys, "recover", str(part))
    assert code == 0 and "recovered 4 messages" in out and "crash.mcap" in out
    assert not part.exists() and (tmp_path / "crash.mcap").exists()
    code, out, _ = run(capsys, "info", "--json", str(tmp_path / "crash.mcap"))
    assert json.loads(out)["message_count"] == 4 and json.loads(out)["finished"]
    code, out, _ = run(capsys, "recover", str(tmp_path / "crash.mcap"))
    assert code == 0 and "nothing to recover" in out


def test_recover_json(capsys, tmp_path, recording):
    part = tmp_path / "c.mcap.part"
    part.write_bytes(recording.read_bytes()[:-300])
    code, out, _ = run(capsys, "recover", "--json", str(part))
    payload = json.loads(out)
    assert code == 0 and payload["recovered"] and payload["messages"] == 4
    assert payload["output"] == str(tmp_path / "c.mcap") and payload["source_removed"]
    code, out, _ = run(capsys, "recover", "--json", str(tmp_path / "c.mcap"))
    assert json.loads(out) == {"recovered": False, "file": str(tmp_path / "c.mcap")}


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"", "empty file"), (bytes(range(256)) * 8, "not an MCAP file"), (b"\x89MCAP0\r\n", "nothing")],
    ids=["empty", "random", "magic-only"],
)
@pytest.mark.parametrize("command", ["info", "cat", "recover"])
def test_broken_files_exit_2_with_a_message(capsys, tmp_path, content, message, command):
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    code, out, err = run(capsys, command, str(path))
    assert code == 2 and message in err and "Traceback" not in err


def test_info_json_error_is_json(capsys, tmp_path):
    path = tmp_path / "bad.mcap"
    path.write_bytes(b"")
    code, out, _ = run(capsys, "info", "--json", str(path))
    assert code == 2 and "empty file" in json.loads(out)["error"]


def test_global_record_options_come_before_the_command(tmp_path):
    args = build_parser().parse_args(["--record-dir", str(tmp_path), "info", "f.mcap"])
    assert record_dir_from_args(args) == tmp_path
    args = build_parser().parse_args(["--no-record", "info", "f.mcap"])
    assert record_dir_from_args(args) is None
    args = build_parser().parse_args(["info", "f.mcap"])
    assert record_dir_from_args(args) == default_record_dir()
    assert "rhino-lab" in str(default_record_dir())


def test_record_session_prints_the_path_on_exit(tmp_path, capsys):
    ctx = CliContext(build_parser().parse_args(["--record-dir", str(tmp_path), "info", "x"]))
    bus = Bus()
    with record_session(ctx, bus, protocol="sim", port="rhinosim://") as session:
        bus.publish(LOG, LogLine("moving"))
        assert session.active
    err = capsys.readouterr().err
    (made,) = list(tmp_path.glob("*.mcap"))
    assert f"recorded this session in {made}" in err


def test_no_record_records_nothing(tmp_path, capsys):
    ctx = CliContext(build_parser().parse_args(["--no-record", "info", "x"]))
    with record_session(ctx, Bus(), protocol="sim", port="") as session:
        assert not session.active
    assert capsys.readouterr().err == "" and list(tmp_path.iterdir()) == []


def test_every_sample_topic_prints_through_cat(capsys, tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "all.mcap")
    rec.start(bus)
    for topic, msg in sample_messages().items():
        bus.publish(topic, msg)
    path = rec.stop()
    code, out, _ = run(capsys, "cat", str(path))
    assert code == 0 and len(out.splitlines()) == len(sample_messages())
