"""The cost of `--live`: the same session (bus + recorder) with and without the server and one client.

The load is issue 16's: 10 Hz camera (640x480, JPEG) and 100 Hz joint states.
Ten seconds of session are published as fast as the recorder and the server
take them; the process CPU time (every thread: ours, the recorder's, the SDK's)
per session second, with the server minus without it, is the serving cost. The
client (tests/unit/foxglove_client.py, subscribed to every topic) runs in a
subprocess so that its own reading is not counted. Under --benchmark-disable
one second of session is served once, and nothing is asserted about CPU.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from recording_samples import scene_image

from app.network.live import LiveServer
from recordings.session import SessionInfo, start_session_recording
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, Bus
from rhino.topics.messages import JointStates
from rhino.topics.vision_messages import CameraFrame

CAMERA_HZ, JOINTS_HZ = 10, 100
REPO = Path(__file__).resolve().parents[2]
CLIENT = """
import sys, time
from tests.unit.foxglove_client import FoxgloveClient
with FoxgloveClient(sys.argv[1], timeout_s=10) as c:
    c.wait_channels("/robot/joint_states", "/camera/image/compressed")
    c.subscribe(*sorted(c.channels))
    print("subscribed", flush=True)
    n = 0
    try:
        while True:
            c.message(timeout_s=10)
            n += 1
    except Exception:  # the server closed (the end of the session)
        pass
    print(n, flush=True)
"""


def _session_seconds(bus: Bus, seconds: int, queue_of=None) -> None:
    frames = [CameraFrame(scene_image(480, 640, seed=i, noise=8.0)) for i in range(CAMERA_HZ)]
    for k in range(seconds * JOINTS_HZ):
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([10 + k * 0.01, 90, -90, 30, k * 0.02 % 360 - 180]))
        if k % (JOINTS_HZ // CAMERA_HZ) == 0:
            bus.publish(CAMERA_IMAGE, frames[(k // 10) % len(frames)])
        for q in queue_of or ():
            while q.qsize() > 50:  # do not outrun a live rate's queues (nothing dropped)
                time.sleep(0.0005)


def _run(tmp_path, config, seconds: int, serve: bool, door: bool = True) -> tuple[float, int]:
    """CPU seconds of one session (and the messages the client got, or 0); `door=False`: the
    client on the SDK's own port, around the origin check (the peer the door is measured against)."""
    bus = Bus()
    recording = start_session_recording(tmp_path / f"{serve}-{time.monotonic_ns()}", bus, config,
                                        SessionInfo("sim"), recover=False)
    queues = [recording.recorder._queue]  # noqa: SLF001 - pacing only
    server = client = None
    if serve:
        server = LiveServer(bus, config, port=0).start()
        queues.append(server._queue)  # noqa: SLF001
        url = server.url if door else f"ws://127.0.0.1:{server._server.port}"  # noqa: SLF001
        client = subprocess.Popen([sys.executable, "-c", CLIENT, url], stdout=subprocess.PIPE, text=True,
                                  cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)})
        assert client.stdout.readline().strip() == "subscribed"
        deadline = time.monotonic() + 10
        while not server._channels[CAMERA_IMAGE].has_sinks():  # noqa: SLF001
            assert time.monotonic() < deadline, "the client did not subscribe"
            time.sleep(0.01)
    cpu0 = time.process_time()
    _session_seconds(bus, seconds, queues)
    for q in queues:
        while q.qsize():
            time.sleep(0.001)
    recording.stop()
    cpu = time.process_time() - cpu0
    received = 0
    if server is not None:
        server.stop()
        out, _ = client.communicate(timeout=30)
        received = int(out.split()[-1])
        assert server.dropped == 0 and server.failed_encodes == 0
    return cpu, received


def test_serving_costs_at_most_5_percent_of_a_core(benchmark, tmp_path, config, report):
    seconds = 1 if benchmark.disabled else 10
    results = {}

    def both() -> None:
        results["without"] = _run(tmp_path, config, seconds, serve=False)
        results["with"] = _run(tmp_path, config, seconds, serve=True)

    benchmark.pedantic(both, rounds=1, iterations=1)
    cpu_without, _ = results["without"]
    cpu_with, received = results["with"]
    cost = (cpu_with - cpu_without) / seconds
    benchmark.extra_info.update(serving_percent=100 * cost, received=received)
    report(f"serving {100 * cost:.2f}% of one core at 10 Hz camera + 100 Hz joints, one client "
           f"(session {100 * cpu_without / seconds:.1f}% without, {100 * cpu_with / seconds:.1f}% with; "
           f"{received} messages received)")
    assert received > 0  # the client was served
    if not benchmark.disabled:  # the goals are measured in `make bench`, not on make test's busy pass
        assert received >= seconds * (CAMERA_HZ + JOINTS_HZ) * 0.9  # the client got (nearly) everything
        assert cost < 0.05


def test_the_origin_door_costs_at_most_1_percent_of_a_core(benchmark, tmp_path, config, report):
    """Issue 25's front door (app/network/live_door.py) relays every byte in Python threads:
    the same session served to a client through it and on the SDK's own port."""
    seconds = 1 if benchmark.disabled else 10
    results = {}

    def both() -> None:
        results["sdk"] = _run(tmp_path, config, seconds, serve=True, door=False)
        results["door"] = _run(tmp_path, config, seconds, serve=True, door=True)

    benchmark.pedantic(both, rounds=1, iterations=1)
    (cpu_sdk, got_sdk), (cpu_door, got_door) = results["sdk"], results["door"]
    cost = (cpu_door - cpu_sdk) / seconds
    benchmark.extra_info.update(door_percent=100 * cost, received=got_door)
    report(f"the origin door {100 * cost:.2f}% of one core (session served {100 * cpu_sdk / seconds:.1f}% on the "
           f"SDK's port, {100 * cpu_door / seconds:.1f}% through the door; {got_sdk} and {got_door} messages)")
    assert got_door > 0
    if not benchmark.disabled:
        assert got_door >= seconds * (CAMERA_HZ + JOINTS_HZ) * 0.9
        assert cost < 0.01
