"""From the app: export the replay's timeline window (palette or ctrl+o), and in a live session a pointer."""

import csv

import pytest
from recording_samples import sample_messages, scene_image

from app import keymap
from app.commands import _actions
from app.lab.settings import AppSettings
from app.main import make_app
from recordings.recorder import Recorder
from rhino.topics.bus import CAMERA_IMAGE, ENCODERS, JOINT_STATES, LOG, SIM_WORLD, Bus
from rhino.topics.messages import JointStates
from rhino.topics.vision_messages import CameraFrame

T0 = 10**9


@pytest.fixture
def recording(tmp_path):
    """One second: encoders, joint states and the world at 10 Hz, a frame every 0.5 s, a log line."""
    samples = sample_messages()
    bus = Bus()
    rec = Recorder(tmp_path / "session.mcap")
    rec.start(bus)
    for i in range(11):
        t = T0 + i * 10**8
        bus.publish(ENCODERS, samples[ENCODERS], log_time_ns=t)
        bus.publish(JOINT_STATES, JointStates.from_angles_deg([i, 90, -90, 0, 0]), log_time_ns=t + 1)
        bus.publish(SIM_WORLD, samples[SIM_WORLD], log_time_ns=t + 2)
        if i % 5 == 0:
            bus.publish(CAMERA_IMAGE, CameraFrame(scene_image(48, 64, seed=i)), log_time_ns=t + 3)
    bus.publish(LOG, samples[LOG], log_time_ns=T0 + 5 * 10**8)
    return rec.stop()



async def test_the_replay_window_is_exported_to_the_folder_named(wait_for, tmp_path, config, recording):
    app = make_app(config, AppSettings(record=False, camera="off"), replay=recording)
    out = tmp_path / "report"
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, timeout_s=10, what="the replay")
        app.robot.replay.clock.pause()
        app.robot.replay.set_window_ns(T0 + 2 * 10**8, T0 + 6 * 10**8)
        await pilot.press(keymap.EXPORT_WINDOW_KEY)
        await wait_for(pilot, lambda: app.screen.query("#prompt-0"), what="the folder prompt")
        assert "0:00.2-0:00.6" in str(app.screen.query_one("#prompt-title").render())  # m:ss.s (issue 26)
        app.screen.query_one("#prompt-0").value = str(out)
        await pilot.press("enter")
        await wait_for(pilot, lambda: (out / "frames" / "index.csv").exists()
                       and any("exported 0:00.2-0:00.6" in n.message for n in app._notifications),
                       timeout_s=10, what="the export")
    with open(out / "robot_joint_states.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # The joint state 1 ns after the window's end (0.6 s) is not in it.
    assert [float(r["joints.0.position_deg"]) for r in rows] == pytest.approx([2, 3, 4, 5])
    assert (out / "sim_world.csv").exists() and (out / "rhino_encoders.csv").exists()
    assert len(list((out / "frames").glob("*.png"))) == 1  # the frame at 0.5 s


async def test_a_live_session_says_the_export_works_in_replay(make_test_app, wait_for):
    app = make_test_app(camera="off")
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None)
        names = [name for name, _, _ in _actions(app.screen)]
        assert "Export the replay window" in names
        await pilot.press(keymap.EXPORT_WINDOW_KEY)
        await wait_for(pilot, lambda: any("works in replay" in n.message for n in app._notifications),
                       what="the pointer to replay")
        assert not app.screen.query("#prompt-0")
