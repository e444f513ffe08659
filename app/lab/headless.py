"""A lab session opened for one command or one script, and cleaned up after it: `open_session`.

    with open_session(config, AppSettings(sim_clock="fast", record=False)) as opened:
        failure = wait_for(opened.lab.hard_home())

It opens the robot (a simulated Rhino of its own when the settings name no port, or the
port they name), makes the `LabSession` over it, enters the caller's signal `watcher`
(given the session's `stop_runs`: a stop signal halts the arm; the CLI's is
app/cli/signals.py's `SignalStop`), starts the recording (the caller's `recorder`, or the
session's own when the settings say to record), and starts the robot's feed. On the way out, a failure
inside the `with` block too, it stops every run and closes the service (and the
controller), finishes the recording, puts the signal handlers back and forgets its own
simulator, in that order.

Textual-free, like the session (a test walks app/lab for textual and rich).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from contextlib import AbstractContextManager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.lab.session import LabSession
from app.lab.settings import AppSettings
from rhino.config import RobotConfig

if TYPE_CHECKING:
    from rhino.sim import Simulator
    from vision.calibration.file import Calibration

# A stop signal's Python handler runs only when the main thread wakes: waits are this short.
WAIT_STEP_S = 0.1

Watcher = Callable[[Callable[[], None]], AbstractContextManager[Any]]  # stop -> its `with`
Recorder = Callable[[LabSession], AbstractContextManager[Any]]  # the session -> its recording's `with`


@dataclass
class OpenedSession:
    """What `open_session` yields: the session, the simulated Rhino behind it (its own, or
    the one the port names; None on a robot), what the watcher made (its `signum`: which
    signal came, None without one), the session recording's notices, and (once the `with`
    has ended) what finishing that recording gave: (its path or None, a problem or "")."""

    lab: LabSession
    simulator: Simulator | None = None
    watch: Any = None
    notices: list[str] = field(default_factory=list)
    recorded: tuple[Path | None, str] = (None, "")

    @property
    def signum(self) -> int | None:
        """The stop signal that came (None: none, or no watcher)."""
        return getattr(self.watch, "signum", None)


def own_simulator(config: RobotConfig, settings: AppSettings) -> Simulator | None:
    """A fresh simulated Rhino for settings that name no port (None when they name one), for a
    caller that looks at its world before the session opens (give it to `open_session`, which
    forgets it on the way out)."""
    if settings.port_url is not None:
        return None
    from rhino.sim import create_simulator

    return create_simulator(config, clock=settings.sim_clock)


@contextlib.contextmanager
def open_session(
    config: RobotConfig, settings: AppSettings, *, source: str = "headless",
    simulator: Simulator | None = None, recorder: Recorder | None = None, watcher: Watcher | None = None,
    pick_place: bool = False, calibration: Calibration | None = None,
) -> Iterator[OpenedSession]:
    """A started `LabSession` on the settings' robot for the `with` block (see the module docstring).

    `source` names the session's serial-line exchanges in the recording; `simulator` is one
    `own_simulator` made (made here when the settings name no port and none is given);
    `pick_place` opens the motion side of pick and place, with `calibration` in use (else
    the settings' calibration file, loaded). RhinoError when the robot cannot be opened (an
    own simulator is forgotten first)."""
    from rhino.controller import open_controller
    from rhino.sim import forget_simulator, get_simulator

    with contextlib.ExitStack() as stack:
        own = simulator if simulator is not None else own_simulator(config, settings)
        if own is not None:
            stack.callback(forget_simulator, own.name)
            settings = replace(settings, port_url=own.url(settings.protocol))
        url = settings.controller_url
        controller = open_controller(url, settings.protocol, config)
        try:
            lab = LabSession(config, settings, controller)
        except BaseException:
            controller.close()
            raise
        stack.callback(lab.close)  # if the watcher or the recording cannot start
        lab.session_bus.command_source = source
        opened = OpenedSession(lab, own or (get_simulator(url) if url.startswith("rhinosim://") else None))
        if watcher is not None:
            opened.watch = stack.enter_context(watcher(lab.stop_runs))
        if recorder is not None:
            stack.enter_context(recorder(lab))
        elif settings.record:
            opened.notices = lab.start_recording()

            def finish() -> None:
                opened.recorded = lab.finish_recording()

            stack.callback(finish)
        stack.callback(lab.close)  # first on the way out: the runs stopped, the service closed
        if calibration is not None:
            lab.calibration.use(calibration, settings.calibration_path)
        elif pick_place:
            lab.calibration.load()
        lab.start(open_pick_place=pick_place)
        yield opened


def wait_for(future: Future) -> BaseException | None:
    """The action's failure (None: done), waited for in short steps (a signal's handler runs
    between them; a second signal's `Interrupted` comes out of here)."""
    while True:
        try:
            return future.exception(timeout=WAIT_STEP_S)
        except FutureTimeout:
            continue


__all__ = ["OpenedSession", "Recorder", "Watcher", "open_session", "own_simulator", "wait_for"]
