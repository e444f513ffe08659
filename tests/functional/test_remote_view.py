"""Issue 17: a station watched from the classroom opens in the app, live and read-only.

The classroom hands the app a `RemoteStation` (app/lab/remote.py): a feed that
publishes the station's bus messages from another thread, and an e-stop. Here
the feed is a fake that publishes a scripted sequence: the encoder state, joint
states and world that a live robot service publishes (taken from a real
simulator session), a Log pane line, a program and its run, a Hanoi run, a
pane's state and a camera frame. No network: the app never touches it.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app import keymap
from app.lab.activity_log import LOG_PANE_NAME
from app.lab.remote import RemoteStation
from app.lab.session_bus import recorded_service
from app.lab.settings import AppSettings, open_robot
from app.main import make_app
from app.network.classroom import EstopReply
from app.panes.base import LogPane
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.topics import bus as topics
from rhino.topics.messages import LogLine, PaneState, ProgramRun, RunListing
from rhino.topics.vision_messages import CameraFrame

SIZE = (120, 40)
REFUSAL = "bench3 is watched read-only from the classroom: nothing is sent to it"


@pytest.fixture(scope="module")
def robot_messages(config):
    """What a live robot service publishes after a jog of F by 30 counts (simulator, fast clock)."""
    controller = open_robot(config, AppSettings(sim_clock="fast"))
    session, service = recorded_service(controller, config, "mark3", "test")
    seen: list[tuple[str, object]] = []
    sub = session.bus.subscribe_all(lambda env: seen.append((env.topic, env.message)))
    service.start()
    try:
        service.jog("F", 30).result(timeout=10)
        encoders = [m for t, m in seen if t == topics.ENCODERS]
        assert encoders and {m.letter: m.counts for m in encoders[-1].motors}["F"] == 30
    finally:
        sub.close()
        service.close()
    last = {}
    for topic, message in seen:  # the newest of each topic: the state after the jog
        last[topic] = message
    assert topics.SIM_WORLD in last
    return tuple(last.items())


class FakeStation:
    """A station's feed and e-stop as the classroom would hand them, without a network."""

    def __init__(self, script):
        self.script = list(script)
        self.stopped = threading.Event()
        self.stop_calls = 0
        self.estops = 0
        self.publish = None
        self.thread: threading.Thread | None = None

    def start_feed(self, publish):
        self.publish = publish

        def run():
            for topic, message in self.script:
                if self.stopped.wait(0.01):
                    return
                publish(topic, message)

        self.thread = threading.Thread(target=run, daemon=True)
        self.thread.start()
        return self.stop

    def stop(self):
        self.stop_calls += 1
        self.stopped.set()
        self.thread.join(timeout=2)

    def estop(self):
        self.estops += 1
        return (EstopReply("bench3", True, "stopped bench3"),
                EstopReply("bench3", False, "refused: no proof of the lab's secret"))

    def remote(self) -> RemoteStation:
        return RemoteStation("bench3", self.start_feed, self.estop)


def scripted(robot_messages, frame: bool = False):
    listing = RunListing("program", "lab1", ("move B=10 C=-5", "close gripper", "soft home"))
    script = [
        *robot_messages,
        (topics.LOG, LogLine("jog F +30: done at the station", "info", LOG_PANE_NAME)),
        (topics.RUN_LISTING, listing),
        (topics.PROGRAM, ProgramRun("lab1", "step", 1, 3, "step 2 of 3 (grip)")),
        (topics.RUN_LISTING, RunListing("hanoi", HANOI_NAME, (), 3, 1, 3)),
        (topics.PROGRAM, ProgramRun(HANOI_NAME, "step", 2, 7, "move 3 of 7: base 1 -> base 2")),
        (topics.PANE_STATE, PaneState("kinematics", (("fk-t1", "42.5"),))),
    ]
    if frame:
        image = np.zeros((120, 160, 3), np.uint8)
        image[40:80, 60:100] = 255  # one bright block on a dark table
        script.append((topics.CAMERA_IMAGE, CameraFrame(image)))
    return script


def _render(app, selector: str) -> str:
    return str(app.query_one(selector).render())


def _notices(app) -> list[str]:
    return [n.message for n in app._notifications]


