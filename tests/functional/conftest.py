"""Functional tests drive the real app with Pilot, on the simulator's virtual clock."""

import asyncio

import pytest

from app.main import make_app
from app.settings import AppSettings


@pytest.fixture
def make_test_app(config):
    apps = []

    def factory(**settings):
        settings.setdefault("sim_clock", "fast")
        # The app's own poll period: a faster poll keeps the process from ever being idle,
        # and Pilot waits (up to 1 s) for idle after every key and click.
        settings.setdefault("poll_s", 0.1)
        settings.setdefault("record", False)
        app = make_app(config, AppSettings(**settings))
        apps.append(app)
        return app

    yield factory


@pytest.fixture
def wait_for():
    return _wait_for


async def _wait_for(pilot, predicate, timeout_s: float = 5.0, what: str = "condition"):
    """Let the app run until `predicate()` holds (the robot thread works meanwhile)."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while loop.time() < deadline:
        await pilot.pause(0.02)
        if predicate():
            return
    raise AssertionError(f"timed out waiting for {what}")
