"""Recording benchmarks: recorder CPU and file size at the lab's load, seek, replay.

The load is the issue's: 10 Hz camera (640x480 JPEG) and 100 Hz joint
states. One minute of session is fed as fast as the recorder takes it, with
the flush clock driven by the session time (one flush per recorded second,
as live), so the minute costs a few seconds of wall time and CPU time per
recorded second is the recorder's load. The one-hour file for seeking is
synthesised once per session with small messages.
"""

from __future__ import annotations

import io
import random
import statistics
import time

import pytest
from mcap.writer import Writer
from recording_samples import scene_image

from recordings.codec import encode
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.replay import ReplayClock
from recordings.schemas import schema_bytes
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, LOG, Bus, Envelope
from rhino.topics.messages import JointStates, LogLine
from rhino.topics.vision_messages import CameraFrame

S = 1_000_000_000
T0 = 1_765_000_000 * S
CAMERA_HZ, JOINTS_HZ = 10, 100
TWO_GB = 2 * 10**9


def figure(capsys, name: str, line: str) -> None:
    with capsys.disabled():
        print(f"\n[bench] {name}: {line}")


def one_minute_of_envelopes() -> list[Envelope]:
    # Ten distinct noisy frames (about 34 KB as JPEG at the default quality), so that
    # no chunk holds the same frame twice for zstd to squeeze out.
    frames = [CameraFrame(scene_image(480, 640, seed=i, noise=8.0)) for i in range(CAMERA_HZ)]
    out = []
    for k in range(60 * JOINTS_HZ):
        t = T0 + k * (S // JOINTS_HZ)
        angles = [10 + k * 0.01, 90 - k * 0.005, -90, 30, k * 0.02 % 360 - 180]
        out.append(Envelope(JOINT_STATES, JointStates.from_angles_deg(angles), t))
        if k % (JOINTS_HZ // CAMERA_HZ) == 0:
            out.append(Envelope(CAMERA_IMAGE, frames[(k // 10) % len(frames)], t))
    return out


@pytest.fixture(scope="module")
def minute_envelopes():
    return one_minute_of_envelopes()


def record_minute(folder, envelopes):
    """Record the minute; return (cpu seconds, file bytes)."""
    state = {"t": 0.0}
    rec = Recorder(folder / f"m{time.monotonic_ns()}.mcap", clock_s=lambda: state["t"])
    rec.start(Bus())
    last = envelopes[-1].log_time_ns
    cpu0 = time.process_time()
    for env in envelopes:
        rec.put(env)
        state["t"] = (env.log_time_ns - T0) / S  # flush once per recorded second, as live
        while rec._queue.qsize() > 200:  # noqa: SLF001 - do not outrun the live rate's queue
            time.sleep(0.0005)
    state["t"] = (last - T0) / S + 2
    path = rec.stop()
    cpu = time.process_time() - cpu0
    assert rec.dropped == 0 and rec.written == len(envelopes) and rec.flushes >= 55
    return cpu, path.stat().st_size


def test_recorder_cpu_and_one_hour_size(benchmark, tmp_path, minute_envelopes, capsys):
    results = []
    benchmark.pedantic(lambda: results.append(record_minute(tmp_path, minute_envelopes)), rounds=1, iterations=1)
    cpu_s, size = results[-1]
    cpu_fraction = cpu_s / 60.0
    hour_bytes = size * 60
    benchmark.extra_info.update(cpu_percent=100 * cpu_fraction, hour_gb=hour_bytes / 1e9)
    figure(capsys, "recorder", f"{100 * cpu_fraction:.2f}% of one core at 10 Hz camera + 100 Hz joints; "
           f"one minute = {size / 1e6:.1f} MB -> one hour ~ {hour_bytes / 1e9:.2f} GB")
    assert hour_bytes < TWO_GB
    if not benchmark.disabled:  # a CPU goal is measured in `make bench`, not on make test's busy pass
        assert cpu_fraction < 0.05


@pytest.fixture(scope="session")
def hour_file(tmp_path_factory):
    """One hour at 100 Hz joint states + a 1 Hz log line, a chunk per second (3600 chunks)."""
    path = tmp_path_factory.mktemp("hour") / "hour.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(library="synthetic")
        js = w.register_channel(JOINT_STATES, "json", w.register_schema(
            "foxglove.JointStates", "jsonschema", schema_bytes("foxglove.JointStates")))
        log = w.register_channel(LOG, "json", w.register_schema("foxglove.Log", "jsonschema", schema_bytes("foxglove.Log")))
        payloads = [encode("foxglove.JointStates", JointStates.from_angles_deg([a, 90, -90, 0, 0]), T0)
                    for a in range(100)]
        log_payload = encode("foxglove.Log", LogLine("tick"), T0)
        step = S // JOINTS_HZ
        for sec in range(3600):
            base = T0 + sec * S
            for k in range(JOINTS_HZ):
                w.add_message(js, base + k * step, payloads[k], base + k * step)
            w.add_message(log, base, log_payload, base)
            w.flush()
        w.finish()
    return path


def test_seek_latency_on_a_one_hour_recording(benchmark, hour_file, capsys):
    t_open = time.perf_counter()
    rec = Recording.open(hour_file)
    open_s = time.perf_counter() - t_open
    assert rec.summary.chunk_count == 3600 and rec.summary.duration_s > 3599
    clock = ReplayClock(rec, Bus())
    rng = random.Random(4)
    targets = [T0 + rng.randrange(3600 * S) for _ in range(40)]
    latencies = []

    def seek_and_get_first():
        t = targets[len(latencies) % len(targets)]
        start = time.perf_counter()
        clock.seek(t)
        env = clock.step()
        latencies.append(time.perf_counter() - start)
        assert env is not None and env.log_time_ns >= t

    benchmark.pedantic(seek_and_get_first, rounds=20, iterations=1)
    while len(latencies) < len(targets):
        seek_and_get_first()
    median_ms = 1e3 * statistics.median(latencies)
    worst_ms = 1e3 * max(latencies)
    benchmark.extra_info.update(median_ms=median_ms, worst_ms=worst_ms, open_ms=1e3 * open_s)
    figure(capsys, "seek", f"median {median_ms:.2f} ms, worst {worst_ms:.2f} ms over {len(latencies)} seeks "
           f"in a 1-hour file ({hour_file.stat().st_size / 1e6:.0f} MB, 3600 chunks); open {1e3 * open_s:.0f} ms")
    if not benchmark.disabled:  # a time goal is measured in `make bench`, not on make test's busy pass
        assert median_ms <= 10
    rec.close()


def test_replay_throughput(benchmark, hour_file, capsys):
    rec = Recording.open(hour_file)
    bus = Bus()
    count = [0]
    bus.subscribe_all(lambda e: count.__setitem__(0, count[0] + 1))
    clock = ReplayClock(rec, bus)
    runs = []

    def replay_one_minute():
        clock.pause(now_s=0.0)
        clock.seek(T0 + 600 * S + len(runs) * 60 * S, now_s=0.0)
        clock.set_rate(10.0, now_s=0.0)
        before = count[0]
        start = time.perf_counter()
        clock.play(now_s=0.0)
        clock.advance(now_s=6.0)  # one recorded minute at 10x: everything due at once
        runs.append((count[0] - before, time.perf_counter() - start))

    benchmark.pedantic(replay_one_minute, rounds=3, iterations=1)
    n, seconds = runs[-1]
    rate = n / seconds
    benchmark.extra_info.update(messages_per_s=rate)
    figure(capsys, "replay", f"{rate:,.0f} messages/s decoded and published ({n} in {seconds * 1e3:.0f} ms); "
           f"the 10x rate of this file needs {10 * (JOINTS_HZ + 1):,}/s")
    assert n >= 60 * JOINTS_HZ
    if not benchmark.disabled:
        assert rate > 10 * (JOINTS_HZ + 1)
    rec.close()


def test_bytes_io_round_trip_speed(benchmark):
    """Recording into memory: the cost per joint-state message, encode + write."""
    msg = JointStates.from_angles_deg([10, 90, -90, 30, 45])

    def write_1000():
        buf = io.BytesIO()
        w = Writer(buf)
        w.start()
        cid = w.register_channel(JOINT_STATES, "json", w.register_schema("foxglove.JointStates", "jsonschema", b"{}"))
        for i in range(1000):
            w.add_message(cid, i, encode("foxglove.JointStates", msg, i), i)
        w.finish()
        return buf

    buf = benchmark(write_1000)
    assert Recording(buf).summary.message_count == 1000