async def test_a_watched_station_shows_its_panes_live_and_refuses_every_action(
        config, robot_messages, wait_for, tmp_path):
    station = FakeStation(scripted(robot_messages))
    app = make_app(config, AppSettings(camera="off", record=True, record_dir=tmp_path), remote=station.remote())
    assert app.robot.controller is None  # no robot opened here
    async with app.run_test(size=SIZE) as pilot:
        await wait_for(pilot, lambda: app.query_one("#motor-table").get_cell("F", "counts") == "30",
                       what="the station's counts on the Pendant")
        await wait_for(pilot, lambda: "42.5" == app.query_one("#fk-t1").value, what="the pane state")
        header = _render(app, "#session-header")
        assert "station bench3 · live · read-only" in header and "rec: not here" in header
        assert app.robot.latest.truth is not None  # the world from /sim/world
        assert "step 2 of 3" in _render(app, "#program-status")
        assert app.query_one("#hanoi-progress").progress == 2
        assert "move 3 of 7" in _render(app, "#hanoi-status")
        assert not app.query("Timeline")  # live: nothing to seek
        app.screen.action_show_pane("log")  # the Log pane writes its lines once it has a size
        await wait_for(pilot, lambda: app.query_one(LogPane).lines, what="the Log pane's lines")
        log_text = "\n".join(strip.text for strip in app.query_one(LogPane).lines)
        assert "jog F +30: done at the station" in log_text
        assert "connected to" not in log_text  # no local lines
        app.screen.action_show_pane("pendant")

        # Every robot action is refused with the read-only notice; the view does not change.
        latest = app.robot.latest
        await pilot.press("a")
        await wait_for(pilot, lambda: any(n.title == "Read-only: watched" for n in app._notifications),
                       what="the jog refused")
        assert _notices(app)[-1] == f"jog F +10: {REFUSAL}"
        await pilot.press("right")  # a cartesian move
        await wait_for(pilot, lambda: _notices(app)[-1] == f"move: {REFUSAL}", what="the move refused")
        await pilot.press("p")
        await wait_for(pilot, lambda: _notices(app)[-1] == f"program play: {REFUSAL}", what="play refused")
        await pilot.pause(0.2)
        assert app.robot.latest is latest  # nothing moved, nothing was published back
        assert app.query_one("#motor-table").get_cell("F", "counts") == "30"

        # The e-stop asks the station (off the UI thread) and notifies each answer.
        await pilot.press(keymap.ESTOP_KEY)
        await wait_for(pilot, lambda: any("refused: no proof" in m for m in _notices(app)),
                       what="the station's answers")
        assert station.estops == 1
        assert "bench3: stopped bench3" in _notices(app)
        await pilot.press(keymap.ESTOP_CLEAR_KEY)
        assert "clears only at the station" in _notices(app)[-1]
        await pilot.press("ctrl+t")  # a replay key: nothing to seek live
        assert "watched live" in _notices(app)[-1]
        app.screen.start_recording()  # the palette's "Start recording"
        await wait_for(pilot, lambda: _notices(app)[-1] == (
            "bench3 records its own session at the station: nothing is recorded here"), what="no recording")
        await pilot.press("ctrl+q")
    assert station.stop_calls == 1  # the feed stopped at exit
    assert not list(tmp_path.iterdir())  # nothing recorded here


async def test_a_watched_station_shows_its_camera_thumbnails(config, robot_messages, wait_for):
    station = FakeStation(scripted(robot_messages, frame=True))
    app = make_app(config, AppSettings(record=False), remote=station.remote())
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("f3")  # the camera runs while the Vision pane shows
        await wait_for(pilot, lambda: app.query_one("VisionPane").result is not None, what="the thumbnail")
        assert app.query_one("VisionPane").result.gray.shape == (120, 160)
        assert app.query_one("VisionPane").source == "bench3's camera (thumbnails)"
        await pilot.press("ctrl+q")
    assert station.stop_calls == 1


async def test_a_feed_that_fails_to_stop_still_lets_the_app_end(config, wait_for):
    def start_feed(publish):
        publish("/no/such/topic", object())  # dropped with a log line, never a crash

        def stop():
            raise RuntimeError("the network's end failed")
        return stop

    app = make_app(config, AppSettings(camera="off", record=False),
                   remote=RemoteStation("bench9", start_feed, lambda: ()))
    async with app.run_test(size=SIZE) as pilot:
        await pilot.pause(0.1)
        assert app.robot.remote.dropped == 1
        await pilot.press(keymap.ESTOP_KEY)  # no answer at all: said so
        await wait_for(pilot, lambda: any("no answer" in m for m in _notices(app)), what="no answer")
        await pilot.press("ctrl+q")
