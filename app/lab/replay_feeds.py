"""What the panes showed at a time of a recording: the replay's state at the playhead.

A plain object (no textual). While a replay plays, the panes follow the
replayed bus message by message (`ReplayFeeds` hands each to the screen);
after a seek they are rebuilt, not accumulated, from `ReplayIndex.state_at(t)`:
the Log pane's lines before `t`, the program and its progress, the Hanoi run
and its progress, the camera frame, the robot's encoders and the simulator's
world, and each pane's own state (`/app/pane_state`: fields typed, modes,
refusals), each the newest before `t`.

The index is one pass over the recording at open (its own reader: the
replay clock's thread reads the other): the small topics decoded, the large
ones (encoders, world, camera) only their times, decoded on demand.

Recordings made before `/rhino/run_listing` was recorded have no program
steps nor Hanoi bases, and those made before `/app/pane_state` was recorded have
no pane states: `ReplayIndex.missing` says so (the app notifies it at open); the
other panes replay as before.

>>> step_from_text("move B=10 C=-5"), step_from_text("close gripper").kind
(Step(kind='move', counts=(('B', 10), ('C', -5))), 'grip')
>>> progress_from_run(ProgramRun("lab1", "step", 2, 5, "step 3 of 5 (grip)")).state
<RunState.RUNNING: 'running'>
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from app.lab.activity_log import LOG_PANE_NAME
from recordings.codec import DecodeError, decode, known_schema
from recordings.reader import RawMessage, Recording
from rhino.errors import RhinoError
from rhino.tasks.hanoi import solve, towers_after
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.tasks.program import Program, Step
from rhino.tasks.run import RunProgress, RunState
from rhino.topics.bus import (
    CAMERA_IMAGE,
    ENCODERS,
    LOG,
    PANE_STATE,
    PROGRAM,
    RUN_LISTING,
    SIM_WORLD,
    Bus,
    Envelope,
)
from rhino.topics.messages import EncoderState, PaneState, ProgramRun, RunListing, SimWorld

# /rhino/program's events back to the run engine's states (RunProgress.program_run's inverse).
_STATES = {"start": RunState.RUNNING, "step": RunState.RUNNING, "pause": RunState.PAUSED,
           "end": RunState.DONE, "abort": RunState.STOPPED, "error": RunState.FAILED, "idle": RunState.IDLE}
_STEP_WORDS = {"close gripper": "grip", "open gripper": "ungrip", "soft home": "soft_home"}
SMALL_TOPICS = (LOG, RUN_LISTING, PROGRAM, PANE_STATE)
LARGE_TOPICS = (ENCODERS, SIM_WORLD, CAMERA_IMAGE)
# What the panes follow while the replay plays (the encoders and the world go to the snapshots).
FEED_TOPICS = (LOG, RUN_LISTING, PROGRAM, CAMERA_IMAGE, PANE_STATE)


def step_from_text(text: str) -> Step:
    """A program step back from its listing (`Step.describe()`'s inverse)."""
    if text in _STEP_WORDS:
        return Step(_STEP_WORDS[text])
    words = text.split()
    if not words or words[0] != "move":
        raise RhinoError(f"program step {text!r}: expected 'move B=.. C=..', 'close gripper', ...")
    return Step("move", tuple((m, int(n)) for m, n in (w.split("=", 1) for w in words[1:])))


def program_listing(program: Program) -> RunListing:
    """The `/rhino/run_listing` message of the program being taught or played."""
    return RunListing("program", program.name, tuple(step.describe() for step in program.steps))


def program_from_listing(listing: RunListing) -> Program:
    return Program(listing.name, tuple(step_from_text(s) for s in listing.steps))


def progress_from_run(run: ProgramRun) -> RunProgress:
    """The run engine's state a `/rhino/program` message was made from."""
    state = _STATES.get(run.event, RunState.RUNNING)
    return RunProgress(run.program, state, run.step_index, run.step_count, run.detail,
                       "start" if run.event == "start" else "")


def hanoi_state(listing: RunListing, run: ProgramRun | None) -> HanoiRunState:
    """A Hanoi run's state from its listing and its newest progress (None: just started)."""
    n, start, dest = listing.block_count, listing.start_base, listing.destination_base
    moves = solve(n, start, dest)
    progress = (progress_from_run(run) if run is not None
                else RunProgress(HANOI_NAME, RunState.RUNNING, 0, len(moves), "", "start"))
    done = max(0, min(progress.index, len(moves)))
    return HanoiRunState(n, start, dest, progress, towers_after(n, start, moves[:done]))


@dataclass(frozen=True)
class ReplayState:
    """What the panes showed just before `log_time_ns`."""

    log_time_ns: int
    log: tuple[Envelope, ...]  # the Log pane's lines, oldest first
    program: RunListing | None
    program_run: ProgramRun | None
    hanoi: RunListing | None
    hanoi_run: ProgramRun | None
    encoders: EncoderState | None
    world: SimWorld | None
    frame: Envelope | None  # the camera frame (CameraFrame)
    # Each pane's own state (newest before the time); a pane recorded later in the
    # recording but not yet: an empty PaneState (the pane as it opened).
    panes: tuple[PaneState, ...] = ()


class ReplayIndex:
    """The recording's messages that make up the panes, by time; see the module docstring."""

    def __init__(self, path: str | Path) -> None:
        self.recording = Recording.open(path)
        self._small: dict[str, list[Envelope]] = {t: [] for t in SMALL_TOPICS}
        self._large: dict[str, list[int]] = {t: [] for t in LARGE_TOPICS}
        for raw in self.recording.iter_messages(SMALL_TOPICS + LARGE_TOPICS):
            if raw.topic in self._large:
                self._large[raw.topic].append(raw.log_time_ns)
            elif (env := _decoded(raw)) is not None:
                self._small[raw.topic].append(env)
        self._times = {t: [e.log_time_ns for e in envs] for t, envs in self._small.items()}
        logs = self._small[LOG]
        # The Log pane's own lines when the recording names them; an older one: every line.
        pane = [e for e in logs if e.message.name == LOG_PANE_NAME]
        self.pane_log = pane if pane else logs
        self._pane_log_times = [e.log_time_ns for e in self.pane_log]
        self.simulated = bool(self._large[SIM_WORLD])  # a simulator session (its world recorded)
        self.pane_keys = tuple(dict.fromkeys(e.message.pane for e in self._small[PANE_STATE]))
        missing = [] if self._small[RUN_LISTING] or not self._small[PROGRAM] else [
            f"this recording has no {RUN_LISTING} (made before it was recorded): "
            "the program list and the Hanoi pane do not show its runs"]
        if not self.pane_keys and self._app_session():
            missing.append(f"this recording has no {PANE_STATE} (made before it was recorded): the pendant's "
                           "modes, the e-stop banner, the Kinematics fields and the panes' refusals show as they start")
        self.missing = "; ".join(missing)

    def close(self) -> None:
        self.recording.close()

    def _app_session(self) -> bool:
        """Recorded by the app (a command line's recording has no panes to miss)."""
        return any(meta.get("command") == "app" for _, meta in self.recording.metadata())

    def shows_log_line(self, envelope: Envelope) -> bool:
        """Whether a replayed `/log` line is one the Log pane showed."""
        return self.pane_log is self._small[LOG] or envelope.message.name == LOG_PANE_NAME

    def _before(self, topic: str, t: int, keep: Callable[[Envelope], bool] = lambda e: True) -> Envelope | None:
        envs = self._small[topic]
        for i in range(bisect.bisect_left(self._times[topic], t) - 1, -1, -1):
            if keep(envs[i]):
                return envs[i]
        return None

    def _large_before(self, topic: str, t: int):
        times = self._large[topic]
        i = bisect.bisect_left(times, t) - 1
        if i < 0:
            return None
        at = times[i]
        for raw in self.recording.iter_messages((topic,), start_ns=at, end_ns=at + 1):
            if (env := _decoded(raw)) is not None:
                return env
        return None

    def state_at(self, t: int) -> ReplayState:
        """The panes' state from every message before log time `t` (ns)."""
        log = tuple(self.pane_log[: bisect.bisect_left(self._pane_log_times, t)])
        program = self._before(RUN_LISTING, t, lambda e: e.message.kind == "program")
        hanoi = self._before(RUN_LISTING, t, lambda e: e.message.kind == "hanoi")
        name = program.message.name if program else None
        program_run = self._before(PROGRAM, t, lambda e: e.message.program == name)
        hanoi_run = self._before(PROGRAM, t, lambda e: e.message.program == HANOI_NAME)
        if hanoi_run is not None and hanoi is not None and hanoi_run.log_time_ns < hanoi.log_time_ns:
            hanoi_run = None  # the progress of an earlier run
        encoders, world = self._large_before(ENCODERS, t), self._large_before(SIM_WORLD, t)
        return ReplayState(
            t, log,
            program.message if program else None, program_run.message if program_run else None,
            hanoi.message if hanoi else None, hanoi_run.message if hanoi_run else None,
            encoders.message if encoders else None, world.message if world else None,
            self._large_before(CAMERA_IMAGE, t),
            tuple(self.pane_state_at(key, t) for key in self.pane_keys),
        )

    def pane_state_at(self, pane: str, t: int) -> PaneState:
        """The newest state of `pane` before `t`; before its first, an empty one (as it opened)."""
        env = self._before(PANE_STATE, t, lambda e: e.message.pane == pane)
        return env.message if env is not None else PaneState(pane)


def _decoded(raw: RawMessage) -> Envelope | None:
    if raw.message_encoding != "json" or not known_schema(raw.schema_name):
        return None
    try:
        return Envelope(raw.topic, decode(raw.schema_name, raw.data), raw.log_time_ns)
    except (DecodeError, RhinoError):
        return None


class ReplayFeeds:
    """The replayed messages the panes follow, handed to `deliver` on the replay's thread."""

    def __init__(self, bus: Bus, deliver: Callable[[Envelope], None], topics: Iterable[str] = FEED_TOPICS) -> None:
        self._subscriptions = [bus.subscribe(topic, deliver) for topic in topics]

    def close(self) -> None:
        for sub in self._subscriptions:
            sub.close()

