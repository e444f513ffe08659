"""The main screen watching a station from the classroom: live, read-only (a mixin; issue 17).

The station's messages come onto the session bus from the network
(`RemoteService`, app/lab/remote.py) and the panes follow them as they follow a
replay's (`ReplayFeeds` -> `ReplayFeed`, app/screens/replay_routes.py): the
Log pane's lines, the program and Hanoi progress, the panes' own states, and
the camera's thumbnails in the Vision pane (`ReplayFrameSource`, the replay's
camera path, without a recording to index). No timeline, no seeking, nothing
recorded here. The e-stop key asks the station to stop (on a thread: the
answer takes up to about 2 s) and each station's answer is notified; the
e-stop clears only at the station.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from textual.message import Message
from textual.widgets import Static, TabbedContent

from app.lab.remote import estop_notice
from app.lab.replay_feeds import ReplayFeeds
from app.panes.vision import VisionPane
from app.safe_text import shown, shown_name
from app.screens.messages import CameraProblem, CameraUpdate, ReplayFeed
from app.widgets.header import SessionHeader
from rhino.topics.bus import CAMERA_IMAGE
from vision.pipeline import VisionParams

NOT_RECORDED = "not here (the station records its own session)"
SEVERITIES = ("information", "warning", "error")


@dataclass
class RemoteEstopAnswered(Message):
    """The station's answers to the e-stop (severity, text each), from the asking thread."""

    notices: tuple[tuple[str, str], ...]


class RemoteRoutes:
    """For `MainScreen`: uses its robot link, session bus, panes and notices."""

    def start_remote_view(self) -> None:
        """On mount, before the feed starts: the panes follow the station's messages."""
        remote = self.robot.remote
        self._feeds = ReplayFeeds(self.session.bus, lambda env: self.post_message(ReplayFeed(env)))
        self.query_one(SessionHeader).recording = NOT_RECORDED
        self.query_one("#estop-banner", Static).update(
            f"E-STOP at {shown_name(remote.name)}: every motor halted. It clears only at the station.")

    def remote_estop(self) -> None:
        """Ask the station to e-stop, off the UI thread; its answers come back as notices."""
        remote = self.robot.remote
        self.notify(f"E-STOP: asking {shown_name(remote.name)} to stop...", severity="warning", timeout=3)

        def ask() -> None:
            try:
                notices = tuple(estop_notice(reply) for reply in remote.ask_estop())
            except Exception as exc:  # the network's side failing: said, never a crash
                notices = (("error", f"{remote.name}: e-stop not sent: {exc}"),)
            if not notices:
                notices = (("error", f"{remote.name}: e-stop: no answer (is the station on the network?)"),)
            self.post_message(RemoteEstopAnswered(notices))

        threading.Thread(target=ask, name=f"estop {remote.name}", daemon=True).start()

    def on_remote_estop_answered(self, message: RemoteEstopAnswered) -> None:
        for severity, text in message.notices:
            # The station's name and its answer come from the network.
            self.notify(shown(text), title="E-STOP", severity=severity if severity in SEVERITIES else "error",
                        timeout=8)

    def remote_clear_estop(self) -> None:
        name = self.robot.remote.name
        self.notify(f"the e-stop clears only at the station: press the clear key on {shown_name(name)}'s own screen",
                    title="E-STOP", severity="warning")

    def start_remote_camera(self, pane: VisionPane) -> None:
        """The station's thumbnails (2 Hz JPEG) through the replay's camera path, as they arrive."""
        from app.lab.replay_camera import ReplayCameraWorker, ReplayFrameSource

        source = self._replay_frames = ReplayFrameSource()
        self._vision_index = None  # no recording to index: no recorded calibration or objects
        self._replay_frame_subs = [self.session.bus.subscribe(
            CAMERA_IMAGE, lambda env: source.put(env.message.image_bgr, env.log_time_ns))]
        self.camera = ReplayCameraWorker(
            source,
            deliver=lambda: self.post_message(CameraUpdate()),
            problem=lambda text: self.post_message(CameraProblem(text)),
            params=VisionParams(),
        )
        pane.block_size_cm = self.robot.config.scene.block_size_cm
        pane.set_source(f"{self.robot.remote.name}'s camera (thumbnails)", None, False, False)
        self._follow_camera_to_pane(self.query_one(TabbedContent).active)
        self.camera.start()
