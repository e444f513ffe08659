"""Replaying a recorded session in the app.

`ReplayService` stands where the `RobotService` stands in a live session: the
app's views get the same `RobotSnapshot`s, rebuilt from what the replay clock
publishes on the bus (`/rhino/encoders`, `/sim/world`), so a view cannot tell
replay from live. Robot actions are refused: nothing is sent to a robot (the
bus-to-snapshot code and the refusals are `BusRobot`'s, app/lab/bus_robot.py, which
the classroom's live view of a station shares).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from app.lab.bus_robot import BusRobot, ReadOnlyError, ReplayTruth
from app.lab.replay_feeds import ReplayIndex, ReplayState
from recordings.reader import Recording
from recordings.replay import MAX_RATE, MIN_RATE, ReplayClock
from rhino.config import RobotConfig
from rhino.numbers import duration_text
from rhino.topics.bus import Bus, Envelope

RATES = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)


class ReplayOnly(ReadOnlyError):
    """A robot action asked for while replaying a recording."""


class ReplayService(BusRobot):
    """The robot service's surface, fed by a recording instead of a controller."""

    def __init__(self, path: str | Path, config: RobotConfig, bus: Bus) -> None:
        self.path = Path(path)
        self.recording = Recording.open(self.path)  # RecordingError on a bad file
        super().__init__(config, bus)
        self.clock = ReplayClock(self.recording, bus)
        self._window_ns: tuple[int, int] | None = None
        # The panes' state at any time, for a seek (its own reader: the clock's thread reads this one).
        self.index = ReplayIndex(self.path)
        self._rebuild_listeners: list[Callable[[ReplayState], None]] = []
        self.last_step: Envelope | None = None

    # ------------------------------------------------------------ the service surface
    def start(self) -> None:
        self.clock.start()
        self.clock.play()

    def close(self) -> None:
        self.clock.close()
        super().close()
        self.recording.close()
        self.index.close()

    def add_rebuild_listener(self, callback: Callable[[ReplayState], None]) -> None:
        """Called with the state at the new playhead after every seek, before any message from there."""
        self._rebuild_listeners.append(callback)

    def refusal(self) -> ReplayOnly:
        return ReplayOnly(f"replaying {self.path.name}; nothing is sent to a robot")

    def estop(self) -> None:
        """A replay has no e-stop of its own (the recorded one shows in the snapshots):
        its e-stop key pauses the replay, nothing moves anyway."""
        self.clock.pause()

    def clear_estop(self) -> None:
        pass

    def stop_motion(self) -> None:
        self.clock.pause()

    # ------------------------------------------------------------ replay controls
    def toggle_play(self) -> None:
        if self.clock.playing:
            self.clock.pause()
        else:
            self.clock.play()

    def change_rate(self, direction: int) -> float:
        current = self.clock.rate
        index = min(range(len(RATES)), key=lambda i: abs(RATES[i] - current))
        rate = RATES[max(0, min(len(RATES) - 1, index + direction))]
        self.clock.set_rate(min(MAX_RATE, max(MIN_RATE, rate)))
        return rate

    def seek_by(self, seconds: float) -> None:
        self.seek_to(self.clock.position_ns + int(seconds * 1e9))

    def seek_to(self, log_time_ns: int) -> None:
        """Go to `log_time_ns` (clamped), playing or paused: the robot's snapshot and the
        rebuild listeners get the state there before any message from there is published."""
        with self.clock.quiet():
            self.clock.seek(log_time_ns)
            state = self.index.state_at(self.clock.position_ns)
            self._take_encoders(state.encoders)
            self._truth = ReplayTruth.from_message(state.world) if state.world else None
            self._emit_snapshot(self.clock.position_ns)
            for callback in self._rebuild_listeners:
                callback(state)

    def step(self) -> Envelope | None:
        """Pause and publish the next message (kept as `last_step`, for the header)."""
        self.clock.pause()
        self.last_step = self.clock.step()
        return self.last_step

    def window_ns(self) -> tuple[int, int]:
        """The part of the recording the timeline shows (log time, ns): all of it unless set."""
        return self._window_ns or (self.clock.start_ns, self.clock.end_ns)

    def set_window_ns(self, start_ns: int, end_ns: int) -> None:
        """Show `start_ns`..`end_ns` (clamped to the recording; an empty window is the whole)."""
        start_ns, end_ns = max(start_ns, self.clock.start_ns), min(end_ns, self.clock.end_ns)
        self._window_ns = (start_ns, end_ns) if start_ns < end_ns else None

    def position_text(self) -> str:
        c = self.clock
        done_s = (c.position_ns - c.start_ns) / 1e9
        total_s = (c.end_ns - c.start_ns) / 1e9
        state = "playing" if c.playing else ("at the end" if c.finished else "paused")
        # Paused, to the millisecond: a step moves the playhead by a few ms at most.
        decimals = 1 if c.playing else 3
        # As wide as the end's time reads: the header does not jump as the playhead passes 10:00.
        done = duration_text(done_s, decimals).rjust(len(duration_text(total_s, decimals)))
        # The clock and the state first, the file's name last: a narrow header cuts the name.
        # m:ss (rhino.numbers.duration_text): "/ 2026.0 s" read as a year.
        text = f"replay {done} / {duration_text(total_s)}  {c.rate:g}x  {state}"
        if not c.playing and self.last_step is not None and self.last_step.log_time_ns == c.position_ns:
            text += f"  (stepped: {self.last_step.topic})"
        return f"{text}  {self.path.name}"
