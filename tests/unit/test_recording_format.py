"""Every topic's message type through an MCAP file in memory, and the Foxglove conventions."""

import base64
import io
import json
import math

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from recording_samples import ANGLES_DEG, assert_same, sample_messages, scene_image

from recordings.codec import DecodeError, ImageOptions, decode, encode, to_json
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.schemas import SCHEMAS
from rhino.config import load_default_config
from rhino.model.frames import link_frames, rotation_to_quaternion_xyzw
from rhino.tasks.run import RunState
from rhino.topics.bus import TOPICS, Bus
from rhino.topics.messages import JointStates, LogLine
from rhino.topics.vision_messages import CameraFrame

T0 = 1_765_000_000_123_456_789
SCHEMA_OF = {t.name: t.schema_name for t in TOPICS}


def write_all(buf, messages, images=None):
    """Write each sample through the Writer the recorder uses, into a BytesIO."""
    from mcap.writer import Writer

    from recordings.schemas import schema_bytes

    w = Writer(buf)
    w.start()
    for i, (topic, msg) in enumerate(messages.items()):
        name = SCHEMA_OF[topic]
        cid = w.register_channel(topic, "json", w.register_schema(name, "jsonschema", schema_bytes(name)))
        w.add_message(cid, T0 + i, encode(name, msg, T0 + i, images or ImageOptions()), T0 + i)
    w.finish()
    return buf


def test_every_catalog_topic_has_a_sample_and_a_schema():
    samples = sample_messages()
    assert set(samples) == {t.name for t in TOPICS}
    for t in TOPICS:
        assert isinstance(samples[t.name], t.message_type)
        assert t.schema_name in SCHEMAS


def test_schemas_are_valid_json_schemas():
    for name, schema in SCHEMAS.items():
        jsonschema.Draft202012Validator.check_schema(schema)
        assert schema["title"] == name


@pytest.mark.parametrize("topic", [t.name for t in TOPICS])
def test_round_trip_through_bytesio(topic):
    msg = sample_messages()[topic]
    buf = write_all(io.BytesIO(), {topic: msg})
    rec = Recording(io.BytesIO(buf.getvalue()))
    (raw,) = list(rec.iter_messages())
    assert raw.topic == topic and raw.log_time_ns == T0 and raw.schema_name == SCHEMA_OF[topic]
    assert_same(decode(raw.schema_name, raw.data), msg, topic)


def test_all_topics_in_one_file_read_back_with_the_mcap_indexed_reader():
    samples = sample_messages()
    buf = write_all(io.BytesIO(), samples)
    reader = make_reader(io.BytesIO(buf.getvalue()))
    summary = reader.get_summary()
    assert summary is not None and summary.chunk_indexes, "the file must be indexed"
    seen = {}
    for schema, channel, message in reader.iter_messages():
        seen[channel.topic] = decode(schema.name, message.data)
        jsonschema.validate(json.loads(message.data), json.loads(schema.data))
    assert set(seen) == set(samples)
    for topic, msg in samples.items():
        assert_same(seen[topic], msg, topic)


@pytest.mark.parametrize("topic", [t.name for t in TOPICS])
def test_messages_validate_against_their_schema(topic):
    name = SCHEMA_OF[topic]
    doc = to_json(name, sample_messages()[topic], T0)
    jsonschema.validate(doc, SCHEMAS[name])


@pytest.mark.parametrize("state", list(RunState))
def test_every_run_state_is_recorded_as_an_event_its_schema_allows(state):
    from rhino.tasks.run import RunProgress

    for phase in ("", "start"):
        doc = to_json("rhino.ProgramRun", RunProgress("lab1", state, 1, 3, "", phase).program_run(), T0)
        jsonschema.validate(doc, SCHEMAS["rhino.ProgramRun"])


def test_schema_rejects_a_message_missing_a_field():
    doc = to_json("foxglove.Log", LogLine("x"), T0)
    del doc["level"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, SCHEMAS["foxglove.Log"])


