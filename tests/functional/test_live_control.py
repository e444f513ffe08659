"""Issue 25 in the app: `rhino-lab --live --live-control` moves the arm for a local Foxglove
client, never for a page of another origin, and without `--live-control` for nobody.

The app's own controls (`app_controls`, as `rhino-lab --live` builds them) on a live
server; the client is a real WebSocket client, run off the UI thread.
"""

from __future__ import annotations

import asyncio

from websockets.exceptions import InvalidStatus

from app.cli.live_cmds import app_controls
from app.network.live import CONTROL_OFF, TARGET_POINT, LiveServer
from rhino.tasks.target_point import point_counts
from rhino.topics.bus import LOG
from tests.unit.foxglove_client import FoxgloveClient

SIZE = (120, 40)
POINT = {"header": {"frame_id": "world"}, "point": {"x": 0.30, "y": 0.05, "z": 0.10}}


def _refused(url: str, origin: str) -> int:
    try:
        FoxgloveClient(url, origin=origin).close()
    except InvalidStatus as exc:
        return exc.response.status_code
    return 101


def _send_point(url: str, origin: str | None) -> None:
    with FoxgloveClient(url, origin=origin) as client:
        client.advertise(7, TARGET_POINT)
        client.publish(7, POINT)
        # Answered only once the point was read: the client may leave after it.
        client.ws.send('{"op": "getParameters", "parameterNames": [], "id": "sync"}')
        client._next_json("parameterValues")


def _counts(app) -> dict[str, int]:
    return dict(app.robot.service.snapshot().status.counts)


async def test_with_live_control_a_local_client_moves_the_apps_arm_and_a_page_cannot(make_test_app, wait_for,
                                                                                    config):
    app = make_test_app()
    async with app.run_test(size=SIZE) as pilot:
        server = LiveServer(app.session.bus, config, port=0, controls=app_controls(app), control=True).start()
        try:
            assert await asyncio.to_thread(_refused, server.url, "http://evil.example.com") == 403
            assert server.targets.received == 0
            target = point_counts(app.robot.service.arm, 30.0, 5.0, 10.0)
            # The client stays until the move ends: its leaving would stop the move.
            client = await asyncio.to_thread(FoxgloveClient, server.url, 5.0, "http://localhost:8080")
            try:
                await asyncio.to_thread(client.advertise, 7, TARGET_POINT)
                await asyncio.to_thread(client.publish, 7, POINT)
                await wait_for(pilot, lambda: all(_counts(app)[m] == c for m, c in target.items()), what="the move")
            finally:
                await asyncio.to_thread(client.close)
        finally:
            server.stop()
    assert server.moves_started == 1


async def test_without_live_control_the_apps_arm_does_not_move(make_test_app, config):
    app = make_test_app()
    logs: list[str] = []
    async with app.run_test(size=SIZE):
        app.session.bus.subscribe(LOG, lambda env: logs.append(env.message.text))
        before = _counts(app)
        server = LiveServer(app.session.bus, config, port=0, controls=app_controls(app)).start()
        try:
            await asyncio.to_thread(_send_point, server.url, "https://app.foxglove.dev")
        finally:
            server.stop()
        assert server.targets.received == 0 and server.moves_started == 0
        assert sum(CONTROL_OFF in line for line in logs) == 1
        assert _counts(app) == before


async def test_the_app_logs_which_mode_it_serves_in(make_test_app, config):
    app = make_test_app()
    logs: list[str] = []
    async with app.run_test(size=SIZE):
        app.session.bus.subscribe(LOG, lambda env: logs.append(env.message.text))
        with LiveServer(app.session.bus, config, port=0, controls=app_controls(app)):
            pass
    assert any("watch only: moving the arm from a client is off" in line for line in logs)
