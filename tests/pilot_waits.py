"""How the UI tests wait: for what happened, never for a stretch of time.

- `settled()` stands in for Textual's `wait_for_idle`, which Pilot calls after every key
  and in `pause()`: that one waits until the *process* looks idle (its CPU time nearly
  stops), for at most a second. An app with a robot thread, a camera and a simulator is
  never idle, so each key cost up to two seconds of wall time, and what had happened by
  then depended on the machine's speed. `settled()` waits instead until the messages queued
  on the app and its screen have been handled (Pilot's press settles twice a key: the key
  goes to the app, then to the screen and the focused widget) and the screen is laid out.
- `wait_until()` lets the app run until a condition holds; its timeout only catches a
  hang, so it is long.
- `WorldHold` holds the simulator's virtual clock: the arm, the blocks and every
  serial exchange stand still while the test acts, then it lets them go on.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from textual._context import active_app
from textual.pilot import Pilot

from rhino.sim.clock import VirtualClock

HANG_S = 60.0  # a wait this long has hung: no machine is that slow


async def _handled(nodes) -> None:
    """Wait until each node has handled the messages queued on it now (as Pilot's
    `_wait_for_screen` does for every widget of the screen)."""
    pending = [node for node in nodes if node.is_running]
    done = asyncio.Event()
    count = 0

    def one_more() -> None:
        nonlocal count
        count -= 1
        if count == 0:
            done.set()

    for node in pending:
        if node.call_later(one_more):
            count += 1
    if count:
        await asyncio.wait_for(done.wait(), HANG_S)


def _key_path(app) -> list:
    """Where a key goes: the app, its screen, the focused widget and the widgets above it."""
    path = [app, app.screen]
    node = app.screen.focused
    while node is not None and node is not app.screen:
        path.append(node)
        node = node.parent
    return path


async def settled(min_sleep: float = 0.0, max_sleep: float = 1.0, whole_screen: bool = False) -> None:  # noqa: ARG001
    """The messages queued now handled along a key's path three hops deep (app, screen,
    focused widget), and with `whole_screen` once on every widget of the screen; no batch of
    updates open (a mount, a pane's first compose); a pending layout done now (the screen's
    refresh timer would do it within a frame, and a click computes its place from the layout).

    As Textual's `wait_for_idle` (between the keys of a press) it looks along the key's path
    only: the press itself ends with Pilot's whole-screen round. That round posts a callback
    to every widget (13 ms of CPU on the main screen): once a call, and never "until every
    queue is empty", which a stream of messages (the camera's) would never let happen.
    """
    try:
        app = active_app.get()
    except LookupError:
        app = None
    await asyncio.sleep(0)
    if app is None or not app.is_running or app._exit:
        return
    for _ in range(3):
        await _handled(_key_path(app))
        if app._exit:
            return
    if whole_screen:
        await Pilot(app)._wait_for_screen(timeout=HANG_S)  # its 30 s was seen on a 6-fold loaded machine
    loop = asyncio.get_running_loop()
    deadline = loop.time() + HANG_S
    while app._batch_count > 0 and not app._exit:
        if loop.time() > deadline:
            raise AssertionError(f"the app did not settle in {HANG_S:.0f} s (a batch of updates is open)")
        await asyncio.sleep(0.002)
    if not app._exit and app.screen._layout_required:
        app.screen._on_timer_update()


async def _pause(self: Pilot, delay: float | None = None) -> None:
    """Pilot.pause: the app settled, then (a delay asked for) that long; the screen updated."""
    await settled(whole_screen=True)
    if delay:
        await asyncio.sleep(delay)
    self.app.screen._on_timer_update()


def patch_pilot_idle(monkeypatch) -> None:
    """Pilot's presses and pauses wait for events handled (`settled`), not for an idle CPU."""
    import textual.app
    import textual.pilot

    monkeypatch.setattr(textual.app, "wait_for_idle", settled)
    monkeypatch.setattr(textual.pilot, "wait_for_idle", settled)
    monkeypatch.setattr(textual.pilot.Pilot, "pause", _pause)


async def wait_until(pilot, predicate: Callable[[], bool], what: str = "condition",
                     timeout_s: float = HANG_S) -> None:
    """Let the app run (its threads too) until `predicate()` holds; a hang fails after `timeout_s`.

    The app is settled first (what the test does next, a click, finds the screen laid out)
    and once the predicate holds; between looks the loop just runs.
    """
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    await pilot.pause()
    while not predicate():
        if loop.time() > deadline:
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        await asyncio.sleep(0.01)  # the app's messages and the robot's threads run meanwhile
    await pilot.pause()


async def tap(pilot, *keys: str) -> None:
    """Press each key once the arm has finished what the key before it asked, as a student
    taps a jog key (a test that wants the arm still after each key). Presses in a burst are
    summed too (app/lab/robot_link.py; tests/functional/test_jog_burst.py), up to the backlog a
    held key may leave."""
    robot = pilot.app.robot
    for key in keys:
        await pilot.press(key)
        await wait_until(pilot, lambda: not robot.jogging and robot.latest is not None and robot.latest.busy is None
                         and not robot.latest.status.moving, f"the arm to finish the press of {key!r}")


class WorldHold:
    """The simulated world held still, for a test on the simulator's virtual clock.

    `hold_when(condition)` lets the world run until the condition holds at one of its
    waits, and holds it there; `await arrived(pilot)` waits for that. `release()` lets it
    run on. The test's own thread (the UI's) is never blocked by the hold.
    """

    def __init__(self, clock: VirtualClock) -> None:
        if not getattr(clock, "is_virtual", False):
            raise TypeError("only the virtual clock (sim_clock='fast') can be held")
        self.clock = clock

    @classmethod
    def of(cls, app) -> WorldHold:
        return cls(app.robot.controller.simulator.clock)

    def hold(self) -> None:
        self.clock.hold()

    def hold_when(self, condition: Callable[[], bool]) -> None:
        self.clock.hold_when(condition)

    async def arrived(self, pilot, what: str = "the world to be held") -> None:
        """Wait until the clock is held and a world thread is blocked on it (the next serial
        exchange waits: nothing moves until release)."""
        await wait_until(pilot, lambda: self.clock.held and self.clock.waiting_threads > 0, what)

    def release(self) -> None:
        self.clock.release()

    def release_until(self, condition: Callable[[], bool]) -> None:
        """Let the world run on until `condition` holds at one of its waits, and hold it there
        (`arrived` waits for that)."""
        self.clock.release_until(condition)
