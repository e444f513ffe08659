"""A started robot service on the fast simulator, for the `--live` tests (tests/unit, tests/hostile)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from app.lab.session_bus import recorded_service
from rhino.controller import open_controller
from rhino.sim import create_simulator, forget_simulator
from rhino.topics.bus import LOG


@contextmanager
def started_robot(config) -> Iterator[tuple]:
    """`(sim, session, service, logs)`: a started mark4 robot service on a fast simulator and its bus's log lines.

    The service is closed and the simulator forgotten at the end.
    """
    sim = create_simulator(config, clock="fast")
    session, service = recorded_service(open_controller(sim.url("mark4"), "mark4", config), config, "mark4", "test")
    service.start()
    logs: list[str] = []
    session.bus.subscribe(LOG, lambda env: logs.append(env.message.text))
    try:
        yield sim, session, service, logs
    finally:
        service.close()
        forget_simulator(sim.name)