def test_foxglove_conventions_radians_metres_quaternions_and_times():
    cfg = load_default_config()
    js = to_json("foxglove.JointStates", JointStates.from_angles_deg(ANGLES_DEG), T0)
    assert js["timestamp"] == {"sec": T0 // 10**9, "nsec": T0 % 10**9}
    assert [j["position"] for j in js["joints"]] == pytest.approx([math.radians(a) for a in ANGLES_DEG])
    tf = to_json("foxglove.FrameTransforms", link_frames(cfg, ANGLES_DEG), T0)
    base = tf["transforms"][0]
    assert (base["parent_frame_id"], base["child_frame_id"]) == ("world", "base")
    assert [base["translation"][k] for k in "xyz"] == pytest.approx([v / 100 for v in cfg.base_origin_cm])
    link1 = tf["transforms"][1]
    assert link1["translation"]["z"] == pytest.approx(0.2604)  # d1 = 26.04 cm
    q = link1["rotation"]
    assert math.isclose(sum(q[k] ** 2 for k in "xyzw"), 1.0)


def test_chained_transforms_reach_the_tool_position():
    """Composing the /tf chain gives the FK tool position: what Foxglove's 3D panel draws."""
    from rhino.model.arm import Arm

    cfg = load_default_config()
    tf = link_frames(cfg, ANGLES_DEG)
    pos, rot = np.zeros(3), np.eye(3)
    for t in tf.transforms:
        x, y, z, w = t.rotation_xyzw
        r = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        pos = pos + rot @ np.array(t.translation_cm)
        rot = rot @ r
    assert pos == pytest.approx(Arm(cfg).fk(ANGLES_DEG).position_world_cm, abs=1e-9)


@pytest.mark.parametrize("angle", [0, 90, 180, -90, 179.9, 45])
def test_quaternion_of_rotations_about_each_axis(angle):
    a = math.radians(angle)
    c, s = math.cos(a), math.sin(a)
    for axis, r in enumerate([
        [[1, 0, 0], [0, c, -s], [0, s, c]],
        [[c, 0, s], [0, 1, 0], [-s, 0, c]],
        [[c, -s, 0], [s, c, 0], [0, 0, 1]],
    ]):
        q = rotation_to_quaternion_xyzw(r)
        expected = [0.0, 0.0, 0.0, math.cos(a / 2)]
        expected[axis] = math.sin(a / 2)
        assert q == pytest.approx(expected, abs=1e-12)


def test_frames_are_jpeg_by_default_png_when_captured_and_data_is_base64():
    img = scene_image(120, 160)
    live = to_json("foxglove.CompressedImage", CameraFrame(img), T0)
    shot = to_json("foxglove.CompressedImage", CameraFrame(img, captured=True), T0)
    assert live["format"] == "jpeg" and base64.b64decode(live["data"])[:2] == b"\xff\xd8"
    assert shot["format"] == "png" and base64.b64decode(shot["data"])[:4] == b"\x89PNG"
    back = decode("foxglove.CompressedImage", json.dumps(shot).encode())
    assert back == CameraFrame(img, captured=True)
    lossy = decode("foxglove.CompressedImage", json.dumps(live).encode())
    assert not lossy.captured and lossy.image_bgr.shape == img.shape
    assert np.abs(lossy.image_bgr.astype(int) - img).mean() < 6


def test_jpeg_quality_is_configurable():
    img = scene_image(240, 320)
    low = len(to_json("foxglove.CompressedImage", CameraFrame(img), T0, ImageOptions(jpeg_quality=30))["data"])
    high = len(to_json("foxglove.CompressedImage", CameraFrame(img), T0, ImageOptions(jpeg_quality=95))["data"])
    assert low < high / 2


def test_decode_names_the_schema_when_bytes_do_not_fit():
    with pytest.raises(DecodeError, match="foxglove.JointStates"):
        decode("foxglove.JointStates", b'{"timestamp": {"sec": 1, "nsec": 0}}')
    with pytest.raises(DecodeError):
        decode("rhino.PendantEvent", b"not json")


def test_recorder_file_has_metadata_attachment_and_validates(tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "s.mcap", metadata={"robot": "Rhino XR-4", "protocol": "sim"},
                   attachments=())
    rec.start(bus)
    for topic, msg in sample_messages().items():
        bus.publish(topic, msg)
    path = rec.stop()
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == len(TOPICS)
        assert [m.name for m in reader.iter_metadata()] == ["session"]
        for schema, _channel, message in reader.iter_messages():
            jsonschema.validate(json.loads(message.data), json.loads(schema.data))
