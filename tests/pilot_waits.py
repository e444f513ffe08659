"""How the UI tests wait: for what happened, never for a stretch of time.

- `settled()` stands in for Textual's `wait_for_idle`, which Pilot calls after every key
  and in `pause()`: that one waits until the *process* looks idle (its CPU time nearly
  stops), for at most a second. An app with a robot thread, a camera and a simulator is
  never idle, so each key cost up to two seconds of wall time, and what had happened by
  then depended on the machine's speed. `settled()` waits instead until every message
  queued on the app and its screen has been handled, a few rounds deep (a key goes to the
  app, the screen, then the focused widget, whose handler may post more), and the screen
  has been laid out and painted.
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
_ROUNDS = 3


def _unsettled(app) -> bool:
    """A message waiting in a queue, a batch of updates open (a mount, a pane's first
    compose) or a layout pending. Cheap: it posts nothing."""
    if app._exit:
        return False
    if app._batch_count > 0 or app.screen._layout_required or not app._message_queue.empty():
        return True
    return any(not node._message_queue.empty() for node in app.screen.walk_children(with_self=True))


async def settled(min_sleep: float = 0.0, max_sleep: float = 1.0) -> None:  # noqa: ARG001 - wait_for_idle's
    """Every queued message handled, no batch of updates open nor layout pending.

    The queues are looked at until they stay empty for `_ROUNDS` turns of the loop; then one
    `Pilot._wait_for_screen` round lets a handler still running finish (it posts a callback
    to every widget: 13 ms, so once, not in a loop), and the queues are looked at again.
    """
    try:
        app = active_app.get()
    except LookupError:
        app = None
    if app is None or not app.is_running:
        await asyncio.sleep(0)
        return
    loop = asyncio.get_running_loop()
    deadline = loop.time() + HANG_S
    for _ in range(2):
        quiet = 0
        while quiet < _ROUNDS:
            if loop.time() > deadline:
                raise AssertionError(f"the app did not settle in {HANG_S:.0f} s")
            busy = _unsettled(app)
            quiet = 0 if busy else quiet + 1
            # A pending layout waits for the screen's refresh timer: give it time, not turns.
            await asyncio.sleep(0.002 if busy and app.screen._layout_required else 0)
        if app._exit or not app.is_running:
            return
        await Pilot(app)._wait_for_screen()
        if not _unsettled(app):
            return


async def _pause(self: Pilot, delay: float | None = None) -> None:
    """Pilot.pause: the app settled, then (a delay asked for) that long, settled again."""
    await settled()
    if delay:
        await asyncio.sleep(delay)
        await settled()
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
