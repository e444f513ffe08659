"""Functional tests drive the real app with Pilot, on the simulator's virtual clock.

They wait for events, never for time (tests/pilot_waits.py): Pilot's presses wait for the
app's messages to be handled, `wait_for` for a condition, and a test that acts while
something moves holds the simulated world still (`world_hold`).
"""

import pytest

from app.lab.settings import AppSettings
from app.main import make_app
from tests.pilot_waits import HANG_S, WorldHold, patch_pilot_idle, wait_until


@pytest.fixture(autouse=True)
def _pilot_waits_for_events(monkeypatch):
    patch_pilot_idle(monkeypatch)


@pytest.fixture
def make_test_app(config):
    apps = []

    def factory(**settings):
        settings.setdefault("sim_clock", "fast")
        settings.setdefault("poll_s", 0.1)
        settings.setdefault("record", False)
        app = make_app(config, AppSettings(**settings))
        apps.append(app)
        return app

    yield factory
    for app in apps:  # a test that failed while holding the world must not hang the app's close
        simulator = getattr(getattr(app.robot, "controller", None), "simulator", None)
        if simulator is not None and simulator.clock.is_virtual:
            simulator.clock.release()


@pytest.fixture
def wait_for():
    return _wait_for


async def _wait_for(pilot, predicate, timeout_s: float = HANG_S, what: str = "condition"):
    """Let the app run until `predicate()` holds (the robot thread works meanwhile).

    The timeout only catches a hang: shorter ones a caller asks for are raised to `HANG_S`.
    """
    await wait_until(pilot, predicate, what, max(timeout_s, HANG_S))


@pytest.fixture
def world_hold():
    """`world_hold(app)`: a `WorldHold` on the app's simulator (released at the test's end)."""
    holds = []

    def factory(app) -> WorldHold:
        hold = WorldHold.of(app)
        holds.append(hold)
        return hold

    yield factory
    for hold in holds:
        hold.release()
