"""Damaged recordings (bytes flipped, cut, inserted) never raise anything but RecordingError."""

import io

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import CompressionType, Writer
from recording_samples import sample_messages

from recordings.codec import encode
from recordings.errors import RecordingError
from recordings.reader import Recording
from recordings.recovery import salvage_stream
from recordings.schemas import schema_bytes
from rhino.topics.bus import TOPICS

SCHEMA_OF = {t.name: t.schema_name for t in TOPICS}


def small_recording(compression: CompressionType) -> bytes:
    buf = io.BytesIO()
    w = Writer(buf, chunk_size=2048, compression=compression)
    w.start()
    w.add_metadata("session", {"robot": "x"})
    samples = [(t, m) for t, m in sample_messages().items() if t != "/camera/image/compressed"]
    channels = {}
    for i in range(40):
        topic, msg = samples[i % len(samples)]
        if topic not in channels:
            name = SCHEMA_OF[topic]
            channels[topic] = w.register_channel(topic, "json", w.register_schema(name, "jsonschema", schema_bytes(name)))
        w.add_message(channels[topic], i, encode(SCHEMA_OF[topic], msg, i), i)
    w.finish()
    return buf.getvalue()


FILES = {c.name: small_recording(c) for c in CompressionType}
DATA = FILES["ZSTD"]


def exercise(data: bytes) -> None:
    try:
        rec = Recording(io.BytesIO(data))
        list(rec.iter_messages())
        list(rec.iter_messages(start_ns=20))
        rec.metadata()
    except RecordingError:
        pass
    try:
        salvage_stream(io.BytesIO(data), io.BytesIO())
    except RecordingError:
        pass


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(sorted(FILES)),
    st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=6),
)
def test_flipped_bytes(compression, flips):
    data = bytearray(FILES[compression])
    for where, mask in flips:
        data[int(where * len(data))] ^= mask
    exercise(bytes(data))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, len(DATA)), st.binary(min_size=1, max_size=64))
def test_inserted_garbage(at, garbage):
    exercise(DATA[:at] + garbage + DATA[at:])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, len(DATA)), st.integers(0, len(DATA)))
def test_cut_out_ranges(a, b):
    lo, hi = sorted((a, b))
    exercise(DATA[:lo] + DATA[hi:])
